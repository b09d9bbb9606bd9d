"""The slab partition of one θ-slab certification (`slabs.certify_slabs`): slabs (level,
index) covering the turn in order, and each slab's polygon sets, computed on first use
(GEOS through shapely): O (over), U (under), T (under, fingers thinner by c·δ) and S (the
exact slice at the slab's middle), with the edges between adjacent slabs' components.

GEOS cuts an offset's arcs into chords whose ends lie on the arc, `quad_segs` a quarter
circle (chosen per radius R so that the chords stay within _SAGITTA_MM of it; κ =
cos(π/(4·quad_segs))): the offset holds {sd ≤ min(R, κR)} and lies within
{sd ≤ max(R, κR)}. The radii are chosen so that O's obstacle lies within the true one and
U's, T's and S's hold it, with _EPS_MM to spare.
"""

from __future__ import annotations

import bisect

import numpy as np
import shapely

from cagepipe.caging.certify.answers import MARGINAL_FACTOR
from cagepipe.caging.certify.field import geometry
from cagepipe.geometry.formation import Formation
from cagepipe.geometry.polygon import Polygon

_SAGITTA_MM = 1e-3  # an offset's arcs are cut into chords this close to them
_EPS_MM = 1e-4  # kept beyond the buffers' bounds, for rounding
_START_SLABS = 72  # 5° each
_MOST_LEAVES = 200_000  # a guard far above the floor's count (about 10⁴ slabs a turn)


class Slabs:
    """The slab partition of one certification of a configuration at θ = `theta_rad`:
    leaves (level, index) covering the turn in order, and each leaf's O, U, T and S
    components, computed on first use."""

    def __init__(
        self, polygon: Polygon, formation: Formation, delta_mm: float, theta_rad: float = 0.0
    ) -> None:
        self.theta = theta_rad
        self.shape = shapely.force_2d(polygon.geometry)
        self.segments = geometry(polygon, formation).segments  # for the exact path checks
        self.offsets = np.asarray(formation.offsets_mm, dtype=np.float64)
        self.r_f = formation.finger_radius_mm
        self.reach = formation.reach_mm
        self.delta = delta_mm
        centre = np.array(self.shape.centroid.coords[0])
        radius = float(np.max(np.hypot(*(polygon.vertices_mm - centre).T)))
        disk_r = radius + self.reach + self.r_f + self.excursion(0) + 2.0
        self.disk = shapely.buffer(shapely.Point(centre), disk_r, quad_segs=16)
        self.probe = shapely.Point(centre[0] + disk_r - 0.5, centre[1])
        self.leaves = [(-np.pi + n * self.width(0), 0, n) for n in range(_START_SLABS)]
        self._bases: dict = {}
        self._parts: dict = {}
        self.computed = 0
        self.edges: dict = {}
        self.floor = next(m for m in range(64) if self.at_floor(m))

    @staticmethod
    def width(level: int) -> float:
        """Slab width at `level` (rad)."""
        return 2 * np.pi / (_START_SLABS * 2**level)

    def excursion(self, level: int) -> float:
        """e: the farthest a finger moves over a slab of `level` from where its middle puts
        it (mm)."""
        return 2 * self.reach * np.sin(self.width(level) / 4)

    def _buffer(self, kind: str, level: int) -> tuple[float, int, float]:
        """(R, quad_segs, L) of the object's offset for O, U or T slabs of `level`: the
        offset by R holds {sd ≤ L} and lies within {sd ≤ max(R, κR)} (mm)."""
        e = self.excursion(level)
        if kind == "O":  # A ⊆ {sd ≤ target}
            target = self.r_f - self.delta - e - _EPS_MM
        elif kind == "S":  # the slice at the middle alone: A ⊇ {sd ≤ r_f}
            target = self.r_f + _EPS_MM
        else:  # U, T: A ⊇ {sd ≤ target}
            target = self.r_f + e + _EPS_MM - (MARGINAL_FACTOR * self.delta if kind == "T" else 0)
        quad_segs, kappa = chords(abs(target))
        if kind == "O":
            radius = target if target >= 0 else target / kappa
        else:
            radius = target / kappa if target >= 0 else target
        return radius, quad_segs, min(radius, kappa * radius)

    def gap_bound(self, level: int) -> float:
        """Lower bound on the true fingers' gap (mm) over an O component of `level`."""
        return self._buffer("O", level)[2] - self.excursion(level) - self.r_f

    def at_floor(self, level: int) -> bool:
        """Whether an O slab of `level` is fine enough for a marginal proof."""
        return self.gap_bound(level) >= -MARGINAL_FACTOR * self.delta

    def middle(self, leaf: tuple) -> float:
        return leaf[0] + 0.5 * self.width(leaf[1])

    @property
    def start(self) -> int:
        """Index in `leaves` of the leaf holding the certified configuration's θ."""
        return self.position(self.theta)

    def position(self, theta: float) -> int:
        """Index in `leaves` of the leaf holding θ (rad)."""
        theta = (theta + np.pi) % (2 * np.pi) - np.pi
        return max(bisect.bisect_right(self.leaves, (theta, np.inf, 0)) - 1, 0)

    def split(self, leaf: tuple) -> None:
        """Replace `leaf` by its two halves."""
        lo, level, n = leaf
        p = bisect.bisect_left(self.leaves, leaf)
        half = (lo + self.width(level + 1), level + 1, 2 * n + 1)
        self.leaves[p : p + 1] = [(lo, level + 1, 2 * n), half]
        for kind in "OUTS":  # a split slab's sets are no longer used
            self._parts.pop((kind, level, n), None)
        if len(self.leaves) > _MOST_LEAVES:
            raise AssertionError("slab partition above its guard")

    def parts(self, kind: str, leaf: tuple) -> tuple[list, int]:
        """The components of `leaf`'s O or U free set and the index of the outer one (-1:
        none). O components are closed under touching (merged), U ones are the parts."""
        key = (kind, leaf[1], leaf[2])
        if key in self._parts:
            return self._parts[key]
        level = leaf[1]
        base_key = (kind, level)
        if base_key not in self._bases:
            radius, quad_segs, _ = self._buffer(kind, level)
            self._bases[base_key] = shapely.buffer(self.shape, radius, quad_segs=quad_segs)
        base = self._bases[base_key]
        th = self.middle(leaf)
        c, s = np.cos(th), np.sin(th)
        shifts = np.column_stack([c * self.offsets[:, 0] - s * self.offsets[:, 1],
                                  s * self.offsets[:, 0] + c * self.offsets[:, 1]])  # fmt: skip
        moved = [shapely.transform(base, lambda xy, d=d: xy - d) for d in shifts]
        free = shapely.difference(self.disk, shapely.union_all(moved))
        parts = [p for p in shapely.get_parts(free) if p.area > 0]
        if kind == "O":
            parts = merge_touching(parts)
        outer = next((n for n, p in enumerate(parts) if p.intersects(self.probe)), -1)
        for p in parts:
            shapely.prepare(p)
        self.computed += 1
        self._parts[key] = (parts, outer)
        return parts, outer


def chords(radius_mm: float) -> tuple[int, float]:
    """(quad_segs, κ): chords per quarter circle so that an arc of `radius_mm` is cut
    within _SAGITTA_MM, and κ = cos(π/(4·quad_segs)), the chords' inner radius over R."""
    if radius_mm <= _SAGITTA_MM:
        quad_segs = 1
    else:
        quad_segs = int(np.ceil(np.pi / (4 * np.arccos(1 - _SAGITTA_MM / radius_mm))))
    return quad_segs, float(np.cos(np.pi / (4 * quad_segs)))


def edges(slabs: Slabs, kind: str, a: tuple, b: tuple) -> dict:
    """Which components of leaf b each component of leaf a (adjacent) leads to: O ones that
    meet, U and T ones that overlap in an area (cached)."""
    key = (kind, a[1:], b[1:])
    if key not in slabs.edges:
        pa, pb = slabs.parts(kind, a)[0], slabs.parts(kind, b)[0]
        out: dict = {n: [] for n in range(len(pa))}
        tree = shapely.STRtree(pb)
        for n, p in enumerate(pa):
            for m in tree.query(p, predicate="intersects").tolist():
                if kind == "O" or not p.touches(pb[m]):  # an overlap with an interior
                    out[n].append(m)
        slabs.edges[key] = out
    return slabs.edges[key]


def merge_touching(parts: list) -> list:
    """Polygons that touch or overlap joined into one geometry each (union-find)."""
    label = list(range(len(parts)))

    def root(a: int) -> int:
        while label[a] != a:
            label[a] = label[label[a]]
            a = label[a]
        return a

    for a in range(len(parts)):
        for b in range(a + 1, len(parts)):
            if root(a) != root(b) and parts[a].intersects(parts[b]):
                label[root(b)] = root(a)
    groups: dict = {}
    for a in range(len(parts)):
        groups.setdefault(root(a), []).append(parts[a])
    return [g[0] if len(g) == 1 else shapely.union_all(g) for g in groups.values()]
