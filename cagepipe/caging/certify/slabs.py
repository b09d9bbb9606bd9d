"""A δ-complete certifier on exact θ-slabs of the C-space (`certify_slabs`).

The box certifier (`rounds.certify`) discretises x, y and θ. Here only θ is cut: the turn is
split into slabs, and in each slab the free set of the hand centre (x, y) is an exact
polygon set, the complement of the object offset once per finger (shapely, GEOS).

Over a slab of half-width h about θ_m every finger moves at most e = 2·reach·sin(h/2) from
where θ_m puts it. Two polygon sets bound the slab's free configurations, on the object's
signed distance sd (mm, negative inside):

- **over** (O): sd > r_f − δ − e at θ_m for every finger. It holds every configuration of
  the slab that is free for fingers thinner by δ. No path from q to a far configuration
  through the slabs' O components (consecutive slabs' components meet) proves a **cage**
  for fingers thinner by δ.
- **under** (U): sd > r_f + e at θ_m. Every configuration of it is free for the true fingers
  at every θ of the slab, so a chain of U components from q's to the outer one whose
  consecutive members overlap is an exact **escape**; the path (a route through each
  component's constrained triangulation, then a turn in place into the next slab) is
  checked densely (`escape.confirm_path`).
- Otherwise the slabs where the U chain along the O path first breaks (and their neighbours)
  are halved, and the search runs again. A slab whose O gap bound L_O − e − r_f is ≥ −c·δ
  (c = `answers.MARGINAL_FACTOR` = 2) is not split: an O path through such slabs only is an
  escape for fingers thinner by c·δ, which is **marginal**, with that bound reported. As
  e → 0 the bound tends to −δ (less the chords' and rounding's µm), above −2δ, so every
  level from some floor on qualifies: slabs have a least width and the search always ends
  (c = 1 would need e = 0).

Between the O search and the split, a chain of T components (U's bound for fingers thinner
by c·δ) through the O path, once the break is near the floor, proves the marginal answer
early (its path is checked densely for those fingers); a few rounds more then look for the
exact escape.

GEOS cuts an offset's arcs into chords whose ends lie on the arc, `quad_segs` a quarter
circle (chosen per radius R so that the chords stay within _SAGITTA_MM of it; κ =
cos(π/(4·quad_segs))): the offset holds {sd ≤ min(R, κR)} and lies within
{sd ≤ max(R, κR)}. The radii are chosen so that O's obstacle lies within the true one and
U's and T's hold it, with _EPS_MM to spare.
"""

from __future__ import annotations

import bisect
import time
from collections import deque
from dataclasses import dataclass

import numpy as np
import shapely

from cagepipe.caging.certify.answers import CAGE, ESCAPE, MARGINAL, MARGINAL_FACTOR, CertifyError
from cagepipe.caging.escape import EscapePath, clearance, confirm_path, exact_chain
from cagepipe.geometry.formation import Formation
from cagepipe.geometry.polygon import Polygon

_SAGITTA_MM = 1e-3  # an offset's arcs are cut into chords this close to them
_EPS_MM = 1e-4  # kept beyond the buffers' bounds, for rounding
_START_SLABS = 72  # 5° each
_THIN_LEVELS = 2  # a thin chain is sought once the break is this near the floor
_ESCAPE_ROUNDS = 12  # rounds more for an exact escape once a marginal one is proven
_BEYOND_FLOOR = 2  # levels below the floor tried for an exact escape before marginal
_PUSH_MM = 0.3  # how far a thin path's points may move for the true fingers' exact escape
_MOST_LEAVES = 200_000  # a guard far above the floor's count (about 10⁴ slabs a turn)


@dataclass(frozen=True, eq=False)
class SlabCertificate:
    """The answer of `certify_slabs`.

    Attributes
    ----------
    proof : str
        CAGE (for fingers thinner by δ), ESCAPE (exact, confirmed) or MARGINAL.
    delta_mm : float
    escape : EscapePath or None
        ESCAPE only.
    marginal_gap_mm : float or None
        MARGINAL only: lower bound (mm, ≥ −c·δ) on the true fingers' gap along the proven
        thin escape.
    finest_deg : float
        Width of the narrowest slab used (deg).
    slabs : int
        Slab free sets computed (O and U together).
    elapsed_ms : float
    """

    proof: str
    delta_mm: float
    escape: EscapePath | None
    marginal_gap_mm: float | None
    finest_deg: float
    slabs: int
    elapsed_ms: float

    def to_json(self) -> dict:
        """The answer's fields as `cage --certify` names them."""
        out = {
            "proof": self.proof,
            "certify_delta_mm": self.delta_mm,
            "certified_resolution_deg": self.finest_deg,
            "certify_ms": round(self.elapsed_ms, 3),
        }
        if self.marginal_gap_mm is not None:
            out["marginal_gap_mm"] = self.marginal_gap_mm
        if self.escape is not None:
            out["escape_gap_mm"] = self.escape.narrowest_gap_mm
            out["escape_gap_at"] = [float(v) for v in self.escape.narrowest_at]
        return out


class _Slabs:
    """The slab partition of one certification: leaves (level, index) covering the turn in
    order, and each leaf's O and U components, computed on first use."""

    def __init__(self, polygon: Polygon, formation: Formation, delta_mm: float) -> None:
        self.shape = shapely.force_2d(polygon.geometry)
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
        quad_segs, kappa = _chords(abs(target))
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
            parts = _merge_touching(parts)
        outer = next((n for n, p in enumerate(parts) if p.intersects(self.probe)), -1)
        for p in parts:
            shapely.prepare(p)
        self.computed += 1
        self._parts[key] = (parts, outer)
        return parts, outer


def _chords(radius_mm: float) -> tuple[int, float]:
    """(quad_segs, κ): chords per quarter circle so that an arc of `radius_mm` is cut
    within _SAGITTA_MM, and κ = cos(π/(4·quad_segs)), the chords' inner radius over R."""
    if radius_mm <= _SAGITTA_MM:
        quad_segs = 1
    else:
        quad_segs = int(np.ceil(np.pi / (4 * np.arccos(1 - _SAGITTA_MM / radius_mm))))
    return quad_segs, float(np.cos(np.pi / (4 * quad_segs)))


def _edges(slabs: _Slabs, kind: str, a: tuple, b: tuple) -> dict:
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


def _merge_touching(parts: list) -> list:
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


def _search(
    slabs: _Slabs, kind: str, start_xy, allowed: set | None, banned: frozenset = frozenset()
) -> list | None:
    """Breadth-first search over (leaf position, component) from the component holding
    `start_xy` in the leaf of q, to an outer component; returns the path of nodes (leaf,
    component geometry, crossing point into the next) or None. O: components meet; U:
    they overlap in an area. `allowed`: leaf keys the search may use (None: all); `banned`:
    nodes it may not."""
    q_leaf = slabs.leaves[slabs.start]
    parts, _ = slabs.parts(kind, q_leaf)
    point = shapely.Point(start_xy)
    first = next((n for n, p in enumerate(parts) if p.contains(point)), None)
    if first is None:
        return None
    start = (q_leaf, first)
    parent = {start: None}
    queue = deque([start])
    while queue:
        node = queue.popleft()
        leaf, comp = node
        if comp == slabs.parts(kind, leaf)[1]:
            path = []
            while node is not None:
                path.append(node)
                node = parent[node]
            return path[::-1]
        here = bisect.bisect_left(slabs.leaves, leaf)
        for step in (-1, 1):
            other = slabs.leaves[(here + step) % len(slabs.leaves)]
            if allowed is not None and other not in allowed:
                continue
            for n in _edges(slabs, kind, leaf, other)[comp]:
                if (other, n) not in parent and (other, n) not in banned:
                    parent[(other, n)] = node
                    queue.append((other, n))
    return None


def _slice_search(slabs: _Slabs, q: np.ndarray) -> list | None:
    """Breadth-first search over the exact slices at the slabs' middles (S components, free
    for the true fingers at that θ): within one, a path moves at fixed θ; it turns into the
    next slab's slice at a point where two U components (free over their whole slabs)
    overlap. Returns the steps [(leaf, S component, (U component, next leaf, its U
    component) or None)] from q's slice to the outer S component, or None."""
    owners: dict = {}

    def owner(leaf) -> list[int]:  # the S component holding each U component
        if leaf not in owners:
            parts = slabs.parts("S", leaf)[0]
            owners[leaf] = [
                next(n for n, p in enumerate(parts) if p.contains(u.representative_point()))
                for u in slabs.parts("U", leaf)[0]
            ]
        return owners[leaf]

    leaf = slabs.leaves[slabs.start]
    point = shapely.Point(q[:2])
    start = next((n for n, u in enumerate(slabs.parts("U", leaf)[0]) if u.contains(point)), None)
    if start is None:
        return None
    node = (leaf, owner(leaf)[start])
    parent = {node: None}
    queue = deque([node])
    while queue:
        node = queue.popleft()
        leaf, comp = node
        if comp == slabs.parts("S", leaf)[1]:
            steps, turn = [], None
            while node is not None:
                steps.append((*node, turn))
                node, turn = parent[node] or (None, None)
            return steps[::-1]
        here = bisect.bisect_left(slabs.leaves, leaf)
        for step in (-1, 1):
            other = slabs.leaves[(here + step) % len(slabs.leaves)]
            edges = _edges(slabs, "U", leaf, other)
            for u, own in enumerate(owner(leaf)):
                if own != comp:
                    continue
                for v in edges[u]:
                    nxt = (other, owner(other)[v])
                    if nxt not in parent:
                        parent[nxt] = (node, (u, other, v))
                        queue.append(nxt)
    return None


def _slice_path(slabs: _Slabs, q: np.ndarray, steps: list) -> EscapePath | None:
    """The exact path of a slice chain (`_slice_search`), checked densely; None when the
    check fails."""
    configs = [q.copy()]
    here = q[:2].copy()
    for leaf, comp, turn in steps:
        th = slabs.middle(leaf)
        configs.append(np.array([here[0], here[1], th]))  # turn in place into the slice
        if turn is None:
            goal = np.array(slabs.probe.coords[0])
        else:
            u, other, v = turn
            meet = slabs.parts("U", leaf)[0][u].intersection(slabs.parts("U", other)[0][v])
            goal = np.array(meet.representative_point().coords[0])
        for p in _route(slabs.parts("S", leaf)[0][comp], here, goal)[1:]:
            configs.append(np.array([p[0], p[1], th]))
        here = goal
    return confirm_path(_segments(slabs.shape), slabs.offsets, slabs.r_f, slabs.reach,
                        np.array(configs))  # fmt: skip


def _route(polygon, a: np.ndarray, b: np.ndarray) -> list:
    """Points from a to b inside `polygon` (both in it): through the midpoints of the shared
    edges of its constrained Delaunay triangles, each leg inside one triangle."""
    triangles = list(shapely.get_parts(shapely.constrained_delaunay_triangles(polygon)))
    tree = shapely.STRtree(triangles)
    edge_of: dict = {}
    for n, tri in enumerate(triangles):
        ring = np.asarray(tri.exterior.coords)[:3]
        for u in range(3):
            edge = tuple(sorted((tuple(ring[u]), tuple(ring[(u + 1) % 3]))))
            edge_of.setdefault(edge, []).append(n)
    neighbours: dict = {n: [] for n in range(len(triangles))}
    for edge, owners in edge_of.items():
        if len(owners) == 2:
            m = 0.5 * (np.array(edge[0]) + np.array(edge[1]))
            neighbours[owners[0]].append((owners[1], m))
            neighbours[owners[1]].append((owners[0], m))
    starts = set(tree.query(shapely.Point(a), predicate="intersects").tolist())
    goals = set(tree.query(shapely.Point(b), predicate="intersects").tolist())
    parent = {n: None for n in starts}
    queue = deque(starts)
    while queue:
        n = queue.popleft()
        if n in goals:
            points = [b]
            while parent[n] is not None:
                n, m = parent[n]
                points.append(m)
            return [a, *points[::-1]]
        for other, m in neighbours[n]:
            if other not in parent:
                parent[other] = (n, m)
                queue.append(other)
    return [a, b]  # not found: confirm_path rejects the path if it is not free


def _escape_path(slabs: _Slabs, q: np.ndarray, path: list, kind: str) -> EscapePath | None:
    """The exact path of a U chain (T: of fingers thinner by c·δ), checked densely; None
    when the check fails. Its gaps are the true fingers'."""
    configs = [q.copy()]
    here = q[:2].copy()
    for n, (leaf, comp) in enumerate(path):
        th = slabs.middle(leaf)
        parts, _ = slabs.parts(kind, leaf)
        configs.append(np.array([here[0], here[1], th]))  # turn in place into the slab
        if n + 1 < len(path):
            nxt, other = path[n + 1]
            meet = parts[comp].intersection(slabs.parts(kind, nxt)[0][other])
            goal = np.array(meet.representative_point().coords[0])
        else:
            goal = np.array(slabs.probe.coords[0])
        for p in _route(parts[comp], here, goal)[1:]:
            configs.append(np.array([p[0], p[1], th]))
        here = goal
    thinner = MARGINAL_FACTOR * slabs.delta if kind == "T" else 0.0
    path = confirm_path(_segments(slabs.shape), slabs.offsets, slabs.r_f - thinner, slabs.reach,
                        np.array(configs))  # fmt: skip
    if path is None or not thinner:
        return path
    return EscapePath(path.configurations, path.narrowest_gap_mm - thinner, path.narrowest_at)


def _thin_answer(slabs: _Slabs, thin: EscapePath, answer) -> SlabCertificate:
    """MARGINAL with the true fingers' narrowest gap along the thin path, unless the path
    pushed to positive clearance for the true fingers is an exact escape (`escape.
    exact_chain`: each point moved within _PUSH_MM, θ within _PUSH_MM/reach, to the largest
    clearance found, the joins checked densely): then ESCAPE."""
    points = thin.configurations
    reach = max(slabs.reach, 1e-9)
    room = np.array([_PUSH_MM, _PUSH_MM, _PUSH_MM / reach])
    free = np.zeros(len(points), dtype=bool)
    owner = np.arange(len(points), dtype=np.int64)
    true, _ = exact_chain(_segments(slabs.shape), slabs.offsets, slabs.r_f, slabs.reach, points,
                          points - room, points + room, free, owner, every_box=False)  # fmt: skip
    if true is not None:
        return answer(ESCAPE, true)
    return answer(MARGINAL, gap_mm=min(thin.narrowest_gap_mm, 0.0))


def _segments(shape) -> np.ndarray:
    """Ring edges (M, 4) of a shapely polygon set."""
    rings = []
    for part in shapely.get_parts(shape):
        rings.append(np.asarray(part.exterior.coords)[:, :2])
        rings.extend(np.asarray(r.coords)[:, :2] for r in part.interiors)
    return np.ascontiguousarray(np.concatenate([np.hstack([r[:-1], r[1:]]) for r in rings]))


def certify_slabs(
    polygon: Polygon, formation: Formation, q, *, delta_mm: float = 0.05
) -> SlabCertificate:
    """Decide configuration q = (x_mm, y_mm, θ_rad) of `formation` around `polygon`: CAGE
    for fingers thinner by `delta_mm`, exact ESCAPE, or MARGINAL (an escape for fingers
    thinner by c·δ). Never undecided."""
    t0 = time.perf_counter()
    if not (np.isfinite(delta_mm) and delta_mm >= 0.01):
        raise CertifyError(f"delta_mm must be >= 0.01 mm, got {delta_mm}")
    q = np.asarray(q, dtype=np.float64)
    if q.shape != (3,) or not np.all(np.isfinite(q)):
        raise CertifyError(f"configuration must be 3 finite numbers (x_mm, y_mm, θ_rad), got {q}")
    segs = _segments(shapely.force_2d(polygon.geometry))
    offsets = np.asarray(formation.offsets_mm, dtype=np.float64)
    gap = clearance(segs, offsets, formation.finger_radius_mm, *q)
    if gap <= 0:
        raise CertifyError(
            f"configuration {q.tolist()} collides with the polygon (clearance {gap:.4f} mm); "
            f"only a collision-free configuration can be certified"
        )
    slabs = _Slabs(polygon, formation, float(delta_mm))
    while True:  # q's slab narrow enough that q's (x, y) lies in its U set
        slabs.start = slabs.position(q[2])
        leaf = slabs.leaves[slabs.start]
        if 2 * slabs.excursion(leaf[1]) + 0.01 < gap or slabs.at_floor(leaf[1]):
            break
        slabs.split(leaf)

    def answer(proof, escape=None, gap_mm=None) -> SlabCertificate:
        finest = max(leaf[1] for leaf in slabs.leaves)
        return SlabCertificate(proof, float(delta_mm), escape, gap_mm,
                               float(np.degrees(slabs.width(finest))), slabs.computed,
                               (time.perf_counter() - t0) * 1e3)  # fmt: skip

    thin, rounds_left, banned = None, _ESCAPE_ROUNDS, set()
    while True:
        over = _search(slabs, "O", q[:2], None, frozenset(banned))
        if over is None and thin is not None:  # every other way is closed
            return _thin_answer(slabs, thin, answer)
        if over is None:
            return answer(CAGE)
        under, broken = _chain_along(slabs, "U", q, over)
        if under is not None:
            escape = _escape_path(slabs, q, under, "U")
            if escape is not None:
                return answer(ESCAPE, escape)
        if thin is not None:  # the exact escape may translate through a passage elsewhere
            steps = _slice_search(slabs, q)
            escape = None if steps is None else _slice_path(slabs, q, steps)
            if escape is not None:
                return answer(ESCAPE, escape)
        leaves = [leaf for leaf, _ in over]
        near = leaves[max(broken - 1, 0) : broken + 2]
        if thin is None and max(leaf[1] for leaf in near) + _THIN_LEVELS >= slabs.floor:
            chain, _ = _chain_along(slabs, "T", q, over)
            thin = None if chain is None else _escape_path(slabs, q, chain, "T")
            if thin is not None and broken > 0:  # marginal proven: now seek other ways
                banned.update(over[max(broken - 1, 1) : broken + 2])
                continue
        if thin is not None:  # a few rounds more for an exact escape
            rounds_left -= 1
            if rounds_left < 0:
                return _thin_answer(slabs, thin, answer)
        coarse = sorted({leaf for leaf in near if not slabs.at_floor(leaf[1])})
        if not coarse:  # the break is at the floor: any coarse slab of the path
            coarse = sorted({leaf for leaf in leaves if not slabs.at_floor(leaf[1])})
        if not coarse:
            # an escape for fingers thinner by c·δ (every O slab at the floor); a few finer
            # slabs at the break may still find the exact one
            coarse = sorted({leaf for leaf in near if leaf[1] < slabs.floor + _BEYOND_FLOOR})
            if not coarse and thin is not None:
                return _thin_answer(slabs, thin, answer)
            if not coarse:
                return answer(MARGINAL, gap_mm=min(slabs.gap_bound(leaf[1]) for leaf in leaves))
        for leaf in coarse:
            slabs.split(leaf)
        slabs.start = slabs.position(q[2])


def _chain_along(slabs: _Slabs, kind: str, q: np.ndarray, over: list) -> tuple[list | None, int]:
    """Follow the O path with U (or T) components: from q's, through the components of each
    next node's leaf that overlap the current ones (in an area) and meet its O component.
    Returns (a chain to the outer component, -1) or (None, index of the first node the
    chain does not reach)."""
    leaf, _ = over[0]
    parts, _ = slabs.parts(kind, leaf)
    point = shapely.Point(q[:2])
    current = {(leaf, n): None for n, p in enumerate(parts) if p.contains(point)}
    if not current:
        return None, 0
    chain = dict(current)
    for j in range(1, len(over)):
        leaf, comp = over[j]
        o_part = slabs.parts("O", leaf)[0][comp]
        parts, _ = slabs.parts(kind, leaf)
        reached = {}
        for node in current:
            for n in _edges(slabs, kind, node[0], leaf)[node[1]]:
                if (leaf, n) not in reached and o_part.intersects(parts[n]):
                    reached[(leaf, n)] = node
        if not reached:
            return None, j
        for node, before in reached.items():  # the first way to a node stays: no cycles
            chain.setdefault(node, before)
        current = reached
    outer = slabs.parts(kind, over[-1][0])[1]
    end = (over[-1][0], outer)
    if end not in current:
        return None, len(over) - 1
    path = []
    while end is not None:
        path.append(end)
        end = chain[end]
    return path[::-1], -1
