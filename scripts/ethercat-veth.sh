#!/usr/bin/env bash
# Runs a command against simulated EtherCAT slaves on a real network
# interface, without a rig and without touching the machine's network: in a
# private network namespace (unshare -n) it creates a veth pair ecm0 <-> ecs0,
# serves N simulated slaves on ecs0 (`gearshift ethercat slaves`), or the
# simulated rig (`gearshift rig ecs0 ARGS`, with --rig), runs the command
# (which talks to the bus on ecm0), stops the slaves and exits with the
# command's status. Needs root (or CAP_SYS_ADMIN and CAP_NET_RAW).
#
# Usage: scripts/ethercat-veth.sh [--count N] [--inject SPEC]... [--capture FILE]
#            [--rig "ARGS" [--rig-log FILE]] [--gearshift BINARY] -- COMMAND [ARGS...]
#   e.g.  scripts/ethercat-veth.sh --count 2 -- build/bin/gearshift ethercat scan ecm0
#         scripts/ethercat-veth.sh --rig "--grip firm --gearbox c635" -- COMMAND
#   --capture FILE  records every frame on ecm0 with tshark (pcap) while the command runs
#   --rig "ARGS"    serves the simulated rig (two AKDs, docs/rig.md) instead of the
#                   generic slaves, with ARGS (split at blanks) after `gearshift rig ecs0`
#   --rig-log FILE  the rig's output, its summary at the end included (default: discarded)
set -euo pipefail

count=2
injects=()
capture=""
rig=""
rig_given=0
rig_log=""
gearshift="build/bin/gearshift"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --count) count="$2"; shift 2 ;;
    --inject) injects+=(--inject "$2"); shift 2 ;;
    --capture) capture="$2"; shift 2 ;;
    --rig) rig="$2"; rig_given=1; shift 2 ;;
    --rig-log) rig_log="$2"; shift 2 ;;
    --gearshift) gearshift="$2"; shift 2 ;;
    --) shift; break ;;
    *) echo "ethercat-veth: unknown option '$1' (usage: see the script's header)" >&2; exit 2 ;;
  esac
done
if [[ $# -eq 0 ]]; then
  echo "ethercat-veth: no command given after --" >&2
  exit 2
fi
if [[ "$rig_given" == 1 && ${#injects[@]} -gt 0 ]]; then
  echo "ethercat-veth: --inject is for the generic slaves; the rig takes --fault in --rig \"ARGS\"" >&2
  exit 2
fi
if [[ -n "$rig_log" && "$rig_given" != 1 ]]; then
  echo "ethercat-veth: --rig-log needs --rig" >&2
  exit 2
fi

# Re-enter in a private network namespace: the veth pair and every frame stay in it.
if [[ "${GEARSHIFT_IN_NETNS:-}" != 1 ]]; then
  if ! command -v unshare >/dev/null 2>&1; then
    echo "ethercat-veth: unshare (util-linux) not found" >&2
    exit 2
  fi
  args=(--count "$count" --gearshift "$gearshift")
  for ((i = 0; i < ${#injects[@]}; i += 2)); do args+=(--inject "${injects[i + 1]}"); done
  [[ -n "$capture" ]] && args+=(--capture "$capture")
  [[ "$rig_given" == 1 ]] && args+=(--rig "$rig")
  [[ -n "$rig_log" ]] && args+=(--rig-log "$rig_log")
  GEARSHIFT_IN_NETNS=1 exec unshare -n -- "$0" "${args[@]}" -- "$@"
fi

ip link set lo up
# No IPv6 on the pair (neighbour discovery would chatter on it): every frame
# on ecm0 is then an EtherCAT frame, which the capture's check counts on.
sysctl -qw net.ipv6.conf.default.disable_ipv6=1 2>/dev/null || true
ip link add ecm0 type veth peer name ecs0
ip link set ecm0 up
ip link set ecs0 up
# A new veth pair's carrier comes up asynchronously: wait until both ends are
# running (operational state UP, what the transport's IFF_RUNNING check sees;
# at most 2 s). Asked of `ip`, not of /sys/class/net: without a mount
# namespace of its own, /sys still shows the host's interfaces.
# The queue discipline is attached just after: until then ("qdisc noop") a
# sent frame is dropped without an error, so wait for it as well.
link_running() {
  local shown
  shown=$(ip -o link show "$1" 2>/dev/null)
  [[ "$shown" == *" state UP "* && "$shown" != *"qdisc noop"* ]]
}
for _ in $(seq 200); do
  link_running ecm0 && link_running ecs0 && break
  sleep 0.01
done

work=$(mktemp -d)
slaves_pid=""
capture_pid=""
cleanup() {
  [[ -n "$capture_pid" ]] && kill -INT "$capture_pid" 2>/dev/null && wait "$capture_pid" 2>/dev/null || true
  [[ -n "$slaves_pid" ]] && kill -TERM "$slaves_pid" 2>/dev/null && wait "$slaves_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

# Waits until the output FILE of process PID holds TEXT (it has started),
# at most 10 s; else shows FILE and fails, naming WHAT did not start.
wait_for_start() {
  local pid=$1 file=$2 text=$3 what=$4 waited=0
  until grep -q "$text" "$file" 2>/dev/null; do
    if ! kill -0 "$pid" 2>/dev/null || ((++waited > 500)); then
      cat "$file" >&2
      echo "ethercat-veth: $what did not start within 10 s" >&2
      exit 1
    fi
    sleep 0.02
  done
}

# The capture starts first, so that it holds the whole command and the
# faults' times (counted from the start of serving) are not eaten by
# tshark's start-up. "Capturing on" means the capture filter is in place.
if [[ -n "$capture" ]]; then
  tshark -q -i ecm0 -f "ether proto 0x88a4" -F pcap -w "$capture" >"$work/tshark.out" 2>&1 &
  capture_pid=$!
  wait_for_start "$capture_pid" "$work/tshark.out" "Capturing on" "the capture"
fi

if [[ "$rig_given" == 1 ]]; then
  read -ra rig_args <<<"$rig"
  rig_out=${rig_log:-$work/slaves.out}
  "$gearshift" rig ecs0 "${rig_args[@]}" >"$rig_out" 2>&1 &
  slaves_pid=$!
  wait_for_start "$slaves_pid" "$rig_out" "serving" "the simulated rig"
else
  "$gearshift" ethercat slaves ecs0 --count "$count" "${injects[@]}" >"$work/slaves.out" 2>&1 &
  slaves_pid=$!
  wait_for_start "$slaves_pid" "$work/slaves.out" "serving" "the simulated slaves"
fi

# The frames ecm0 carried, from the namespace's own /proc/net/dev: "bytes
# packets", received plus sent.
ecm0_traffic() { awk '$1 == "ecm0:" { print $2 + $10, $3 + $11 }' /proc/net/dev; }

# A capture is complete once it holds every frame ecm0 carried: the kernel
# hands the capture its frames in blocks (up to a few hundred ms late), so
# stopping tshark at once would lose the last ones. Waits until the pcap
# file is as long as those frames make it (24-byte file header, a 16-byte
# header per frame, nothing truncated), at most 5 s, then stops tshark with
# SIGINT (it writes the file out) and checks its count.
finish_capture() {
  local bytes packets captured
  read -r bytes packets < <(ecm0_traffic)
  local want=$((24 + 16 * packets + bytes))
  for _ in $(seq 250); do
    (($(stat -c %s "$capture" 2>/dev/null || echo 0) >= want)) && break
    sleep 0.02
  done
  kill -INT "$capture_pid" 2>/dev/null || true
  wait "$capture_pid" 2>/dev/null || true
  capture_pid=""
  captured=$(sed -n 's/^\([0-9]*\) packets\{0,1\} captured.*/\1/p' "$work/tshark.out" | tail -n 1)
  if [[ -z "$captured" || "$captured" -lt "$packets" ]]; then
    cat "$work/tshark.out" >&2
    echo "ethercat-veth: the capture $capture holds ${captured:-no} of the $packets frames ecm0 carried" >&2
    return 1
  fi
}

status=0
"$@" || status=$?
if [[ -n "$capture" ]] && ! finish_capture && [[ "$status" == 0 ]]; then
  status=1
fi
exit "$status"
