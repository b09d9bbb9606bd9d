"""Grasp plans that hold for a whole band of shape uncertainty (beyond the paper).

Perception bounds its boundary error by b mm (`sensing.error_bound`): the true outline lies
between the perceived polygon eroded by b and dilated by b. A configuration that is
collision-free for the dilated polygon is collision-free for every outline in the band, and
if it also cages the eroded polygon it cages every outline in the band (every outline in the
band contains the eroded one, so an escape path of any of them is one of the eroded polygon).
So, over the widths in order of the eroded polygon's largest caging region on the coarse maps
(more than n_b boxes), at most `max_certified` of them:

1. of that region's box centres, the one whose fingers clear the dilated polygon by the
   largest exact gap is the pre-grasp configuration (none clear: next width);
2. the certifier (`caging.certify`) must prove that the pre-grasp cages the eroded polygon
   (escape or undecided at the floor: next width);
3. closing the hand from the proven cage must hold the eroded polygon, followed on the
   certifier's fine maps as the `plans` stage follows it (`squeeze.certified_squeeze`).

Margins, against the bound: `margin_mm` is the finger gap to the dilated polygon (how far
beyond the bound the fingers stay from the perceived outline at landing); the certified
translation and rotation margins are the smaller of the eroded cage's certified margins
(`certify.margins`) and what that gap allows (the gap, and the gap / reach as an angle). With
b = 0 this is a certified plan on the perceived polygon by largest finger gap instead of
largest certified margin.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import shapely

from cagepipe.caging.certify import (
    CAGE,
    ESCAPE,
    UNDECIDED,
    Certificate,
    Margins,
    Refinement,
    certify,
    margins,
)
from cagepipe.caging.cspace import Grid
from cagepipe.errors import PlanError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon, distance
from cagepipe.grasp.maps import HandMaps, map_hand
from cagepipe.grasp.plan import PLANNED, REJECTED
from cagepipe.grasp.plan_file import PLAN_VERSION
from cagepipe.grasp.squeeze import HELD, Squeeze, certified_squeeze
from cagepipe.options import N_B_BOXES


@dataclass(frozen=True, eq=False)
class RobustPlan:
    """A caging plan certified over the uncertainty band of ±bound_mm.

    Attributes
    ----------
    verdict : str
        PLANNED or REJECTED.
    reason : str
    bound_mm : float
        The boundary error bound planned for.
    maps : HandMaps or None
        Caging tests of the eroded polygon (None when erosion leaves nothing).
    chosen : int or None
        Width index of the pre-grasp.
    pregrasp_mm_rad : (3,) ndarray or None
        Pre-grasp (x_mm, y_mm, θ_rad), table frame.
    margin_mm : float
        Smallest finger gap to the dilated polygon at the pre-grasp (NaN when rejected).
    region_boxes : int
        Boxes of the eroded polygon's caging region holding the pre-grasp.
    grasp_width_mm : float
        Width at which the squeeze holds the eroded polygon (NaN when rejected).
    elapsed_ms : float
    squeeze : Squeeze or None
        The squeeze of the eroded polygon's region (planned only).
    polygon : Polygon, hand : Hand, grid : Grid
        What was planned for (the perceived polygon, table frame).
    certificate : Certificate or None
        The eroded polygon's proven cage (planned), or the strongest answer of the widths
        certified (rejected; None when none was certified).
    margins : Margins or None
        Certified translation (mm) and rotation (deg) margins against the bound (planned).
    certified : int
        Widths certified.
    """

    verdict: str
    reason: str
    bound_mm: float
    maps: HandMaps | None
    chosen: int | None = None
    pregrasp_mm_rad: np.ndarray | None = None
    margin_mm: float = float("nan")
    region_boxes: int = 0
    grasp_width_mm: float = float("nan")
    elapsed_ms: float = 0.0
    squeeze: Squeeze | None = None
    polygon: Polygon | None = None
    hand: Hand | None = None
    grid: Grid | None = None
    n_b: int = N_B_BOXES
    certificate: Certificate | None = None
    margins: Margins | None = None
    certified: int = 0

    def to_json(self) -> dict:
        """The plan file's content (`robust_plan_json`)."""
        return robust_plan_json(self)

    @property
    def pregrasp_width_mm(self) -> float | None:
        """Open width of the pre-grasp (mm)."""
        return None if self.chosen is None else float(self.maps.widths_mm[self.chosen])


def offset_polygon(polygon: Polygon, offset_mm: float) -> Polygon | None:
    """`polygon` grown (offset > 0, round joins) or shrunk (offset < 0) by |offset| mm; the
    largest piece when shrinking splits it, None when nothing is left."""
    if offset_mm == 0:
        return polygon
    grown = shapely.buffer(polygon.geometry, offset_mm, quad_segs=4)
    if grown.is_empty:
        return None
    if isinstance(grown, shapely.MultiPolygon):
        grown = max(grown.geoms, key=lambda g: g.area)
    return Polygon(np.asarray(grown.exterior.coords)[:-1])


def plan_robust(
    polygon: Polygon,
    hand: Hand,
    bound_mm: float,
    *,
    grid: Grid,
    width_step_mm: float = 2.0,
    n_b: int = N_B_BOXES,
    refinement: Refinement | None = None,
    max_certified: int = 8,
) -> RobustPlan:
    """Plan a caging grasp of `polygon` (table frame) that holds for every outline within
    ±`bound_mm` of it, its cage proven by the certifier (module docstring).

    Parameters
    ----------
    refinement : Refinement, optional
        The certifier's schedule (default `Refinement()`, as the `plans` stage).
    max_certified : int
        Widths certified at most before the plan is rejected.

    Raises
    ------
    PlanError
        The bound is not a finite number >= 0 (a one-frame capture has no bound).
    """
    if not (np.isfinite(bound_mm) and bound_mm >= 0):
        raise PlanError(
            f"robust planning needs a finite error bound >= 0 mm, got {bound_mm} (a capture of "
            f"one frame has no bound: record more frames)"
        )
    refinement = Refinement() if refinement is None else refinement
    t0 = time.perf_counter()
    context = {"polygon": polygon, "hand": hand, "grid": grid, "n_b": n_b}
    dilated = offset_polygon(polygon, bound_mm)
    eroded = offset_polygon(polygon, -bound_mm)
    if eroded is None:
        reason = f"the polygon vanishes when eroded by the bound {bound_mm:.2f} mm"
        return RobustPlan(REJECTED, reason, bound_mm, None, **context)
    maps = map_hand(eroded, hand, grid=grid, width_step_mm=width_step_mm, n_b=n_b)
    largest = maps.largest()
    centre = np.array([*maps.centre_mm, 0.0])
    tried, certificates, squeezes = 0, [], []
    for k in (int(k) for k in np.argsort(-largest, kind="stable")):
        if largest[k] <= n_b or len(certificates) >= max_certified:
            break
        tried += 1
        component = maps.width_map(k).component(1)
        t, i, j = np.unravel_index(component, grid.shape)
        q = np.stack(
            [
                -grid.extent_mm + (i + 0.5) * grid.cell_mm + maps.centre_mm[0],
                -grid.extent_mm + (j + 0.5) * grid.cell_mm + maps.centre_mm[1],
                t * grid.dtheta_rad,
            ],
            axis=-1,
        )
        formation = maps.formation(k)
        gap = np.min(distance(dilated, formation.fingers_at(q)), axis=-1)
        gap -= formation.finger_radius_mm
        best = int(np.argmax(gap))
        if gap[best] <= 0:
            continue
        cert = certify(
            maps.local_polygon, formation, q[best] - centre, grid=grid, refinement=refinement
        )
        certificates.append(cert)
        if cert.proof != CAGE:
            continue
        held = certified_squeeze(maps, k, cert.region, refinement=refinement)
        squeezes.append(held.outcome)
        if held.outcome != HELD:
            continue
        cage = margins(cert.region, q[best] - centre)
        rotation_deg = float(np.degrees(gap[best] / formation.reach_mm))
        band = Margins(
            min(cage.translation_mm, float(gap[best])), min(cage.rotation_deg, rotation_deg)
        )
        width = float(maps.widths_mm[k])
        reason = (
            f"certified for boundary errors up to {bound_mm:.2f} mm: caged at w = {width:g} mm "
            f"by a region of {largest[k]} boxes of the eroded polygon, cage proven at "
            f"{cert.level.cell_mm:.3g} mm / {np.degrees(cert.level.dtheta_rad):.3g}°, fingers "
            f"{gap[best]:.2f} mm clear of the dilated one, held at w = {held.end_width_mm:g} mm; "
            f"certified margins {band.translation_mm:.2f} mm and {band.rotation_deg:.1f}°"
        )
        elapsed = (time.perf_counter() - t0) * 1e3
        return RobustPlan(
            PLANNED, reason, bound_mm, maps, k, q[best], float(gap[best]), int(largest[k]),
            float(held.end_width_mm), elapsed, held, **context, certificate=cert,
            margins=band, certified=len(certificates),
        )  # fmt: skip
    reason = f"no cage certified for boundary errors up to {bound_mm:.2f} mm: " + (
        _rejection(certificates, squeezes, tried, n_b)
        if tried
        else f"the eroded polygon has no caging region of more than n_b = {n_b} boxes"
    )
    elapsed = (time.perf_counter() - t0) * 1e3
    strongest = next((c for p in (ESCAPE, UNDECIDED) for c in certificates if c.proof == p), None)
    return RobustPlan(
        REJECTED, reason, bound_mm, maps, elapsed_ms=elapsed, **context,
        certificate=strongest, certified=len(certificates),
    )  # fmt: skip


def _rejection(certificates: list[Certificate], squeezes: list[str], tried: int, n_b: int) -> str:
    """Why none of the `tried` widths gave a robust plan."""
    if not certificates:
        return (
            f"none of the {tried} widths whose eroded polygon has a caging region of more than "
            f"n_b = {n_b} boxes has a box clear of the dilated polygon"
        )
    escapes = sum(c.proof == ESCAPE for c in certificates)
    undecided = sum(c.proof == UNDECIDED for c in certificates)
    level = certificates[-1].level
    outcomes = ", ".join(f"{squeezes.count(o)} {o}" for o in dict.fromkeys(squeezes))
    return (
        f"of the {tried} widths with a caging region of more than n_b = {n_b} boxes, "
        f"{len(certificates)} had a box clear of the dilated polygon; their cages of the eroded "
        f"polygon: {escapes} proven escapes, {undecided} undecided at the floor "
        f"{level.cell_mm:.3g} mm / {np.degrees(level.dtheta_rad):.3g}°, "
        f"{len(squeezes)} proven" + (f" (squeeze on the fine maps: {outcomes})" if squeezes else "")
    )


def robust_plan_json(plan: RobustPlan) -> dict:
    """The plan file's content (the ``plan`` contract) of a robust plan, with its ``robust``
    block (bound, margin, eroded region)."""
    maps, q, sq, polygon = plan.maps, plan.pregrasp_mm_rad, plan.squeeze, plan.polygon
    planned = plan.verdict == PLANNED
    centre = maps.centre_mm if maps is not None else polygon.geometry.centroid.coords[0]
    grid = {**plan.grid.describe(), "centre_mm": [float(v) for v in centre]}
    gap = plan.bound_mm + plan.margin_mm if planned else None
    box = None if maps is None else maps.grid.cell_mm**2 * maps.grid.dtheta_rad
    return {
        "version": PLAN_VERSION,
        "verdict": plan.verdict,
        "reason": plan.reason,
        "polygon": polygon.to_json(),
        "hand": plan.hand.to_json(),
        "grid": grid,
        "n_b": plan.n_b,
        "certified": False,
        **_proof_fields(plan),
        "pregrasp": None
        if not planned
        else {
            "x_mm": float(q[0]),
            "y_mm": float(q[1]),
            "theta_rad": float(q[2] % (2 * np.pi)),
            "width_mm": plan.pregrasp_width_mm,
        },
        "clearance_mm": gap,
        "clearance_grid_mm": None,
        "clearance_exact_mm": gap,
        "grasp_width_mm": plan.grasp_width_mm if planned else None,
        "broke_at_width_mm": None,
        "components": {
            "widths_mm": [] if maps is None else maps.widths_mm.tolist(),
            "largest_boxes": [] if maps is None else maps.largest().tolist(),
            "pregrasp_regions": [] if not planned else maps.regions[plan.chosen].tolist(),
        },
        "squeeze": None
        if sq is None
        else {
            "outcome": sq.outcome,
            "end_width_mm": sq.end_width_mm,
            "widths_mm": sq.widths_mm.tolist(),
            "region_boxes": sq.region_boxes.tolist(),
            "region_volume_mm2_rad": sq.volume_mm2_rad(box).tolist(),
        },
        "robust": {
            "bound_mm": plan.bound_mm,
            "margin_mm": plan.margin_mm if planned else None,
            "eroded_region_boxes": plan.region_boxes,
        },
        "elapsed_ms": {"total": round(plan.elapsed_ms, 3)},
    }


def _proof_fields(plan: RobustPlan) -> dict:
    """The plan file's certification fields of a robust plan (margins against the bound)."""
    cert = plan.certificate
    m = plan.margins
    return {
        "proof": None if cert is None else cert.proof,
        "margin_translation_mm": None if m is None else m.translation_mm,
        "margin_rotation_deg": None if m is None else m.rotation_deg,
        "certified_resolution_mm": None if cert is None else cert.level.cell_mm,
        "certified_resolution_deg": None
        if cert is None
        else float(np.degrees(cert.level.dtheta_rad)),
    }
