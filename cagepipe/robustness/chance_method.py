"""The caging_chance method of the robustness experiment (`grasp.chance` on what is seen).

It plans on the perceived polygon (the true one in the oracle and pose conditions, with a
bound of 0: the sampler's floor) over perception's error bound, drawn by the sampler of the
outline's method (`sensing.outline_samples.sampler_for`; in the combined condition the
samples also carry the condition's control error, the arm's known accuracy), with the proven
cages of the optimal certified plan as candidates. The hand descends at the chosen pre-grasp opening
and squeezes to its minimum width (force-limited). For the calibration table the chosen
pre-grasp is picked in physics even when the plan is refused (`observed_success`), so that
every predicted probability is set against an observed outcome.
"""

from __future__ import annotations

import numpy as np

from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.chance import ChanceOptions, ChancePlan, plan_chance
from cagepipe.grasp.chance_file import certified_pregrasps
from cagepipe.grasp.plan import PLANNED, Plan
from cagepipe.physics.pick import PhysicsSettings
from cagepipe.physics.scene import HandModel
from cagepipe.robustness.scoring import score_physics
from cagepipe.sensing.outline_samples import SamplerSettings, sampler_for

METHOD = "caging_chance"
CONTROLLED = "caging_chance (control error)"
"""Key of the method's plan for the combined condition, whose samples carry its control error."""
COLUMNS = ("chance_success", "chance_low", "chance_high", "chance_kind", "observed_success",
           "chance_physics_held", "chance_physics_picks")  # fmt: skip
"""Trial-table columns of the method (null for the other methods): the estimate, its interval,
the candidate's kind, the executed outcome, the MuJoCo check's held and simulated picks."""


def plan_method(
    polygon: Polygon,
    bound_mm: float,
    height_mm: float,
    hand: Hand,
    optimal: Plan | str,
    options: ChanceOptions,
    outline_method: str | None = None,
    sampler: SamplerSettings | None = None,
) -> ChancePlan:
    """The chance plan on `polygon` with error bound `bound_mm` (0 when NaN: one frame), its
    MuJoCo check with an object `height_mm` tall; `sampler`: the outline sampler's settings
    (None: those of the outline's `outline_method`, `outline_samples.sampler_for`)."""
    pregrasps = certified_pregrasps(optimal)
    if not isinstance(optimal, str) and optimal.verdict == PLANNED:
        pregrasps = np.vstack([np.r_[optimal.pregrasp_mm_rad(), optimal.pregrasp_width_mm],
                               pregrasps])  # fmt: skip
    bound = float(bound_mm) if np.isfinite(bound_mm) else 0.0
    physics = PhysicsSettings(object_height_mm=float(height_mm))
    return plan_chance(polygon, hand, bound_mm=bound, certified_pregrasps=pregrasps,
                       options=options, sampler=sampler or sampler_for(outline_method),
                       physics=physics)  # fmt: skip


def observed_success(
    chance: ChancePlan,
    truth: Polygon,
    model: HandModel,
    error: np.ndarray,
    hand: Hand,
    settings: PhysicsSettings,
) -> bool:
    """Whether the chance plan's pre-grasp, executed with `error`, lifts and holds the true
    object in physics (whether or not the plan was accepted)."""
    x, y, theta, width = chance.pregrasp
    q = np.array([x, y, theta]) + error
    outcome = score_physics(truth, model, q, width, hand.width_min_mm, settings)
    return bool(outcome.lifted and outcome.held)


def columns(chance: ChancePlan | None, observed: bool | None) -> dict:
    """The method's trial-table columns."""
    if chance is None:
        return dict.fromkeys(COLUMNS)
    low, high = chance.interval
    return {
        "chance_success": chance.success,
        "chance_low": low,
        "chance_high": high,
        "chance_kind": chance.kind,
        "observed_success": observed,
        "chance_physics_held": chance.physics_held,
        "chance_physics_picks": chance.physics_picks,
    }
