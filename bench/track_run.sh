#!/usr/bin/env bash
# Whole-run throughput of `biax track` against decoding the same frames alone (the floor), both
# on the same number of workers. Prints the median of RUNS runs of each, frames/s and the ratio.
# Issue 15 asks >= 25 frames/s on 2048 x 2048 JPEG sequences of ~2600 rods on 2 cores.
#
#   bench/track_run.sh [FRAMES ...]      default: every sequence in sample_frames/ (disks, hexagons)
#   bench/track_run.sh --long N          renders an N-frame 2048 x 2048 disk sequence like the
#                                        samples (2645 rods, JPEG 80, noise 1.5, blur 0.8) and
#                                        measures it: the 10-frame samples weigh the fixed costs
#                                        (start, geometry, overlays, figure) ten times over
#   env: BIAX (binary, default build/biax), RUNS (3), THREADS (2), OUT (scratch dir)
#
# The whole run includes decoding, detection, dots, linking, rotations and writing every output
# (tables, overlays, figure); "frames" in the stages line is the frame stage's wall time alone.
# Timings on a machine shared with other jobs are noisy: repeat.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
BIAX="${BIAX:-$root/build/biax}"
RUNS="${RUNS:-3}"
THREADS="${THREADS:-2}"
OUT="${OUT:-$(mktemp -d /tmp/biax_track_run.XXXXXX)}"
if [ "${1:-}" = "--long" ]; then
  n_long="${2:?--long needs a frame count}"
  mkdir -p "$OUT"
  "$BIAX" -q render --out "$OUT/long_disks" --scenario disk --set seed=2026 --set scenario.frames="$n_long" \
    --set scenario.axial_strain_per_frame=0.0007 --set render.jpeg_quality=80 --set render.noise_sigma=1.5 \
    --set render.blur_sigma_px=0.8
  set -- "$OUT/long_disks"
fi
if [ "$#" -eq 0 ]; then set -- $(find "$root/sample_frames" -mindepth 1 -maxdepth 1 -type d | sort); fi

now() { date +%s.%N; }
median() { sort -g | awk '{ v[NR] = $1 } END { if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

for frames in "$@"; do
  [ -e "$frames" ] || { echo "track_run.sh: $frames: expected a folder of frames" >&2; exit 1; }
  loads=()
  [ -f "$frames/loads.csv" ] && loads=(--loads "$frames/loads.csv")
  n=$("$BIAX" -q -j "$THREADS" track "$frames" --decode-only | awk '{ print $2 }')
  decode=() whole=()
  for ((k = 0; k < RUNS; ++k)); do
    t0=$(now); "$BIAX" -q -j "$THREADS" track "$frames" --decode-only >/dev/null; t1=$(now)
    decode+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')")
    rm -rf "$OUT/run"
    t0=$(now); "$BIAX" -q -j "$THREADS" track "$frames" --out "$OUT/run" "${loads[@]}" >/dev/null; t1=$(now)
    whole+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')")
  done
  d=$(printf '%s\n' "${decode[@]}" | median)
  w=$(printf '%s\n' "${whole[@]}" | median)
  awk -v f="$frames" -v n="$n" -v d="$d" -v w="$w" -v r="$RUNS" -v j="$THREADS" 'BEGIN {
    printf "%s: %d frames, %d workers, median of %d runs\n", f, n, j, r
    printf "  decode only : %7.3f s  %7.2f frames/s\n", d, n / d
    printf "  whole run   : %7.3f s  %7.2f frames/s\n", w, n / w
    printf "  ratio whole / decode-only: %.2f\n", w / d }'
  [ -f "$OUT/run/summary.json" ] && python3 -c "
import json,sys; s=json.load(open('$OUT/run/summary.json'))['seconds']
print('  last run stages [s]: ' + ', '.join(f'{k} {v:.3f}' for k, v in s.items()))
n = json.load(open('$OUT/run/summary.json')).get('frames', 0)
if n and s.get('frames_wall'): print(f'  frame stage alone: {n / s[\"frames_wall\"]:.2f} frames/s')" 2>/dev/null || true
done
rm -rf "$OUT"
