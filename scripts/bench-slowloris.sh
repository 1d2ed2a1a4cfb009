#!/usr/bin/env bash
# POST /api/disable under a slowloris: `gearshift serve` with SLOW (64)
# clients that each hold a connection open by sending an unfinished request
# a byte every 200 ms (and open a new one whenever the server closes theirs).
# Three kinds of run, in turn, REPEAT rounds:
#   alone      no slow clients;
#   elsewhere  the same slow clients, sent to a listener of the script's own
#              instead of the server: what the clients themselves cost the
#              machine (on a real attack they are on another one);
#   slowloris  the slow clients at the server.
# In each, a client sends POST /api/disable on a new connection every 50 ms
# (then /api/enable, so the loop keeps rendering) and times each disable
# from connect() to the whole answer: p50, p99, max. The control loop's tick
# duration and wake-up latency come from `serve --summary-json`. Each run:
# DURATION seconds at SCHED_FIFO PRIORITY (when the process may), the control
# thread alone on the last CPU and the clients on the others; medians over
# the rounds. Passes when every disable was answered in every run, the
# disable p99 under the slowloris is within 10 ms of the one alone, and the
# tick duration's p50 and the wake-up latency's p50 and p99 under the
# slowloris are within 10 % (or 1 us, the histograms' bin) of the runs with
# the clients elsewhere: the server's own effect on the loop.
#
#   scripts/bench-slowloris.sh [path/to/gearshift]
set -euo pipefail
cli=${1:-build/bin/gearshift}
duration=${DURATION:-10}
priority=${PRIORITY:-80}
slow=${SLOW:-64}
repeat=${REPEAT:-3}
python=/usr/bin/python3
cpus=$(nproc)
if (( cpus < 2 )); then
  echo "bench-slowloris: needs at least 2 CPUs (one for the control thread)" >&2
  exit 1
fi
control_cpu=$((cpus - 1))
client_cpus="0-$((cpus - 2))"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# shellcheck source=scripts/serve-bench-lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/serve-bench-lib.sh"

# The clients: the disables (timed) and SLOW slow ones, at the server or at
# a listener of their own.
cat >"$work/clients.py" <<'PY'
import json, selectors, socket, sys, threading, time
from urllib.parse import urlsplit

url, seconds, slow_count, where, token = sys.argv[1:6]
seconds, slow_count = float(seconds), int(slow_count)
parts = urlsplit(url)
host, port = parts.hostname, parts.port
host_header = f"{host}:{port}"
stop = threading.Event()
reopened = 0

slow_port = port
if where == "elsewhere":
    # Takes the slow clients in and reads what they send, as the server
    # would, but never answers (and never closes them).
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(128)
    slow_port = listener.getsockname()[1]

    def take_them_in():
        selector = selectors.DefaultSelector()
        selector.register(listener, selectors.EVENT_READ)
        while not stop.is_set():
            for key, _ in selector.select(0.2):
                if key.fileobj is listener:
                    connection, _ = listener.accept()
                    selector.register(connection, selectors.EVENT_READ)
                elif not key.fileobj.recv(4096):
                    selector.unregister(key.fileobj)
                    key.fileobj.close()

    threading.Thread(target=take_them_in, daemon=True).start()

def slow_client():
    # One connection at a time, kept busy with a request that never ends;
    # a new one as soon as the server closes it (its 5 s deadline).
    global reopened
    while not stop.is_set():
        s = None
        try:
            s = socket.create_connection((host, slow_port), timeout=2)
            s.sendall(f"POST /api/disable HTTP/1.1\r\nHost: {host_header}\r\nX-".encode())
            while not stop.is_set():
                s.sendall(b"a")
                stop.wait(0.2)
        except OSError:
            if not stop.is_set():
                reopened += 1
        finally:
            if s is not None:
                s.close()

def post(path):
    body = b"{}"
    request = (f"POST {path} HTTP/1.1\r\nHost: {host_header}\r\nX-Gearshift-Token: {token}\r\n"
               f"Content-Type: application/json\r\nContent-Length: {len(body)}\r\n"
               "Connection: close\r\n\r\n").encode() + body
    started = time.perf_counter()
    s = socket.create_connection((host, port), timeout=5)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    try:
        s.sendall(request)
        answer = b""
        while True:
            chunk = s.recv(4096)
            if not chunk:
                break
            answer += chunk
    finally:
        s.close()
    elapsed = time.perf_counter() - started
    return answer.startswith(b"HTTP/1.1 200"), elapsed

threads = [threading.Thread(target=slow_client, daemon=True) for _ in range(slow_count)]
for t in threads:
    t.start()
time.sleep(1.0)  # the slow clients are in before the first disable
latencies, failures, attempts = [], 0, 0
end = time.perf_counter() + seconds
while time.perf_counter() < end:
    attempts += 1
    try:
        ok, elapsed = post("/api/disable")
        latencies.append(elapsed)
        failures += 0 if ok else 1
        post("/api/enable")
    except OSError:  # no answer within 5 s, or refused
        failures += 1
    time.sleep(0.05)
stop.set()
latencies.sort()
def pick(q):  # NaN when no disable was answered at all
    if not latencies:
        return float("nan")
    return latencies[min(len(latencies) - 1, int(q * len(latencies)))] * 1e3
print(json.dumps({"count": len(latencies), "attempts": attempts, "failures": failures,
                  "p50_ms": pick(0.5), "p99_ms": pick(0.99), "max_ms": pick(1.0),
                  "slow_clients": slow_count, "slow_reopened": reopened}))
PY

run() {  # name, slow client count, where they go (server or elsewhere)
  local name=$1 count=$2 where=$3
  start_serve "$name"
  # Start after the loop has settled, stop a second before the run ends.
  taskset -c "$client_cpus" "$python" "$work/clients.py" "$serve_url" "$((duration - 3))" \
    "$count" "$where" bench >"$work/$name.client.json"
  wait "$serve_pid"
}

for i in $(seq "$repeat"); do
  run "alone-$i" 0 server
  run "elsewhere-$i" "$slow" elsewhere
  run "slowloris-$i" "$slow" server
done

"$python" - "$work" "$repeat" "$slow" <<'PY'
import json, statistics, sys
work, repeat, slow = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
load = lambda name: json.load(open(f"{work}/{name}.json"))
def runs(kind):
    return [(load(f"{kind}-{i}"), load(f"{kind}-{i}.client")) for i in range(1, repeat + 1)]
alone, elsewhere, loris = runs("alone"), runs("elsewhere"), runs("slowloris")
med = lambda rows, get: statistics.median(get(r) for r in rows)
print(f"control thread: {alone[0][0]['realtime_description']}")
print(f"{repeat} rounds of three {alone[0][0]['time_s']:.0f} s runs, medians over the rounds; "
      f"{alone[0][1]['attempts']} POST /api/disable per run, each on a new connection")
print(f"{'figure':<26} {'alone':>9} {f'{slow} elsewhere':>12} {f'{slow} at server':>13}   judged")
passed = True
def row(name, get, judge=None):
    global passed
    a, e, s = med(alone, get), med(elsewhere, get), med(loris, get)
    verdict = ""
    if judge is not None:
        ok = judge(a, e, s)
        passed = passed and ok
        verdict = "ok" if ok else "OUTSIDE"
    print(f"{name:<26} {a:>9.2f} {e:>12.2f} {s:>13.2f}   {verdict}")
# The server's own effect: at the server against the same clients elsewhere.
within_10 = lambda a, e, s: s <= e * 1.10 or s <= e + 1.0
row("disable p50 [ms]", lambda r: r[1]["p50_ms"])
row("disable p99 [ms]", lambda r: r[1]["p99_ms"], lambda a, e, s: s <= a + 10.0)
row("disable max [ms]", lambda r: r[1]["max_ms"])
row("disables not answered", lambda r: r[1]["failures"],
    lambda a, e, s: a == 0 and e == 0 and s == 0)
row("tick duration p50 [us]", lambda r: r[0]["timing"]["tick_duration"]["p50_us"], within_10)
row("tick duration p99 [us]", lambda r: r[0]["timing"]["tick_duration"]["p99_us"])
row("wake-up latency p50 [us]", lambda r: r[0]["timing"]["wakeup_latency"]["p50_us"], within_10)
row("wake-up latency p99 [us]", lambda r: r[0]["timing"]["wakeup_latency"]["p99_us"], within_10)
row("wake-up latency max [us]", lambda r: r[0]["timing"]["wakeup_latency"]["max_us"])
row("overruns", lambda r: r[0]["overruns"])
worst = max(r[1]["max_ms"] for r in loris)
reopened = sum(r[1]["slow_reopened"] for r in loris)
print(f"slowest disable under the slowloris in any run: {worst:.2f} ms; the slow clients' "
      f"connections closed by the server (request deadline) and reopened: {reopened}")
print("slowloris: disable and control timing unaffected" if passed
      else "slowloris: NOT unaffected")
sys.exit(0 if passed else 1)
PY
