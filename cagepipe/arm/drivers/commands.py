"""What the ROS drivers send: the arm and hand trajectories as JointTrajectory commands.

Two trajectory_msgs/JointTrajectory messages with a zero header stamp (start on receipt) and a
shared time_from_start clock:
- ARM_TOPIC: the five Katana joints (katana_driver names), positions and velocities;
- HAND_TOPIC: the hand's actuator, which is the Katana gripper motor: the width range of the
  hand mapped linearly onto the finger joint range (closed −0.44 rad .. open 0.30 rad), sent
  to both finger joints (the left finger mimics the right). That topic and map are our own.
Every value is an angle (rad) or a time (s). `CommandDriver` is the base of the drivers that
record these commands instead of moving anything (`ros2` MCAP, `ros1` bag).
"""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from cagepipe.arm.drivers import Execution, KatanaDriver, limit_violations
from cagepipe.arm.joint_limits import JOINT_NAMES
from cagepipe.arm.trajectory import Trajectory
from cagepipe.geometry.formation import Hand

ARM_TOPIC = "/katana_arm_controller/command"
HAND_TOPIC = "/katana_hand_controller/command"
HAND_JOINT_NAMES = ("katana_r_finger_joint", "katana_l_finger_joint")
FINGER_CLOSED_RAD = -0.44
FINGER_OPEN_RAD = 0.30
JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"


def finger_angle_rad(width_mm, hand: Hand) -> np.ndarray:
    """Finger joint angle commanding hand width `width_mm` (clipped to the hand's range)."""
    w = np.clip(np.asarray(width_mm, dtype=np.float64), hand.width_min_mm, hand.width_max_mm)
    frac = (w - hand.width_min_mm) / (hand.width_max_mm - hand.width_min_mm)
    return FINGER_CLOSED_RAD + frac * (FINGER_OPEN_RAD - FINGER_CLOSED_RAD)


def joint_trajectory(names, t_s, positions, velocities) -> dict:
    """A JointTrajectory as nested values (ROS 2 field names; the ROS 1 writer adds `seq`)."""

    def duration(t: float) -> dict:
        ns = round(t * 1e9)
        return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}

    points = [
        {
            "positions": [float(v) for v in p],
            "velocities": [float(v) for v in v_row],
            "accelerations": [],
            "effort": [],
            "time_from_start": duration(float(t)),
        }
        for t, p, v_row in zip(t_s, positions, velocities, strict=True)
    ]
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": list(names),
        "points": points,
    }


@dataclass(frozen=True)
class CommandDriver(KatanaDriver):
    """Records the arm and hand commands in `file_name`; the executed motion is the commanded one.

    Attributes
    ----------
    hand : Hand
        The mounted hand, for its width range.
    """

    file_name: ClassVar[str]
    hand: Hand = field(default_factory=Hand)

    def execute(self, trajectory: Trajectory, out_dir: Path) -> Execution:
        """Write the arm and hand commands; returns the commanded motion and its violations."""
        finger = finger_angle_rad(trajectory.width_mm, self.hand)
        finger_rate = np.gradient(finger, trajectory.t_s)
        arm = joint_trajectory(JOINT_NAMES, trajectory.t_s, trajectory.q_rad, trajectory.qd_rad_s)
        hand = joint_trajectory(HAND_JOINT_NAMES, trajectory.t_s, np.c_[finger, finger],
                                np.c_[finger_rate, finger_rate])  # fmt: skip
        path = Path(out_dir) / self.file_name
        self.write(path, {ARM_TOPIC: arm, HAND_TOPIC: hand})
        violations = limit_violations(
            trajectory.t_s, trajectory.q_rad, trajectory.qd_rad_s, stream="command"
        )
        return Execution(
            trajectory.t_s,
            trajectory.q_rad,
            trajectory.width_mm,
            "commanded",
            violations,
            {"trajectory": str(path)},
        )

    @abstractmethod
    def write(self, path: Path, commands: dict[str, dict]) -> None:
        """Write the JointTrajectory `commands` (topic → message) to `path`, atomically."""
