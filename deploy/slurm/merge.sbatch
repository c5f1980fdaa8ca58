#!/usr/bin/env bash
# Joins the shards of an implab sweep: the job submit.sh makes depend on the
# array (afterany, so that it also runs when some tasks failed and then names
# their missing runs with the commands that re-run them).
#
# Variables: IMPLAB_OUT (the sweep's output folder), IMPLAB (the implab
# command, default implab on PATH; a command with arguments is split at
# spaces, as in sweep.sbatch).
#SBATCH --job-name=implab-merge
#SBATCH --cpus-per-task=1
set -uo pipefail
: "${IMPLAB_OUT:?set IMPLAB_OUT (submit.sh does)}"
read -r -a implab <<< "${IMPLAB:-implab}"
[ "${#implab[@]}" -gt 0 ] || implab=(implab)
"${implab[@]}" merge "$IMPLAB_OUT"
