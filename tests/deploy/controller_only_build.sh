#!/usr/bin/env bash
# The controller-only build (ARMLAB_COMPONENTS=controller) in a clean folder: it configures
# and builds armlab-controller and armlab-dxl with their own dependencies alone. OpenCV,
# libapriltag and nlohmann-json are installed on this machine (the full build uses them),
# yet the configuration never looks for them (CMakeCache.txt) and the binaries do not link
# them (readelf NEEDED, and the link lines in build.ninja). Leaves the build in DIR for the
# package tests (scripts/package takes the armlab-controller package from it).
# Usage: controller_only_build.sh SOURCE_DIR DIR
set -euo pipefail
src="$1"
dir="$2"
fail=0
bad() { echo "controller-only: $*" >&2; fail=1; }

rm -rf "$dir"
cmake -S "$src" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DARMLAB_COMPONENTS=controller -DARMLAB_WERROR=ON >"$dir.configure.log" 2>&1 || {
  cat "$dir.configure.log" >&2
  bad "configure failed"
  exit 1
}
cmake --build "$dir" -j "${ARMLAB_JOBS:-2}" >"$dir.build.log" 2>&1 || {
  tail -50 "$dir.build.log" >&2
  bad "build failed"
  exit 1
}
for exe in armlab-controller armlab-dxl; do
  [ -x "$dir/controller/$exe" ] || bad "$exe was not built"
done
# Nothing of the host's or the twin's was configured.
for t in armlab-host armlab-hil armlab_unit_vision_tests; do
  grep -q "build $t\b\|/$t:" "$dir/build.ninja" && bad "target $t is in the controller-only build"
done
# Not found: no cache entry of OpenCV, apriltag, nlohmann_json or Eigen names a location.
found="$(grep -iE '^(OpenCV|nlohmann_json|Eigen3|ARMLAB_APRILTAG|apriltag|pkgcfg_lib_ARMLAB_APRILTAG)[^:]*:(PATH|FILEPATH|STRING|INTERNAL)=' \
  "$dir/CMakeCache.txt" | grep -v -- '-NOTFOUND$' || true)"
[ -z "$found" ] || bad "the cache found: $found"
grep -qiE 'opencv|apriltag|nlohmann|eigen3' "$dir/CMakeCache.txt" &&
  bad "CMakeCache.txt mentions: $(grep -iE 'opencv|apriltag|nlohmann|eigen3' "$dir/CMakeCache.txt" | head -5)"
# Not linked or included.
grep -qiE 'opencv|apriltag|nlohmann|eigen3' "$dir/build.ninja" &&
  bad "build.ninja uses: $(grep -ioE '[^ ]*(opencv|apriltag|nlohmann|eigen3)[^ ]*' "$dir/build.ninja" | sort -u | head -5)"
for exe in armlab-controller armlab-dxl; do
  needed="$(readelf -d "$dir/controller/$exe" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | tr '\n' ' ')"
  echo "controller-only: $exe NEEDED: $needed"
  case "$needed" in *opencv*|*apriltag*) bad "$exe links $needed" ;; esac
  case "$needed" in *libc.so.6*) ;; *) bad "$exe: NEEDED lacks libc.so.6 ($needed): readelf read nothing?" ;; esac
done
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "controller-only: configured and built without OpenCV, libapriltag, nlohmann-json or Eigen"
