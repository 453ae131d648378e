#!/usr/bin/env bash
# Submit a sweep as a Slurm job array plus a merge step (docs/sweeps.md).
#   scripts/slurm/submit.sh --shards N --outdir DIR [--cpus C] [--wait] [--sbatch "OPTS"] -- <sweep.sh grid options>
# Without --wait: submits the array and a merge job that runs after it (afterok)
# and prints both job ids. With --wait: sbatch --wait on the array, then merges
# here and exits with the merge's status (2 if a shard is missing or broken).
# Run from the repository root; the grid options are those of scripts/sweep.sh
# (--axis/--grid/--seeds/--set/--conf), without --out, --shard, --jobs.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
shards="" outdir="" cpus=2 wait=0 extra=""
usage() { sed -n '2,9p' "${BASH_SOURCE[0]}" >&2; exit 2; }
while [[ $# -gt 0 ]]; do
  case $1 in
    --shards) shards=${2:-}; shift 2 ;;
    --outdir) outdir=${2:-}; shift 2 ;;
    --cpus) cpus=${2:-}; shift 2 ;;
    --wait) wait=1; shift ;;
    --sbatch) extra=${2:-}; shift 2 ;;
    --) shift; break ;;
    *) echo "submit: unknown option '$1'" >&2; usage ;;
  esac
done
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "submit: --shards N: expected an integer >= 1, got '$shards'" >&2; exit 2; }
[[ $cpus =~ ^[1-9][0-9]*$ ]] || { echo "submit: --cpus C: expected an integer >= 1, got '$cpus'" >&2; exit 2; }
[[ -n $outdir ]] || { echo "submit: --outdir DIR is required" >&2; exit 2; }
# Check the grid here, before anything is queued (exit 2 on bad input).
"$repo/scripts/sweep.sh" "$@" --shard "1/$shards" --print-jobs >/dev/null
mkdir -p "$outdir"
export UWBSIM_REPO=$repo
# shellcheck disable=SC2086
if ((wait)); then
  sbatch --wait --array="1-$shards" --cpus-per-task="$cpus" --output="$outdir/slurm-%A_%a.out" $extra \
    "$here/sweep_array.sbatch" "$outdir" "$@" >/dev/null || { echo "submit: the array job failed (see $outdir/slurm-*.out)" >&2; exit 1; }
  exec "$here/merge.sbatch" "$outdir" "$shards"
fi
jid=$(sbatch --parsable --array="1-$shards" --cpus-per-task="$cpus" --output="$outdir/slurm-%A_%a.out" $extra \
  "$here/sweep_array.sbatch" "$outdir" "$@")
mid=$(sbatch --parsable --dependency="afterok:${jid%%;*}" --output="$outdir/slurm-%j-merge.out" $extra \
  "$here/merge.sbatch" "$outdir" "$shards")
echo "array job $jid, merge job $mid -> $outdir/results.csv"
