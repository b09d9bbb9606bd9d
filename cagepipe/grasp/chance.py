"""The chance planner: the pre-grasp with the best estimated success over outline samples.

Candidates (table frame, one-actuator hand):
- the proven cages of the perceived outline at every width (`grasp.certified`, the cages a
  certified plan found), each descending at its certified pre-grasp width;
- wide-open descents over the perceived outline's centroid at `n_orientations` orientations
  in [0, π) (the formation is symmetric under a half turn) and the openings from the hand's
  maximum down `opening_step_mm` at a time (to the minimum + one step).

Every candidate is scored on K = `samples` outlines drawn from perception's error
(`sensing.outline_samples`) by the outcome model (`grasp.outcome_model`: descent clear and
squeeze held), and the best is chosen (most successes; ties: the wider finger clearance of the
perceived outline, which also tolerates execution error, then certified cages first). Choosing
the best of many candidates on the same samples flatters it, so its estimate rests on
`confirm_samples` fresh samples: the success fraction there and its 95 % Wilson interval
(`stats.wilson`). The plan is accepted when the interval's lower end is at least `min_success`;
otherwise refused with the estimate.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import shapely

from cagepipe.errors import PlanError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp import physics_check
from cagepipe.grasp.outcome_model import predict
from cagepipe.grasp.physics_check import PhysicsCheck
from cagepipe.physics.pick import PhysicsSettings
from cagepipe.sensing.outline_samples import OutlineSamples, SamplerSettings, sample_outlines
from cagepipe.stats import wilson

CERTIFIED = "certified cage"
WIDE = "wide descent"


CHANCE_SAMPLES_MAX = 10_000
"""Most outline samples a chance estimate takes (ranking or confirming): 10⁴ put the Wilson
interval within ±1 %; each sample is a caging test per candidate, so more would run for days."""


PHYSICS_CHECK_MAX = 100
"""Most candidates, or samples per candidate, the MuJoCo check takes (a pick is 0.25–0.9 s)."""


CHECKED_CANDIDATES = 4
"""Candidates the MuJoCo check simulates where plans and trials have physics (the config's
default; `ChanceOptions` alone checks none, having no physics settings)."""


@dataclass(frozen=True)
class ChanceOptions:
    """Options of the chance planner.

    Attributes
    ----------
    min_success : float
        Smallest accepted lower end of the 95 % Wilson interval (config plan.min_success).
    samples : int
        K, outline samples the candidates are ranked on (config plan.chance_samples).
    confirm_samples : int
        Fresh samples the chosen candidate's estimate rests on (config plan.chance_confirm).
    n_orientations : int
        Orientations of the wide descents over [0, π).
    opening_step_mm : float
        Spacing of the wide descents' openings.
    seed : int
    control_xy_mm, control_theta_deg : float
        Bounds of the arm's uniform control error in x and y, and in θ, that every sample
        also carries (config plan.chance_control_mm, plan.chance_control_deg; 0: exact).
    physics_candidates, physics_samples : int
        The MuJoCo check of the choice (`grasp.physics_check`): best-ranked candidates
        checked (0: none) and ranking samples each is simulated on (config
        plan.chance_physics_candidates, plan.chance_physics_samples).
    physics_alpha : float
        Level of the check's test (config plan.chance_physics_alpha): a choice held on h of
        its n MuJoCo picks is refused when P(at most h | success = min_success) < alpha
        (`physics_check.refutes`); 1 refuses any slip.
    """

    min_success: float = 0.9
    samples: int = 32
    confirm_samples: int = 384
    n_orientations: int = 24
    opening_step_mm: float = 10.0
    seed: int = 0
    control_xy_mm: float = 0.0
    control_theta_deg: float = 0.0
    physics_candidates: int = 0
    physics_samples: int = 8
    physics_alpha: float = 0.05

    def __post_init__(self) -> None:
        if not 0 <= self.min_success <= 1:
            raise PlanError(f"plan.min_success must be in [0, 1], got {self.min_success}")
        for key, n in (("chance_samples", self.samples), ("chance_confirm", self.confirm_samples)):
            if not 1 <= n <= CHANCE_SAMPLES_MAX:
                raise PlanError(f"plan.{key} = {n} is out of range; valid: 1..{CHANCE_SAMPLES_MAX}")
        for key, n, low in (
            ("chance_physics_candidates", self.physics_candidates, 0),
            ("chance_physics_samples", self.physics_samples, 1),
        ):
            if not low <= n <= PHYSICS_CHECK_MAX:
                raise PlanError(
                    f"plan.{key} = {n} is out of range; valid: {low}..{PHYSICS_CHECK_MAX}"
                )
        if not 0 < self.physics_alpha <= 1:
            raise PlanError(
                f"plan.chance_physics_alpha must be in (0, 1], got {self.physics_alpha}"
            )
        if self.n_orientations < 1:
            raise PlanError(f"wide descents' orientations must be >= 1, got {self.n_orientations}")
        if not self.opening_step_mm > 0:
            raise PlanError(
                f"wide descents' opening step must be > 0 mm, got {self.opening_step_mm}"
            )
        control = (self.control_xy_mm, self.control_theta_deg)
        if not all(np.isfinite(v) and v >= 0 for v in control):
            raise PlanError(
                f"plan.chance_control_mm and chance_control_deg must be finite and >= 0, got "
                f"{self.control_xy_mm} and {self.control_theta_deg}"
            )

    @property
    def control_mm_rad(self) -> tuple[float, float, float]:
        """The control error bounds (c_xy_mm, c_xy_mm, c_θ_rad) of the samples."""
        return (self.control_xy_mm, self.control_xy_mm, float(np.radians(self.control_theta_deg)))


@dataclass(frozen=True)
class ChancePlan:
    """The chance planner's verdict.

    Attributes
    ----------
    accepted : bool
    reason : str
        One sentence with the estimate.
    pregrasp : (4,) tuple or None
        (x_mm, y_mm, θ_rad, opening_mm), table frame, of the best candidate.
    kind : str or None
        CERTIFIED or WIDE.
    success : float
        Success fraction on the confirmation samples.
    interval : (float, float)
        Its 95 % Wilson interval.
    n_samples : int
        Confirmation samples the estimate rests on.
    ranked_success : float
        The chosen candidate's success fraction on the K ranking samples.
    samples : int
        K.
    rests_on : str
        The error model of the samples and the outcome model.
    n_candidates : int
    elapsed_ms : float
    physics_held, physics_picks : int
        MuJoCo picks of the chosen candidate on ranking samples that held, and how many were
        simulated (`grasp.physics_check`; 0 and 0 without the check).
    """

    accepted: bool
    reason: str
    pregrasp: tuple[float, float, float, float] | None
    kind: str | None
    success: float
    interval: tuple[float, float]
    n_samples: int
    ranked_success: float
    samples: int
    rests_on: str
    n_candidates: int
    elapsed_ms: float
    physics_held: int = 0
    physics_picks: int = 0

    def to_json(self) -> dict:
        """The plan file's ``chance`` block."""
        pre = None
        if self.pregrasp is not None:
            x, y, theta, w = self.pregrasp
            pre = {"x_mm": x, "y_mm": y, "theta_rad": theta, "width_mm": w}
        return {
            "accepted": self.accepted,
            "reason": self.reason,
            "pregrasp": pre,
            "kind": self.kind,
            "success": self.success,
            "interval": list(self.interval),
            "confirm_samples": self.n_samples,
            "ranked_success": self.ranked_success,
            "samples": self.samples,
            "rests_on": self.rests_on,
            "candidates": self.n_candidates,
            "physics_check": {"held": self.physics_held, "picks": self.physics_picks},
            "elapsed_ms": round(self.elapsed_ms, 3),
        }


def wide_candidates(polygon: Polygon, hand: Hand, options: ChanceOptions) -> np.ndarray:
    """(C, 4) wide-open descents over the centroid of `polygon` (module docstring)."""
    cx, cy = polygon.geometry.centroid.coords[0]
    thetas = np.arange(options.n_orientations) * np.pi / options.n_orientations
    widths = np.arange(hand.width_max_mm, hand.width_min_mm + options.opening_step_mm - 1e-9,
                       -options.opening_step_mm)  # fmt: skip
    t, w = np.meshgrid(thetas, widths, indexing="ij")
    return np.c_[np.full(t.size, cx), np.full(t.size, cy), t.ravel(), w.ravel()]


def _clearance_mm(polygon: Polygon, hand: Hand, pregrasps: np.ndarray) -> np.ndarray:
    """Exact finger clearance (mm) of each pre-grasp on the perceived polygon."""
    out = np.empty(len(pregrasps))
    for i, (x, y, theta, w) in enumerate(pregrasps):
        fingers = hand.formation(w).fingers_at(np.array([x, y, theta]))
        d = shapely.distance(polygon.geometry, shapely.points(fingers))
        out[i] = float(d.min()) - hand.finger_radius_mm
    return out


def plan_chance(
    polygon: Polygon,
    hand: Hand,
    *,
    bound_mm: float | None = None,
    covariance_mm2: np.ndarray | None = None,
    pose_sigma_mm: float = 0.0,
    certified_pregrasps: np.ndarray | None = None,
    options: ChanceOptions | None = None,
    sampler: SamplerSettings | None = None,
    physics: PhysicsSettings | None = None,
) -> ChancePlan:
    """Plan on the perceived `polygon` (table frame) by estimated success (module docstring).

    `certified_pregrasps` : (P, 4) (x_mm, y_mm, θ_rad, width_mm) of the proven cages, table
    frame (none: wide descents only). The error model is `covariance_mm2` (per vertex) when
    given, otherwise `bound_mm` (`sensing.outline_samples.sample_outlines`). With `physics`
    and `options.physics_candidates`, the leading candidates are simulated in MuJoCo
    (`grasp.physics_check`), and a plan whose choice slipped there too often is refused.
    """
    opt = options or ChanceOptions()
    if hand.square:
        raise PlanError("the chance planner's outcome model is for the one-actuator hand only")
    t0 = time.perf_counter()
    check = None
    if physics is not None and opt.physics_candidates:
        check = PhysicsCheck(opt.physics_candidates, opt.physics_samples, physics)
    certified = np.empty((0, 4)) if certified_pregrasps is None else certified_pregrasps
    candidates = np.vstack([np.asarray(certified, float).reshape(-1, 4),
                            wide_candidates(polygon, hand, opt)])  # fmt: skip
    kinds = [CERTIFIED] * len(certified) + [WIDE] * (len(candidates) - len(certified))
    rng = np.random.default_rng(opt.seed)
    draw = {"bound_mm": bound_mm, "covariance_mm2": covariance_mm2, "settings": sampler,
            "pose_sigma_mm": pose_sigma_mm, "control_mm_rad": opt.control_mm_rad}  # fmt: skip
    ranking = sample_outlines(polygon, opt.samples, **draw, seed=rng)
    _, held = predict(list(ranking.outlines), hand, candidates)
    wins = held.sum(axis=1)
    clearance = _clearance_mm(polygon, hand, candidates)
    order = np.lexsort(([k != CERTIFIED for k in kinds], -np.round(clearance, 6), -wins))
    best, mj_held, mj_picks = int(order[0]), 0, 0
    if check is not None:
        best, mj_held, mj_picks = physics_check.choose(
            order, candidates, held, ranking.outlines, hand, check
        )
    confirm = sample_outlines(polygon, opt.confirm_samples, **draw, seed=rng)
    _, ok = predict(list(confirm.outlines), hand, candidates[best : best + 1])
    k, n = int(ok.sum()), opt.confirm_samples
    low, high = (float(v) for v in wilson(k, n))
    rests_on = _rests_on(ranking, opt, check)
    slipped = physics_check.refutes(mj_held, mj_picks, opt.min_success, opt.physics_alpha)
    accepted = low >= opt.min_success and not slipped
    mujoco_note = f", MuJoCo held {mj_held}/{mj_picks}" if mj_picks else ""
    estimate = (
        f"estimated success {k}/{n} = {k / n:.2f} (95 % interval {low:.2f}–{high:.2f}) over "
        f"fresh outline samples for the best of {len(candidates)} candidates ({kinds[best]}, "
        f"{wins[best]}/{opt.samples} on the ranking samples{mujoco_note})"
    )
    if accepted:
        reason = estimate
    elif slipped:
        reason = (f"refused: {estimate}; it slipped in MuJoCo too often for success >= "
                  f"min_success = {opt.min_success:g} (level {opt.physics_alpha:g})")  # fmt: skip
    else:
        reason = (f"refused: {estimate}; the interval's lower end is below min_success = "
                  f"{opt.min_success:g}")  # fmt: skip
    return ChancePlan(
        accepted, reason, tuple(float(v) for v in candidates[best]), kinds[best], k / n,
        (low, high), n, float(wins[best] / opt.samples), opt.samples, rests_on,
        len(candidates), (time.perf_counter() - t0) * 1e3, mj_held, mj_picks,
    )  # fmt: skip


def _rests_on(samples: OutlineSamples, options: ChanceOptions, check: PhysicsCheck | None) -> str:
    control = (
        f", control error ±{options.control_xy_mm:g} mm, ±{options.control_theta_deg:g}°"
        if options.control_xy_mm or options.control_theta_deg
        else ""
    )
    return (
        f"outline samples (Gaussian boundary perturbation model, {samples.rests_on}{control}) "
        f"scored by the geometric squeeze model (grasp.outcome_model)"
        + (f"; the choice among the {check.candidates} best checked in MuJoCo on up to "
           f"{check.samples} ranking samples, refused if its holds reject min_success at "
           f"level {options.physics_alpha:g} (grasp.physics_check)"
           if check is not None else "")
    )  # fmt: skip
