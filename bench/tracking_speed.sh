#!/usr/bin/env bash
# Stage medians of the image half on a 2048 x 2048 sample frame (~2645 stickers), on all cores
# and on one: decode-only JPEG/PNG (the floor), plain cv::HoughCircles (baseline), sticker image,
# candidates (blobs, blobs without Hough fallback, whole-frame HOUGH_GRADIENT / _ALT), refinement,
# detect_stickers, measure_dots, and decode+detect+dots.
# Usage: bench/tracking_speed.sh [build dir (default build)]
set -euo pipefail
build="${1:-$(cd "$(dirname "$0")/.." && pwd)/build}"
args=(--benchmark_repetitions=5 --benchmark_report_aggregates_only=true)
echo "== all cores (OMP_NUM_THREADS unset) =="
"$build/bench/tracking_bench" "${args[@]}" 2>/dev/null | grep -E "median"
echo "== one thread (OMP_NUM_THREADS=1; OpenCV's own pool still runs Hough/resize) =="
OMP_NUM_THREADS=1 "$build/bench/tracking_bench" "${args[@]}" --benchmark_filter='Decode|Gray|blobs|Refine|Detect|Dots' 2>/dev/null | grep -E "median"
