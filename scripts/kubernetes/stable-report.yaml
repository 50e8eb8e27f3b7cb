# The report of scripts/kubernetes/stable-pendulum.yaml's grid (docs/cluster.md): apply it
# once the grid Job is complete (Kubernetes Jobs have no dependencies on each other). It
# fails, naming the missing trials and their shards, if an index failed for good.
apiVersion: batch/v1
kind: Job
metadata:
  name: lawer-stable-report
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: report
          image: lawer:latest
          command: ["lawer", "report", "/results", "--complete", "--out", "/results/report"]
          volumeMounts: [{name: results, mountPath: /results}]
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: lawer-results}
