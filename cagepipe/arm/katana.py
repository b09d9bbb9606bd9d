"""The Katana 450 6M90A arm: link model, forward and top-down inverse kinematics (joint limits
in `cagepipe.arm.joint_limits`, the URDF reader in `cagepipe.arm.urdf`).

Lengths in millimetres, angles in radians, poses as 4 × 4 homogeneous transforms named for
both frames (`T_base_tool`: tool frame expressed in the arm base frame). The numbers are the
arm's facts as published for the ROS `katana_driver` description (base height 201.5 mm,
segments 190, 139 and 147.3 mm; joint limits from the KNI encoder ranges; velocity limits of
180 encoder counts per 10 ms). The joint frames follow the same conventions, so `frames()`
agrees with that description's link frames.

The project's hand is mounted on the wrist-roll flange with its fingers along the roll axis,
`tool_length_mm` past the flange (the 6M90A's own angled gripper is not used). A top-down
grasp therefore has link 4 vertical, and the formation yaw is pan + wrist roll.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cagepipe.arm.joint_limits import LIMIT_TOL_RAD, LOWER_RAD, UPPER_RAD, position_violations
from cagepipe.errors import KinematicsError

LINK_NAMES = (
    "katana_base_link",
    "katana_motor1_pan_link",
    "katana_motor2_lift_link",
    "katana_motor3_lift_link",
    "katana_motor4_lift_link",
    "katana_motor5_wrist_roll_link",
    "cagepipe_hand_tool_frame",
)
BASE_HEIGHT_MM = 201.5
UPPER_ARM_MM = 190.0
FOREARM_MM = 139.0
WRIST_MM = 147.3


def _rot_x(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    t = np.zeros((*np.shape(a), 4, 4))
    t[..., 0, 0] = 1.0
    t[..., 1, 1], t[..., 1, 2], t[..., 2, 1], t[..., 2, 2] = c, -s, s, c
    t[..., 3, 3] = 1.0
    return t


def _rot_z(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    t = np.zeros((*np.shape(a), 4, 4))
    t[..., 0, 0], t[..., 0, 1], t[..., 1, 0], t[..., 1, 1] = c, -s, s, c
    t[..., 2, 2] = 1.0
    t[..., 3, 3] = 1.0
    return t


def _translate(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def _wrap(a):
    """Angle(s) wrapped to [-π, π)."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@dataclass(frozen=True)
class TopDownPose:
    """A tool pose pointing straight down, in the arm base frame.

    Attributes
    ----------
    x_mm, y_mm, z_mm : float
        Tool point (formation centre at the finger tips).
    theta_rad : float
        Formation yaw: the angle of the formation's x axis (the actuated width) about +z.
    """

    x_mm: float
    y_mm: float
    z_mm: float
    theta_rad: float

    def matrix(self) -> np.ndarray:
        """T_base_tool (4, 4): tool z down, tool x at yaw θ, formation y = -tool y."""
        c, s = np.cos(self.theta_rad), np.sin(self.theta_rad)
        t = np.eye(4)
        t[:3, 0] = (c, s, 0.0)
        t[:3, 1] = (s, -c, 0.0)
        t[:3, 2] = (0.0, 0.0, -1.0)
        t[:3, 3] = (self.x_mm, self.y_mm, self.z_mm)
        return t

    def describe(self) -> str:
        """'x=…, y=…, z=… mm, θ=… rad'."""
        return (
            f"x={self.x_mm:.1f}, y={self.y_mm:.1f}, z={self.z_mm:.1f} mm, "
            f"θ={self.theta_rad:.3f} rad"
        )


def pose_error(
    T_base_tool: np.ndarray, target: TopDownPose, *, symmetry_order: int = 1
) -> tuple[float, float]:
    """(position error mm, rotation error deg) of a tool pose from a top-down target.

    The rotation error is the geodesic angle to the nearest of the target's `symmetry_order`
    equivalent yaws (a formation that maps to itself under a 2π/m turn grasps the same way).
    """
    pos = float(np.linalg.norm(T_base_tool[:3, 3] - target.matrix()[:3, 3]))
    best = np.inf
    for k in range(symmetry_order):
        turned = TopDownPose(
            target.x_mm, target.y_mm, target.z_mm, target.theta_rad + 2 * np.pi * k / symmetry_order
        )
        r = turned.matrix()[:3, :3].T @ T_base_tool[:3, :3]
        cos_angle = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
        best = min(best, float(np.degrees(np.arccos(cos_angle))))
    return pos, best


@dataclass(frozen=True)
class Katana:
    """The Katana 450 6M90A with the project's hand on the wrist-roll flange.

    Attributes
    ----------
    tool_length_mm : float
        Flange (wrist-roll joint origin) to the tool point along the roll axis: the hand's
        length to the formation centre at the finger tips. 90 mm by default: an assumption
        (the paper gives no length; the 6M90A's own gripper frame is 110 mm out, at 90°),
        short enough to reach every committed capture top-down; set it for the mounted hand.
    """

    tool_length_mm: float = 90.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.tool_length_mm) and self.tool_length_mm >= 0):
            raise KinematicsError(f"tool length must be >= 0 mm, got {self.tool_length_mm}")

    def T_flange_tool(self) -> np.ndarray:
        """The hand's tool frame in the wrist-roll flange frame (4, 4): along -z, x kept."""
        return _translate(z=-self.tool_length_mm) @ _rot_x(np.pi)

    def frames(self, q_rad) -> np.ndarray:
        """T_base_link for every link of LINK_NAMES: q (…, 5) → (…, 7, 4, 4), mm."""
        q = np.asarray(q_rad, dtype=np.float64)
        if q.shape[-1:] != (5,):
            raise KinematicsError(f"a Katana configuration is 5 joint angles, got shape {q.shape}")
        steps = [
            _translate(z=BASE_HEIGHT_MM) @ _rot_z(q[..., 0]),
            _rot_x(np.pi / 2) @ _rot_z(q[..., 1]),
            _translate(x=UPPER_ARM_MM) @ _rot_z(q[..., 2]),
            _translate(x=FOREARM_MM) @ _rot_x(np.pi) @ _rot_z(q[..., 3]),
            _translate(x=WRIST_MM) @ _rot_z(-np.pi / 2) @ _rot_x(np.pi / 2) @ _rot_z(q[..., 4]),
            self.T_flange_tool(),
        ]
        out = np.empty((*q.shape[:-1], len(LINK_NAMES), 4, 4))
        out[..., 0, :, :] = np.eye(4)
        for k, step in enumerate(steps, start=1):
            out[..., k, :, :] = out[..., k - 1, :, :] @ step
        return out

    def tool_pose(self, q_rad) -> np.ndarray:
        """T_base_tool: q (…, 5) → (…, 4, 4), mm."""
        return self.frames(q_rad)[..., -1, :, :]

    def top_down_ik(
        self, pose: TopDownPose, *, symmetry_order: int = 1, q_ref_rad=None
    ) -> np.ndarray:
        """Joint angles (5,) that put the tool at `pose`, pointing down.

        Closed form: pan from the tool point's bearing (or the bearing + π, reaching over),
        shoulder and elbow from the two-link triangle to the wrist-pitch joint (elbow up or
        down), wrist pitch to hold link 4 vertical, wrist roll = θ − pan. Of the solutions
        within the joint limits, the one nearest `q_ref_rad` (else: forward pan, elbow up,
        smallest roll) is returned; yaws θ + 2πk/`symmetry_order` count as the same grasp.

        Raises
        ------
        KinematicsError
            The pose is out of reach (by how many mm), or every solution leaves a joint
            outside its limit (naming the joint and by how much).
        """
        if not all(np.isfinite([pose.x_mm, pose.y_mm, pose.z_mm, pose.theta_rad])):
            raise KinematicsError(f"top-down pose must be finite, got {pose}")
        if symmetry_order < 1:
            raise KinematicsError(f"symmetry order must be >= 1, got {symmetry_order}")
        wrist_z = pose.z_mm + self.tool_length_mm + WRIST_MM - BASE_HEIGHT_MM
        bearing = float(np.arctan2(pose.y_mm, pose.x_mm))
        r = float(np.hypot(pose.x_mm, pose.y_mm))
        d = float(np.hypot(r, wrist_z))
        a, b = UPPER_ARM_MM, FOREARM_MM
        if d > a + b:
            raise KinematicsError(
                f"top-down pose {pose.describe()} is out of reach: the wrist-pitch joint would "
                f"be {d:.1f} mm from the shoulder, {d - (a + b):.1f} mm beyond the arm's "
                f"{a + b:.1f} mm"
            )
        if d < abs(a - b):
            raise KinematicsError(
                f"top-down pose {pose.describe()} is too close to the shoulder: the wrist-pitch "
                f"joint would be {d:.1f} mm from it, {abs(a - b) - d:.1f} mm inside the arm's "
                f"{abs(a - b):.1f} mm minimum"
            )
        cos_elbow = np.clip((d * d - a * a - b * b) / (2 * a * b), -1.0, 1.0)
        rows, ranks = [], []
        for reverse, pan in ((False, bearing), (True, float(_wrap(bearing + np.pi)))):
            planar_r = -r if reverse else r
            for elbow_down in (False, True):
                q3 = float(np.arccos(cos_elbow)) * (1.0 if elbow_down else -1.0)
                q2 = float(
                    _wrap(
                        np.arctan2(wrist_z, planar_r)
                        - np.arctan2(b * np.sin(q3), a + b * np.cos(q3))
                    )
                )
                q4 = float(_wrap(q2 + q3 + np.pi / 2))
                for k in range(symmetry_order):
                    roll = float(_wrap(pose.theta_rad + 2 * np.pi * k / symmetry_order - pan))
                    for q5 in (roll - 2 * np.pi, roll, roll + 2 * np.pi):
                        rows.append((pan, q2, q3, q4, q5))
                        ranks.append((reverse, elbow_down, abs(q5)))
        q = np.array(rows)
        excess = np.maximum(q - UPPER_RAD, 0) + np.maximum(LOWER_RAD - q, 0)
        valid = np.flatnonzero(np.all(excess <= LIMIT_TOL_RAD, axis=1))
        if len(valid) == 0:
            best = q[int(np.argmin(excess.sum(axis=1)))]
            detail = "; ".join(v.describe() for v in position_violations(best))
            raise KinematicsError(
                f"top-down pose {pose.describe()} is outside the limits: {detail}"
            )
        if q_ref_rad is not None:
            distance = np.abs(q[valid] - np.asarray(q_ref_rad, dtype=np.float64)).sum(axis=1)
            return q[valid[int(np.argmin(distance))]]
        return q[min(valid, key=lambda i: ranks[i])]
