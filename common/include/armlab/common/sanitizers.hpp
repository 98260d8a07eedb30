// ARMLAB_SANITIZED: 1 when this translation unit is built with AddressSanitizer or
// ThreadSanitizer, for the few places that act differently under them (memory locking: their
// shadow memory is far too much to lock). GCC says so with __SANITIZE_ADDRESS__ and
// __SANITIZE_THREAD__, clang only through __has_feature.
#pragma once

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ARMLAB_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define ARMLAB_SANITIZED 1
#endif
#endif
#ifndef ARMLAB_SANITIZED
#define ARMLAB_SANITIZED 0
#endif
