#!/usr/bin/env bash
# Whole-run throughput of `biax track` against decoding the same frames alone (the floor), both
# on the same number of workers. Prints the median of RUNS runs of each, frames/s and the ratio
# (issue 2 asks: whole run <= 2 x decode-only, >= 10 frames/s on 2048 x 2048 JPEG frames).
#
#   bench/track_run.sh [FRAMES ...]      default: every sequence in sample_frames/ (disks, hexagons)
#   env: BIAX (binary, default build/biax), RUNS (3), THREADS (2), OUT (scratch dir)
#
# The whole run includes decoding, detection, dots, linking, rotations and writing every output
# (tables, overlays, figure). Timings on a machine shared with other jobs are noisy: repeat.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
BIAX="${BIAX:-$root/build/biax}"
RUNS="${RUNS:-3}"
THREADS="${THREADS:-2}"
OUT="${OUT:-$(mktemp -d /tmp/biax_track_run.XXXXXX)}"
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
print('  last run stages [s]: ' + ', '.join(f'{k} {v:.3f}' for k, v in s.items()))" 2>/dev/null || true
done
rm -rf "$OUT"
