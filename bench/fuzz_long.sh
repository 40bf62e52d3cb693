#!/usr/bin/env bash
# Runs every fuzz target (fuzz/) longer than CI does: bench/fuzz_long.sh [seconds per target, 600]
# [target ...]. Uses the sanitizer build of .ci/sanitizers (build-san/, or BIAX_SAN_DIR), building
# only the fuzz targets if needed. The corpus each run grows is kept in build-san/fuzz-long/<target>
# (seeds from fuzz/corpus/<target>), so runs add up; crashes go to build-san/fuzz-long/<target>-artifacts/.
# Prints executions per second and any finding per target. After a finding: fix it, add the input
# to fuzz/corpus/<target>/ and a regression test (tests/<module>/fuzz_regression_test.cpp).
set -uo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
shift || true
dir=${BIAX_SAN_DIR:-build-san}
targets=${*:-$(sed -n 's/^set(BIAX_FUZZ_TARGETS \(.*\))$/\1/p' fuzz/CMakeLists.txt)}
.ci/san_configure "$dir" || exit 1
# shellcheck disable=SC2086
cmake --build "$dir" -j "${BIAX_SAN_JOBS:-1}" --target $(for t in $targets; do echo "biax_fuzz_$t"; done) >/dev/null || exit 1
export ASAN_OPTIONS="detect_leaks=1" UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$PWD/.ci/ubsan.supp"
if [ -x /usr/lib/llvm-14/bin/llvm-symbolizer ]; then export ASAN_SYMBOLIZER_PATH=/usr/lib/llvm-14/bin/llvm-symbolizer; fi
status=0
printf '%-11s %8s %10s %8s  %s\n' target seconds runs exec/s result
for t in $targets; do
  work="$dir/fuzz-long/$t"
  mkdir -p "$work" "$work-artifacts"
  log="$dir/fuzz-long/$t.log"
  "$dir/fuzz/biax_fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$work-artifacts/" "$work" "fuzz/corpus/$t" >"$log" 2>&1
  rc=$?
  runs=$(awk '/^stat::number_of_executed_units/ {print $2}' "$log")
  rate=$(awk '/^stat::average_exec_per_sec/ {print $2}' "$log")
  if [ $rc = 0 ]; then result="no finding (corpus $(ls "$work" | wc -l) inputs)"; else
    result="FINDING, see $log and $work-artifacts/: $(grep -m1 -E 'FINDING|ERROR|runtime error' "$log")"
    status=1
  fi
  printf '%-11s %8s %10s %8s  %s\n' "$t" "$seconds" "${runs:-?}" "${rate:-?}" "$result"
done
exit $status
