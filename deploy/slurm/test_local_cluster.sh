#!/usr/bin/env bash
# Runs a sharded sweep on a real, one-node Slurm cluster started here and
# checks the merged summary against the single-machine sweep, byte for byte.
# The tasks run implab the way a non-Debian cluster does, through a command of
# several words: IMPLAB="apptainer exec --bind DIR implab.sif implab", where
# `apptainer` is a stand-in here (a shim that runs the command after the
# image, as `apptainer exec` runs it inside the container).
#
#   deploy/slurm/test_local_cluster.sh [implab binary]   (default target/release/implab)
#
# Needs root and Debian's slurm-wlm and munge (apt-get install slurm-wlm munge).
# Everything lives in a temporary folder: a munge key and munged on its own
# socket, slurm.conf, slurmctld and slurmd with their state, spool, pid and
# log files (no systemd; proctrack/linuxproc, task/none, no accounting). The
# daemons are stopped on every exit. If Slurm cannot run here the script says
# `SKIP: ...` with the reason and exits 0; a mismatch or a failed job exits 1.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
implab=$(realpath "${1:-$root/target/release/implab}")
shards=8
timeout_s=${IMPLAB_SLURM_TIMEOUT_S:-300}

skip() {
    echo "SKIP: Slurm cluster test: $*"
    exit 0
}
fail() {
    echo "FAIL: Slurm cluster test: $*" >&2
    exit 1
}

[ -x "$implab" ] || fail "no implab binary at $implab (cargo build --release)"
[ "$(id -u)" = 0 ] || skip "needs root (slurmd starts the jobs' processes as their users)"
for b in munged munge slurmctld slurmd sbatch squeue scontrol; do
    command -v "$b" > /dev/null || skip "$b is not installed (apt-get install slurm-wlm munge)"
done

tmp=$(mktemp -d /tmp/implab-slurm.XXXXXX)
chmod 755 "$tmp"
node=$(hostname -s)
export SLURM_CONF="$tmp/etc/slurm.conf"
keep_logs=0

stop_pid_file() {
    local f=$1 pid
    [ -f "$f" ] || return 0
    pid=$(cat "$f" 2> /dev/null || true)
    [ -n "$pid" ] || return 0
    kill "$pid" 2> /dev/null || return 0
    for _ in $(seq 50); do
        kill -0 "$pid" 2> /dev/null || return 0
        sleep 0.1
    done
    kill -9 "$pid" 2> /dev/null || true
}
cleanup() {
    local rc=$?
    stop_pid_file "$tmp/run/slurmd.pid"
    stop_pid_file "$tmp/run/slurmctld.pid"
    stop_pid_file "$tmp/munge/munged.pid"
    if [ "$rc" -ne 0 ] || [ "$keep_logs" = 1 ]; then
        for log in "$tmp"/log/*.log "$tmp"/out/slurm/*.out; do
            [ -f "$log" ] || continue
            echo "---- $log (last 30 lines)" >&2
            tail -n 30 "$log" >&2
        done
    fi
    rm -rf "$tmp"
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

mkdir -p "$tmp"/{etc,run,log,state,spool,munge,out}
chmod 700 "$tmp/munge"

# munge: a fresh key, munged on its own socket
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
socket="$tmp/munge/munge.socket"
munged --force --key-file="$tmp/munge/munge.key" --socket="$socket" \
    --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" \
    --seed-file="$tmp/munge/munged.seed" \
    || skip "munged does not start here: $(tail -n 3 "$tmp/log/munged.log" 2> /dev/null | tr '\n' ' ')"
for _ in $(seq 50); do [ -S "$socket" ] && break; sleep 0.1; done
munge --socket="$socket" -n | unmunge --socket="$socket" > /dev/null \
    || skip "munge cannot encode and decode a credential here"

# free ports for the two daemons
port_free() { ! (exec 3<> "/dev/tcp/127.0.0.1/$1") 2> /dev/null; }
base=$((20000 + $$ % 20000))
while ! port_free "$base" || ! port_free $((base + 1)); do base=$((base + 2)); done

cpus=$(nproc)
cat > "$SLURM_CONF" << EOF
ClusterName=implabtest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$base
SlurmdPort=$((base + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
MinJobAge=600
SchedulerParameters=sched_interval=2
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld -i || skip "slurmctld does not start here: $(tail -n 3 "$tmp/log/slurmctld.log" 2> /dev/null | tr '\n' ' ')"
slurmd -N "$node" || skip "slurmd does not start here: $(tail -n 3 "$tmp/log/slurmd.log" 2> /dev/null | tr '\n' ' ')"
ready=0
for _ in $(seq 60); do
    if sinfo -h -n "$node" -o '%T' 2> /dev/null | grep -Eq '^(idle|mixed|allocated)'; then
        ready=1
        break
    fi
    sleep 1
done
[ "$ready" = 1 ] || skip "the node did not become idle within 60 s: $(sinfo -h -o '%T %E' 2>&1 | tr '\n' ' ')"
echo "slurm: one-node cluster up ($node, $cpus CPUs, ports $base-$((base + 1)))"

# the sweep: 8 short runs (two inner loops x two stiffnesses x two seeds), one per shard
scenario="$tmp/sweep.toml"
sed -e 's/approach_s = 2.0/approach_s = 0.5/' -e 's/descend_s = 2.0/descend_s = 1.0/' \
    -e 's/press_s = 3.0/press_s = 0.5/' -e 's/retract_s = 1.0/retract_s = 0.3/' \
    -e "s#\.\./assets/#$root/assets/#g" -e '/^\[expect\]/,$d' \
    "$root/scenarios/press_and_hold.toml" > "$scenario"
cat >> "$scenario" << 'EOF'

[sweep]
seeds = 2

[[sweep.grid]]
key = "controller.inner"
values = ["tdc", "tdc_pid"]

[[sweep.grid]]
key = "table.stiffness_n_m"
values = [2.0e4, 1.0e5]
EOF

# an Apptainer stand-in: `apptainer exec [--bind X]... IMAGE CMD ARGS...` runs CMD ARGS
mkdir -p "$tmp/bin"
cat > "$tmp/bin/apptainer" << 'SHIM'
#!/usr/bin/env bash
[ "${1:-}" = exec ] || { echo "apptainer shim: only exec" >&2; exit 64; }
shift
while [ "${1:-}" = --bind ] || [ "${1:-}" = -B ]; do shift 2; done
[ -f "${1:-}" ] || { echo "apptainer shim: no image ${1:-}" >&2; exit 255; }
shift
exec "$@"
SHIM
chmod 755 "$tmp/bin/apptainer"
touch "$tmp/implab.sif"
command="$tmp/bin/apptainer exec --bind $tmp $tmp/implab.sif $implab"
echo "slurm: IMPLAB=\"$command\""

submitted=$(IMPLAB="$command" "$root/deploy/slurm/submit.sh" --cpus 1 --limit 4 \
    "$scenario" "$tmp/out/cluster" "$shards")
sweep_job=$(echo "$submitted" | sed -n 's/^sweep_job=//p')
merge_job=$(echo "$submitted" | sed -n 's/^merge_job=//p')
[ -n "$sweep_job" ] && [ -n "$merge_job" ] || fail "submit.sh printed no job ids: $submitted"

# meanwhile, the same sweep on this machine alone
"$implab" sweep "$scenario" --out "$tmp/out/single" --jobs 1 > "$tmp/log/single.log" 2>&1 \
    || fail "the single-machine sweep failed: $(tail -n 5 "$tmp/log/single.log")"

state() { scontrol -o show job "$1" 2> /dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2; }
start=$(date +%s)
while :; do
    s=$(state "$merge_job")
    case "$s" in
        COMPLETED) break ;;
        FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE)
            keep_logs=1
            fail "the merge job $merge_job ended $s" ;;
    esac
    if [ $(($(date +%s) - start)) -gt "$timeout_s" ]; then
        keep_logs=1
        squeue >&2 || true
        fail "the jobs did not finish within $timeout_s s (merge job state: ${s:-unknown})"
    fi
    sleep 2
done
elapsed=$(($(date +%s) - start))

tasks=$(scontrol -o show job "$sweep_job" | grep -c 'JobState=COMPLETED' || true)
[ "$tasks" -eq "$shards" ] || { keep_logs=1; fail "$tasks of $shards array tasks completed"; }
for k in $(seq 0 $((shards - 1))); do
    [ -f "$tmp/out/cluster/shard_${k}_of_${shards}/summary.csv" ] || fail "shard $k wrote no summary"
    grep -q "attempt 1" "$tmp/out/cluster/slurm/sweep_${sweep_job}_${k}.out" \
        || fail "task $k's log sweep_${sweep_job}_${k}.out does not name its attempt"
done
cmp "$tmp/out/cluster/summary.csv" "$tmp/out/single/summary.csv" \
    || { keep_logs=1; fail "the merged summary differs from the single-machine sweep's"; }
echo "PASS: Slurm cluster test: $shards array tasks and the dependent merge job in ${elapsed} s, implab run as \`apptainer exec --bind DIR IMAGE implab\`; the merged summary.csv ($(($(wc -l < "$tmp/out/single/summary.csv") - 1)) runs) is byte-identical to the single-machine sweep's"
