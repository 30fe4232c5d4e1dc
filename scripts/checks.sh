# Shared by scripts/test.sh and scripts/main.sh (sourced): a failure names what to install.
# The sourcing script sets `me` (its name, for messages).

fail() {
    echo "$me: $*" >&2
    exit 1
}

need() {
    command -v "$1" >/dev/null || fail "$1 not found: $2"
}

need_cargo() {
    need cargo "install a Rust toolchain (stable, 1.85 or newer) with rustup: https://rustup.rs"
}

# unshare (util-linux), and permission for user and network namespaces; $1 adds a hint.
need_netns() {
    need unshare "install util-linux (Debian/Ubuntu: apt-get install util-linux)"
    unshare -rn true 2>/dev/null ||
        fail "unshare -rn failed: this user may not create user and network namespaces (run as root, or enable unprivileged user namespaces; in a container, allow unshare${1:-})"
}
