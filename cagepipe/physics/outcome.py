"""What a simulated pick achieved: lifted, held, where the object ended in the hand, and why not.

Criteria (millimetres):
- lifted: over the lift the object rose with the hand to within `lift_tolerance_mm`;
- held: lifted, and during the hold the object moved at most `slip_tolerance_mm` in the hand
  frame.
Failure reasons, first that applies: LANDED (decided before the descent by `finger_clearance_mm`,
nothing simulated), SQUEEZED_OUT (fewer than two fingers touch the object when the squeeze
ends, and it is not lifted), DROPPED (touched, but not lifted), SLIPPED (lifted, not held).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cagepipe.errors import PhysicsError
from cagepipe.geometry.polygon import Polygon, distance
from cagepipe.physics.hand_path import HandPath
from cagepipe.physics.scene import HandModel
from cagepipe.physics.simulate import Simulation

LIFTED_AND_HELD = "lifted and held"
LANDED = "finger landed on the object"
SQUEEZED_OUT = "squeezed out"
DROPPED = "dropped in the lift"
SLIPPED = "slipped in the hold"
FAILURES = (LANDED, SQUEEZED_OUT, DROPPED, SLIPPED)


@dataclass(frozen=True)
class OutcomeCriteria:
    """Thresholds of the outcome (mm).

    Attributes
    ----------
    lift_tolerance_mm : float
        Largest shortfall of the object's rise against the hand's over the lift.
    slip_tolerance_mm : float
        Largest motion of the object in the hand frame during the hold.
    """

    lift_tolerance_mm: float = 5.0
    slip_tolerance_mm: float = 1.0

    def __post_init__(self) -> None:
        if not (self.lift_tolerance_mm > 0 and self.slip_tolerance_mm > 0):
            raise PhysicsError(
                f"lift and slip tolerances must be > 0 mm, got {self.lift_tolerance_mm} and "
                f"{self.slip_tolerance_mm}"
            )


@dataclass(frozen=True)
class PhysicsOutcome:
    """The outcome of one pick (see the module docstring); mm, degrees, newtons.

    Attributes
    ----------
    lifted, held : bool
    failure : str or None
        One of FAILURES, None when held.
    reason : str
        One sentence with the numbers.
    clearance_mm : float
        Smallest gap between a finger and the object at the pre-grasp (negative: overlap).
    rise_mm, hand_rise_mm : float
        How far the object and the hand rose over the lift (NaN when not simulated).
    slip_mm : float
        Largest motion of the object in the hand frame during the hold.
    final_offset_mm : (3,) tuple
        Object origin in the hand frame at the end.
    final_yaw_deg : float
        Object yaw in the hand frame at the end.
    moved_in_hand_mm, turned_in_hand_deg : float
        How far the squeeze and lift moved and turned the object in the hand frame from where it
        stood at the start (the squeeze pulling it into the grasp, or pushing it away).
    fingers_in_contact : int
        Fingers touching the object when the squeeze ends.
    peak_penetration_mm, peak_force_n : float
        Deepest finger–object penetration; largest normal force of one finger.
    simulated_s : float
    steps : int
    """

    lifted: bool
    held: bool
    failure: str | None
    reason: str
    clearance_mm: float
    rise_mm: float = float("nan")
    hand_rise_mm: float = float("nan")
    slip_mm: float = float("nan")
    final_offset_mm: tuple[float, float, float] = (float("nan"),) * 3
    final_yaw_deg: float = float("nan")
    moved_in_hand_mm: float = float("nan")
    turned_in_hand_deg: float = float("nan")
    fingers_in_contact: int = 0
    peak_penetration_mm: float = 0.0
    peak_force_n: float = 0.0
    simulated_s: float = 0.0
    steps: int = 0

    def to_json(self) -> dict:
        """JSON-ready dict (NaN as null)."""

        def clean(v):
            if isinstance(v, tuple):
                return [clean(x) for x in v]
            if isinstance(v, float) and not np.isfinite(v):
                return None
            return v

        return {k: clean(v) for k, v in vars(self).items()}


def finger_clearance_mm(
    polygon: Polygon, hand: HandModel, x_mm: float, y_mm: float, theta_rad: float, width_mm: float
) -> float:
    """Exact smallest gap (mm) between the finger discs and the polygon at formation pose
    (x, y, θ) and width w, all in the polygon's frame; < 0 when a finger overlaps the object."""
    c, s = np.cos(theta_rad), np.sin(theta_rad)
    local = hand.fingers_mm(width_mm)
    centres = local @ np.array([[c, s], [-s, c]]) + np.array([x_mm, y_mm])
    return float(np.min(distance(polygon, centres)) - hand.finger_radius_mm)


def landed(clearance_mm: float) -> PhysicsOutcome:
    """The outcome of a pick whose finger comes down on the object (not simulated)."""
    return PhysicsOutcome(
        False,
        False,
        LANDED,
        f"a finger lands on the object: finger clearance {clearance_mm:.2f} mm at the pre-grasp",
        clearance_mm,
    )


def _in_hand(sim: Simulation, i: int) -> tuple[np.ndarray, float]:
    c, s = np.cos(sim.hand_yaw_rad[i]), np.sin(sim.hand_yaw_rad[i])
    r_t = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    p = r_t @ (sim.object_mm[i] - sim.hand_mm[i])
    rel = r_t @ sim.object_rot[i]
    return p, float(np.arctan2(rel[1, 0], rel[0, 0]))


def motion_in_hand_mm(sim: Simulation, i_from: int, i_to: int) -> float:
    """Largest distance (mm) the object moved in the hand frame over samples i_from..i_to from
    where it was at i_from."""
    start = _in_hand(sim, i_from)[0]
    moved = (float(np.linalg.norm(_in_hand(sim, i)[0] - start)) for i in range(i_from, i_to + 1))
    return max(moved, default=0.0)


def _wrap_deg(a_rad: float) -> float:
    return float(np.degrees((a_rad + np.pi) % (2 * np.pi) - np.pi))


def evaluate(
    sim: Simulation,
    path: HandPath,
    clearance_mm: float,
    criteria: OutcomeCriteria | None = None,
) -> PhysicsOutcome:
    """The outcome of a simulated pick (see the module docstring)."""
    crit = criteria or OutcomeCriteria()
    squeeze, lift, hold = path.phase("squeeze"), path.phase("lift"), path.phase("hold")
    i_grip, i_top, i_end = sim.index(squeeze.end_s), sim.index(lift.end_s), sim.index(hold.end_s)
    rise = float(sim.object_mm[i_top, 2] - sim.object_mm[i_grip, 2])
    hand_rise = float(sim.hand_mm[i_top, 2] - sim.hand_mm[i_grip, 2])
    lifted = abs(hand_rise - rise) <= crit.lift_tolerance_mm
    slip = motion_in_hand_mm(sim, i_top, i_end)
    held = lifted and slip <= crit.slip_tolerance_mm
    touching = int(sim.finger_contact[i_grip].sum())
    p0, yaw0 = _in_hand(sim, 0)
    p1, yaw1 = _in_hand(sim, i_end)
    numbers = (
        f"object rose {rise:.1f} of the hand's {hand_rise:.1f} mm, slipped {slip:.2f} mm in the "
        f"hold, {touching} finger(s) touching after the squeeze"
    )
    if not lifted:
        failure = SQUEEZED_OUT if touching < 2 else DROPPED
    elif not held:
        failure = SLIPPED
    else:
        failure = None
    return PhysicsOutcome(
        lifted=bool(lifted),
        held=bool(held),
        failure=failure,
        reason=f"{failure or LIFTED_AND_HELD}: {numbers}",
        clearance_mm=float(clearance_mm),
        rise_mm=rise,
        hand_rise_mm=hand_rise,
        slip_mm=slip,
        final_offset_mm=tuple(float(v) for v in p1),
        final_yaw_deg=_wrap_deg(yaw1),
        moved_in_hand_mm=float(np.hypot(*(p1[:2] - p0[:2]))),
        turned_in_hand_deg=_wrap_deg(yaw1 - yaw0),
        fingers_in_contact=touching,
        peak_penetration_mm=float(sim.penetration_mm.max()),
        peak_force_n=float(sim.force_n.max()),
        simulated_s=float(sim.t_s[-1] - sim.t_s[0]),
        steps=sim.steps,
    )
