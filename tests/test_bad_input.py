"""Bad input, every verb: one line `cagepipe <verb>: error: <input>: <problem>`, exit 2, and the
output folder holds exactly what it held before. Interruptions leave old or new outputs, whole.

Cases run in-process (`cagepipe.cli.main`); only the signal tests start a process.
"""

from __future__ import annotations

import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from unittest import mock

import numpy as np
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.writer import Writer

from cagepipe import shapes
from cagepipe.cli import main
from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing import mcap_io, sr4000

PLAN = Path(__file__).parent / "data" / "plans" / "shape_square.json"
SQUARE = {"vertices": [[-20, -20], [20, -20], [20, 20], [-20, 20]]}
DISK = {"vertices": [[20 * np.cos(a), 20 * np.sin(a)] for a in np.linspace(0, 6.28, 32, False)]}
HEXAGON = [(20 * np.cos(a), 20 * np.sin(a)) for a in np.linspace(0, 2 * np.pi, 6, False)]
HYPOTHESIS = settings(
    max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    """Good and bad input files shared by every case (never written by a verb)."""
    d = tmp_path_factory.mktemp("inputs")
    (d / "square.json").write_text(json.dumps(SQUARE))
    (d / "disk.json").write_text(json.dumps(DISK))
    (d / "garbage.bin").write_bytes(b"\xff\xfe\x00\x81 binary")
    (d / "overflow.json").write_text('{"vertices": [[1%s, 0], [0, 1], [1, 1]]}' % ("0" * 400))
    (d / "huge.json").write_text(json.dumps({"vertices": [[-1e9, -1e9], [1e9, -1e9], [0, 1e9]]}))
    bowtie = [[-20, -20], [20, 20], [20, -20], [-20, 20], [-25, 0]]
    (d / "crossing.json").write_text(json.dumps({"vertices": bowtie}))
    (d / "bools.json").write_text(json.dumps({"vertices": [[True, 0], [1, 0], [0, 1]]}))
    plan = json.loads(PLAN.read_text())
    for name, change in {
        "hand_string": lambda p: p.update(hand="abc"),
        "no_hand": lambda p: p.pop("hand"),
        "too_wide": lambda p: p["pregrasp"].update(width_mm=1000.0),
        "grasp_opens": lambda p: p.update(grasp_width_mm=p["pregrasp"]["width_mm"] + 5),
        "nan_theta": lambda p: p["pregrasp"].update(theta_rad=float("nan")),
    }.items():
        bad = json.loads(json.dumps(plan))
        change(bad)
        (d / f"plan_{name}.json").write_text(json.dumps(bad))
    formations = {"version": 1, "finger_radius_mm": 5.0, "diameter_mm": 80.0}
    bad_form = {"id": "basic-w1-h2", "kind": "basic", "w_mm": "abc", "h_mm": 30}
    (d / "formations_abc.json").write_text(json.dumps({**formations, "formations": [bad_form]}))
    good_form = {**bad_form, "id": "basic-w48-h30", "w_mm": 48}
    (d / "formations.json").write_text(json.dumps({**formations, "formations": [good_form]}))
    obj = {"id": "o", "kind": "demo", "source": "x", "vertices": SQUARE["vertices"]}
    objects = {"version": 1, "objects": [{**obj, "height_mm": "x"}]}
    (d / "objects_x.json").write_text(json.dumps(objects))
    shapes.write_shape_set(shapes.random_set("a", 3, seed=1), d / "set.parquet")
    table = pq.read_table(d / "set.parquet")
    meta = dict(table.schema.metadata)
    meta[shapes.io.METADATA_KEY] = b"{broken"
    pq.write_table(table.replace_schema_metadata(meta), d / "broken_meta.parquet")
    (d / "empty.npz").write_bytes(b"")
    np.savez(d / "whole.npz", meta=np.array("{}"))
    (d / "truncated.npz").write_bytes((d / "whole.npz").read_bytes()[:60])
    capture = sr4000.simulate_capture(
        Polygon(np.array(SQUARE["vertices"])), (300, 0, 0), n_frames=2
    )
    mcap_io.write_capture(d / "capture.mcap", capture)
    empty = sr4000.simulate_capture(Polygon(np.array(SQUARE["vertices"])), (300, 0, 0),
                                    height_mm=1.0, n_frames=2)  # fmt: skip
    mcap_io.write_capture(d / "empty_table.mcap", empty)
    with open(d / "bad_schema.mcap", "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("sensor_msgs/msg/PointCloud2", "ros2msg", b"not ! a msg [[")
        cid = w.register_channel("/swissranger/pointcloud2_raw", "cdr", sid)
        w.add_message(cid, log_time=1, data=b"\x00\x01\x00\x00junk", publish_time=1)
        w.finish()
    _round_two_inputs(d, plan, formations, good_form, obj)
    return d


def _round_two_inputs(d: Path, plan: dict, formations: dict, form: dict, obj: dict) -> None:
    """Inputs of the second round: empty and duplicated lists, non-rigid frames, bad
    quaternions, a YAML error, a polygon over the vertex limit, maps to conflict with."""
    for name, frame in {
        "scaled": np.diag([2.0, 2.0, 2.0, 1.0]),
        "sheared": np.array([[1, 0.3, 0, 250], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]),
        "mirrored": np.diag([1.0, -1.0, 1.0, 1.0]),
    }.items():
        framed = {**plan, "frames": {"T_base_table": frame.tolist()}}
        (d / f"plan_{name}_frame.json").write_text(json.dumps(framed))
    for name, forms in {"none": [], "twice": [form, form]}.items():
        (d / f"formations_{name}.json").write_text(json.dumps({**formations, "formations": forms}))
    negative = {**formations, "diameter_mm": -80.0, "formations": [form]}
    (d / "formations_negative_diameter.json").write_text(json.dumps(negative))
    good_obj = {**obj, "height_mm": 30.0}
    for name, objs in {"none": [], "twice": [good_obj, good_obj]}.items():
        (d / f"objects_{name}.json").write_text(json.dumps({"version": 1, "objects": objs}))
    calibration = {"parent_frame": "base_link", "child_frame": "swissranger",
                   "translation_m": [0.2, 0.0, 0.8]}  # fmt: skip
    for name, q in {"zero": [0, 0, 0, 0], "scaled": [0, 0, 0, 2]}.items():
        text = json.dumps({**calibration, "rotation_xyzw": q})
        (d / f"calibration_{name}_quaternion.yaml").write_text(text)
    (d / "calibration_broken.yaml").write_text("parent_frame: [base\nchild_frame: }\n")
    angles = np.linspace(0, 2 * np.pi, 200_000, endpoint=False)
    ring = np.round(np.c_[30 * np.cos(angles), 30 * np.sin(angles)], 4).tolist()
    (d / "many_vertices.json").write_text(json.dumps({"vertices": ring}))
    square = Polygon(np.array(SQUARE["vertices"]))
    with mock.patch.object(mcap_io, "_quaternion_xyzw", return_value=np.zeros(4)):
        mcap_io.write_capture(d / "zero_tf.mcap", sr4000.simulate_capture(square, n_frames=1))
    grid = ["--grid", "40,40,16", "--width-step", "10"]
    argv = ["cspace", "--polygon", str(d / "square.json"), "--out", str(d / "maps.npz"), *grid]
    assert main(argv) == 0


@pytest.fixture()
def out(tmp_path) -> Path:
    """An output folder holding the outputs of an earlier run (which must survive)."""
    d = tmp_path / "out"
    d.mkdir()
    for name in ("p.json", "m.npz", "c.mcap", "s.parquet", "s.jsonl", "f.json", "t.parquet",
                 "o.json", "report.json", "r.rrd"):  # fmt: skip
        (d / name).write_text(f"old {name}")
    return d


def _listing(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else b"<dir>"
        for p in sorted(folder.rglob("*"))
    }


def refused(argv: list[str], out: Path, capsys, match: str = "") -> str:
    """Run `argv`; assert exit 2, one error line naming the verb, and `out` untouched."""
    before = _listing(out)
    capsys.readouterr()
    code = main(argv)
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, captured.err
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert lines[0].startswith(f"cagepipe {argv[0]}: error: "), lines[0]
    assert re.search(match, lines[0]), lines[0]
    assert _listing(out) == before
    return lines[0]


# (verb, arguments with {i} = inputs and {o} = output folder, pattern the message must hold)
CASES = {
    # undecodable and overflowing input files
    "cage-decode": ("cage --polygon {i}/garbage.bin --formation 60,50", r"garbage\.bin: not UTF-8"),
    "cage-overflow": ("cage --polygon {i}/overflow.json --formation 60,50", "overflow.json"),
    "plan-decode": ("plan --polygon {i}/garbage.bin --out {o}/p.json", "not UTF-8"),
    "cspace-decode": ("cspace --polygon {i}/garbage.bin --out {o}/m.npz", "not UTF-8"),
    "cspace-overflow": ("cspace --polygon {i}/overflow.json --out {o}/m.npz", "overflow.json"),
    "capture-decode": ("capture simulate --polygon {i}/garbage.bin --out {o}/c.mcap", "UTF-8"),
    "perceive-decode": ("perceive --capture {i}/garbage.bin --out {o}/p.json", "garbage.bin"),
    "perceive-calibration-decode": (
        "perceive --capture {i}/capture.mcap --calibration {i}/garbage.bin --out {o}/p.json",
        r"garbage\.bin: not UTF-8",
    ),
    "replay-decode": ("replay --plan {i}/garbage.bin --driver sim --out {o}", "garbage.bin"),
    "study-decode": (
        "study run --shapes {i}/set.parquet --formations {i}/garbage.bin --out {o}/s.parquet",
        "garbage.bin",
    ),
    "robustness-decode": (
        "robustness run --objects {i}/garbage.bin --object o --out {o}/t.parquet",
        "garbage.bin",
    ),
    # polygons that are no simple outline with area
    "cage-bool-coordinates": ("cage --polygon {i}/bools.json --formation 60,50", "numbers"),
    "cage-self-crossing": ("cage --polygon {i}/crossing.json --formation 60,50", "cross"),
    "cage-huge-coordinates": ("cage --polygon {i}/huge.json --formation 60,50", "too small"),
    # options out of range or that would not fit in memory
    "cage-grid-memory": (
        "cage --polygon {i}/square.json --formation 60,50 --grid 10000,10000,10000",
        "grid 10000 × 10000 × 10000 boxes needs about",
    ),
    "cage-finger-radius": (
        "cage --polygon {i}/square.json --formation 60,50 --finger-radius 1e6",
        "too small",
    ),
    "cage-extent-tiny": ("cage --polygon {i}/square.json --formation 60,50 --extent 1e-9", "small"),
    "cage-extent-coarse": (
        "cage --polygon {i}/disk.json --formation 60,50 --extent 1e9",
        "box side .* is not smaller than the formation",
    ),
    "cage-nb-negative": ("cage --polygon {i}/square.json --formation 60,50 --nb=-5", "n_b"),
    "plan-width-step-memory": (
        "plan --polygon {i}/square.json --out {o}/p.json --width-step 0.001",
        r"width_step_mm = 0\.001.*needs about",
    ),
    "plan-width-step-zero": ("plan --polygon {i}/square.json --out {o}/p.json --width-step 0", ">"),
    "cspace-width-range": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --width-range 80,10",
        "width",
    ),
    "cspace-self-crossing": ("cspace --polygon {i}/crossing.json --out {o}/m.npz", "cross"),
    "cspace-bool-coordinates": ("cspace --polygon {i}/bools.json --out {o}/m.npz", "numbers"),
    "cspace-grid-memory": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --grid 5000,5000,5000",
        "grid 5000 × 5000 × 5000 boxes needs about",
    ),
    "cspace-width-step-memory": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --width-step 0.0001",
        r"width_step_mm = 0\.0001.*needs about",
    ),
    "cspace-width-step-negative": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --width-step=-2",
        "width_step_mm",
    ),
    "cspace-fixed-distance-nan": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --fixed-distance nan",
        "fixed_distance_mm",
    ),
    "cspace-finger-radius-negative": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --finger-radius=-1",
        "finger_radius_mm",
    ),
    "cspace-extent-coarse": (
        "cspace --polygon {i}/disk.json --out {o}/m.npz --extent 1e9",
        "box side .* is not smaller than the formation",
    ),
    "cspace-options-json": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --options {{broken",
        "--options",
    ),
    "cspace-options-unknown-key": (
        'cspace --polygon {i}/square.json --out {o}/m.npz --options {{"plan":{{"widht_mm":1}}}}',
        "widht_mm",
    ),
    "cspace-out-is-folder": ("cspace --polygon {i}/square.json --out {o}", "is a folder"),
    "capture-height-nan": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --height nan",
        "--height: nan is out of range; valid: a finite number > 0 mm",
    ),
    "capture-frames-zero": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --frames 0",
        r"--frames: 0 is out of range; valid: an integer 1\.\.1000000000",
    ),
    "perceive-target-negative": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json --target=-1",
        "capture.target",
    ),
    "perceive-max-diameter-nan": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json --max-diameter nan",
        "max_diameter_mm",
    ),
    "replay-control-rate-memory": (
        "replay --plan {plan} --driver sim --out {o} --control-rate 1e7",
        r"control rate 1e\+07 Hz .* needs about",
    ),
    "replay-grasp-below-plate": (
        "replay --plan {plan} --driver sim --out {o} --grasp-height -50",
        "grasp_height_mm = -50",
    ),
    "replay-velocity-nan": ("replay --plan {plan} --driver sim --out {o} --velocity-scale nan", ""),
    "shapes-random-none": (
        "shapes random --group a --n 0 --seed 1 --out {o}/s.parquet",
        r"random_shapes = 0 is out of range; valid: 1\.\.1000000",
    ),
    "shapes-random-diameter-nan": (
        "shapes random --group a --n 3 --seed 1 --diameter nan --out {o}/s.parquet",
        "diameter_mm: expected a finite number",
    ),
    "shapes-mpeg7-none": (
        "shapes mpeg7 --dir {i} --n 0 --out {o}/s.parquet",
        "shapes.mpeg7_shapes = 0",
    ),
    "study-sweep-memory": (
        "study formations --sweep 10,80,0.0001 --out {o}/f.json",
        r"step_mm = 0\.0001.*needs about",
    ),
    "study-widths-nan": ("study formations --widths=-5,nan --out {o}/f.json", "finite"),
    "study-widths-negative": ("study formations --widths=-5,10 --out {o}/f.json", "widths_mm"),
    "study-widths-empty": ("study formations --widths , --out {o}/f.json", "widths_mm"),
    "robustness-captures-zero": (
        "robustness run --objects {i}/objects_x.json --object o --captures 0 --out {o}/t.parquet",
        "captures",
    ),
    "robustness-objects-negative": (
        "robustness objects --random-per-group -1 --out {o}/o.json",
        "random_per_group",
    ),
    # plans that do not fit their hand, and malformed fields in every file a verb reads
    "replay-hand-string": (
        "replay --plan {i}/plan_hand_string.json --driver sim --out {o}",
        "hand",
    ),
    "replay-no-hand": ("replay --plan {i}/plan_no_hand.json --driver sim --out {o}", "'hand'"),
    "replay-too-wide": (
        "replay --plan {i}/plan_too_wide.json --driver sim --out {o}",
        r"width_mm = 1000 is outside the hand's width range; valid: 10\.\.80 mm",
    ),
    "replay-grasp-opens": (
        "replay --plan {i}/plan_grasp_opens.json --driver sim --out {o}",
        "must close from the pre-grasp",
    ),
    "replay-nan-theta": (
        "replay --plan {i}/plan_nan_theta.json --driver sim --out {o}",
        "pregrasp.theta_rad: a number is NaN",
    ),
    "study-formation-field": (
        "study run --shapes {i}/set.parquet --formations {i}/formations_abc.json "
        "--out {o}/s.parquet",
        "w_mm",
    ),
    "study-shape-metadata": (
        "study run --shapes {i}/broken_meta.parquet --formations {i}/formations.json "
        "--out {o}/s.parquet",
        r"broken_meta\.parquet: shape-set metadata is not valid JSON",
    ),
    "robustness-object-height": (
        "robustness run --objects {i}/objects_x.json --object o --out {o}/t.parquet",
        "height_mm = 'x'",
    ),
    "plan-cspace-empty": (
        "plan --polygon {i}/square.json --cspace {i}/empty.npz --out {o}/p.json",
        r"empty\.npz: not a cagepipe C-space map",
    ),
    "plan-cspace-truncated": (
        "plan --polygon {i}/square.json --cspace {i}/truncated.npz --out {o}/p.json",
        r"truncated\.npz: not a cagepipe C-space map",
    ),
    "plan-cspace-garbage": (
        "plan --polygon {i}/square.json --cspace {i}/garbage.bin --out {o}/p.json",
        "not a cagepipe C-space map",
    ),
    "perceive-bad-schema": (
        "perceive --capture {i}/bad_schema.mcap --out {o}/p.json",
        "schema or message .* cannot be decoded",
    ),
    # no target: no polygon and no Rerun log
    "perceive-empty-table": (
        "perceive --capture {i}/empty_table.mcap --out {o}/new.json --rerun {o}/new.rrd",
        "no target",
    ),
    # outputs that cannot be written: a folder, under a file, nowhere; nothing clobbered
    "plan-out-is-folder": ("plan --polygon {i}/square.json --out {o}", "is a folder"),
    "plan-rerun-under-file": (
        "plan --polygon {i}/square.json --out {o}/p.json --rerun {o}/p.json/x.rrd "
        "--grid 50,50,24 --width-step 10",
        "p.json",
    ),
    "cspace-out-under-file": (
        "cspace --polygon {i}/square.json --out {o}/m.npz/m.npz --grid 40,40,16",
        "m.npz",
    ),
    "capture-out-nowhere": (
        "capture simulate --polygon {i}/square.json --out /proc/c.mcap",
        r"/proc/c\.mcap: cannot write",
    ),
    "shapes-out-is-folder": ("shapes random --group a --n 3 --seed 1 --out {o}", "is a folder"),
    "replay-out-under-file": ("replay --plan {plan} --driver sim --out {o}/p.json", "p.json"),
    "replay-rerun-under-file": (
        "replay --plan {plan} --driver sim --out {o} --rerun {o}/r.rrd/x.rrd",
        "r.rrd",
    ),
    "study-out-under-file": ("study formations --out {o}/f.json/f.json", "f.json"),
    "perceive-rerun-nowhere": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json --rerun /proc/x.rrd",
        "/proc/x.rrd",
    ),
    # --- round two: numbers (non-finite, negative, zero, huge, not integral) -----------------
    "cage-formation-negative": ("cage --polygon {i}/square.json --formation=-60,50", "--formation"),
    "cage-formation-nan": ("cage --polygon {i}/square.json --formation nan,50", "--formation"),
    "cage-finger-radius-nan": (
        "cage --polygon {i}/square.json --formation 60,50 --finger-radius nan",
        r"--finger-radius: nan is out of range; valid: a finite number >= 0 mm",
    ),
    "cage-grid-not-integral": (
        "cage --polygon {i}/square.json --formation 60,50 --grid 60.5,60,24",
        "--grid",
    ),
    "cage-options-nb-fraction": (
        'cage --polygon {i}/square.json --formation 60,50 --options {{"grid":{{"n_b_boxes":2.5}}}}',
        r"grid\.n_b_boxes: expected an integer",
    ),
    "capture-seed-negative": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --seed=-1",
        r"--seed: -1 is out of range; valid: an integer 0\.\.4294967295",
    ),
    "capture-camera-height-zero": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --camera-height 0",
        "--camera-height",
    ),
    "capture-zstd-level-huge": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --zstd-level 99",
        r"--zstd-level: 99 is out of range; valid: an integer 1\.\.22",
    ),
    "capture-pose-nan": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --pose 300,nan,0",
        "--pose",
    ),
    "capture-rate-inf": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --rate inf",
        "--rate",
    ),
    "cspace-extent-inf": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --extent inf",
        "finite",
    ),
    "perceive-seed-negative": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json "
        '--options {{"capture":{{"seed":-1}}}}',
        r"capture\.seed = -1 is out of range; valid: an integer 0\.\.4294967295",
    ),
    "plan-nb-fraction": ("plan --polygon {i}/square.json --out {o}/p.json --nb 2.5", "--nb"),
    "replay-place-nan": (
        "replay --plan {plan} --driver sim --out {o} --place 250,nan,0",
        "--place",
    ),
    "shapes-random-seed-negative": (
        "shapes random --group a --n 3 --seed=-3 --out {o}/s.parquet",
        r"--seed: -3 is out of range",
    ),
    "shapes-random-n-huge": (
        "shapes random --group a --n 10000000000 --seed 1 --out {o}/s.parquet",
        r"shapes\.random_shapes = 10000000000 is out of range; valid: 1\.\.1000000",
    ),
    "shapes-mpeg7-n-huge": (
        "shapes mpeg7 --dir {i} --n 5000 --out {o}/s.parquet",
        r"shapes\.mpeg7_shapes = 5000 is out of range; valid: 1\.\.1400",
    ),
    "study-run-shard-negative": (
        "study run --shapes {i}/set.parquet --formations {i}/formations.json --shard=-1 "
        "--out {o}/s.parquet",
        r"--shard: -1 is out of range",
    ),
    "study-run-sample-zero": (
        "study run --shapes {i}/set.parquet --formations {i}/formations.json --sample 0 "
        "--out {o}/s.parquet",
        "--sample",
    ),
    "study-certify-seed-negative": (
        "study certify --shards {i}/set.parquet --shapes {i}/set.parquet "
        "--formations {i}/formations.json --seed=-1 --out {o}/s.parquet",
        "--seed",
    ),
    "study-sweep-seed-negative": (
        'study formations --out {o}/f.json --options {{"study":{{"sweep":{{"seed":-1}}}}}}',
        r"study\.sweep\.seed = -1",
    ),
    "robustness-seed-negative": (
        "robustness run --objects {i}/objects_x.json --object o --seed=-1 --out {o}/t.parquet",
        "--seed",
    ),
    "robustness-objects-diameter-negative": (
        "robustness objects --diameter=-80 --out {o}/o.json",
        "--diameter",
    ),
    "robustness-summarise-n-boot-small": (
        "robustness summarise --trials {i}/set.parquet --out-dir {o} --n-boot 5",
        r"--n-boot: 5 is out of range; valid: an integer 100\.\.1000000000",
    ),
    # --- round two: lists and ids (empty, duplicated, negative sizes) -----------------------
    "study-formations-none": (
        "study run --shapes {i}/set.parquet --formations {i}/formations_none.json "
        "--out {o}/s.parquet",
        "no formations",
    ),
    "study-formations-twice": (
        "study run --shapes {i}/set.parquet --formations {i}/formations_twice.json "
        "--out {o}/s.parquet",
        "formation id 'basic-w48-h30' is repeated",
    ),
    "study-formations-negative-diameter": (
        "study run --shapes {i}/set.parquet --formations {i}/formations_negative_diameter.json "
        "--out {o}/s.parquet",
        r"diameter_mm: -80\.0 is less than or equal to the minimum of 0",
    ),
    "study-widths-twice": (
        "study formations --widths 16,32,16 --out {o}/f.json",
        r"study\.widths_mm = \[16\.0, 32\.0, 16\.0\] repeats 16\.0",
    ),
    "study-shapes-diameter-negative": (
        'study formations --out {o}/f.json --options {{"shapes":{{"diameter_mm":-80}}}}',
        "diameter_mm = -80",
    ),
    "robustness-objects-none": (
        "robustness objects --demo , --random-per-group 0 --mpeg7 0 --out {o}/o.json",
        "no objects",
    ),
    "robustness-run-objects-none": (
        "robustness run --objects {i}/objects_none.json --object o --out {o}/t.parquet",
        "no objects",
    ),
    "robustness-run-objects-twice": (
        "robustness run --objects {i}/objects_twice.json --object o --out {o}/t.parquet",
        "object id 'o' is repeated",
    ),
    "robustness-noise-levels-empty": (
        "robustness run --objects {i}/objects_x.json --object o --noise-levels , "
        "--out {o}/t.parquet",
        "noise_levels",
    ),
    # --- round two: transforms (quaternions, rigid frames) ----------------------------------
    "perceive-calibration-zero-quaternion": (
        "perceive --capture {i}/capture.mcap --calibration {i}/calibration_zero_quaternion.yaml "
        "--out {o}/p.json",
        r"rotation_xyzw of frame swissranger in base_link: .* has norm 0",
    ),
    "perceive-calibration-scaled-quaternion": (
        "perceive --capture {i}/capture.mcap --calibration {i}/calibration_scaled_quaternion.yaml"
        " --out {o}/p.json",
        "has norm 2; valid: a unit quaternion",
    ),
    "perceive-tf-zero-quaternion": (
        "perceive --capture {i}/zero_tf.mcap --out {o}/p.json",
        r"zero_tf\.mcap: tf base_link -> swissranger: .* has norm 0",
    ),
    "replay-plan-scaled-frame": (
        "replay --plan {i}/plan_scaled_frame.json --driver sim --out {o}",
        r"frames\.T_base_table: the rotation is not orthonormal \(column norms 2, 2, 2",
    ),
    "replay-plan-sheared-frame": (
        "replay --plan {i}/plan_sheared_frame.json --driver sim --out {o}",
        "not orthonormal",
    ),
    "replay-plan-mirrored-frame": (
        "replay --plan {i}/plan_mirrored_frame.json --driver sim --out {o}",
        "det -1",
    ),
    # --- round two: conflicts between a flag and a file -------------------------------------
    "plan-cspace-finger-radius": (
        "plan --polygon {i}/square.json --cspace {i}/maps.npz --out {o}/p.json --finger-radius 3",
        "--finger-radius 3: redundant with --cspace .*maps.npz, whose maps were made with 5",
    ),
    "plan-cspace-grid": (
        "plan --polygon {i}/square.json --cspace {i}/maps.npz --out {o}/p.json --grid 50,50,16",
        "--grid 50,50,16: redundant .* made with 40,40,16",
    ),
    "plan-cspace-nb": (
        "plan --polygon {i}/square.json --cspace {i}/maps.npz --out {o}/p.json --nb 30",
        "--nb 30: redundant .* made with 25",
    ),
    "plan-cspace-hand-config": (
        "plan --polygon {i}/square.json --cspace {i}/maps.npz --out {o}/p.json "
        '--options {{"plan":{{"fixed_distance_mm":20}},"grid":{{"nx_boxes":40,"ny_boxes":40,'
        '"ntheta_boxes":16}}}}',
        r"plan\.fixed_distance_mm = 20 contradicts --cspace .*maps\.npz, made with 30",
    ),
    "perceive-topic-missing": (
        "perceive --capture {i}/capture.mcap --topic /camera/points --out {o}/p.json",
        "--topic /camera/points is not in the capture; its topics: /swissranger/",
    ),
    # --- round two: messages of one line (parsers, usage) -----------------------------------
    "perceive-calibration-yaml": (
        "perceive --capture {i}/capture.mcap --calibration {i}/calibration_broken.yaml "
        "--out {o}/p.json",
        r"calibration_broken\.yaml: not valid YAML \(.*; .*line",
    ),
    "cage-unknown-flag": (
        "cage --polygon {i}/square.json --formation 60,50 --bogus 1",
        "unrecognized arguments: --bogus",
    ),
    "plan-missing-out": ("plan --polygon {i}/square.json", "required: --out"),
    # --- round two: size limits ---------------------------------------------------------------
    "cage-many-vertices": (
        "cage --polygon {i}/many_vertices.json --formation 60,50",
        "200000 vertices is more than the limit of 5000",
    ),
    "plan-many-vertices": (
        "plan --polygon {i}/many_vertices.json --out {o}/p.json",
        "200000 vertices is more than the limit of 5000",
    ),
    "cspace-many-vertices": (
        "cspace --polygon {i}/many_vertices.json --out {o}/m.npz",
        "200000 vertices",
    ),
    "capture-many-vertices": (
        "capture simulate --polygon {i}/many_vertices.json --out {o}/c.mcap",
        "200000 vertices",
    ),
    "capture-frames-memory": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --frames 100000000",
        "100000000 frames needs about",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_error_line_and_leaves_the_outputs(case, inputs, out, capsys):
    args, match = CASES[case]
    argv = args.format(i=inputs, o=out, plan=PLAN).split()
    assert argv[0] == case.split("-")[0]
    refused(argv, out, capsys, match)


@HYPOTHESIS
@given(data=st.binary(min_size=1, max_size=64).filter(lambda b: not _is_json_object(b)))
@pytest.mark.parametrize(
    "args",
    [
        "cage --polygon {f} --formation 60,50",
        "plan --polygon {f} --out {o}/p.json",
        "replay --plan {f} --driver sim --out {o}",
        "study run --shapes {f} --formations {f} --out {o}/s.parquet",
        "robustness run --objects {f} --object o --out {o}/t.parquet",
        "capture simulate --polygon {f} --out {o}/c.mcap",
    ],
    ids=lambda a: a.split()[0],
)
def test_random_bytes_as_an_input_file_are_one_error(args, data, out, tmp_path, capsys):
    path = tmp_path / "random.json"
    path.write_bytes(data)
    refused(args.format(f=path, o=out).split(), out, capsys)


def _is_json_object(data: bytes) -> bool:
    try:
        return isinstance(json.loads(data), dict)
    except (UnicodeDecodeError, ValueError, RecursionError):
        return False


_bad_coordinate = st.one_of(
    st.sampled_from([float("nan"), float("inf"), True, None, "1", [1]]),
    st.integers(min_value=10**309, max_value=10**400),
)


@HYPOTHESIS
@given(
    vertices=st.one_of(
        # fewer than 3 distinct vertices
        st.lists(st.tuples(st.integers(-50, 50), st.integers(-50, 50)), max_size=2).map(
            lambda v: [list(p) for p in v] * 2
        ),
        # collinear: zero area
        st.tuples(st.integers(1, 20), st.integers(3, 8)).map(
            lambda kn: [[k * kn[0], 2 * k * kn[0]] for k in range(kn[1])]
        ),
        # one bad coordinate in a good hexagon
        st.tuples(_bad_coordinate, st.integers(0, 11)).map(
            lambda bi: [
                [bi[0] if 2 * k + c == bi[1] else round(v, 6) for c, v in enumerate(p)]
                for k, p in enumerate(HEXAGON)
            ]
        ),
    )
)
def test_polygons_without_three_distinct_finite_vertices_and_area_are_refused(
    vertices, out, tmp_path, capsys
):
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"vertices": vertices}, allow_nan=True))
    refused(["cage", "--polygon", str(path), "--formation", "60,50"], out, capsys, "p.json")


_BAD_OPTIONS = {
    "cage": ("cage --polygon {i}/square.json --formation 60,50", "--extent", "> 0"),
    "plan": ("plan --polygon {i}/square.json --out {o}/p.json", "--width-step", "> 0"),
    "replay": ("replay --plan {plan} --driver sim --out {o}", "--tool-length", "> 0"),
    "capture": ("capture simulate --polygon {i}/square.json --out {o}/c.mcap", "--rate", "> 0"),
    "perceive": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json",
        "--simplify-tolerance",
        ">= 0",
    ),
    "shapes": ("shapes random --group b --n 3 --seed 1 --out {o}/s.parquet", "--diameter", "> 0"),
}


@HYPOTHESIS
@given(
    value=st.one_of(
        st.sampled_from(["nan", "inf", "-inf", "-1e300", "-0.5"]),
        st.floats(max_value=-1e-6, allow_nan=False, allow_infinity=False).map(repr),
    )
)
@pytest.mark.parametrize("verb", sorted(_BAD_OPTIONS))
def test_a_non_finite_or_negative_option_is_refused(verb, value, inputs, out, capsys):
    args, flag, _ = _BAD_OPTIONS[verb]
    argv = [*args.format(i=inputs, o=out, plan=PLAN).split(), f"{flag}={value}"]
    refused(argv, out, capsys)


def test_a_batch_ends_with_a_summary_and_a_non_utf8_line_is_one_error_record(
    inputs, tmp_path, capsys
):
    path = tmp_path / "batch.jsonl"
    lines = [json.dumps({"id": "sq", **SQUARE}).encode(), b"\xff\xfe not text", b"[1, 2]"]
    path.write_bytes(b"\n".join(lines) + b"\n")
    code = main(["cage", "--polygons", str(path), "--formation", "60,50", "--grid", "60,60,24"])
    records = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert code == 1
    assert [r.get("id") for r in records[:-1]] == ["sq", "line 2", "line 3"]
    assert "not UTF-8" in records[1]["error"]
    assert records[-1] == {"summary": {"lines": 3, "ok": 1, "errors": 2}}


def test_a_replay_into_an_old_folder_leaves_no_old_output_beside_the_new(out, capsys):
    (out / "joint_states.parquet").write_text("old sim output")
    (out / "notes.txt").write_text("the user's own file")
    assert main(["replay", "--plan", str(PLAN), "--driver", "ros2", "--out", str(out)]) == 0
    names = set(os.listdir(out))
    assert "joint_states.parquet" not in names  # the ros2 driver does not write it
    assert {"report.json", "trajectory.mcap", "notes.txt"} <= names
    assert json.loads((out / "report.json").read_text())["driver"] == "ros2"


# --- interruption ------------------------------------------------------------------------


def _start(argv: list[str]) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])}
    cmd = [sys.executable, "-m", "cagepipe", *argv]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)  # fmt: skip


def _shapes_argv(out: Path, seed: int) -> list[str]:
    return ["shapes", "random", "--group", "a", "--n", "1500", "--seed", str(seed),
            "--out", str(out / "set.parquet")]  # fmt: skip


@pytest.fixture(scope="module")
def shape_runs(tmp_path_factory) -> tuple[Path, Path, float]:
    """Folders holding the outputs of seed 1 (old) and seed 2 (new), and a run's wall time."""
    root = tmp_path_factory.mktemp("runs")
    assert _start(_shapes_argv(root / "old", 1)).wait(timeout=120) == 0
    started = time.monotonic()
    assert _start(_shapes_argv(root / "new", 2)).wait(timeout=120) == 0
    return root / "old", root / "new", time.monotonic() - started


@pytest.mark.parametrize("attempt", range(3))
def test_sigterm_during_a_two_file_write_leaves_old_or_new_outputs_whole(
    attempt, shape_runs, tmp_path
):
    old, new, duration = shape_runs
    out = tmp_path / "out"
    shutil.copytree(old, out)
    proc = _start(_shapes_argv(out, 2))
    time.sleep(random.Random(attempt).uniform(0.3, 1.1) * duration)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == -signal.SIGTERM:  # before Python ran a line of cagepipe: no output
        assert err == ""
    else:
        assert proc.returncode in (0, 128 + signal.SIGTERM), err
        assert "Traceback" not in err
    if proc.returncode == 128 + signal.SIGTERM:
        assert len(err.strip().splitlines()) == 1 and "terminated (SIGTERM)" in err, err
    assert _listing(out) in (_listing(old), _listing(new))  # no .part, no mix


def test_sigint_ends_a_verb_with_one_line_and_status_130(tmp_path):
    proc = _start(_shapes_argv(tmp_path, 3))
    time.sleep(1.0)  # inside the run (imports take longer than this under load, also fine)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode in (0, 130), err
    assert "Traceback" not in err
    if proc.returncode:
        assert err.strip().splitlines() == ["cagepipe shapes: interrupted (SIGINT)"]
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".part")]
