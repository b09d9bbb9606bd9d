"""The methods of the robustness experiment: each one's grasp planned on what it sees.

``caging_optimal`` the one-actuator hand's certified plan (`grasp.plan.plan_grasp` with
``certify=Refinement()``: the proven cage with the largest certified margin); ``caging_random``
the same plan at a configuration drawn uniformly from the certainly-free boxes of its proven
cage; ``caging_square`` the Fig. 1(d) square hand; ``caging_robust`` the plan whose cage of the
perceived polygon eroded by the error bound is proven (`grasp.robust`); ``caging_wide`` the
optimal plan descending at the widest clear opening (`wide.widest_opening`); ``antipodal`` a
parallel-jaw antipodal grasp with the same pole fingers (`grasp.antipodal`).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from cagepipe.caging.certify import Refinement, margins, workspace_gap_mm
from cagepipe.caging.cspace import Grid
from cagepipe.errors import CagepipeError, PlanError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp import certified as certified_selection
from cagepipe.grasp.antipodal import plan_antipodal
from cagepipe.grasp.chance import ChanceOptions
from cagepipe.grasp.plan import PLANNED, Plan, plan_grasp
from cagepipe.grasp.robust import RobustPlan, plan_robust
from cagepipe.robustness import chance_method
from cagepipe.robustness.options import RobustnessOptions
from cagepipe.robustness.scoring import METHODS
from cagepipe.robustness.wide import widest_opening


@dataclass(frozen=True, eq=False)
class Seen:
    """What the methods plan on: a polygon (None: nothing perceived), its bound, the figures,
    and the object's height (perceived; mm)."""

    polygon: Polygon | None
    bound_mm: float
    reason: str
    figures: dict
    height_mm: float = 30.0


@dataclass(frozen=True, eq=False)
class PlannedGrasp:
    """One method's planned grasp: configuration, widths, hand, margin; or the refusal."""

    accepted: bool
    reason: str
    q_mm_rad: np.ndarray | None = None
    width_index: int | None = None
    pregrasp_width_mm: float = float("nan")
    grasp_width_mm: float = float("nan")
    margin_mm: float = float("nan")
    plan_ms: float = 0.0
    jaw: object = None  # the antipodal JawGrasp
    proof: str | None = None  # the certifier's answer (caging plans)
    opening_limit: str | None = None  # caging_wide: what limits its opening (`wide.Opening`)
    chance: object = None  # caging_chance: its `grasp.chance.ChancePlan`


def _proof(plan: Plan) -> str | None:
    return certified_selection.plan_fields(plan.candidates, plan.certified_pick)["proof"]


def _random_certified(plan: Plan, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """(x, y, θ) table frame drawn uniformly (by volume) from the certainly-free boxes of the
    plan's proven cage, and its combined certified margin (mm, as the plan's clearance)."""
    region = plan.certified_pick.certificate.region
    lo, hi = region.partition.extents(region.boxes[region.free])
    volume = np.prod(hi - lo, axis=1)
    k = int(rng.choice(len(volume), p=volume / volume.sum()))
    q = rng.uniform(lo[k], hi[k])
    q[2] %= 2 * np.pi
    formation = plan.maps.formation(plan.chosen)
    m = margins(region, q)
    exact = float(workspace_gap_mm(plan.maps.local_polygon, formation, q))
    margin = min(m.translation_mm, formation.reach_mm * np.radians(m.rotation_deg), exact)
    return q + np.array([*plan.maps.centre_mm, 0.0]), margin


def _caging_grasp(plan: Plan | str, hand: Hand, q: np.ndarray | None = None):
    if isinstance(plan, str):
        return PlannedGrasp(False, plan)
    ms = plan.elapsed_ms["total"]
    if plan.verdict != PLANNED:
        return PlannedGrasp(False, f"plan rejected: {plan.reason}", plan_ms=ms, proof=_proof(plan))
    k = int(plan.chosen)
    q = np.array(plan.pregrasp_mm_rad()) if q is None else q
    width = float(plan.maps.widths_mm[k])
    return PlannedGrasp(
        True, "", q, k, width, plan.squeeze.end_width_mm, plan.configuration.clearance_mm, ms,
        proof=_proof(plan),
    )  # fmt: skip


def _wide_grasp(optimal: PlannedGrasp, polygon: Polygon, hand: Hand) -> PlannedGrasp:
    """The optimal plan descending at the widest clear opening (`wide.widest_opening`)."""
    if not optimal.accepted:
        return optimal
    t0 = time.perf_counter()
    try:
        opening = widest_opening(polygon, hand, optimal.q_mm_rad, optimal.pregrasp_width_mm)
    except PlanError as exc:
        return PlannedGrasp(
            False, f"caging_wide: {exc}", plan_ms=optimal.plan_ms, proof=optimal.proof
        )
    ms = optimal.plan_ms + (time.perf_counter() - t0) * 1e3
    return dataclasses.replace(
        optimal, pregrasp_width_mm=opening.width_mm, plan_ms=ms, opening_limit=opening.limited_by
    )


def _robust_grasp(plan: RobustPlan | str) -> PlannedGrasp:
    if isinstance(plan, str):
        return PlannedGrasp(False, plan)
    proof = None if plan.certificate is None else plan.certificate.proof
    if plan.verdict != PLANNED:
        return PlannedGrasp(False, plan.reason, plan_ms=plan.elapsed_ms, proof=proof)
    m = plan.margins
    reach = plan.hand.formation(plan.pregrasp_width_mm).reach_mm
    margin = min(m.translation_mm, reach * np.radians(m.rotation_deg))
    return PlannedGrasp(
        True, "", plan.pregrasp_mm_rad, plan.chosen, plan.pregrasp_width_mm,
        plan.grasp_width_mm, margin, plan.elapsed_ms, proof=proof,
    )  # fmt: skip


def _chance_grasp(seen: Seen, hand: Hand, optimal, options: ChanceOptions) -> PlannedGrasp:
    """caging_chance (`robustness.chance_method`): accepted on its Wilson lower bound."""
    c = chance_method.plan_method(seen.polygon, seen.bound_mm, seen.height_mm, hand, optimal,
                                  options, seen.figures.get("outline_method"))  # fmt: skip
    ms = c.elapsed_ms + (0.0 if isinstance(optimal, str) else optimal.elapsed_ms["total"])
    x, y, theta, width = c.pregrasp
    reason = "" if c.accepted else c.reason
    proof = _proof(optimal) if isinstance(optimal, Plan) else None
    return PlannedGrasp(c.accepted, reason, np.array([x, y, theta]), None, width,
                        hand.width_min_mm, plan_ms=ms, proof=proof, chance=c)  # fmt: skip


def plan_methods(
    seen: Seen,
    options: RobustnessOptions,
    grid: Grid,
    rng: np.random.Generator,
    *,
    controlled: bool = False,
) -> dict[str, PlannedGrasp]:
    """Every method's grasp planned on `seen` (one capture, one polygon); with `controlled`,
    also caging_chance planned for the combined condition's control error, under
    `chance_method.CONTROLLED`."""
    hand, square, jaw = options.hand, options.square_hand, options.jaw
    if seen.polygon is None:
        return {m: PlannedGrasp(False, f"perception: {seen.reason}") for m in METHODS}
    kw = {"grid": grid, "width_step_mm": options.width_step_mm, "n_b": options.n_b}
    made: dict[str, Plan | RobustPlan | str] = {}
    for name, h in (("optimal", hand), ("square", square)):
        try:
            made[name] = plan_grasp(seen.polygon, h, **kw, certify=Refinement())
        except CagepipeError as exc:
            made[name] = f"planning: {exc}"
    if np.isfinite(seen.bound_mm):
        made["robust"] = plan_robust(
            seen.polygon, hand, seen.bound_mm, **kw, refinement=Refinement()
        )
    else:
        made["robust"] = "perception gave no error bound (fewer than two frames)"
    out = {
        "caging_optimal": _caging_grasp(made["optimal"], hand),
        "caging_square": _caging_grasp(made["square"], square),
        "caging_robust": _robust_grasp(made["robust"]),
    }
    out["caging_wide"] = _wide_grasp(out["caging_optimal"], seen.polygon, hand)
    out[chance_method.METHOD] = _chance_grasp(seen, hand, made["optimal"], options.chance)
    if controlled:
        out[chance_method.CONTROLLED] = _chance_grasp(
            seen, hand, made["optimal"], options.chance_controlled
        )
    opt = made["optimal"]
    if isinstance(opt, Plan) and opt.verdict == PLANNED:
        q, margin = _random_certified(opt, rng)
        random = _caging_grasp(opt, hand, q)
        out["caging_random"] = PlannedGrasp(**{**vars(random), "margin_mm": margin})
    else:
        out["caging_random"] = out["caging_optimal"]
    t0 = time.perf_counter()
    planned = plan_antipodal(
        seen.polygon,
        jaw,
        theta_step_deg=options.antipodal_theta_step_deg,
        offset_step_mm=options.antipodal_offset_step_mm,
    )
    ms = (time.perf_counter() - t0) * 1e3
    if planned.planned:
        g = planned.grasp
        q = np.array([g.x_mm, g.y_mm, g.theta_rad])
        margin = float(np.degrees(planned.closing.margin_rad))
        out["antipodal"] = PlannedGrasp(
            True, "", q, None, g.opening_mm, jaw.width_min_mm, margin, ms, g
        )
    else:
        out["antipodal"] = PlannedGrasp(False, planned.reason, plan_ms=ms)
    return out
