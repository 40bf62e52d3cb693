#!/usr/bin/env bash
# The study's rigid box, variant by variant (docs/physics.md, "The box"): every variant
# of the config's [box] section alone and in combinations, beside the periodic cell and the
# frictionless box, for disks and hexagons at full size over several seeds. Prints the Markdown
# tables of docs/guide/simulate.md's "Which box" section (bench/boundary_variants.py).
#
#   bench/boundary_variants.sh OUT [SEEDS] [SHAPES]
#     e.g. bench/boundary_variants.sh /tmp/variants "1 2 3" "circle hexagon"
#
# Environment: BIAX (default build/biax), JOBS (runs at once, default 2, each on one thread: two
# one-thread runs use 2 cores better than one run on two), VARIANTS (names from the list below,
# default all), SIGMA3 (default the examples' 39.2 kPa). Runs already in OUT (with a summary.json)
# are reused: delete OUT to re-run. A full-size run takes 6-30 s on one thread; the default set is
# 14 variants x 2 shapes x 3 seeds, ~15 min on 2 cores (disks ~6 s a run, hexagons ~26 s). Run times in the table are then those of
# one thread on a machine running two runs at once: compare them within a table only.
set -euo pipefail
OUT=$1
SEEDS=${2:-1 2 3}
SHAPES=${3:-circle hexagon}
BIAX=${BIAX:-build/biax}
JOBS=${JOBS:-2}
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
# name: the --set overrides on top of today's box (every [box] key spelled out, so a run does not
# depend on which variant is the default).
declare -A SET=(
  [box]=""
  [frictionless]="material.wall_friction=0"
  [periodic]="sample.boundary=periodic"
  [opposite_walls]="box.stress_measure=opposite_walls"
  [mean_servo]="box.lateral_servo=opposite_walls"
  [pfc]="box.stress_measure=opposite_walls box.lateral_servo=opposite_walls"
  [follows]="box.wall_surface=follows_sample"
  [symmetric]="box.side_walls=symmetric"
  [region]="box.stress_measure=central_region"
  [follows_symmetric]="box.wall_surface=follows_sample box.side_walls=symmetric"
  [follows_region]="box.wall_surface=follows_sample box.stress_measure=central_region"
  [symmetric_pfc]="box.side_walls=symmetric box.stress_measure=opposite_walls"
  [follows_opposite]="box.wall_surface=follows_sample box.stress_measure=opposite_walls"
  [follows_pfc]="box.wall_surface=follows_sample box.stress_measure=opposite_walls box.lateral_servo=opposite_walls"
)
ORDER="box frictionless periodic opposite_walls mean_servo pfc follows symmetric region follows_symmetric follows_region symmetric_pfc follows_opposite follows_pfc"
VARIANTS=${VARIANTS:-$ORDER}
BASE="box.stress_measure=loading_walls box.lateral_servo=right_wall box.side_walls=left_fixed box.wall_surface=fixed"
mkdir -p "$OUT"
jobs_file="$OUT/jobs.txt"
: >"$jobs_file"
for shape in $SHAPES; do
  for variant in $VARIANTS; do
    for seed in $SEEDS; do
      dir="$OUT/${shape}_${variant}_s$seed"
      [ -f "$dir/summary.json" ] && continue
      sets=""
      for s in $BASE ${SET[$variant]} sample.seed=$seed ${SIGMA3:+loading.sigma3=$SIGMA3} output.vtk=false output.frame_interval=0 output.figures=false; do
        sets+=" --set $s"
      done
      echo "rm -rf '$dir' && '$BIAX' -q -j 1 simulate '$ROOT/examples/biaxial_$shape.toml' --out '$dir' $sets >'$dir.log' 2>&1 || echo 'run $dir failed (see $dir.log)' >&2" >>"$jobs_file"
    done
  done
done
if [ -s "$jobs_file" ]; then
  echo "boundary_variants: $(wc -l <"$jobs_file") runs, $JOBS at a time" >&2
  xargs -P "$JOBS" -I{} -d '\n' bash -c {} <"$jobs_file"
fi
python3 "$HERE/boundary_variants.py" "$OUT" --shapes $SHAPES --variants $VARIANTS --seeds $SEEDS
