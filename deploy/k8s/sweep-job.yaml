# One graspbench sweep as an Indexed Job: pod index i of N runs
#   sweep $SWEEP --shard i/N --out $OUT/shard-i-of-N --jobs <cpu request> --quiet
# on the shared claim graspbench-results (deploy/k8s/pvc.yaml), mounted at /results.
# Then deploy/k8s/merge-job.yaml combines the N folders into $OUT/merged.
#
# N appears twice here: spec.completions and the SHARDS variable. Keep them equal (and equal
# to SHARDS in merge-job.yaml). A retried pod, or the Job deleted and applied again, resumes
# from the shard's journal ($OUT/shard-i-of-N/points.jsonl).
#
# Needs Kubernetes >= 1.29 (backoffLimitPerIndex; GA in 1.33) and the image built from
# deploy/Dockerfile, pushed where the cluster can pull it.
apiVersion: batch/v1
kind: Job
metadata:
  name: graspbench-sweep
  labels:
    app.kubernetes.io/name: graspbench
    app.kubernetes.io/component: sweep
spec:
  completionMode: Indexed
  completions: 8 # N
  parallelism: 8 # pods at a time; lower it to share the cluster
  backoffLimitPerIndex: 3 # retries per shard (each resumes where the last stopped)
  podFailurePolicy:
    rules:
      # Exit 2 is bad input (sweep file, base scenario, a point, a foreign journal): a retry
      # would fail the same way.
      - action: FailIndex
        onExitCodes:
          containerName: sweep
          operator: In
          values: [2]
      # Evictions, preemption, node drains do not count against the retries.
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
  ttlSecondsAfterFinished: 604800 # keep the finished Job and its pods' logs for a week
  template:
    metadata:
      labels:
        app.kubernetes.io/name: graspbench
        app.kubernetes.io/component: sweep
    spec:
      restartPolicy: Never # required by backoffLimitPerIndex and podFailurePolicy
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001 # lets the image's user write the volume (where the driver honours it)
        fsGroupChangePolicy: OnRootMismatch
      containers:
        - name: sweep
          image: graspbench:latest # <registry>/graspbench:<tag>
          imagePullPolicy: IfNotPresent
          # The image's entrypoint is tini; these are its arguments. $(NAME) is substituted by
          # Kubernetes from the env below; JOB_COMPLETION_INDEX is set by the Job controller.
          args:
            - sweep
            - $(SWEEP)
            - --shard
            - $(JOB_COMPLETION_INDEX)/$(SHARDS)
            - --out
            - $(OUT)/shard-$(JOB_COMPLETION_INDEX)-of-$(SHARDS)
            - --jobs
            - $(JOBS)
            - --quiet
          env:
            - name: SWEEP # a file in the image's sweeps/, relative to /graspbench
              value: sweeps/ci_tiny.ron
            - name: SHARDS # N, = spec.completions
              value: "8"
            - name: OUT # this sweep's folder on the volume
              value: /results/ci_tiny
            - name: JOBS # worker threads = the CPU request, rounded up
              valueFrom:
                resourceFieldRef:
                  containerName: sweep
                  resource: requests.cpu
                  divisor: "1"
          resources:
            requests:
              cpu: "4"
              memory: 2Gi
            limits:
              memory: 4Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: graspbench-results
