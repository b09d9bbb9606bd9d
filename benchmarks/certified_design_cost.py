"""CPU cost and answers of the design-level certification on a seeded shape sample, and the
full certified study's projected CPU time.

For `--shapes-per-set` shapes of a seeded draw (`sample_shapes`) of each study set (random
a, b, c at the study's seeds, 1000 shapes each; MPEG-7 from ../shared/data/mpeg7, 1100
class-stratified at seed 0, with `--mpeg7`), the plain caging test runs with the basic
design's 20 formations and the one-actuator rows h = 10, 20, 30, 40 mm (widths 10…80 mm in
5 mm steps, as the full sweep's shards hold them) at the paper's resolution; then every
design is certified as `certify_designs` does (plain-caged formations smallest region
first until one is a proven cage) with `--method` (default slabs, the δ-complete θ-slab
certifier) to `--delta-mm`, on one core.

Prints per design the proof shares and the CPU per shape (median, p90, mean, max), then the
projection: mean CPU per shape and design × the study's shapes (4100, or 3000 without
MPEG-7) × 5 designs, in CPU hours and as wall time on 2 and on 64 cores. The plain tests are
not counted: the study and the full sweep have them in their shards.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/certified_design_cost.py
        [--shapes-per-set 20] [--mpeg7] [--method slabs|boxes] [--delta-mm 0.05]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

import numpy as np
import pandas as pd

from cagepipe.caging.certify.answers import METHODS
from cagepipe.caging.cspace import Grid
from cagepipe.shapes import random_set
from cagepipe.shapes.mpeg7 import mpeg7_set
from cagepipe.study.certification.designs import certify_designs
from cagepipe.study.certification.samples import sample_shapes
from cagepipe.study.certification.verdict import PROOF_ONLY
from cagepipe.study.formations import study_formations, sweep_formations
from cagepipe.study.shards import run_shard

STUDY_SEEDS = {"a": 1, "b": 2, "c": 3}  # workflow/config.yaml shapes.random_seeds
STUDY_RANDOM_SHAPES, STUDY_MPEG7_SHAPES = 1000, 1100  # shapes.random_shapes, mpeg7_shapes
WIDTHS, HEIGHTS = [16, 32, 48, 64, 80], [10, 20, 30, 40]  # study.widths_mm, heights_mm
ROWS = ["h10", "h20", "h30", "h40"]  # study.certified_design.rows_h_mm
N_B = 25


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shapes-per-set", type=int, default=20)
    parser.add_argument("--mpeg7", action="store_true", help="the MPEG-7 set too")
    parser.add_argument("--method", choices=METHODS, default="slabs")
    parser.add_argument("--delta-mm", type=float, default=0.05)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    os.sched_setaffinity(0, {max(os.sched_getaffinity(0))})  # one core (the last)
    grid = Grid()
    refinement = dataclasses.replace(PROOF_ONLY, method=args.method, delta_mm=args.delta_mm)

    sets = [random_set(g, STUDY_RANDOM_SHAPES, seed=s) for g, s in STUDY_SEEDS.items()]
    if args.mpeg7:
        here = os.path.dirname(os.path.abspath(__file__))
        sets.append(mpeg7_set(os.path.join(here, "../../shared/data/mpeg7"), seed=0))
    ids = pd.DataFrame(
        [(s.name, shape.id) for s in sets for shape in s.shapes], columns=["set", "shape_id"]
    )
    sample = sample_shapes(ids, per_set=args.shapes_per_set, seed=args.seed)
    picked = {(r.set, r.shape_id) for r in sample.itertuples()}
    kept = [dataclasses.replace(s, shapes=[x for x in s.shapes if (s.name, x.id) in picked])
            for s in sets]  # fmt: skip

    t0 = time.process_time()
    basic = study_formations(WIDTHS, HEIGHTS)
    rows = [f for f in sweep_formations(10, 80, 5) if f.h_mm in (10, 20, 30, 40)]
    shards = {}
    for name, forms in (("basic", basic), ("rows", rows)):
        parts = [run_shard(s.name, s.shapes, forms, finger_radius_mm=0.0, grid=grid, n_b=N_B)
                 for s in kept]  # fmt: skip
        shards[name] = pd.concat(parts, ignore_index=True)
    print(f"plain tests of {len(sample)} shapes × {len(basic) + len(rows)} formations: "
          f"{time.process_time() - t0:.0f} s CPU; certifying with {args.method}, "
          f"δ = {args.delta_mm:g} mm")  # fmt: skip

    kw = {"finger_radius_mm": 0.0, "grid": grid, "n_b": N_B, "refinement": refinement}
    out = pd.concat([
        certify_designs(sample, shards["basic"], kept, designs=["basic"], **kw),
        certify_designs(sample, shards["rows"], kept, designs=ROWS, **kw),
    ])  # fmt: skip

    print(f"{'design':<7} {'cage':>6} {'escape':>7} {'marginal':>9} {'undecided':>10}"
          f" {'median':>8} {'p90':>8} {'mean':>8} {'max':>8}  (CPU ms per shape)")  # fmt: skip
    for design, d in out.groupby("design", sort=False):
        share = {p: 100 * (d["proof"] == p).mean() for p in ("cage", "escape", "marginal",
                                                             "undecided")}  # fmt: skip
        cpu = d["cpu_ms"]
        print(f"{design:<7} {share['cage']:5.1f}% {share['escape']:6.1f}% "
              f"{share['marginal']:8.1f}% {share['undecided']:9.1f}% {cpu.median():8.0f} "
              f"{cpu.quantile(0.9):8.0f} {cpu.mean():8.0f} {cpu.max():8.0f}")  # fmt: skip
    for name, d in out.groupby("set", sort=False):
        print(f"  {name}: mean {d['cpu_ms'].mean():.0f} ms per shape and design")
    shapes = 3 * STUDY_RANDOM_SHAPES + (STUDY_MPEG7_SHAPES if args.mpeg7 else 0)
    per_set = out.groupby("set")["cpu_ms"].mean()
    sizes = {s.name: len(s.shapes) for s in sets}
    cpu_h = sum(per_set[n] * sizes[n] for n in per_set.index) * (1 + len(ROWS)) / 3.6e6
    print(f"sample: {len(out)} shape-designs, {out['cpu_ms'].sum() / 1e3:.0f} s CPU")
    print(f"projected full certified study ({shapes} shapes × {1 + len(ROWS)} designs): "
          f"{cpu_h:.2f} CPU h; wall {60 * cpu_h / 2:.0f} min on 2 cores, "
          f"{60 * cpu_h / 64:.1f} min on 64 cores")  # fmt: skip
    print("total CPU", f"{np.round(time.process_time() - t0):.0f} s")


if __name__ == "__main__":
    main()
