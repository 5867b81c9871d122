#!/bin/bash
# A (kappa, lambda) map in tiles on a Slurm cluster: each array task computes a band of lambda
# rows into an npy tile (with its metadata beside it), then one merge joins them.
#
#   sbatch examples/slurm_map.sh
#   # when every task has finished:
#   sweetspot merge parts/tile-*.npy --data map.npy -o map.png
#
# Every value of a tile is computed at the full axes' points, so the merged map.npy is bit for
# bit the unsharded map's. Each tile carries the map's identity (axes, quantity, model options,
# program version) and checksums of its metadata and of its values; `merge` refuses a tile that
# is damaged, of another map, given twice or missing, naming it. Resubmit a failed task alone
# with `sbatch --array=3 examples/slurm_map.sh`.
#
# What to edit: the #SBATCH lines below, or the same options on the command line (they override
# the lines here), and the map through the environment, for example
#   sbatch --array=1-16 --export=ALL,N_SHARDS=16,MAP_LAMBDA=0:1:4096 examples/slurm_map.sh
#
# The partition to run in (`sinfo -s` lists a cluster's partitions).
#SBATCH --partition=compute
# One task per tile: 1-N_SHARDS.
#SBATCH --array=1-100
# Cores of one task (the CPU engine uses every core it is given; `--backend gpu` and
# `--gres=gpu:1` for a GPU partition).
#SBATCH --cpus-per-task=16
# Wall-clock limit of one task.
#SBATCH --time=00:30:00
# Log of each task; the folder must exist when the job is submitted.
#SBATCH --output=%x-%A_%a.out
#SBATCH --job-name=sweetspot-map
set -euo pipefail

# The map: every task of one map must get the same values (N_SHARDS equals the --array range's
# size, also when only some tasks are resubmitted).
N_SHARDS="${N_SHARDS:-100}"
MAP_KAPPA="${MAP_KAPPA:-1e-3:1e3:65536:log}"
MAP_LAMBDA="${MAP_LAMBDA:-0:2:65536}"
MAP_QUANTITY="${MAP_QUANTITY:-eta}"
PARTS="${PARTS:-parts}"

mkdir -p "$PARTS"
sweetspot map --kappa "$MAP_KAPPA" --lambda "$MAP_LAMBDA" --quantity "$MAP_QUANTITY" \
    --shard "${SLURM_ARRAY_TASK_ID}/${N_SHARDS}" \
    --data "$PARTS/tile-${SLURM_ARRAY_TASK_ID}.npy"
