#!/usr/bin/env bash
# One shard of a slip-bench sweep per Slurm array task. Submit with deploy/slurm/submit.sh,
# which also queues the merge after the last shard; by hand:
#   sbatch --array=1-16 deploy/slurm/sweep.sbatch
#   sbatch --dependency=afterok:<array job id> deploy/slurm/merge.sbatch
# The array must be 1-N (task ids are the 1-based shard numbers). See docs/sweep.md.
#
# Environment (passed by sbatch --export=ALL, the default):
#   SLIP_BENCH   the binary (default: slip-bench on PATH)
#   SWEEP_OUT    a directory on a file system every node sees (default results/sweep-cluster)
#   SWEEP_FLAGS  flags of `slip-bench sweep` besides --shard, --out, --jobs
#                (for example "--structure hexagonal --repeats 4")
#SBATCH --job-name=slip-sweep
#SBATCH --array=1-16
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=00:30:00
#SBATCH --output=slip-sweep-%A_%a.log
set -euo pipefail

: "${SLIP_BENCH:=slip-bench}"
: "${SWEEP_OUT:=results/sweep-cluster}"
i=${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=1-N}
n=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?}}
mkdir -p "$SWEEP_OUT/shards"
# shellcheck disable=SC2086 # SWEEP_FLAGS is a list of flags
"$SLIP_BENCH" sweep ${SWEEP_FLAGS:-} --jobs "${SLURM_CPUS_PER_TASK:-1}" --shard "$i/$n" --out "$SWEEP_OUT/shards"
