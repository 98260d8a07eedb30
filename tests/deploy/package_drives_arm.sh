#!/usr/bin/env bash
# The armlab-controller package, unpacked into a scratch root (dpkg -x), drives the
# emulated arm: its armlab-dxl scans the seven servos of armlab-hil's pty, then its
# armlab-controller, reading the package's /etc/armlab/rx200.yaml and requiring a token,
# takes a move from armlab-host (--token-file) and the arm's ground truth gets there.
# Usage: package_drives_arm.sh BUILD PACKAGES_DIR
set -euo pipefail
build="$1"
packages="$2"
scratch="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$scratch"
}
trap cleanup EXIT
fail() { echo "package-drives-arm: $*" >&2; for f in "$scratch"/*.out; do echo "== $f" >&2; cat "$f" >&2; done; exit 1; }

# A line of FILE starting with PREFIX within 15 s (the rest of it), or failure.
wait_line() {
  local file="$1" prefix="$2"
  for _ in $(seq 150); do
    line="$(grep -m1 "^$prefix" "$file" 2>/dev/null || true)"
    if [ -n "$line" ]; then echo "${line#"$prefix"}"; return 0; fi
    sleep 0.1
  done
  fail "no '$prefix' line in $file"
}

deb="$(ls "$packages"/armlab-controller_*_"$(dpkg --print-architecture)".deb)"
root="$scratch/root"
dpkg -x "$deb" "$root"
"$build/hil/armlab-hil" --link "$scratch/ttyDXL" --control 127.0.0.1:0 >"$scratch/hil.out" 2>&1 &
pids+=($!)
control="$(wait_line "$scratch/hil.out" "armlab-hil: control ")"

scan="$("$root/usr/bin/armlab-dxl" --port "$scratch/ttyDXL" scan)" || fail "armlab-dxl scan: $scan"
echo "$scan"
echo "$scan" | grep -q '^7 servo(s) answered' || fail "armlab-dxl scan: $scan"

od -An -tx1 -N32 /dev/urandom | tr -d ' \n' >"$scratch/token"
"$root/usr/bin/armlab-controller" --config "$root/etc/armlab/rx200.yaml" --port "$scratch/ttyDXL" \
  --listen 127.0.0.1:0 --token-file "$scratch/token" >"$scratch/controller.out" 2>&1 &
pids+=($!)
listen="$(wait_line "$scratch/controller.out" "armlab-controller: listening ")"
host=("$build/host/armlab-host" --controller "$listen" --token-file "$scratch/token")

"${host[@]}" move --joints 0.4 -0.3 0.5 0.2 0 >"$scratch/move.out" 2>&1 || fail "move refused"
state="$("${host[@]}" --json state)" || fail "state: $state"
waist="$(echo "$state" | python3 -c 'import json,sys; s=json.load(sys.stdin); print(s["joints"]["waist"]["position"])' 2>/dev/null)" ||
  fail "no waist angle in: $state"
python3 -c "import sys; sys.exit(0 if abs($waist - 0.4) < 0.01 else 1)" ||
  fail "the waist is at $waist rad after a move to 0.4 rad"
echo "package-drives-arm: the packaged controller (listening $listen; the twin's control $control) moved the waist to $waist rad"
