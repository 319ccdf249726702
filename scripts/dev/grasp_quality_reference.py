#!/usr/bin/env python3
"""Reference grasp analytics with numpy/scipy, independent of mjgrasp's Rust code.

Writes tests/fixtures/grasp_quality_scipy.json: random contact sets with, for each, the singular
values of the grasp matrix (numpy SVD), whether the origin is strictly inside the hull of its
columns (scipy linprog), the Ferrari-Canny epsilon (scipy ConvexHull, i.e. qhull) and which of ten
given random wrenches non-negative contact forces balance (linprog). tests/grasp_quality.rs
compares mjgrasp against it. Definitions follow docs/metrics.md.

    python3 scripts/dev/grasp_quality_reference.py [--sets 200] [--seed 1]
"""
import argparse
import json
import pathlib

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, QhullError


def tangents(n):
    a = np.array([1.0, 0, 0]) if abs(n[0]) < 0.6 else np.array([0, 1.0, 0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def grasp_matrix(contacts, edges, torsion, length):
    cols = []
    for c in contacts:
        r, n, mu, gamma = np.array(c["position"]), np.array(c["normal"]), c["friction"], c["torsional_friction"]
        t1, t2 = tangents(n)
        for j in range(edges):
            th = 2 * np.pi * j / edges
            f = n + mu * (np.cos(th) * t1 + np.sin(th) * t2)
            cols.append(np.concatenate([f, np.cross(r, f) / length]))
        if torsion and gamma > 0:
            for s in (1, -1):
                cols.append(np.concatenate([n, (np.cross(r, n) + s * gamma * n) / length]))
    return np.array(cols).T


def strictly_inside(g):
    if np.linalg.matrix_rank(g) < 6:
        return False
    n = g.shape[1]
    c = np.zeros(n + 1)
    c[-1] = -1
    a_eq = np.vstack([np.hstack([g, np.zeros((6, 1))]), np.hstack([np.ones((1, n)), [[0]]])])
    b_eq = np.concatenate([np.zeros(6), [1]])
    a_ub = np.hstack([-np.eye(n), np.ones((n, 1))])
    res = linprog(c, A_ub=a_ub, b_ub=np.zeros(n), A_eq=a_eq, b_eq=b_eq, bounds=[(None, None)] * (n + 1), method="highs")
    return res.status == 0 and res.x[-1] > 1e-8


def epsilon(g):
    try:
        hull = ConvexHull(g.T)
    except QhullError:
        return 0.0
    offsets = hull.equations[:, -1]
    return float(max(0.0, np.min(-offsets)))


def resists(g, w):
    res = linprog(np.zeros(g.shape[1]), A_eq=g, b_eq=w, bounds=[(0, None)] * g.shape[1], method="highs")
    return res.status == 0


def random_set(rng):
    k = int(rng.integers(2, 6))
    contacts = []
    for _ in range(k):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        n = -d + 0.4 * rng.normal(size=3)
        n /= np.linalg.norm(n)
        contacts.append({
            "position": list(d * rng.uniform(0.02, 0.08)),
            "normal": list(n),
            "friction": float(rng.uniform(0.1, 1.0)),
            "torsional_friction": float(rng.choice([0.0, rng.uniform(0.002, 0.02)])),
        })
    return {
        "contacts": contacts,
        "edges": int(rng.choice([4, 6, 8])),
        "torsion": bool(rng.random() < 0.7),
        "torque_length": float(rng.uniform(0.05, 0.12)),
        "wrenches": rng.uniform(-1, 1, size=(10, 6)).tolist(),
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--sets", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default=str(pathlib.Path(__file__).parent.parent.parent / "tests/fixtures/grasp_quality_scipy.json"))
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    cases = []
    for _ in range(args.sets):
        case = random_set(rng)
        g = grasp_matrix(case["contacts"], case["edges"], case["torsion"], case["torque_length"])
        sigma = np.linalg.svd(g, compute_uv=False)
        inside = strictly_inside(g)
        case["expected"] = {
            "singular_values": [float(s) for s in sigma],
            "strictly_inside": bool(inside),
            "epsilon": epsilon(g) if inside else 0.0,
            "resisted": [bool(resists(g, np.array(w))) for w in case["wrenches"]],
        }
        cases.append(case)
    pathlib.Path(args.out).write_text(json.dumps({"generator": "scripts/dev/grasp_quality_reference.py", "seed": args.seed, "cases": cases}, separators=(",", ":")))
    inside = sum(c["expected"]["strictly_inside"] for c in cases)
    print(f"{len(cases)} contact sets, origin strictly inside for {inside}; wrote {args.out}")


if __name__ == "__main__":
    main()
