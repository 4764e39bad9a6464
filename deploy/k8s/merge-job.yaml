# Merges the N shard folders $OUT/shard-<i>-of-N written by deploy/k8s/sweep-job.yaml into
# $OUT/merged (results.parquet, results.csv, summary.md, figures/): the table an unsharded
# run writes. Apply it after the sweep Job is Complete:
#   kubectl wait --for=condition=complete --timeout=24h job/graspbench-sweep
#   kubectl apply -f deploy/k8s/merge-job.yaml
# Keep SWEEP's OUT and SHARDS equal to the sweep Job's. Exits 1 when points are missing.
apiVersion: batch/v1
kind: Job
metadata:
  name: graspbench-merge
  labels:
    app.kubernetes.io/name: graspbench
    app.kubernetes.io/component: merge
spec:
  backoffLimit: 1
  ttlSecondsAfterFinished: 604800
  template:
    metadata:
      labels:
        app.kubernetes.io/name: graspbench
        app.kubernetes.io/component: merge
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
      containers:
        - name: merge
          image: graspbench:latest # <registry>/graspbench:<tag>
          imagePullPolicy: IfNotPresent
          # A shell lists the N folders by name (rather than a glob, which would also pick up
          # folders of a run with another N). "$$" is Kubernetes' escape for "$".
          args:
            - sh
            - -c
            - |
              set -eu
              set --
              i=0
              while [ "$i" -lt "$SHARDS" ]; do
                set -- "$@" "$OUT/shard-$i-of-$SHARDS"
                i=$$((i + 1))
              done
              exec sweep merge "$@" --out "$OUT/merged"
          env:
            - name: SHARDS # N of the sweep Job
              value: "8"
            - name: OUT # the sweep Job's OUT
              value: /results/ci_tiny
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              memory: 4Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: graspbench-results
