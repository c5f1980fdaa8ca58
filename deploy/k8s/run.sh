#!/usr/bin/env bash
# Runs an implab sweep on Kubernetes: applies sweep-job.yaml, waits until the
# Job has ended, complete OR failed (a failed shard fails the Job, and the
# merge must still run to name its missing runs), then applies merge-job.yaml
# and shows its log.
#
#   deploy/k8s/run.sh [--timeout SECONDS]      (default 86400; kubectl's current context)
#
# Exit: 0 the merged summary is complete; 2 the merge found missing runs (its
# log names them and the shards to run again); 1 a Job did not end in time.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
timeout_s=86400
if [ "${1:-}" = --timeout ]; then timeout_s=$2; fi

# waits until job/$1 is Complete or Failed and prints which
ended() {
    local job=$1 start conds
    start=$(date +%s)
    while :; do
        conds=$(kubectl get "job/$job" \
            -o jsonpath='{range .status.conditions[?(@.status=="True")]}{.type}{"\n"}{end}')
        for c in Complete Failed; do
            if printf '%s\n' "$conds" | grep -qx "$c"; then
                echo "$c"
                return 0
            fi
        done
        if [ $(($(date +%s) - start)) -gt "$timeout_s" ]; then
            echo "run.sh: job/$job has not ended within $timeout_s s" >&2
            return 1
        fi
        sleep 10
    done
}

kubectl apply -f "$here/sweep-job.yaml"
sweep=$(ended implab-sweep) || exit 1
echo "run.sh: the sweep Job ended: $sweep" >&2
# a merge Job of an earlier sweep would not start again
kubectl delete job/implab-merge --ignore-not-found --wait=true
kubectl apply -f "$here/merge-job.yaml"
merge=$(ended implab-merge) || exit 1
kubectl logs job/implab-merge
if [ "$merge" = Complete ]; then exit 0; fi
echo "run.sh: the merge failed; its log above names the missing runs" >&2
exit 2
