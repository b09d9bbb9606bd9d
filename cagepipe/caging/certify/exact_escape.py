"""Exact escape paths through a chain of boxes found by the search.

The chain of boxes that reached a far box is turned into an exact path
(`caging.escape.exact_chain`): a free configuration is sought in each uncertain box by
maximising the exact clearance, and consecutive ones are joined by segments checked densely on
the exact polygon (each step moves every finger by at most half the current clearance, so the
continuous path is free). A box where no free configuration is found is left out (taken as a
wall for the escape search only, never for the cage proof) and another chain is sought.
"""

from __future__ import annotations

import numpy as np

from cagepipe.caging.certify.levels import FREE
from cagepipe.caging.certify.partition import EXHAUSTED, REACHED_FAR, Partition, Search
from cagepipe.caging.certify.sweep import Sweep
from cagepipe.caging.escape import EscapePath, exact_chain


def _path_to(part: Partition, search: Search, start: np.ndarray) -> tuple:
    """Polyline from `start` through the boxes to the far box: each step goes through the
    meeting patch of two consecutive (closed) boxes, θ unwrapped. Returns the points, per
    point the box it may move in (lo, hi: (P, 3)) while staying on the boxes' chain, whether
    that box lies in a certainly-free box (then every point of it is free), and the row of
    `search.boxes` a point stands for (-1 for the start and the patches)."""
    chain = search.chain()
    rows = search.boxes[chain]
    lo, hi = part.extents(rows)
    free = rows[:, 4] == FREE
    boxes = [(start, start, False, -1)]
    previous = None
    for a in range(len(lo)):
        low, high = lo[a].copy(), hi[a].copy()
        ref = start[2] if previous is None else 0.5 * (previous[0][2] + previous[1][2])
        shift = 2 * np.pi * np.round((ref - 0.5 * (low[2] + high[2])) / (2 * np.pi))
        low[2] += shift
        high[2] += shift
        if previous is not None:
            patch = (np.maximum(low, previous[0]), np.minimum(high, previous[1]))
            boxes.append((*patch, free[a] or free[a - 1], -1))
        boxes.append((low, high, free[a], int(chain[a])))
        previous = (low, high)
    blo = np.array([b[0] for b in boxes])
    bhi = np.array([b[1] for b in boxes])
    owner = np.array([b[3] for b in boxes], dtype=np.int64)
    return 0.5 * (blo + bhi), blo, bhi, np.array([b[2] for b in boxes]), owner


def exact_escape(
    part: Partition,
    q: np.ndarray,
    search: Search,
    *,
    attempts: int,
    cap: int,
    current: bool = False,
    sweep: Sweep | None = None,
    blocked: bool = True,
) -> EscapePath | None:
    """An exact escape through the chain of `search` (`escape.exact_chain`); the boxes where
    it fails are left out (taken as walls for this search only) and the non-wall search is
    run again for another chain, up to `attempts` chains. `current`: `search` is the
    weighted search from q on the partition as it is, fresh or kept (else it is run again
    when attempts > 1). With `sweep` (whose last search `search` is) the boxes are cut out
    of the kept search and it goes on, instead of a fresh search each chain (the sweep is
    of no use for the cage proof afterwards). `blocked`: an exhausted search means every way
    out crosses boxes left out (`Certificate.blocked_clearance_mm`); else (other boxes were
    cut out of the sweep) those are put back first."""
    g = part.geom
    saved, left_out = [], []
    best = -np.inf
    if attempts > 1 and not current:  # chains through the fewest uncertain boxes
        search = part.search(part.owner(q)[None, :], connect26=True, cap=cap, weighted=True)
    try:
        for attempt in range(attempts):
            points, lo, hi, free, owner = _path_to(part, search, q)
            keys = [None if o < 0 else tuple(search.boxes[o, :4]) for o in owner]
            escape, failed = exact_chain(
                g.segments, g.offsets, g.finger_radius_mm, g.reach_mm, points, lo, hi, free,
                owner, keys=keys, found=part.found if attempts > 1 else None,
                every_box=attempts > 1,
            )  # fmt: skip
            if escape is not None:
                return escape
            if attempt + 1 == attempts or not len(failed):
                return None
            # a box left out for a segment that could not be joined did hold a free one
            found = [part.found.get(tuple(search.boxes[o, :4]), (None, np.inf)) for o in failed]
            best = max(best, *(g for _, g in found))
            if sweep is None:
                saved.append(part.exclude(search.boxes[failed, :4]))
                search = part.search(part.owner(q)[None, :], connect26=True, cap=cap,
                                     weighted=True)  # fmt: skip
            else:
                left_out.append(search.boxes[failed, :4])
                sweep.cut(left_out[-1], any_status=True)
                search = sweep.run()
                if search.outcome == EXHAUSTED and not blocked:
                    # the leaks cut out before may hold a way out: only the boxes left out stay
                    sweep.put_back()
                    sweep.cut(np.concatenate(left_out), any_status=True)
                    blocked = True
                    search = sweep.run()
            if search.outcome == EXHAUSTED:
                # every way out crosses a box left out: none holds a free configuration found
                part.blocked_mm = float(best) if blocked and best <= 0 else None
                return None
            if search.outcome != REACHED_FAR:
                return None
        return None
    finally:
        for slots, old in reversed(saved):
            part.restore(slots, old)


def thin_escape(
    part: Partition, q: np.ndarray, search: Search, thinner_mm: float
) -> EscapePath | None:
    """An exact path from q through the chain of `search` for fingers thinner by
    `thinner_mm` (mm), or None when none is found (nothing proven). The path's gaps are
    given for the true fingers: above -`thinner_mm` all along it."""
    g = part.geom
    points, lo, hi, free, owner = _path_to(part, search, q)
    escape, _ = exact_chain(g.segments, g.offsets, g.finger_radius_mm - thinner_mm, g.reach_mm,
                            points, lo, hi, free, owner, every_box=False)  # fmt: skip
    if escape is None:
        return None
    gap = escape.narrowest_gap_mm - thinner_mm
    return EscapePath(escape.configurations, gap, escape.narrowest_at)
