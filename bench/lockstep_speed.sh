#!/usr/bin/env bash
# Lockstep against real time on one seeded board (pick 'n sort level 2 by default): the
# run's simulated contest time, its wall time and their ratio, over RUNS lockstep runs, then
# one real-time run of the same board and how far the two final boards are apart (block
# centres) and their scores. Usage: bench/lockstep_speed.sh BUILD [RUNS] [SEED] [--no-real-time]
set -euo pipefail
build=$1 runs=${2:-3} seed=${3:-1} real=1
[ "${4:-}" = --no-real-time ] && real=0
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/armlab-lockstep-bench-XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
for i in $(seq "$runs"); do
  ARMLAB_BUILD_DIR="$build" "$root/scripts/eval-run" --contest pick-n-sort --level 2 \
    --seed "$seed" --out "$tmp/lockstep-$i" >/dev/null
done
if [ "$real" = 1 ]; then
  ARMLAB_BUILD_DIR="$build" "$root/scripts/eval-run" --contest pick-n-sort --level 2 \
    --seed "$seed" --out "$tmp/real" --real-time >/dev/null
fi
python3 - "$tmp" "$runs" "$real" <<'PY'
import json, math, sys
tmp, runs, real = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
ls = [json.load(open(f"{tmp}/lockstep-{i}/result.json")) for i in range(1, runs + 1)]
for i, r in enumerate(ls, 1):
    print(f"lockstep run {i}: {r['total']}/{r['full']} in {r['time_s']:.2f} s simulated, "
          f"{r['wall_s']:.2f} s wall: wall/simulated = 1/{r['time_s'] / r['wall_s']:.1f}")
walls = sorted(r["wall_s"] for r in ls)
print(f"median wall {walls[len(walls) // 2]:.2f} s for {ls[0]['time_s']:.2f} s simulated: "
      f"1/{ls[0]['time_s'] / walls[len(walls) // 2]:.1f}")
if real:
    rt = json.load(open(f"{tmp}/real/result.json"))
    d = max(math.dist(a["centre_mm"], b["centre_mm"]) for a, b in zip(ls[0]["truth"], rt["truth"]))
    print(f"real time: {rt['total']}/{rt['full']} in {rt['time_s']:.2f} s (wall {rt['wall_s']:.2f} s); "
          f"final boards at most {d:.2f} mm apart (block centres), scores "
          f"{'equal' if rt['total'] == ls[0]['total'] else 'differ'}")
PY
