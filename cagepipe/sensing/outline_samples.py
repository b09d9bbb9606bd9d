"""Samples of the true outline a capture allows: a boundary perturbation model.

Method (a boundary perturbation model fitted to perception's error): the perceived outline is
resampled every `spacing_mm` of arc length, and each sample point is displaced along the
outline's outward normal by a draw of a periodic random process in arc length s,

    δ(s) = μ_out(s) + σ_n(s) w z(s),   z ~ GP(0, exp(−c(Δs)² / (2 ℓ²))),   w² = ν / χ²_ν,

(c: the chord of arc Δs on a circle as long as the outline, ≈ Δs). w = 1 by default (a Gaussian
process); with `dof` = ν finite it is drawn once per sample, a Student t process whose marginal
at every s is Student t. Perception's error is heavy-tailed across objects rather than along one
outline (spiky shapes whose thin parts the top view missed are off along much of their length),
which a per-sample scale expresses; the chance planner does not use it (TOP_VIEW_SAMPLER). The
whole outline is then moved by a rigid pose error (dx, dy, dθ) about its centroid: N(0, σ_pose²)
(perception's pose doubt) plus, for the arm's control error, the inverse of a hand error drawn
uniformly in ±(c_xy, c_xy, c_θ) (the hand's error relative to the object, taken about the
outline's centroid rather than the hand's centre: the hand descends over the object, so the two
differ by c_θ × their offset, under 0.4 mm for 2° and 10 mm).

σ_n comes from a per-vertex covariance Σ_i (mm², (N, 2, 2)) when perception publishes one (σ_n²
= n_iᵀ Σ_i n_i at the nearest vertex), otherwise from the error bound: the bound stands for the
95th percentile of the boundary error, so σ_n = `scale` · bound / 1.96 (a half-normal's 95th
percentile is 1.96 σ); it is never below `floor_mm` (a perfect capture keeps a cell of doubt).
Perception misses thin parts (a spike thinner than a top-view cell or two leaves no trace) and
rounds convex corners, so the truth lies more often outside the perceived outline than inside:
μ_out = (`outward` + `bend` · τ(s)) · σ_n shifts the draws, τ being the outline's turning about
s (rad; convex > 0; a top view rounds corners off and fills concavities in, so its truth lies
outside at corners and inside in hollows). `scale`, `outward` and ℓ of the default were fitted
on the robustness objects (benchmarks/outline_sample_coverage.py measures the coverage they
give); the top view's own (TOP_VIEW_SAMPLER) were fitted to its errors on held-out objects
(benchmarks/outline_error_model.py); benchmarks/chance_sampler_fit.py scores settings by the
chance planner's outcomes on held-out objects.

Samples are shapely polygons in the capture's (table) frame; a draw whose boundary crosses
itself is repaired (a zero buffer, its largest part kept).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import shapely
from scipy.linalg import cholesky

from cagepipe.errors import PolygonError
from cagepipe.geometry.polygon import Polygon

Z_95_HALF_NORMAL = 1.959963984540054
"""95th percentile of |e| for e ~ N(0, 1)."""


@dataclass(frozen=True)
class SamplerSettings:
    """Parameters of the boundary perturbation model (mm).

    Attributes
    ----------
    scale : float
        Multiple of bound / 1.96 used as the normal displacement's standard deviation.
    outward : float
        Mean outward displacement in units of σ_n (thin parts and corners the sensor misses).
    length_mm : float
        Correlation length ℓ of the displacement along the outline.
    spacing_mm : float
        Arc-length spacing of the sample points.
    floor_mm : float
        Smallest σ_n (a perfect capture still has one top-view cell of doubt).
    dof : float
        Degrees of freedom of the Student t process (one scale per sample, t marginals;
        inf: Gaussian): perception's error is heavy-tailed across objects.
    bend : float
        Mean outward displacement per radian of the outline's turning over ±`bend_arc_mm` of
        arc (positive at convex corners, negative in concavities; clipped at ±1.5 rad), in
        units of σ_n: perception rounds corners off and fills concavities in.
    bend_arc_mm : float
        Half the arc over which the turning is measured.
    """

    scale: float = 1.3
    outward: float = 0.5
    length_mm: float = 8.0
    spacing_mm: float = 2.0
    floor_mm: float = 0.3
    bend: float = 0.0
    bend_arc_mm: float = 4.0
    dof: float = np.inf

    def __post_init__(self) -> None:
        values = (self.scale, self.length_mm, self.spacing_mm, self.floor_mm, self.bend_arc_mm)
        if (
            not all(np.isfinite(v) and v > 0 for v in values)
            or not all(np.isfinite([self.outward, self.bend]))
            or not self.dof > 0
        ):
            raise PolygonError(
                f"outline sampler settings must be finite and > 0 (outward, bend finite, "
                f"dof > 0), got {self}"
            )


TOP_VIEW_OUTLINE = "fallback"
"""quality.outline_method of a top-view outline (perception's fallback from the outline fit)."""
TOP_VIEW_SAMPLER = SamplerSettings(scale=0.57, outward=-0.75, bend=1.06)
"""The sampler the chance planner uses for the top view, fitted to its boundary errors at SR4000
1× (benchmarks/outline_error_model.py as of commit 819138e, from the perceived side: on 40 held-out
objects, e / bound = −0.218 + 0.308 τ with spread 0.290): the top view's outline lies a little
outside the truth on straight edges (its edge level), rounds convex corners off and fills
concavities in. It under-covers the truth's tails (spiky shapes whose thin parts the top view
missed); the heavy-tailed fit that covers them (outline_error_model.py today, `dof`) makes the
planner refuse simple shapes it picks (docs/plan.md, Chance plans)."""


def sampler_for(outline_method: str | None) -> SamplerSettings:
    """The sampler of an outline perceived by `outline_method` (the polygon's
    quality.outline_method): TOP_VIEW_SAMPLER for the top view (TOP_VIEW_OUTLINE), else the
    bound's default (the outline fit, or a true outline)."""
    return TOP_VIEW_SAMPLER if outline_method == TOP_VIEW_OUTLINE else SamplerSettings()


@dataclass(frozen=True, eq=False)
class OutlineSamples:
    """K plausible true outlines of one capture.

    Attributes
    ----------
    outlines : (K,) object ndarray of shapely.Polygon
        Table frame (mm).
    poses_mm_rad : (K, 3) float64 ndarray
        The rigid pose error (dx_mm, dy_mm, dθ_rad) each sample was moved by, about the
        perceived outline's centroid.
    sigma_mm : (M,) float64 ndarray
        Normal displacement standard deviation at the M sample points.
    rests_on : str
        What the spread was taken from ("per-vertex covariance" or "error bound b mm").
    """

    outlines: np.ndarray
    poses_mm_rad: np.ndarray
    sigma_mm: np.ndarray
    rests_on: str

    def __len__(self) -> int:
        return len(self.outlines)


def _resample(ring: np.ndarray, spacing_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """(points (M, 2), index of the polygon vertex each point follows) every spacing_mm."""
    closed = np.vstack([ring, ring[:1]])
    seg = np.diff(closed, axis=0)
    length = np.hypot(*seg.T)
    s_vertex = np.r_[0.0, np.cumsum(length)]
    m = max(int(np.ceil(s_vertex[-1] / spacing_mm)), 16)
    s = np.arange(m) * (s_vertex[-1] / m)
    k = np.clip(np.searchsorted(s_vertex, s, side="right") - 1, 0, len(ring) - 1)
    t = (s - s_vertex[k]) / np.maximum(length[k], 1e-12)
    return closed[k] + t[:, None] * seg[k], k


def _tangents(points: np.ndarray) -> np.ndarray:
    """(M, 2) central-difference tangents of a closed point ring."""
    return np.roll(points, -1, axis=0) - np.roll(points, 1, axis=0)


def turning_rad(points: np.ndarray, half_window: int) -> np.ndarray:
    """(M,) turning of a counter-clockwise closed point ring at each point (rad): the change
    of the tangent's direction from `half_window` points before to as many after (positive
    where the outline is convex)."""
    tangent = _tangents(points)
    angle = np.arctan2(tangent[:, 1], tangent[:, 0])
    turn = np.roll(angle, -half_window) - np.roll(angle, half_window)
    return (turn + np.pi) % (2 * np.pi) - np.pi


def _outward_normals(points: np.ndarray) -> np.ndarray:
    """Unit outward normals of a counter-clockwise closed point ring (central differences)."""
    tangent = _tangents(points)
    normal = np.c_[tangent[:, 1], -tangent[:, 0]]
    return normal / np.maximum(np.hypot(*normal.T), 1e-12)[:, None]


@lru_cache(maxsize=64)
def _factor(m: int, spacing_mm: float, length_mm: float) -> np.ndarray:
    """Lower Cholesky factor (m, m) of the periodic GP's correlation at m points: the squared
    exponential of the chord between them on a circle of the outline's length (positive
    definite; ≈ the arc length Δs for Δs well below the perimeter)."""
    j = np.arange(m)
    chord = m * spacing_mm / np.pi * np.sin(np.pi * j / m)
    row = np.exp(-(chord**2) / (2 * length_mm**2))
    cov = row[np.abs(j[:, None] - j[None, :])]
    return cholesky(cov + 1e-4 * np.eye(m), lower=True)


def _correlated(m: int, spacing_mm: float, length_mm: float, n: int, rng) -> np.ndarray:
    """(n, m) draws of the periodic unit-variance GP of the module docstring."""
    return rng.standard_normal((n, m)) @ _factor(m, round(spacing_mm, 2), length_mm).T


def _largest(geometry) -> shapely.Polygon:
    parts = [g for g in getattr(geometry, "geoms", [geometry]) if isinstance(g, shapely.Polygon)]
    if not parts:
        raise PolygonError("an outline sample has no area")
    return max(parts, key=lambda g: g.area)


def sample_outlines(
    polygon: Polygon,
    n_samples: int,
    *,
    bound_mm: float | None = None,
    covariance_mm2: np.ndarray | None = None,
    pose_sigma_mm: float = 0.0,
    control_mm_rad: tuple[float, float, float] = (0.0, 0.0, 0.0),
    settings: SamplerSettings | None = None,
    seed: int | np.random.Generator = 0,
) -> OutlineSamples:
    """`n_samples` outlines of the module docstring around the perceived `polygon` (table frame).

    Parameters
    ----------
    polygon : Polygon
        The perceived outline.
    n_samples : int
        K >= 1.
    bound_mm : float, optional
        Perception's error bound (`sensing.error_bound`); used when `covariance_mm2` is None.
    covariance_mm2 : (N, 2, 2) float64 ndarray, optional
        Per-vertex covariance of the perceived vertices (N = the polygon's vertex count).
    pose_sigma_mm : float
        Standard deviation of the rigid translation per axis (mm); the rotation's is this over
        the outline's radius of gyration (rad).
    control_mm_rad : (c_xy_mm, c_xy_mm, c_θ_rad)
        Bounds of the hand's uniform control error (module docstring).
    settings : SamplerSettings
    seed : int or numpy Generator
    """
    cfg = settings or SamplerSettings()
    if int(n_samples) < 1:
        raise PolygonError(f"outline samples: K must be >= 1, got {n_samples}")
    ring = np.asarray(polygon.vertices_mm, dtype=np.float64)
    clockwise = not shapely.Polygon(ring).exterior.is_ccw
    ring = ring[::-1] if clockwise else ring
    points, vertex = _resample(ring, cfg.spacing_mm)
    normals = _outward_normals(points)
    if covariance_mm2 is not None:
        cov = np.asarray(covariance_mm2, dtype=np.float64)
        if cov.shape != (len(polygon.vertices_mm), 2, 2):
            raise PolygonError(
                f"per-vertex covariance must have shape ({len(polygon.vertices_mm)}, 2, 2), "
                f"got {cov.shape}"
            )
        cov = cov[::-1] if clockwise else cov
        var = np.einsum("mi,mij,mj->m", normals, cov[vertex], normals)
        sigma = np.sqrt(np.maximum(var, 0.0))
        rests_on = "per-vertex covariance"
    else:
        if bound_mm is None or not np.isfinite(bound_mm) or bound_mm < 0:
            raise PolygonError(
                f"outline samples need an error bound >= 0 mm or a per-vertex covariance, "
                f"got bound {bound_mm}"
            )
        sigma = np.full(len(points), cfg.scale * float(bound_mm) / Z_95_HALF_NORMAL)
        rests_on = f"error bound {float(bound_mm):.2f} mm"
    sigma = np.maximum(sigma, cfg.floor_mm)
    rng = np.random.default_rng(seed)
    spacing = polygon_perimeter(points) / len(points)
    z = _correlated(len(points), spacing, cfg.length_mm, int(n_samples), rng)
    if np.isfinite(cfg.dof):  # one scale per sample: a Student t process
        z *= np.sqrt(cfg.dof / rng.chisquare(cfg.dof, size=(len(z), 1)))
    bend = np.clip(turning_rad(points, max(1, round(cfg.bend_arc_mm / spacing))), -1.5, 1.5)
    shift = sigma * (cfg.outward + cfg.bend * bend[None, :] + z)
    centre = points.mean(axis=0)
    gyration = float(np.sqrt(np.mean(np.sum((points - centre) ** 2, axis=1))))
    pose = rng.standard_normal((int(n_samples), 3)) * [
        pose_sigma_mm,
        pose_sigma_mm,
        pose_sigma_mm / max(gyration, 1e-9),
    ]
    control = np.asarray(control_mm_rad, dtype=np.float64)
    if control.shape != (3,) or not (np.all(np.isfinite(control)) and np.all(control >= 0)):
        raise PolygonError(f"control error bounds must be 3 finite values >= 0, got {control}")
    if control.any():  # (no draw otherwise: the samples stay those of the same seed without it)
        pose -= rng.uniform(-1.0, 1.0, (int(n_samples), 3)) * control
    outlines = np.empty(int(n_samples), dtype=object)
    for k in range(int(n_samples)):
        moved = points + shift[k, :, None] * normals - centre
        c, s = np.cos(pose[k, 2]), np.sin(pose[k, 2])
        moved = moved @ np.array([[c, s], [-s, c]]) + centre + pose[k, :2]
        outline = shapely.Polygon(moved)
        outlines[k] = outline if outline.is_valid else _largest(outline.buffer(0))
    return OutlineSamples(outlines, pose, sigma, rests_on)


def polygon_perimeter(points: np.ndarray) -> float:
    """Length (mm) of the closed point ring."""
    return float(np.sum(np.hypot(*(np.roll(points, -1, axis=0) - points).T)))


def envelope_coverage(
    samples: OutlineSamples, truth: Polygon, levels=(0.5, 0.9, 0.95), *, spacing_mm: float = 1.0
) -> dict[float, float]:
    """Fraction of the true boundary inside the samples' central envelope at each level.

    A true boundary point p is inside the level-α envelope when 0 lies between the (1 − α)/2
    and (1 + α)/2 quantiles of its signed distances to the K samples' boundaries (positive
    outside a sample): as many samples pass outside p as inside it, within the level.
    """
    points, _ = _resample(np.asarray(truth.vertices_mm, dtype=np.float64), spacing_mm)
    pts = shapely.points(points)
    signed = np.empty((len(samples), len(points)))
    for k, outline in enumerate(samples.outlines):
        d = shapely.distance(outline.exterior, pts)
        signed[k] = np.where(shapely.contains(outline, pts), -d, d)
    out = {}
    for level in levels:
        lo, hi = np.quantile(signed, [(1 - level) / 2, (1 + level) / 2], axis=0)
        out[level] = float(np.mean((lo <= 0) & (hi >= 0)))
    return out
