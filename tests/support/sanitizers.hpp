// Whether this build runs under the sanitizers (ARMLAB_SANITIZE, tests/CMakeLists.txt).
#pragma once

namespace armlab::test {

// Resident memory is judged only without the sanitizers: AddressSanitizer keeps freed blocks
// in quarantine and its shadow memory grows with the heap, so a process's VmRSS and VmHWM
// there say nothing of the bounds armlab's code keeps (400 MB for a controller that stays at
// 35 MB in the plain build). The floods still run under the sanitizers, for their errors and
// for the behaviour they check; scripts/test's plain build judges the memory.
#ifdef ARMLAB_SANITIZED
inline constexpr bool kMemoryJudged = false;
#else
inline constexpr bool kMemoryJudged = true;
#endif

}  // namespace armlab::test
