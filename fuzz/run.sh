#!/usr/bin/env bash
# Runs libFuzzer harnesses one after another (the build machine has 2 cores):
#   fuzz/run.sh BUILD_DIR RUNS MAX_SECONDS HARNESS...
# Each harness starts from its checked-in seed corpus (fuzz/corpus/NAME, read
# only) plus a work corpus in $FUZZ_WORK (default /dev/shm/activelight-fuzz/NAME)
# that keeps what the fuzzer found. A crash leaves crash-* / leak-* files in
# $FUZZ_WORK/artifacts and makes the script exit non-zero. Logs: $FUZZ_LOGS/NAME.log
# ($FUZZ_LOGS defaults to $FUZZ_WORK).
# Each harness gets its own -max_len (see max_len below; FUZZ_MAX_LEN overrides
# it for every harness). MAX_SECONDS 0 means no time limit.
set -euo pipefail

# Longest input libFuzzer generates per harness. Without -max_len libFuzzer
# takes the largest seed (at least 4096 bytes). The MERLIN parser never holds
# more than one 56-byte packet, so 512 bytes (nine packets, garbage between
# them) reach every parser state; clip_meta's 60 KB deep-nesting seed would
# otherwise raise its limit to 60 KB although readMeta rejects nesting beyond
# 64 levels (about 130 bytes). Text formats keep 4096 bytes: room for every
# key of a file at once.
max_len() {
  case $1 in
    merlin) echo 512 ;;
    *) echo 4096 ;;
  esac
}

# AddressSanitizer keeps freed memory in a quarantine (256 MB by default) to
# catch use-after-free. Inputs are at most a few KB, so what one execution
# frees is small against 16 MB and a use-after-free within an execution, or of
# the executions just before, is still caught; the default made every harness
# fault in 250 MB of fresh pages, quadrupled resident memory (clip_labels
# 483 -> 98 MB, clip_meta 493 -> 114 MB) and cost 1.4x (clip_labels) and 1.6x
# (clip_meta) the CPU per execution.
# Set ASAN_OPTIONS to override.
export ASAN_OPTIONS=${ASAN_OPTIONS:-quarantine_size_mb=16}

if [ $# -lt 4 ]; then
  echo "usage: $0 BUILD_DIR RUNS MAX_SECONDS HARNESS..." >&2
  exit 2
fi
build=$1 runs=$2 seconds=$3
shift 3
src=$(cd "$(dirname "$0")" && pwd)
work=${FUZZ_WORK:-/dev/shm/activelight-fuzz}
logs=${FUZZ_LOGS:-$work}
mkdir -p "$work/artifacts" "$logs"
status=0
for harness in "$@"; do
  bin="$build/bin/activelight-fuzz-$harness"
  [ -x "$bin" ] || { echo "$0: $bin not built" >&2; exit 2; }
  mkdir -p "$work/$harness"
  len=${FUZZ_MAX_LEN:-$(max_len "$harness")}
  echo "== $harness: ASAN_OPTIONS=$ASAN_OPTIONS $bin -runs=$runs -max_total_time=$seconds -max_len=$len"
  start=$(date +%s)
  # Wall, user and system seconds of the run (the machine may be shared).
  TIMEFORMAT="== $harness: real %R s, user %U s, sys %S s"
  if ! time "$bin" -runs="$runs" -max_total_time="$seconds" -max_len="$len" -print_final_stats=1 \
      -artifact_prefix="$work/artifacts/$harness-" \
      "$work/$harness" "$src/corpus/$harness" > "$logs/$harness.log" 2>&1; then
    echo "== $harness: FAILED (see $logs/$harness.log)"
    status=1
  fi
  grep -E '^(Done|stat::number_of_executed_units|stat::average_exec_per_sec|stat::peak_rss_mb)' \
    "$logs/$harness.log" || true
  grep -E '^#[0-9]+' "$logs/$harness.log" | tail -n 1 || true
  echo "== $harness: corpus $(find "$work/$harness" -type f | wc -l) files, $(( $(date +%s) - start )) s"
done
exit $status
