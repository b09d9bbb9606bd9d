"""Fit the outline sampler's mean and spread to the top view's boundary errors, on held-out objects.

The top view (Gaussian-smoothed point density, edge level, simplified) rounds convex corners
off and fills concavities in. This measures it: every 2 mm along each perceived outline, the
signed distance e to the true outline (positive where the truth lies outside), in units of the
capture's error bound, against the outline's turning τ over ±4 mm of arc
(`sensing.outline_samples.turning_rad`). It fits e / bound = a + b · clip(τ, ±1.5) with a
soft-L1 loss (`scipy.optimize.least_squares`), takes the residuals' spread s (1.4826 × their
median absolute deviation) and prints the `SamplerSettings` that reproduce it: scale =
1.96 · s, outward = a / s, bend = b / s. The objects are the held-out ones of
`chance_sampler_fit.py` (seed 1008, none of `robustness_full`'s), one capture each at SR4000 1×,
perceived as `robustness_full` perceives (the top view). `--levels` fits each noise level
apart as well (the sampler's settings are the 1× fit).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/outline_error_model.py [--processes 2]
        [--random 8] [--mpeg7 16] [--levels 1]
"""

from __future__ import annotations

import argparse
from functools import partial
from multiprocessing import Pool

import numpy as np
import pandas as pd
import shapely
from chance_full_set import full_set_options
from chance_sampler_fit import held_out_objects
from scipy.optimize import least_squares

from cagepipe.robustness.conditions import Condition
from cagepipe.robustness.trials import capture_draw, see
from cagepipe.sensing.outline_samples import Z_95_HALF_NORMAL, _resample, turning_rad

SPACING_MM = 2.0
ARC_MM = 4.0
CLIP_RAD = 1.5


def errors(obj, options, level: float) -> pd.DataFrame | None:
    """Per point of the object's perceived outline at SR4000 noise `level`: e / bound, the
    bound (mm) and the turning τ (rad)."""
    pose, _, seed = capture_draw(obj, options, 0)
    truth = obj.polygon.transformed(*pose)
    seen = see(obj, pose, truth, Condition("shape", level, level), seed, options)
    if seen.polygon is None or not np.isfinite(seen.bound_mm):
        return None
    ring = np.asarray(seen.polygon.vertices_mm, dtype=np.float64)
    ring = ring if shapely.Polygon(ring).exterior.is_ccw else ring[::-1]
    points, _ = _resample(ring, SPACING_MM)
    at = shapely.points(points)
    distance = shapely.distance(truth.geometry.boundary, at)
    e = np.where(shapely.contains(truth.geometry, at), distance, -distance)
    turn = turning_rad(points, round(ARC_MM / SPACING_MM))
    return pd.DataFrame(
        {"object": obj.id, "u": e / seen.bound_mm, "bound": seen.bound_mm, "turn": turn}
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--random", type=int, default=8, help="random shapes per group")
    ap.add_argument("--mpeg7", type=int, default=16, help="MPEG-7 silhouettes")
    ap.add_argument("--levels", type=float, nargs="+", default=[1.0], help="SR4000 noise")
    args = ap.parse_args()
    o = full_set_options()
    objects = held_out_objects(o, args.random, args.mpeg7)
    for level in args.levels:
        with Pool(args.processes) as pool:
            parts = pool.map(partial(errors, options=o, level=level), objects)
        fit(pd.concat([p for p in parts if p is not None]), level)


def fit(table: pd.DataFrame, level: float) -> None:
    """Print the fit of the module docstring on one level's points."""
    tau = np.clip(table.turn.to_numpy(), -CLIP_RAD, CLIP_RAD)
    u = table.u.to_numpy()
    fit = least_squares(lambda ab: ab[0] + ab[1] * tau - u, [0.0, 0.0], loss="soft_l1",
                        f_scale=0.3)  # fmt: skip
    a, b = fit.x
    residual = u - a - b * tau
    s = 1.4826 * float(np.median(np.abs(residual - np.median(residual))))
    bound = float(table.groupby("object").bound.first().median())
    print(f"noise {level:g}x: {table.object.nunique()} objects, {len(table)} points, median "
          f"bound {bound:.2f} mm; e / bound = {a:+.3f} {b:+.3f} τ, spread {s:.3f} "
          f"({s * bound:.2f} mm)")  # fmt: skip
    bins = pd.cut(tau, [-1.51, -0.75, -0.25, 0.25, 0.75, 1.51])
    summary = table.assign(bin=bins).groupby("bin", observed=True).u
    print(summary.describe(percentiles=[0.05, 0.5, 0.95])[["count", "5%", "50%", "95%"]].round(3))
    print(f"SamplerSettings(scale={Z_95_HALF_NORMAL * s:.2f}, outward={a / s:.2f}, "
          f"bend={b / s:.2f}, bend_arc_mm={ARC_MM:g})")  # fmt: skip


if __name__ == "__main__":
    main()
