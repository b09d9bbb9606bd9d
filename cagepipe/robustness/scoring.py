"""Scoring of an executed grasp on the TRUE object, and the criteria of each method.

Caging methods, scored by the certifier on the true polygon (`TrueCages.score`):
``collision_free`` (every finger disc clears the exact polygon: exact clearance > 0),
``caged`` (`caging.certify.certify` proves a cage for the component holding the executed
configuration at the planned width; a proven escape or an undecided answer is not caged; the
answer is kept as ``true_proof``), ``squeeze_held`` (closing the hand from that proven
component, followed on the fine maps by `squeeze.certified_squeeze`, holds the object).
Antipodal: ``collision_free``, ``contacts``, ``friction_cone``. ``planned``: a plan was made
on the perceived polygon. A trial succeeds when every criterion of its method holds. Physics
(`score_physics`): a MuJoCo pick of the true object from the executed configuration (straight
descent, squeeze, lift, hold) lifts and holds it.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from cagepipe.arm.pick_path import straight_pick
from cagepipe.caging import certify as cert
from cagepipe.caging.cspace import Grid
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.maps import HandMaps
from cagepipe.grasp.squeeze import HELD, certified_squeeze
from cagepipe.physics.outcome import PhysicsOutcome
from cagepipe.physics.pick import PhysicsSettings, run_pick
from cagepipe.physics.scene import HandModel

METHODS = (
    "caging_optimal",
    "caging_random",
    "caging_square",
    "antipodal",
    "caging_robust",
    "caging_wide",
    "caging_chance",
)
GEOMETRIC_METHODS = METHODS[:5]
"""Methods with a geometric score (caging_wide and caging_chance rely on the squeeze pulling
the object in: only physics can judge them)."""
SCORINGS = ("geometric", "physics")
CAGING_CRITERIA = ("planned", "collision_free", "caged", "squeeze_held")
ANTIPODAL_CRITERIA = ("planned", "collision_free", "contacts", "friction_cone")
CRITERIA = ("planned", "collision_free", "caged", "squeeze_held", "contacts", "friction_cone")
SECOND_PASS_ROUNDS = 64
"""Leak rounds of the certifier's second pass when the first is undecided (as the planner's)."""


def criteria_of(method: str) -> tuple[str, ...]:
    """The scoring criteria of `method` (all must hold for a success)."""
    return ANTIPODAL_CRITERIA if method == "antipodal" else CAGING_CRITERIA


@dataclass(frozen=True)
class CagingScore:
    """Caging criteria of one executed configuration on the true object.

    Attributes
    ----------
    collision_free, caged, squeeze_held : bool
    region_boxes : int
        Boxes (mixed sizes) of the proven component (0 unless caged).
    reason : str
        Why a criterion failed ("" when all hold).
    clearance_mm : float
        Exact clearance of the executed configuration (mm; ≤ 0: a finger overlaps the object).
    proof : str or None
        The certifier's answer on the true polygon (cage, escape, undecided; None: collides).
    squeeze : str or None
        The certified squeeze's outcome from the proven component (None unless caged).
    score_ms : float
        Time spent scoring (certification and squeeze).
    """

    collision_free: bool
    caged: bool
    squeeze_held: bool
    region_boxes: int
    reason: str
    clearance_mm: float = float("nan")
    proof: str | None = None
    squeeze: str | None = None
    score_ms: float = 0.0


def true_maps(
    truth: Polygon, hand: Hand, *, grid: Grid, width_step_mm: float, n_b: int
) -> HandMaps:
    """The frame and widths of the true object's maps for `hand` (grid centred on the true
    polygon's centroid, the hand's widths `width_step_mm` apart, as the planner's), without
    the coarse caging tests: the certifier and the certified squeeze need none."""
    centre = np.array(truth.geometry.centroid.coords[0], dtype=np.float64)
    widths = hand.widths(width_step_mm)
    return HandMaps(truth, centre, hand, grid, n_b, False, 3, widths, ())


class TrueCages:
    """The geometric score of executed configurations of one hand on one true object.

    Proven cages whose certified squeeze held are kept per width: a configuration in one of
    their boxes is caged and held without a new certification (the cage proof covers every
    configuration of the component's boxes, and a squeeze held for them all holds it too).
    """

    def __init__(self, maps: HandMaps, refinement: cert.Refinement | None = None) -> None:
        self.maps = maps
        self.refinement = cert.Refinement() if refinement is None else refinement
        self._held: dict[int, list[tuple[cert.Region, int]]] = {}

    def score(self, width_index: int, q_table: np.ndarray) -> CagingScore:
        """Score configuration `q_table` = (x_mm, y_mm, θ_rad) of the hand at width index
        `width_index`, table frame (the true object on the table)."""
        t0 = time.perf_counter()
        maps, k = self.maps, int(width_index)
        width = float(maps.widths_mm[k])
        formation = maps.formation(k)
        q = np.asarray(q_table, dtype=np.float64) - [*maps.centre_mm, 0.0]
        gap = float(cert.workspace_gap_mm(maps.local_polygon, formation, q))

        def done(caged, held, boxes, reason, proof, squeeze=None):
            ms = (time.perf_counter() - t0) * 1e3
            return CagingScore(gap > 0, caged, held, boxes, reason, gap, proof, squeeze, ms)

        if gap <= 0:
            return done(False, False, 0, f"fingers collide with the true object "
                        f"({-gap:.2f} mm deep) at w = {width:g} mm", None)  # fmt: skip
        for region, boxes in self._held.get(k, []):
            if _contains(region, q):
                return done(True, True, boxes, "", cert.CAGE, HELD)
        answer = self._certify(formation, q)
        if answer.proof == cert.ESCAPE:
            e = answer.escape
            return done(False, False, 0, f"the true object escapes at w = {width:g} mm "
                        f"(narrowest gap {e.narrowest_gap_mm:.3f} mm)", cert.ESCAPE)  # fmt: skip
        if answer.proof != cert.CAGE:
            lv = answer.level
            return done(False, False, 0, f"no cage proven on the true object at w = {width:g} mm "
                        f"(undecided at {lv.cell_mm:.3g} mm / {np.degrees(lv.dtheta_rad):.3g}°)",
                        answer.proof)  # fmt: skip
        boxes = len(answer.region.boxes)
        sq = certified_squeeze(maps, k, answer.region, refinement=self.refinement)
        if sq.outcome != HELD:
            reason = f"squeeze on the true object: {sq.outcome} at w = {sq.end_width_mm:g} mm"
            return done(True, False, boxes, reason, cert.CAGE, sq.outcome)
        self._held.setdefault(k, []).append((answer.region, boxes))
        return done(True, True, boxes, "", cert.CAGE, HELD)

    def _certify(self, formation, q: np.ndarray) -> cert.Certificate:
        """The certifier's answer for q; an undecided one gets a second pass with more leak
        rounds, as the planner gives its candidates."""
        polygon, grid = self.maps.local_polygon, self.maps.grid
        answer = cert.certify(polygon, formation, q, grid=grid, refinement=self.refinement)
        rounds = max(SECOND_PASS_ROUNDS, self.refinement.max_rounds)
        if answer.proof != cert.UNDECIDED or answer.blocked_clearance_mm is not None:
            return answer
        patient = dataclasses.replace(self.refinement, max_rounds=rounds)
        return cert.certify(polygon, formation, q, grid=grid, refinement=patient)


def _contains(region: cert.Region, q: np.ndarray) -> bool:
    """Whether configuration q (x_mm, y_mm, θ_rad) lies in a (closed) box of `region`."""
    lo, hi = region.partition.extents(region.boxes)
    theta = lo[:, 2] + np.mod(q[2] - lo[:, 2], 2 * np.pi)
    inside = np.all((lo[:, :2] <= q[:2]) & (q[:2] <= hi[:, :2]), axis=1) & (theta <= hi[:, 2])
    return bool(inside.any())


def score_caging(
    truth_maps: HandMaps, width_index: int, q_table: np.ndarray, *,
    refinement: cert.Refinement | None = None,
) -> CagingScore:  # fmt: skip
    """`TrueCages(truth_maps, refinement).score(width_index, q_table)` (one configuration)."""
    return TrueCages(truth_maps, refinement).score(width_index, q_table)


def score_physics(
    truth: Polygon,
    hand: HandModel,
    q_table: np.ndarray,
    pregrasp_width_mm: float,
    grasp_width_mm: float,
    settings: PhysicsSettings,
) -> PhysicsOutcome:
    """A physics pick of the true object (table frame) with the hand descending at
    `q_table` = (x_mm, y_mm, θ_rad) open to `pregrasp_width_mm`, squeezing towards
    `grasp_width_mm` (force-limited, with the settings' overtravel), lifting and holding."""
    x, y, theta = (float(v) for v in q_table)
    path = straight_pick(x, y, theta, pregrasp_width_mm=pregrasp_width_mm,
                         grasp_width_mm=grasp_width_mm, hold_s=settings.hold_s)  # fmt: skip
    return run_pick(truth, hand, path, (x, y, theta, pregrasp_width_mm), settings).outcome
