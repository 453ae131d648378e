#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine: start it (scripts/slurm/local_cluster.sh
# installs slurm-wlm and munge with apt-get when missing), submit a sharded sweep as a
# job array with sbatch --wait, merge, and find the merged table equal to the same
# sweep run locally. Stops every daemon it started. Needs root: skipped (exit 77) otherwise.
set -euo pipefail
repo=${UWBSIM_REPO:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}
cd "$repo"
if [[ $(id -u) -ne 0 ]]; then
  echo "SKIP: batch.slurm needs root (it installs slurm-wlm and munge and starts munged, slurmctld and slurmd)"
  exit 77
fi
if [[ -x /usr/bin/python3 ]]; then py=/usr/bin/python3; else py=python3; fi
work=$(mktemp -d /tmp/uwbsim-slurm-test.XXXXXX)
chmod 755 "$work"  # munged runs as the munge user and must reach its socket directory
cleanup() {
  scripts/slurm/local_cluster.sh stop "$work/cluster" || true
  rm -rf "$work"
}
trap cleanup EXIT
conf_line=$(scripts/slurm/local_cluster.sh start "$work/cluster")
eval "$conf_line"
[[ -n ${SLURM_CONF:-} ]] || { echo "FAIL: the local cluster did not start"; exit 1; }

grid=(--axis scheme=simple,cicu --axis agents=1..3 --axis ranging_hz=2:20:3 --seeds 2 --set duration_s=3)
start=$(date +%s)
scripts/slurm/submit.sh --shards 3 --cpus 1 --outdir "$work/out" --wait -- "${grid[@]}"
echo "array of 3 shards + merge: $(($(date +%s) - start)) s"
for k in 1 2 3; do
  test -s "$work/out/shard_${k}_of_3.csv" || { echo "FAIL: shard $k wrote no table"; cat "$work/out"/slurm-*; exit 1; }
done
scripts/sweep.sh "${grid[@]}" --out "$work/local.csv" --jobs 2 --quiet
"$py" scripts/sweep/compare.py "$work/out/results.csv" "$work/local.csv"
runs=$(($(wc -l <"$work/out/results.csv") - 1))
[[ $runs -eq 36 ]] || { echo "FAIL: $runs runs in the merged table, expected 36"; exit 1; }
# The merged table is sorted in grid order.
scripts/sweep.sh "${grid[@]}" --print-jobs | tail -n +2 >"$work/order.txt"
tail -n +2 "$work/out/results.csv" | cut -d, -f1-4 | diff - "$work/order.txt" >/dev/null ||
  { echo "FAIL: merged table not in grid order"; exit 1; }
echo "PASS: merged Slurm array sweep equals the local sweep ($runs runs)"
