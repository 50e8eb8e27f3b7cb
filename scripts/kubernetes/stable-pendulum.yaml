# docs/stable.md's pendulum line as a Kubernetes Indexed Job (docs/cluster.md): 4 algorithms
# x 10 trials in 40 shards, one trial per pod, 8 pods at a time, trial files on a shared
# volume; then the report Job (stable-report.yaml) once the grid Job is complete:
#   kubectl apply -f scripts/kubernetes/stable-pendulum.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/lawer-stable-pendulum
#   kubectl apply -f scripts/kubernetes/stable-report.yaml
# The image must hold the `lawer` binary (cargo install --path trainer) at /usr/local/bin.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: lawer-results
spec:
  accessModes: [ReadWriteMany]   # every pod writes its trial files into the same folder
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: lawer-stable-pendulum
spec:
  completionMode: Indexed        # each pod gets JOB_COMPLETION_INDEX = 0..completions-1
  completions: 40                # the shard count N (planned trials / trials per shard)
  parallelism: 8
  backoffLimitPerIndex: 2        # a failed shard is retried alone (Kubernetes >= 1.29)
  maxFailedIndexes: 40
  template:
    spec:
      restartPolicy: Never
      initContainers:
        # Records the grid before any shard runs, so `lawer report` names a shard that
        # never ran (every shard also writes the same file; this makes it certain).
        - name: plan
          image: lawer:latest
          command: ["lawer", "experiment", "pendulum",
                    "--algo", "lawer,lawer-guard,lawer-guard-lq,lawer-guard-catch",
                    "--trials", "10", "--cycles", "20",
                    "--shard", "0/40", "--plan-only", "--out", "/results"]
          volumeMounts: [{name: results, mountPath: /results}]
      containers:
        - name: shard
          image: lawer:latest
          env:
            - {name: RAYON_NUM_THREADS, value: "1"}
          command: ["sh", "-c"]
          args:
            - >-
              exec lawer experiment pendulum
              --algo lawer,lawer-guard,lawer-guard-lq,lawer-guard-catch
              --trials 10 --cycles 20 --jobs 1
              --shard "${JOB_COMPLETION_INDEX}/40" --out /results
          resources:
            requests: {cpu: "1", memory: 1Gi}
            limits: {cpu: "1", memory: 2Gi}
          volumeMounts: [{name: results, mountPath: /results}]
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: lawer-results}
