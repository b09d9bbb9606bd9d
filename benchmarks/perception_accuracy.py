"""Perception accuracy and speed: IoU, Hausdorff (mm), centroid error (mm), ms per frame.

    .venv/bin/python benchmarks/perception_accuracy.py [--recordings recordings] [--n 40]
        [--ablation]

Part 1: every committed capture in recordings/ (read from the MCAP file; truth from its
metadata). Part 2: a seeded simulated sweep (box, octagon, triangle, L, random stars; random
placement near x = 300 mm, y = 0 and rotation; 3 frames each; default SR4000 noise).
`--ablation` adds the first 20 sweep captures with the horizontal noise at σ 3.5, 1.75 and
0 mm (other errors unchanged). Goals at 0.8 m: centroid ≤ 3 mm, Hausdorff ≤ 7 mm, ≤ 20 ms per
frame. Time per frame = the capture's whole perception (frames and their fusion) / its
frames, best of 3 runs, as wall time and as this process's CPU time (the CPU figure is the
one that does not depend on what else runs on a shared machine).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing.capture_reader import read_capture
from cagepipe.sensing.outline_accuracy import polygon_error
from cagepipe.sensing.perception import perceive
from cagepipe.sensing.sr4000 import NoiseModel, simulate_capture


def _row(name: str, capture, *, quiet: bool = False) -> dict:
    runs, cpu = [], []
    for _ in range(3):  # time: best of 3 (the machine is shared)
        t0 = time.process_time()
        runs.append(perceive(capture))
        cpu.append((time.process_time() - t0) * 1e3)
    result = runs[0]
    n = len(capture.frames)
    ms, cpu_ms = min(r.elapsed_ms for r in runs) / n, min(cpu) / n
    if result.verdict != "target":
        print(f"{name:16s} no target: {result.reason}")
        return {"ms_per_frame": ms, "cpu_ms_per_frame": cpu_ms}
    err = polygon_error(result.polygon, Polygon(capture.truth.polygon_table_mm))
    if not quiet:
        print(
            f"{name:16s} IoU {err['iou']:.3f}  Hausdorff {err['hausdorff_mm']:5.2f} mm  centroid "
            f"{err['centroid_error_mm']:4.2f} mm  {ms:5.1f} ms/frame (CPU {cpu_ms:4.1f} ms)"
        )
    return err | {"ms_per_frame": ms, "cpu_ms_per_frame": cpu_ms}


def _summary(title: str, rows: list[dict]) -> None:
    ok = [r for r in rows if "iou" in r]
    print(f"-- {title}: {len(ok)}/{len(rows)} with a target")
    for key, unit in (
        ("iou", ""),
        ("hausdorff_mm", " mm"),
        ("centroid_error_mm", " mm"),
        ("ms_per_frame", " ms"),
        ("cpu_ms_per_frame", " ms"),
    ):
        v = np.array([r[key] for r in (rows if key.endswith("per_frame") else ok)])
        print(
            f"   {key:18s} median {np.median(v):7.3f}{unit}  p90 {np.percentile(v, 90):7.3f}"
            f"{unit}  worst {(v.min() if key == 'iou' else v.max()):7.3f}{unit}"
        )


def _sweep_shape(k: int, rng: np.random.Generator) -> tuple[str, np.ndarray]:
    a = 2 * np.pi * np.arange(9) / 9
    kinds = {
        "box": np.array([[-30.0, -20.0], [30.0, -20.0], [30.0, 20.0], [-30.0, 20.0]]),
        "octagon": 35.0 * np.c_[np.cos(a[:8] * 9 / 8), np.sin(a[:8] * 9 / 8)],
        "triangle": np.array([[-35.0, -28.0], [35.0, -28.0], [3.0, 35.0]]),
        "L": np.array([[0, 0], [60, 0], [60, 20], [20, 20], [20, 60], [0, 60]], float) - 25.0,
        "star": 37.5 * np.c_[np.cos(a), np.sin(a)] * rng.uniform(0.35, 1.0, (9, 1)),
    }
    name = list(kinds)[k % len(kinds)]
    return name, kinds[name]


def _sweep(n: int, seed: int, noise: NoiseModel, *, quiet: bool = False) -> list[dict]:
    rng = np.random.default_rng(seed)
    rows = []
    for k in range(n):
        name, outline = _sweep_shape(k, rng)
        pose = (300.0 + rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(0, np.pi))
        capture = simulate_capture(
            outline,
            pose,
            height_mm=rng.uniform(25, 45),
            seed=int(rng.integers(1 << 31)),
            n_frames=3,
            noise=noise,
        )
        rows.append(_row(f"{name}#{k}", capture, quiet=quiet))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recordings", type=Path, default=Path("recordings"))
    parser.add_argument("--n", type=int, default=40, help="captures in the simulated sweep")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument(
        "--ablation",
        action="store_true",
        help="also: the first 20 sweep captures with horizontal noise σ 3.5, 1.75, 0 mm",
    )
    args = parser.parse_args()

    rows = [_row(p.stem, read_capture(p)) for p in sorted(args.recordings.glob("*.mcap"))]
    _summary(f"recordings ({args.recordings})", rows)
    sweep = _sweep(args.n, args.seed, NoiseModel())
    _summary(f"simulated sweep (seed {args.seed}, {args.n} captures, 3 frames)", sweep)
    if args.ablation:
        for sigma in (3.5, 1.75, 0.0):
            rows = _sweep(20, args.seed, NoiseModel(lateral_sigma_mm=sigma), quiet=True)
            _summary(f"ablation: horizontal noise σ {sigma} mm (20 sweep captures)", rows)


if __name__ == "__main__":
    main()
