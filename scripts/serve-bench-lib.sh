# Shared by the benchmarks that time `gearshift serve` (scripts/bench-dashboard.sh,
# scripts/bench-slowloris.sh): sourced, not run. Expects cli, duration,
# priority, control_cpu and work to be set.

# start_serve NAME [ARGS...]: starts `serve` (with ARGS added) for DURATION seconds in the background
# (SCHED_FIFO PRIORITY when the process may, the control thread alone on
# CONTROL_CPU, its summary in $work/NAME.json, token "bench") and waits for
# its address line; sets serve_pid and serve_url. Ends the script when serve
# does not start. These runs measure timing: a stall of the machine shows in
# the wake-up latency's maximum instead of latching control_stall (which
# would stop the rendering for the rest of the run), and any fault dump
# stays in $work.
start_serve() {
  local name=$1
  "$cli" serve --port 0 --token bench --duration "$duration" --priority "$priority" \
    --summary-json "$work/$name.json" --cpu "$control_cpu" --stall-limit 0 \
    --fault-dump "$work/$name-fault.csv" "${@:2}" >"$work/$name.out" 2>"$work/$name.err" &
  serve_pid=$!
  serve_url=""
  for _ in $(seq 200); do
    serve_url=$(grep -o 'http://[^ ]*' "$work/$name.out" 2>/dev/null || true)
    [[ -n "$serve_url" ]] && return 0
    sleep 0.05
  done
  echo "$(basename "$0"): serve did not start:" >&2
  cat "$work/$name.err" >&2
  kill "$serve_pid" 2>/dev/null || true
  exit 1
}
