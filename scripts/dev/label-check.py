#!/usr/bin/env python3
"""Which FleX positives could any Franka finger hold? For every labelled grasp a run failed with
`nothing_grasped` (our closed fingers touched nothing) while FleX kept the object, the object's
mesh (not its convex parts) is sampled densely and put in the hand frame, and the closing region
of each finger model is searched for it:

- our pads (mjcf/franka_hand.xml: |y| <= 8.7 mm, z 94.6...112.2 mm, between the open fingers);
- ACRONYM's collision finger, which FleX used (docs/protocol.md: the whole inner face, |y| <= 10.5
  mm, z 58.4...112.2 mm).

Mesh inside our pads' region: the simulation lost it — squeezed out while the fingers closed (the
hand-object distance grew by more than 1 cm since the start; a lower bound of how far it went) or
not (the parts or the contacts missed it). Inside ACRONYM's finger only:
the finger models differ (FleX grips with the face below our pads). In neither: nothing was
between FleX's fingers either — the label looks wrong.

  scripts/dev/label-check.py RUN [RUN...]   (needs h5py and numpy; reads the records' objects again)
"""
import json, os, sys
from collections import defaultdict

import h5py
import numpy as np

OPEN = 0.04  # each finger's opening, m
REGIONS = {"our pads": (0.0087, 0.0946, 0.1122), "ACRONYM finger": (0.0105, 0.0584, 0.1122)}
SAMPLES = 200_000
KINDS = ("between our pads, squeezed out", "between our pads, stayed", "in ACRONYM's finger only", "in neither: label looks wrong")


def mesh_points(path, scale):
    vertices, faces = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                vertices.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                ids = [int(t.split("/")[0]) for t in line.split()[1:]]
                ids = [i - 1 if i > 0 else len(vertices) + i for i in ids]
                faces += [(ids[0], ids[k], ids[k + 1]) for k in range(1, len(ids) - 1)]
    v, t = np.array(vertices) * scale, np.array(faces)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    rng = np.random.default_rng(0)
    pick = rng.choice(len(t), SAMPLES, p=area / area.sum())
    u, w = rng.random((2, SAMPLES))
    flip = u + w > 1
    u[flip], w[flip] = 1 - u[flip], 1 - w[flip]
    points = a[pick] + u[:, None] * (b[pick] - a[pick]) + w[:, None] * (c[pick] - a[pick])
    return np.vstack([v, points])


def inside(points, region):
    half_width, z_low, z_high = region
    x, y, z = points.T
    return bool(np.any((np.abs(x) <= OPEN) & (np.abs(y) <= half_width) & (z >= z_low) & (z <= z_high)))


def main(runs):
    wanted = defaultdict(list)
    for run in runs:
        for part in sorted(os.listdir(run)):
            path = os.path.join(run, part, "grasps.jsonl")
            if not os.path.exists(path):
                continue
            with open(os.path.join(run, part, "summary.json")) as f:
                sources = json.load(f)["sources"]
            with open(path) as f:
                for line in f:
                    r = json.loads(line)
                    if r.get("label") and r["failed_stage"] == "nothing_grasped":
                        moved_to = r["measurements"]["hand_object_distance"]
                        wanted[sources[r["object"]]].append((r["class"], r["grasp_index"], moved_to))
    tally = defaultdict(lambda: defaultdict(int))
    for h5, grasps in sorted(wanted.items()):
        with h5py.File(h5) as f:
            mesh = os.path.join(os.path.dirname(os.path.dirname(h5)), f["object/file"][()].decode())
            points = mesh_points(mesh, float(f["object/scale"][()]))
            transforms = f["grasps/transforms"][()]
        homogeneous = np.hstack([points, np.ones((len(points), 1))])
        for cls, index, moved_to in grasps:
            local = (np.linalg.inv(transforms[index]) @ homogeneous.T).T[:, :3]
            ours, theirs = (inside(local, REGIONS[k]) for k in ("our pads", "ACRONYM finger"))
            # The hand starts at the grasp pose: hand-object distance = the grasp's translation.
            squeezed = moved_to is not None and abs(moved_to - np.linalg.norm(transforms[index][:3, 3])) > 0.01
            verdict = KINDS[0 if ours and squeezed else 1 if ours else 2 if theirs else 3]
            tally[cls][verdict] += 1
            tally["**pooled**"][verdict] += 1
    kinds = KINDS
    print("| class | FleX positives we find `nothing_grasped` | " + " | ".join(kinds) + " |\n|---|---|---|---|---|---|")
    for cls in sorted(tally, key=lambda c: (c.startswith("*"), c)):
        counts = tally[cls]
        print(f"| {cls} | {sum(counts.values())} | " + " | ".join(str(counts[k]) for k in kinds) + " |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
