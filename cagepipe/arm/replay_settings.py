"""How a plan is turned into a pick: the replay's settings (lengths in mm, angles in rad)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from cagepipe.arm.trajectory import MotionLimits
from cagepipe.options import require
from cagepipe.physics.pick import PhysicsSettings


@dataclass(frozen=True)
class ReplaySettings:
    """How a plan is turned into a pick.

    Attributes
    ----------
    tool_length_mm : float
        The mounted hand's length, flange to tool point (see Katana).
    grasp_height_mm : float
        Tool point (finger tips) above the plate at the pre-grasp and at the put-down.
    approach_height_mm, lift_height_mm : float
        Approach point above the pre-grasp; carry height above the plate poses.
    place : (x_mm, y_mm, theta_rad)
        Where a shape-set object (centred at the origin) is put on the plate, arm base frame.
    goal : (x_mm, y_mm, theta_rad)
        Formation pose (arm base frame) where the object is put down.
    tolerance_mm, tolerance_deg : float
        `reached` requires the pre-grasp error within both.
    limits : MotionLimits
    physics : PhysicsSettings
        Object, hand and contact parameters of the `mujoco` driver.
    """

    tool_length_mm: float = 90.0
    grasp_height_mm: float = 5.0
    approach_height_mm: float = 40.0
    lift_height_mm: float = 40.0
    place: tuple[float, float, float] = (250.0, 0.0, 0.0)
    goal: tuple[float, float, float] = (200.0, -200.0, 0.0)
    tolerance_mm: float = 1.0
    tolerance_deg: float = 1.0
    limits: MotionLimits = field(default_factory=MotionLimits)
    physics: PhysicsSettings = field(default_factory=PhysicsSettings)

    def __post_init__(self) -> None:
        for key in ("tool_length_mm", "grasp_height_mm", "approach_height_mm", "lift_height_mm",
                    "tolerance_mm", "tolerance_deg"):  # fmt: skip
            value = getattr(self, key)
            require(math.isfinite(value), f"replay.{key}", value, "a finite number")
        require(self.tool_length_mm > 0, "replay.tool_length_mm", self.tool_length_mm, "> 0 mm")
        require(
            self.grasp_height_mm >= 0,
            "replay.grasp_height_mm",
            self.grasp_height_mm,
            ">= 0 mm (finger tips at or above the plate)",
        )
        for key in ("approach_height_mm", "lift_height_mm", "tolerance_mm", "tolerance_deg"):
            require(getattr(self, key) > 0, f"replay.{key}", getattr(self, key), "> 0")
        for key in ("place", "goal"):
            pose = getattr(self, key)
            require(
                len(pose) == 3 and all(math.isfinite(v) for v in pose),
                f"replay.{key}",
                pose,
                "three finite numbers (x mm, y mm, θ rad)",
            )
