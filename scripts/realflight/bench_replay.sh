#!/usr/bin/env bash
# Wall time of a real-flight replay (issue 19 acceptance: a 60 s flight in <= 1 s), against a baseline run
# in the same invocation: a simulated 60 s single-agent run of the default scenario (./swarmulator 1).
#   scripts/realflight/bench_replay.sh DATA/util-flights [repeats]
# Prints each replay's median wall time over the repeats (the agent's EKF and estimator=crazyflie), the
# baseline's, and their ratio. Data: UTIL
# (Zhao, Goudar, Qiao, Schoellig, IJRR 2024).
set -euo pipefail
cd "$(dirname "$0")/../.."
data=${1:?usage: bench_replay.sh DATA/util-flights [repeats]}
n=${2:-5}
med() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
wall() { local s e; s=$(date +%s.%N); "$@" > /dev/null; e=$(date +%s.%N); echo "$e - $s" | bc -l; }
base=$(for _ in $(seq "$n"); do wall ./swarmulator 1 --set duration_s=60 --quiet; done | med)
printf 'baseline: ./swarmulator 1 --set duration_s=60 (simulated 60 s): median %.3f s wall over %d\n' "$base" "$n"
# The agent's EKF (conf/real_flights.xml), then the drone's own filter (estimator=crazyflie, docs/real_flights.md).
for label in uwbsim crazyflie; do
  est="--conf conf/real_flights.xml"
  [ "$label" = crazyflie ] && est="--set estimator=crazyflie --set ekf_sigma_tdoa_m=0.15"
  for f in const3-tdoa2-obs-log1 "0426-traj15 --set real_height_m=1.5"; do
    # shellcheck disable=SC2086
    t=$(for _ in $(seq "$n"); do wall ./swarmulator $est --real-flight "$data"/$f --quiet; done | med)
    printf 'replay %-9s %-36s median %.3f s wall (%.2f x baseline)\n' "$label" "$f" "$t" "$(echo "$t / $base" | bc -l)"
  done
done
