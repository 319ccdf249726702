#!/usr/bin/env python3
"""Replays recorded trials of a run and checks each replay ends as its record says.

    scripts/dev/replay-check.py RUN_DIR DATASET_ROOT [--count 50] [--out DIR] [--binary target/release/mjgrasp]

Picks --count records spread over every failed stage and the successes (round robin over the
stages, in record order), runs `mjgrasp replay` on each (which refuses a replay whose verdict or
failed stage differs from the record), and prints, per stage, how many were replayed and how many
reproduced their record. Exits 1 if any did not. Standard library only.
"""

import argparse
import collections
import json
import pathlib
import subprocess
import sys


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=pathlib.Path)
    parser.add_argument("dataset", type=pathlib.Path)
    parser.add_argument("--count", type=int, default=50)
    parser.add_argument("--out", type=pathlib.Path, default=None, help="where the .glb files go [RUN/replays]")
    parser.add_argument("--binary", default="target/release/mjgrasp")
    args = parser.parse_args()

    by_stage = collections.OrderedDict()
    for line in (args.run / "grasps.jsonl").read_text().splitlines():
        record = json.loads(line)
        by_stage.setdefault(record["failed_stage"] or "held", []).append(record)
    chosen, queues = [], [list(records) for records in by_stage.values()]
    while len(chosen) < args.count and any(queues):
        for queue in queues:
            if queue and len(chosen) < args.count:
                chosen.append(queue.pop(0))

    out = args.out or args.run / "replays"
    tally = collections.defaultdict(lambda: [0, 0])
    for record in chosen:
        stage = record["failed_stage"] or "held"
        h5 = args.dataset / "grasps" / f"{record['object']}.h5"
        glb = out / f"{record['object']}-{record['grasp_index']}.glb"
        done = subprocess.run([args.binary, "replay", args.run, h5, str(record["grasp_index"]), "--dataset", args.dataset, "--out", glb], capture_output=True, text=True)
        tally[stage][0] += 1
        tally[stage][1] += done.returncode == 0
        if done.returncode != 0:
            print(f"{record['object']} #{record['grasp_index']}: {done.stderr.strip()}", file=sys.stderr)
    print(f"{'stage':<24} {'replayed':>9} {'as recorded':>12}")
    for stage, (replayed, reproduced) in tally.items():
        print(f"{stage:<24} {replayed:>9} {reproduced:>12}")
    total, same = sum(t[0] for t in tally.values()), sum(t[1] for t in tally.values())
    print(f"{'all':<24} {total:>9} {same:>12}")
    return 0 if total == same else 1


if __name__ == "__main__":
    sys.exit(main())
