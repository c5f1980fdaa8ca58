# Joins the shards of deploy/k8s/sweep-job.yaml into /data/<sweep>/summary.csv
# (byte-identical to a single-machine sweep). Kubernetes has no dependency
# between Jobs: apply it once the sweep Job has ended, complete or failed
# (deploy/k8s/run.sh does: it waits for either condition), then
#
#   kubectl logs job/implab-merge
#
# If shards are missing, the merge fails (exit 2) and its log names the
# missing runs and the shards to run again.
apiVersion: batch/v1
kind: Job
metadata:
  name: implab-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: implab:latest
          workingDir: /opt/implab
          args: ["merge", "/data/study_table_uncertainty"]
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: implab-data
