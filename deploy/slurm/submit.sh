#!/usr/bin/env bash
# Submits a slip-bench sweep to Slurm: an array of N shards, then the merge once every shard
# has succeeded. See docs/sweep.md.
#
# Usage: deploy/slurm/submit.sh N [SWEEP FLAGS...]
#   e.g. SWEEP_OUT=/shared/sweep deploy/slurm/submit.sh 16 --structure hexagonal --repeats 4
set -euo pipefail

if [ "$#" -lt 1 ]; then
    echo "usage: $0 N [SWEEP FLAGS...]" >&2
    exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
n=$1
shift
export SWEEP_FLAGS="$*"
export SWEEP_OUT=${SWEEP_OUT:-results/sweep-cluster}
export SHARDS=$n
array=$(sbatch --parsable --export=ALL --array="1-$n" "$here/sweep.sbatch")
array=${array%%;*}
merge=$(sbatch --parsable --export=ALL --dependency="afterok:$array" "$here/merge.sbatch")
echo "shards: array job $array (1-$n); merge: job ${merge%%;*}; results in $SWEEP_OUT"
