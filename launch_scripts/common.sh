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

# The binaries of the simulated loop (sim_knot.sh, eval.sh).
build_sim_loop() {
    echo "==> cargo build --release (the nodes)"
    cargo build --release -p lfd_sim -p lfd_perception -p lfd_registration -p lfd_demo_library \
        -p lfd_trajopt -p lfd_executor -p lfd_demonstrator -p lfd_trial -p lfd_cli
}

# start_sim_loop LIBRARY RTF : the simulated PR2 and every pipeline node, on loopback (the
# executor also gets the array executor_args, e.g. (-p done_max_cost:=1e-4), if set).
start_sim_loop() {
    local library=$1 rtf=$2
    echo "==> starting the simulated PR2 and the pipeline (logs in $logs/)"
    start sim sim_node --ros-args -p log_level:=info --params-file config/sim.yaml -p loopback_only:=true -p real_time_factor:="$rtf" -p freeze_when_idle:=true
    start perception perception_node --ros-args --params-file config/perception.yaml -p loopback_only:=true
    start registration registration_node --ros-args --params-file config/registration.yaml -p loopback_only:=true
    start demo_library demo_library_node --ros-args --params-file config/demo_library.yaml -p loopback_only:=true -p library:="$library"
    start trajopt trajopt_node --ros-args --params-file config/trajopt.yaml -p loopback_only:=true -p self_collision:=false
    start executor executor_node --ros-args --params-file config/executor.yaml -p loopback_only:=true ${executor_args[@]+"${executor_args[@]}"}
}

# ensure_library LIBRARY DEMOS SEED : records DEMOS overhand-knot demonstrations in simulation
# (the nodes of start_sim_loop running) when LIBRARY holds no segment.
ensure_library() {
    local library=$1 demos=$2 seed=$3 count=0
    if [[ -f $library ]]; then
        # First line of `lfd demos list`: "N segments in FILE".
        count=$("$bin/lfd" demos list --library "$library" | awk 'NR == 1 { print $1 }')
    fi
    if [[ $count -eq 0 ]]; then
        echo "==> the library $library is empty: recording $demos demonstration(s) in simulation"
        "$bin/demonstrator" --demos "$demos" --seed "$seed" --ros-args --params-file config/demonstrator.yaml -p loopback_only:=true -p log_level:=warn
    else
        echo "==> the library $library holds $count segment(s)"
    fi
}
