# The final step of a sweep: merges the shards' case results on the shared
# volume into results.csv and the operability plots. Apply it after
# sweep-job.yaml has completed (see there).
apiVersion: batch/v1
kind: Job
metadata:
  name: cranetwin-sweep-merge
  labels:
    app: cranetwin
spec:
  completions: 1
  backoffLimit: 2
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app: cranetwin
    spec:
      restartPolicy: OnFailure
      containers:
        - name: merge
          image: cranetwin:latest
          imagePullPolicy: IfNotPresent
          workingDir: /opt/cranetwin
          command: ["cranetwin"]
          args: ["sweep", "merge", "$(OUT)"]
          env:
            - name: OUT
              value: /results/lift_operability
          resources:
            requests:
              cpu: "1"
              memory: 256Mi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: cranetwin-results
