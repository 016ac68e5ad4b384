#!/usr/bin/env bash
# Runs a slip-bench sweep as N shards on this machine with a plain shell loop (what a job
# array does on a cluster), then merges them. The CI test of the shard-and-merge flow runs it
# (crates/slip-bench/tests/sweep.rs). See docs/sweep.md.
#
# Usage: deploy/local/run-shards.sh N OUT [SWEEP FLAGS...]
#   N        number of shards
#   OUT      output directory: shards in OUT/shards, the merged sweep in OUT
#   flags    any flags of `slip-bench sweep` except --shard, --out and --jobs
# Environment:
#   SLIP_BENCH      the binary (default: slip-bench on PATH)
#   PARALLEL        shards running at once (default: the number of cores)
#   JOBS_PER_SHARD  worker threads per shard (default 1)
set -euo pipefail

if [ "$#" -lt 2 ]; then
    echo "usage: $0 N OUT [SWEEP FLAGS...]" >&2
    exit 2
fi
n=$1
out=$2
shift 2
bin=${SLIP_BENCH:-slip-bench}
par=${PARALLEL:-$(nproc 2>/dev/null || echo 1)}
jobs_per_shard=${JOBS_PER_SHARD:-1}
shards="$out/shards"
mkdir -p "$shards"

status=0
pids=()
for i in $(seq 1 "$n"); do
    # At most $par shards at once: wait for the oldest before starting another.
    if [ "${#pids[@]}" -ge "$par" ]; then
        wait "${pids[0]}" || status=1
        pids=("${pids[@]:1}")
    fi
    "$bin" sweep "$@" --jobs "$jobs_per_shard" --shard "$i/$n" --out "$shards" \
        >"$shards/log-$i-of-$n.txt" 2>&1 &
    pids+=("$!")
done
for p in "${pids[@]}"; do
    wait "$p" || status=1
done
if [ "$status" -ne 0 ]; then
    echo "$0: a shard failed; its log is in $shards/log-*-of-$n.txt" >&2
    cat "$shards"/log-*-of-"$n".txt >&2
    exit 1
fi
"$bin" sweep merge "$shards" --out "$out"
