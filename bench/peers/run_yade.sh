#!/usr/bin/env bash
# The peer comparison with YADE: one biax disk packing sheared by biax and by YADE with the
# same protocol, at frictional (0.2) and frictionless walls and at the default shear rate and a
# quarter of it; prints the side-by-side table of bench/peers/README.md.
#
#   bench/peers/run_yade.sh OUT [EXAMPLE] [RATE_FACTORS]
#     e.g. bench/peers/run_yade.sh /tmp/peers examples/biaxial_circle.toml "1 0.25"
#     WALL_SURFACES="fixed follows_sample" bench/peers/run_yade.sh /tmp/peers
#
# Needs Debian's yade (apt-get install yade; not in setup.sh: it is only for this comparison).
# Environment: BIAX (default build/biax); WALL_SURFACES (default "fixed"): the walls' surfaces
# during shear, biax's box.wall_surface and yade_biaxial.py's wall_surface (follows_sample: the
# surfaces move with the sample's affine field; YADE builds the walls from segments). Runs
# already in OUT are reused. A full-size YADE run takes 2-7 min at the default rate on one core
# (4x that at a quarter of it; follows_sample about the same); biax takes seconds.
set -euo pipefail
OUT=$1
EXAMPLE=${2:-examples/biaxial_circle.toml}
FACTORS=${3:-1 0.25}
BIAX=${BIAX:-build/biax}
SURFACES=${WALL_SURFACES:-fixed}
HERE=$(cd "$(dirname "$0")" && pwd)
command -v yade >/dev/null || { echo "run_yade.sh: yade not found (apt-get install yade)" >&2; exit 2; }
mkdir -p "$OUT"
# Keys of the biax build at hand: builds without box.wall_surface run fixed surfaces only, and
# where the box's stress measure is a choice, biax reads the loading walls (top, right) as YADE's
# history does.
keys=$("$BIAX" simulate "$EXAMPLE" --print-config 2>/dev/null || true)
has_key() { grep -q "^$1 = " <<<"$keys"; }
measure=()
if has_key stress_measure; then measure=(--set box.stress_measure=loading_walls); fi
labels=()
biax_run() {  # folder mu mode factor [--set ...]
  [ -f "$1/summary.json" ] && return 0
  local folder=$1 mu=$2 mode=$3 factor=$4
  shift 4
  "$BIAX" -q simulate "$EXAMPLE" --out "$folder" --set material.wall_friction="$mu" --set material.damping_velocity="$mode" \
    --set loading.max_inertial_number="$(python3 -c "print(1e-3 * $factor)")" --set output.frame_interval=0 \
    "${measure[@]}" "$@" >"$folder.log" 2>&1
}
for mu in 0.2 0; do
  # YADE starts from this run's packing at the start of shear (compressed with the same walls;
  # the walls' surfaces only differ during shear)
  start="$OUT/biax_mu${mu}_fluctuation_x1"
  biax_run "$start" "$mu" fluctuation 1
  for f in $FACTORS; do
    for surface in $SURFACES; do
      # folder names without a suffix for fixed surfaces, as before WALL_SURFACES
      suffix="" surface_label=""
      if [ "$surface" != fixed ]; then suffix="_$surface" surface_label=", surfaces $surface"; fi
      if [ "$surface" = fixed ] || has_key wall_surface; then
        # biax at the same rate with each damping formulation: absolute is what YADE's NewtonIntegrator does
        for mode in fluctuation absolute; do
          b="$OUT/biax_mu${mu}_${mode}_x$f$suffix"
          if [ "$surface" = fixed ]; then biax_run "$b" "$mu" "$mode" "$f"
          else biax_run "$b" "$mu" "$mode" "$f" --set box.wall_surface="$surface"; fi
          labels+=("biax $mode, walls mu $mu, rate x$f$surface_label=$b")
        done
      else
        echo "run_yade.sh: $BIAX has no box.wall_surface: biax's $surface runs skipped" >&2
      fi
      y="$OUT/yade_mu${mu}_x$f$suffix"
      [ -f "$y/history.csv" ] || yade -n -x "$HERE/yade_biaxial.py" "$start" "$y" wall_friction="$mu" rate_factor="$f" \
        wall_surface="$surface" >"$y.log" 2>&1
      labels+=("YADE, walls mu $mu, rate x$f$surface_label=$y")
    done
  done
done
python3 "$HERE/compare.py" "${labels[@]}"
