#!/usr/bin/env bash
# The aarch64 cross build of armlab-controller (scripts/cross-build aarch64) under qemu-user,
# against the native armlab-hil on a pty: the controller's functional tests with the
# controller replaced by the qemu wrapper (ARMLAB_CONTROLLER_UNDER_TEST, read by
# tests/functional/controller_fixture.hpp), then the loop rate it holds, measured from its
# own statistics over 5 s (qemu_loop_rate in armlab_functional_tests).
# Skipped (exit 77) when there is no cross build: CI runs scripts/cross-build before.
# Usage: qemu_controller.sh BUILD CROSS_BUILD
set -euo pipefail
build="$1"
cross="$2"
wrapper="$cross/armlab-controller-qemu"
if [ ! -x "$wrapper" ] || [ ! -x "$cross/controller/armlab-controller" ]; then
  echo "qemu: no cross build in $cross (scripts/cross-build aarch64): skipped"
  exit 77
fi
command -v qemu-aarch64 >/dev/null || { echo "qemu: qemu-aarch64 missing (scripts/setup installs qemu-user)" >&2; exit 1; }
# The cross build must be of these sources: older than any controller source means stale.
newest="$(find "$(dirname "$0")/../../controller" "$(dirname "$0")/../../common" "$(dirname "$0")/../../io" \
  "$(dirname "$0")/../../proto" -newer "$cross/controller/armlab-controller" -type f | head -1)"
if [ -n "$newest" ]; then
  echo "qemu: $cross/controller/armlab-controller is older than $newest: run scripts/cross-build aarch64" >&2
  exit 1
fi
echo "qemu: $("$wrapper" --help | head -1)"
# The arm64 package of that build (scripts/package --arch aarch64): arm64 dependencies, and
# its unpacked binary runs.
out="$build/packages-arm64"
rm -rf "$out"
"$(dirname "$0")/../../scripts/package" --arch aarch64 --controller-build "$cross" --out "$out" >"$out.log" 2>&1 ||
  { cat "$out.log" >&2; echo "qemu: scripts/package --arch aarch64 failed" >&2; exit 1; }
deb="$(ls "$out"/armlab-controller_*_arm64.deb)"
echo "qemu: $(basename "$deb"): Depends: $(dpkg-deb -f "$deb" Depends)"
[ "$(dpkg-deb -f "$deb" Architecture)" = arm64 ] || { echo "qemu: $deb is not arm64" >&2; exit 1; }
unpacked="$(mktemp -d)"
trap 'rm -rf "$unpacked"' EXIT
dpkg-deb -x "$deb" "$unpacked"
qemu-aarch64 "$unpacked/usr/bin/armlab-controller" --help | grep -q -- '--token-file' ||
  { echo "qemu: the packaged arm64 armlab-controller does not run" >&2; exit 1; }
# Configure (every test's fixture), a trajectory that succeeds, the watchdog (a silent
# commander, a killed one), a servo fault, bad input, the command line; and the loop rate.
filter='ControllerTest.GroundTruthFollowsATrajectoryAndEndsAtTheGoal'
filter+=':ControllerTest.ASilentCommanderMeetsTheWatchdog'
filter+=':ControllerTest.AKilledClientBringsTheArmToRestPromptly'
filter+=':ControllerTest.AnInjectedOverloadAbortsMotionAndNamesTheServo'
filter+=':ControllerTest.BadTrajectoriesAreRejectedWithTheirRuleAndTheArmStaysStill'
filter+=':ControllerTest.StateIsStreamedWithAgeAndHealth'
filter+=':ControllerTest.HoldsItsLoopRate'
filter+=':ControllerCommandLine.*:AuthTest.TheRightTokenCommandsAndObserves'
filter+=':AuthTest.AnAnswerReplayedOnAnotherSessionIsRefused'
ARMLAB_CONTROLLER_UNDER_TEST="$wrapper" "$build/tests/armlab_functional_tests" \
  --gtest_filter="$filter" --gtest_brief=0
