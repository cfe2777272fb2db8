#!/usr/bin/env bash
# Measures activelight-agent against the issue's targets: CPU (percent of one
# core) and resident memory of the agent process, bundle rate, frames dropped
# or skipped, and capture-to-send / capture-to-receive latency on loopback,
# streaming to one console. Clips are rendered by activelight-sim from the
# demo scenario at 320x240/5 fps and 640x480/30 fps, then replayed by the
# agent at their frame rate (as a camera would deliver them).
#
# Usage: bench/agent/run_agent_bench.sh [BUILD_DIR] [SECONDS]
#   BUILD_DIR defaults to build/release; SECONDS (default 20) per case.
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build/release}"
seconds="${2:-20}"
bin="$build/bin"
for t in activelight-agent activelight-agent-bench-client activelight-sim; do
  if [ ! -x "$bin/$t" ]; then
    echo "bench: $bin/$t missing; build it: cmake --build $build --target $t" >&2
    exit 1
  fi
done
work="$(mktemp -d /tmp/activelight-agent-bench-XXXXXX)"
agent_pid=""
cleanup() {
  if [ -n "$agent_pid" ]; then kill "$agent_pid" 2>/dev/null || true; wait "$agent_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

clk_tck="$(getconf CLK_TCK)"
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat"; }
rss_kb() { awk '/VmRSS/ {print $2}' "/proc/$1/status"; }

run_case() {
  local name="$1" res="$2" fps="$3"
  local duration=$((seconds + 15))
  sed -e "s/^name: .*/name: bench-$name/" -e "s/resolution: .*/resolution: $res/" -e "s/fps: .*/fps: $fps/" \
      resources/scenarios/demo.yaml > "$work/$name.yaml"
  printf 'duration_s: %s\n' "$duration" >> "$work/$name.yaml"
  "$bin/activelight-sim" render "$work/$name.yaml" "$work/clip-$name" > /dev/null
  "$bin/activelight-agent" --source "$work/clip-$name" --no-auth --listen 127.0.0.1:0 \
      --serial none --log-level warn 2> "$work/agent-$name.log" &
  agent_pid=$!
  local port=""
  for _ in $(seq 200); do
    port="$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$work/agent-$name.log")"
    [ -n "$port" ] && break
    sleep 0.05
  done
  "$bin/activelight-agent-bench-client" --port "$port" --seconds "$seconds" --warmup 4 > "$work/client-$name.txt" &
  local client=$!
  sleep 4
  local t0 c0 t1 c1 rss max_rss=0
  t0="$(date +%s.%N)"; c0="$(cpu_ticks "$agent_pid")"
  for _ in $(seq "$seconds"); do
    sleep 1
    rss="$(rss_kb "$agent_pid")"
    [ "$rss" -gt "$max_rss" ] && max_rss="$rss"
  done
  t1="$(date +%s.%N)"; c1="$(cpu_ticks "$agent_pid")"
  wait "$client"
  kill "$agent_pid"; wait "$agent_pid" 2>/dev/null || true; agent_pid=""
  local cpu
  cpu="$(awk -v c0="$c0" -v c1="$c1" -v t0="$t0" -v t1="$t1" -v hz="$clk_tck" \
        'BEGIN {printf "%.2f", 100 * (c1 - c0) / hz / (t1 - t0)}')"
  printf '%-16s agent_cpu_percent=%s max_rss_mb=%.1f %s\n' "$res@${fps}fps" "$cpu" \
      "$(awk -v k="$max_rss" 'BEGIN {print k / 1024}')" "$(cat "$work/client-$name.txt")"
}

echo "activelight-agent benchmark ($(nproc) cores, ${seconds}s per case, lattice detector, one console)"
run_case small 320x240 5
run_case large 640x480 30
