#!/usr/bin/env bash
# Issue 23: the broadcast configurations whose results a change to the medium, the broadcast node or the
# neighbour lists must leave bit for bit (docs/ranging.md, "cost per agent-second"): each run with two
# binaries (e.g. a baseline built from main in a temporary worktree, and this build), the summaries
# compared whole but for wall_s (trace_hash, every counter: frames_collided, pair_range_hz, ...).
# Broadcast: 8 agents all in range (peer_auth on/off, serial and threads), limited coverage, 16 with
# random back-off (pool) and with the fitted channel (per-frame loss), 32 and 64 in full coverage (64:
# a full table, frames refused), conf/large.xml at 64, 256 (serial, threads, random back-off) and
# 1,024 (serial; pool with peer_auth off; 3 m serial and pool; the fitted channel), sim_hz=100 with a
# 5 ms period, a 4,096-symbol preamble at 110 kbps with 1 ms epochs; TDMA (range-limited: the
# neighbour lists): conf/large.xml at 64 (3 m), 256 and 1,024, and 8 agents as shipped.
#   scripts/experiments/bench_ranging_bits.sh BINARY_A BINARY_B
# Prints one line per configuration (same / DIFFERENT) and exits 1 if any differs.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ $# -eq 2 ] || { echo "usage: $0 BINARY_A BINARY_B" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
P=conf/parameters.xml L=conf/large.xml
configs=(
  "p8_auth|--conf $P --engine serial --set agents=8 --set coverage=full --set duration_s=20"
  "p8_noauth|--conf $P --engine serial --set agents=8 --set coverage=full --set duration_s=20 --set peer_auth=off"
  "p8_threads|--conf $P --engine threads --set agents=8 --set coverage=full --set duration_s=20"
  "p8_limited|--conf $P --engine serial --set agents=8 --set coverage=limited --set duration_s=20"
  "p16_random_pool|--conf $P --engine pool --threads 2 --set agents=16 --set coverage=full --set duration_s=10 --set bcast_backoff=random"
  "p16_fitted|--conf $P --engine serial --set agents=16 --set coverage=full --set duration_s=10 --set channel=fitted"
  "p32_full|--conf $P --engine serial --set agents=32 --set coverage=full --set duration_s=10"
  "p64_full|--conf $P --engine serial --set agents=64 --set coverage=full --set duration_s=4"
  "l64|--conf $L --engine serial --set agents=64 --set duration_s=5"
  "l256_serial|--conf $L --engine serial --set agents=256 --set duration_s=2"
  "l256_threads|--conf $L --engine threads --set agents=256 --set duration_s=2"
  "l256_random|--conf $L --engine serial --set agents=256 --set duration_s=2 --set bcast_backoff=random"
  "l1024_serial|--conf $L --engine serial --set agents=1024 --set duration_s=1"
  "l1024_pool_noauth|--conf $L --engine pool --threads 2 --set agents=1024 --set duration_s=1 --set peer_auth=off"
  "l1024_3m|--conf $L --engine serial --set agents=1024 --set duration_s=1 --set twr_range_m=3"
  "l1024_3m_pool|--conf $L --engine pool --threads 2 --set agents=1024 --set duration_s=1 --set twr_range_m=3"
  "l1024_fitted|--conf $L --engine serial --set agents=1024 --set duration_s=1 --set channel=fitted"
  "sim100_5ms|--conf $P --engine serial --set agents=8 --set coverage=full --set duration_s=10 --set sim_hz=100 --set ekf_hz=100 --set log_hz=50 --set bcast_period_ms=5 --set bcast_jitter_ms=2 --set anchor_rate_hz=10"
  "preamble4096|--conf $P --engine serial --set agents=8 --set coverage=full --set duration_s=10 --set airtime_preamble_symbols=4096 --set airtime_data_kbps=110 --set twr_latency_ms=1"
)
tdma=(
  "tdma_l64_3m|--conf $L --engine serial --set agents=64 --set duration_s=5 --set twr_range_m=3"
  "tdma_l256|--conf $L --engine serial --set agents=256 --set duration_s=3"
  "tdma_l1024|--conf $L --engine serial --set agents=1024 --set duration_s=1"
  "tdma_p8|--conf $P --engine serial --set agents=8 --set duration_s=20"
)
strip() { /usr/bin/python3 -c "import json,sys; j=json.load(open(sys.argv[1])); j.pop('wall_s',None); print(json.dumps(j,sort_keys=True))" "$1"; }
bad=0
run() {  # name, protocol flag, args
  local name=$1 proto=$2; shift 2
  local k=0
  for b in "$A" "$B"; do
    k=$((k + 1))
    # shellcheck disable=SC2086
    "$b" --quiet --no-window $proto $@ --summary "$out/$name.$k.json" >/dev/null
  done
  if [ "$(strip "$out/$name.1.json")" = "$(strip "$out/$name.2.json")" ]; then
    echo "same       $name  trace_hash $(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['trace_hash'])" "$out/$name.1.json")"
  else
    echo "DIFFERENT  $name"; bad=1
  fi
}
A=$1 B=$2
for c in "${configs[@]}"; do run "${c%%|*}" "--set ranging_protocol=broadcast" ${c#*|}; done
for c in "${tdma[@]}"; do run "${c%%|*}" "" ${c#*|}; done
exit $bad
