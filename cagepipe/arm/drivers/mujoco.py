"""`mujoco` driver: the pick executed in physics, so that "picked up" means picked up.

The arm stays kinematic: the hand is a body that follows the trajectory's tool frame from the
descend to the end of the lift, then holds (`cagepipe.arm.pick_path.path_from_trajectory`);
the carry, lower and release are not simulated. Before the descent an exact clearance check of
the fingers against the object decides "finger landed on the object" without simulating it.
The executed joint motion is the commanded one; the physics outcome goes to the report, and
the sampled states to out_dir/physics_states.parquet. Millimetres, radians, newtons.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
import pandas as pd

from cagepipe.arm.drivers import Execution, KatanaDriver, limit_violations
from cagepipe.arm.katana import Katana
from cagepipe.arm.pick_path import path_from_trajectory
from cagepipe.arm.trajectory import Trajectory
from cagepipe.files import atomic_path
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.parallel_jaw import ParallelJaw
from cagepipe.geometry.polygon import Polygon
from cagepipe.physics.outcome import PhysicsOutcome
from cagepipe.physics.pick import PhysicsSettings, run_pick
from cagepipe.physics.scene import Scene
from cagepipe.physics.simulate import Simulation


@dataclass(frozen=True)
class PhysicsExecution(Execution):
    """An Execution with the physics outcome, scene and simulation (None when not simulated)."""

    outcome: PhysicsOutcome | None = None
    scene: Scene | None = None
    simulation: Simulation | None = None


def pregrasp_in_table(
    arm: Katana, trajectory: Trajectory, T_base_table: np.ndarray
) -> tuple[float, float, float, float]:
    """(x_mm, y_mm, θ_rad, width_mm) of the formation where the descend ends, table frame."""
    at = trajectory.phase("descend").end_s
    q, _, width = trajectory.at(np.array([at]))
    T_table_tool = np.linalg.inv(T_base_table) @ arm.tool_pose(q[0])
    theta = float(np.arctan2(T_table_tool[1, 0], T_table_tool[0, 0]))
    return float(T_table_tool[0, 3]), float(T_table_tool[1, 3]), theta, float(width[0])


@dataclass(frozen=True, eq=False)
class MujocoDriver(KatanaDriver):
    """Physics execution of a pick.

    Attributes
    ----------
    hand : Hand or ParallelJaw
        The hand the plan was made for.
    polygon : Polygon
        The object's outline in the table frame (the true one when known, else the perceived).
    T_base_table : (4, 4) ndarray
    arm : Katana
        For the tool frame of the trajectory.
    settings : PhysicsSettings
    """

    name: ClassVar[str] = "mujoco"
    hand: Hand | ParallelJaw
    polygon: Polygon
    T_base_table: np.ndarray
    arm: Katana = field(default_factory=Katana)
    settings: PhysicsSettings = field(default_factory=PhysicsSettings)

    def execute(self, trajectory: Trajectory, out_dir: Path) -> PhysicsExecution:
        """Simulate the pick; writes out_dir/physics_states.parquet when it was simulated."""
        hand = self.settings.hand_model(self.hand)
        path = path_from_trajectory(self.arm, trajectory, hold_s=self.settings.hold_s)
        pregrasp = pregrasp_in_table(self.arm, trajectory, self.T_base_table)
        result = run_pick(
            self.polygon, hand, path, pregrasp, self.settings, T_base_table=self.T_base_table
        )
        files = {}
        if result.simulation is not None:
            files["physics_states"] = str(_write_states(result.simulation, Path(out_dir)))
        violations = limit_violations(
            trajectory.t_s, trajectory.q_rad, trajectory.qd_rad_s, stream="command"
        )
        return PhysicsExecution(trajectory.t_s, trajectory.q_rad, trajectory.width_mm,
                                "commanded", violations, files, result.outcome, result.scene,
                                result.simulation)  # fmt: skip


def _write_states(sim: Simulation, out_dir: Path) -> Path:
    table = pd.DataFrame({"t_s": sim.t_s})
    for k, axis in enumerate("xyz"):
        table[f"object_{axis}_mm"] = sim.object_mm[:, k]
    for k, axis in enumerate("xyz"):
        table[f"hand_{axis}_mm"] = sim.hand_mm[:, k]
    table["hand_yaw_rad"] = sim.hand_yaw_rad
    table["width_mm"] = sim.width_mm
    table["fingers_in_contact"] = sim.finger_contact.sum(axis=1)
    table["penetration_mm"] = sim.penetration_mm
    table["force_n"] = sim.force_n
    path = out_dir / "physics_states.parquet"
    with atomic_path(path) as tmp:
        table.to_parquet(tmp, index=False)
    return path
