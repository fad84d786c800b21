# The shared volume the sweep's pods write their case results to and the merge
# reads: ReadWriteMany, as every pod of the Indexed Job mounts it at once (an
# NFS, CephFS or cloud file-share storage class; set storageClassName to one
# your cluster has).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: cranetwin-results
  labels:
    app: cranetwin
spec:
  accessModes:
    - ReadWriteMany
  resources:
    requests:
      storage: 5Gi
