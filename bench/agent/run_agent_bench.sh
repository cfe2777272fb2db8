#!/usr/bin/env bash
# Measures activelight-agent against the issue's targets: CPU (percent of one
# core) and resident memory of the agent process, bundle rate, frames dropped
# or skipped, and capture-to-send / capture-to-receive latency on loopback,
# streaming to one console. Clips are rendered by activelight-sim from the
# demo scenario at 320x240/5 fps and 640x480/30 fps, then replayed by the
# agent at their frame rate (as a camera would deliver them).
#
# Two reference cases show what the machine itself adds (it is shared): the
# agent with no camera frames and no console ("idle": timers, event loop),
# and the 320x240 clip with no console ("unwatched": no JPEG encoding for
# the live view). The load average is printed with every case.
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

# The bench client speaks plaintext on loopback; agents with TLS need it said.
plain=()
if "$bin/activelight-agent" --help 2>/dev/null | grep -q -- '--insecure-plaintext'; then
  plain=(--insecure-plaintext)
fi

clk_tck="$(getconf CLK_TCK)"
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat"; }
# Context switches of all the agent's threads: each is a wake-up (timer,
# frame, socket), which costs far more than its instructions on a VM.
ctx_switches() { cat /proc/"$1"/task/*/status 2>/dev/null | awk '/^(non)?voluntary_ctxt_switches:/ {n += $2} END {print n + 0}'; }
status_kb() { awk -v k="$2:" '$1 == k {print $2}' "/proc/$1/status"; }

render_clip() {
  local name="$1" res="$2" fps="$3"
  sed -e "s/^name: .*/name: bench-$name/" -e "s/resolution: .*/resolution: $res/" -e "s/fps: .*/fps: $fps/" \
      resources/scenarios/demo.yaml > "$work/$name.yaml"
  printf 'duration_s: %s\n' "$((seconds + 15))" >> "$work/$name.yaml"
  "$bin/activelight-sim" render "$work/$name.yaml" "$work/clip-$name" > /dev/null
}

# run_case LABEL SOURCE WITH_CONSOLE
run_case() {
  local label="$1" source="$2" console="$3"
  "$bin/activelight-agent" --source "$source" --no-auth "${plain[@]}" --listen 127.0.0.1:0 \
      --serial none --log-level error 2> "$work/agent.log" &
  agent_pid=$!
  local port=""
  for _ in $(seq 200); do
    port="$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$work/agent.log")"
    [ -n "$port" ] && break
    sleep 0.05
  done
  local client=""
  if [ "$console" = yes ]; then
    "$bin/activelight-agent-bench-client" --port "$port" --seconds "$seconds" --warmup 4 > "$work/client.txt" &
    client=$!
  else
    echo "(no console)" > "$work/client.txt"
  fi
  sleep 4
  local t0 c0 w0 t1 c1 w1 rss max_rss=0 load0 load1
  load0="$(cut -d' ' -f1 /proc/loadavg)"
  t0="$(date +%s.%N)"; c0="$(cpu_ticks "$agent_pid")"; w0="$(ctx_switches "$agent_pid")"
  for _ in $(seq "$seconds"); do
    sleep 1
    rss="$(status_kb "$agent_pid" VmRSS)"
    [ "$rss" -gt "$max_rss" ] && max_rss="$rss"
  done
  t1="$(date +%s.%N)"; c1="$(cpu_ticks "$agent_pid")"; w1="$(ctx_switches "$agent_pid")"
  load1="$(cut -d' ' -f1 /proc/loadavg)"
  local anon file
  anon="$(status_kb "$agent_pid" RssAnon)"; file="$(status_kb "$agent_pid" RssFile)"
  if [ -n "$client" ]; then wait "$client"; fi
  kill "$agent_pid"; wait "$agent_pid" 2>/dev/null || true; agent_pid=""
  local cpu wakeups
  cpu="$(awk -v c0="$c0" -v c1="$c1" -v t0="$t0" -v t1="$t1" -v hz="$clk_tck" \
        'BEGIN {printf "%.2f", 100 * (c1 - c0) / hz / (t1 - t0)}')"
  wakeups="$(awk -v w0="$w0" -v w1="$w1" -v t0="$t0" -v t1="$t1" 'BEGIN {printf "%.0f", (w1 - w0) / (t1 - t0)}')"
  printf '%-22s agent_cpu_percent=%s ctx_switches_per_s=%s max_rss_mb=%.1f (anon %.1f, files %.1f) load=%s..%s %s\n' \
      "$label" "$cpu" "$wakeups" \
      "$(awk -v k="$max_rss" 'BEGIN {print k / 1024}')" "$(awk -v k="$anon" 'BEGIN {print k / 1024}')" \
      "$(awk -v k="$file" 'BEGIN {print k / 1024}')" "$load0" "$load1" "$(cat "$work/client.txt")"
}

echo "activelight-agent benchmark ($(nproc) cores, ${seconds}s per case, lattice detector)"
render_clip small 320x240 5
render_clip large 640x480 30
# A camera URL nobody answers: the agent runs with no frames (backoff only).
run_case "idle (no frames)" "http://127.0.0.1:9/axis-cgi/mjpg/video.cgi" no
run_case "320x240@5fps unwatched" "$work/clip-small" no
run_case "320x240@5fps" "$work/clip-small" yes
run_case "640x480@30fps" "$work/clip-large" yes
