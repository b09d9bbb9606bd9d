"""MuJoCo check of the chance planner's leading candidates on outline samples.

The geometric outcome model (`grasp.outcome_model`) missed no hold of the MuJoCo pick on
2000 pairs, but it calls held some squeezes that slip in MuJoCo: the object turns between two
poles and drops in the hold (benchmarks/outcome_model_agreement.py). No static feature of
the squeeze (contacts, centroid against them, closing width) separated the two. So the
chance planner looks at its best-ranked candidates in turn and simulates each on its first
ranking samples that the model calls held; it takes the first candidate that MuJoCo lifts and
holds on all of them (`PhysicsCheck`), or else the one held most often. The check chooses; the
estimate and its interval still rest on the model's fresh samples.

The check also refutes: a choice held on h of n picks is refused when that few holds would be
unlikely (one-sided binomial test, `refutes`) were its success at least the planner's
`min_success`. Refusing at any slip instead (level 1) refuses a third of plans whose success
is 0.95 (1 - 0.95⁸ with 8 picks), and most refused plans held when executed
(`robustness_full`, docs/results/robustness_full.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from scipy.stats import binom

from cagepipe.arm.pick_path import straight_pick
from cagepipe.errors import CagepipeError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.physics.pick import PhysicsSettings, run_pick

CHECK_TOLERANCE_MM = 0.25
"""Douglas–Peucker tolerance of the outline samples the check picks (mm). A sample's wiggles
(about 100 vertices) make ~30 convex pieces, and simplifying at 0.25 mm, a tenth of the
samples' spread, leaves ~40 vertices and picks 2.6 times faster; it changed 2 of 300
clear-descent picks, where a 0.01 mm shift changed none (benchmarks/check_outline_simplify.py)."""


@dataclass(frozen=True)
class PhysicsCheck:
    """How many candidates and samples the chance planner checks in MuJoCo (0: none).

    Attributes
    ----------
    candidates : int
        Best-ranked candidates checked, in rank order.
    samples : int
        Ranking samples each is simulated on, the first ones the outcome model calls held.
    settings : PhysicsSettings
        The pick's physics (object height from perception).
    """

    candidates: int = 0
    samples: int = 8
    settings: PhysicsSettings = field(default_factory=PhysicsSettings)


def mujoco_held(
    outline: shapely.Polygon,
    hand: Hand,
    pregrasp: np.ndarray,
    settings: PhysicsSettings,
    *,
    tolerance_mm: float = CHECK_TOLERANCE_MM,
) -> bool:
    """Whether the MuJoCo pick of `outline` (table frame), simplified at `tolerance_mm`, at
    `pregrasp` (x_mm, y_mm, θ_rad, opening_mm), squeezing to the hand's minimum, lifts and
    holds it; False for an outline the simulator cannot take."""
    x, y, theta, width = (float(v) for v in pregrasp)
    if tolerance_mm > 0:
        outline = outline.simplify(tolerance_mm)
    try:
        polygon = Polygon(np.asarray(outline.exterior.coords)[:-1])
        path = straight_pick(x, y, theta, pregrasp_width_mm=width,
                             grasp_width_mm=hand.width_min_mm, hold_s=settings.hold_s)  # fmt: skip
        outcome = run_pick(polygon, settings.hand_model(hand), path, (x, y, theta, width),
                           settings).outcome  # fmt: skip
    except CagepipeError:
        return False
    return bool(outcome.lifted and outcome.held)


def choose(
    order: np.ndarray,
    candidates: np.ndarray,
    model_held: np.ndarray,
    outlines: np.ndarray,
    hand: Hand,
    check: PhysicsCheck,
) -> tuple[int, int, int]:
    """(candidate index, picks held, picks simulated) of the checked choice (module
    docstring). `order`: candidate indices best first; `model_held`: (C, K) the outcome
    model's verdicts on the K ranking `outlines`."""
    best, best_rate = (int(order[0]), 0, 0), -1.0
    for c in order[: check.candidates]:
        tried = np.flatnonzero(model_held[c])[: check.samples]
        if not len(tried):
            break  # ranked by the model's wins: the rest are held on no sample either
        held = sum(mujoco_held(outlines[k], hand, candidates[c], check.settings) for k in tried)
        if held / len(tried) > best_rate:
            best, best_rate = (int(c), int(held), len(tried)), held / len(tried)
        if held == len(tried):
            break
    return best


def refutes(held: int, picks: int, min_success: float, alpha: float) -> bool:
    """Whether `held` holds in `picks` MuJoCo picks reject success >= `min_success` at level
    `alpha`: P(at most `held` | `picks`, `min_success`) < alpha. Never with no picks or no
    slip; at alpha = 1, whenever a pick slipped."""
    return held < picks and float(binom.cdf(held, picks, min_success)) < alpha
