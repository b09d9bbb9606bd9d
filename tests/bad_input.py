"""Inputs and checks shared by the bad-input tests (`test_bad_input*.py`).

`make_inputs` writes good and bad input files once a session (fixture `bad_inputs` in
`conftest.py`); `refused` runs a verb in-process and asserts the one error line, exit 2 and an
output folder byte-identical to before.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from unittest import mock

import mcap.writer
import numpy as np
import pyarrow.parquet as pq
from hypothesis import HealthCheck, settings
from mcap.writer import Writer

from cagepipe import shapes
from cagepipe.cli import main
from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing import capture_messages, capture_writer, sr4000

PLAN = Path(__file__).parent / "data" / "plans" / "shape_square.json"
SQUARE = {"vertices": [[-20, -20], [20, -20], [20, 20], [-20, 20]]}
DISK = {"vertices": [[20 * np.cos(a), 20 * np.sin(a)] for a in np.linspace(0, 6.28, 32, False)]}
HEXAGON = [(20 * np.cos(a), 20 * np.sin(a)) for a in np.linspace(0, 2 * np.pi, 6, False)]
HYPOTHESIS = settings(
    max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def make_inputs(d: Path) -> Path:
    """Good and bad input files in `d`, shared by every case (never written by a verb)."""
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
    capture_writer.write_capture(d / "capture.mcap", capture)
    empty = sr4000.simulate_capture(Polygon(np.array(SQUARE["vertices"])), (300, 0, 0),
                                    height_mm=1.0, n_frames=2)  # fmt: skip
    capture_writer.write_capture(d / "empty_table.mcap", empty)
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
    quaternions, a YAML error, a polygon over the vertex limit, a capture over the memory
    budget, maps to conflict with."""
    for name, frame in {
        "scaled": np.diag([2.0, 2.0, 2.0, 1.0]),
        "sheared": np.array([[1, 0.3, 0, 250], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]),
        "mirrored": np.diag([1.0, -1.0, 1.0, 1.0]),
    }.items():
        framed = {**plan, "frames": {"T_base_table": frame.tolist()}}
        (d / f"plan_{name}_frame.json").write_text(json.dumps(framed))
    placed = np.eye(4)
    placed[0, 3] = 250.0
    (d / "plan_placed_frame.json").write_text(
        json.dumps({**plan, "frames": {"T_base_table": placed.tolist()}})
    )
    (d / "pose.json").write_text(json.dumps({"pose": {"x_mm": 300, "y_mm": 0, "theta_rad": 0}}))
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
    zero = {"return_value": np.zeros(4)}
    with (
        mock.patch.object(capture_messages, "quaternion_xyzw", **zero),
        mock.patch.object(capture_writer, "quaternion_xyzw", **zero),
    ):
        capture_writer.write_capture(
            d / "zero_tf.mcap", sr4000.simulate_capture(square, n_frames=1)
        )
    whole = mcap.writer.ChunkIndex
    claimed = {"side_effect": lambda **kw: whole(**{**kw, "uncompressed_size": 2**50})}
    with mock.patch.object(mcap.writer, "ChunkIndex", **claimed):  # a 1 PiB capture, as indexed
        capture_writer.write_capture(
            d / "huge_capture.mcap", sr4000.simulate_capture(square, n_frames=1)
        )
    grid = ["--grid", "40,40,16", "--width-step", "10"]
    argv = ["cspace", "--polygon", str(d / "square.json"), "--out", str(d / "maps.npz"), *grid]
    assert main(argv) == 0


def old_outputs(d: Path) -> Path:
    """Output folder `d` holding the outputs of an earlier run (which must survive)."""
    d.mkdir()
    for name in ("p.json", "m.npz", "c.mcap", "s.parquet", "s.jsonl", "f.json", "t.parquet",
                 "o.json", "report.json", "r.rrd"):  # fmt: skip
        (d / name).write_text(f"old {name}")
    return d


def listing(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else b"<dir>"
        for p in sorted(folder.rglob("*"))
    }


def refused(argv: list[str], out: Path, capsys, match: str = "") -> str:
    """Run `argv`; assert exit 2, one error line naming the verb, and `out` untouched."""
    before = listing(out)
    capsys.readouterr()
    code = main(argv)
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, captured.err
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert lines[0].startswith(f"cagepipe {argv[0]}: error: "), lines[0]
    assert re.search(match, lines[0]), lines[0]
    assert listing(out) == before
    return lines[0]


def start(argv: list[str]) -> subprocess.Popen:
    """`python -m cagepipe ARGV` in a subprocess (this checkout's cagepipe), pipes open."""
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])}
    cmd = [sys.executable, "-m", "cagepipe", *argv]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)  # fmt: skip


def running(proc: subprocess.Popen, timeout_s: float = 120.0) -> None:
    """Wait until `proc` (from `start`) runs cagepipe's own code: it then catches SIGTERM,
    which the bare interpreter does not (Linux: /proc/PID/status, SigCgt). A signal sent
    before, while Python itself starts, gets Python's own handling, outside cagepipe's reach."""
    status = Path(f"/proc/{proc.pid}/status")
    deadline = time.monotonic() + timeout_s
    while proc.poll() is None and time.monotonic() < deadline:
        try:
            caught = next(line for line in status.read_text().splitlines()
                          if line.startswith("SigCgt:"))  # fmt: skip
        except (OSError, StopIteration):
            return
        if int(caught.split()[1], 16) >> (signal.SIGTERM - 1) & 1:
            return
        time.sleep(0.005)
