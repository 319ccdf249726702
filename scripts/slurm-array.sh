#!/usr/bin/env bash
# Example SLURM array job: one mjgrasp shard per array task, then `mjgrasp merge`.
#
#   sbatch --array=0-31 scripts/slurm-array.sh /data/acronym runs/full-lift lift
#   # when all tasks are done:
#   target/release/mjgrasp merge --out runs/full-lift runs/full-lift/shard-*
#
# Each task evaluates the objects at positions i, i+n, … of the sorted grasps/*.h5 list. A task
# that is killed or preempted resumes where it stopped when it is run again (`--requeue` below),
# with exactly the results of an uninterrupted run. Build once beforehand (scripts/fetch-mujoco.sh,
# cargo build --release) on a node with the same architecture.
#SBATCH --job-name=mjgrasp
#SBATCH --cpus-per-task=8
#SBATCH --mem=4G
#SBATCH --time=12:00:00
#SBATCH --requeue
#SBATCH --output=mjgrasp-%A_%a.log
set -euo pipefail
dataset=${1:?dataset root}
out=${2:?output folder}
protocol=${3:-lift}
shards=${SLURM_ARRAY_TASK_COUNT:?run as an array job}
task=${SLURM_ARRAY_TASK_ID:?run as an array job}
cd "${SLURM_SUBMIT_DIR:-.}"
exec target/release/mjgrasp eval --dataset "$dataset" --protocol "$protocol" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --shard "$task/$shards" --out "$out/shard-$task"
