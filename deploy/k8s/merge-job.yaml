# Joins the shards that deploy/k8s/sweep-job.yaml wrote and draws the maps into /results
# (episodes.csv, cells.csv, report.md, the SVGs). Apply it once the sweep job is complete
# (deploy/k8s/run.sh waits for that). The merge refuses a missing, duplicated or foreign shard
# with a message naming it. See docs/sweep.md.
apiVersion: batch/v1
kind: Job
metadata:
  name: slip-sweep-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: slip-bench:latest
          imagePullPolicy: IfNotPresent
          command: ["slip-bench", "sweep", "merge", "/results/shards", "--out", "/results"]
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: slip-sweep-results
