#!/usr/bin/env bash
# Peak memory of `mjgrasp eval` for 2 000 and 20 000 grasps (the demo objects with 400 and 4 000
# grasps each), to show that it does not grow with the run: records are written and counted as
# they come, never kept. A close-only protocol keeps it quick; memory does not depend on the stages.
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/env.sh
cargo build --release --quiet
B=target/release/mjgrasp
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
$B protocol lift | python3 -c '
import json, sys
p = json.load(sys.stdin)
p["name"], p["version"] = "close-only", 1
p["stages"] = p["stages"][:1]
json.dump(p, open(sys.argv[1], "w"))' "$work/close.json"
for per_object in 400 4000; do
    $B demo --out "$work/data$per_object" --grasps "$per_object" > /dev/null
    # Decompose first (cached), so that the peak measures the run rather than V-HACD's voxels.
    $B eval --dataset "$work/data$per_object" --protocol-file "$work/close.json" --sample 1 --quiet --out "$work/warm$per_object" > /dev/null
    /usr/bin/time -f "%M" -o "$work/rss" $B eval --dataset "$work/data$per_object" --protocol-file "$work/close.json" \
        --threads 2 --quiet --out "$work/out$per_object" > /dev/null
    grasps=$(wc -l < "$work/out$per_object/grasps.jsonl")
    echo "$grasps grasps: peak RSS $(( $(cat "$work/rss") / 1024 )) MiB"
done
