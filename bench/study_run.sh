#!/usr/bin/env bash
# Whole-study timing: runs `biax study STUDY --out OUT -j CORES` from scratch and prints the wall
# time, then the run time per shape (median over its pressures and seeds, from study.csv) so that
# the expensive shapes stand out. With BASELINE=/path/to/other/biax the same study runs with that
# binary too (into OUT.baseline), one after the other, and the ratio is printed.
#   bench/study_run.sh examples/study_quick.toml /tmp/study_quick 2      # target: <= 3 min
#   bench/study_run.sh examples/study.toml /tmp/study_full 2             # target: <= 20 min
set -euo pipefail
study=${1:?usage: study_run.sh STUDY.toml OUT [CORES]}
out=${2:?usage: study_run.sh STUDY.toml OUT [CORES]}
cores=${3:-2}
here=$(cd "$(dirname "$0")/.." && pwd)
biax=${BIAX:-$here/build/biax}

run_one() {  # binary out
  rm -rf "$2"
  local t0 t1
  t0=$(date +%s.%N)
  "$1" -q study "$study" --out "$2" -j "$cores" > "$2.log" 2>&1 || { echo "study failed, see $2.log"; tail -3 "$2.log"; exit 1; }
  t1=$(date +%s.%N)
  python3 - "$2" "$(echo "$t1 - $t0" | bc)" <<'PY'
import csv, sys, statistics
out, wall = sys.argv[1], float(sys.argv[2])
rows = list(csv.DictReader(open(out + "/study.csv")))
by = {}
for r in rows:
    by.setdefault(r["shape"] + " " + r["boundary"], []).append(float(r["run_seconds"]) if r["run_seconds"] not in ("", "nan") else float("nan"))
print(f"{out}: {len(rows)} runs, wall {wall:.0f} s ({wall/60:.1f} min), sum of run times {sum(x for v in by.values() for x in v):.0f} s")
for k, v in by.items():
    print(f"  {k:22s} median run {statistics.median(v):6.1f} s  ({', '.join(f'{x:.0f}' for x in v)})")
PY
  echo "$(grep -c complete "$2/study.csv") complete rows"
}

run_one "$biax" "$out"
if [ -n "${BASELINE:-}" ]; then
  run_one "$BASELINE" "$out.baseline"
fi
