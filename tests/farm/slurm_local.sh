#!/usr/bin/env bash
# A single-node Slurm for the farm test (../shared/notes/slurm-single-node.md): munged, slurmctld and slurmd
# on this host, everything under DIR, as root, no systemd or cgroups.
#   slurm_local.sh start DIR   (prints "export SLURM_CONF=DIR/slurm.conf"; status 1 with the reason when it cannot start)
#   slurm_local.sh stop DIR
set -u
cmd=$1 dir=$2
case $cmd in
start)
    for t in munged slurmctld slurmd sbatch squeue; do
        command -v "$t" >/dev/null || { echo "no $t (apt-get install slurm-wlm munge)"; exit 1; }
    done
    [ "$(id -u)" = 0 ] || { echo "a test Slurm needs root (its daemons run as root)"; exit 1; }
    mkdir -p "$dir/state" "$dir/spool" "$dir/log"
    # munge: a key of our own unless one is running already.
    if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
        mkdir -p /etc/munge /run/munge /var/lib/munge /var/log/munge
        [ -s /etc/munge/munge.key ] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
        chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge
        chmod 400 /etc/munge/munge.key
        su -s /bin/sh munge -c /usr/sbin/munged || { echo "munged does not start"; exit 1; }
        touch "$dir/started-munged"
        for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
        munge -n | unmunge >/dev/null 2>&1 || { echo "munge -n | unmunge fails"; exit 1; }
    fi
    host=$(hostname -s)
    cpus=$(nproc)
    mem=$(awk '/MemTotal/ { print int($2 / 1024 * 0.8) }' /proc/meminfo)
    cat >"$dir/slurm.conf" <<CONF
ClusterName=brumetest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=${SLURMCTLD_PORT:-6817}
SlurmdPort=${SLURMD_PORT:-6818}
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
MinJobAge=600
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    export SLURM_CONF=$dir/slurm.conf
    slurmctld -f "$SLURM_CONF" || { echo "slurmctld does not start: $(tail -3 "$dir/log/slurmctld.log" 2>/dev/null)"; exit 1; }
    slurmd -f "$SLURM_CONF" || { echo "slurmd does not start: $(tail -3 "$dir/log/slurmd.log" 2>/dev/null)"; exit 1; }
    for _ in $(seq 100); do
        sinfo -h -o %t 2>/dev/null | grep -q idle && { echo "export SLURM_CONF=$SLURM_CONF"; exit 0; }
        sleep 0.2
    done
    echo "the node is not idle after 20 s: $(sinfo -h 2>&1 | head -1); $(tail -2 "$dir/log/slurmd.log" 2>/dev/null)"
    exit 1
    ;;
stop)
    # Each daemon is stopped and waited for (up to 10 s), so that its folder can go.
    pids=()
    for p in slurmd slurmctld; do
        [ -s "$dir/$p.pid" ] && pids+=("$(cat "$dir/$p.pid")")
    done
    if [ -e "$dir/started-munged" ] && [ -s /run/munge/munged.pid ]; then pids+=("$(cat /run/munge/munged.pid)"); fi
    for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null; done
    for _ in $(seq 100); do
        alive=0
        for pid in "${pids[@]}"; do [ -d "/proc/$pid" ] && [ "$(cut -d' ' -f3 "/proc/$pid/stat" 2>/dev/null)" != Z ] && alive=1; done
        [ "$alive" = 0 ] && break
        sleep 0.1
    done
    exit 0
    ;;
esac
echo "usage: slurm_local.sh start|stop DIR"
exit 2
