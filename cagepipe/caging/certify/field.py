"""The distance field: the polygon and formation as the kernels see them, the lazily filled
signed-distance lattice, and exact workspace gaps.

Signed distances come from a 0.05 mm lattice filled with exact distances (segment distances
and crossing parity, float64) tile by tile on first use, and shared by the certifications of
a polygon; its error h/√2 is added to the boxes' margins.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np
import shapely

from cagepipe.caging.escape import clearance, free_configuration, signed_distance
from cagepipe.geometry.formation import Formation
from cagepipe.geometry.polygon import Polygon

LATTICE_MM = 0.05
_TILE = 32
_LATTICES: dict = {}  # (segments, pad) → DistanceField, the last few polygons


@dataclass(frozen=True, eq=False)
class Geometry:
    """Everything the kernels need about the polygon and the formation.

    Attributes
    ----------
    segments : (M, 4) float64 ndarray
        x1, y1, x2, y2 of every ring edge (mm).
    offsets : (K, 2) float64 ndarray
        Finger offsets (mm).
    finger_radius_mm : float
    centre : (2,) float64 ndarray
        Polygon centroid (mm).
    object_radius_mm : float
        Farthest vertex from the centroid.
    reach_mm : float
    """

    segments: np.ndarray
    offsets: np.ndarray
    finger_radius_mm: float
    centre: np.ndarray
    object_radius_mm: float
    reach_mm: float


def geometry(polygon: Polygon, formation: Formation) -> Geometry:
    """The kernels' view of `polygon` and `formation`."""
    rings = []
    for part in shapely.get_parts(polygon.geometry):
        rings.append(np.asarray(part.exterior.coords))
        rings.extend(np.asarray(r.coords) for r in part.interiors)
    segments = np.concatenate([np.hstack([r[:-1, :2], r[1:, :2]]) for r in rings])
    centre = np.array(polygon.geometry.centroid.coords[0], dtype=np.float64)
    radius = float(np.max(np.hypot(*(polygon.vertices_mm - centre).T)))
    return Geometry(
        np.ascontiguousarray(segments, dtype=np.float64),
        np.ascontiguousarray(formation.offsets_mm, dtype=np.float64),
        formation.finger_radius_mm,
        centre,
        radius,
        formation.reach_mm,
    )


class LatticeFrame(NamedTuple):
    """Where a distance lattice lies (scalars only, so the kernels pass it at no cost).

    Attributes
    ----------
    origin_x_mm, origin_y_mm, spacing_mm : float
        Node (u, v) is at origin + (u, v)·spacing.
    tile : int
        Tile side (nodes).
    error_mm : float
        Bound on a node value's error as the value anywhere in its cell: spacing/√2.
    """

    origin_x_mm: float
    origin_y_mm: float
    spacing_mm: float
    tile: int
    error_mm: float


class DistanceField(NamedTuple):
    """Signed-distance lattice around a polygon, filled tile by tile on first use.

    The kernels take its arrays one by one: numba counts a reference at every use of an
    array held in a tuple, which made the searches four times slower.

    Attributes
    ----------
    segments : (M, 4) float64 ndarray
        The polygon's ring edges (mm).
    values : (U, V) float64 ndarray
        Signed distance at node (u, v) (mm; NaN until its tile is done).
    done : (U/tile, V/tile) bool ndarray
        Tiles filled so far.
    frame : LatticeFrame
    """

    segments: np.ndarray
    values: np.ndarray
    done: np.ndarray
    frame: LatticeFrame


def distance_field(geom: Geometry, rho_max_mm: float) -> DistanceField:
    """Lazily filled signed-distance lattice (spacing h) around the polygon, padded so that a
    finger centre off it is farther than r_f + rho_max from the object (then certainly free).

    The lattice is shared by the certifications of the same polygon (pad rounded up to
    whole mm, so the widths of a hand share one)."""
    h = LATTICE_MM
    pad = float(np.ceil(geom.finger_radius_mm + rho_max_mm + 2 * h))
    key = (geom.segments.tobytes(), pad)
    if key in _LATTICES:
        return _LATTICES[key]
    lo = geom.segments[:, :2].min(axis=0) - pad
    hi = geom.segments[:, :2].max(axis=0) + pad
    n = np.ceil((hi - lo) / h).astype(int) + 1
    tiles = -(-n // _TILE)
    values = np.full(tuple(n), np.nan)
    done = np.zeros(tuple(tiles), dtype=bool)
    while len(_LATTICES) >= 2:
        _LATTICES.pop(next(iter(_LATTICES)))
    frame = LatticeFrame(float(lo[0]), float(lo[1]), h, _TILE, h / np.sqrt(2))
    _LATTICES[key] = DistanceField(geom.segments, values, done, frame)
    return _LATTICES[key]


@numba.njit(cache=True)
def field_value(segments, values, done, lat, px, py):
    """Signed distance at the lattice node nearest p (within h/√2 of the exact one), the
    node's tile computed exactly on first use; +inf off the lattice (far from the object).
    The lattice is a `DistanceField`'s arrays and frame `lat`."""
    h, tile = lat.spacing_mm, np.int64(lat.tile)
    u = np.int64(np.floor((px - lat.origin_x_mm) / h + 0.5))
    v = np.int64(np.floor((py - lat.origin_y_mm) / h + 0.5))
    if u < 0 or v < 0 or u >= values.shape[0] or v >= values.shape[1]:
        return np.inf
    a, b = u // tile, v // tile
    if not done[a, b]:
        for uu in range(a * tile, min((a + 1) * tile, values.shape[0])):
            for vv in range(b * tile, min((b + 1) * tile, values.shape[1])):
                values[uu, vv] = signed_distance(
                    segments, lat.origin_x_mm + uu * h, lat.origin_y_mm + vv * h
                )
        done[a, b] = True
    return values[u, v]


@numba.njit(cache=True)
def box_status(segments, values, done, lat, offsets, r_f, rho, level, delta, exact, x, y, th):
    """WALL, UNCERTAIN or FREE for the box of centre (x, y, θ) and finger margins
    rho[level] (L, K): a wall when fingers thinner by `delta` collide everywhere in it, free
    when the true fingers are free everywhere in it. `exact`: exact distances, not the
    lattice's (`field_value`)."""
    c, s = np.cos(th), np.sin(th)
    err = 0.0 if exact else lat.error_mm
    status = 2
    for k in range(offsets.shape[0]):
        fx, fy = offsets[k, 0], offsets[k, 1]
        px, py = x + c * fx - s * fy, y + s * fx + c * fy
        if exact:
            g = signed_distance(segments, px, py) - r_f
        else:
            g = field_value(segments, values, done, lat, px, py) - r_f
        if g + delta <= -rho[level, k] - err - 1e-9:
            return 0
        if g < rho[level, k] + err + 1e-9:
            status = 1
    return status


@numba.njit(cache=True)
def clearances(segments, offsets, r_f, q):
    """(N,) exact clearance (mm) of configurations q (N, 3)."""
    out = np.empty(q.shape[0])
    for n in range(q.shape[0]):
        out[n] = clearance(segments, offsets, r_f, q[n, 0], q[n, 1], q[n, 2])
    return out


@numba.njit(cache=True)
def box_gaps(segments, offsets, r_f, rho, q):
    """(N,) lower bound of the exact gap over box n: min over fingers k of (exact gap of
    finger k at the box centre q[n] (N, 3) − its margin rho[n, k] (N, K)), mm."""
    out = np.empty(q.shape[0])
    for n in range(q.shape[0]):
        c, s = np.cos(q[n, 2]), np.sin(q[n, 2])
        low = np.inf
        for k in range(offsets.shape[0]):
            fx, fy = offsets[k, 0], offsets[k, 1]
            px, py = q[n, 0] + c * fx - s * fy, q[n, 1] + s * fx + c * fy
            low = min(low, signed_distance(segments, px, py) - r_f - rho[n, k])
        out[n] = low
    return out


def workspace_gap_mm(polygon: Polygon, formation: Formation, q: np.ndarray) -> np.ndarray:
    """The workspace gap at each configuration q (..., 3): min over fingers of (exact
    distance to the polygon − r_f), mm; negative where q collides."""
    geom = geometry(polygon, formation)
    q = np.asarray(q, dtype=np.float64)
    flat = np.ascontiguousarray(q.reshape(-1, 3))
    out = clearances(geom.segments, geom.offsets, geom.finger_radius_mm, flat)
    return out.reshape(q.shape[:-1])


def free_in_box(
    polygon: Polygon, formation: Formation, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, float]:
    """The configuration of box [lo, hi] (x_mm, y_mm, θ_rad) with the largest exact
    clearance found (`escape.free_configuration`), and that clearance (mm; ≤ 0: none free
    was found)."""
    g = geometry(polygon, formation)
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    q, gap = free_configuration(
        g.segments, g.offsets, g.finger_radius_mm, g.reach_mm, 0.5 * (lo + hi), lo, hi, 300, True
    )
    return q, float(gap)
