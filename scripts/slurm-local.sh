#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for the sweep's CI check (scripts/slurm-sweep-check.sh):
# Debian's slurmctld + slurmd + slurm-client and munge, a slurm.conf for localhost with 2 CPUs and no
# cgroups (containers often have no writable cgroup tree), the daemons started directly (no systemd),
# then wait until `sinfo` shows the node idle. Idempotent: a cluster already up is left as it is.
#
# Needs root (it installs packages and writes /etc/slurm). Environment:
#   SLURM_LOCAL_CPUS  CPUs the node offers (default 2)
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive

cpus=${SLURM_LOCAL_CPUS:-2}
node=$(hostname -s)
conf=/etc/slurm/slurm.conf
logs=/var/log/slurm

idle() { sinfo -h -N -n "$node" -o '%T' 2>/dev/null | grep -qx 'idle'; }

if command -v sinfo >/dev/null && command -v slurmd >/dev/null && idle; then
    echo "slurm-local: node $node already idle"
    exit 0
fi

need=()
for pkg in slurmctld slurmd slurm-client munge; do
    dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if ((${#need[@]})); then
    echo "slurm-local: installing ${need[*]}"
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

# munge: a key (the package makes one; make it if not), its run directory, the daemon as user munge.
if [[ ! -s /etc/munge/munge.key ]]; then
    mungekey --create --keyfile=/etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
fi
install -d -o munge -g munge -m 0755 /run/munge
install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge
if ! munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
    runuser -u munge -- /usr/sbin/munged
    for _ in $(seq 50); do munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
fi
munge -n </dev/null | unmunge >/dev/null

install -d -m 0755 /etc/slurm "$logs" /var/spool/slurmctld /var/spool/slurmd
wanted=$(cat <<EOF
# Written by scripts/slurm-local.sh: one node ($node, $cpus CPUs), no cgroups, no accounting.
ClusterName=peristalsis
SlurmctldHost=$node(127.0.0.1)
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=$logs/slurmctld.log
SlurmdLogFile=$logs/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
)
changed=0
if [[ ! -f $conf ]] || [[ "$(cat "$conf")" != "$wanted" ]]; then
    printf '%s\n' "$wanted" >"$conf"
    changed=1
fi

# Whether the daemon of pid file $1 runs: the pid alive AND still that daemon (a pid left by an
# earlier boot's daemon may since belong to another process, even a kernel thread).
alive() {
    [[ -f $1 ]] || return 1
    local pid
    pid=$(cat "$1")
    kill -0 "$pid" 2>/dev/null && [[ $(cat "/proc/$pid/comm" 2>/dev/null) == "$(basename "$1" .pid)" ]]
}
stop() {
    if alive "$1"; then
        kill "$(cat "$1")"
        for _ in $(seq 50); do alive "$1" || break; sleep 0.1; done
    fi
}
if ((changed)); then
    # A new configuration: restart what runs with the old one.
    stop /run/slurmd.pid
    stop /run/slurmctld.pid
fi
alive /run/slurmctld.pid || slurmctld
for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q 'is UP' && break; sleep 0.2; done
alive /run/slurmd.pid || slurmd

for _ in $(seq 150); do
    if idle; then
        echo "slurm-local: node $node idle ($cpus CPUs)"
        sinfo
        exit 0
    fi
    # A node that was down (an earlier run's daemons killed) comes back once slurmd answers.
    state=$(sinfo -h -N -n "$node" -o '%T' 2>/dev/null || true)
    case $state in down* | drain*) scontrol update nodename="$node" state=resume 2>/dev/null || true ;; esac
    sleep 0.2
done
echo "slurm-local: node $node did not become idle; logs:" >&2
tail -n 20 "$logs/slurmctld.log" "$logs/slurmd.log" >&2 || true
sinfo >&2 || true
exit 1
