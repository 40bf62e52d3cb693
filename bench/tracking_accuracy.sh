#!/usr/bin/env bash
# Detection + dots accuracy of the image half on fresh renders (other seeds, hard settings) and on
# sample_frames: renders each case with `biax render`, runs `biax detect` and `biax evaluate`.
# Usage: bench/tracking_accuracy.sh [build dir (default build)] [frames per case (default 6)]
# Writes <build>/accuracy/<case>/{frames, groundtruth.csv, features.csv, report.json} and prints
# one summary line per case. When the biax binary has `track` (the merged tool), each case is
# also tracked and its trajectories evaluated (identity switches, r_m, rotation ratio):
# <case>/track/ and <case>/track_report.json.
# BIAX=path/to/biax overrides the binary.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
frames="${2:-6}"
biax="${BIAX:-$build/biax}"
out="$build/accuracy"
mkdir -p "$out"
run_case() {
  local name="$1"; shift
  rm -rf "$out/$name"
  "$biax" -q render --out "$out/$name" --set scenario.frames="$frames" "$@"
  "$biax" -q detect "$out/$name" --out "$out/$name/features.csv"
  printf '%-26s ' "$name"
  "$biax" evaluate "$out/$name/features.csv" "$out/$name/groundtruth.csv" --out "$out/$name/report.json" | cut -c1-260
  track_case "$out/$name" "$name"
}
track_case() {
  local dir="$1" name="$2"
  if "$biax" track --help > /dev/null 2>&1; then
    "$biax" -q track "$dir" --out "$dir/track" > /dev/null 2>&1 || { echo "$name: biax track failed"; return; }
    printf '%-26s ' "$name (track)"
    "$biax" evaluate "$dir/track/trajectories.csv" "$dir/groundtruth.csv" --out "$dir/track_report.json" | sed 's/^.*identity switches/identity switches/'
  fi
}
hard=(--set render.jpeg_quality=70 --set render.noise_sigma=5 --set render.flicker=0.08)
edges=(--set camera.fov_width_mm=300 --set scenario.drift_x_m_per_frame=0.002)
run_case disks_clean_png       --scenario disk    --set seed=101 --set render.noise_sigma=1
run_case hexagons_clean_png    --scenario hexagon --set seed=102 --set render.noise_sigma=1
run_case disks_jpeg70_noisy    --scenario disk    --set seed=103 "${hard[@]}"
run_case hexagons_jpeg70_noisy --scenario hexagon --set seed=104 "${hard[@]}"
run_case disks_edges_jpeg85    --scenario disk    --set seed=105 --set render.jpeg_quality=85 "${edges[@]}"
run_case hexagons_edges_hard   --scenario hexagon --set seed=106 "${hard[@]}" "${edges[@]}"
for d in disks hexagons; do
  "$biax" -q detect "$here/sample_frames/$d" --out "$out/sample_$d.csv"
  printf '%-26s ' "sample_frames/$d"
  "$biax" evaluate "$out/sample_$d.csv" "$here/sample_frames/$d/groundtruth.csv" --out "$out/sample_$d.json" | cut -c1-260
  if "$biax" track --help > /dev/null 2>&1; then
    "$biax" -q track "$here/sample_frames/$d" --out "$out/sample_${d}_track" > /dev/null 2>&1 || echo "sample $d: biax track failed"
    printf '%-26s ' "sample_frames/$d (track)"
    "$biax" evaluate "$out/sample_${d}_track/trajectories.csv" "$here/sample_frames/$d/groundtruth.csv" \
      --out "$out/sample_${d}_track.json" | sed 's/^.*identity switches/identity switches/'
  fi
done
# The third camera (frames and truth from a camera model that is neither of biax's): the shared
# data's three frames when present (THIRD_CAMERA=dir overrides), else the one kept in tests/data.
third="${THIRD_CAMERA:-$here/../shared/data/third_camera_noisy}"
[ -f "$third/groundtruth.csv" ] || third="$here/tests/data/third_camera"
"$biax" -q detect "$third" --out "$out/third_camera.csv"
printf '%-26s ' "third camera"
"$biax" evaluate "$out/third_camera.csv" "$third/groundtruth.csv" --out "$out/third_camera.json" | cut -c1-260
"$biax" -q track "$third" --out "$out/third_camera_track" > /dev/null 2>&1 || echo "third camera: biax track failed"
printf '%-26s ' "third camera (track)"
"$biax" evaluate "$out/third_camera_track/trajectories.csv" "$third/groundtruth.csv" --out "$out/third_camera_track.json" | sed 's/^.*identity switches/identity switches/'
# The supersampled camera (synthetic/supersampled_camera.h: area integration, defocus + Gaussian
# PSF, gamma response, Poisson-Gaussian noise, JPEG with/without 4:2:0): recall per sub-pixel phase on
# dense 1600 px packings, the radius bias against blur, contrast, response and JPEG on both
# cameras, and r_m against JPEG quality x chroma (bench/tracking_optics_bench.cpp).
optics="$build/bench/tracking_optics_bench"
if [ -x "$optics" ]; then
  "$optics" radius
  # The detector's defaults on the three cameras: radius bias, centre RMS, recall against blur
  # sigma 0.5-1.5 px and JPEG 95-70 (the table in bench/README.md).
  "$optics" defaults "$third"
  "$optics" phases
  # r_m at the last frame of a 10-frame hexagon sequence, both cameras, JPEG 95/85/70/50 with and
  # without 4:2:0, through the whole tracker (~8 min).
  "$optics" rm 10 21
else
  echo "($optics not built: configure with -DBIAX_BUILD_BENCH=ON for the optics tables)"
fi
