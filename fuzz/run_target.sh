#!/usr/bin/env bash
# One fuzz target for BIAX_FUZZ_SECONDS (default 12) from its seeds (fuzz/corpus/<name>, read
# only) plus what it finds this run (WORK/corpus, not kept); a finding's input goes to
# WORK/artifacts/. Registered with ctest by fuzz/CMakeLists.txt (label fuzz); .ci/sanitizers runs
# them. Exit status: the fuzzer's (non-zero on a finding).
#   fuzz/run_target.sh BINARY NAME WORK
set -euo pipefail
binary=${1:?usage: run_target.sh BINARY NAME WORK}
name=${2:?usage: run_target.sh BINARY NAME WORK}
work=${3:?usage: run_target.sh BINARY NAME WORK}
seconds=${BIAX_FUZZ_SECONDS:-12}
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"
mkdir -p "$work/corpus" "$work/artifacts"
status=0
"$binary" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$work/artifacts/" "$work/corpus" "$here/corpus/$name" >"$work/fuzz.log" 2>&1 || status=$?
if [ "$status" = 0 ]; then
  echo "fuzz $name: $(grep -E '^stat::number_of_executed_units' "$work/fuzz.log" | awk '{print $2}') runs," \
    "$(grep -E '^stat::average_exec_per_sec' "$work/fuzz.log" | awk '{print $2}') exec/s, no finding"
else
  echo "FINDING in fuzz target $name (input in $work/artifacts/, log $work/fuzz.log):"
  grep -E "FINDING|ERROR|runtime error|SUMMARY" "$work/fuzz.log" | head -5
fi
exit "$status"
