"""The hand's prescribed motion through a pick, as the physics is given it: sampled hand
origin, yaw and width, and the named phases (at least descend, squeeze, lift, hold).

Millimetres, radians, seconds; the world is the arm base frame. Paths are built by the caller
(`cagepipe.arm.pick_path`: a straight pick, or a Katana trajectory's tool frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cagepipe.errors import PhysicsError


@dataclass(frozen=True)
class Phase:
    """A named time interval [start_s, end_s] of a trajectory or a hand path."""

    name: str
    start_s: float
    end_s: float


PATH_PHASES = ("descend", "squeeze", "lift", "hold")


@dataclass(frozen=True, eq=False)
class HandPath:
    """The hand's prescribed motion through a pick.

    Attributes
    ----------
    t_s : (N,) float64 ndarray
        Increasing sample times.
    xyz_mm : (N, 3) float64 ndarray
        Hand origin (finger tips) in the world (arm base) frame.
    yaw_rad : (N,) float64 ndarray
        Formation x axis angle about world z (continuous, not wrapped).
    width_mm : (N,) float64 ndarray
        Commanded hand width.
    phases : tuple of Phase
        At least PATH_PHASES, in order.
    """

    t_s: np.ndarray
    xyz_mm: np.ndarray
    yaw_rad: np.ndarray
    width_mm: np.ndarray
    phases: tuple[Phase, ...]

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, float)
        if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0):
            raise PhysicsError("hand path times must be >= 2 strictly increasing samples")
        names = [p.name for p in self.phases]
        missing = [p for p in PATH_PHASES if p not in names]
        if missing:
            raise PhysicsError(f"hand path lacks phases {missing}; it has {names}")

    def phase(self, name: str) -> Phase:
        """The phase called `name`."""
        return next(p for p in self.phases if p.name == name)

    def at(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(xyz (M, 3), yaw (M,), width (M,)) linearly interpolated at times t_s (clamped)."""
        xyz = np.stack([np.interp(t_s, self.t_s, c) for c in self.xyz_mm.T], axis=-1)
        return xyz, np.interp(t_s, self.t_s, self.yaw_rad), np.interp(t_s, self.t_s, self.width_mm)
