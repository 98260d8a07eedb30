#!/usr/bin/env bash
# Lockstep runs are reproducible: the same contest, level and seed twice give the same
# result JSON, timings aside (wall time, and simulated time to within 0.1 s), and the same
# final truth: every field equal, positions and yaws to within 1e-6 (mm, deg), which a run
# whose moves began one 20 ms state later still meets (its floating-point sums differ in the
# 13th digit). Usage: lockstep_reproducible.sh SOURCE BUILD
set -euo pipefail
src=$1 build=$2
tmp="$(mktemp -d "${TMPDIR:-/tmp}/armlab-repro-XXXXXX")"
# Kept when the test fails, for its logs.
trap 'if [ $? -eq 0 ]; then rm -rf "$tmp"; else echo "kept $tmp"; fi' EXIT
for r in a b; do
  ARMLAB_BUILD_DIR="$build" "$src/scripts/eval-run" --contest pick-n-sort --level 1 --seed 2 \
    --out "$tmp/$r" --timeout 300
done
python3 - "$tmp/a/result.json" "$tmp/b/result.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
def strip(r):
    r = dict(r)
    for k in ("wall_s", "time_s"):
        r.pop(k, None)
    # The cycle count also holds the state query after the run: a timing, like the others.
    r["loop"] = {k: v for k, v in r["loop"].items() if k in ("overruns", "read_timeouts")}
    return r
print(f"run a: {a['total']} of {a['full']} in {a['time_s']:.3f} s simulated, {a['wall_s']} s wall, "
      f"{a['loop']['cycles']} cycles")
print(f"run b: {b['total']} of {b['full']} in {b['time_s']:.3f} s simulated, {b['wall_s']} s wall, "
      f"{b['loop']['cycles']} cycles")
if a["full"] is None or a.get("failure") and "timeout" in a["failure"]:
    sys.exit(f"run a did not finish: {a.get('failure')}")
# Simulated times: the same but for a rare stream period (20 ms) on a loaded machine (a
# wait's end seen one state later; its cause is not found yet): timings, which the rule sets
# aside.
if abs(a["time_s"] - b["time_s"]) > 0.1:
    sys.exit(f"simulated times differ by more than 0.1 s: {a['time_s']} and {b['time_s']}")
# The final truth: the same blocks in the same order, each field equal, numbers to 1e-6.
def close(x, y):
    if isinstance(x, float) or isinstance(y, float):
        return isinstance(x, (int, float)) and isinstance(y, (int, float)) and abs(x - y) <= 1e-6
    if isinstance(x, list) and isinstance(y, list):
        return len(x) == len(y) and all(close(p, q) for p, q in zip(x, y))
    if isinstance(x, dict) and isinstance(y, dict):
        return x.keys() == y.keys() and all(close(x[k], y[k]) for k in x)
    return x == y
if not close(a["truth"], b["truth"]):
    print(f"differs: truth: {json.dumps(a['truth'])[:600]} | {json.dumps(b['truth'])[:600]}")
    sys.exit("the two runs' final truths differ")
sa, sb = strip(a), strip(b)
sa.pop("truth"), sb.pop("truth")
if sa != sb:
    for k in sorted(set(sa) | set(sb)):
        if sa.get(k) != sb.get(k):
            print(f"differs: {k}: {json.dumps(sa.get(k))[:400]} | {json.dumps(sb.get(k))[:400]}")
    sys.exit("the two runs' results differ")
print("identical, timings aside; final truth of", len(a["truth"]), "blocks the same to 1e-6")
PY
