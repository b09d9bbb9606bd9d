"""Fit the outline sampler's spread to pick outcomes, on objects the experiment never sees.

The chance planner's estimate is the success fraction of its choice over outline samples
(`sensing.outline_samples`). A sampler spread wider than perception's real error makes the
estimate pessimistic, and safe plans are refused; a narrower one makes it optimistic. This
benchmark scores each candidate setting (`--scales` × `--outwards`) the way the product is
judged: caging_chance plans on a held-out object set (random shapes and MPEG-7 silhouettes
drawn with seeds other than the robustness sets', MPEG-7 files of `robustness_full` left out),
perceived at SR4000 1× as `robustness_full` perceives, at shape 1× and combined 1×
(`chance_full_set.trials`), and the chosen pre-grasp is picked in MuJoCo on the true object
whether or not the plan is accepted. Per setting it prints the Brier score of the estimate
against the outcome (a proper score: the calibrated setting minimises it), acceptance, success
given accepted, the unsafe share and unconditional success.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/chance_sampler_fit.py [--processes 2]
        [--scales 0.6 0.8 1.0 1.3] [--outwards 0.5] [--random 8] [--mpeg7 16] [--out F]
"""

from __future__ import annotations

import argparse
from functools import partial
from multiprocessing import Pool

import pandas as pd
from chance_full_set import MPEG7, full_set_options, trials

from cagepipe import robustness
from cagepipe.sensing.outline_samples import SamplerSettings

HELD_OUT_SEED = 1008
"""Seed of the held-out random shapes and MPEG-7 permutation (the robustness sets use 8)."""


def held_out_objects(o: robustness.RobustnessOptions, n_random: int, n_mpeg7: int) -> list:
    """Random shapes and MPEG-7 silhouettes that no robustness set contains."""
    used = {obj.source for obj in robustness.object_set(
        demo=(), random_per_group=0, n_mpeg7=o.mpeg7_shapes, mpeg7_dir=MPEG7,
        mpeg7_seed=o.mpeg7_seed)}  # fmt: skip
    pool = robustness.object_set(
        demo=(), random_per_group=n_random, random_seed=HELD_OUT_SEED,
        n_mpeg7=n_mpeg7 + len(used), mpeg7_dir=MPEG7, mpeg7_seed=HELD_OUT_SEED,
    )  # fmt: skip
    randoms = [obj for obj in pool if obj.kind != "mpeg7"]
    silhouettes = [obj for obj in pool if obj.kind == "mpeg7" and obj.source not in used]
    return randoms + silhouettes[:n_mpeg7]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--scales", type=float, nargs="+", default=[0.6, 0.8, 1.0, 1.3])
    ap.add_argument("--outwards", type=float, nargs="+", default=[0.5])
    ap.add_argument("--random", type=int, default=8, help="random shapes per group")
    ap.add_argument("--mpeg7", type=int, default=16, help="MPEG-7 silhouettes")
    ap.add_argument("--out", default=None, help="the rows of every setting as CSV")
    args = ap.parse_args()
    o = full_set_options()
    objects = held_out_objects(o, args.random, args.mpeg7)
    print(f"{len(objects)} held-out objects")
    tables = []
    for outward in args.outwards:
        for scale in args.scales:
            sampler = SamplerSettings(scale=scale, outward=outward)
            with Pool(args.processes) as pool:
                rows = [r for rs in pool.imap_unordered(
                    partial(trials, options=o, sampler=sampler), objects) for r in rs]  # fmt: skip
            g = pd.DataFrame(rows).assign(scale=scale, outward=outward)
            tables.append(g)
            for condition, c in g.groupby("condition"):
                planned = c.dropna(subset=["estimate"])
                brier = ((planned.estimate - planned.success.astype(float)) ** 2).mean()
                print(
                    f"scale {scale:g}, outward {outward:g}, {condition}: Brier {brier:.4f} "
                    f"(n = {len(planned)}), accepted {c.accepted.mean():.1%}, given accepted "
                    f"{c[c.accepted].success.mean():.1%}, unsafe "
                    f"{(c.accepted & ~c.success).mean():.1%}, success "
                    f"{(c.accepted & c.success).mean():.1%}",
                    flush=True,
                )
    if args.out:
        pd.concat(tables).to_csv(args.out, index=False)


if __name__ == "__main__":
    main()
