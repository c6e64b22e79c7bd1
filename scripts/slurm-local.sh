#!/usr/bin/env bash
# A real single-node SLURM cluster on this machine, for trying and testing the project's sweeps
# (hydra/launcher=slurm_cluster). Run as root.
#
#   scripts/slurm-local.sh up       install slurm-wlm and munge when missing (apt-get), write the
#                                   config under a temporary folder, start munged, slurmctld and
#                                   slurmd, record their pids, wait until the node is idle
#   scripts/slurm-local.sh env      the shell lines that point sbatch/squeue/scancel (and
#                                   submitit) at the cluster: eval "$(scripts/slurm-local.sh env)"
#   scripts/slurm-local.sh status   the recorded daemons (running or not) and sinfo
#   scripts/slurm-local.sh down     stop the recorded pids (and only those), remove the folder
#
# The cluster: one node with CPUs=2, ProctrackType=proctrack/linuxproc, TaskPlugin=task/none,
# no accounting, its own munge key and socket, ports RRC_SLURM_PORT and RRC_SLURM_PORT + 1
# (default 16817), everything under RRC_SLURM_DIR (default ${TMPDIR:-/tmp}/rrc-slurm-local).
#
# sacct: with no accounting the real sacct only answers "accounting storage is disabled", and
# submitit (which asks sacct for the state of each job) logs "Bypassing sacct error ... status
# may be inaccurate" and never sees a job that ended without a result (a cancelled one) as
# finished. `env` therefore puts first on PATH a small sacct (scripts/slurm-local-sacct) that
# answers the same query from slurmctld's job table (scontrol). On a cluster with accounting the
# real sacct answers and nothing of this is needed.
set -euo pipefail

STATE_DIR=${RRC_SLURM_DIR:-${TMPDIR:-/tmp}/rrc-slurm-local}
PORT=${RRC_SLURM_PORT:-16817}
SCRIPTS=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
CONF=$STATE_DIR/slurm.conf
PIDS=$STATE_DIR/pids
NODE=$(hostname -s)

say() { echo "slurm-local: $*" >&2; }
die() { say "error: $*"; exit 1; }

install_missing() {
    local missing=()
    command -v slurmctld >/dev/null || missing+=(slurm-wlm)
    command -v munged >/dev/null || missing+=(munge)
    [ ${#missing[@]} -eq 0 ] && return 0
    [ "$(id -u)" -eq 0 ] || die "slurm-wlm/munge are missing and installing them needs root"
    say "installing ${missing[*]} (apt-get)"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
}

write_config() {
    local memory_mb
    memory_mb=$(awk '/^MemTotal:/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
    mkdir -p "$STATE_DIR"/{munge,spool/ctld,spool/d,log,run,bin}
    chmod 755 "$STATE_DIR" "$STATE_DIR/munge"  # munged: the socket folder must be searchable
    dd if=/dev/urandom of="$STATE_DIR/munge/munge.key" bs=1024 count=1 status=none
    chmod 400 "$STATE_DIR/munge/munge.key"
    ln -sf "$SCRIPTS/slurm-local-sacct" "$STATE_DIR/bin/sacct"
    cat >"$CONF" <<EOF
# Written by scripts/slurm-local.sh: a single-node cluster for local sweeps.
ClusterName=rrc-local
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$STATE_DIR/munge/munge.socket
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
MinJobAge=3600
SlurmdParameters=config_overrides
StateSaveLocation=$STATE_DIR/spool/ctld
SlurmdSpoolDir=$STATE_DIR/spool/d
SlurmctldPidFile=$STATE_DIR/run/slurmctld.pid
SlurmdPidFile=$STATE_DIR/run/slurmd.pid
SlurmctldLogFile=$STATE_DIR/log/slurmctld.log
SlurmdLogFile=$STATE_DIR/log/slurmd.log
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=2 RealMemory=$memory_mb State=UNKNOWN
PartitionName=local Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
}

pid_of() {  # the pid a daemon wrote, waiting for the file
    local file=$1
    for _ in $(seq 100); do
        [ -s "$file" ] && { cat "$file"; return 0; }
        sleep 0.1
    done
    die "no pid file $file (see $STATE_DIR/log)"
}

start_daemons() {
    : >"$PIDS"
    munged --key-file="$STATE_DIR/munge/munge.key" --socket="$STATE_DIR/munge/munge.socket" \
        --pid-file="$STATE_DIR/munge/munged.pid" --log-file="$STATE_DIR/log/munged.log" \
        --seed-file="$STATE_DIR/munge/munged.seed"
    echo "munged $(pid_of "$STATE_DIR/munge/munged.pid")" >>"$PIDS"
    slurmctld -f "$CONF"
    echo "slurmctld $(pid_of "$STATE_DIR/run/slurmctld.pid")" >>"$PIDS"
    slurmd -f "$CONF" -N "$NODE"
    echo "slurmd $(pid_of "$STATE_DIR/run/slurmd.pid")" >>"$PIDS"
}

wait_until_idle() {
    local state=""
    for _ in $(seq 120); do
        state=$(SLURM_CONF=$CONF sinfo -h -n "$NODE" -o %T 2>/dev/null || true)
        case "$state" in
            idle*|mixed*|allocated*) say "up: node $NODE $state (SLURM_CONF=$CONF)"; return 0 ;;
            down*|drain*) SLURM_CONF=$CONF scontrol update nodename="$NODE" state=resume \
                              2>/dev/null || true ;;
        esac
        sleep 0.5
    done
    die "node $NODE not idle after 60 s (state '${state}'); see $STATE_DIR/log"
}

# A recorded pid counts only while it is still that daemon (a pid reused since is not ours).
alive() { [ "$(cat "/proc/$2/comm" 2>/dev/null)" = "$1" ]; }

all_alive() {
    [ -s "$PIDS" ] || return 1
    local name pid
    while read -r name pid; do alive "$name" "$pid" || return 1; done <"$PIDS"
}

cmd_up() {
    [ "$(id -u)" -eq 0 ] || die "up needs root (the daemons run as root)"
    if all_alive; then
        say "already up (SLURM_CONF=$CONF)"
        return 0
    fi
    [ -e "$PIDS" ] && cmd_down
    install_missing
    write_config
    start_daemons
    wait_until_idle
}

cmd_down() {
    if [ ! -e "$PIDS" ]; then
        say "not up (no $PIDS)"
        return 0
    fi
    local names=() pids=() name pid
    while read -r name pid; do names+=("$name"); pids+=("$pid"); done <"$PIDS"
    # The cluster's own jobs end first (through slurmd, which stops their processes).
    if all_alive && SLURM_CONF=$CONF scancel --full --user=root 2>/dev/null; then
        for _ in $(seq 50); do
            [ -z "$(SLURM_CONF=$CONF squeue -h -t RUNNING,COMPLETING 2>/dev/null)" ] && break
            sleep 0.2
        done
    fi
    # slurmd first, munged last: every daemon that still talks to munge stops before it.
    for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
        if ! alive "${names[i]}" "${pids[i]}"; then
            say "${names[i]} (pid ${pids[i]}) was not running"
            continue
        fi
        kill "${pids[i]}" 2>/dev/null || true
        for _ in $(seq 50); do alive "${names[i]}" "${pids[i]}" || break; sleep 0.1; done
        if alive "${names[i]}" "${pids[i]}"; then
            kill -9 "${pids[i]}" 2>/dev/null || true
        fi
        say "stopped ${names[i]} (pid ${pids[i]})"
    done
    rm -rf "$STATE_DIR"
}

cmd_status() {
    if [ ! -e "$PIDS" ]; then
        echo "down"
        return 3
    fi
    local down=0
    while read -r name pid; do
        if alive "$name" "$pid"; then
            echo "$name $pid running"
        else
            echo "$name $pid not running"
            down=1
        fi
    done <"$PIDS"
    SLURM_CONF=$CONF sinfo 2>/dev/null || down=1
    return $((down * 3))
}

cmd_env() {
    [ -e "$CONF" ] || die "not up: run scripts/slurm-local.sh up"
    echo "export SLURM_CONF=$CONF"
    echo "export PATH=$STATE_DIR/bin:\$PATH"
}

case "${1:-}" in
    up) cmd_up ;;
    down) cmd_down ;;
    status) cmd_status ;;
    env) cmd_env ;;
    *) echo "usage: $0 up|down|status|env" >&2; exit 2 ;;
esac
