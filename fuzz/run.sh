#!/usr/bin/env bash
# Runs the fuzz targets with libFuzzer (coverage-guided, AddressSanitizer, debug assertions):
# a benchmark, not CI (CI replays the seed corpus and its mutations: fuzz/tests/corpus.rs).
#
#   bash fuzz/run.sh [RUNS] [TARGET ...]      RUNS executions per target (default 10^7);
#                                            all targets of fuzz/fuzz_targets by default
#   JOBS=2 bash fuzz/run.sh                   targets run JOBS at a time (default 2)
#   MAX_TIME=600 bash fuzz/run.sh             stop each target after this many seconds (0 = none)
#   SANITIZER=address bash fuzz/run.sh        cargo fuzz's sanitizer (default none: lfd is safe
#                                            Rust, and the runs are faster; docs/results.md)
#
# Needs the nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`). Each target's
# corpus grows in target/fuzz-corpus/<target> (the committed seeds in fuzz/corpus/<target>
# are read, never written); logs and any crash, timeout or out-of-memory input go to
# target/fuzz-runs/. Limits per input: 10 s, 2 GB resident, 1 GB in one allocation; inputs
# no longer than the longest seed (libFuzzer's default).
# Prints one line per target and exits 1 if any target failed.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

runs=${1:-10000000}
shift || true
if [[ $# -gt 0 ]]; then
    targets=("$@")
else
    targets=()
    for f in fuzz/fuzz_targets/*.rs; do
        targets+=("$(basename "$f" .rs)")
    done
fi
out=target/fuzz-runs
mkdir -p "$out"
sanitizer=${SANITIZER:-none}
export sanitizer
cargo +nightly fuzz build -s "$sanitizer" --features libfuzzer >/dev/null 2>"$out/build.log" ||
    { cat "$out/build.log" >&2; exit 1; }

one() {
    local t=$1 runs=$2 out=$3
    mkdir -p "target/fuzz-corpus/$t"
    local start=$SECONDS rc=0
    cargo +nightly fuzz run -s "$sanitizer" --features libfuzzer "$t" "target/fuzz-corpus/$t" \
        "fuzz/corpus/$t" -- -runs="$runs" -max_total_time="${MAX_TIME:-0}" -timeout=10 \
        -rss_limit_mb=2048 -malloc_limit_mb=1024 -print_final_stats=1 -artifact_prefix="$out/$t-" >"$out/$t.log" 2>&1 || rc=$?
    local n
    n=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$out/$t.log" | grep -o '[0-9]*$' || echo "?")
    local result=ok
    [[ $rc == 0 ]] || result="FAILED (exit $rc; see $out/$t.log and $out/$t-*)"
    printf '%-14s %12s executions %6d s  %s\n' "$t" "$n" "$((SECONDS - start))" "$result"
    [[ $rc == 0 ]]
}
export -f one
printf '%s\n' "${targets[@]}" | xargs -P "${JOBS:-2}" -I{} bash -c 'one "$@"' _ {} "$runs" "$out"
