#!/usr/bin/env bash
# Remakes the pictures of the README and of the documentation (docs/figures/) from biax's own
# outputs: the demo (tracked sample frames, the DEM runs of disks and hexagons, the calibration and
# the validation), the reduced roundness study and a rendered checkerboard view. Not by hand, and
# not in the test suite (a few minutes on 2 cores); run it after a change that alters a picture and
# commit docs/figures/.
#   docs/make_figures.sh [BUILD [WORK]]     BUILD default build/, WORK default BUILD/figures_work
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
work=${2:-$build/figures_work}
biax="$build/biax"
[ -x "$biax" ] || { echo "make_figures: $biax: build biax first (bash setup.sh)" >&2; exit 1; }
mkdir -p "$work"
start=$(date +%s)
"$biax" -q demo --out "$work/demo" --force
"$biax" -q study examples/study_quick.toml --out "$work/study"
"$biax" -q render --checkerboards --out "$work/boards" --force --set camera.width_px=1024 --set camera.height_px=1024 \
  --set camera.fov_width_mm=150 --set scenario.box_width_m=0.15 --set scenario.box_height_m=0.15 \
  --set camera.distance_mm=300 --set camera.tilt_x_deg=6 --set camera.tilt_y_deg=-4 --set camera.k1=-0.1 \
  --set camera.k2=0.02 --set board.square_mm=8 --set board.views=15
/usr/bin/python3 docs/make_figures.py "$work" docs/figures
echo "make_figures: docs/figures/ remade in $(( $(date +%s) - start )) s"
