#!/usr/bin/env bash
# Runs the Indexed Job of the shards, waits for it, runs the merge, and copies the results out
# through a short-lived pod that mounts the results volume. See docs/sweep.md.
#
# Usage: deploy/k8s/run.sh [LOCAL_DIR]   (default results/sweep-k8s)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
dest=${1:-results/sweep-k8s}
timeout=${TIMEOUT:-2h}

kubectl apply -f "$here/sweep-job.yaml"
kubectl wait --for=condition=complete --timeout="$timeout" job/slip-sweep
kubectl apply -f "$here/merge-job.yaml"
kubectl wait --for=condition=complete --timeout=30m job/slip-sweep-merge
kubectl logs job/slip-sweep-merge

# Copy /results out.
kubectl run slip-sweep-fetch --image=busybox --restart=Never \
    --overrides='{"spec":{"containers":[{"name":"fetch","image":"busybox","command":["sleep","600"],"volumeMounts":[{"name":"r","mountPath":"/results"}]}],"volumes":[{"name":"r","persistentVolumeClaim":{"claimName":"slip-sweep-results"}}]}}'
kubectl wait --for=condition=Ready --timeout=5m pod/slip-sweep-fetch
mkdir -p "$dest"
kubectl cp slip-sweep-fetch:/results "$dest"
kubectl delete pod slip-sweep-fetch --wait=false
echo "results in $dest (report.md)"
