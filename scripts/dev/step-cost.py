#!/usr/bin/env python3
"""What a protocol step costs under two settings, measured side by side: both `mjgrasp eval`s run
at the same time, each on one thread pinned to its own core (cores and start order swapped every
round), so that both see the machine at the same speed. Runs one after the other drift with the
machine's speed by more than the difference between two geometries; run together, the ratio holds
within a few per cent. Prints each round's µs per step (the grasps' seconds over their steps, from
timings.jsonl) and the ratio A/B, then the median and range of the ratios.

  scripts/dev/step-cost.py --dataset ../shared/acronym --cache C \\
      'cuts=' 'vhacd-192=--decomposition vhacd'

A setting is NAME=FLAGS (flags for `mjgrasp eval`, '' = the defaults). Each round draws its own
seeded sample (--sample per object, seed = the round). Warm the cache first (`mjgrasp prepare`,
once per setting), or the first round times the decomposition's child processes too. Give the
same setting twice (`'a=' 'b='`) to see how much the method itself favours one side.
"""
import argparse, json, os, shlex, statistics, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def micros_per_step(out):
    steps = seconds = 0
    for line in open(os.path.join(out, "timings.jsonl")):
        row = json.loads(line)
        if row["kind"] == "grasp":
            steps += row["steps"]
            seconds += row["seconds"]
    return 1e6 * seconds / steps, steps


def start(args, flags, seed, core, out):
    cmd = [args.binary, "eval", "--dataset", args.dataset, "--protocol", args.protocol, "--threads", "1",
           "--sample", str(args.sample), "--seed", str(seed), "--quiet", "--out", out, *shlex.split(flags)]
    if args.cache:
        cmd += ["--cache", args.cache]
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: os.sched_setaffinity(0, {core}))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--cache", help="hull cache shared by both settings [default: mjgrasp's]")
    ap.add_argument("--protocol", default="acronym")
    ap.add_argument("--sample", type=int, default=50, help="grasps per object and round [default: 50]")
    ap.add_argument("--rounds", type=int, default=6, help="[default: 6]")
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "mjgrasp"))
    ap.add_argument("settings", nargs=2, help="NAME=FLAGS")
    args = ap.parse_args()
    cores = sorted(os.sched_getaffinity(0))
    if len(cores) < 2:
        sys.exit("step-cost: needs two cores to run the settings side by side")
    (name_a, _, flags_a), (name_b, _, flags_b) = (s.partition("=") for s in args.settings)
    print(f"{'round':>5} {name_a + ' µs/step':>18} {name_b + ' µs/step':>18} {'ratio':>7}", flush=True)
    ratios = []
    with tempfile.TemporaryDirectory() as work:
        for round_ in range(1, args.rounds + 1):
            core_a, core_b = (cores[0], cores[1]) if round_ % 2 else (cores[1], cores[0])
            outs = [os.path.join(work, f"{round_}-{side}") for side in "ab"]
            # The one started first runs a few per cent slower (seen with the same setting twice):
            # each setting starts first every other round.
            order = [(flags_a, core_a, outs[0]), (flags_b, core_b, outs[1])]
            started = [start(args, flags, round_, core, out) for flags, core, out in (order if round_ % 2 else order[::-1])]
            runs = started if round_ % 2 else started[::-1]
            for run, name in zip(runs, (name_a, name_b)):
                _, err = run.communicate()
                if run.returncode != 0:
                    sys.exit(f"step-cost: {name}: mjgrasp eval exited {run.returncode}\n{err}")
            (us_a, steps_a), (us_b, steps_b) = (micros_per_step(out) for out in outs)
            ratios.append(us_a / us_b)
            print(f"{round_:>5} {us_a:>12.1f} ({steps_a // 1000}k) {us_b:>12.1f} ({steps_b // 1000}k) {ratios[-1]:>7.3f}", flush=True)
    print(f"ratio {name_a}/{name_b}: median {statistics.median(ratios):.3f} ({min(ratios):.3f}–{max(ratios):.3f}) over {len(ratios)} rounds")


if __name__ == "__main__":
    main()
