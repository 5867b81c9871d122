#!/bin/bash
# A Monte Carlo in shards on a Slurm cluster: one shard per array task, then one exact merge.
#
#   sbatch examples/slurm_mc.sh                 # from the repository (or copy the config)
#   # when every task has finished:
#   sweetspot merge parts/mc-*.json --json > mc.json
#
# Every shard draws its own samples from (seed, sample index) and writes a mergeable summary
# (exact partial sums, integer histogram and sketch counts) with the run's identity and a
# checksum; `merge` checks them and prints exactly what one unsharded run with the same -n and
# --seed prints. A task that failed leaves its shard missing and `merge` names it
# ("missing shard 3/100"); resubmit only that task with `sbatch --array=3 examples/slurm_mc.sh`.
#
# What to edit: the #SBATCH lines below, or the same options on the command line (they override
# the lines here), and the run's inputs through the environment, for example
#   sbatch --array=1-8 --export=ALL,N_SHARDS=8,MC_N=1e9 examples/slurm_mc.sh
#
# The partition to run in (`sinfo -s` lists a cluster's partitions).
#SBATCH --partition=compute
# One task per shard: 1-N_SHARDS (a resubmission names only the missing ones: --array=3,17).
#SBATCH --array=1-100
# Cores of one task: the engine uses every core it is given.
#SBATCH --cpus-per-task=16
# Wall-clock limit of one task (the CPU engine does roughly 5e7 samples a second per core).
#SBATCH --time=00:30:00
# Log of each task (%x job name, %A array job id, %a task id); the folder must exist when the
# job is submitted (Slurm does not create it).
#SBATCH --output=%x-%A_%a.out
#SBATCH --job-name=sweetspot-mc
set -euo pipefail

# The run: every task of one run must get the same values (N_SHARDS equals the --array range's
# size, also when only some tasks are resubmitted).
N_SHARDS="${N_SHARDS:-100}"
MC_CONFIG="${MC_CONFIG:-examples/dth_granite.toml}"
MC_N="${MC_N:-1e10}"
MC_SEED="${MC_SEED:-2024}"
PARTS="${PARTS:-parts}"

mkdir -p "$PARTS"
sweetspot mc --config "$MC_CONFIG" -n "$MC_N" --seed "$MC_SEED" \
    --shard "${SLURM_ARRAY_TASK_ID}/${N_SHARDS}" \
    -o "$PARTS/mc-${SLURM_ARRAY_TASK_ID}.json"
