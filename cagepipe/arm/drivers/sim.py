"""`sim` driver: the Katana's joint controllers simulated at a control rate.

Each control cycle reads every joint through its encoder (positions quantised to one count of
the KNI encoder: 51200 counts per turn for motors 1, 4, 5; 94976 for motors 2, 3), and commands
the joint velocity qd_cmd + K·(q_cmd − q_encoder), saturated at the joint's velocity limit. The
hand width follows its command. The joint states (encoder readings) go to joint_states.parquet.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pandas as pd

from cagepipe.arm.drivers import Execution, KatanaDriver, limit_violations
from cagepipe.arm.joint_limits import ENCODER_COUNTS_PER_REV, JOINT_NAMES, VELOCITY_RAD_S
from cagepipe.arm.trajectory import Trajectory
from cagepipe.errors import KinematicsError
from cagepipe.files import atomic_path
from cagepipe.limits import check_memory

_BYTES_PER_STEP = 400
"""Bytes one control step holds: commanded and executed q, qd (5 joints), width, time, file."""


@dataclass(frozen=True)
class SimDriver(KatanaDriver):
    """Simulated execution.

    Attributes
    ----------
    control_rate_hz : float
        Control cycles per second (100: the KNI's 10 ms cycle).
    tracking_gain_per_s : float
        Position feedback gain K of the joint controllers (1/s).
    encoder_resolution : bool
        Quantise the measured positions to one encoder count.
    """

    name: ClassVar[str] = "sim"
    control_rate_hz: float = 100.0
    tracking_gain_per_s: float = 50.0
    encoder_resolution: bool = True

    def __post_init__(self) -> None:
        if not (np.isfinite(self.control_rate_hz) and self.control_rate_hz > 0):
            raise KinematicsError(f"control rate must be > 0 Hz, got {self.control_rate_hz}")
        dt_gain = self.tracking_gain_per_s / self.control_rate_hz
        if not 0 < dt_gain <= 1:
            raise KinematicsError(
                f"tracking gain {self.tracking_gain_per_s}/s must be in (0, control rate "
                f"{self.control_rate_hz} Hz] for a stable controller"
            )

    def encoder(self, q_rad: np.ndarray) -> np.ndarray:
        """Positions as the encoders report them (rad)."""
        if not self.encoder_resolution:
            return q_rad
        count = 2 * np.pi / ENCODER_COUNTS_PER_REV
        return np.round(q_rad / count) * count

    def simulate(self, trajectory: Trajectory) -> Execution:
        """Run the control loop over the trajectory; writes nothing."""
        dt = 1.0 / self.control_rate_hz
        samples = trajectory.duration_s / dt + 1
        check_memory(
            f"control rate {self.control_rate_hz:g} Hz over {trajectory.duration_s:.3g} s "
            f"({samples:.3g} steps)",
            samples * _BYTES_PER_STEP,
            fix="lower --control-rate",
        )
        n = int(np.ceil(trajectory.duration_s / dt)) + 1
        t = np.arange(n) * dt
        q_cmd, qd_cmd, width = trajectory.at(t)
        q = np.empty((n, 5))
        qd = np.zeros((n, 5))
        q[0] = trajectory.q_rad[0]
        for k in range(n - 1):
            v = qd_cmd[k] + self.tracking_gain_per_s * (q_cmd[k] - self.encoder(q[k]))
            qd[k] = np.clip(v, -VELOCITY_RAD_S, VELOCITY_RAD_S)
            q[k + 1] = q[k] + qd[k] * dt
        violations = limit_violations(
            trajectory.t_s, trajectory.q_rad, trajectory.qd_rad_s, stream="command"
        ) + limit_violations(t, q, qd, stream="executed")
        return Execution(t, q, width, "simulated", violations)

    def execute(self, trajectory: Trajectory, out_dir: Path) -> Execution:
        """Simulate, and write out_dir/joint_states.parquet (t_s, encoder rad, hand_width_mm)."""
        run = self.simulate(trajectory)
        table = pd.DataFrame({"t_s": run.t_s})
        measured = self.encoder(run.q_rad)
        for k, name in enumerate(JOINT_NAMES):
            table[name] = measured[:, k]
        table["hand_width_mm"] = run.width_mm
        path = Path(out_dir) / "joint_states.parquet"
        with atomic_path(path) as tmp:
            table.to_parquet(tmp, index=False)
        return Execution(
            run.t_s,
            run.q_rad,
            run.width_mm,
            run.source,
            run.limit_violations,
            {"joint_states": str(path)},
        )
