"""Options of the replay stage (config section ``replay``): how a plan becomes a pick."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, is_dataclass

from cagepipe.arm.replay_settings import ReplaySettings
from cagepipe.arm.trajectory import ACCELERATION_MIN_RAD_S2, VELOCITY_SCALE_MIN, MotionLimits
from cagepipe.errors import CagepipeError, ConfigError
from cagepipe.options import require
from cagepipe.physics.pick import PhysicsSettings


def physics_defaults() -> dict:
    """PhysicsSettings' defaults as the flat mapping of ``replay.physics``."""
    d = PhysicsSettings()
    flat = {}
    for part in (d.contact, d.criteria, d):
        for f in fields(part):
            value = getattr(part, f.name)
            if not is_dataclass(value):
                flat[f.name] = value
    return flat


@dataclass(frozen=True)
class PlanarPose:
    """A pose on the plate in the arm base frame (``replay.place``, ``replay.goal``)."""

    x_mm: float
    y_mm: float
    theta_rad: float = 0.0

    def as_tuple(self) -> tuple[float, float, float]:
        """(x_mm, y_mm, theta_rad)."""
        return (self.x_mm, self.y_mm, self.theta_rad)


@dataclass(frozen=True)
class ReplayOptions:
    """`cagepipe replay`'s settings, built from config section ``replay`` (lengths in mm).

    Attributes
    ----------
    tool_length_mm : float
        The mounted hand's length, flange to finger tips.
    grasp_height_mm : float
        Finger tips above the plate at the pre-grasp and at the put-down (>= 0: the plate).
    approach_height_mm, lift_height_mm : float
        Approach point above the pre-grasp; carry height above the plate.
    place, goal : PlanarPose
        Where a shape-set object is put on the plate; where it is put down.
    velocity_scale : float
        Fraction [0.01, 1] of the joint velocity limits used.
    acceleration_rad_s2 : float
        Joint acceleration limit.
    control_rate_hz : float
        Control rate of the sim driver (its memory is checked against the run's length).
    physics : dict
        Flat physics settings of the mujoco driver (`PhysicsSettings.from_mapping`).
    """

    WORKFLOW_KEYS = ("driver", "urdf")

    tool_length_mm: float = 90.0
    grasp_height_mm: float = 5.0
    approach_height_mm: float = 40.0
    lift_height_mm: float = 40.0
    place: PlanarPose = field(default_factory=lambda: PlanarPose(250.0, 0.0, 0.0))
    goal: PlanarPose = field(default_factory=lambda: PlanarPose(200.0, -200.0, 0.0))
    velocity_scale: float = 0.5
    acceleration_rad_s2: float = 1.5
    control_rate_hz: float = 100.0
    physics: dict = field(default_factory=lambda: physics_defaults())

    def __post_init__(self) -> None:
        rate = self.control_rate_hz
        require(math.isfinite(rate) and rate > 0, "replay.control_rate_hz", rate, "> 0 Hz")
        require(isinstance(self.physics, dict), "replay.physics", self.physics, "a mapping")
        v = self.velocity_scale
        least = VELOCITY_SCALE_MIN
        require(least <= v <= 1, "replay.velocity_scale", v, f"{least:g}..1")
        a = self.acceleration_rad_s2
        least = ACCELERATION_MIN_RAD_S2
        require(a >= least, "replay.acceleration_rad_s2", a, f">= {least:g} rad/s²")
        try:
            PhysicsSettings.from_mapping(self.physics)
        except CagepipeError as exc:
            raise ConfigError(f"replay.physics: {exc}") from None
        self.settings()

    def settings(self):
        """The `arm.replay_settings.ReplaySettings` of these options."""
        return ReplaySettings(
            tool_length_mm=self.tool_length_mm,
            grasp_height_mm=self.grasp_height_mm,
            approach_height_mm=self.approach_height_mm,
            lift_height_mm=self.lift_height_mm,
            place=self.place.as_tuple(),
            goal=self.goal.as_tuple(),
            limits=MotionLimits(
                velocity_scale=self.velocity_scale, acceleration_rad_s2=self.acceleration_rad_s2
            ),
            physics=PhysicsSettings.from_mapping(self.physics),
        )
