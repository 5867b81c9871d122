#!/bin/bash
# A Monte Carlo of 1e10 samples in 100 shards on a Slurm cluster, then one exact merge.
#
#   sbatch examples/slurm_mc.sh            # the array: one shard per task
#   # when all tasks have finished:
#   sweetspot merge parts/mc-*.json --json > mc.json
#
# Every shard draws its own samples from (seed, sample index) and writes a mergeable summary
# (exact partial sums, integer histogram and sketch counts); `merge` gives exactly what one
# unsharded run with the same -n and --seed prints.
#SBATCH --job-name=sweetspot-mc
#SBATCH --array=1-100
#SBATCH --cpus-per-task=16
#SBATCH --time=00:30:00
#SBATCH --output=parts/slurm-%A_%a.out
set -euo pipefail
mkdir -p parts
N_SHARDS=100
sweetspot mc --config examples/dth_granite.toml -n 1e10 --seed 2024 \
    --shard "${SLURM_ARRAY_TASK_ID}/${N_SHARDS}" \
    -o "parts/mc-${SLURM_ARRAY_TASK_ID}.json"

# Maps shard the same way (rows of lambda), one npy tile per task:
#   sweetspot map --kappa 1e-3:1e3:65536:log --lambda 0:2:65536 \
#       --shard "${SLURM_ARRAY_TASK_ID}/${N_SHARDS}" --data "parts/tile-${SLURM_ARRAY_TASK_ID}.npy"
#   sweetspot merge parts/tile-*.npy --data map.npy -o map.png
