#!/usr/bin/env bash
# ThreadSanitizer on the tests whose code runs OpenMP parallel regions (the DEM's force and
# integration loops, tracking's per-frame and per-sticker loops, the synthetic camera's bands), with
# 2 and 4 threads. Not in CI:
# the TSan build and run take longer than CI's budget on 2 cores (see docs/development.md, CI).
#   bench/tsan_openmp.sh [gtest filter for dem] [gtest filter for tracking] [gtest filter for synthetic]
# Builds build-tsan/ (clang -fsanitize=thread -O1) once, without the biax binary: the tests that
# run it (*Cli*) are left out. OpenMP synchronisation is made visible to
# TSan by Archer (libarcher.so from libomp-14-dev, bash setup.sh --with-sanitizers); remaining
# suppressions, each with its reason, are in .ci/tsan.supp.
set -uo pipefail
cd "$(dirname "$0")/.."
dir=${BIAX_TSAN_DIR:-build-tsan}
dem_filter=${1:-Checkpoint.*:Periodic.*:Packing.DiskPacking*:ApiExample.*:Disks.*:Damping.*}
tracking_filter=${2:-Detect.*:Dots.*:FramePipelineTest.*:TrackEndToEnd.*:-*Cli*}
synthetic_filter=${3:-Render.*:-*Cli*}
archer=/usr/lib/llvm-14/lib/libarcher.so
[ -f "$archer" ] || { echo "tsan_openmp: $archer missing (bash setup.sh --with-sanitizers)" >&2; exit 1; }
if [ ! -f "$dir/CMakeCache.txt" ]; then
  tsan="-fsanitize=thread -fno-omit-frame-pointer"
  cmake -S . -B "$dir" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Tsan \
    -DCMAKE_CXX_FLAGS_TSAN="-O1 -gline-tables-only" -DCMAKE_CXX_FLAGS="$tsan" -DCMAKE_EXE_LINKER_FLAGS="$tsan" \
    -DCMAKE_SHARED_LINKER_FLAGS="$tsan" -DCMAKE_MODULE_LINKER_FLAGS="$tsan" \
    -DBIAX_BUILD_BENCH=OFF -DBIAX_BUILD_PYTHON=OFF >/dev/null || exit 1
fi
cmake --build "$dir" -j "${BIAX_TSAN_JOBS:-1}" --target biax_dem_tests biax_tracking_tests biax_synthetic_tests >/dev/null || exit 1
export OMP_TOOL_LIBRARIES=$archer
# ignore_noninstrumented_modules: libomp, OpenCV (TBB), GDAL, libjpeg are not built with TSan; their
# own accesses and locks are not checked (TSan itself asks for this with OpenMP).
export TSAN_OPTIONS="suppressions=$PWD/.ci/tsan.supp:ignore_noninstrumented_modules=1:halt_on_error=0:second_deadlock_stack=1:history_size=4"
if [ -x /usr/lib/llvm-14/bin/llvm-symbolizer ]; then export TSAN_OPTIONS="$TSAN_OPTIONS:external_symbolizer_path=/usr/lib/llvm-14/bin/llvm-symbolizer"; fi
status=0
for threads in 2 4; do
  for run in "dem:$dem_filter" "tracking:$tracking_filter" "synthetic:$synthetic_filter"; do
    module=${run%%:*}
    filter=${run#*:}
    log="$dir/tsan_${module}_${threads}.log"
    start=$(date +%s)
    OMP_NUM_THREADS=$threads "$dir/tests/biax_${module}_tests" --gtest_filter="$filter" --gtest_brief=1 >"$log" 2>&1
    rc=$?
    races=$(grep -c "WARNING: ThreadSanitizer" "$log")
    echo "tsan: $module, $threads threads: exit $rc, $races ThreadSanitizer warnings, $(( $(date +%s) - start )) s ($log)"
    [ $rc = 0 ] && [ "$races" = 0 ] || status=1
  done
done
exit $status
