#!/usr/bin/env bash
# Runs libFuzzer harnesses one after another (the build machine has 2 cores):
#   fuzz/run.sh BUILD_DIR RUNS MAX_SECONDS HARNESS...
# Each harness starts from its checked-in seed corpus (fuzz/corpus/NAME, read
# only) plus a work corpus in $FUZZ_WORK (default /dev/shm/activelight-fuzz/NAME)
# that keeps what the fuzzer found. A crash leaves crash-* / leak-* files in
# $FUZZ_WORK/artifacts and makes the script exit non-zero. Logs: $FUZZ_WORK/NAME.log.
set -euo pipefail

if [ $# -lt 4 ]; then
  echo "usage: $0 BUILD_DIR RUNS MAX_SECONDS HARNESS..." >&2
  exit 2
fi
build=$1 runs=$2 seconds=$3
shift 3
src=$(cd "$(dirname "$0")" && pwd)
work=${FUZZ_WORK:-/dev/shm/activelight-fuzz}
mkdir -p "$work/artifacts"
status=0
for harness in "$@"; do
  bin="$build/bin/activelight-fuzz-$harness"
  [ -x "$bin" ] || { echo "$0: $bin not built" >&2; exit 2; }
  mkdir -p "$work/$harness"
  echo "== $harness: $bin -runs=$runs -max_total_time=$seconds"
  if ! "$bin" -runs="$runs" -max_total_time="$seconds" -print_final_stats=1 \
      -artifact_prefix="$work/artifacts/$harness-" \
      "$work/$harness" "$src/corpus/$harness" > "$work/$harness.log" 2>&1; then
    echo "== $harness: FAILED (see $work/$harness.log)"
    status=1
  fi
  grep -E '^(Done|stat::number_of_executed_units|stat::average_exec_per_sec|stat::peak_rss_mb)' \
    "$work/$harness.log" || true
done
exit $status
