#!/usr/bin/env bash
# scripts/slurm-array.sh on a real scheduler: the demo data set plus one broken object, evaluated
# as 3 array tasks on the one-node Slurm of scripts/dev/slurm-local.sh (started here when not up).
# Shows that the task holding the broken object fails in Slurm's accounting (sacct) while the
# others succeed, and that merging the tasks' folders gives the unsharded run's records.
# Usage: scripts/dev/slurm-demo.sh [OUT_DIR]   (root, Debian; builds the release binary first)
set -euo pipefail
source "$(dirname "$0")/../env.sh"
out=$(realpath -m "${1:-out/slurm-demo}")
cargo build --release --quiet
B=target/release/mjgrasp
scontrol ping > /dev/null 2>&1 || scripts/dev/slurm-local.sh > /dev/null

rm -rf "$out"
$B demo --out "$out/dataset" --grasps 8 > /dev/null
# Sorted, the broken file is object 3 of 6: shard 0 of 3 (objects 0 and 3) holds it.
printf 'not an hdf5 file\n' > "$out/dataset/grasps/Broken_demo_broken_1.0.h5"
export MJGRASP_CACHE=$out/cache

set +e
$B eval --dataset "$out/dataset" --quiet --out "$out/whole" > "$out/whole.log" 2>&1
echo "unsharded run: exit status $? (1: some objects failed)"
set -e

job=$(sbatch --parsable --wait --array=0-2 --cpus-per-task=1 --mem=2G --output="$out/task-%a.log" \
    scripts/slurm-array.sh eval "$out/dataset" "$out/runs" lift || true)
job=${job%%;*}
sleep 2  # accounting is written just after the job ends
sacct -j "$job" --format=JobID,JobName,State,ExitCode --noheader -X | sed 's/  */ /g'

set +e
$B merge --out "$out/merged" "$out"/runs/shard-* > "$out/merge.log" 2>&1
echo "merge: exit status $? (1: the merged run holds a failed object)"
set -e
if cmp -s "$out/merged/grasps.jsonl" "$out/whole/grasps.jsonl"; then
  echo "merged records = unsharded records: $(wc -l < "$out/merged/grasps.jsonl") lines, byte-identical"
else
  echo "merged records differ from the unsharded run's" >&2
  exit 1
fi
