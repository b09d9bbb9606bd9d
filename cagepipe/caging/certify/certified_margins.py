"""Certified margins of a proven cage: how far the object may translate or rotate from a
configuration while every configuration passed lies in a certainly-free box of the proven
component, and the configuration of a region with the largest margin."""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from cagepipe.caging.certify.answers import CertifyError, Region
from cagepipe.caging.certify.field import clearances


@dataclass(frozen=True)
class Margins:
    """How far the object may move from a configuration before a finger may touch it or the
    cage may break, on the certified fine map: every configuration passed lies in a
    certainly-free box of the proven component.

    Attributes
    ----------
    translation_mm : float
        Any object translation up to this length (mm).
    rotation_deg : float
        Any object rotation about the hand centre up to this angle (deg).
    """

    translation_mm: float
    rotation_deg: float


def margins(region: Region, q: np.ndarray) -> Margins:
    """Certified margins at configuration q = (x_mm, y_mm, θ_rad) of `region`.

    Translating the object by v moves the formation by -v in the object's frame (θ fixed);
    rotating it about the hand centre by φ changes θ by -φ (position fixed). The margins are
    the distances from q to the complement of the certainly-free boxes along those motions.
    """
    lo, hi = region.partition.extents(region.boxes[region.free])
    return _margins(lo, hi, np.asarray(q, dtype=np.float64))


def _margins(lo: np.ndarray, hi: np.ndarray, q: np.ndarray) -> Margins:
    """Margins at q given the certainly-free boxes' corners (N, 3) (left unchanged)."""
    # θ intervals moved by whole turns to the one nearest q
    shift = 2 * np.pi * np.round((q[2] - 0.5 * (lo[:, 2] + hi[:, 2])) / (2 * np.pi))
    lo = np.column_stack([lo[:, :2], lo[:, 2] + shift])
    hi = np.column_stack([hi[:, :2], hi[:, 2] + shift])
    return Margins(_translation_margin(lo, hi, q), float(np.degrees(_rotation_margin(lo, hi, q))))


def _translation_margin(lo: np.ndarray, hi: np.ndarray, q: np.ndarray) -> float:
    """Distance from (x, y) to the complement of the free rectangles of slice θ = q[2]."""
    in_slice = (lo[:, 2] <= q[2]) & (q[2] <= hi[:, 2])
    rlo, rhi = lo[in_slice, :2], hi[in_slice, :2]
    if not len(rlo):
        return 0.0
    cell = float(np.min(rhi[:, 0] - rlo[:, 0]))
    x0, y0 = rlo.min(axis=0) - cell
    x1, y1 = rhi.max(axis=0) + cell
    n = np.ceil(np.array([x1 - x0, y1 - y0]) / cell).astype(int)
    a = np.round((rlo - [x0, y0]) / cell).astype(np.int64)
    b = np.round((rhi - [x0, y0]) / cell).astype(np.int64)
    u, v = np.nonzero(~_paint(n[0], n[1], a, b))
    cx0, cy0 = x0 + u * cell, y0 + v * cell
    dx = np.maximum(np.maximum(cx0 - q[0], q[0] - (cx0 + cell)), 0.0)
    dy = np.maximum(np.maximum(cy0 - q[1], q[1] - (cy0 + cell)), 0.0)
    return float(np.min(np.hypot(dx, dy)))


@numba.njit(cache=True)
def _paint(nx, ny, lo, hi):
    """(nx, ny) bool mask of the cells [lo, hi) (index rectangles, (R, 2) each) painted."""
    painted = np.zeros((nx, ny), dtype=np.bool_)
    for r in range(lo.shape[0]):
        painted[lo[r, 0] : hi[r, 0], lo[r, 1] : hi[r, 1]] = True
    return painted


def _rotation_margin(lo: np.ndarray, hi: np.ndarray, q: np.ndarray) -> float:
    """Angle (rad) from θ = q[2] to the ends of the free θ intervals over (x, y) = q[:2]."""
    column = np.all((lo[:, :2] <= q[:2]) & (q[:2] <= hi[:, :2]), axis=1)
    intervals = sorted(zip(lo[column, 2], hi[column, 2], strict=True))
    if not intervals:
        return 0.0
    # join overlapping intervals, then also with their copies a turn away
    merged: list[list[float]] = []
    for a, b in intervals + [(a + 2 * np.pi, b + 2 * np.pi) for a, b in intervals]:
        if merged and a <= merged[-1][1] + 1e-12:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    for a, b in merged:
        for turn in (0.0, 2 * np.pi):
            if a <= q[2] + turn <= b:
                if b - a >= 2 * np.pi:
                    return np.pi
                return float(min(q[2] + turn - a, b - q[2] - turn))
    return 0.0


def best_configuration(region: Region, *, candidates: int = 24) -> tuple[np.ndarray, Margins]:
    """The configuration of `region` with the largest certified margin.

    Among the centres of the certainly-free boxes, the `candidates` with the largest exact
    clearance are scored by min(translation, reach·rotation) (mm) and the best is returned.
    """
    part = region.partition
    boxes = region.boxes[region.free]
    if not len(boxes):
        raise CertifyError("the region has no certainly-free box to choose a configuration in")
    lo, hi = part.extents(boxes)
    centres = 0.5 * (lo + hi)
    centres[:, 2] %= 2 * np.pi
    g = part.geom
    clearance = clearances(g.segments, g.offsets, g.finger_radius_mm, centres)
    order = np.argsort(-clearance, kind="stable")[:candidates]
    best, best_score = None, -np.inf
    for k in order:
        m = _margins(lo, hi, centres[k])
        score = min(m.translation_mm, g.reach_mm * np.radians(m.rotation_deg))
        if score > best_score:
            best, best_score = (centres[k], m), score
    return best
