#!/usr/bin/env bash
# Starts a single-node Slurm on this machine for tests/slurm.rs: a private munged, slurmctld and
# slurmd, all configured under one folder (SPEEDBUMP_SLURM_DIR, default /tmp/speedbump-slurm)
# and on ports of their own, so a machine's own Slurm or MUNGE, if it has one, is not touched.
# Installs Debian's slurm-wlm and munge first when they are missing and this runs as root.
#
# Idempotent: daemons that already answer are kept, so a second run reuses them; a daemon of this
# folder that does not answer is stopped (found by its command line, which names the folder, not
# by a PID file that may be stale) and started again.
# Clients reach this cluster with SLURM_CONF=$SPEEDBUMP_SLURM_DIR/slurm.conf.
#
# Prints `started NAME` on stdout (and nothing else there) for each daemon it launches, munged,
# slurmctld or slurmd, before waiting for it to answer, and nothing for a daemon it reuses: the
# caller stops what this run started, and only that, with `tests/slurm/stop.sh NAME...`, whether
# the start succeeded or not. Exits 0 once `sinfo` shows the node idle, 1 with the daemons' logs
# otherwise.
set -euo pipefail

dir="${SPEEDBUMP_SLURM_DIR:-/tmp/speedbump-slurm}"
host="$(hostname -s)"
user="$(id -un)"
export SLURM_CONF="$dir/slurm.conf"
sock="$dir/munge/munge.socket"

log() { echo "slurm: $*" >&2; }

# Said before the launch, so that a daemon that starts but never answers is still stopped.
started() {
    log "starting $1"
    echo "started $1"
}

fail() {
    log "$*"
    for f in "$dir"/log/*.log; do
        [ -f "$f" ] && { echo "--- $f (last lines)" >&2; tail -n 20 "$f" >&2; }
    done
    exit 1
}

install_packages() {
    local missing=0
    for c in slurmctld slurmd sbatch sinfo munged mungekey; do
        command -v "$c" >/dev/null 2>&1 || missing=1
    done
    [ "$missing" = 0 ] && return 0
    [ "$(id -u)" = 0 ] ||
        fail "slurm-wlm and munge are not installed, and installing them needs root"
    log "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q >&2 || fail "apt-get update failed"
    apt-get install -y -q --no-install-recommends slurm-wlm munge >&2 ||
        fail "apt-get install slurm-wlm munge failed"
}

# our_pids and stop_daemon: the daemons of this folder, found by their command lines.
# shellcheck source=tests/slurm/daemons.sh
source "$(dirname "$0")/daemons.sh"

# sinfo and scontrol ask a controller that is down again and again for seconds (and, without a
# slurm.conf, look for one in DNS first): ping only a controller that has a configuration.
controller_up() {
    [ -f "$SLURM_CONF" ] && command -v scontrol >/dev/null 2>&1 &&
        scontrol ping 2>/dev/null | grep -q "is UP"
}

write_config() {
    local slurmd_user=""
    [ "$(id -u)" = 0 ] || slurmd_user="SlurmdUser=$user"
    cat >"$dir/slurm.conf.new" <<CONF
# Written by tests/slurm/start.sh: one node, this machine, for tests/slurm.rs.
ClusterName=speedbump
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=$user
$slurmd_user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
ReturnToService=2
# Finished jobs stay visible to scontrol for an hour: the test reads their states and exit codes.
MinJobAge=3600
# Two CPUs whatever the machine has (config_overrides keeps the node usable on any count).
SlurmdParameters=config_overrides
NodeName=$host NodeHostname=$host NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
    if ! cmp -s "$dir/slurm.conf.new" "$SLURM_CONF"; then
        # Daemons started with another configuration would not pick it up: start them anew.
        stop_daemon slurmd "$dir/slurmd.pid"
        stop_daemon slurmctld "$dir/slurmctld.pid"
        mv "$dir/slurm.conf.new" "$SLURM_CONF"
    else
        rm -f "$dir/slurm.conf.new"
    fi
}

munge_answers() {
    munge -n -S "$sock" 2>/dev/null | unmunge -S "$sock" >/dev/null 2>&1
}

start_munge() {
    munge_answers && return 0
    stop_daemon munged "$dir/munge/munged.pid"
    rm -f "$sock" "$sock.lock"
    if [ ! -s "$dir/munge/munge.key" ]; then
        mungekey --create --keyfile="$dir/munge/munge.key" >&2 || fail "mungekey failed"
    fi
    chmod 0600 "$dir/munge/munge.key"
    started munged
    munged --socket="$sock" --key-file="$dir/munge/munge.key" \
        --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" \
        --seed-file="$dir/munge/munged.seed" </dev/null >>"$dir/log/munged.log" 2>&1 9>&- ||
        fail "munged did not start"
    for _ in $(seq 50); do
        munge_answers && return 0
        sleep 0.2
    done
    fail "munged does not answer on $sock"
}

start_slurmctld() {
    controller_up && return 0
    stop_daemon slurmctld "$dir/slurmctld.pid"
    started slurmctld
    # -i: state files left by a daemon that was killed are read as far as they can be.
    slurmctld -i -f "$SLURM_CONF" </dev/null >>"$dir/log/slurmctld.log" 2>&1 9>&- ||
        fail "slurmctld did not start"
    for _ in $(seq 100); do
        controller_up && return 0
        sleep 0.2
    done
    fail "slurmctld does not answer"
}

start_slurmd() {
    [ -n "$(our_pids slurmd)" ] && return 0
    rm -f "$dir/slurmd.pid"
    started slurmd
    slurmd -N "$host" -f "$SLURM_CONF" </dev/null >>"$dir/log/slurmd.log" 2>&1 9>&- ||
        fail "slurmd did not start"
}

node_state() {
    sinfo -h -n "$host" -o %T 2>/dev/null | head -n 1
}

wait_idle() {
    local state=""
    for i in $(seq 150); do
        state="$(node_state)"
        case "$state" in
        idle | mixed | allocated | completing) return 0 ;;
        esac
        # A node the controller remembers as down (a daemon killed earlier) is put back.
        if [ "$i" = 25 ]; then
            scontrol update NodeName="$host" State=RESUME >/dev/null 2>&1 || true
        fi
        sleep 0.2
    done
    fail "node $host is ${state:-unknown} after 30 s, not idle"
}

# One start at a time: two runs starting at once would each start daemons of their own. The
# daemons are started with descriptor 9 closed, so that they do not hold the lock.
mkdir -p "$dir"
exec 9>"$dir/start.lock"
flock 9

# The controller goes on calling a node idle for minutes after its slurmd died: look for it too.
if controller_up && [ -n "$(our_pids slurmd)" ] && munge_answers; then
    case "$(node_state)" in
    idle | mixed | allocated | completing) exit 0 ;;
    esac
fi
install_packages
mkdir -p "$dir/state" "$dir/spool" "$dir/log" "$dir/munge"
chmod 0755 "$dir" "$dir/munge"
write_config
start_munge
start_slurmctld
start_slurmd
wait_idle
log "node $host idle ($(sinfo -V))"
