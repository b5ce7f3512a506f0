# Shared by tests/slurm/start.sh and tests/slurm/stop.sh (sourced, not run): finding and
# stopping the daemons of the single-node Slurm in folder $dir. The caller defines `dir` and
# `log`.

# The PIDs of the daemons named $1 started for this folder: their command lines name it, so a
# PID file that is stale, lost or overwritten does not matter.
our_pids() {
    local p
    for p in /proc/[0-9]*; do
        [ "$(cat "$p/comm" 2>/dev/null)" = "$1" ] || continue
        tr '\0' ' ' <"$p/cmdline" 2>/dev/null | grep -qF "$dir/" && echo "${p#/proc/}"
    done
    return 0
}

# Stops the daemons named $1 of this folder, if any run, and removes PID file $2.
stop_daemon() {
    local pid
    for pid in $(our_pids "$1"); do
        log "stopping $1 ($pid)"
        kill -TERM "$pid" 2>/dev/null || true
        for _ in $(seq 50); do
            [ -d "/proc/$pid" ] || break
            sleep 0.2
        done
        [ -d "/proc/$pid" ] && kill -KILL "$pid" 2>/dev/null || true
    done
    rm -f "$2"
}
