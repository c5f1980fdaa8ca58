#!/usr/bin/env bash
# One shard of an implab sweep: a task of a Slurm job array.
#
# Submitted by submit.sh (which sets the variables below) as
#   sbatch --array=0-(N-1)%LIMIT --export=ALL,IMPLAB_SCENARIO=...,IMPLAB_OUT=...,IMPLAB_SHARD_COUNT=N \
#       sweep.sbatch [implab sweep options...]
# Task K runs shard K of N (runs i with i mod N == K) into $IMPLAB_OUT/shard_K_of_N/,
# which must be on a filesystem that every node and the merge job see.
# It always passes --resume: a requeued or resubmitted task keeps the rows its
# earlier attempt finished, and refuses (exit 2) a folder of another scenario.
# The script's own arguments go to `implab sweep` as they are (e.g. --case pd,
# --trace, --video-runs 0,3).
#
# Variables:
#   IMPLAB_SCENARIO     the scenario file (absolute path, or relative to the submit folder)
#   IMPLAB_OUT          the sweep's output folder on the shared filesystem
#   IMPLAB_SHARD_COUNT  N, the number of shards (so that a resubmission of some
#                       task ids, e.g. --array=3,7, still names shards 3 and 7 of N)
#   IMPLAB              the implab command (default: implab on PATH): a binary,
#                       or a command with arguments split at spaces, e.g.
#                       "apptainer exec --bind /shared implab.sif implab" (no
#                       word may hold a space or quotes: they are not parsed)
#   IMPLAB_BREAK_LOCK   1 to pass --break-lock (a lock left by a task whose node died)
#SBATCH --job-name=implab-sweep
#SBATCH --cpus-per-task=4
#SBATCH --requeue
#SBATCH --open-mode=append
set -uo pipefail
: "${IMPLAB_SCENARIO:?set IMPLAB_SCENARIO (submit.sh does)}"
: "${IMPLAB_OUT:?set IMPLAB_OUT (submit.sh does)}"
: "${IMPLAB_SHARD_COUNT:?set IMPLAB_SHARD_COUNT (submit.sh does)}"
export IMPLAB_SHARD_COUNT
# the command as words, split at whitespace only (no globbing, no quotes, no eval)
read -r -a implab <<< "${IMPLAB:-implab}"
[ "${#implab[@]}" -gt 0 ] || implab=(implab)
extra=()
if [ "${IMPLAB_BREAK_LOCK:-0}" = 1 ]; then extra+=(--break-lock); fi
# a requeued task appends to its log (--open-mode=append): each attempt says which it is
echo "implab shard ${SLURM_ARRAY_TASK_ID:-?}/${IMPLAB_SHARD_COUNT} on $(hostname)" \
    "(job ${SLURM_JOB_ID:-?}, attempt $((${SLURM_RESTART_COUNT:-0} + 1)), $(date -u +%FT%TZ))"
"${implab[@]}" sweep "$IMPLAB_SCENARIO" --out "$IMPLAB_OUT" --shard env --resume \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" --yes ${extra[@]+"${extra[@]}"} "$@"
rc=$?
# exit 1: every run has its row, some of them diverged or failed; that is a
# result of the sweep, not a failure of the task (the merge job needs it)
if [ "$rc" -eq 1 ]; then
    echo "implab: some runs diverged or failed; their rows say why"
    exit 0
fi
if [ "$rc" -eq 127 ]; then
    echo "implab: the command \`${implab[*]}\` was not found (IMPLAB=${IMPLAB:-})" >&2
fi
exit "$rc"
