#!/usr/bin/env bash
# A single-node Slurm cluster for the tests: munge, slurmctld and slurmd started as root,
# without systemd, everything (config, state, sockets, logs) inside one folder.
#
#     tests/slurm/cluster.sh start DIR [PID]  # prints nothing on success; DIR/env sets SLURM_CONF
#     tests/slurm/cluster.sh stop DIR         # stops every daemon that start left a pid file for
#     tests/slurm/cluster.sh logs DIR         # the end of each daemon's log (debug level), for a failure
#
# With PID (the test's process), a watchdog stops the cluster as soon as that process is
# gone, so a test killed by its timeout (SIGKILL: no trap runs) leaves no daemon behind.
#
# start exits 77 (the skip status) when it cannot run here: not root, or Debian's slurmctld,
# slurmd, slurm-client or munge missing; any other failure exits 1 with the daemons' logs.
# The ports are derived from the process id, so two clusters on one machine do not meet.
set -euo pipefail

cmd=${1:-}
dir=${2:-}
[ -n "$cmd" ] && [ -n "$dir" ] || { echo "usage: $0 start|stop|logs DIR" >&2; exit 2; }

# The slurmstepd processes of this cluster (their environment names its slurm.conf) and
# everything they started, children before parents.
step_processes() {
    for env in /proc/[0-9]*/environ; do
        pid=${env#/proc/}
        pid=${pid%/environ}
        [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = slurmstepd ] || continue
        tr '\0' '\n' <"$env" 2>/dev/null | grep -qx "SLURM_CONF=$dir/slurm.conf" || continue
        descendants "$pid"
        echo "$pid"
    done
    return 0
}
descendants() {
    for child in $(ps -o pid= --ppid "$1" 2>/dev/null); do
        descendants "$child"
        echo "$child"
    done
}

stop() {
    # Jobs first, so that no slurmstepd is left waiting for a slurmd that is gone.
    if [ -s "$dir/run/slurmctld.pid" ]; then
        SLURM_CONF="$dir/slurm.conf" timeout 10 scancel --full --quiet --user=root 2>/dev/null || true
        for _ in $(seq 30); do
            [ -z "$(SLURM_CONF="$dir/slurm.conf" timeout 2 squeue -h 2>/dev/null)" ] && break
            sleep 0.1
        done
    fi
    # The daemons were started by start and wrote their pids here; nothing else is touched.
    for name in watchdog slurmd slurmctld munged; do
        pidfile="$dir/run/$name.pid"
        [ -s "$pidfile" ] || continue
        pid=$(cat "$pidfile")
        [ "$pid" != "$$" ] || { rm -f "$pidfile"; continue; }  # the watchdog stopping the cluster
        kill "$pid" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null || true
        rm -f "$pidfile"
    done
    for pid in $(step_processes); do kill -9 "$pid" 2>/dev/null || true; done
}

# The last lines of each daemon's log; every error line of slurmd and slurmctld besides
# (a refused launch is logged once, long before the end).
logs() {
    for log in "$dir"/log/*.log; do
        [ -f "$log" ] || continue
        echo "--- $log: errors"
        grep -a 'error' "$log" | grep -av 'pmix' | tail -40 || true
        echo "--- $log: the last 60 lines"
        tail -60 "$log"
    done
}

if [ "$cmd" = stop ]; then
    stop
    exit 0
fi
if [ "$cmd" = logs ]; then
    logs
    exit 0
fi
if [ "$cmd" = watch ]; then
    while kill -0 "${3:?}" 2>/dev/null; do sleep 1; done
    stop
    exit 0
fi
watch=${3:-}
[ "$cmd" = start ] || { echo "usage: $0 start|stop|logs DIR" >&2; exit 2; }

skip() { echo "slurm cluster: $*" >&2; exit 77; }
[ "$(id -u)" -eq 0 ] || skip "not root (munged and slurmd are started as root)"
for tool in munged slurmctld slurmd sbatch squeue scontrol sinfo; do
    command -v "$tool" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin command -v "$tool" >/dev/null 2>&1 ||
        skip "$tool is not installed (scripts/deps.sh installs slurmctld slurmd slurm-client munge)"
done
export PATH=$PATH:/usr/sbin

fail() {
    echo "slurm cluster: $*" >&2
    logs >&2
    stop
    exit 1
}
trap 'fail "start failed at line $LINENO"' ERR

mkdir -p "$dir"/{run,log,state,spool,munge}
chmod 0755 "$dir" "$dir/munge" "$dir/run" "$dir/log"
host=$(hostname -s)
base=$((20000 + ($$ % 10000) * 3))
socket="$dir/munge/munge.socket"

# munge: its own key (0400) and socket folder (0755), as munged insists.
head -c 1024 /dev/urandom >"$dir/munge/munge.key"
chmod 0400 "$dir/munge/munge.key"
munged --force --socket="$socket" --key-file="$dir/munge/munge.key" --pid-file="$dir/run/munged.pid" \
    --log-file="$dir/log/munged.log" --seed-file="$dir/munge/munged.seed" ||
    fail "munged did not start"

cpus=$(nproc)
cat >"$dir/slurm.conf" <<CONF
ClusterName=comptest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$base
SlurmdPort=$((base + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=debug
SlurmdDebug=debug
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
MailProg=/bin/true
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MinJobAge=300
KillWait=2
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=comp Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
echo "export SLURM_CONF=$dir/slurm.conf" >"$dir/env"
export SLURM_CONF="$dir/slurm.conf"

start_watchdog() {
    [ -n "${watch:-}" ] || return 0
    nohup "$0" watch "$dir" "$watch" >/dev/null 2>&1 &
    echo $! >"$dir/run/watchdog.pid"
}

# -i: no state from an earlier cluster in this folder.
slurmctld -i -f "$SLURM_CONF" || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" -N "$host" || fail "slurmd did not start"
for _ in $(seq 100); do
    state=$(sinfo -h -n "$host" -o %t 2>/dev/null || true)
    case "$state" in idle*|mix*|alloc*) trap - ERR; start_watchdog; exit 0 ;; esac
    sleep 0.2
done
fail "the node did not become idle in 20 s (state: '${state:-none}')"
