"""Perception at the sensor's limit (issue 22): the refined outline against the top view's, on
20-frame captures of the robustness objects at 0×, 1× and 2× SR4000 noise.

    python benchmarks/perception_refinement.py [--captures 2] [--first-capture 0] [--levels 0 1 2]
        [--mpeg7-dir ../shared/data/mpeg7] [--objects demo-box random_a-0000 ...] [--tsv F]
        [--sensor sr4000|point]

Objects, poses and capture seeds are the `robustness` section's (workflow/config.yaml): the
15 objects of `robustness.object_set`, captures c = 0.. with the pose and seed the trials draw.
Per level: median IoU, median p95 boundary error perceived → true and true → perceived,
median and largest Hausdorff distance, the fallbacks, the calibrated bound's coverage of the
true p95 (share of captures whose bound is at least their perceived → true p95), and the
median perception CPU time per capture (this process's CPU time; one core). The top view's
outline (`refine_outline=False`) is measured on the same captures. Targets (1×): IoU ≥ 0.96,
p95 ≤ 1.0 mm both ways, Hausdorff ≤ 2.5 mm, none above 6 mm; 0×: p95 ≤ 0.5 mm; coverage
90-99 %; ≤ 1 s per capture.

`--sensor point` measures on captures of another sensor model (no inverse crime):
`point_sensor.simulate_point_capture` (point-sampled pixels, Student-t range-proportional noise,
a range bias growing with incidence) at the level's noise scale, written as a rosbag2 MCAP
directory by rosbags (`rosbag2.write_rosbag2`) and read back by `capture_reader.read_capture`;
the truth is the simulation's (rosbag2 files carry none). Targets (1×): IoU ≥ 0.94, p95 ≤ 1.5 mm
both ways.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
import zlib
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from cagepipe.geometry.polygon import Polygon
from cagepipe.robustness.conditions import ExecutionDraw
from cagepipe.robustness.objects import object_set
from cagepipe.robustness.trials import TABLE_XY_MM
from cagepipe.sensing.capture_reader import read_capture
from cagepipe.sensing.outline_accuracy import polygon_error
from cagepipe.sensing.outline_error import two_way_boundary_p95_mm
from cagepipe.sensing.perception import perceive
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.sensing.point_sensor import PointSensorNoise, simulate_point_capture
from cagepipe.sensing.rosbag2 import write_rosbag2
from cagepipe.sensing.sr4000 import NoiseModel, simulate_capture

REPO = Path(__file__).resolve().parents[1]


def _captures(obj, section: dict, n: int, first: int = 0):
    """(c, pose, seed) of the trials' captures c = first .. first + n − 1 of `obj` (as
    `robustness.trials.run_object` draws them; c ≥ `robustness.captures` are held out)."""
    base = zlib.crc32(obj.id.encode())
    for c in range(first, first + n):
        draw = np.random.default_rng([section["seed"], base, c])
        jitter = section["pose_jitter_mm"]
        pose = np.array(
            [
                TABLE_XY_MM[0] + draw.uniform(-1, 1) * jitter,
                TABLE_XY_MM[1] + draw.uniform(-1, 1) * jitter,
                draw.uniform(0, 2 * np.pi),
            ]
        )
        ExecutionDraw.draw(draw)
        yield c, pose, int(draw.integers(2**31))


def _point_capture(obj, pose, seed: int, level: float, frames: int):
    """The point-sampled sensor's capture, through a rosbags-written rosbag2 MCAP file."""
    capture = simulate_point_capture(obj.polygon, pose, height_mm=obj.height_mm, seed=seed,
                                     n_frames=frames, noise=PointSensorNoise(scale=level),
                                     name=obj.id)  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        write_rosbag2(Path(tmp) / obj.id, capture)
        back = read_capture(Path(tmp) / obj.id)
    return dataclasses.replace(back, truth=capture.truth)


def _measure(capture, refine: bool, seed: int) -> dict:
    t0 = time.process_time()
    seen = perceive(capture, options=PerceptionOptions(seed=seed, refine_outline=refine))
    cpu_s = time.process_time() - t0
    if seen.verdict != "target":
        return {"perceived": False, "cpu_s": cpu_s, "reason": seen.reason}
    truth = Polygon(capture.truth.polygon_table_mm)
    err = polygon_error(seen.polygon, truth)
    two = two_way_boundary_p95_mm(seen.polygon, truth)
    bound = seen.quality.get("error_bound_mm")
    return {
        "perceived": True,
        "cpu_s": cpu_s,
        "iou": err["iou"],
        "hausdorff_mm": err["hausdorff_mm"],
        "p95_seen_to_true_mm": two["boundary_p95_perceived_to_true_mm"],
        "p95_true_to_seen_mm": two["boundary_p95_true_to_perceived_mm"],
        "bound_mm": np.nan if bound is None else bound,
        "fit_depth_sigma_mm": seen.quality.get("fit_depth_sigma_mm", np.nan),
        "method": seen.quality.get("outline_method"),
        "reason": seen.quality.get("outline_fallback_reason", ""),
        "n_vertices": len(seen.polygon.vertices_mm),
    }


def _summary(rows: pd.DataFrame) -> None:
    for (refined, level), g in rows.groupby(["refined", "level"]):
        ok = g[g.perceived]
        covered = (ok.bound_mm >= ok.p95_seen_to_true_mm).mean()
        print(
            f"{'refined' if refined else 'top view'} {level:g}x: n {len(g)} "
            f"(perceived {len(ok)}, fallback {int((ok.method == 'fallback').sum())})  "
            f"IoU {ok.iou.median():.3f}  p95 seen->true {ok.p95_seen_to_true_mm.median():.2f} "
            f"true->seen {ok.p95_true_to_seen_mm.median():.2f} mm  Hausdorff median "
            f"{ok.hausdorff_mm.median():.2f} max {ok.hausdorff_mm.max():.2f} mm  "
            f"bound coverage {100 * covered:.0f} %  CPU median {g.cpu_s.median():.2f} s"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--captures", type=int, default=None, help="per object (config's)")
    parser.add_argument(
        "--first-capture",
        type=int,
        default=0,
        help="first capture index (2 and up: seeds the trials do not use)",
    )
    parser.add_argument("--levels", type=float, nargs="+", default=None)
    parser.add_argument("--mpeg7-dir", type=Path, default=REPO / "../shared/data/mpeg7")
    parser.add_argument("--objects", nargs="*", default=None, help="object ids (default all)")
    parser.add_argument("--tsv", type=Path, default=None, help="write the rows here")
    parser.add_argument("--sensor", choices=("sr4000", "point"), default="sr4000")
    args = parser.parse_args()
    section = yaml.safe_load((REPO / "workflow/config.yaml").read_text())["robustness"]
    objects = object_set(
        demo=section["demo_objects"],
        random_per_group=section["random_per_group"],
        random_seed=section["random_seed"],
        n_mpeg7=section["mpeg7_shapes"],
        mpeg7_dir=args.mpeg7_dir,
        mpeg7_seed=section["mpeg7_seed"],
    )
    if args.objects:
        objects = [o for o in objects if o.id in set(args.objects)]
    levels = args.levels if args.levels is not None else section["noise_levels"]
    rows = []
    for obj in objects:
        for c, pose, seed in _captures(
            obj, section, args.captures or section["captures"], args.first_capture
        ):
            for level in levels:
                if args.sensor == "point":
                    capture = _point_capture(obj, pose, seed, level, section["frames"])
                else:
                    capture = simulate_capture(
                        obj.polygon,
                        pose,
                        height_mm=obj.height_mm,
                        seed=seed,
                        n_frames=section["frames"],
                        noise=NoiseModel(scale=level),
                        name=obj.id,
                    )
                for refine in (True, False):
                    row = _measure(capture, refine, seed)
                    rows.append(row | {"object": obj.id, "capture": c, "level": level,
                                       "refined": refine})  # fmt: skip
                r = rows[-2]
                print(
                    f"{obj.id:16s} c{c} {level:g}x  IoU {r.get('iou', np.nan):.3f}  p95 "
                    f"{r.get('p95_seen_to_true_mm', np.nan):.2f}/"
                    f"{r.get('p95_true_to_seen_mm', np.nan):.2f}  H "
                    f"{r.get('hausdorff_mm', np.nan):.2f}  bound {r.get('bound_mm', np.nan):.2f}"
                    f"  {r.get('method')} {r.get('reason', '')}  {r['cpu_s']:.2f} s",
                    flush=True,
                )
    table = pd.DataFrame(rows)
    if args.tsv:
        table.to_csv(args.tsv, sep="\t", index=False)
    _summary(table)


if __name__ == "__main__":
    main()
