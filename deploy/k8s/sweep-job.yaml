# A slip-bench sweep as a Kubernetes Indexed Job: one pod per shard, the pod's completion
# index (0-based) is shard index + 1. Every pod writes its shard-I-of-N.csv to a shared
# volume; deploy/k8s/merge-job.yaml then joins them. Run both with deploy/k8s/run.sh.
# See docs/sweep.md.
#
# Keep the shard count N in the two places below equal: `completions` and SHARDS.
# The image is built with deploy/Dockerfile (`docker build -f deploy/Dockerfile -t slip-bench .`).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: slip-sweep-results
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: slip-sweep
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimit: 16
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: slip-bench:latest
          imagePullPolicy: IfNotPresent
          env:
            - name: SHARDS
              value: "16"
            # Flags of `slip-bench sweep` besides --shard, --out, --jobs.
            - name: SWEEP_FLAGS
              value: ""
          command: ["/bin/sh", "-c"]
          args:
            # JOB_COMPLETION_INDEX is 0-based, shards are numbered from 1.
            - mkdir -p /results/shards && exec slip-bench sweep $SWEEP_FLAGS --jobs 2 --shard "$((JOB_COMPLETION_INDEX + 1))/$SHARDS" --out /results/shards
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              memory: 2Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: slip-sweep-results
