"""Cost of one robustness capture and of the `robustness` targets, in CPU seconds.

A capture is one object pose through every condition: the 20-frame simulations and their
perception at each noise level, every method's (certified) plan on the true and the perceived
polygons, the geometric scores (the certifier on the true polygon) and the physics picks.
Runs the experiment's settings (config defaults) on a spread of the default target's objects,
one capture each, and prints this process's CPU time per capture (the figure that does not
depend on what else runs on a shared machine), the slowest plan of each method, the geometric
score's time per configuration, and the projected CPU time of the default target (objects ×
captures) and of `robustness_full` (155 objects × 1 capture).
For the measured time of a target itself, run it and read results/benchmarks/robustness_trials.

    .venv/bin/python benchmarks/robustness_speed.py [--objects 5] [--captures 1]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from cagepipe import robustness

MPEG7 = Path(__file__).resolve().parents[2] / "shared" / "data" / "mpeg7"
FULL_OBJECTS = 155


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=5, help="objects timed (default 5)")
    parser.add_argument("--captures", type=int, default=1, help="captures per object timed")
    args = parser.parse_args()
    defaults = robustness.RobustnessOptions()
    objects = robustness.object_set(
        mpeg7_dir=MPEG7 if MPEG7.is_dir() else None,
        n_mpeg7=defaults.mpeg7_shapes if MPEG7.is_dir() else 0,
    )
    picked = [objects[int(i)] for i in np.linspace(0, len(objects) - 1, args.objects)]
    options = robustness.RobustnessOptions(captures=args.captures)
    robustness.run_object(picked[0], robustness.RobustnessOptions(captures=1), options.grid)
    per_capture = []  # the first call above compiled the numba kernels
    for obj in picked:
        t0 = time.process_time()
        trials, _ = robustness.run_object(obj, options, options.grid)
        cpu = (time.process_time() - t0) / options.captures
        per_capture.append(cpu)
        slowest = trials.groupby("method")["plan_ms"].max()
        score = trials["score_ms"].dropna() / 1e3  # the certifier's geometric score
        print(
            f"{obj.id:16s} {cpu:6.1f} s CPU per capture; slowest plan: "
            + ", ".join(f"{m} {slowest[m] / 1e3:.1f}" for m in robustness.METHODS)
            + f" s; geometric score of {len(score)} configurations: {score.sum():.1f} s "
            f"(median {score.median():.3f} s, max {score.max():.2f} s)"
        )
    cost = float(np.mean(per_capture))
    default = len(objects) * defaults.captures * cost
    full = FULL_OBJECTS * cost
    print(
        f"mean {cost:.1f} s CPU per capture -> robustness ({len(objects)} objects × "
        f"{defaults.captures} captures): {default / 60:.1f} CPU-min ({default / 120:.1f} min on "
        f"2 free cores); robustness_full ({FULL_OBJECTS} × 1): {full / 60:.0f} CPU-min"
    )


if __name__ == "__main__":
    main()
