#!/usr/bin/env bash
# Submits an implab sweep to Slurm: a job array of N shards and a merge job
# that runs when the array has ended.
#
#   deploy/slurm/submit.sh [options] SCENARIO OUT N [-- IMPLAB-SWEEP-OPTIONS...]
#
#   SCENARIO  the scenario file
#   OUT       the sweep's output folder, on a filesystem every node sees
#   N         the number of shards (array tasks 0..N-1; at most the cluster's
#             MaxArraySize - 1, often 1000)
#   after --  options every task passes to `implab sweep` as they are, e.g.
#             -- --case pd --trace --video-runs 0,3 (one sweep per OUT)
# options:
#   --limit L      at most L tasks at once (default 50)
#   --cpus C       CPUs per task, the sweep's --jobs (default 4)
#   --time T       time limit of each task (sbatch --time, e.g. 2:00:00)
#   --mem M        memory of each task (sbatch --mem, e.g. 1G)
#   --only LIST    submit only these shards, e.g. 3,7 (what `implab merge` asks for)
#   --no-merge     do not submit the merge job
# The implab command is $IMPLAB (default: implab on PATH of the compute
# nodes): a binary or a command with arguments, e.g.
# IMPLAB="apptainer exec --bind /shared implab.sif implab" (split at spaces).
# Partition, account and time limit also come from sbatch's own variables
# (SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT) or #SBATCH lines.
# Logs go to OUT/slurm/ (sweep_<job>_<task>.out, appended to by a requeued
# task, each attempt headed by its number). Prints `sweep_job=ID` and
# `merge_job=ID`.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
limit=50 cpus=4 only="" merge=1
task_opts=()
usage="usage: submit.sh [--limit L] [--cpus C] [--time T] [--mem M] [--only K,K..] [--no-merge] SCENARIO OUT N [-- IMPLAB-SWEEP-OPTIONS...]"
while [ $# -gt 0 ]; do
    case "$1" in
        --limit) limit=$2; shift 2 ;;
        --cpus) cpus=$2; shift 2 ;;
        --time) task_opts+=(--time="$2"); shift 2 ;;
        --mem) task_opts+=(--mem="$2"); shift 2 ;;
        --only) only=$2; shift 2 ;;
        --no-merge) merge=0; shift ;;
        -h|--help) sed -n '2,29p' "$0"; exit 0 ;;
        --*) echo "submit.sh: unknown option $1" >&2; exit 2 ;;
        *) break ;;
    esac
done
if [ $# -lt 3 ] || { [ $# -gt 3 ] && [ "$4" != "--" ]; }; then
    echo "$usage" >&2
    exit 2
fi
scenario=$(realpath "$1")
out=$(realpath -m "$2")
n=$3
shift 3
[ $# -gt 0 ] && shift # the --
# what every task passes on to `implab sweep` (sweep.sbatch's arguments)
sweep_args=("$@")
for a in ${sweep_args[@]+"${sweep_args[@]}"}; do
    case "$a" in
        --out | --out=* | --shard | --shard=* | --resume | --jobs | --jobs=*)
            echo "submit.sh: $a is set by the array task itself; pass the others after --" >&2
            exit 2 ;;
    esac
done
case "$n" in ''|*[!0-9]*) echo "submit.sh: N = '$n' is not a positive integer" >&2; exit 2 ;; esac
[ "$n" -ge 1 ] || { echo "submit.sh: N must be at least 1" >&2; exit 2; }
[ -f "$scenario" ] || { echo "submit.sh: $1: no such file" >&2; exit 2; }
array=${only:-0-$((n - 1))}
mkdir -p "$out/slurm"
# ALL: the tasks see this environment, IMPLAB included (a command with
# spaces and commas survives there, where --export=IMPLAB=... would split it)
vars="ALL,IMPLAB_SCENARIO=$scenario,IMPLAB_OUT=$out,IMPLAB_SHARD_COUNT=$n"
[ -n "${IMPLAB:-}" ] && export IMPLAB
sweep_job=$(sbatch --parsable --array="$array%$limit" --cpus-per-task="$cpus" ${task_opts[@]+"${task_opts[@]}"} \
    --output="$out/slurm/sweep_%A_%a.out" --open-mode=append --export="$vars" \
    "$here/sweep.sbatch" ${sweep_args[@]+"${sweep_args[@]}"})
sweep_job=${sweep_job%%;*}
echo "sweep_job=$sweep_job"
echo "submit.sh: shards $array of $n of $scenario into $out (array job $sweep_job, $limit at once)" >&2
if [ "$merge" = 1 ]; then
    merge_job=$(sbatch --parsable --dependency="afterany:$sweep_job" \
        --output="$out/slurm/merge_%j.out" --export="$vars" "$here/merge.sbatch")
    merge_job=${merge_job%%;*}
    echo "merge_job=$merge_job"
    echo "submit.sh: merge job $merge_job runs when the array has ended; its log: $out/slurm/merge_$merge_job.out" >&2
fi
