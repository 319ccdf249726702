"""The Python package on the bundled demo objects: the same records as the command line, byte
for byte; arrays, dicts and callbacks in and out; bad arrays named by row; Ctrl-C stops."""

import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import mjgrasp

ROOT = Path(__file__).resolve().parents[2]
BINARY = Path(os.environ.get("MJGRASP_BIN", ROOT / "target" / "release" / "mjgrasp"))
# A coarse decomposition keeps it quick; the CLI gets the same settings.
COARSE = {"backend": "vhacd", "resolution": 64, "concavity": 0.01, "max_hulls": 64}
COARSE_FLAGS = ["--decomposition", "vhacd", "--vhacd-resolution", "64"]


def cli(*args):
    out = subprocess.run([str(BINARY), *map(str, args)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    root = tmp_path_factory.mktemp("demo")
    cli("demo", "--out", root / "dataset", "--grasps", "8")
    return root / "dataset"


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


def box_grasps(n):
    """Hands from above the demo box (5 × 6 × 10 cm, base at z 0), turned about the vertical."""
    grasps = []
    for k in range(n):
        a = np.pi * k / n
        turn = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        down = np.diag([1.0, -1.0, -1.0])  # approach −z
        pose = np.eye(4)
        pose[:3, :3] = turn @ down
        pose[:3, 3] = [0.0, 0.0, 0.1 + 0.1034 - 0.02]
        grasps.append(pose)
    return np.array(grasps)


def test_array_grasps_give_the_records_of_the_cli_byte_for_byte(demo, cache, tmp_path):
    box = demo / "grasps" / "Box_demo_box_1.0.h5"
    grasps = box_grasps(6)
    np.save(tmp_path / "box.npy", grasps)
    cli("eval", "--dataset", demo, "--grasps", tmp_path / "box.npy", "--cache", cache, "--threads", "2", "--out", tmp_path / "cli", "--quiet", *COARSE_FLAGS, box)
    res = mjgrasp.evaluate(box, grasps, threads=2, cache=cache, decomposition=COARSE)
    assert res.record_lines() == (tmp_path / "cli" / "grasps.jsonl").read_text().splitlines()
    assert len(res) == 6 and res.success.any(), "some hand from above holds the box"
    assert list(res.grasp_index) == list(range(6))
    assert res.records()[0]["object"] == "Box_demo_box_1.0"
    summary = res.summary()
    assert summary["total"]["grasps"] == 6 and summary["mjgrasp_version"] == mjgrasp.__version__
    assert np.isfinite(res.closed_gap[res.success]).all()
    assert np.isnan(res.robust).all(), "lift does not perturb"


def test_rapier_from_python_gives_the_records_of_the_cli(demo, cache, tmp_path):
    box = demo / "grasps" / "Box_demo_box_1.0.h5"
    grasps = box_grasps(3)
    np.save(tmp_path / "box.npy", grasps)
    cli("eval", "--dataset", demo, "--grasps", tmp_path / "box.npy", "--engine", "rapier", "--cache", cache, "--out", tmp_path / "cli", "--quiet", *COARSE_FLAGS, box)
    res = mjgrasp.evaluate(box, grasps, engine="rapier", cache=cache, decomposition=COARSE)
    assert res.record_lines() == (tmp_path / "cli" / "grasps.jsonl").read_text().splitlines()
    assert all(r["engine"]["name"] == "rapier" for r in res.records())
    assert res.summary()["engine"]["rapier"]["friction_combine"] == "max"
    with pytest.raises(ValueError, match=r'engine="bullet": unknown engine "bullet" \(known: mujoco, rapier\)'):
        mjgrasp.evaluate(box, grasps, engine="bullet")


def test_an_mjcf_gripper_evaluates_as_on_the_command_line(demo, cache, tmp_path):
    gripper = "mjcf:" + str(ROOT / "tests" / "fixtures" / "mjcf-gripper" / "parallel_jaw.xml")
    h5 = demo / "grasps" / "Box_demo_box_1.0.h5"
    cli("eval", h5, "--gripper", gripper, "--cache", cache, "--out", tmp_path / "cli", "--quiet", *COARSE_FLAGS)
    res = mjgrasp.evaluate(h5, gripper=gripper, cache=cache, decomposition=COARSE)
    assert res.record_lines() == (tmp_path / "cli" / "grasps.jsonl").read_text().splitlines()
    assert res.summary()["gripper"]["name"] == "parallel_jaw (test fixture)"
    with pytest.raises(ValueError, match="no interface file"):
        mjgrasp.evaluate(h5, gripper="mjcf:" + str(tmp_path / "nowhere.xml"), cache=cache, decomposition=COARSE)


def test_a_mesh_spec_and_graspgen_yaml_evaluate_with_the_gripper_the_file_names(demo, cache, tmp_path):
    spec, yaml = demo / "mesh-only" / "canister.json", demo / "mesh-only" / "canister.2f140.yaml"
    cli("eval", "--mesh", spec, "--grasps", yaml, "--format", "graspgen", "--cache", cache, "--out", tmp_path / "cli", "--quiet", *COARSE_FLAGS)
    res = mjgrasp.evaluate(spec, yaml, format="graspgen", cache=cache, decomposition=COARSE)
    assert res.record_lines() == (tmp_path / "cli" / "grasps.jsonl").read_text().splitlines()
    assert res.summary()["gripper"]["name"].startswith("robotiq-2f-140")
    # The same spec as a dict.
    as_dict = json.loads(spec.read_text())
    as_dict["mesh"] = str(spec.parent / as_dict["mesh"])
    as_dict["name"] = "canister"
    again = mjgrasp.evaluate(as_dict, yaml, format="graspgen", cache=cache, decomposition=COARSE)
    assert again.record_lines() == res.record_lines()
    assert res.errors == [] and res.summary()["gripper"]["chosen_by"].endswith("canister.2f140.yaml")
    with pytest.raises(ValueError, match="is for gripper robotiq_2f_140, not franka: pass force_gripper=True"):
        mjgrasp.evaluate(spec, yaml, format="graspgen", gripper="franka", cache=cache, decomposition=COARSE)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda g: g[:, :3, :], r"grasps: expected an \(N, 4, 4\) array of homogeneous poses, got shape \(4, 3, 4\)"),
        (lambda g: g.astype(np.int64), "grasps: expected float32 or float64 values, got int64"),
        (lambda g: np.where(np.arange(4)[:, None, None] == 2, np.nan, g), r"grasps\[2\]: matrix has NaN or infinite entries"),
        (lambda g: g + np.where(np.arange(4)[:, None, None] == 3, np.pad(np.full((3, 3), 0.2), ((0, 1), (0, 1))), 0), r"grasps\[3\]: rotation is not orthonormal"),
        (lambda g: g[:0], "grasps: the array holds no grasp"),
    ],
)
def test_bad_arrays_raise_value_error_naming_the_row(demo, edit, message):
    box = demo / "grasps" / "Box_demo_box_1.0.h5"
    started = time.monotonic()
    with pytest.raises(ValueError, match=message):
        mjgrasp.evaluate(box, edit(box_grasps(4)))
    assert time.monotonic() - started < 5, "refused before any simulation"


@pytest.mark.parametrize("argument, value", [("threads", -1), ("sample", -1), ("sample", 2.5)])
def test_counts_below_one_raise_value_error_naming_the_argument(demo, argument, value):
    with pytest.raises(ValueError, match=rf"{argument}={value}: must be at least 1"):
        mjgrasp.evaluate(demo / "grasps" / "Box_demo_box_1.0.h5", box_grasps(2), **{argument: value})


def test_grasps_in_millimetres_raise_and_grasps_out_of_reach_warn(demo, cache):
    box = demo / "grasps" / "Box_demo_box_1.0.h5"
    millimetres = box_grasps(4)
    millimetres[:, :3, 3] *= 1000.0
    with pytest.raises(RuntimeError, match=r"are the grasp translations in millimetres\? scaled by 0.001"):
        mjgrasp.evaluate(box, millimetres, cache=cache, decomposition=COARSE)
    beside = box_grasps(4)
    beside[:, 0, 3] += 0.3
    with pytest.warns(UserWarning, match="4 of 4 grasps put the fingertips farther from the object than the hand opens"):
        res = mjgrasp.evaluate(box, beside, cache=cache, decomposition=COARSE)
    assert res.summary()["objects"][0]["placement"]["far"] == 4


def test_float32_arrays_are_read_as_the_cli_reads_them(demo, cache, tmp_path):
    box = demo / "grasps" / "Box_demo_box_1.0.h5"
    grasps = box_grasps(3).astype(np.float32)
    np.save(tmp_path / "box32.npy", grasps)
    cli("eval", "--dataset", demo, "--grasps", tmp_path / "box32.npy", "--cache", cache, "--out", tmp_path / "cli", "--quiet", *COARSE_FLAGS, box)
    res = mjgrasp.evaluate(box, grasps, cache=cache, decomposition=COARSE)
    assert res.record_lines() == (tmp_path / "cli" / "grasps.jsonl").read_text().splitlines()


def test_progress_and_custom_protocols(demo, cache):
    mug = demo / "grasps" / "Mug_demo_mug_1.0.h5"
    seen = []
    custom = mjgrasp.protocol("lift")
    custom["name"], custom["version"] = "lift-short-hold", 1
    custom["stages"] = custom["stages"][:3]
    res = mjgrasp.evaluate(mug, None, protocol=custom, cache=cache, decomposition=COARSE, progress=lambda done, total: seen.append((done, total)))
    assert {r["protocol"] for r in res.records()} == {"custom:lift-short-hold"}
    assert {r["protocol_hash"] for r in res.records()} == {res.summary()["protocol_id"]["hash"]}
    assert res.summary()["protocol"]["stages"] == custom["stages"]
    assert seen and seen[-1][0] <= seen[-1][1] == 8
    assert all(a[0] <= b[0] for a, b in zip(seen, seen[1:])), "progress only grows"
    with pytest.raises(ValueError, match="not a preset"):
        mjgrasp.protocol("lift2")
    with pytest.raises(ValueError, match="protocol=…: missing field"):
        mjgrasp.evaluate(mug, None, protocol={"name": "broken"})


@pytest.fixture
def ctrl_c_raises():
    """SIGINT raising KeyboardInterrupt, as in an interactive session. A process started in the
    background by a non-interactive shell inherits SIGINT ignored, and Python then installs no
    handler: the signal would be dropped before it reached the engine."""
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, inherited)


def test_ctrl_c_stops_the_run_promptly(demo, cache, ctrl_c_raises):
    bowl = demo / "grasps" / "Bowl_demo_bowl_1.0.h5"
    # A protocol long enough that the run cannot finish before the signal.
    slow = mjgrasp.protocol("lift")
    slow["name"] = "lift-long-hold"
    slow["stages"].append({"kind": "hold", "duration": 600.0})
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        mjgrasp.evaluate(bowl, None, protocol=slow, cache=cache, decomposition=COARSE, threads=2)
    timer.cancel()
    assert time.monotonic() - started < 60, "the trials in flight end, then the call returns"


def cli_fails(*args):
    """Runs the CLI expecting it to refuse: its exit status and stderr."""
    out = subprocess.run([str(BINARY), *map(str, args)], capture_output=True, text=True)
    return out.returncode, out.stderr


@pytest.fixture(scope="module")
def bad_inputs(demo, tmp_path_factory):
    """Files for the bad-use cases: a YAML without its gripper, a protocol with a misspelt key,
    a grasp file of unknown type, a spec whose mesh is missing."""
    root = tmp_path_factory.mktemp("bad")
    yaml = (demo / "mesh-only" / "canister.2f140.yaml").read_text()
    (root / "canister.yaml").write_text("".join(line for line in yaml.splitlines(True) if not line.startswith("gripper:")))
    typo = mjgrasp.protocol("lift")
    typo["grip_forse"] = 30.0
    (root / "typo.json").write_text(json.dumps(typo))
    np.savetxt(root / "grasps.txt", np.zeros((2, 7)))
    (root / "missing.json").write_text(json.dumps({"mesh": str(root / "nope.stl")}))
    np.save(root / "box.npy", box_grasps(2))
    return root


# Each case: the Python call, the CLI arguments, the Python exception and message, the CLI's message.
# Both refuse before simulating; the CLI exits 2.
BAD_USE = {
    "zero threads": (
        lambda d, b: mjgrasp.evaluate(d / "grasps/Box_demo_box_1.0.h5", threads=0),
        lambda d, b: ["eval", d / "grasps/Box_demo_box_1.0.h5", "--threads", "0"],
        ValueError, "threads=0: must be at least 1", "--threads 0: must be at least 1"),
    "zero sample": (
        lambda d, b: mjgrasp.evaluate(d / "grasps/Box_demo_box_1.0.h5", sample=0),
        lambda d, b: ["eval", d / "grasps/Box_demo_box_1.0.h5", "--sample", "0"],
        ValueError, "sample=0: must be at least 1", "--sample 0: must be at least 1"),
    "a gripper not named": (
        lambda d, b: mjgrasp.evaluate(d / "mesh-only/canister.json", b / "canister.yaml"),
        lambda d, b: ["eval", "--mesh", d / "mesh-only/canister.json", "--grasps", b / "canister.yaml"],
        ValueError, r"graspgen grasps do not say which gripper they were made for: pass gripper=…", "graspgen grasps do not say which gripper they were made for: pass --gripper"),
    "an out-of-range decomposition": (
        lambda d, b: mjgrasp.evaluate(d / "grasps/Box_demo_box_1.0.h5", decomposition={"backend": "auto", "target_excess_p95_mm": -1}),
        lambda d, b: ["eval", d / "grasps/Box_demo_box_1.0.h5", "--decomposition", "auto", "--excess-target-mm=-1"],
        ValueError, r'decomposition\["target_excess_p95_mm"\]=-1: must be a positive number of mm', "--excess-target-mm -1: must be a positive number of mm"),
    "a misspelt decomposition setting": (
        lambda d, b: mjgrasp.evaluate(d / "grasps/Box_demo_box_1.0.h5", decomposition={"backend": "vhacd", "resolutoin": 64}),
        lambda d, b: ["eval", d / "grasps/Box_demo_box_1.0.h5", "--decomposition", "vhacd", "--vhacd-resolutoin", "64"],
        ValueError, r'decomposition=…: unknown key "resolutoin" \(known: .*resolution', "unexpected argument '--vhacd-resolutoin'"),
    "a misspelt protocol key": (
        lambda d, b: mjgrasp.evaluate(d / "grasps/Box_demo_box_1.0.h5", protocol=json.loads((b / "typo.json").read_text())),
        lambda d, b: ["eval", d / "grasps/Box_demo_box_1.0.h5", "--protocol-file", b / "typo.json"],
        ValueError, 'protocol=…: unknown key "grip_forse"', 'typo.json: unknown key "grip_forse"'),
    "a grasp file of unknown type": (
        lambda d, b: mjgrasp.evaluate(d / "grasps/Box_demo_box_1.0.h5", b / "grasps.txt"),
        lambda d, b: ["eval", d / "grasps/Box_demo_box_1.0.h5", "--grasps", b / "grasps.txt"],
        ValueError, "grasps.txt: cannot tell the grasp format from the file's extension: pass format=…", "grasps.txt: cannot tell the grasp format from the file's extension: pass --format"),
    "nothing evaluated": (
        lambda d, b: mjgrasp.evaluate(b / "missing.json", b / "box.npy"),
        lambda d, b: ["eval", "--mesh", b / "missing.json", "--grasps", b / "box.npy"],
        RuntimeError, "nothing was evaluated: .*nope.stl not found", "nope.stl not found"),
}


@pytest.mark.parametrize("case", BAD_USE)
def test_bad_use_means_the_same_in_python_and_on_the_command_line(demo, bad_inputs, tmp_path, case):
    call, args, exception, python_message, cli_message = BAD_USE[case]
    with pytest.raises(exception, match=python_message):
        call(demo, bad_inputs)
    status, stderr = cli_fails(*args(demo, bad_inputs), "--out", tmp_path / "cli", "--quiet")
    assert status == 2 and cli_message in stderr, (status, stderr)


def test_report_intervals_match_an_independent_computation(demo, cache, tmp_path):
    """The report's Wilson intervals against scipy's, and its bootstrap interval of a difference
    against a numpy bootstrap of the same objects (percentile method, many more resamples)."""
    from scipy.stats import binomtest

    for name, protocol in (("lift", "lift"), ("acronym", "acronym")):
        cli("eval", "--dataset", demo, "--protocol", protocol, "--cache", cache, "--out", tmp_path / name, "--quiet", *COARSE_FLAGS)
    # Two protocols: a difference between them is computed only when asked for.
    cli("report", f"lift={tmp_path / 'lift'}", f"acronym={tmp_path / 'acronym'}", "--out", tmp_path / "report", "--allow-different")
    table = json.loads((tmp_path / "report" / "table.json").read_text())
    rows = {row["model"]: row for row in table["models"]}
    for name, row in rows.items():
        summary = json.loads((tmp_path / name / "summary.json").read_text())
        k, n = summary["total"]["successes"], summary["total"]["grasps"]
        expected = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        assert row["success"]["n"] == n and abs(row["success"]["rate"] - k / n) < 1e-12
        assert abs(row["success"]["low"] - expected.low) < 1e-9 and abs(row["success"]["high"] - expected.high) < 1e-9, (row, expected)

    [difference] = table["differences"]
    assert (difference["a"], difference["b"]) == ("lift", "acronym")
    per_object = []
    for name in ("lift", "acronym"):
        summary = json.loads((tmp_path / name / "summary.json").read_text())
        per_object.append({o["object"]: (o["successes"], o["grasps"]) for o in summary["objects"]})
    objects = sorted(per_object[0])
    a = np.array([per_object[0][o] for o in objects], dtype=float)
    b = np.array([per_object[1][o] for o in objects], dtype=float)
    rng = np.random.default_rng(0)
    picks = rng.integers(0, len(objects), size=(20000, len(objects)))
    draws = a[picks, 0].sum(1) / a[picks, 1].sum(1) - b[picks, 0].sum(1) / b[picks, 1].sum(1)
    low, high = np.percentile(draws, [2.5, 97.5])
    assert abs(difference["difference"] - (a[:, 0].sum() / a[:, 1].sum() - b[:, 0].sum() / b[:, 1].sum())) < 1e-12
    assert difference["objects"] == len(objects) and difference["resamples"] == 1000
    # 1000 resamples of 5 objects: the percentiles are coarse, so agree within a few points.
    assert abs(difference["low"] - low) < 0.04 and abs(difference["high"] - high) < 0.04, (difference, low, high)
