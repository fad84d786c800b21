# An operability sweep as a Kubernetes Indexed Job: 8 pods, each running one
# shard of the cases (Kubernetes sets JOB_COMPLETION_INDEX to 0..7 in each pod;
# CRANETWIN_SHARDS must equal `completions`). Results go to a shared volume;
# a pod that is preempted or fails is restarted and runs only the cases its
# shard has not written yet. When the Job completes, run merge-job.yaml.
#
#   docker build -t REGISTRY/cranetwin:TAG . && docker push REGISTRY/cranetwin:TAG
#   (set `image:` below and in merge-job.yaml; a locally loaded image, as with
#   kind or minikube, works as `cranetwin:latest`: imagePullPolicy IfNotPresent)
#   deploy/kubernetes/run.sh   (the claim, the Job, a wait that ends on success
#                               or failure, the merge)
# A failed index is retried 3 times on its own (backoffLimitPerIndex); the
# Job is removed a day after it finished (ttlSecondsAfterFinished).
apiVersion: batch/v1
kind: Job
metadata:
  name: cranetwin-sweep
  labels:
    app: cranetwin
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 3
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app: cranetwin
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: cranetwin:latest
          imagePullPolicy: IfNotPresent
          workingDir: /opt/cranetwin
          command: ["cranetwin"]
          args: ["sweep", "$(SWEEP)", "--jobs", "$(JOBS)", "--out", "$(OUT)"]
          env:
            - name: SWEEP
              value: sweeps/lift_operability.toml
            - name: OUT
              value: /results/lift_operability
            - name: JOBS
              value: "2"
            - name: CRANETWIN_SHARDS
              value: "8"
          resources:
            requests:
              cpu: "2"
              memory: 512Mi
            limits:
              memory: 1Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: cranetwin-results
