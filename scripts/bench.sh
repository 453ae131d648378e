#!/usr/bin/env bash
# Engine benchmark (issue acceptance figures). Not a test: these machines are
# shared and noisy, so it prints figures and ratios measured in one invocation.
#   scripts/bench.sh [REPEATS]      (default 5; the best of the repeats is reported)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=./swarmulator
[[ -x $bin ]] || { echo "bench: build first (make)" >&2; exit 1; }
reps=${1:-5}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# best wall_s (from the summary JSON) over $reps runs of: swarmulator "$@"
best() {
  local b=""
  for ((r = 0; r < reps; r++)); do
    "$bin" --quiet --summary "$tmp/s.json" "$@"
    local w
    w=$(sed -n 's/.*"wall_s": \([0-9.e-]*\).*/\1/p' "$tmp/s.json")
    if [[ -z $b ]] || awk "BEGIN{exit !($w < $b)}"; then b=$w; fi
  done
  echo "$b"
}

sim_s=65
base=(8 --set duration_s=$sim_s --set ranging_hz=0 --set coverage=full)
echo "UWB Swarmulator engine benchmark on $(nproc) cores, best of $reps, logging off, ${sim_s} s simulated"
s=$(best "${base[@]}" --engine serial)
t=$(best "${base[@]}" --engine threads)
awk -v s="$s" -v t="$t" -v T=$sim_s 'BEGIN{
  printf "8 agents, TDOA only, serial engine : %8.1f ms wall  %7.0fx real time  (target >= 1000x, <= 65 ms)\n", s*1000, T/s;
  printf "8 agents, TDOA only, threaded      : %8.1f ms wall  %7.0fx real time  (target >= 10x)\n", t*1000, T/t;
  printf "threaded / serial wall ratio       : %8.2f\n", t/s }'

# Ranging on vs off, interleaved run by run so that load changes hit both alike.
r_off="" r_on=""
for ((r = 0; r < reps; r++)); do
  reps_saved=$reps; reps=1
  a=$(best 8 --set duration_s=$sim_s --set coverage=limited --set ranging_hz=0 --engine serial)
  b=$(best 8 --set duration_s=$sim_s --set coverage=limited --set ranging_hz=20 --engine serial)
  reps=$reps_saved
  if [[ -z $r_off ]] || awk "BEGIN{exit !($a < $r_off)}"; then r_off=$a; fi
  if [[ -z $r_on ]] || awk "BEGIN{exit !($b < $r_on)}"; then r_on=$b; fi
done
awk -v a="$r_off" -v b="$r_on" 'BEGIN{
  printf "8 agents, limited, ranging off     : %8.1f ms wall (serial)\n", a*1000;
  printf "8 agents, limited, ranging 20 Hz   : %8.1f ms wall (serial)\n", b*1000;
  printf "ranging cost ratio on/off          : %8.2f  (target <= 1.3)\n", b/a }'
