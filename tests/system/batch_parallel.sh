#!/usr/bin/env bash
# scripts/evaluate's GNU parallel path on this machine: two seeds with two workers at once,
# the job list, the joblog, the merged summary and the report page. Each worker's loop keeps
# its cycles whole (no overrun, no read timeout). Usage: batch_parallel.sh SOURCE BUILD
set -euo pipefail
src=$1 build=$2
tmp="$(mktemp -d "${TMPDIR:-/tmp}/armlab-batch-XXXXXX")"
# Kept when the test fails, for its logs.
trap 'if [ $? -eq 0 ]; then rm -rf "$tmp"; else echo "kept $tmp"; fi' EXIT
ARMLAB_BUILD_DIR="$build" "$src/scripts/evaluate" --seeds 2 --first 4 -j 2 --out "$tmp" \
  pick-n-sort:1 2>"$tmp/evaluate.err" | tee "$tmp/evaluate.out"
python3 - "$tmp" <<'PY'
import json, os, sys
out = sys.argv[1]
jobs = open(os.path.join(out, "jobs.txt")).read().splitlines()
log = [l.split("\t") for l in open(os.path.join(out, "joblog.txt")).read().splitlines()[1:]]
s = json.load(open(os.path.join(out, "summary.json")))["groups"]
page = open(os.path.join(out, "report.html")).read()
print(f"{len(jobs)} jobs, {len(log)} in the joblog (exit codes {[l[6] for l in log]})")
g = s[0]
print(f"summary: {g['runs']} runs, scores {[x['total'] for x in g['seeds']]} of {g['full']}, "
      f"loop {g['loop']}")
problems = []
if len(jobs) != 2 or len(log) != 2:
    problems.append("two jobs should have run")
if any(l[6] != "0" for l in log):
    problems.append("a job failed")
if len(s) != 1 or g["contest"] != "pick-n-sort" or g["level"] != 1 or g["runs"] != 2:
    problems.append("the summary should hold pick-n-sort level 1 with 2 runs")
if any(x["total"] is None or x["time_s"] is None for x in g["seeds"]):
    problems.append("a run has no score or time")
if g["loop"]["overruns"] != 0 or g["loop"]["read_timeouts"] != 0 or g["loop"]["cycles"] < 1000:
    problems.append("the workers' loops should run whole cycles")
if "pick-n-sort level 1" not in page or "<svg" not in page:
    problems.append("the report page lacks the level's section or its plots")
if problems:
    sys.exit("; ".join(problems))
print("ok")
PY
