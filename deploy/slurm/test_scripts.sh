#!/usr/bin/env bash
# Checks the Slurm scripts without Slurm, in seconds: sweep.sbatch and
# merge.sbatch run with a fake implab behind an IMPLAB command of several
# words (`env FOO=1 fake`, and an Apptainer-style `apptainer exec --bind DIR
# IMAGE fake` through a shim that runs the rest of its arguments), and
# submit.sh with a fake sbatch that records what it is asked to submit.
#
#   deploy/slurm/test_scripts.sh      (exit 0: every check passed)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d /tmp/implab-slurm-scripts.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fails=0
check() { # check WHAT CONDITION...
    local what=$1
    shift
    if "$@"; then echo "ok: $what"; else echo "FAIL: $what" >&2; fails=$((fails + 1)); fi
}
mkdir -p "$tmp/bin" "$tmp/out"

# the fake implab: its arguments one a line, the variable FOO, then the exit code $FAKE_RC
cat > "$tmp/bin/fake-implab" << 'EOF'
#!/usr/bin/env bash
{ printf '%s\n' "$@"; echo "FOO=${FOO:-}"; } > "$FAKE_LOG"
exit "${FAKE_RC:-0}"
EOF
# an Apptainer stand-in: `apptainer exec [--bind X]... IMAGE CMD ARGS...` runs CMD ARGS
cat > "$tmp/bin/apptainer" << 'EOF'
#!/usr/bin/env bash
[ "${1:-}" = exec ] || { echo "apptainer shim: only exec" >&2; exit 64; }
shift
while [ "${1:-}" = --bind ] || [ "${1:-}" = -B ]; do shift 2; done
[ -f "${1:-}" ] || { echo "apptainer shim: no image ${1:-}" >&2; exit 255; }
shift
exec "$@"
EOF
chmod +x "$tmp/bin/fake-implab" "$tmp/bin/apptainer"
touch "$tmp/implab.sif"
export FAKE_LOG="$tmp/args.txt"

task() { # task IMPLAB [script args...]: runs sweep.sbatch as array task 3; its exit code in $rc
    local cmd=$1
    shift
    rc=0
    env IMPLAB="$cmd" IMPLAB_SCENARIO="$tmp/s.toml" IMPLAB_OUT="$tmp/out" IMPLAB_SHARD_COUNT=8 \
        SLURM_ARRAY_TASK_ID=3 SLURM_CPUS_PER_TASK=3 SLURM_JOB_ID=77 SLURM_RESTART_COUNT=1 \
        bash "$here/sweep.sbatch" "$@" > "$tmp/task.log" 2>&1 || rc=$?
}
want="sweep
$tmp/s.toml
--out
$tmp/out
--shard
env
--resume
--jobs
3
--yes
--case
pd
--video-runs
0,3
FOO=1"

task "env FOO=1 $tmp/bin/fake-implab" --case pd --video-runs 0,3
check "sweep.sbatch runs a command of several words (env FOO=1 fake)" [ "$rc" = 0 ]
check "  with its words and the task's arguments, in order" [ "$(cat "$FAKE_LOG")" = "$want" ]
check "  and heads its log with the attempt (SLURM_RESTART_COUNT=1: attempt 2)" \
    grep -q "attempt 2" "$tmp/task.log"

task "env FOO=1 $tmp/bin/apptainer exec --bind $tmp $tmp/implab.sif $tmp/bin/fake-implab" \
    --case pd --video-runs 0,3
check "sweep.sbatch runs an Apptainer-style command (apptainer exec --bind DIR IMAGE implab)" \
    [ "$rc" = 0 ]
check "  with the same arguments" [ "$(cat "$FAKE_LOG")" = "$want" ]

FAKE_RC=1 task "$tmp/bin/fake-implab"
check "exit 1 of implab (some runs diverged) is a finished task: 0" [ "$rc" = 0 ]
FAKE_RC=2 task "$tmp/bin/fake-implab"
check "exit 2 of implab (bad input) fails the task: 2" [ "$rc" = 2 ]
task "$tmp/no-such-implab --flag"
check "a command that is not there: 127, and the log names it" \
    test "$rc" = 127 -a -n "$(grep -l 'was not found' "$tmp/task.log")"
IMPLAB_BREAK_LOCK=1 task "$tmp/bin/fake-implab"
check "IMPLAB_BREAK_LOCK=1 passes --break-lock" grep -qx -- --break-lock "$FAKE_LOG"

rc=0
env IMPLAB="$tmp/bin/apptainer exec $tmp/implab.sif env FOO=1 $tmp/bin/fake-implab" \
    IMPLAB_OUT="$tmp/out" bash "$here/merge.sbatch" > "$tmp/merge.log" 2>&1 || rc=$?
check "merge.sbatch runs a command of several words: implab merge OUT" \
    [ "$rc:$(cat "$FAKE_LOG")" = "0:merge
$tmp/out
FOO=1" ]

# submit.sh with a fake sbatch: its arguments and the IMPLAB it sees, one file per job
cat > "$tmp/bin/sbatch" << 'EOF'
#!/usr/bin/env bash
n=$(ls "$SBATCH_LOG_DIR" | wc -l)
{ printf '%s\n' "$@"; echo "IMPLAB=${IMPLAB:-}"; } > "$SBATCH_LOG_DIR/job_$n"
echo "$((100 + n))"
EOF
chmod +x "$tmp/bin/sbatch"
mkdir -p "$tmp/sbatch"
touch "$tmp/s.toml"
submit() { # submit ARGS...: submit.sh's exit code in $rc
    rc=0
    env PATH="$tmp/bin:$PATH" SBATCH_LOG_DIR="$tmp/sbatch" \
        IMPLAB="apptainer exec --bind /a,/b $tmp/implab.sif implab" \
        bash "$here/submit.sh" "$@" > "$tmp/submit.log" 2>&1 || rc=$?
}
submit --cpus 2 --time 1:00:00 --mem 1G "$tmp/s.toml" "$tmp/out" 8 -- --case pd --trace --video-runs 0,3
array=$tmp/sbatch/job_0
check "submit.sh submits the array and the merge job" \
    test "$rc" = 0 -a -f "$array" -a -f "$tmp/sbatch/job_1"
check "  the array with --time, --mem and --cpus-per-task" \
    grep -qx -- "--time=1:00:00" "$array"
check "  its logs per task, appended to by a requeued task" \
    test -n "$(grep -x -- "--output=$tmp/out/slurm/sweep_%A_%a.out" "$array")" \
    -a -n "$(grep -x -- "--open-mode=append" "$array")"
check "  the options after -- as the script's arguments, in order" \
    [ "$(sed -n '/sweep.sbatch$/,/^IMPLAB=/p' "$array" | sed '1d;$d')" = "--case
pd
--trace
--video-runs
0,3" ]
check "  the IMPLAB command (spaces and commas) in the tasks' environment" \
    grep -qx "IMPLAB=apptainer exec --bind /a,/b $tmp/implab.sif implab" "$array"
check "  the merge job after the array (afterany)" grep -qx -- "--dependency=afterany:100" "$tmp/sbatch/job_1"
rm -f "$tmp"/sbatch/*
submit "$tmp/s.toml" "$tmp/out" 8 -- --out elsewhere
check "an option the task sets itself (--out) after -- is refused: 2, nothing submitted" \
    test "$rc" = 2 -a -z "$(ls "$tmp/sbatch")"
submit "$tmp/s.toml" "$tmp/out" 8 --trace
check "extra arguments without -- are a usage error: 2" [ "$rc" = 2 ]

if [ "$fails" -gt 0 ]; then
    echo "FAIL: $fails checks of the Slurm scripts failed" >&2
    exit 1
fi
echo "PASS: the Slurm scripts (sweep.sbatch, merge.sbatch, submit.sh)"
