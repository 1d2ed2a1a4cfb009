#!/usr/bin/python3
"""How fast `gearshift serve` takes the torque away (docs/safety.md).

1. Stop: serve runs with eight HTTP clients that each opened a request and
   trickle one byte every 300 ms (never finishing it); SIGTERM; the time from
   the signal to the zero torque the control thread wrote, as serve measures
   it (its signal handler reads CLOCK_MONOTONIC, the control thread reads it
   again when it has written zero: --summary-json "stop"), and the time until
   the process has exited.
2. Stall: serve is stopped with SIGSTOP for STALL_MS, then continued. Its
   summary says on CLOCK_MONOTONIC when the control thread found the stall
   (first_stall_detected_monotonic_ns); this script reads the same clock
   just before it sends SIGCONT. Their difference is the detection time after
   the thread could run again; during the stall itself nothing in the
   process runs (docs/safety.md says what protects the hand meanwhile).

Each figure over RUNS runs (default 10), at SCHED_FIFO 80 on the last CPU
when the process may (root or CAP_SYS_NICE).

    scripts/bench-safety.py [path/to/gearshift]
"""
import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time

CLI = sys.argv[1] if len(sys.argv) > 1 else "build/bin/gearshift"
RUNS = int(os.environ.get("RUNS", "10"))
STALL_MS = int(os.environ.get("STALL_MS", "200"))
CONTROL_CPU = str(max(0, (os.cpu_count() or 1) - 1))


def start_serve(work, name):
    summary = os.path.join(work, name + ".json")
    out = open(os.path.join(work, name + ".out"), "w+")
    err = open(os.path.join(work, name + ".err"), "w+")
    proc = subprocess.Popen(
        [CLI, "serve", "--port", "0", "--summary-json", summary, "--fault-dump",
         os.path.join(work, name + "-dump.csv"), "--priority", "80", "--cpu", CONTROL_CPU],
        stdout=out, stderr=err)
    port = None
    give_up = time.monotonic() + 20
    while port is None and time.monotonic() < give_up:
        out.seek(0)
        for line in out.read().splitlines():
            if line.startswith("serve: http://"):
                port = int(line.split("//", 1)[1].split(":", 1)[1].split("/", 1)[0])
        time.sleep(0.02)
    if port is None:
        proc.kill()
        err.seek(0)
        sys.exit("bench-safety: serve did not start: " + err.read())
    return proc, port, summary


def stalled_clients(port, count):
    clients = []
    for _ in range(count):
        s = socket.create_connection(("127.0.0.1", port))
        s.sendall(b"POST /api/disable HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
        clients.append(s)
    return clients


def trickle(clients, running):
    while running.is_set():
        for s in clients:
            try:
                s.send(b"x")
            except OSError:
                pass
        time.sleep(0.3)


def summarize(name, values, unit, scale):
    values = sorted(v * scale for v in values)
    print(f"  {name}: median {statistics.median(values):.3f} {unit}, "
          f"min {values[0]:.3f}, max {values[-1]:.3f} ({len(values)} runs)")


def bench_stop(work):
    to_zero, to_exit = [], []
    for i in range(RUNS):
        proc, port, summary = start_serve(work, f"stop-{i}")
        time.sleep(1.0)  # past the soft start
        clients = stalled_clients(port, 8)
        running = threading.Event()
        running.set()
        thread = threading.Thread(target=trickle, args=(clients, running))
        thread.start()
        time.sleep(0.5)
        sent = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
        to_exit.append(time.monotonic() - sent)
        running.clear()
        thread.join()
        for s in clients:
            s.close()
        with open(summary) as f:
            to_zero.append(json.load(f)["stop"]["signal_to_zero_torque_s"])
    print("stop with eight stalled HTTP clients (SIGTERM):")
    summarize("signal to zero torque", to_zero, "ms", 1e3)
    summarize("signal to process exit", to_exit, "s", 1.0)


def bench_stall(work):
    detection, held = [], []
    earlier = 0  # runs with a stall of their own before the SIGSTOP (machine load)
    i = 0
    while len(detection) < RUNS:
        if earlier > RUNS:
            sys.exit("bench-safety: the machine stalls serve by itself too often to measure")
        i += 1
        proc, _, summary = start_serve(work, f"stall-{i}")
        time.sleep(1.0)
        proc.send_signal(signal.SIGSTOP)
        time.sleep(STALL_MS / 1000.0)
        resumed_ns = time.clock_gettime_ns(time.CLOCK_MONOTONIC)
        proc.send_signal(signal.SIGCONT)
        time.sleep(0.5)
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
        with open(summary) as f:
            s = json.load(f)
        if s["fault"] != "control_stall" or s["first_stall_detected_monotonic_ns"] == 0:
            sys.exit(f"bench-safety: run {i}: no stall latched (fault {s['fault']})")
        if s["first_stall_detected_monotonic_ns"] < resumed_ns:
            earlier += 1  # its first stall is not the one this run made: run again
            continue
        detection.append((s["first_stall_detected_monotonic_ns"] - resumed_ns) * 1e-9)
        held.append(s["timing"]["longest_stall_s"])
    print(f"stall: the process stopped for {STALL_MS} ms (SIGSTOP, SIGCONT):")
    if earlier:
        print(f"  ({earlier} more runs latched a stall of the machine's own before the SIGSTOP "
              "and were run again)")
    summarize("SIGCONT to control_stall latched (zero torque)", detection, "ms", 1e3)
    summarize("command held (the stall as the thread measured it)", held, "ms", 1e3)


def main():
    with tempfile.TemporaryDirectory() as work:
        bench_stop(work)
        bench_stall(work)


if __name__ == "__main__":
    main()
