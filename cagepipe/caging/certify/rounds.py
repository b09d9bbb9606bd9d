"""The certifier's rounds: search the non-wall component from q, prove a cage or an escape,
else split the uncertain boxes along the leak and search again (`certify`).

At each level the certifier searches from q0's box, first through the fewest uncertain boxes,
then outermost first:

1. the 26-connected component of non-wall boxes (a continuous path can cross a box edge or
   corner). If it is exhausted without a far box, every collision-free path from q0 stays in
   it: **cage** proven; its certainly-free boxes give the certified region volume.
2. Otherwise the chain of boxes that reached the far box is turned into an exact path
   (`exact_escape`): **escape** proven, with the narrowest gap and where it is. Once the leak
   runs through finest-level boxes, up to `Refinement.escape_chains` chains are tried:
   passages narrower than the boxes' margins ρ are proven this way.
3. Otherwise the uncertain boxes along the leak are split (next level) and the search runs
   again; when the leak runs through floor boxes only and no exact path is found, or after
   `Refinement.max_rounds` rounds, the answer is **undecided**, with the level reached
   (with δ: **marginal** when an exact path for fingers thinner by c·δ runs through one of
   the last leaks, or at the floor, where the leak's gap bound proves it).
   The first rounds search the whole component again; later ones go on with the search kept
   from the round before (only what the splits changed is searched again, `sweep.Sweep`) and
   split several leaks each (1, 2, 4, ... up to 64), so that leaks closing only at the floor,
   one after another, are decided within the rounds.
"""

from __future__ import annotations

import time

import numpy as np

from cagepipe.caging.certify.answers import (
    CAGE,
    ESCAPE,
    MARGINAL,
    MARGINAL_FACTOR,
    SLAB_DELTA_MM,
    UNDECIDED,
    Certificate,
    CertifyError,
    Refinement,
    Region,
)
from cagepipe.caging.certify.exact_escape import exact_escape, thin_escape
from cagepipe.caging.certify.field import box_gaps, geometry
from cagepipe.caging.certify.levels import FREE, UNCERTAIN
from cagepipe.caging.certify.partition import CAPPED, EXHAUSTED, REACHED_FAR, Partition, Search
from cagepipe.caging.certify.slabs import certify_slabs
from cagepipe.caging.certify.sweep import Sweep
from cagepipe.caging.cspace import Grid
from cagepipe.caging.escape import clearance, confirm_path
from cagepipe.caging.regions import CageResult
from cagepipe.geometry.formation import Formation
from cagepipe.geometry.polygon import Polygon

_FRESH_ROUNDS = 4  # rounds that search the whole component again (cheaper while it is small)
_LEAKS_PER_ROUND = 64  # at most, leaks split together in a later round (1, 2, 4, ...)


def certify(
    polygon: Polygon,
    formation: Formation,
    q: tuple[float, float, float] | np.ndarray,
    *,
    grid: Grid | None = None,
    refinement: Refinement | None = None,
) -> Certificate:
    """Prove that configuration q = (x_mm, y_mm, θ_rad) of `formation` cages `polygon`, or
    that it escapes, refining `grid` (default the paper's) level by level.

    Parameters
    ----------
    polygon : Polygon
        The object, in the frame of q (mm).
    formation : Formation
    q : (3,) float
        A collision-free configuration (CertifyError otherwise).
    grid : Grid, optional
        The coarse grid whose boxes the levels subdivide (Grid() by default).
    refinement : Refinement, optional

    Returns
    -------
    Certificate
        A cage proven with no certainly-free box yet is refined further, while levels remain,
        so that its certified volume and margins are positive where they can be.
    """
    t0 = time.perf_counter()
    grid = Grid() if grid is None else grid
    refinement = Refinement() if refinement is None else refinement
    geom = geometry(polygon, formation)
    q = np.asarray(q, dtype=np.float64)
    if q.shape != (3,) or not np.all(np.isfinite(q)):
        raise CertifyError(f"configuration must be 3 finite numbers (x_mm, y_mm, θ_rad), got {q}")
    gap = clearance(geom.segments, geom.offsets, geom.finger_radius_mm, *q)
    if gap <= 0:
        raise CertifyError(
            f"configuration {q.tolist()} collides with the polygon (clearance {gap:.4f} mm); "
            f"only a collision-free configuration can be certified"
        )
    levels = refinement.levels(grid, geom.offsets)
    part = Partition(geom, grid, levels[0], levels[-1], refinement.delta_mm)
    proof, region, escape = _decide(part, q, refinement)
    elapsed = (time.perf_counter() - t0) * 1e3
    blocked = part.blocked_mm if proof == UNDECIDED else None
    gap = part.marginal_gap_mm if proof == MARGINAL else None
    return Certificate(
        proof, part.resolution, region, escape, elapsed, blocked, refinement.delta_mm, gap
    )


def _decide(part: Partition, q: np.ndarray, refinement: Refinement):
    """Refine the partition along the leaks of the non-wall component until q is proven
    caged or escaping, or the leak runs through finest-level boxes only.

    The first `_FRESH_ROUNDS` rounds search the whole component again and split one leak
    (`_fresh_round`); the later ones go on with a search kept from round to round and split
    several leaks each (`_kept_round`)."""
    sweep = None
    for n_round in range(refinement.max_rounds):
        if n_round < _FRESH_ROUNDS:
            answer = _fresh_round(part, q, refinement)
        else:
            sweep = Sweep(part, q, refinement.max_boxes) if sweep is None else sweep
            answer = _kept_round(part, q, sweep, n_round - _FRESH_ROUNDS, refinement)
        if answer is not None:
            return _thin_path(part, q) if answer[0] == UNDECIDED else answer
    return _thin_path(part, q)


def _fresh_round(part: Partition, q: np.ndarray, refinement: Refinement) -> tuple | None:
    """Search the non-wall component from q; a cage when it is exhausted, else the leak's
    exact escape or its split (None: go on)."""
    cap = refinement.max_boxes
    walls = part.search(part.owner(q)[None, :], connect26=True, cap=cap, weighted=True)
    if walls.outcome == EXHAUSTED and len(walls.boxes):
        return CAGE, _polish(part, q, walls, refinement), None
    if walls.outcome != REACHED_FAR:
        return UNDECIDED, None, None
    leak = walls.boxes[walls.chain()]
    coarse = np.any((leak[:, 4] == UNCERTAIN) & (leak[:, 0] < part.finest))
    attempts = 1 if coarse else refinement.escape_chains
    escape = exact_escape(part, q, walls, attempts=attempts, cap=cap, current=True)
    if escape is not None:
        return ESCAPE, None, escape
    part.remember_leak(leak)
    if coarse and _thin_escape(part, leak):
        return MARGINAL, None, None
    if part.mark(leak, reach=refinement.leak_reach) == 0:
        if not coarse:
            return _at_floor(part, leak)
        # the window budget is spent: the last chance is an exact path
        escape = exact_escape(part, q, walls, attempts=refinement.escape_chains, cap=cap)
        return (UNDECIDED, None, None) if escape is None else (ESCAPE, None, escape)
    return None


def _kept_round(
    part: Partition, q: np.ndarray, sweep: Sweep, k: int, refinement: Refinement
) -> tuple | None:
    """Go on with the kept search (`Sweep`): each leak found is cut out (the uncertain
    boxes around its last splittable box taken out of the search) and the search goes on
    for another, up to 2^k leaks (at most `_LEAKS_PER_ROUND`); then they are all split and
    the search is refreshed. The first leak is tried for an exact escape. A cage when the
    search is exhausted without a leak (None: go on)."""
    cap = refinement.max_boxes
    leaks: list[np.ndarray] = []
    most = min(2**k, _LEAKS_PER_ROUND)
    while len(leaks) < most:
        walls = sweep.run()
        if walls.outcome != REACHED_FAR:
            break
        leak = walls.boxes[walls.chain()]
        splittable = leak[(leak[:, 4] == UNCERTAIN) & (leak[:, 0] < part.finest)]
        if not len(splittable):  # through floor boxes only: an exact escape or nothing
            # the kept search finds the next chains (with leaks cut out before this one, they
            # are put back once it is exhausted: then every way out crosses boxes left out)
            escape = exact_escape(part, q, walls, attempts=refinement.escape_chains, cap=cap,
                                   current=True, sweep=sweep, blocked=not leaks)  # fmt: skip
            return _at_floor(part, leak) if escape is None else (ESCAPE, None, escape)
        if not leaks or _thin_escape(part, leak):
            escape = exact_escape(part, q, walls, attempts=1, cap=cap, current=True)
            if escape is not None:
                return ESCAPE, None, escape
            if _thin_escape(part, leak):
                return MARGINAL, None, None
        part.remember_leak(leak)
        leaks.append(leak)
        if len(leaks) < most:  # the way out: the uncertain boxes around its last box
            sweep.cut(part.around(splittable[-1:], reach=refinement.leak_reach))
    if walls.outcome == CAPPED:
        return UNDECIDED, None, None
    if not leaks:
        if sweep.empty:
            return UNDECIDED, None, None
        return CAGE, _polish(part, q, sweep.component(), refinement), None
    if part.mark(np.concatenate(leaks), reach=refinement.leak_reach) == 0:
        # the window budget is spent: the last chance is an exact path
        escape = exact_escape(part, q, walls, attempts=refinement.escape_chains, cap=cap)
        return (UNDECIDED, None, None) if escape is None else (ESCAPE, None, escape)
    sweep.refresh()
    return None


def _at_floor(part: Partition, leak: np.ndarray) -> tuple:
    """The answer for a leak (N, 5: boxes from q's to a far one) through floor boxes only
    with no exact escape: UNDECIDED without δ; with δ, MARGINAL (`answers.MARGINAL_FACTOR`:
    its gap bound is above -c·δ)."""
    if part.delta_mm == 0:
        return UNDECIDED, None, None
    if not _thin_escape(part, leak):
        raise AssertionError(f"a floor leak's gap bound {part.marginal_gap_mm} mm is ≤ -c·δ")
    return MARGINAL, None, None


def _thin_path(part: Partition, q: np.ndarray) -> tuple:
    """The answer when the rounds stop undecided (a box budget or the rounds spent): with
    δ, an exact path for fingers thinner by c·δ through one of the last leaks
    (`Partition.recent_leaks`, newest first; `exact_escape.thin_escape`) proves it MARGINAL,
    with the narrowest true-finger gap met along it, in (-c·δ, 0]; ESCAPE when the same path
    is confirmed for the true fingers too (`escape.confirm_path`); else UNDECIDED."""
    if part.delta_mm == 0:
        return UNDECIDED, None, None
    g = part.geom
    for leak in reversed(part.recent_leaks):
        path = thin_escape(part, q, leak, MARGINAL_FACTOR * part.delta_mm)
        if path is None:
            continue
        if path.narrowest_gap_mm > 0:
            true = confirm_path(g.segments, g.offsets, g.finger_radius_mm, g.reach_mm,
                                path.configurations)  # fmt: skip
            if true is not None:
                return ESCAPE, None, true
        part.marginal_gap_mm = min(path.narrowest_gap_mm, 0.0)
        return MARGINAL, None, None
    return UNDECIDED, None, None


def _thin_escape(part: Partition, leak: np.ndarray) -> bool:
    """With δ: whether the leak (N, 5) is an escape for fingers thinner by at most c·δ. Its
    boxes hold a path from q to a far box; the true fingers' gap anywhere in box n is at
    least min_k (gap of finger k at its centre − ρ_k), so the least of these over the boxes
    (kept in `part.marginal_gap_mm`, mm) bounds the overlap along that path."""
    if part.delta_mm == 0:
        return False
    g = part.geom
    lo, hi = part.extents(leak)
    rho = part.rho[leak[:, 0]]
    gap = float(box_gaps(g.segments, g.offsets, g.finger_radius_mm, rho, 0.5 * (lo + hi)).min())
    part.marginal_gap_mm = gap
    return gap > -MARGINAL_FACTOR * part.delta_mm


def _polish(part: Partition, q: np.ndarray, walls: Search, refinement: Refinement) -> Region:
    """Refine a proven cage's component (it stays enclosed: its refinement only drops boxes)
    so that its certainly-free boxes, volume and margins grow, within the box budget."""
    best = walls
    for _ in range(refinement.polish_levels):
        if len(best.boxes) * 8 > refinement.polish_boxes:
            break
        if part.mark(best.boxes, reach=0) == 0:
            break
        again = part.search(part.owner(q)[None, :], connect26=True, cap=refinement.max_boxes)
        if again.outcome != EXHAUSTED or not len(again.boxes):
            break
        best = again
    boxes = best.boxes
    return Region(part, boxes[:, :4], boxes[:, 4] == FREE)


def certify_verdict(
    polygon: Polygon,
    formation: Formation,
    result: CageResult,
    *,
    refinement: Refinement | None = None,
) -> dict:
    """The fields `cagepipe cage --certify` adds to a caging verdict: the largest region of
    `result`, seeded at its optimal configuration, certified (Certificate.to_json); "proof"
    is null when the coarse test found no region with a collision-free configuration. With
    `refinement.method` "slabs" the θ-slab certifier decides it (no region volume)."""
    from cagepipe.caging.clearance import optimal_configuration

    empty = {
        "proof": None,
        "certified_resolution_mm": None,
        "certified_resolution_deg": None,
        "certified_region_volume_mm2_rad": 0.0,
    }
    if not len(result.regions):
        return empty
    flat, region = result.region_boxes()
    seed = optimal_configuration(flat[region == 1], result.grid, formation, polygon)
    if seed.exact_clearance_mm <= 0:
        return empty
    q = np.array([seed.x_mm, seed.y_mm, seed.theta_rad])
    if refinement is not None and refinement.method == "slabs":
        delta = SLAB_DELTA_MM if refinement.delta_mm is None else refinement.delta_mm
        return {**empty, **certify_slabs(polygon, formation, q, delta_mm=delta).to_json()}
    return certify(polygon, formation, q, grid=result.grid, refinement=refinement).to_json()
