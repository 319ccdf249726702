#!/usr/bin/env python3
"""The Python package against the command line on the same grasps: `mjgrasp.evaluate` and
`mjgrasp eval` alternately, RUNS times each (hull cache warm, one warm-up each), on N seeded grasps
of the ACRONYM sample mug (or the demo mug without the dev set); prints both medians and their
ratio, and checks that the records are byte-identical.

  .venv/bin/python scripts/dev/python-bench.py [--grasps 200] [--runs 5] [--protocol lift] [--threads 2]
"""
import argparse, os, statistics, subprocess, sys, tempfile, time

import mjgrasp

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BINARY = os.path.join(ROOT, "target", "release", "mjgrasp")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grasps", type=int, default=200)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--protocol", default="lift")
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    args = ap.parse_args()
    acronym = os.environ.get("MJGRASP_ACRONYM", os.path.join(ROOT, "..", "shared", "acronym"))
    mug = os.path.join(acronym, "grasps", "Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903.h5")
    with tempfile.TemporaryDirectory() as tmp:
        if not os.path.isfile(mug):
            subprocess.run([BINARY, "demo", "--out", os.path.join(tmp, "demo"), "--grasps", str(args.grasps)], check=True, stdout=subprocess.DEVNULL)
            mug = os.path.join(tmp, "demo", "grasps", "Mug_demo_mug_1.0.h5")
        flags = ["--protocol", args.protocol, "--sample", str(args.grasps), "--threads", str(args.threads), "--quiet"]

        def cli(k):
            out = os.path.join(tmp, f"cli{k}")
            started = time.perf_counter()
            subprocess.run([BINARY, "eval", *flags, "--out", out, mug], check=True, stdout=subprocess.DEVNULL)
            return time.perf_counter() - started, open(os.path.join(out, "grasps.jsonl")).read().splitlines()

        def python(_):
            started = time.perf_counter()
            res = mjgrasp.evaluate(mug, None, protocol=args.protocol, sample=args.grasps, threads=args.threads)
            return time.perf_counter() - started, res.record_lines()

        times = {"cli": [], "python": []}
        for k in range(args.runs + 1):
            for name, run in (("cli", cli), ("python", python)):
                seconds, lines = run(k)
                if k > 0:
                    times[name].append(seconds)
                if name == "cli":
                    reference = lines
                elif lines != reference:
                    sys.exit("records differ between the CLI and the package")
        cli_median, py_median = statistics.median(times["cli"]), statistics.median(times["python"])
        ratios = [p / c for p, c in zip(times["python"], times["cli"])]
        print(f"{os.path.basename(mug)}: {len(reference)} grasps, protocol {args.protocol}, {args.threads} threads, {args.runs} runs each")
        print(f"mjgrasp eval      median {cli_median:.3f} s  (min {min(times['cli']):.3f}, max {max(times['cli']):.3f})")
        print(f"mjgrasp.evaluate  median {py_median:.3f} s  (min {min(times['python']):.3f}, max {max(times['python']):.3f})")
        print(f"python / cli      median {statistics.median(ratios):.3f}  (pairwise min {min(ratios):.3f}, max {max(ratios):.3f}); records byte-identical")


if __name__ == "__main__":
    main()
