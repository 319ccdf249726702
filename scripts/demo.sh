#!/usr/bin/env bash
# The main job on the bundled default: generate the demo objects and evaluate their grasps.
# Usage: scripts/demo.sh [OUT_DIR] [extra `mjgrasp eval` flags…]
source "$(dirname "$0")/env.sh"
out=${1:-out/demo}
shift || true
cargo build --release --quiet
./target/release/mjgrasp demo --out "$out/dataset" > /dev/null
./target/release/mjgrasp eval --dataset "$out/dataset" --protocol lift --out "$out/results" "$@"
