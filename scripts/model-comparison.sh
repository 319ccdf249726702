#!/usr/bin/env bash
# Model comparison end to end, on data mjgrasp makes itself: the demo objects labelled by `lift`,
# three models of known quality (good grasps, noisy copies, random poses), all evaluated with
# the given protocol (default `full`) and reported as the thesis's Table 3.1 with plots.
#
#   scripts/model-comparison.sh [PROTOCOL] [OUT]      # writes OUT/report/table.{md,tex,csv,json} and plots
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
protocol=${1:-full}
out=${2:-out/model-comparison}
cargo build --release --quiet
B=target/release/mjgrasp
rm -rf "$out"
manifest=$($B demo --out "$out/data" --grasps 40 --models)
$B eval --dataset "$out/data" --manifest "$manifest" --protocol "$protocol" --out "$out/runs" --quiet > /dev/null
$B report --runs "$out/runs" --out "$out/report"
