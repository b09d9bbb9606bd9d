"""Speed of the cage certifier (`caging.certify.certify`) on one candidate, one core.

Candidates: the 60 mm disk (the section-V hand, h = 30 mm, r_f = 5 mm) at its formation
centre for open widths across and beyond the analytic window (63.2, 70) mm, and the largest
coarse region's optimal configuration of random shapes of the three generator groups at
every 4 mm of width. Prints, per candidate kind, the proofs found and the median, p90 and
max wall and CPU time of one certification (numba kernels compiled before the timed runs).
Then the certified plans of the committed recordings (perceived, then `plan_grasp(...,
certify=Refinement())`: caging maps, certification and squeeze): verdict and proof of each,
median and max wall and CPU time of a plan.

    .venv/bin/python benchmarks/certify_speed.py [--shapes-per-group 2]
"""

from __future__ import annotations

import argparse
import collections
import os
import time
from pathlib import Path

import numpy as np

from cagepipe.caging.certify import Refinement, certify
from cagepipe.caging.clearance import optimal_configuration
from cagepipe.caging.cspace import Grid
from cagepipe.caging.regions import cage_test
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.maps import hand_offline_map
from cagepipe.grasp.plan import plan_grasp
from cagepipe.sensing.capture_reader import read_capture
from cagepipe.sensing.perception import perceive
from cagepipe.shapes import random_set


def _timed(polygon, formation, q, grid):
    w0, c0 = time.perf_counter(), time.process_time()
    cert = certify(polygon, formation, q, grid=grid)
    return cert, (time.perf_counter() - w0) * 1e3, (time.process_time() - c0) * 1e3


def _report(name: str, rows: list) -> None:
    if not rows:
        print(f"{name}: no candidates")
        return
    wall = np.array([r[1] for r in rows])
    cpu = np.array([r[2] for r in rows])
    proofs = collections.Counter(r[0].proof for r in rows)
    print(f"{name}: {len(rows)} candidates, proofs {dict(proofs)}")
    for label, v in (("wall", wall), ("cpu", cpu)):
        print(
            f"  {label:<5} median {np.median(v):8.1f} ms   p90 {np.percentile(v, 90):8.1f} ms"
            f"   max {v.max():8.1f} ms"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shapes-per-group", type=int, default=2)
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args()
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    grid, hand = Grid(), Hand()
    a = np.linspace(0, 2 * np.pi, 96, endpoint=False)
    disk = Polygon(np.c_[30 * np.cos(a), 30 * np.sin(a)])
    for w in (66.0, 67.0):  # compile the kernels (67 mm: rounds with the kept search too)
        certify(disk, hand.formation(w), np.zeros(3), grid=grid)

    rows = []
    for w in (64.0, 66.0, 68.0, 72.0, 76.0):
        rows.append(_timed(disk, hand.formation(w), np.zeros(3), grid))
        cert = rows[-1][0]
        level, wall_ms = cert.level.cell_mm, rows[-1][1]
        print(f"  disk w = {w:g} mm: {cert.proof} at {level:.3g} mm, {wall_ms:.0f} ms")
    _report("60 mm disk", rows)

    rows = []
    for group in "abc":
        for shape in random_set(group, args.shapes_per_group, seed=args.seed).shapes:
            for w in np.arange(80.0, 9.0, -4.0):
                formation = hand.formation(float(w))
                result = cage_test(shape.polygon, hand_offline_map(hand, float(w), grid))
                if not result.caged:
                    continue
                flat, region = result.region_boxes()
                seed = optimal_configuration(flat[region == 1], grid, formation, shape.polygon)
                if seed.exact_clearance_mm <= 0:
                    continue
                q = np.array([seed.x_mm, seed.y_mm, seed.theta_rad])
                rows.append(_timed(shape.polygon, formation, q, grid))
    _report("random shapes, largest coarse region", rows)

    wall, cpu = [], []
    for path in sorted(Path(__file__).parents[1].joinpath("recordings").glob("*.mcap")):
        polygon = perceive(read_capture(path)).polygon
        w0, c0 = time.perf_counter(), time.process_time()
        plan = plan_grasp(polygon, hand, grid=grid, certify=Refinement())
        wall.append((time.perf_counter() - w0) * 1e3)
        cpu.append((time.process_time() - c0) * 1e3)
        proof = plan.to_json()["proof"]
        print(f"  {path.stem:<13} {plan.verdict:<8} proof {proof}, {cpu[-1]:.0f} ms cpu")
    print(f"plans of {len(wall)} recordings (certification included)")
    for label, v in (("wall", np.array(wall)), ("cpu", np.array(cpu))):
        print(f"  {label:<5} median {np.median(v):8.1f} ms   max {v.max():8.1f} ms")


if __name__ == "__main__":
    main()
