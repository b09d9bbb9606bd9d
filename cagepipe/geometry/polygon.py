"""The object polygon: a validated value type, rasterisation onto a lattice, exact geometry.

All lengths are millimetres in the planning (plate) frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import cv2
import numpy as np
import shapely

from cagepipe.errors import PolygonError
from cagepipe.files import read_json

_MIN_AREA_MM2 = 1e-9
_SUBPIXEL_BITS = 8
_CROSSING_CHUNK = 256

MAX_VERTICES = 5000
"""Most vertices a polygon file may hold: the simplicity check is O(N²) (5000 vertices take
about 2 s on a loaded core; 200,000 would take hours). Perceived and MPEG-7 outlines are
simplified to far fewer; a longer outline is refused with its count, to be simplified."""


@dataclass(frozen=True, eq=False)
class Polygon:
    """A simple (possibly non-convex, possibly self-touching) polygon.

    Self-touching is allowed (edges may meet at a vertex or overlap along a zero-width spike,
    as the random generator makes); two edges that properly cross are an error naming where.

    Attributes
    ----------
    vertices_mm : (N, 2) float64 ndarray
        Boundary vertices in order (either orientation), N >= 3, not repeated at the end.
        Several vertices may coincide (e.g. at the centre, as the random generator makes).
    """

    vertices_mm: np.ndarray

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices_mm, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] != 2:
            raise PolygonError(
                f"polygon vertices must be a list of [x, y] pairs, got shape {v.shape}"
            )
        if len(v) >= 2 and np.array_equal(v[0], v[-1]):
            v = v[:-1]
        if len(v) < 3:
            raise PolygonError(f"polygon needs at least 3 vertices, got {len(v)}")
        if not np.all(np.isfinite(v)):
            bad = int(np.flatnonzero(~np.all(np.isfinite(v), axis=1))[0])
            raise PolygonError(f"polygon vertex {bad} is not finite: {v[bad].tolist()}")
        if abs(_shoelace(v)) < _MIN_AREA_MM2:
            raise PolygonError("polygon has zero area")
        crossing = first_crossing(v)
        if crossing is not None:
            i, j, point = crossing
            raise PolygonError(
                f"polygon is self-intersecting: edge {i} crosses edge {j} at "
                f"({point[0]:.6g}, {point[1]:.6g}) mm"
            )
        v.setflags(write=False)
        object.__setattr__(self, "vertices_mm", v)

    @property
    def area_mm2(self) -> float:
        """Enclosed area in mm² (shoelace, orientation-free)."""
        return abs(_shoelace(self.vertices_mm))

    @property
    def bounds_mm(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) in mm."""
        lo = self.vertices_mm.min(axis=0)
        hi = self.vertices_mm.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    @cached_property
    def geometry(self) -> shapely.Polygon | shapely.MultiPolygon:
        """Exact shapely geometry; a self-touching ring is split into its valid parts."""
        geom = shapely.Polygon(self.vertices_mm)
        if not geom.is_valid:
            geom = shapely.make_valid(geom)
            geom = shapely.union_all([g for g in shapely.get_parts(geom) if g.area > 0])
        shapely.prepare(geom)
        return geom

    def transformed(
        self, x_mm: float, y_mm: float, theta_rad: float, mirror: bool = False
    ) -> Polygon:
        """Rigid motion (optionally mirrored in y first): p' = R(θ)·M·p + (x, y)."""
        v = self.vertices_mm.copy()
        if mirror:
            v[:, 1] = -v[:, 1]
        c, s = np.cos(theta_rad), np.sin(theta_rad)
        rot = np.array([[c, -s], [s, c]])
        return Polygon(v @ rot.T + np.array([x_mm, y_mm]))

    def to_json(self) -> dict:
        """The `{"vertices": [[x, y], ...]}` form read by `cagepipe cage --polygon`."""
        return {"vertices": self.vertices_mm.tolist()}


def first_crossing(vertices_mm: np.ndarray) -> tuple[int, int, np.ndarray] | None:
    """The first pair of edges (i < j) whose interiors cross transversally, with the crossing
    point (mm); None for a simple or merely self-touching ring. Edge i runs from vertex i to
    vertex i + 1 (cyclic). Exact orientation signs on float64; O(N²) in chunks of edges."""
    a = np.asarray(vertices_mm, dtype=np.float64)
    b = np.roll(a, -1, axis=0)
    n = len(a)
    for start in range(0, n, _CROSSING_CHUNK):
        i = np.arange(start, min(n, start + _CROSSING_CHUNK))[:, None]
        p, q = a[i], b[i]  # (m, 1, 2) edges i against all edges j
        d1, d2 = _orient(p, q, a[None]), _orient(p, q, b[None])
        d3, d4 = _orient(a[None], b[None], p), _orient(a[None], b[None], q)
        hit = (d1 * d2 < 0) & (d3 * d4 < 0)
        hit &= np.arange(n)[None, :] > i
        if hit.any():
            r, j = np.argwhere(hit)[0]
            ii = int(i[r, 0])
            t = d1[r, j] / (d1[r, j] - d2[r, j])
            return ii, int(j), a[j] + t * (b[j] - a[j])
    return None


def _orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Twice the signed area of triangles (p, q, r), broadcast over the leading axes."""
    return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (
        r[..., 0] - p[..., 0]
    )


def _shoelace(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def polygon_from_json(obj: object, *, source: str = "polygon") -> Polygon:
    """Build a Polygon from a decoded `{"vertices": [[x, y], ...]}` object.

    Raises PolygonError naming `source` when the object is not of that form.
    """
    if not isinstance(obj, dict) or "vertices" not in obj:
        raise PolygonError(f"{source}: expected an object with a 'vertices' list")
    raw = obj["vertices"]
    if not isinstance(raw, list) or not all(
        isinstance(p, list) and all(_is_number(c) for c in p) for p in raw
    ):
        raise PolygonError(f"{source}: 'vertices' must be [[x, y], ...] numbers")
    if len(raw) > MAX_VERTICES:
        raise PolygonError(
            f"{source}: {len(raw)} vertices is more than the limit of {MAX_VERTICES}; "
            f"simplify the outline"
        )
    try:
        vertices = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise PolygonError(f"{source}: 'vertices' must be [[x, y], ...] numbers ({exc})") from None
    try:
        return Polygon(vertices)
    except PolygonError as exc:
        raise PolygonError(f"{source}: {exc}") from None


def _is_number(value: object) -> bool:
    """A JSON number; null counts (it becomes NaN, refused as "not finite" with its index)."""
    return value is None or (isinstance(value, int | float) and not isinstance(value, bool))


def read_polygon(path: str | Path) -> Polygon:
    """Read a polygon JSON file (`{"vertices": [[x, y], ...]}`, mm)."""
    return polygon_from_json(read_json(path), source=str(path))


def contains(polygon: Polygon, xy_mm: np.ndarray) -> np.ndarray:
    """Whether each point (…, 2) lies in the closed polygon; vectorised, exact."""
    xy = np.asarray(xy_mm, dtype=np.float64)
    return shapely.intersects_xy(polygon.geometry, xy[..., 0], xy[..., 1])


def distance(polygon: Polygon, xy_mm: np.ndarray) -> np.ndarray:
    """Euclidean distance (mm) from each point (…, 2) to the polygon (0 inside); exact."""
    xy = np.asarray(xy_mm, dtype=np.float64)
    points = shapely.points(xy[..., 0], xy[..., 1])
    return shapely.distance(polygon.geometry, points)


def signed_distance(polygon: Polygon, xy_mm: np.ndarray, *, dilate_mm: float = 0.0) -> np.ndarray:
    """Signed distance (mm) from points (…, 2) to the boundary of the polygon dilated by
    `dilate_mm`: negative inside, positive outside. The dilation's arcs are polygonised with 16
    segments a quarter circle, which lies inside the true dilation by at most
    dilate_mm·(1 - cos(π/64)) (< 0.0013·dilate_mm)."""
    xy = np.asarray(xy_mm, dtype=np.float64)
    geom = polygon.geometry if dilate_mm <= 0 else polygon.geometry.buffer(dilate_mm, quad_segs=16)
    x, y = xy[..., 0], xy[..., 1]
    d = shapely.distance(geom.boundary, shapely.points(x, y))
    return np.where(shapely.intersects_xy(geom, x, y), -d, d)


def rasterise(
    polygon: Polygon,
    *,
    origin_mm: tuple[float, float],
    pixel_mm: float,
    shape: tuple[int, int],
    dilate_mm: float = 0.0,
) -> np.ndarray:
    """Sample the polygon, dilated by `dilate_mm`, at pixel centres of a lattice.

    Pixel (u, v) has its centre at origin_mm + ((u + 0.5), (v + 0.5)) * pixel_mm; axis 0 is x,
    axis 1 is y. A pixel is set when its centre lies in the (dilated) polygon, up to OpenCV's
    sub-pixel edge rounding (1/256 pixel).

    Returns
    -------
    (shape) bool ndarray
    """
    geom = polygon.geometry if dilate_mm <= 0 else polygon.geometry.buffer(dilate_mm, quad_segs=16)
    image = np.zeros(shape[::-1], dtype=np.uint8)  # rows = y, cols = x for OpenCV
    scale = float(1 << _SUBPIXEL_BITS)
    origin = np.asarray(origin_mm, dtype=np.float64)

    def to_pixels(coords: np.ndarray) -> np.ndarray:
        p = (np.asarray(coords)[:, :2] - origin) / pixel_mm - 0.5
        return np.round(p * scale).astype(np.int32)

    for part in shapely.get_parts(geom):
        cv2.fillPoly(
            image, [to_pixels(part.exterior.coords)], 1, lineType=cv2.LINE_8, shift=_SUBPIXEL_BITS
        )
        holes = [to_pixels(ring.coords) for ring in part.interiors]
        if holes:
            cv2.fillPoly(image, holes, 0, lineType=cv2.LINE_8, shift=_SUBPIXEL_BITS)
    return image.T.astype(bool)
