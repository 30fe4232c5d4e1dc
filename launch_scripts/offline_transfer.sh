#!/usr/bin/env bash
# The offline main job (until the simulated loop exists): transfer a demonstrated gripper
# trajectory onto a new rope scene with `lfd transfer`, check it against the ground truth, and
# rank a 148-demo library against a scene with `lfd nearest`.
# Outputs go to out/offline_transfer/. Runs from any directory.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
data=nodes/registration/tests/data
pair=$data/pairs/h200000_N200
out=out/offline_transfer
lfd=target/release/lfd

step() { printf '\n==> %s\n' "$*"; }

step "cargo build --release -p lfd_cli"
cargo build --release -p lfd_cli

mkdir -p "$out"
step "lfd transfer ${pair}_{src,tgt}.pcd ${pair}_poses.csv -> $out/"
"$lfd" transfer "${pair}_src.pcd" "${pair}_tgt.pcd" "${pair}_poses.csv" \
    --out "$out/poses_transferred.csv" --map-out "$out/map.json" --plot "$out/fig1.png"

step "transferred vs ground-truth poses (${pair}_poses_gt.csv)"
paste -d, "$out/poses_transferred.csv" "${pair}_poses_gt.csv" | awk -F, '
    NR == 1 { next }
    NF != 14 { print "malformed pose line " NR > "/dev/stderr"; exit 1 }
    { d = sqrt(($1 - $8)^2 + ($2 - $9)^2 + ($3 - $10)^2); s += d; if (d > m) m = d; n++ }
    END {
        if (n == 0) { print "no poses to compare" > "/dev/stderr"; exit 1 }
        printf "%d poses: mean position error %.1f mm, max %.1f mm\n", n, 1000 * s / n, 1000 * m
    }'

step "lfd nearest $data/library148/scene.pcd $data/library148/demos --top 5"
"$lfd" nearest "$data/library148/scene.pcd" "$data/library148/demos" --top 5
printf '(ground truth: %s)\n' "$(tr -d '\n' < "$data/library148/truth.json")"

step "done: $(ls "$out" | tr '\n' ' ')in $out/"
