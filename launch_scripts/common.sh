# Shared by the launch scripts: start node processes with logs, stop them all on exit.
# Sourced, not run.

# The binaries (cargo build --release puts them here).
bin=${LFD_BIN_DIR:-target/release}
pids=()
logs=${LFD_LOG_DIR:-out/logs}

# start NAME BINARY ARGS... : starts BINARY in the background, output in $logs/NAME.log.
start() {
    local name=$1 exe=$2
    shift 2
    mkdir -p "$logs"
    "$bin/$exe" "$@" >"$logs/$name.log" 2>&1 &
    pids+=($!)
    printf '  %-13s pid %-7s log %s\n' "$name" "$!" "$logs/$name.log"
}

stop_all() {
    local p
    for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
    pids=()
}

# in_private_netns "$@" : re-runs the calling script inside a private network namespace with
# only loopback up (unless LFD_NETNS=host or it already runs in one), so no DDS traffic can
# leave the machine.
in_private_netns() {
    if [[ "${LFD_NETNS:-private}" == private && -z "${LFD_IN_NETNS:-}" ]]; then
        if ! command -v unshare >/dev/null; then
            echo "unshare (util-linux) not found; install it or run with LFD_NETNS=host" >&2
            exit 2
        fi
        exec unshare -rn env LFD_IN_NETNS=1 bash -c 'bash "$(dirname "$0")/../scripts/lo-up" && exec bash "$0" "$@"' "$0" "$@"
    fi
}
