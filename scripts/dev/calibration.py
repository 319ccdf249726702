#!/usr/bin/env python3
"""Calibration over the dev set and the calibration set as a whole (issue "fidelity that
generalises"): the calibration objects are split by mesh into a fitting part and a validation part
(stratified by class, seeded, written to docs/calibration-split.json so that it never moves), and
one protocol is evaluated on the fitting part, the validation part and the dev set, each a
resumable `mjgrasp eval` run (a killed run goes on where it stopped). Printed per part: pooled and
per-class n, balanced accuracy against FleX's labels with a 95 % interval (from the Wilson bounds
of TPR and TNR, conservative), TPR and TNR with Wilson intervals, and the false positives against
the false negatives.

  scripts/dev/calibration.py split                      # (re)writes docs/calibration-split.json
  scripts/dev/calibration.py run --sample 100 --out runs/cal-v4 [--protocol acronym | --protocol-file F]
  scripts/dev/calibration.py table runs/cal-v4 [runs/cal-v5]   # the tables of finished (or partial) runs
  scripts/dev/calibration.py flips runs/cal-v5 runs/cal-v5-dt    # verdicts that differ, grasp by grasp, per class
  scripts/dev/calibration.py paired runs/cal-v5 runs/cal-v6      # B − A with a bootstrap interval over objects
  scripts/dev/calibration.py geometry runs/cal-v5                # auto's choice per object, and any worse pick
  scripts/dev/calibration.py diagnose runs/cal-v5 [--classes Bowl,Knife,Scissors]   # where they disagree
  scripts/dev/calibration.py halves runs/cal-v5   # how the recorded split's parts compare with other splits
  scripts/dev/calibration.py vote RUN RUN RUN     # each run's agreement, and the majority verdict's

Hours on 2 cores with the default geometry (`prepare` the sets first, into the cache the runs use).
"""
import argparse, hashlib, json, math, os, random, subprocess, sys
from collections import defaultdict

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SPLIT = os.path.join(ROOT, "docs", "calibration-split.json")
SHARED = os.path.join(os.path.dirname(ROOT), "shared")
SETS = {"dev": os.path.join(SHARED, "acronym"), "cal": os.path.join(SHARED, "acronym-cal")}
PARTS = ("fit", "validation", "dev")
Z = 1.959963984540054


def mesh_of(name):
    """`Mug_<mesh id>_<scale>.h5` -> (class, mesh id): files of one mesh stay in one part."""
    cls, mesh, _ = name[: -len(".h5")].split("_", 2)
    return cls, mesh


def split(seed):
    files = sorted(os.listdir(os.path.join(SETS["cal"], "grasps")))
    meshes = defaultdict(set)
    for f in files:
        cls, mesh = mesh_of(f)
        meshes[cls].add(mesh)
    fit = set()
    for cls, ids in meshes.items():
        ranked = sorted(ids, key=lambda m: hashlib.sha256(f"{seed}:{m}".encode()).hexdigest())
        fit.update(ranked[: (len(ranked) + 1) // 2])
    parts = {"fit": [f for f in files if mesh_of(f)[1] in fit], "validation": [f for f in files if mesh_of(f)[1] not in fit]}
    doc = {
        "about": "ACRONYM calibration set (../shared/acronym-cal) split by mesh, per class, half the meshes "
        "(rounded up) to fitting by SHA-256 of 'seed:mesh id'; scripts/dev/calibration.py split writes it",
        "seed": seed,
        **parts,
    }
    with open(SPLIT, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    for part, names in parts.items():
        print(f"{part}: {len(names)} files, {len({mesh_of(n)[1] for n in names})} meshes")


def objects(part):
    if part == "dev":
        root = SETS["dev"]
        return root, [os.path.join(root, "grasps", f) for f in sorted(os.listdir(os.path.join(root, "grasps")))]
    with open(SPLIT) as f:
        names = json.load(f)[part]
    return SETS["cal"], [os.path.join(SETS["cal"], "grasps", n) for n in names]


def run(args):
    binary = args.binary
    protocol = ["--protocol-file", args.protocol_file] if args.protocol_file else ["--protocol", args.protocol]
    for part in args.parts.split(","):
        root, files = objects(part)
        out = os.path.join(args.out, part)
        command = [binary, "eval", "--dataset", root, "--sample", str(args.sample), "--seed", str(args.seed), "--out", out, "--quiet", *protocol, *args.eval_args.split(), *files]
        print(f"{part}: {len(files)} objects -> {out}", flush=True)
        status = subprocess.call(command, stdout=subprocess.DEVNULL)
        if status == 2:
            sys.exit(f"{part}: mjgrasp eval evaluated nothing (exit 2)")
    table([args.out])


def wilson(k, n):
    if n == 0:
        return None
    p = k / n
    centre = (p + Z * Z / (2 * n)) / (1 + Z * Z / n)
    half = Z * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n)) / (1 + Z * Z / n)
    return p, centre - half, centre + half


def records(run, part):
    """The grasp records of one part of a run (none if it has not started)."""
    path = os.path.join(run, part, "grasps.jsonl")
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                yield json.loads(line)


def labelled(run, part):
    """The records of a run's part that carry a FleX label."""
    return (r for r in records(run, part) if r.get("label") is not None)


def labelled_by_grasp(run, part):
    """((object, grasp index) -> record) of a run's part's labelled records."""
    return {(r["object"], r["grasp_index"]): r for r in labelled(run, part)}


def summary_objects(run, part):
    """The per-object summaries of one part of a run (none while it is still going)."""
    path = os.path.join(run, part, "summary.json")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return json.load(f)["objects"]


def confusion_index(record):
    """Where a labelled record counts in [TP, FN, FP, TN]."""
    return (0 if record["success"] else 1) if record["label"] else (2 if record["success"] else 3)


def counts(run, part):
    """(class -> [TP, FN, FP, TN]) over the labelled records of a run's part."""
    tally = defaultdict(lambda: [0, 0, 0, 0])
    for r in labelled(run, part):
        tally[r["class"]][confusion_index(r)] += 1
    return tally


def row(name, c):
    tp, fn, fp, tn = c
    pos, neg = tp + fn, fp + tn
    if pos == 0 or neg == 0:
        return f"| {name} | {pos + neg} | – | – | – | {fp} : {fn} |"
    tpr, tnr = wilson(tp, pos), wilson(tn, neg)
    # Balanced accuracy's interval from its two rates' Wilson bounds: conservative, within [0, 1].
    ba = [(a + b) / 2 for a, b in zip(tpr, tnr)]
    pct = lambda w: f"{w[0]:.3f} [{w[1]:.3f}, {w[2]:.3f}]"
    return f"| {name} | {pos + neg} | {pct(ba)} | {pct(tpr)} | {pct(tnr)} | {fp} : {fn} |"


def table(runs):
    for run in runs:
        for part in PARTS:
            tally = counts(run, part)
            if not tally:
                continue
            pooled = [sum(c[i] for c in tally.values()) for i in range(4)]
            print(f"\n{run} · {part}\n\n| class | n | balanced accuracy [95 %] | TPR [Wilson 95 %] | TNR [Wilson 95 %] | FP : FN |\n|---|---|---|---|---|---|")
            for cls in sorted(tally):
                print(row(cls, tally[cls]))
            print(row("**pooled**", pooled))


def verdicts(run, part):
    """((object, grasp index) -> (class, success)) of a run's part's records."""
    return {(r["object"], r["grasp_index"]): (r["class"], r["success"]) for r in records(run, part)}


def flips(base, other):
    """Per part and class: the grasps both runs simulated and the share whose verdict differs."""
    for part in PARTS:
        a, b = (verdicts(run, part) for run in (base, other))
        common = a.keys() & b.keys()
        if not common:
            continue
        tally = defaultdict(lambda: [0, 0])
        for key in common:
            cls = a[key][0]
            tally[cls][0] += 1
            tally[cls][1] += a[key][1] != b[key][1]
        tally["**pooled**"] = [sum(t[i] for t in tally.values()) for i in range(2)]
        print(f"\n{base} vs {other} · {part}\n\n| class | n | flipped | share [Wilson 95 %] |\n|---|---|---|---|")
        for cls, (n, flipped) in sorted(tally.items(), key=lambda kv: (kv[0].startswith("*"), kv[0])):
            share = wilson(flipped, n)
            print(f"| {cls} | {n} | {flipped} | {100 * share[0]:.1f} % [{100 * share[1]:.1f}, {100 * share[2]:.1f}] |")


def paired(base, other, resamples, seed):
    """Per part, on the grasps both runs simulated: pooled balanced accuracy of each, the difference
    with a 95 % interval from a bootstrap over objects (an object's grasps resampled together, as
    they share its mesh and its labels' quirks), FP : FN and the share of verdicts that differ."""
    for part in PARTS:
        a, b = (labelled_by_grasp(run, part) for run in (base, other))
        common = sorted(a.keys() & b.keys())
        if not common:
            continue
        by_object = defaultdict(lambda: ([0, 0, 0, 0], [0, 0, 0, 0]))
        for key in common:
            for tally, run in zip(by_object[key[0]], (a, b)):
                tally[confusion_index(run[key])] += 1
        objects = sorted(by_object)
        score = lambda names, side: balanced_accuracy([by_object[o][side] for o in names])
        rng = random.Random(seed)
        diffs = sorted(score(draw, 1) - score(draw, 0) for draw in (rng.choices(objects, k=len(objects)) for _ in range(resamples)))
        low, high = diffs[int(0.025 * resamples)], diffs[min(resamples - 1, int(0.975 * resamples))]
        fp_fn = lambda side: ":".join(str(sum(by_object[o][side][i] for o in objects)) for i in (2, 1))
        flipped = sum(a[k]["success"] != b[k]["success"] for k in common) / len(common)
        print(f"{part}: n {len(common)}, {base} {score(objects, 0):.3f} (FP:FN {fp_fn(0)}), {other} {score(objects, 1):.3f} "
              f"({fp_fn(1)}), difference {score(objects, 1) - score(objects, 0):+.3f} [{low:+.3f}, {high:+.3f}], "
              f"verdicts differ {100 * flipped:.1f} %")


def geometry(run):
    """Per part: each object's candidates' excess p95 and the backend `auto` took; an object whose
    parts are not the closest candidate's is flagged (and makes the exit status 1)."""
    worse = 0
    for part in PARTS:
        objects = summary_objects(run, part)
        if not objects:
            continue
        taken = defaultdict(int)
        print(f"\n{run} · {part}\n\n| object | V-HACD excess p95 mm | CoACD excess p95 mm | parts from | parts |\n|---|---|---|---|---|")
        for o in objects:
            g = o["geometry"]
            tried = {c["backend"]: c["excess_p95_mm"] for c in g.get("auto_tried") or []}
            measured = {b: e for b, e in tried.items() if e is not None}
            closest = min(measured, key=measured.get) if measured else g["parts_from"]
            flag = "" if g["parts_from"] == closest else " **not the closest**"
            worse += bool(flag)
            taken[g["parts_from"]] += 1
            cell = lambda b: "failed" if b in tried and tried[b] is None else f"{tried[b]:.2f}" if b in tried else "–"
            print(f"| {o['object']} | {cell('vhacd')} | {cell('coacd')} | {g['parts_from']}{flag} | {g['hull_count']} |")
        print(f"\n{part}: " + ", ".join(f"{n} {b}" for b, n in sorted(taken.items())))
    print(f"\nobjects whose parts are not the closest candidate's: {worse}")
    return worse


GAPS = ((0.003, "< 3 mm"), (0.01, "3–10 mm"), (float("inf"), "≥ 10 mm"))


def gap_bucket(r):
    gap = r["measurements"].get("closed_gap")
    return "no gap" if gap is None else next(name for bound, name in GAPS if gap < bound)


def diagnose(runs, classes):
    """Per class, over the parts of the runs: the false negatives by the stage where we failed, and
    both disagreements by the closed fingers' gap (a pinched rim or blade is a few mm) and by the
    object's longest side. FleX positives our closed fingers never touch (`nothing_grasped`) are
    the candidates for label noise: FleX held something the mesh's grasp does not reach."""
    rows = defaultdict(lambda: defaultdict(int))
    for run in runs:
        for part in PARTS:
            size = {o["object"]: max(o["geometry"]["extents_m"]) for o in summary_objects(run, part)}
            for r in records(run, part):
                if r["class"] not in classes or r.get("label") is None or r["label"] == r["success"]:
                    continue
                kind = "FP" if r["success"] else "FN"
                c = rows[r["class"]]
                c[kind] += 1
                if kind == "FN":
                    c[f"FN {r['failed_stage']}"] += 1
                c[f"{kind} {gap_bucket(r)}"] += 1
                side = size.get(r["object"])
                if side is not None:
                    c[f"{kind} {'< 10 cm' if side < 0.1 else '10–20 cm' if side < 0.2 else '≥ 20 cm'}"] += 1
    sizes = ("< 10 cm", "10–20 cm", "≥ 20 cm")
    for cls in classes:
        c = rows[cls]
        stages = sorted({k[3:] for k in c if k.startswith("FN ")} - {name for _, name in GAPS} - {"no gap", *sizes})
        print(f"\n{cls}: {c['FP']} false positives, {c['FN']} false negatives\n")
        print("| | " + " | ".join(stages) + " |\n|---|" + "---|" * len(stages))
        print("| FN by failed stage | " + " | ".join(str(c[f"FN {st}"]) for st in stages) + " |")
        columns = [name for _, name in GAPS] + list(sizes)
        print("\n| | " + " | ".join(f"gap {n}" if "mm" in n else f"object {n}" for n in columns) + " |\n|---|" + "---|" * len(columns))
        for kind in ("FP", "FN"):
            print(f"| {kind} | " + " | ".join(str(c[f"{kind} {n}"]) for n in columns) + " |")


def balanced_accuracy(tallies):
    tp, fn, fp, tn = (sum(t[i] for t in tallies) for i in range(4))
    return (tp / (tp + fn) + tn / (tn + fp)) / 2


def halves(run, draws, seed):
    """The recorded split against other splits drawn as `split` draws them (by mesh, per class,
    half the meshes rounded up to one side), with one run's verdicts on the whole calibration set:
    how far apart two halves score, and how a half scores, when only the draw differs. With a
    protocol tuned on the fitting part, the recorded gap also holds what the tuning won there."""
    per_object = defaultdict(lambda: [0, 0, 0, 0])
    for part in ("fit", "validation"):
        for r in labelled(run, part):
            per_object[r["object"]][confusion_index(r)] += 1
    if not per_object:
        sys.exit(f"halves: {run} has no labelled fit or validation records")
    meshes = defaultdict(lambda: defaultdict(list))
    for name in per_object:
        cls, mesh = mesh_of(name + ".h5")
        meshes[cls][mesh].append(name)
    recorded = json.load(open(SPLIT))
    score = lambda names: balanced_accuracy([per_object[n[: -len(".h5")]] for n in names if n[: -len(".h5")] in per_object])
    fit, validation = score(recorded["fit"]), score(recorded["validation"])
    rng = random.Random(seed)
    gaps, scores = [], []
    for _ in range(draws):
        sides = ([], [])
        for cls in sorted(meshes):
            ids = sorted(meshes[cls])
            rng.shuffle(ids)
            for i, mesh in enumerate(ids):
                sides[0 if i < (len(ids) + 1) // 2 else 1].extend(meshes[cls][mesh])
        a, b = (balanced_accuracy([per_object[n] for n in side]) for side in sides)
        gaps.append(a - b)
        scores += [a, b]
    gaps.sort()
    scores.sort()
    pct = lambda xs, q: xs[min(len(xs) - 1, int(q * len(xs)))]
    print(f"{run}: {len(per_object)} calibration objects, all together {balanced_accuracy(list(per_object.values())):.3f}")
    print(f"recorded split: fit {fit:.3f}, validation {validation:.3f}, gap {fit - validation:+.3f}")
    print(f"{draws} other splits: gap between the halves 2.5 / 50 / 97.5 %: "
          f"{pct(gaps, 0.025):+.3f} / {pct(gaps, 0.5):+.3f} / {pct(gaps, 0.975):+.3f}; "
          f"as wide as the recorded one or wider in {100 * sum(abs(g) >= abs(fit - validation) for g in gaps) / draws:.1f} %")
    print(f"a half scores 2.5 / 50 / 97.5 %: {pct(scores, 0.025):.3f} / {pct(scores, 0.5):.3f} / {pct(scores, 0.975):.3f}; "
          f"at most the validation part's {validation:.3f} in {100 * sum(s <= validation for s in scores) / len(scores):.1f} %")


def vote(runs):
    """Per part: each run's balanced accuracy on the labelled grasps all of them simulated, and that
    of the majority verdict (held when more than half of the runs hold it). Runs on different parts
    of equal accuracy vote out the verdicts that sub-millimetre details of the parts decide."""
    if len(runs) % 2 == 0:
        sys.exit("vote: give an odd number of runs, so that every vote has a majority")
    for part in PARTS:
        by_run = [labelled_by_grasp(run, part) for run in runs]
        common = set.intersection(*(set(v) for v in by_run))
        if not common:
            continue

        def score(held):
            tally = [0, 0, 0, 0]
            for k in common:
                tally[confusion_index({"success": held(k), "label": by_run[0][k]["label"]})] += 1
            return balanced_accuracy([tally])

        singles = [score(lambda k, v=v: v[k]["success"]) for v in by_run]
        majority = score(lambda k: 2 * sum(v[k]["success"] for v in by_run) > len(runs))
        print(f"{part}: n {len(common)}, each run " + " ".join(f"{b:.3f}" for b in singles) + f", majority {majority:.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("split")
    s.add_argument("--seed", type=int, default=0)
    r = sub.add_parser("run")
    r.add_argument("--out", required=True)
    r.add_argument("--sample", type=int, default=100)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--parts", default=",".join(PARTS), help="which of fit, validation, dev to run, in order")
    r.add_argument("--protocol", default="acronym")
    r.add_argument("--protocol-file")
    r.add_argument("--eval-args", default="", help="more `mjgrasp eval` flags, e.g. '--threads 2 --cache DIR'")
    r.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "mjgrasp"))
    t = sub.add_parser("table")
    t.add_argument("runs", nargs="+")
    f = sub.add_parser("flips")
    f.add_argument("base")
    f.add_argument("other")
    pa = sub.add_parser("paired")
    pa.add_argument("base")
    pa.add_argument("other")
    pa.add_argument("--resamples", type=int, default=2000)
    pa.add_argument("--seed", type=int, default=0)
    g = sub.add_parser("geometry")
    g.add_argument("run")
    d = sub.add_parser("diagnose")
    d.add_argument("runs", nargs="+")
    d.add_argument("--classes", default="Bowl,Knife,Scissors")
    h = sub.add_parser("halves")
    h.add_argument("run")
    h.add_argument("--draws", type=int, default=5000)
    h.add_argument("--seed", type=int, default=0)
    v = sub.add_parser("vote")
    v.add_argument("runs", nargs="+")
    args = ap.parse_args()
    if args.command == "split":
        split(args.seed)
    elif args.command == "run":
        run(args)
    elif args.command == "flips":
        flips(args.base, args.other)
    elif args.command == "diagnose":
        diagnose(args.runs, args.classes.split(","))
    elif args.command == "paired":
        paired(args.base, args.other, args.resamples, args.seed)
    elif args.command == "halves":
        halves(args.run, args.draws, args.seed)
    elif args.command == "vote":
        vote(args.runs)
    elif args.command == "geometry":
        sys.exit(1 if geometry(args.run) else 0)
    else:
        table(args.runs)


if __name__ == "__main__":
    main()
