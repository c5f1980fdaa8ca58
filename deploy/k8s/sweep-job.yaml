# An implab sweep as a Kubernetes Indexed Job: pod K runs shard K of N
# (runs i with i mod N == K) into /data/<sweep>/shard_K_of_N/ on a shared
# (ReadWriteMany) volume. The shard contract is the Slurm array's:
# `implab sweep --shard env` takes K from JOB_COMPLETION_INDEX, which the
# Indexed Job sets, and N from IMPLAB_SHARD_COUNT, which must equal
# `completions` (Kubernetes does not tell a pod the Job's completions).
#
#   deploy/k8s/run.sh      (applies this Job, waits until it is complete OR
#                           failed, then runs merge-job.yaml and shows its log)
#
# (`kubectl wait --for=condition=complete` alone never returns when a shard
# fails: the Job ends Failed, and the merge that names the missing runs would
# never run.)
#
# To change the number of shards, change `completions` and IMPLAB_SHARD_COUNT
# together. A failed pod is retried with --resume and keeps the rows its
# earlier attempt finished. Its lock is from another host (each pod has its
# own host name); podReplacementPolicy: Failed starts a replacement only once
# the old pod has stopped, so the retry may pass --break-lock.
#
# The worker threads are implab's default, the CPUs the pod may use: Rust's
# available_parallelism reads the container's CPU quota (limits.cpu, the
# cgroup's cpu.max or cpu.cfs_quota_us), where `nproc` would count the node's
# cores.
apiVersion: batch/v1
kind: Job
metadata:
  name: implab-sweep
spec:
  completionMode: Indexed
  completions: 8            # N, the number of shards: keep equal to IMPLAB_SHARD_COUNT
  parallelism: 4            # shards at once
  backoffLimitPerIndex: 2   # retries of one shard (Kubernetes >= 1.29; else use backoffLimit)
  maxFailedIndexes: 8
  podReplacementPolicy: Failed
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: implab:latest            # built with deploy/Containerfile and pushed to your registry
          workingDir: /opt/implab
          env:
            - name: IMPLAB_SHARD_COUNT
              value: "8"                  # = completions
            - name: SCENARIO
              value: scenarios/study_table_uncertainty.toml
            - name: OUT
              value: /data/study_table_uncertainty
          command: ["/bin/sh", "-c"]
          # exit 1 means every run has its row and some diverged or failed: a
          # result of the sweep, not a failure of the pod
          args:
            - |
              implab sweep "$SCENARIO" --out "$OUT" --shard env --resume --yes --break-lock
              rc=$?
              if [ "$rc" -eq 1 ]; then exit 0; fi
              exit "$rc"
          resources:
            requests:
              cpu: "4"
              memory: 1Gi
            limits:
              cpu: "4"
              memory: 2Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: implab-data       # a ReadWriteMany claim every pod mounts
