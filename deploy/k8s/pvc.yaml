# Shared results volume: every shard pod writes its own folder on it, and the merge reads them
# all, from any node, so it must be ReadWriteMany (NFS, CephFS, EFS, Azure Files, Filestore…).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: graspbench-results
  labels:
    app.kubernetes.io/name: graspbench
spec:
  accessModes:
    - ReadWriteMany
  # A storage class that provides ReadWriteMany; without this line the cluster's default
  # class is used, which is often ReadWriteOnce only (the claim then stays Pending).
  # storageClassName: nfs-client
  resources:
    requests:
      storage: 20Gi
