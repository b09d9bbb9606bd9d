"""Fit the outline sampler's mean, spread and tails to the top view's errors, on held-out objects.

The top view (Gaussian-smoothed point density, edge level, simplified) rounds convex corners
off, fills concavities in and misses thin parts. This measures it where the sampler is judged
(`outline_samples.envelope_coverage`): every 2 mm along each true outline, the signed distance e
to the perceived outline (mm, positive where the truth lies outside), the capture's error bound
b and the perceived outline's turning τ over ±4 mm of arc at the nearest perceived point
(`sensing.outline_samples.turning_rad`), at each SR4000 noise level of `--levels`. (Measured
from the perceived side, a missed spike would not show.) It fits the
sampler's model of the error by maximum likelihood over all levels at once
(`scipy.optimize.minimize`):

    e = σ (a + c · clip(τ, ±1.5) + ε),  σ = max(f, k · b),  ε ~ Student t with ν dof,

and prints the `SamplerSettings` that reproduce it: scale = 1.96 k, outward = a, bend = c, dof =
ν; the floor f is the sampler's default (`SamplerSettings.floor_mm`), below k · b at every bound
measured (≥ 1.5 mm). The t's tails are the missed spikes and filled hollows. The chance planner
does not use this fit (`TOP_VIEW_SAMPLER` is the earlier 1× fit from the perceived side): its
tails make it refuse simple shapes that it picks. Points along one outline are correlated, so
the likelihood is a pseudo-likelihood; its estimates are consistent, their standard errors are
not printed. The objects are the held-out ones of `chance_sampler_fit.py` (seed 1008, none of
`robustness_full`'s), one capture each, perceived as `robustness_full` perceives (the top view).
`--out` keeps the points (parquet), `--table` refits from them.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/outline_error_model.py [--processes 2]
        [--random 8] [--mpeg7 16] [--levels 0 1 2] [--out F | --table F]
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
from scipy.optimize import minimize
from scipy.stats import t as student_t

from cagepipe.robustness.conditions import Condition
from cagepipe.robustness.trials import capture_draw, see
from cagepipe.sensing.outline_samples import (
    Z_95_HALF_NORMAL,
    SamplerSettings,
    _resample,
    turning_rad,
)

SPACING_MM = 2.0
ARC_MM = 4.0
CLIP_RAD = 1.5
FLOOR_MM = SamplerSettings.floor_mm


def errors(obj, options, level: float) -> pd.DataFrame | None:
    """Per point of the object's true outline at SR4000 noise `level`: its signed distance e
    to the perceived outline (mm, positive outside it), the bound (mm) and the perceived
    outline's turning τ at the nearest perceived point (rad)."""
    pose, _, seed = capture_draw(obj, options, 0)
    truth = obj.polygon.transformed(*pose)
    seen = see(obj, pose, truth, Condition("shape", level, level), seed, options)
    if seen.polygon is None or not np.isfinite(seen.bound_mm):
        return None
    ring = np.asarray(seen.polygon.vertices_mm, dtype=np.float64)
    ring = ring if shapely.Polygon(ring).exterior.is_ccw else ring[::-1]
    points, _ = _resample(ring, SPACING_MM)
    turn = turning_rad(points, round(ARC_MM / SPACING_MM))
    true_points, _ = _resample(np.asarray(truth.vertices_mm, dtype=np.float64), SPACING_MM)
    at = shapely.points(true_points)
    distance = shapely.distance(seen.polygon.geometry.boundary, at)
    e = np.where(shapely.contains(seen.polygon.geometry, at), -distance, distance)
    nearest = np.argmin(np.sum((true_points[:, None] - points[None]) ** 2, axis=2), axis=1)
    return pd.DataFrame({"object": obj.id, "e": e, "bound": seen.bound_mm, "turn": turn[nearest]})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--random", type=int, default=8, help="random shapes per group")
    ap.add_argument("--mpeg7", type=int, default=16, help="MPEG-7 silhouettes")
    ap.add_argument("--levels", type=float, nargs="+", default=[0.0, 1.0, 2.0],
                    help="SR4000 noise")  # fmt: skip
    ap.add_argument("--out", default=None, help="keep the points as parquet")
    ap.add_argument("--table", default=None, help="refit from points kept by --out")
    args = ap.parse_args()
    if args.table:
        table = pd.read_parquet(args.table)
    else:
        o = full_set_options()
        objects = held_out_objects(o, args.random, args.mpeg7)
        parts = []
        for level in args.levels:
            with Pool(args.processes) as pool:
                found = pool.map(partial(errors, options=o, level=level), objects)
            parts += [p.assign(level=level) for p in found if p is not None]
        table = pd.concat(parts, ignore_index=True)
        if args.out:
            table.to_parquet(args.out)
    fit(table)


def fit(table: pd.DataFrame) -> None:
    """Print the maximum-likelihood fit of the module docstring and its quantiles per level."""
    e = table.e.to_numpy()
    b = table.bound.to_numpy()
    tau = np.clip(table.turn.to_numpy(), -CLIP_RAD, CLIP_RAD)

    def spread(p):
        return np.maximum(FLOOR_MM, np.exp(p[0]) * b)

    def nll(p):
        sigma = spread(p)
        return -np.sum(student_t.logpdf(e / sigma - p[1] - p[2] * tau, np.exp(p[3]))
                       - np.log(sigma))  # fmt: skip

    best = minimize(nll, [np.log(0.3), 0.0, 0.0, np.log(4.0)], method="Nelder-Mead",
                    options={"maxiter": 4000, "xatol": 1e-4, "fatol": 1e-3})  # fmt: skip
    k, a, c, nu = np.exp(best.x[0]), best.x[1], best.x[2], np.exp(best.x[3])
    u = e / spread(best.x) - a - c * tau
    print(f"{table.object.nunique()} objects, {len(table)} points; "
          f"σ = max({FLOOR_MM:g}, {k:.3f} b) mm, mean {a:+.3f} {c:+.3f} τ (σ), "
          f"t dof {nu:.2f}")  # fmt: skip
    for level, rows in table.assign(u=u).groupby("level"):
        q = np.quantile(rows.u, [0.025, 0.05, 0.25, 0.75, 0.95, 0.975])
        t = student_t.ppf([0.025, 0.05, 0.25, 0.75, 0.95, 0.975], nu)
        print(f"noise {level:g}x: median bound {rows.groupby('object').bound.first().median():.2f}"
              f" mm; standardised error quantiles 2.5/5/25/75/95/97.5 % "
              f"{np.round(q, 2).tolist()} (t: {np.round(t, 2).tolist()})")  # fmt: skip
    print(f"SamplerSettings(scale={Z_95_HALF_NORMAL * k:.2f}, outward={a:.2f}, bend={c:.2f}, "
          f"dof={nu:.2f}, bend_arc_mm={ARC_MM:g})")  # fmt: skip


if __name__ == "__main__":
    main()
