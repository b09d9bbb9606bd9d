"""Grasp-by-caging motion for the Katana: the phases of one pick, time-parameterised.

home → approach (joint move to `approach_height_mm` above the pre-grasp) → descend (straight
down to the pre-grasp, then a short settle) → squeeze (hand from the pre-grasp width to the
grasp width) → lift (straight up) → carry (joint move to above the goal) → lower (straight down)
→ release (hand back to the pre-grasp width) → retreat (straight up). Millimetres, radians,
seconds; every pose is a top-down tool pose in the arm base frame.

Joint moves share one trapezoidal profile (all joints start and stop together); straight-line
moves are a trapezoid in height, solved by IK at every sample, and slowed until every joint
stays within its velocity and acceleration limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from cagepipe.arm.joint_limits import VELOCITY_RAD_S, check_limits
from cagepipe.arm.katana import Katana, TopDownPose
from cagepipe.errors import KinematicsError
from cagepipe.physics.hand_path import Phase

PHASES = ("approach", "descend", "squeeze", "lift", "carry", "lower", "release", "retreat")
HOME_RAD = (0.0, 1.4, -1.2, 1.7707963267948966, 0.0)
_MAX_RETIMES = 8


VELOCITY_SCALE_MIN = 0.01
"""Slowest replay: 1 % of the joint velocity limits (a pick of minutes); slower, the samples
of the trajectory (and of a physics replay) grow without bound."""

ACCELERATION_MIN_RAD_S2 = 0.01
"""Lowest joint acceleration limit (rad/s²), for the same reason."""


@dataclass(frozen=True)
class MotionLimits:
    """Speed and acceleration bounds of a replayed pick.

    Attributes
    ----------
    velocity_scale : float
        Fraction [`VELOCITY_SCALE_MIN`, 1] of each joint's velocity limit the trajectory may use.
    acceleration_rad_s2 : float
        Joint acceleration limit.
    cartesian_speed_mm_s, cartesian_acceleration_mm_s2 : float
        Tool speed and acceleration along straight-line moves (lowered if a joint would
        exceed its limits).
    hand_speed_mm_s, hand_acceleration_mm_s2 : float
        Rate and acceleration of the hand width.
    settle_s : float
        Hold at the pre-grasp before squeezing.
    sample_s : float
        Time between trajectory samples.
    """

    velocity_scale: float = 0.5
    acceleration_rad_s2: float = 1.5
    cartesian_speed_mm_s: float = 40.0
    cartesian_acceleration_mm_s2: float = 100.0
    hand_speed_mm_s: float = 20.0
    hand_acceleration_mm_s2: float = 50.0
    settle_s: float = 0.3
    sample_s: float = 0.02

    def __post_init__(self) -> None:
        if not VELOCITY_SCALE_MIN <= self.velocity_scale <= 1:
            raise KinematicsError(
                f"velocity scale must be in [{VELOCITY_SCALE_MIN:g}, 1], got {self.velocity_scale}"
            )
        if not self.acceleration_rad_s2 >= ACCELERATION_MIN_RAD_S2:
            raise KinematicsError(
                f"motion limit acceleration_rad_s2 must be >= {ACCELERATION_MIN_RAD_S2:g} "
                f"rad/s², got {self.acceleration_rad_s2}"
            )
        for name in (
            "acceleration_rad_s2",
            "cartesian_speed_mm_s",
            "cartesian_acceleration_mm_s2",
            "hand_speed_mm_s",
            "hand_acceleration_mm_s2",
            "sample_s",
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise KinematicsError(f"motion limit {name} must be > 0, got {value}")
        if self.settle_s < 0:
            raise KinematicsError(f"settle time must be >= 0 s, got {self.settle_s}")


@dataclass(frozen=True)
class GraspTask:
    """One pick in the arm base frame.

    Attributes
    ----------
    pregrasp, goal : TopDownPose
        Tool pose at the pre-grasp (formation at grasp height), and where the object is put down.
    pregrasp_width_mm, grasp_width_mm : float
        Hand width at the pre-grasp (open, caging) and after the squeeze.
    approach_height_mm, lift_height_mm : float
        Height of the approach point above the pre-grasp, and of the carry above the plate pose.
    symmetry_order : int
        The formation maps to itself under a 2π/m turn (2 for the one-actuator hand).
    home_rad : tuple of 5 float
        Configuration the pick starts from.
    """

    pregrasp: TopDownPose
    goal: TopDownPose
    pregrasp_width_mm: float
    grasp_width_mm: float
    approach_height_mm: float = 60.0
    lift_height_mm: float = 60.0
    symmetry_order: int = 2
    home_rad: tuple[float, ...] = HOME_RAD


@dataclass(frozen=True)
class Trajectory:
    """A sampled pick.

    Attributes
    ----------
    t_s : (N,) float64 ndarray
        Sample times from 0, increasing.
    q_rad, qd_rad_s : (N, 5) float64 ndarray
        Joint positions and velocities (katana_driver joint order).
    width_mm : (N,) float64 ndarray
        Hand width.
    phases : tuple of Phase
        The PHASES in order, end to end.
    """

    t_s: np.ndarray
    q_rad: np.ndarray
    qd_rad_s: np.ndarray
    width_mm: np.ndarray
    phases: tuple[Phase, ...] = field(default=())

    @property
    def duration_s(self) -> float:
        """Time of the last sample."""
        return float(self.t_s[-1])

    def phase(self, name: str) -> Phase:
        """The phase called `name`."""
        for p in self.phases:
            if p.name == name:
                return p
        raise KeyError(f"no phase {name!r}; phases are {[p.name for p in self.phases]}")

    def at(self, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q (…, 5), qd (…, 5), width (…)) linearly interpolated at times t_s (clamped)."""
        t = np.clip(np.asarray(t_s, dtype=np.float64), self.t_s[0], self.t_s[-1])
        q = np.stack([np.interp(t, self.t_s, c) for c in self.q_rad.T], axis=-1)
        qd = np.stack([np.interp(t, self.t_s, c) for c in self.qd_rad_s.T], axis=-1)
        return q, qd, np.interp(t, self.t_s, self.width_mm)


@dataclass
class _Segment:
    t_s: np.ndarray
    q_rad: np.ndarray
    qd_rad_s: np.ndarray
    width_mm: np.ndarray


def trapezoid(
    distance: float, speed: float, acceleration: float, sample_s: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-to-rest profile over `distance` >= 0: (t (n,), s (n,), ds/dt (n,)).

    Trapezoidal (triangular when the distance is too short to reach `speed`); samples every
    `sample_s`, the last one at the end time exactly.
    """
    if distance <= 0:
        return np.zeros(1), np.zeros(1), np.zeros(1)
    t_acc = speed / acceleration
    if acceleration * t_acc**2 >= distance:
        t_acc = np.sqrt(distance / acceleration)
        speed = acceleration * t_acc
    t_end = 2 * t_acc + (distance - acceleration * t_acc**2) / speed
    n = max(int(np.ceil(t_end / sample_s)), 1)
    t = np.linspace(0.0, t_end, n + 1)
    down = t_end - t
    s = np.where(
        t < t_acc,
        0.5 * acceleration * t**2,
        np.where(
            down < t_acc,
            distance - 0.5 * acceleration * down**2,
            0.5 * acceleration * t_acc**2 + speed * (t - t_acc),
        ),
    )
    ds = np.where(t < t_acc, acceleration * t, np.where(down < t_acc, acceleration * down, speed))
    return t, s, ds


def _joint_move(q0: np.ndarray, q1: np.ndarray, width: float, lim: MotionLimits) -> _Segment:
    delta = q1 - q0
    span = np.abs(delta)
    moving = span > 1e-12
    if not moving.any():
        return _hold(q0, width, 0.0, lim)
    speed = float(np.min(lim.velocity_scale * VELOCITY_RAD_S[moving] / span[moving]))
    accel = float(np.min(lim.acceleration_rad_s2 / span[moving]))
    t, s, ds = trapezoid(1.0, speed, accel, lim.sample_s)
    return _Segment(t, q0 + s[:, None] * delta, ds[:, None] * delta, np.full(len(t), width))


def _hold(q: np.ndarray, width: float, duration_s: float, lim: MotionLimits) -> _Segment:
    n = max(int(np.ceil(duration_s / lim.sample_s)), 1) if duration_s > 0 else 0
    t = np.linspace(0.0, duration_s, n + 1)
    return _Segment(t, np.tile(q, (len(t), 1)), np.zeros((len(t), 5)), np.full(len(t), width))


def _hand_move(q: np.ndarray, w0: float, w1: float, lim: MotionLimits) -> _Segment:
    t, s, _ = trapezoid(
        abs(w1 - w0), lim.hand_speed_mm_s, lim.hand_acceleration_mm_s2, lim.sample_s
    )
    width = w0 + np.sign(w1 - w0) * s
    return _Segment(t, np.tile(q, (len(t), 1)), np.zeros((len(t), 5)), width)


def _vertical_move(
    arm: Katana,
    start: TopDownPose,
    z1_mm: float,
    q0: np.ndarray,
    width: float,
    symmetry_order: int,
    lim: MotionLimits,
) -> _Segment:
    """Straight line from `start` to height z1; IK per sample, retimed within joint limits."""
    speed, accel = lim.cartesian_speed_mm_s, lim.cartesian_acceleration_mm_s2
    rise = z1_mm - start.z_mm
    for _ in range(_MAX_RETIMES):
        t, s, _ = trapezoid(abs(rise), speed, accel, lim.sample_s)
        q = np.empty((len(t), 5))
        prev = q0
        for k, sk in enumerate(s):
            pose = replace(start, z_mm=start.z_mm + np.sign(rise) * sk)
            prev = q[k] = arm.top_down_ik(pose, symmetry_order=symmetry_order, q_ref_rad=prev)
        if len(t) < 3:
            return _Segment(t, q, np.zeros_like(q), np.full(len(t), width))
        qd = np.gradient(q, t, axis=0)
        qdd = np.gradient(qd, t, axis=0)
        over_v = float(np.max(np.abs(qd) / (lim.velocity_scale * VELOCITY_RAD_S)))
        over_a = float(np.max(np.abs(qdd)) / lim.acceleration_rad_s2)
        stretch = max(over_v, np.sqrt(over_a))
        if stretch <= 1.0:
            qd[0] = qd[-1] = 0.0
            return _Segment(t, q, qd, np.full(len(t), width))
        speed, accel = speed / (1.05 * stretch), accel / (1.05 * stretch) ** 2
    raise KinematicsError(
        f"straight move from {start.describe()} to z={z1_mm:.1f} mm cannot be timed within the "
        f"joint limits (a joint needs {stretch:.1f}× its limit even after slowing down)"
    )


def grasp_trajectory(
    arm: Katana, task: GraspTask, *, limits: MotionLimits | None = None
) -> Trajectory:
    """The full pick of `task` as one sampled trajectory (see the module docstring).

    Raises
    ------
    KinematicsError
        A waypoint is unreachable or outside a joint limit (naming the joint and by how much).
    """
    lim = limits or MotionLimits()
    m = task.symmetry_order
    home = np.asarray(task.home_rad, dtype=np.float64)
    check_limits(home)
    pre, goal = task.pregrasp, task.goal
    above_pre = replace(pre, z_mm=pre.z_mm + task.approach_height_mm)
    top_pre = replace(pre, z_mm=pre.z_mm + task.lift_height_mm)
    top_goal = replace(goal, z_mm=goal.z_mm + task.lift_height_mm)
    q_above = arm.top_down_ik(above_pre, symmetry_order=m, q_ref_rad=home)
    w_open, w_grasp = task.pregrasp_width_mm, task.grasp_width_mm

    segments: list[tuple[str, list[_Segment]]] = []
    segments.append(("approach", [_joint_move(home, q_above, w_open, lim)]))
    descend = _vertical_move(arm, above_pre, pre.z_mm, q_above, w_open, m, lim)
    q_pre = descend.q_rad[-1]
    segments.append(("descend", [descend, _hold(q_pre, w_open, lim.settle_s, lim)]))
    segments.append(("squeeze", [_hand_move(q_pre, w_open, w_grasp, lim)]))
    lift = _vertical_move(arm, pre, top_pre.z_mm, q_pre, w_grasp, m, lim)
    segments.append(("lift", [lift]))
    q_top_goal = arm.top_down_ik(top_goal, symmetry_order=m, q_ref_rad=lift.q_rad[-1])
    segments.append(("carry", [_joint_move(lift.q_rad[-1], q_top_goal, w_grasp, lim)]))
    lower = _vertical_move(arm, top_goal, goal.z_mm, q_top_goal, w_grasp, m, lim)
    segments.append(("lower", [lower]))
    segments.append(("release", [_hand_move(lower.q_rad[-1], w_grasp, w_open, lim)]))
    retreat_to = goal.z_mm + task.approach_height_mm
    segments.append(
        ("retreat", [_vertical_move(arm, goal, retreat_to, lower.q_rad[-1], w_open, m, lim)])
    )
    return _concatenate(segments)


def _concatenate(segments: list[tuple[str, list[_Segment]]]) -> Trajectory:
    ts, qs, qds, ws, phases = [], [], [], [], []
    clock = 0.0
    for name, parts in segments:
        start = clock
        for seg in parts:
            skip = 1 if ts else 0
            ts.append(clock + seg.t_s[skip:])
            qs.append(seg.q_rad[skip:])
            qds.append(seg.qd_rad_s[skip:])
            ws.append(seg.width_mm[skip:])
            clock += float(seg.t_s[-1])
        phases.append(Phase(name, start, clock))
    return Trajectory(
        np.concatenate(ts),
        np.concatenate(qs),
        np.concatenate(qds),
        np.concatenate(ws),
        tuple(phases),
    )
