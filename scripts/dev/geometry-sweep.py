#!/usr/bin/env python3
"""Collision geometry by numbers: for each decomposition setting, a cold `mjgrasp eval` of a
labelled dataset (own empty hull cache, so decomposition times are measured), then per object and
pooled: parts, decomposition seconds, excess and missing p95 (mm), µs per protocol step, balanced
accuracy against the labels; pooled and per class at the end.

  scripts/dev/geometry-sweep.py --dataset ../shared/acronym --out runs/geometry \\
      'vhacd-192=' 'vhacd-128=--vhacd-resolution 128' 'coacd-0.05=--decomposition coacd'

A setting is NAME=FLAGS (flags for `mjgrasp eval`, '' = the defaults). Runs already finished under
--out are reused (delete a folder to redo it); --sample N evaluates N seeded grasps per object.
"""
import argparse, collections, json, os, shlex, subprocess, sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(args, name, flags):
    out = os.path.join(args.out, name)
    if not os.path.exists(os.path.join(out, "summary.json")):
        cmd = [args.binary, "eval", "--dataset", args.dataset, "--protocol", args.protocol, "--threads", str(args.threads),
               "--cache", os.path.join(out, "cache"), "--out", out, "--quiet", *shlex.split(flags)]
        if args.sample:
            cmd += ["--sample", str(args.sample)]
        print(f"# {name}: {' '.join(cmd)}", file=sys.stderr, flush=True)
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    summary = json.load(open(os.path.join(out, "summary.json")))
    steps, seconds, decomposition = collections.Counter(), collections.Counter(), {}
    for line in open(os.path.join(out, "timings.jsonl")):
        row = json.loads(line)
        if row["kind"] == "grasp":
            steps[row["object"]] += row["steps"]
            seconds[row["object"]] += row["seconds"]
        else:
            decomposition[row["object"]] = row["decomposition_seconds"]
    return summary, steps, seconds, decomposition


def balanced(confusion):
    tp, fn, tn, fp = (confusion[k] for k in ("true_positive", "false_negative", "true_negative", "false_positive"))
    tpr = tp / (tp + fn) if tp + fn else None
    tnr = tn / (tn + fp) if tn + fp else None
    return None if tpr is None or tnr is None else (tpr + tnr) / 2


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--protocol", default="acronym")
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--sample", type=int)
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "mjgrasp"))
    ap.add_argument("settings", nargs="+", help="NAME=FLAGS")
    args = ap.parse_args()
    rows = []
    for setting in args.settings:
        name, _, flags = setting.partition("=")
        rows.append((name, *run(args, name, flags)))
    print(f"{'setting':<14} {'object':<24} {'parts':>5} {'decomp s':>9} {'excess p95':>10} {'missing p95':>11} {'µs/step':>8} {'bal.acc':>8}")
    for name, summary, steps, seconds, decomposition in rows:
        by_class = collections.defaultdict(lambda: collections.Counter())
        for o in summary["objects"]:
            g, e = o["geometry"], o["geometry"]["surface_error"]
            conf = (o.get("agreement") or {}).get("confusion")
            if conf:
                by_class[o["class"]].update(conf)
            bal = (o.get("agreement") or {}).get("balanced_accuracy")
            us = 1e6 * seconds[o["object"]] / max(steps[o["object"]], 1)
            label = o["object"].split("_")[0] + "_" + o["object"].split("_")[1][:4]
            print(f"{name:<14} {label:<24} {g['hull_count']:>5} {decomposition.get(o['object'], 0):>9.1f} "
                  f"{e['excess']['p95_mm']:>10.2f} {e['missing']['p95_mm']:>11.2f} {us:>8.1f} {bal if bal is not None else float('nan'):>8.3f}")
        for err in summary["errors"]:
            print(f"{name:<14} {err['object'][:24]:<24} error: {err['error']}")
        objects = summary["objects"]
        pooled = summary["total"]["agreement"]["balanced_accuracy"] if summary["total"].get("agreement") else float("nan")
        mean = lambda key: sum(o["geometry"]["surface_error"][key]["p95_mm"] for o in objects) / max(len(objects), 1)
        us = 1e6 * sum(seconds.values()) / max(sum(steps.values()), 1)
        classes = " ".join(f"{c}:{b:.3f}" for c, b in ((c, balanced(conf)) for c, conf in sorted(by_class.items())) if b is not None)
        print(f"{name:<14} {'ALL (mean / pooled)':<24} {sum(o['geometry']['hull_count'] for o in objects) / max(len(objects), 1):>5.1f} "
              f"{sum(decomposition.values()) / max(len(decomposition), 1):>9.1f} {mean('excess'):>10.2f} {mean('missing'):>11.2f} {us:>8.1f} {pooled:>8.3f}  {classes}")


if __name__ == "__main__":
    sys.exit(main())
