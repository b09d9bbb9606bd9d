"""Exact escape paths of a finger formation, through boxes of the certifier's partition.

A chain of boxes from the start configuration to a far box (`caging.certify`) is turned
into a continuous path on the exact polygon:

1. in every box that is not certainly free, a collision-free configuration is sought by
   maximising the exact clearance g(q) = min over fingers of (signed distance − r_f) inside
   the box: a compass search (14 directions, θ scaled by the formation's reach) from the
   previous configuration, the box centre and its eight inner corners;
2. consecutive configurations are joined by straight segments checked densely: a step
   moves every finger by at most half the clearance at its start (conservative
   advancement), so the continuous segment is free when every checked clearance is
   positive;
3. a segment that fails is split at its midpoint, which is moved to the largest clearance
   within the two boxes' hull, up to a depth.

A box where no free configuration is found, or whose segment cannot be joined, is reported
so that the caller can search another chain without it. Nothing here proves a cage: a box
given up is only left out of the escape search.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

_SPLIT_DEPTH = 8  # midpoint insertions along one failing segment


@dataclass(frozen=True, eq=False)
class EscapePath:
    """A confirmed escape: a continuous path, checked on the exact geometry.

    Attributes
    ----------
    configurations : (P, 3) float64 ndarray
        Polyline from the start configuration to a far configuration (x_mm, y_mm, θ_rad).
    narrowest_gap_mm : float
        Smallest finger-to-object clearance met along the path (mm).
    narrowest_at : (3,) float64 ndarray
        Configuration where it is met.
    """

    configurations: np.ndarray
    narrowest_gap_mm: float
    narrowest_at: np.ndarray


@numba.njit(cache=True, fastmath=False)
def signed_distance(segments: np.ndarray, px: float, py: float) -> float:
    """Exact signed distance (mm) of point p to the polygon of ring edges `segments`
    (M, 4: x1, y1, x2, y2): negative inside."""
    best = np.inf
    inside = False
    for m in range(segments.shape[0]):
        x1, y1, x2, y2 = segments[m, 0], segments[m, 1], segments[m, 2], segments[m, 3]
        dx, dy = x2 - x1, y2 - y1
        length2 = dx * dx + dy * dy
        u = 0.0
        if length2 > 0:
            u = ((px - x1) * dx + (py - y1) * dy) / length2
            u = min(max(u, 0.0), 1.0)
        ex, ey = x1 + u * dx - px, y1 + u * dy - py
        d2 = ex * ex + ey * ey
        if d2 < best:
            best = d2
        if (y1 > py) != (y2 > py):
            xc = x1 + (py - y1) * dx / dy
            if px < xc:
                inside = not inside
    d = np.sqrt(best)
    return -d if inside else d


@numba.njit(cache=True)
def clearance(segments, offsets, r_f, x, y, th):
    """min over fingers of g = signed distance − r_f (mm) at configuration (x, y, θ)."""
    c, s = np.cos(th), np.sin(th)
    low = np.inf
    for k in range(offsets.shape[0]):
        fx, fy = offsets[k, 0], offsets[k, 1]
        g = signed_distance(segments, x + c * fx - s * fy, y + s * fx + c * fy) - r_f
        low = min(low, g)
    return low


@numba.njit(cache=True)
def check_path(segments, offsets, reach, r_f, path):
    """Dense exact check of the polyline `path` (P, 3): every step moves each finger by at
    most half the clearance at its start, so the continuous path is free when every sampled
    clearance is positive. Returns (ok, narrowest clearance, where it is met)."""
    narrowest = np.inf
    where = path[0].copy()
    for p in range(path.shape[0] - 1):
        a = path[p]
        b = path[p + 1]
        dth = b[2] - a[2]
        dth = (dth + np.pi) % (2 * np.pi) - np.pi  # shortest way round
        travel = np.hypot(b[0] - a[0], b[1] - a[1]) + reach * abs(dth)  # finger motion bound
        u = 0.0
        while True:
            x = a[0] + u * (b[0] - a[0])
            y = a[1] + u * (b[1] - a[1])
            th = a[2] + u * dth
            g = clearance(segments, offsets, r_f, x, y, th)
            if g < narrowest:
                narrowest = g
                where[0], where[1], where[2] = x, y, th
            if g <= 1e-9:
                return False, narrowest, where
            if u >= 1.0 or travel <= 0:
                break
            u = min(1.0, u + 0.5 * g / travel)
    return True, narrowest, where


@numba.njit(cache=True)
def _climb(segments, offsets, r_f, reach, q, lo, hi, evaluations, enough):
    """Compass search for the largest clearance in box [lo, hi] from q (inside it), until
    it reaches `enough` (mm): the 6 axis and 8 diagonal directions, θ steps scaled so that
    a step moves a finger about as far as the translation step; the step halves when no
    direction improves."""
    best = clearance(segments, offsets, r_f, q[0], q[1], q[2])
    size = hi - lo
    scale = np.array([1.0, 1.0, 1.0 / max(reach, 1e-9)])
    span = max(size[0], size[1], reach * size[2])
    step = 0.25 * span
    floor = 1e-4 * span
    dirs = np.empty((14, 3))
    n = 0
    for a in range(3):
        for sign in (-1.0, 1.0):
            dirs[n] = 0.0
            dirs[n, a] = sign
            n += 1
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            for st in (-1.0, 1.0):
                dirs[n, 0], dirs[n, 1], dirs[n, 2] = sx, sy, st
                n += 1
    used = 1
    while used < evaluations and step > floor and best < enough:
        improved = False
        for d in range(14):
            cand = q + step * dirs[d] * scale
            for a in range(3):
                cand[a] = min(max(cand[a], lo[a]), hi[a])
            g = clearance(segments, offsets, r_f, cand[0], cand[1], cand[2])
            used += 1
            if g > best:
                q, best = cand, g
                improved = True
        if not improved:
            step *= 0.5
    return q, best


@numba.njit(cache=True)
def free_configuration(segments, offsets, r_f, reach, hint, lo, hi, evaluations, corners):
    """A configuration of box [lo, hi] with positive exact clearance, sought by `_climb`
    from `hint` (clipped into the box), the centre and, with `corners`, the eight corners
    pulled a quarter of the way in; returns (q, clearance), clearance ≤ 0 when none was
    found. The climb stops at a clearance of a tenth of the box's size."""
    centre = 0.5 * (lo + hi)
    size = hi - lo
    enough = 0.1 * max(size[0], size[1], reach * size[2])
    start = hint.copy()
    for a in range(3):
        start[a] = min(max(start[a], lo[a]), hi[a])
    best_q, best = _climb(segments, offsets, r_f, reach, start, lo, hi, evaluations, enough)
    if best > 0:
        return best_q, best
    q, g = _climb(segments, offsets, r_f, reach, centre, lo, hi, evaluations, enough)
    if g > best:
        best_q, best = q, g
    if best > 0 or not corners:
        return best_q, best
    for corner in range(8):
        q = centre.copy()
        for a in range(3):
            sign = 1.0 if (corner >> a) & 1 else -1.0
            q[a] += sign * 0.375 * (hi[a] - lo[a])
        q, g = _climb(segments, offsets, r_f, reach, q, lo, hi, evaluations // 2, enough)
        if g > best:
            best_q, best = q, g
        if best > 0:
            break
    return best_q, best


def confirm_path(segments, offsets, r_f: float, reach: float, path: np.ndarray):
    """EscapePath when the polyline `path` (P, 3) is free on the exact geometry, else None."""
    ok, gap, where = check_path(segments, offsets, reach, r_f, path)
    if not ok:
        return None
    where = np.array(where, dtype=np.float64)
    where[2] %= 2 * np.pi
    return EscapePath(path, float(gap), where)


def exact_chain(
    segments,
    offsets,
    r_f: float,
    reach: float,
    points: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    free: np.ndarray,
    owner: np.ndarray,
    *,
    keys: list | None = None,
    found: dict | None = None,
    every_box: bool = True,
    evaluations: int = 300,
) -> tuple[EscapePath | None, np.ndarray]:
    """Turn a chain of boxes into an exact escape.

    Parameters
    ----------
    points : (P, 3) float64 ndarray
        Start configuration, then one point per box or box-meeting patch (θ unwrapped).
    lo, hi : (P, 3) float64 ndarray
        The box (or patch) each point may move in.
    free : (P,) bool ndarray
        The point lies in a certainly-free box (kept as it is).
    owner : (P,) int64 ndarray
        Index of the chain box a point stands for; -1 for the start and for patches.
    keys : list, optional
        A hashable name per point's box (None for the start and the patches), under which
        the configuration found in it is kept in `found` (as its offset from the box's low
        corner), so that chains sharing boxes search each box once.
    every_box : bool
        Search every box of the chain and report all that fail (else stop at the first).

    Returns
    -------
    escape : EscapePath or None
    failed : (F,) int64 ndarray
        Owners (chain box indices) of the boxes where no free configuration was found or
        whose segment could not be joined (empty when the escape is confirmed).
    """
    kept_q, kept_lo, kept_hi, kept_owner = [points[0]], [lo[0]], [hi[0]], [-1]
    failed: list[int] = []
    found = {} if found is None else found
    prev = points[0]
    for n in range(1, len(points)):
        q = points[n]
        if not free[n]:
            key = None if keys is None else keys[n]
            if key is not None and key in found:
                offset, g = found[key]
                q = lo[n] + offset
            else:
                q, g = free_configuration(
                    segments, offsets, r_f, reach, prev, lo[n], hi[n], evaluations, every_box
                )
                if key is not None:
                    found[key] = (q - lo[n], g)
            if g <= 0:
                if owner[n] < 0:
                    continue  # a patch point is dropped: the segments decide
                failed.append(int(owner[n]))
                if not every_box:
                    break
                continue
        kept_q.append(q)
        kept_lo.append(lo[n])
        kept_hi.append(hi[n])
        kept_owner.append(int(owner[n]))
        prev = q
    if failed:
        return None, np.unique(np.array(failed, dtype=np.int64))
    path = [kept_q[0]]
    for n in range(1, len(kept_q)):
        blo = np.minimum(kept_lo[n - 1], kept_lo[n])
        bhi = np.maximum(kept_hi[n - 1], kept_hi[n])
        piece = _join(segments, offsets, r_f, reach, kept_q[n - 1], kept_q[n], blo, bhi,
                      _SPLIT_DEPTH, evaluations)  # fmt: skip
        if piece is None:
            # blame the next box of the chain (the segment's end or the box after a patch)
            after = [o for o in kept_owner[n:] if o >= 0]
            before = [o for o in kept_owner[:n] if o >= 0]
            failed.append(after[0] if after else before[-1])
            return None, np.array(failed, dtype=np.int64)
        path.extend(piece)
    escape = confirm_path(segments, offsets, r_f, reach, np.array(path))
    return escape, np.zeros(0, dtype=np.int64)


def _join(segments, offsets, r_f, reach, a, b, lo, hi, depth, evaluations):
    """Points after `a` up to `b` of a free polyline from a to b (midpoints moved to the
    largest clearance in [lo, hi]), or None."""
    ok, _, _ = check_path(segments, offsets, reach, r_f, np.vstack([a, b]))
    if ok:
        return [b]
    if depth == 0:
        return None
    size = hi - lo
    enough = 0.1 * max(size[0], size[1], reach * size[2])
    mid, g = _climb(segments, offsets, r_f, reach, 0.5 * (a + b), lo, hi, evaluations, enough)
    if g <= 0:
        return None
    first = _join(segments, offsets, r_f, reach, a, mid, lo, hi, depth - 1, evaluations)
    if first is None:
        return None
    second = _join(segments, offsets, r_f, reach, mid, b, lo, hi, depth - 1, evaluations)
    if second is None:
        return None
    return first + second
