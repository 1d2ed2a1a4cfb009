#!/usr/bin/env bash
# How long the long off-line commands take to stop on Ctrl-C: each is started
# on the shipped data, sent SIGINT once its progress bar shows it at work (or
# after a fixed delay for the commands without one), and timed from the
# signal to its exit. Prints per command the exit status (130 expected), the
# milliseconds and the last line on stderr ("gearshift: stopped by SIGINT:
# nothing written").
#
# Usage: scripts/measure-stop.sh [GEARSHIFT_BINARY]   (from the source directory)
set -uo pipefail

gearshift=${1:-build/bin/gearshift}
recordings=data/recordings
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# stop_after LABEL WAIT COMMAND...: WAIT is text the command's stderr must show, or seconds.
stop_after() {
  local label=$1 wait=$2
  shift 2
  rm -f "$work/err"
  "$@" >/dev/null 2>"$work/err" &
  local pid=$!
  if [[ $wait =~ ^[0-9.]+$ ]]; then
    sleep "$wait"
  else
    until [[ -f $work/err ]] && tr '\r' '\n' <"$work/err" | grep -q "$wait"; do sleep 0.005; done
  fi
  local start end status
  start=$(date +%s%N)
  kill -INT "$pid"
  wait "$pid"
  status=$?
  end=$(date +%s%N)
  printf '%-22s exit %3d after %7.1f ms  %s\n' "$label" "$status" \
    "$(awk -v ns=$((end - start)) 'BEGIN { print ns / 1e6 }')" "$(tr '\r' '\n' <"$work/err" | tail -1)"
}

stop_after extract "fitting gear" "$gearshift" extract "$recordings"/c635-{static,dynamic,crossgate}.csv \
  --pattern c635 -o "$work/profile.toml" --progress
stop_after validate "replaying" "$gearshift" validate --profile c635 --recording "$recordings/c635-static.csv" \
  --rendered "$work/rendered.csv" --progress
stop_after record "recording" "$gearshift" record --model c635 --maneuver dynamic:all --repetitions 100 \
  -o "$work/recording.csv" --progress
# A million points for fit: 24 copies of the static recording's samples.
{
  echo "time_s,selection_m,engagement_m,force_selection_n,force_engagement_n"
  for _ in $(seq 24); do grep -v '^#\|^time_s' "$recordings/c635-static.csv"; done
} >"$work/million.csv"
stop_after "fit (linear)" 1.0 "$gearshift" fit "$work/million.csv" --x engagement_m --y force_engagement_n
stop_after "fit (cubic)" 1.0 "$gearshift" fit "$work/million.csv" --x engagement_m \
  --y force_engagement_n --shape cubic
stop_after "stability limit" 0.05 "$gearshift" stability limit --to 1e7
stop_after "stability identify" 0.05 "$gearshift" stability identify --gearbox c635
"$gearshift" simulate --gearbox c635 --log "$work/log.csv" --fault-dump none >/dev/null
stop_after report 2.0 "$gearshift" report "$work/log.csv" -o "$work/report"
