#!/usr/bin/env bash
# Wake-up latency of gearshift's real-time control thread next to cyclictest
# (Debian rt-tests) under the same conditions: same rate, SCHED_FIFO priority,
# duration, one thread, memory locked if gearshift could lock it, no CPU
# pinning, no PM-QoS tuning (cyclictest --default-system, since gearshift
# does not write /dev/cpu_dma_latency). Prints p50 / p99 / p99.9 / max of
# both and their ratio. `make bench` runs it after the Google Benchmark suite.
#
# Percentiles of both come from 1 us histograms read the same way: the upper
# edge of the bin holding the sample of rank ceil(q * n), at most the maximum
# (docs/realtime.md).
#
# Usage: scripts/bench-latency.sh [GEARSHIFT_BINARY]
#   environment: RATE_HZ (1000), DURATION_S (10), PRIORITY (80)
set -euo pipefail

gearshift=${1:-build/bin/gearshift}
rate_hz=${RATE_HZ:-1000}
duration_s=${DURATION_S:-10}
priority=${PRIORITY:-80}
histogram_us=10000  # cyclictest's histogram range; beyond it only the maximum is known

if [[ ! -x "$gearshift" ]]; then
  echo "bench-latency: $gearshift not found: build first (make build)" >&2
  exit 1
fi
if ! command -v cyclictest >/dev/null 2>&1; then
  echo "bench-latency: cyclictest not found: install rt-tests (make deps)" >&2
  exit 1
fi
if (( 1000000 % rate_hz != 0 )); then
  echo "bench-latency: RATE_HZ=$rate_hz is not a whole number of microseconds per cycle" >&2
  exit 1
fi
interval_us=$((1000000 / rate_hz))

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "bench-latency: gearshift latency --rate $rate_hz --duration $duration_s --priority $priority"
"$gearshift" latency --rate "$rate_hz" --duration "$duration_s" --priority "$priority" --json \
  >"$work/gearshift.json"

# The JSON is gearshift's own (two-space indentation, one key per line).
json_number() {  # key, indentation
  awk -v key="\"$1\":" -v indent="$2" '
    index($0, indent key) == 1 { gsub(/[ ,]/, "", $2); print $2; exit }' FS=': ' \
    "$work/gearshift.json"
}
json_flag() {  # key anywhere: true or false
  grep -m1 -E "^ *\"$1\": " "$work/gearshift.json" | sed -E 's/.*: (true|false).*/\1/'
}
gs_p50=$(json_number p50_us "  ")
gs_p99=$(json_number p99_us "  ")
gs_p999=$(json_number p999_us "  ")
gs_max=$(json_number max_us "  ")
gs_samples=$(json_number samples "  ")
gs_overruns=$(json_number overruns "  ")
gs_fifo=$(json_flag sched_fifo)
gs_locked=$(json_flag memory_locked)

cyclictest_args=(--quiet --threads=1 --interval="$interval_us" --duration="$duration_s"
  --histogram="$histogram_us" --histfile="$work/cyclictest.hist" --default-system)
if [[ "$gs_fifo" == "true" ]]; then
  cyclictest_args+=(--policy=fifo --priority="$priority")
  scheduling="SCHED_FIFO priority $priority"
else
  echo "bench-latency: gearshift could not get SCHED_FIFO (no privileges): cyclictest runs at" \
    "normal priority too, so the comparison stays like for like"
  # No --priority: cyclictest would switch the policy back to SCHED_FIFO.
  cyclictest_args+=(--policy=other)
  scheduling="normal priority (no real-time privileges)"
fi
if [[ "$gs_locked" == "true" ]]; then
  cyclictest_args+=(--mlockall)
  scheduling+=", memory locked"
else
  scheduling+=", memory not locked"
fi

echo "bench-latency: cyclictest ${cyclictest_args[*]}"
have_cyclictest=true
if ! cyclictest "${cyclictest_args[@]}" >"$work/cyclictest.out" 2>&1; then
  have_cyclictest=false
  reason=$(grep -m1 -i -E 'unable|error|fail' "$work/cyclictest.out" || head -1 "$work/cyclictest.out")
  echo "bench-latency: cyclictest did not run: $reason"
  echo "bench-latency: (rt-tests' cyclictest needs the privilege to set SCHED_FIFO even at normal" \
    "priority; grant CAP_SYS_NICE or an rtprio limit for a cyclictest row)"
fi

# p50 p99 p99.9 max samples from cyclictest's histogram file (bins "us count",
# then "# Max Latencies: N" and "# Histogram Overflows: N").
cyclictest_figures() {
  awk '
    /^[0-9]+ [0-9]+$/ { bins[$1 + 0] = $2 + 0; total += $2; if ($1 + 0 > last) last = $1 + 0; next }
    /^# Max Latencies:/ { max = $4 + 0 }
    /^# Histogram Overflows:/ { overflow = $4 + 0 }
    function percentile(q,    rank, cumulative, i) {
      rank = q * n - 1e-9; rank = (rank == int(rank)) ? rank : int(rank) + 1
      if (rank < 1) rank = 1
      cumulative = 0
      for (i = 0; i <= last; i++) {
        cumulative += bins[i]
        if (cumulative >= rank) return (i + 1 < max) ? i + 1 : max
      }
      return max
    }
    END {
      n = total + overflow
      printf "%.1f %.1f %.1f %.1f %d\n", percentile(0.50), percentile(0.99), percentile(0.999), max, n
    }' "$work/cyclictest.hist"
}

ratio() {  # gearshift, cyclictest
  awk -v a="$1" -v b="$2" 'BEGIN { if (b > 0) printf "%.2f", a / b; else printf "n/a" }'
}

echo
echo "Wake-up latency at $rate_hz Hz ($interval_us us), $duration_s s, one thread, $scheduling;" \
  "kernel $(uname -r)"
printf '  %-30s %10s %10s %10s %10s %9s\n' "" "p50 [us]" "p99 [us]" "p99.9 [us]" "max [us]" "samples"
printf '  %-30s %10.1f %10.1f %10.1f %10.1f %9d\n' "gearshift latency" "$gs_p50" "$gs_p99" \
  "$gs_p999" "$gs_max" "$gs_samples"
if [[ "$have_cyclictest" == "true" ]]; then
  read -r ct_p50 ct_p99 ct_p999 ct_max ct_samples < <(cyclictest_figures)
  printf '  %-30s %10.1f %10.1f %10.1f %10.1f %9d\n' "cyclictest" "$ct_p50" "$ct_p99" \
    "$ct_p999" "$ct_max" "$ct_samples"
  printf '  %-30s %10s %10s %10s %10s\n' "ratio gearshift / cyclictest" \
    "$(ratio "$gs_p50" "$ct_p50")" "$(ratio "$gs_p99" "$ct_p99")" \
    "$(ratio "$gs_p999" "$ct_p999")" "$(ratio "$gs_max" "$ct_max")"
fi
echo "  gearshift overruns: $gs_overruns"
