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
early (its path is checked densely for those fingers). Then other ways are sought for the
exact escape, a few rounds more: the O search with each spent pinch banned (all of them
allowed again when nothing else is left), the O path's slabs split down to _ESCAPE_LEVEL,
the exact slices at the slabs' middles (a path that translates through a passage at fixed
θ, turning where two U components overlap), and the thin path pushed to positive clearance.

The slabs and their polygon sets are `slab_sets`; the exact paths through them
`slab_paths`.
"""

from __future__ import annotations

import bisect
import time
from collections import deque
from dataclasses import dataclass

import numpy as np
import shapely

from cagepipe.caging.certify.answers import CAGE, ESCAPE, MARGINAL, CertifyError, answer_fields
from cagepipe.caging.certify.slab_paths import (
    chain_path,
    pushed,
    slice_path,
    slice_search,
)
from cagepipe.caging.certify.slab_sets import Slabs, edges
from cagepipe.caging.escape import EscapePath, clearance
from cagepipe.geometry.formation import Formation
from cagepipe.geometry.polygon import Polygon

_THIN_LEVELS = 2  # a thin chain is sought once the break is this near the floor
_ESCAPE_ROUNDS = 12  # rounds more for an exact escape once a marginal one is proven
_ESCAPE_LEVEL = 3  # once a thin escape is proven, the O path's slabs are split down to this
_BEYOND_FLOOR = 2  # levels below the floor tried for an exact escape before marginal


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
            "certified_resolution_deg": self.finest_deg,
            "certify_ms": round(self.elapsed_ms, 3),
        }
        return {**out, **answer_fields(self.delta_mm, self.marginal_gap_mm, self.escape)}


def _over_path(slabs: Slabs, q: np.ndarray, banned: frozenset = frozenset()) -> list | None:
    """Breadth-first search over O nodes (leaf, component) from the component holding q in
    its slab to an outer one, through components of adjacent slabs that meet and around the
    `banned` nodes; returns the path of nodes or None."""
    q_leaf = slabs.leaves[slabs.start]
    parts, _ = slabs.parts("O", q_leaf)
    point = shapely.Point(q[:2])
    first = next((n for n, p in enumerate(parts) if p.contains(point)), None)
    if first is None:
        return None
    start = (q_leaf, first)
    parent = {start: None}
    queue = deque([start])
    while queue:
        node = queue.popleft()
        leaf, comp = node
        if comp == slabs.parts("O", leaf)[1]:
            path = []
            while node is not None:
                path.append(node)
                node = parent[node]
            return path[::-1]
        here = bisect.bisect_left(slabs.leaves, leaf)
        for step in (-1, 1):
            other = slabs.leaves[(here + step) % len(slabs.leaves)]
            for n in edges(slabs, "O", leaf, other)[comp]:
                if (other, n) not in parent and (other, n) not in banned:
                    parent[(other, n)] = node
                    queue.append((other, n))
    return None


def _thin_answer(slabs: Slabs, thin: EscapePath, answer) -> SlabCertificate:
    """MARGINAL with the true fingers' narrowest gap along the thin path, unless the path
    pushed to the true fingers is an exact escape (`slab_paths.pushed`): then ESCAPE."""
    true = pushed(slabs, thin)
    if true is not None:
        return answer(ESCAPE, true)
    return answer(MARGINAL, gap_mm=min(thin.narrowest_gap_mm, 0.0))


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
    slabs = Slabs(polygon, formation, float(delta_mm), float(q[2]))
    gap = clearance(slabs.segments, slabs.offsets, slabs.r_f, *q)
    if gap <= 0:
        raise CertifyError(
            f"configuration {q.tolist()} collides with the polygon (clearance {gap:.4f} mm); "
            f"only a collision-free configuration can be certified"
        )
    while True:  # q's slab narrow enough that q's (x, y) lies in its U set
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
        over = _over_path(slabs, q, frozenset(banned))
        if over is None and banned:  # no other way: back to the banned ones, finer
            banned.clear()
            over = _over_path(slabs, q)
        if over is None:
            return answer(CAGE)
        under, broken = _chain_along(slabs, "U", q, over)
        if under is not None:
            escape = chain_path(slabs, q, under, "U")
            if escape is not None:
                return answer(ESCAPE, escape)
        if thin is not None:  # the exact escape may translate through a passage elsewhere
            steps = slice_search(slabs, q)
            escape = None if steps is None else slice_path(slabs, q, steps)
            if escape is not None:
                return answer(ESCAPE, escape)
        leaves = [leaf for leaf, _ in over]
        near = leaves[max(broken - 1, 0) : broken + 2]
        if thin is None and max(leaf[1] for leaf in near) + _THIN_LEVELS >= slabs.floor:
            chain, _ = _chain_along(slabs, "T", q, over)
            thin = None if chain is None else chain_path(slabs, q, chain, "T")
            if thin is not None and broken > 0:  # marginal proven: now seek other ways
                banned.update(over[max(broken - 1, 1) : broken + 2])
                continue
        if thin is not None:  # a few rounds more for an exact escape
            rounds_left -= 1
            if rounds_left < 0:
                return _thin_answer(slabs, thin, answer)
        coarse = sorted({leaf for leaf in near if not slabs.at_floor(leaf[1])})
        if thin is not None:  # an exact escape may turn along the way: finer slabs there too
            coarse = sorted({*coarse, *(leaf for leaf in leaves if leaf[1] < _ESCAPE_LEVEL)})
        if not coarse:  # the break is at the floor: any coarse slab of the path
            coarse = sorted({leaf for leaf in leaves if not slabs.at_floor(leaf[1])})
        if not coarse:
            # an escape for fingers thinner by c·δ (every O slab at the floor); a few finer
            # slabs at the break may still find the exact one
            coarse = sorted({leaf for leaf in near if leaf[1] < slabs.floor + _BEYOND_FLOOR})
            if not coarse and thin is not None:
                if broken > 0 and rounds_left > 0:  # this way is spent: seek another
                    banned.update(over[max(broken - 1, 1) : broken + 2])
                    continue
                return _thin_answer(slabs, thin, answer)
            if not coarse:
                return answer(MARGINAL, gap_mm=min(slabs.gap_bound(leaf[1]) for leaf in leaves))
        for leaf in coarse:
            slabs.split(leaf)


def _chain_along(slabs: Slabs, kind: str, q: np.ndarray, over: list) -> tuple[list | None, int]:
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
            for n in edges(slabs, kind, node[0], leaf)[node[1]]:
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
