"""The Katana 450 6M90A's joints and their limits: names, position and velocity limits, checks.

Radians and rad/s; the names are the ROS `katana_driver` joint names. Position limits are the
KNI encoder ranges; velocity limits are 180 encoder counts per 10 ms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cagepipe.errors import KinematicsError

JOINT_NAMES = (
    "katana_motor1_pan_joint",
    "katana_motor2_lift_joint",
    "katana_motor3_lift_joint",
    "katana_motor4_lift_joint",
    "katana_motor5_wrist_roll_joint",
)
LOWER_RAD = np.array([-3.025528, -0.135228, -2.221804, -2.033309, -2.993240])
UPPER_RAD = np.array([2.891097, 2.168572, 2.054223, 1.876133, 2.870985])
VELOCITY_RAD_S = np.array([2.208932, 1.190799, 1.190799, 2.208932, 2.208932])
ENCODER_COUNTS_PER_REV = np.array([51200, 94976, 94976, 51200, 51200])
LIMIT_TOL_RAD = 1e-9
"""Slack of the limit checks (rad, rad/s): a joint at its limit by rounding is within it."""


@dataclass(frozen=True)
class JointViolation:
    """A joint value outside its limit.

    Attributes
    ----------
    joint : str
        katana_driver joint name.
    kind : str
        "position" (rad) or "velocity" (rad/s).
    value, limit, excess : float
        The offending value, the limit it passes, and by how much (> 0).
    """

    joint: str
    kind: str
    value: float
    limit: float
    excess: float

    def describe(self) -> str:
        """One phrase naming the joint and by how much it is out."""
        unit = "rad" if self.kind == "position" else "rad/s"
        if self.kind == "velocity":
            return (
                f"{self.joint} velocity {self.value:.4f} {unit} exceeds its limit "
                f"{self.limit:.4f} {unit} by {self.excess:.4f} {unit}"
            )
        side = "above its upper" if self.value > self.limit else "below its lower"
        return (
            f"{self.joint} = {self.value:.4f} {unit} is {self.excess:.4f} {unit} {side} "
            f"limit {self.limit:.4f} {unit}"
        )


def position_violations(q_rad) -> list[JointViolation]:
    """Every joint of one configuration q (5,) outside [LOWER_RAD, UPPER_RAD]."""
    q = np.asarray(q_rad, dtype=np.float64)
    out = []
    for k, name in enumerate(JOINT_NAMES):
        if q[k] > UPPER_RAD[k] + LIMIT_TOL_RAD:
            out.append(JointViolation(name, "position", q[k], UPPER_RAD[k], q[k] - UPPER_RAD[k]))
        elif q[k] < LOWER_RAD[k] - LIMIT_TOL_RAD:
            out.append(JointViolation(name, "position", q[k], LOWER_RAD[k], LOWER_RAD[k] - q[k]))
    return out


def velocity_violations(qd_rad_s) -> list[JointViolation]:
    """Every joint of one velocity vector qd (5,) faster than VELOCITY_RAD_S."""
    qd = np.asarray(qd_rad_s, dtype=np.float64)
    return [
        JointViolation(name, "velocity", qd[k], VELOCITY_RAD_S[k], abs(qd[k]) - VELOCITY_RAD_S[k])
        for k, name in enumerate(JOINT_NAMES)
        if abs(qd[k]) > VELOCITY_RAD_S[k] + LIMIT_TOL_RAD
    ]


def check_limits(q_rad, qd_rad_s=None) -> None:
    """Raise KinematicsError naming every joint outside its position (or velocity) limit."""
    q = np.asarray(q_rad, dtype=np.float64)
    if q.shape != (5,) or not np.all(np.isfinite(q)):
        raise KinematicsError(f"a Katana configuration is 5 finite joint angles, got {q_rad!r}")
    bad = position_violations(q)
    if qd_rad_s is not None:
        bad += velocity_violations(qd_rad_s)
    if bad:
        raise KinematicsError("; ".join(v.describe() for v in bad))
