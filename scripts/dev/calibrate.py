#!/usr/bin/env python3
"""Protocol calibration against dataset labels: runs `mjgrasp eval` for protocol variants on a
dataset (all objects together, a seeded per-object sample) and prints per-object and pooled
balanced accuracy for each variant, so parameters are chosen on the dev objects as a whole.

  scripts/dev/calibrate.py --dataset ../shared/acronym --base acronym --sample 150 \
      'physics.cone="pyramidal"' 'grip_force=40' ...

Each variant is a comma-separated list of key=JSON overrides of the base protocol ('' = base).
"""
import argparse, json, os, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def override(protocol, assignments):
    for kv in filter(None, assignments.split(";")):
        key, value = kv.split("=", 1)
        parts = key.split(".")
        node = protocol
        for p in parts[:-1]:
            node = node[int(p)] if p.isdigit() else node[p]
        last = parts[-1]
        node[int(last) if last.isdigit() else last] = json.loads(value)
    return protocol


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--base", default="acronym")
    ap.add_argument("--sample", type=int, default=150)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--eval-args", default="", help="extra `mjgrasp eval` flags, e.g. '--vhacd-concavity 0.005'")
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "mjgrasp"))
    ap.add_argument("variants", nargs="*", default=[""])
    args = ap.parse_args()
    base = json.loads(subprocess.check_output([args.binary, "protocol", args.base]))
    for variant in args.variants:
        protocol = override(json.loads(json.dumps(base)), variant)
        with tempfile.TemporaryDirectory() as tmp:
            pfile = os.path.join(tmp, "protocol.json")
            json.dump(protocol, open(pfile, "w"))
            out = os.path.join(tmp, "out")
            subprocess.run([args.binary, "eval", "--dataset", args.dataset, "--protocol-file", pfile,
                            "--sample", str(args.sample), "--seed", str(args.seed), "--out", out, "--quiet", *args.eval_args.split()],
                           check=True, stdout=subprocess.DEVNULL)
            summary = json.load(open(os.path.join(out, "summary.json")))
        cells = []
        for o in summary["objects"]:
            bal = (o.get("agreement") or {}).get("balanced_accuracy")
            cells.append(f"{o['object'].split('_')[0][:6]}:{bal:.2f}" if bal is not None else "-")
        pooled = summary["total"]["agreement"]["balanced_accuracy"]
        print(f"{pooled:.3f}  [{variant or 'base'}]  " + " ".join(cells), flush=True)


if __name__ == "__main__":
    sys.exit(main())
