#!/usr/bin/env bash
# The peer comparison of issue 19: one biax disk packing sheared by biax and by YADE with the
# same protocol, at frictional (0.2) and frictionless walls and at the default shear rate and a
# quarter of it; prints the side-by-side table of bench/peers/README.md.
#
#   bench/peers/run_yade.sh OUT [EXAMPLE] [RATE_FACTORS]
#     e.g. bench/peers/run_yade.sh /tmp/peers examples/biaxial_circle.toml "1 0.25"
#
# Needs Debian's yade (apt-get install yade; not in setup.sh: it is only for this comparison).
# Environment: BIAX (default build/biax). Runs already in OUT are reused. A full-size YADE run
# takes ~7 min at the default rate on one core (4x that at a quarter of it); biax takes seconds.
set -euo pipefail
OUT=$1
EXAMPLE=${2:-examples/biaxial_circle.toml}
FACTORS=${3:-1 0.25}
BIAX=${BIAX:-build/biax}
HERE=$(cd "$(dirname "$0")" && pwd)
command -v yade >/dev/null || { echo "run_yade.sh: yade not found (apt-get install yade)" >&2; exit 2; }
mkdir -p "$OUT"
labels=()
biax_run() {  # folder mu mode factor
  [ -f "$1/summary.json" ] && return 0
  "$BIAX" -q simulate "$EXAMPLE" --out "$1" --set material.wall_friction="$2" --set material.damping_velocity="$3" \
    --set loading.max_inertial_number="$(python3 -c "print(1e-3 * $4)")" --set output.frame_interval=0 >"$1.log" 2>&1
}
for mu in 0.2 0; do
  # YADE starts from this run's packing at the start of shear (compressed with the same walls)
  start="$OUT/biax_mu${mu}_fluctuation_x1"
  biax_run "$start" "$mu" fluctuation 1
  for f in $FACTORS; do
    # biax at the same rate with each damping formulation: absolute is what YADE's NewtonIntegrator does
    for mode in fluctuation absolute; do
      b="$OUT/biax_mu${mu}_${mode}_x$f"
      biax_run "$b" "$mu" "$mode" "$f"
      labels+=("biax $mode, walls mu $mu, rate x$f=$b")
    done
    y="$OUT/yade_mu${mu}_x$f"
    [ -f "$y/history.csv" ] || yade -n -x "$HERE/yade_biaxial.py" "$start" "$y" wall_friction="$mu" rate_factor="$f" >"$y.log" 2>&1
    labels+=("YADE, walls mu $mu, rate x$f=$y")
  done
done
python3 "$HERE/compare.py" "${labels[@]}"
