"""The opening of the caging_wide method: the widest the hand may descend at, checked.

caging_wide descends at the optimal plan's configuration with the hand opened wider than the
certified pre-grasp width, relying on the squeeze to pull the object in. The opening is the
widest w in [pre-grasp width, hand maximum] from which closing to the pre-grasp width sweeps
no finger disc across the perceived polygon: every finger centre moves on a straight segment
as the width changes (the fingers sit at (±w/2, ±h/2), h fixed or h = w), so the sweep of
finger k from w down to the pre-grasp width is a segment, and it is clear when the exact
distance from that segment to the polygon exceeds the finger radius. The distance shrinks as
w grows, so the widest clear opening is found by bisection; the opening returned is clear
(exact clearance > 0, the margin the other caging methods ask of a pre-grasp). The descent at
that opening is clear, and so is the closing down to the certified cage.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from cagepipe.errors import PlanError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon

HAND_MAXIMUM = "hand maximum"
POLYGON = "perceived polygon"
_TOLERANCE_MM = 1e-3


@dataclass(frozen=True)
class Opening:
    """The checked opening of a wide descent.

    Attributes
    ----------
    width_mm : float
        Open width the hand descends at (mm).
    limited_by : str
        HAND_MAXIMUM (the whole range is clear) or POLYGON (a wider opening would sweep a
        finger across the perceived polygon).
    clearance_mm : float
        Exact distance from the fingers' sweeps to the polygon minus the finger radius (mm, > 0).
    """

    width_mm: float
    limited_by: str
    clearance_mm: float


def sweep_clearance(
    polygon: Polygon, hand: Hand, q_mm_rad: np.ndarray, from_mm: float, to_mm: float
) -> float:
    """Exact clearance (mm) of the fingers' sweeps when the hand at configuration
    `q_mm_rad` = (x_mm, y_mm, θ_rad) (polygon frame) changes width from `from_mm` to `to_mm`:
    min over fingers of (distance from the finger centre's segment to the polygon) − r_f."""
    q = np.asarray(q_mm_rad, dtype=np.float64)
    a = hand.formation(from_mm).fingers_at(q)
    b = hand.formation(to_mm).fingers_at(q)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    if from_mm == to_mm:
        lines = shapely.points(a)
    return float(np.min(shapely.distance(polygon.geometry, lines))) - hand.finger_radius_mm


def widest_opening(
    polygon: Polygon, hand: Hand, q_mm_rad: np.ndarray, pregrasp_width_mm: float
) -> Opening:
    """The widest opening of the module docstring for the hand at `q_mm_rad` (polygon frame)
    whose certified pre-grasp width is `pregrasp_width_mm`.

    Raises
    ------
    PlanError
        When the pre-grasp width is outside the hand's range or its fingers do not clear the
        polygon (then no opening is clear).
    """
    lo, hi = float(pregrasp_width_mm), hand.width_max_mm
    if not hand.width_min_mm <= lo <= hi:
        raise PlanError(
            f"pre-grasp width {lo:g} mm is outside the hand's range {hand.width_min_mm:g}–{hi:g} mm"
        )
    start = sweep_clearance(polygon, hand, q_mm_rad, lo, lo)
    if start <= 0:
        raise PlanError(
            f"no clear opening: the fingers at the pre-grasp width {lo:g} mm overlap the "
            f"perceived polygon by {-start:.3f} mm"
        )
    full = sweep_clearance(polygon, hand, q_mm_rad, lo, hi)
    if full > 0:
        return Opening(hi, HAND_MAXIMUM, full)
    clear, blocked, gap = lo, hi, start
    while blocked - clear > _TOLERANCE_MM:
        mid = 0.5 * (clear + blocked)
        g = sweep_clearance(polygon, hand, q_mm_rad, lo, mid)
        if g > 0:
            clear, gap = mid, g
        else:
            blocked = mid
    return Opening(clear, POLYGON, gap)
