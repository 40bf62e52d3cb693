#!/usr/bin/env bash
# Is the biaxial test quasi-static? CS q/p (walls and Love-Weber interior), the unbalanced-force
# ratio and the damping's net force against the shear rate, for one example, at each damping
# formulation and wall friction given. Prints one Markdown table (bench/peers/compare.py).
#
#   bench/quasi_static.sh EXAMPLE OUT [I_MAX ...]
#     e.g. bench/quasi_static.sh examples/biaxial_circle.toml /tmp/qs 1e-3 5e-4 2.5e-4 1.25e-4
#
# Environment: BIAX (default build/biax), THREADS (biax -j, default all cores), MODES (default "fluctuation absolute"), WALL_FRICTION
# (default "0.2 0"), SET (extra --set overrides, space separated). Runs that exist in OUT are
# reused (delete OUT to re-run). Every run is a full `biax simulate`; a full-size disk run at
# I = 1e-3 takes about half a minute on 2 cores, and its time doubles with each halving of I.
set -euo pipefail
EXAMPLE=$1
OUT=$2
shift 2
RATES=${*:-1e-3 5e-4 2.5e-4 1.25e-4}
BIAX=${BIAX:-build/biax}
MODES=${MODES:-fluctuation absolute}
WALL_FRICTION=${WALL_FRICTION:-0.2 0}
HERE=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$OUT"
labels=()
for mu in $WALL_FRICTION; do
  for mode in $MODES; do
    for rate in $RATES; do
      name="mu${mu}_${mode}_I${rate}"
      if [ ! -f "$OUT/$name/summary.json" ]; then
        extra=()
        for s in ${SET:-}; do extra+=(--set "$s"); done
        rm -rf "$OUT/$name"
        "$BIAX" -q ${THREADS:+-j "$THREADS"} simulate "$EXAMPLE" --out "$OUT/$name" --set material.wall_friction="$mu" \
          --set material.damping_velocity="$mode" --set loading.max_inertial_number="$rate" \
          --set output.vtk=false --set output.frame_interval=0 "${extra[@]}" >"$OUT/$name.log" 2>&1 ||
          { echo "run $name failed (see $OUT/$name.log)" >&2; continue; }
      fi
      labels+=("$name=$OUT/$name")
    done
  done
done
python3 "$HERE/peers/compare.py" "${labels[@]}"
