#!/usr/bin/env bash
# Control-loop timing of `gearshift serve` alone, then with the dashboard open
# in headless Chromium polling it at the page's own rate, then with the
# dashboard open and the session recorded (serve --log: every cycle to a
# telemetry log; docs/dashboard.md).
# Each run: DURATION seconds at SCHED_FIFO PRIORITY (when the process may),
# the cycle timing from `serve --summary-json`; REPEAT triples of runs, in
# turn, and the median of each figure over them (a VM's tails vary from run
# to run by more than the effect measured). The dashboard passes when the
# tick duration's p50 and mean and the wake-up latency's p50 and p99 are
# within 10 % of the runs without it, or within one bin (1 us) of the timing
# histograms, their resolution; the recording likewise against the runs with
# the dashboard alone, and its log must hold every cycle.
#
#   scripts/bench-dashboard.sh [path/to/gearshift]
set -euo pipefail
cli=${1:-build/bin/gearshift}
duration=${DURATION:-10}
priority=${PRIORITY:-80}
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The control thread gets the last CPU to itself (serve --cpu keeps the
# process's other threads off it); the browser runs on the others, as it
# would on a real-time machine with an isolated control core.
cpus=$(nproc)
if (( cpus < 2 )); then
  echo "bench-dashboard: needs at least 2 CPUs (one for the control thread)" >&2
  exit 1
fi
control_cpu=$((cpus - 1))
client_cpus="0-$((cpus - 2))"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# shellcheck source=scripts/serve-bench-lib.sh
source "$root/scripts/serve-bench-lib.sh"

run() {  # name, with-browser (yes/no), serve's extra arguments...
  local name=$1 browser=$2
  start_serve "$name" "${@:3}"
  local pid=$serve_pid url=$serve_url
  if [[ "$browser" == yes ]]; then
    # Leave a second for the page to load inside the run, and stop before it ends.
    taskset -c "$client_cpus" node "$root/tests/browser/lib/hold_dashboard_open.mjs" "$url" "$((duration - 2))" \
      >"$work/client.json"
  fi
  wait "$pid"
}

repeat=${REPEAT:-3}
for i in $(seq "$repeat"); do
  run "alone-$i" no
  run "dashboard-$i" yes
  mv "$work/client.json" "$work/client-$i.json"
  run "recording-$i" yes --log "$work/recording-$i.csv"
done

node - "$work" "$repeat" <<'JS'
const fs = require('fs');
const [dir, repeatText] = process.argv.slice(2);
const repeat = Number(repeatText);
const load = (name) => JSON.parse(fs.readFileSync(`${dir}/${name}.json`, 'utf8'));
const runs = (kind) => Array.from({ length: repeat }, (_, i) => load(`${kind}-${i + 1}`));
const median = (values) => {
  const v = [...values].sort((a, b) => a - b);
  const m = Math.floor(v.length / 2);
  return v.length % 2 ? v[m] : (v[m - 1] + v[m]) / 2;
};
const alones = runs('alone');
const dashes = runs('dashboard');
const recs = runs('recording');
// Each recording: every cycle the loop ran, and the row of its stop.
const logRows = Array.from({ length: repeat }, (_, i) =>
  fs.readFileSync(`${dir}/recording-${i + 1}.csv`, 'utf8').split('\n')
    .filter((l) => l && !l.startsWith('#')).length - 1);
const clients = runs('client');
const alone = alones[0];
const client = { seconds: clients.reduce((s, c) => s + c.seconds, 0),
  state_requests: clients.reduce((s, c) => s + c.state_requests, 0),
  trace_requests: clients.reduce((s, c) => s + c.trace_requests, 0) };
client.state_rate_hz = client.state_requests / client.seconds;
const rows = [
  ['tick duration p50', (r) => r.timing.tick_duration.p50_us, true],
  ['tick duration mean', (r) => r.timing.tick_duration.mean_us, true],
  ['tick duration p99', (r) => r.timing.tick_duration.p99_us, false],
  ['wake-up latency p50', (r) => r.timing.wakeup_latency.p50_us, true],
  ['wake-up latency p99', (r) => r.timing.wakeup_latency.p99_us, true],
  ['wake-up latency max', (r) => r.timing.wakeup_latency.max_us, false],
];
console.log(`control thread: ${alone.realtime_description}`);
console.log(`${repeat} rounds of three ${alone.time_s.toFixed(0)} s runs (alone, dashboard, dashboard and recording), medians over the rounds`);
console.log(`client: the dashboard in headless Chromium, ${client.state_requests} state and ` +
  `${client.trace_requests} trace requests in ${client.seconds} s ` +
  `(${client.state_rate_hz.toFixed(1)} Hz)`);
console.log('figure [us]            alone   dashboard   ratio   recording   ratio   judged');
let pass = true;
let recordingPass = true;
const close = (x, base) => x <= base * 1.10 || x <= base + 1.0;
for (const [name, get, judged] of rows) {
  const a = median(alones.map(get));
  const d = median(dashes.map(get));
  const r = median(recs.map(get));
  const within = close(d, a);
  const recordingWithin = close(r, d);
  if (judged && !within) pass = false;
  if (judged && !recordingWithin) recordingPass = false;
  const verdict = !judged ? '' : `${within ? 'within 10 %' : 'OUTSIDE 10 %'}, ` +
    `${recordingWithin ? 'within 10 %' : 'OUTSIDE 10 %'}`;
  console.log(`${name.padEnd(22)} ${a.toFixed(1).padStart(6)}  ${d.toFixed(1).padStart(9)}  ` +
    `${(d / a).toFixed(2).padStart(6)}  ${r.toFixed(1).padStart(10)}  ${(r / d).toFixed(2).padStart(6)}   ${verdict}`);
}
const sum = (list, get) => list.reduce((s, r) => s + get(r), 0);
console.log(`overruns: alone ${sum(alones, (r) => r.overruns)}, with the dashboard ` +
  `${sum(dashes, (r) => r.overruns)} (of ${sum(alones, (r) => r.ticks)} and ` +
  `${sum(dashes, (r) => r.ticks)} cycles)`);
console.log(`overruns with the dashboard and a recording: ${sum(recs, (r) => r.overruns)} ` +
  `(of ${sum(recs, (r) => r.ticks)} cycles)`);
const everyCycle = recs.every((r, i) => logRows[i] === r.ticks + 1);
console.log(`recordings: ${logRows.join(', ')} rows for ${recs.map((r) => r.ticks).join(', ')} ` +
  `cycles (every cycle and the stop's row: ${everyCycle ? 'yes' : 'NO'})`);
console.log(pass ? 'dashboard: control timing within 10 %' : 'dashboard: control timing NOT within 10 %');
console.log(recordingPass && everyCycle ? 'recording: control timing within 10 % of the dashboard alone, every cycle logged'
  : 'recording: NOT within 10 % or cycles missing');
process.exit(pass && recordingPass && everyCycle ? 0 : 1);
JS
