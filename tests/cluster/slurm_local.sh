#!/usr/bin/env bash
# A real single-node Slurm on this machine, from Debian's packages, all on localhost.
#
#   tests/cluster/slurm_local.sh start    install slurm-wlm + munge if missing, write slurm.conf
#                                         into the state dir, start munged, slurmctld, slurmd,
#                                         wait until `sinfo` shows the node idle
#   tests/cluster/slurm_local.sh stop     cancel our jobs, stop the daemons we started (pid files)
#   tests/cluster/slurm_local.sh status   print the daemons' state and `sinfo`
#   tests/cluster/slurm_local.sh env      print `export SLURM_CONF=...` for the client commands
#
# Every command is idempotent. Needs root (apt-get, munged as user munge, slurmd as root).
# State (slurm.conf, spool, pid files, logs, jobcomp.txt) lives in $IPMC_SLURM_STATE
# (default /tmp/ipmc-slurm). No accounting database: finished jobs are recorded by Slurm in
# $IPMC_SLURM_STATE/jobcomp.txt (JobCompType=jobcomp/filetxt), and MinJobAge=600 keeps them
# visible to `squeue`, which Snakemake's executor then uses for job status
# (`--slurm-status-command squeue`). Recipe: /work/shared/docs/slurm-local.md.
set -euo pipefail

STATE=${IPMC_SLURM_STATE:-/tmp/ipmc-slurm}
CONF=$STATE/slurm.conf
export SLURM_CONF=$CONF
HOST=$(hostname -s)
MUNGE_PID=/run/munge/munged.pid
ETC_CONF=/etc/slurm/slurm.conf
WAIT_S=${IPMC_SLURM_WAIT_S:-60}

log() { echo "slurm_local: $*" >&2; }

alive() { # alive PIDFILE -> 0 when the pid in PIDFILE is a running process
    [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null
}

install_packages() {
    local need=()
    command -v slurmctld >/dev/null 2>&1 || need+=(slurm-wlm)
    command -v munged >/dev/null 2>&1 || need+=(munge)
    if [ ${#need[@]} -gt 0 ]; then
        log "installing ${need[*]} (apt-get)"
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
    fi
}

write_conf() {
    local cpus mem
    # the cores this process may use: `nproc` also honours OMP_NUM_THREADS and
    # OMP_THREAD_LIMIT, which a caller may set to one thread per process
    cpus=$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)
    # A little below the machine's total memory, else slurmd rejects the node as too small.
    mem=$(free -m | awk '/^Mem:/ {print int($2 * 0.95)}')
    mkdir -p "$STATE/statesave" "$STATE/spool"
    cat >"$CONF" <<EOF
# Written by tests/cluster/slurm_local.sh: a single-node Slurm on localhost, no accounting.
ClusterName=ipmclocal
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$STATE/statesave
SlurmdSpoolDir=$STATE/spool
SlurmctldPidFile=$STATE/slurmctld.pid
SlurmdPidFile=$STATE/slurmd.pid
SlurmctldLogFile=$STATE/slurmctld.log
SlurmdLogFile=$STATE/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$STATE/jobcomp.txt
MinJobAge=600
MpiDefault=none
ReturnToService=2
MailProg=/bin/true
# Jobs that ask for no memory get 1 GiB per CPU, not the whole node.
DefMemPerCPU=1024
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
    # Client commands read $SLURM_CONF; programs that do not inherit it (or a user's shell)
    # find it at the default path, which we claim only when nobody else uses it.
    if [ ! -e "$ETC_CONF" ] && [ ! -L "$ETC_CONF" ]; then
        mkdir -p "$(dirname "$ETC_CONF")"
        ln -s "$CONF" "$ETC_CONF"
    fi
}

start_munge() {
    if alive "$MUNGE_PID"; then
        return
    fi
    mkdir -p /run/munge
    chown munge:munge /run/munge
    chmod 0755 /run/munge
    runuser -u munge -- /usr/sbin/munged
    touch "$STATE/munged.ours" # stop only a munged that this script started
    for _ in $(seq 50); do
        munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && return
        sleep 0.1
    done
    log "munged did not answer"
    return 1
}

wait_idle() {
    local state=""
    for _ in $(seq "$((WAIT_S * 2))"); do
        state=$(sinfo -h -N -n "$HOST" -o %t 2>/dev/null || true)
        case "$state" in
        idle | mix | alloc) return 0 ;; # a trailing "*" would mean "not responding"
        drain* | down*) scontrol update nodename="$HOST" state=resume 2>/dev/null || true ;;
        esac
        sleep 0.5
    done
    log "node $HOST not idle after ${WAIT_S}s (state '${state}'); see $STATE/slurm*.log"
    return 1
}

cmd_start() {
    [ "$(id -u)" -eq 0 ] || { log "needs root"; return 1; }
    install_packages
    mkdir -p "$STATE"
    if alive "$STATE/slurmctld.pid" && alive "$STATE/slurmd.pid"; then
        wait_idle
        log "already running (SLURM_CONF=$CONF)"
        return
    fi
    # A fresh start forgets the previous run's jobs and node state (jobcomp.txt is kept).
    rm -rf "$STATE/statesave" "$STATE/spool"
    write_conf
    start_munge
    alive "$STATE/slurmctld.pid" || slurmctld -f "$CONF"
    alive "$STATE/slurmd.pid" || slurmd -f "$CONF"
    wait_idle
    log "up: node $HOST idle, partition debug (SLURM_CONF=$CONF)"
}

stop_pidfile() { # stop_pidfile PIDFILE NAME
    local pid
    alive "$1" || { rm -f "$1"; return 0; }
    pid=$(cat "$1")
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 100); do
        kill -0 "$pid" 2>/dev/null || { rm -f "$1"; return 0; }
        sleep 0.1
    done
    log "$2 ($pid) ignored SIGTERM, sending SIGKILL"
    kill -9 "$pid" 2>/dev/null || true
    rm -f "$1"
}

cmd_stop() {
    if alive "$STATE/slurmctld.pid"; then
        # Jobs of this throw-away cluster only; give their steps a moment to end.
        local ids
        ids=$(squeue -h -o %i 2>/dev/null || true)
        # shellcheck disable=SC2086  # one argument per job id
        [ -n "$ids" ] && scancel --quiet $ids 2>/dev/null || true
        for _ in $(seq 50); do
            [ -z "$(squeue -h -t RUNNING,PENDING,COMPLETING -o %i 2>/dev/null)" ] && break
            sleep 0.2
        done
    fi
    stop_pidfile "$STATE/slurmd.pid" slurmd
    stop_pidfile "$STATE/slurmctld.pid" slurmctld
    if [ -e "$STATE/munged.ours" ]; then
        stop_pidfile "$MUNGE_PID" munged
        rm -f "$STATE/munged.ours"
    fi
    if [ -L "$ETC_CONF" ] && [ "$(readlink "$ETC_CONF")" = "$CONF" ]; then
        rm -f "$ETC_CONF"
    fi
    log "stopped"
}

cmd_status() {
    local rc=0 name
    for name in slurmctld slurmd; do
        if alive "$STATE/$name.pid"; then
            echo "$name: running (pid $(cat "$STATE/$name.pid"))"
        else
            echo "$name: stopped"
            rc=1
        fi
    done
    if alive "$MUNGE_PID"; then echo "munged: running (pid $(cat "$MUNGE_PID"))"; else echo "munged: stopped"; fi
    [ $rc -eq 0 ] && sinfo
    return $rc
}

case "${1:-}" in
start) cmd_start ;;
stop) cmd_stop ;;
status) cmd_status ;;
env) echo "export SLURM_CONF=$CONF" ;;
*)
    echo "usage: $0 start|stop|status|env" >&2
    exit 2
    ;;
esac
