#!/usr/bin/env bash
# Joins the shards of deploy/slurm/sweep.sbatch and draws the maps (queued by submit.sh with
# --dependency=afterok on the array job). The merge refuses a missing, duplicated or foreign
# shard with a message naming it. See docs/sweep.md.
#SBATCH --job-name=slip-sweep-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:10:00
#SBATCH --output=slip-sweep-merge-%j.log
set -euo pipefail

: "${SLIP_BENCH:=slip-bench}"
: "${SWEEP_OUT:=results/sweep-cluster}"
"$SLIP_BENCH" sweep merge "$SWEEP_OUT/shards" --out "$SWEEP_OUT"
