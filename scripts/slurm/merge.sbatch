#!/usr/bin/env bash
# Merge step of an array sweep: OUTDIR/shard_*_of_N.csv -> OUTDIR/results.csv.
#   sbatch --dependency=afterok:<array job id> scripts/slurm/merge.sbatch OUTDIR N
#SBATCH --job-name=uwbsim-merge
#SBATCH --cpus-per-task=1
#SBATCH --ntasks=1
#SBATCH --output=slurm-%j-merge.out
set -euo pipefail
outdir=$1
n=$2
cd "${UWBSIM_REPO:-${SLURM_SUBMIT_DIR:-$PWD}}"
shards=()
for ((k = 1; k <= n; ++k)); do shards+=("$outdir/shard_${k}_of_${n}.csv"); done
if [[ -x /usr/bin/python3 ]]; then py=/usr/bin/python3; else py=python3; fi
# --force: results.csv is made from the shards alone, so a merge run again (shards resumed) replaces it.
exec "$py" scripts/sweep/merge.py --force --out "$outdir/results.csv" "${shards[@]}"
