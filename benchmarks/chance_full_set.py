"""caging_chance alone on `robustness_full`'s captures, at shape 1× and combined 1×.

The full object set (config sections `robustness` and `robustness_full`), one capture each,
seeded as the experiment seeds it (`robustness.trials.capture_draw`), perceived as the
experiment perceives it (`trials.see`), with the certified plan's proven cages as candidates
(`chance_method.plan_method`), and the chosen pre-grasp picked in MuJoCo on the TRUE object with
the condition's execution error (`scoring.score_physics`). These are the trials of
caging_chance in `snakemake robustness_full` (2 h 15 min), without the other methods and the
other conditions (about 20 min on 2 cores), so a change of the chance planner can be measured
on the headline conditions before the full run. Prints, per condition, acceptance, success
given accepted, the unsafe share (accepted, then failed), unconditional success, the failure
causes and the median plan CPU time; `--out` writes the rows as CSV, `--sampler` plans with other
outline sampler settings (for the top view's outlines).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/chance_full_set.py [--processes 2] [--out F]
        [--only ID ...] [--sampler scale=0.94 outward=-0.71 bend=1.22 dof=2.79]
"""

from __future__ import annotations

import argparse
import json
import time
from functools import partial
from multiprocessing import Pool
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from cagepipe import robustness
from cagepipe.caging.certify import Refinement
from cagepipe.cli.robustness import robustness_options
from cagepipe.errors import CagepipeError
from cagepipe.grasp.plan import plan_grasp
from cagepipe.physics.pick import PhysicsSettings
from cagepipe.robustness import chance_method
from cagepipe.robustness.conditions import Condition
from cagepipe.robustness.scoring import score_physics
from cagepipe.robustness.trials import capture_draw, see
from cagepipe.sensing.outline_samples import SamplerSettings

ROOT = Path(__file__).resolve().parents[1]
MPEG7 = ROOT.parent / "shared" / "data" / "mpeg7"


def full_set_options() -> robustness.RobustnessOptions:
    """The options `snakemake robustness_full` runs with (workflow/config.yaml)."""
    config = yaml.safe_load((ROOT / "workflow" / "config.yaml").read_text())
    section = {**config["robustness"], **config["robustness_full"]}
    text = json.dumps({"robustness": section, "hand": config["hand"], "grid": config["grid"]})
    return robustness_options(argparse.Namespace(options=text))


def trials(obj, options: robustness.RobustnessOptions,
           sampler: SamplerSettings | None = None) -> list[dict]:  # fmt: skip
    """caging_chance's trials of `obj` at shape 1× and combined 1× (capture 0), the outline
    sampler at `sampler` (None: the experiment's, `outline_samples.sampler_for`)."""
    hand = options.hand
    pose, unit, seed = capture_draw(obj, options, 0)
    truth = obj.polygon.transformed(*pose)
    level = options.combined_level
    seen = see(obj, pose, truth, Condition("shape", level, level), seed, options)
    settings = PhysicsSettings(object_height_mm=obj.height_mm)
    rows = []
    if seen.polygon is None:
        optimal = None
    else:
        kw = {"grid": options.grid, "width_step_mm": options.width_step_mm, "n_b": options.n_b}
        try:
            optimal = plan_grasp(seen.polygon, hand, **kw, certify=Refinement())
        except CagepipeError as exc:
            optimal = f"planning: {exc}"
    for condition, chance in (("shape", options.chance), ("combined", options.chance_controlled)):
        row = {"object": obj.id, "condition": condition, "accepted": False, "success": False}
        if optimal is not None:
            c0 = time.process_time()
            plan = chance_method.plan_method(seen.polygon, seen.bound_mm, seen.height_mm, hand,
                                             optimal, chance, seen.figures.get("outline_method"),
                                             sampler)  # fmt: skip
            cpu_s = time.process_time() - c0
            error = Condition(condition, level, level).error(unit, options)
            x, y, theta, width = plan.pregrasp
            outcome = score_physics(
                truth, settings.hand_model(hand), np.array([x, y, theta]) + error, width,
                hand.width_min_mm, settings,
            )  # fmt: skip
            row |= {"accepted": plan.accepted, "success": outcome.lifted and outcome.held,
                    "failure": outcome.failure, "estimate": plan.success,
                    "low": plan.interval[0], "mujoco_held": plan.physics_held,
                    "mujoco_picks": plan.physics_picks, "kind": plan.kind,
                    "plan_cpu_s": cpu_s}  # fmt: skip
        rows.append(row)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--mpeg7-dir", type=Path, default=MPEG7)
    ap.add_argument("--out", type=Path, default=None, help="the rows as CSV")
    ap.add_argument("--only", nargs="+", default=None, metavar="ID", help="these objects only")
    ap.add_argument(
        "--sampler",
        nargs="+",
        default=None,
        metavar="FIELD=VALUE",
        help="outline sampler settings instead of the experiment's (SamplerSettings)",
    )
    args = ap.parse_args()
    fields = (kv.split("=", 1) for kv in args.sampler or [])
    sampler = SamplerSettings(**{k: float(v) for k, v in fields}) if args.sampler else None
    o = full_set_options()
    objects = robustness.object_set(
        demo=o.demo_objects, random_per_group=o.random_per_group, random_seed=o.random_seed,
        n_mpeg7=o.mpeg7_shapes, mpeg7_dir=args.mpeg7_dir, mpeg7_seed=o.mpeg7_seed,
    )  # fmt: skip
    if args.only:
        objects = [obj for obj in objects if obj.id in args.only]
    with Pool(args.processes) as pool:
        run = partial(trials, options=o, sampler=sampler)
        rows = [r for rs in pool.imap_unordered(run, objects) for r in rs]
    table = pd.DataFrame(rows).sort_values(["condition", "object"])
    if args.out:
        table.to_csv(args.out, index=False)
    for condition, g in table.groupby("condition", sort=False):
        failed = g[g.accepted & ~g.success]
        causes = ", ".join(f"{k} {v}" for k, v in failed.failure.value_counts().items())
        given = g[g.accepted].success.mean()
        print(
            f"{condition} {o.combined_level:g}x, {len(g)} objects: accepted {g.accepted.mean():.1%}"
            f", given accepted {given:.1%}, unsafe {len(failed) / len(g):.1%}, success "
            f"{(g.accepted & g.success).mean():.1%}; failures: {causes or 'none'}; "
            f"plan CPU median {g.plan_cpu_s.median():.2f} s"
        )


if __name__ == "__main__":
    main()
