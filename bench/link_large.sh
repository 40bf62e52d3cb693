#!/usr/bin/env bash
# biax link on a large dense table: 1 M points, 500 k per frame in a 2048 x 2048 px
# field, each point moved by a Gaussian step (sigma 0.3 px) between the frames.
#   - --search-range 8 (about 24 candidates per track): refused, and how fast;
#   - --search-range 1.5 (below the spacing of ~2.9 px): linked, with time and peak memory.
# Prints wall time (median of RUNS) and the peak resident memory per point.
#   bash bench/link_large.sh [build/biax] [RUNS]
set -euo pipefail
biax=${1:-build/biax}
runs=${2:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
/usr/bin/python3 - "$work/points.csv" <<'EOF'
import sys
import numpy as np
rng = np.random.default_rng(16)
n = 500_000
x = rng.uniform(0, 2048, n); y = rng.uniform(0, 2048, n)
x2 = x + rng.normal(0, 0.3, n); y2 = y + rng.normal(0, 0.3, n)
with open(sys.argv[1], "w") as f:
    f.write("frame,x,y\n")
    np.savetxt(f, np.column_stack([np.zeros(n), x, y]), fmt=["%d", "%.4f", "%.4f"], delimiter=",")
    np.savetxt(f, np.column_stack([np.ones(n), x2, y2]), fmt=["%d", "%.4f", "%.4f"], delimiter=",")
EOF
points=1000000
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
for range in 8 1.5; do
  times=() ; rss=0 ; status=""
  for ((k = 0; k < runs; ++k)); do
    start=$(date +%s.%N)
    if /usr/bin/time -f "%M" -o "$work/rss" "$biax" -q link "$work/points.csv" --search-range "$range" --out "$work/linked.csv" 2>"$work/err"; then
      status="linked"
    else
      status="refused: $(grep -v '^[0-9]*$' "$work/err" | head -1 | cut -c1-160)"
    fi
    end=$(date +%s.%N)
    times+=("$(echo "$end - $start" | bc -l)")
    rss=$(tail -1 "$work/rss")
  done
  t=$(printf '%s\n' "${times[@]}" | median)
  printf 'search range %-4s %s\n  wall %.2f s (median of %d; includes reading the 1 M-row CSV), peak RSS %d MB = %.0f bytes per point\n' \
    "$range" "$status" "$t" "$runs" $((rss / 1024)) "$(echo "$rss * 1024 / $points" | bc -l)"
done
