#!/usr/bin/env bash
# Stops the single-node Slurm that tests/slurm/start.sh started: the daemons whose command lines
# name its folder (SPEEDBUMP_SLURM_DIR, default /tmp/speedbump-slurm). With arguments, only the
# daemons named (munged, slurmctld, slurmd: those start.sh said it started); without, all three.
set -euo pipefail
dir="${SPEEDBUMP_SLURM_DIR:-/tmp/speedbump-slurm}"
log() { echo "slurm: $*" >&2; }
# shellcheck source=tests/slurm/daemons.sh
source "$(dirname "$0")/daemons.sh"

for name in "$@"; do
    case "$name" in
    munged | slurmctld | slurmd) ;;
    *)
        log "unknown daemon \`$name\`: munged, slurmctld or slurmd"
        exit 2
        ;;
    esac
done
wanted=" ${*:-munged slurmctld slurmd} "

# Stops daemon $1 (PID file $2) if it is among those wanted.
stop_wanted() {
    [[ "$wanted" == *" $1 "* ]] && stop_daemon "$1" "$2"
    return 0
}
# Each daemon after those that talk to it, whatever the order of the arguments.
stop_wanted slurmd "$dir/slurmd.pid"
stop_wanted slurmctld "$dir/slurmctld.pid"
stop_wanted munged "$dir/munge/munged.pid"
