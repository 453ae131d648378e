#!/usr/bin/env bash
# One shard of a sweep per array task (docs/sweeps.md, "Sweeps on a Slurm cluster").
# From the repository root (the job runs in the submit directory):
#   sbatch --array=1-N scripts/slurm/sweep_array.sbatch OUTDIR <scripts/sweep.sh grid options>
# e.g.
#   sbatch --array=1-24 --cpus-per-task=8 scripts/slurm/sweep_array.sbatch results/full \
#          --grid scripts/sweep/grids/full.grid
# Task k of N writes OUTDIR/shard_k_of_N.csv; a requeued or re-submitted task resumes
# its table. Then: scripts/sweep/merge.py --out OUTDIR/results.csv OUTDIR/shard_*_of_N.csv
# (scripts/slurm/submit.sh does both steps).
#SBATCH --job-name=uwbsim-sweep
#SBATCH --cpus-per-task=2
#SBATCH --ntasks=1
#SBATCH --requeue
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
if [[ $# -lt 1 || -z ${SLURM_ARRAY_TASK_ID:-} ]]; then
  echo "usage: sbatch --array=1-N $0 OUTDIR <sweep.sh grid options>" >&2
  exit 2
fi
outdir=$1
shift
repo=${UWBSIM_REPO:-${SLURM_SUBMIT_DIR:-$PWD}}
min=${SLURM_ARRAY_TASK_MIN:-1}
count=${SLURM_ARRAY_TASK_COUNT:-$((SLURM_ARRAY_TASK_MAX - min + 1))}
k=$((SLURM_ARRAY_TASK_ID - min + 1))
mkdir -p "$outdir"
cd "$repo"
exec scripts/sweep.sh "$@" --shard "$k/$count" --out "$outdir/shard_${k}_of_${count}.csv" --resume \
  --jobs "${SLURM_CPUS_PER_TASK:-1}"
