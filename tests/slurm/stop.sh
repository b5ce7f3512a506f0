#!/usr/bin/env bash
# Stops the single-node Slurm that tests/slurm/start.sh started: the slurmd, slurmctld and munged
# whose command lines name its folder (SPEEDBUMP_SLURM_DIR, default /tmp/speedbump-slurm).
set -euo pipefail
dir="${SPEEDBUMP_SLURM_DIR:-/tmp/speedbump-slurm}"
log() { echo "slurm: $*" >&2; }
# shellcheck source=tests/slurm/daemons.sh
source "$(dirname "$0")/daemons.sh"
stop_daemon slurmd "$dir/slurmd.pid"
stop_daemon slurmctld "$dir/slurmctld.pid"
stop_daemon munged "$dir/munge/munged.pid"
