"""Speed of one grasp plan by caging (caging tests, certification, squeeze), one core.

The section-V hand (h = 30 mm, w 10–80 mm every 2 mm: 36 widths, r_f = 5 mm) at the paper's
resolution (150 × 150 × 144). Objects: random shapes of the three generator groups (80 mm
circle) standing at (300, 0) mm in the table frame. The off-line mappings of the 36 widths are
built once, before the timed plans, and reported separately; the numba kernels are
compiled by an untimed first plan. Prints median, p90 and max of the
whole plan and of each phase (wall time), and of the plan's CPU time (what the wall time is on
an idle core; the machine is shared), for all plans and for the plans that reach the squeeze.
Plans are certified (`caging.certify`, default `Refinement()`, or to a tolerance with
`--delta-mm MM`: cage / escape / marginal) with the squeeze followed on the
fine maps unless `--coarse-squeeze` (squeeze on the coarse maps) or `--no-certify` (the
coarse certified check, no certification). `--recordings` adds the perceived polygons of the
committed recordings.

`--save FILE` writes each plan's decisions (verdict, pre-grasp width and configuration,
proof, margins, squeeze outcome and grasp width, every candidate's proof) as JSON;
`--compare FILE` checks them against a file saved by another version of the code (e.g. before
a speed-up that must not change any decision) and exits 1 naming every plan that differs.

    .venv/bin/python benchmarks/plan_speed.py [--shapes-per-group 10] [--recordings]
        [--coarse-squeeze | --no-certify] [--delta-mm MM] [--save FILE | --compare FILE]
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from cagepipe.caging.certify import Refinement
from cagepipe.caging.cspace import Grid
from cagepipe.geometry.formation import Hand
from cagepipe.grasp.maps import hand_offline_map
from cagepipe.grasp.plan import PLANNED, Plan, plan_grasp
from cagepipe.sensing.capture_reader import read_capture
from cagepipe.sensing.perception import perceive
from cagepipe.shapes import random_set


def _row(name: str, values: list[float]) -> str:
    v = np.asarray(values)
    return (
        f"  {name:<10} median {np.median(v):7.1f} ms   p90 {np.percentile(v, 90):7.1f} ms   "
        f"max {v.max():7.1f} ms"
    )


def decisions(plan: Plan) -> dict:
    """What a plan decided (no timings): compared across versions of the code by `--compare`."""
    out = plan.to_json()
    keep = (
        "verdict",
        "reason",
        "pregrasp",
        "proof",
        "margin_translation_mm",
        "margin_rotation_deg",
        "certified_resolution_mm",
        "grasp_width_mm",
        "squeeze",
    )
    fields = {key: out[key] for key in keep}
    fields["candidates"] = [
        [float(plan.maps.widths_mm[c.width_index]), c.certificate.proof, c.certificate.level.level]
        for c in plan.candidates or []
    ]
    return fields


def compare(saved: dict, now: dict) -> list[str]:
    """Lines naming the plans whose decisions differ from the saved ones."""
    lines = []
    for name in sorted(set(saved) | set(now)):
        old, new = saved.get(name), now.get(name)
        if old is None or new is None:
            lines.append(f"{name}: only in {'the saved file' if new is None else 'this run'}")
            continue
        for key in sorted(set(old) | set(new)):
            if old.get(key) != new.get(key):
                lines.append(f"{name}: {key} was {old.get(key)!r}, now {new.get(key)!r}")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shapes-per-group", type=int, default=10)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--width-step", type=float, default=2.0)
    parser.add_argument("--no-certify", action="store_true")
    parser.add_argument("--coarse-squeeze", action="store_true")
    parser.add_argument("--recordings", action="store_true")
    parser.add_argument("--save", type=Path)
    parser.add_argument("--compare", type=Path)
    parser.add_argument("--delta-mm", type=float, default=None)
    args = parser.parse_args()
    certify = None if args.no_certify else Refinement(delta_mm=args.delta_mm)
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core

    grid, hand = Grid(), Hand()
    t0 = time.perf_counter()
    for w in hand.widths(args.width_step):
        hand_offline_map(hand, float(w), grid)
    offline_ms = (time.perf_counter() - t0) * 1e3
    shapes = {
        s.id: s.polygon.transformed(300.0, 0.0, 0.0)
        for g in "abc"
        for s in random_set(g, args.shapes_per_group, seed=args.seed).shapes
    }
    recordings = {}
    if args.recordings:
        for path in sorted(Path(__file__).parents[1].joinpath("recordings").glob("*.mcap")):
            recordings[path.stem] = perceive(read_capture(path)).polygon
    polygons = [*shapes.values(), *recordings.values()]
    plan_grasp(polygons[0], hand, grid=grid, width_step_mm=args.width_step, certify=certify,
               fine_squeeze=not args.coarse_squeeze)  # compile the kernels  # fmt: skip
    plans, cpu_ms = [], []
    for polygon in polygons:
        c0 = time.process_time()
        plans.append(
            plan_grasp(
                polygon,
                hand,
                grid=grid,
                width_step_mm=args.width_step,
                certify=certify,
                fine_squeeze=not args.coarse_squeeze,
            )
        )
        cpu_ms.append((time.process_time() - c0) * 1e3)
    squeezed = [p for p in plans if p.squeeze is not None]
    mode = "coarse check" if certify is None else "certified"
    if certify is not None:
        mode += ", squeeze on the " + ("coarse" if args.coarse_squeeze else "fine") + " maps"
    print(
        f"plan ({mode}): {len(plans)} shapes, {len(hand.widths(args.width_step))} widths, grid "
        f"{grid.nx}x{grid.ny}x{grid.ntheta}, one core"
    )
    print(f"  off-line mappings of all widths (once): {offline_ms:.1f} ms")
    print(f"  verdicts: {sum(p.verdict == PLANNED for p in plans)} planned, "
          f"{len(squeezed)} reached the squeeze")  # fmt: skip
    print(f"  load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("all plans")
    print(_row("total", [p.elapsed_ms["total"] for p in plans]))
    print(_row("total cpu", cpu_ms))
    print(_row("map", [p.elapsed_ms["map"] for p in plans]))
    certified = [p for p in plans if "certify" in p.elapsed_ms]
    if certified:
        print(_row("certify", [p.elapsed_ms["certify"] for p in certified]) + " (rejected)")
    if squeezed:
        print("plans with a squeeze")
        for phase in ("total", "map", "clearance", "squeeze"):
            print(_row(phase, [p.elapsed_ms[phase] for p in squeezed]))
        outcomes = collections.Counter(p.squeeze.outcome for p in squeezed)
        print(f"  squeeze outcomes {dict(outcomes)}")
    if recordings:
        n = len(shapes)
        rand, rec = np.median(cpu_ms[:n]), np.median(cpu_ms[n:])
        print(f"random shapes: total cpu median {rand:.1f} ms; recordings: total cpu median "
              f"{rec:.1f} ms, max {max(cpu_ms[n:]):.1f} ms")  # fmt: skip
    made = {name: decisions(plan) for name, plan in zip([*shapes, *recordings], plans, strict=True)}
    if args.save:
        args.save.write_text(json.dumps(made, indent=1))
    if args.compare:
        lines = compare(json.loads(args.compare.read_text()), made)
        print(f"decisions against {args.compare}: {len(lines)} differences")
        for line in lines:
            print(f"  {line}")
        if lines:
            sys.exit(1)


if __name__ == "__main__":
    main()
