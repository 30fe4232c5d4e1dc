#!/usr/bin/env bash
# Builds the Fast DDS peer into OUT_DIR (default target/fastdds_peer): the types from
# lfd_interop.idl by fastddsgen (-typeros2: ROS 2's DDS type names), then fastdds_peer.cpp,
# with the system compiler against Debian's libfastrtps-dev (2.9). The tests call it.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
out=${1:-$here/../../../target/fastdds_peer}
for tool in fastddsgen g++; do
    command -v "$tool" >/dev/null || {
        echo "build.sh: $tool not found (Debian: apt-get install fastddsgen libfastrtps-dev g++)" >&2
        exit 1
    }
done
mkdir -p "$out/gen"
fastddsgen -typeros2 -replace -d "$out/gen" "$here/lfd_interop.idl" >"$out/fastddsgen.log" || { cat "$out/fastddsgen.log" >&2; exit 1; }
g++ -std=c++17 -O1 -o "$out/fastdds_peer.tmp" -I"$out/gen" \
    "$here/fastdds_peer.cpp" "$out/gen/lfd_interop.cxx" "$out/gen/lfd_interopPubSubTypes.cxx" \
    -lfastrtps -lfastcdr -lpthread
mv "$out/fastdds_peer.tmp" "$out/fastdds_peer"
echo "$out/fastdds_peer"
