"""Katana driver backends behind one interface: `sim` (simulated execution), `ros2` (MCAP),
`ros1` (a bag for ROS 1 katana_driver) and `mujoco` (the pick in physics).

A driver takes a finished Trajectory and an output directory, does its work (simulates, or
writes the commands a real katana_driver would receive) and returns an Execution: the joint
positions that result (simulated, or as commanded) and every limit violation it saw.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from cagepipe.arm.joint_limits import JOINT_NAMES, LOWER_RAD, UPPER_RAD, VELOCITY_RAD_S
from cagepipe.arm.trajectory import Trajectory

_TOL = 1e-9
DRIVER_NAMES = ("sim", "ros2", "ros1", "mujoco")


@dataclass(frozen=True)
class Execution:
    """What a driver made of a trajectory.

    Attributes
    ----------
    t_s : (M,) float64 ndarray
        Times of the executed states.
    q_rad : (M, 5) float64 ndarray
        Joint positions (the simulated arm's, or the commanded ones for a recording driver).
    width_mm : (M,) float64 ndarray
        Hand width.
    source : str
        What q_rad is: "simulated" or "commanded".
    limit_violations : list of dict
        One entry per joint, kind and stream: joint, kind ("position" | "velocity"), stream
        ("command" | "executed"), first_t_s, worst value, limit and excess (rad or rad/s).
    files : dict of str to str
        Files written, by role.
    """

    t_s: np.ndarray
    q_rad: np.ndarray
    width_mm: np.ndarray
    source: str
    limit_violations: list[dict] = field(default_factory=list)
    files: dict[str, str] = field(default_factory=dict)

    def state_at(self, t_s: float) -> np.ndarray:
        """The executed configuration (5,) at the state nearest to time t_s."""
        return self.q_rad[int(np.argmin(np.abs(self.t_s - t_s)))]


def limit_violations(t_s, q_rad, qd_rad_s, *, stream: str) -> list[dict]:
    """Every joint that leaves its position or velocity limit in a sampled motion.

    Parameters
    ----------
    t_s : (M,) array
    q_rad, qd_rad_s : (M, 5) arrays
    stream : str
        Label for the report ("command" or "executed").

    Returns
    -------
    list of dict
        Per joint and kind: joint, kind, stream, first_t_s, value (the worst), limit, excess.
    """
    t = np.asarray(t_s)
    q, qd = np.asarray(q_rad), np.asarray(qd_rad_s)
    found = []
    for k, name in enumerate(JOINT_NAMES):
        checks = (
            ("position", q[:, k] - UPPER_RAD[k], UPPER_RAD[k], q[:, k]),
            ("position", LOWER_RAD[k] - q[:, k], LOWER_RAD[k], q[:, k]),
            ("velocity", np.abs(qd[:, k]) - VELOCITY_RAD_S[k], VELOCITY_RAD_S[k], qd[:, k]),
        )
        for kind, excess, limit, value in checks:
            bad = excess > _TOL
            if bad.any():
                worst = int(np.argmax(excess))
                found.append(
                    {
                        "joint": name,
                        "kind": kind,
                        "stream": stream,
                        "first_t_s": float(t[np.argmax(bad)]),
                        "value": float(value[worst]),
                        "limit": float(limit),
                        "excess": float(excess[worst]),
                    }
                )
    return found


class KatanaDriver(ABC):
    """A backend that executes (or records) a Katana trajectory."""

    name: ClassVar[str]

    @abstractmethod
    def execute(self, trajectory: Trajectory, out_dir: Path) -> Execution:
        """Run `trajectory`, writing the backend's files under `out_dir`."""
