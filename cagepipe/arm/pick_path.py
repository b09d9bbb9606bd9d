"""Hand paths of a pick for the physics (`cagepipe.physics.hand_path.HandPath`): a straight
pick without the arm, or the tool frame of a Katana trajectory. Millimetres, radians, seconds;
the arm base frame."""

from __future__ import annotations

import numpy as np

from cagepipe.arm.katana import Katana
from cagepipe.arm.trajectory import Trajectory, trapezoid
from cagepipe.physics.hand_path import HandPath, Phase


def _hold(path_t, xyz, yaw, width, hold_s: float, sample_s: float):
    n = max(int(np.ceil(hold_s / sample_s)), 1)
    t = path_t[-1] + np.linspace(0.0, hold_s, n + 1)[1:]
    return (np.r_[path_t, t], np.r_[xyz, np.tile(xyz[-1], (n, 1))],
            np.r_[yaw, np.full(n, yaw[-1])], np.r_[width, np.full(n, width[-1])])  # fmt: skip


def straight_pick(
    x_mm: float,
    y_mm: float,
    yaw_rad: float,
    *,
    pregrasp_width_mm: float,
    grasp_width_mm: float,
    plate_z_mm: float = 0.0,
    grasp_height_mm: float = 5.0,
    approach_height_mm: float = 40.0,
    lift_height_mm: float = 50.0,
    hold_s: float = 1.0,
    speed_mm_s: float = 80.0,
    acceleration_mm_s2: float = 400.0,
    hand_speed_mm_s: float = 40.0,
    settle_s: float = 0.1,
) -> HandPath:
    """A pick without the arm: descend onto (x, y, yaw), squeeze, lift straight up, hold."""
    sample = 0.01
    z0 = plate_z_mm + grasp_height_mm
    t1, s1, _ = trapezoid(approach_height_mm, speed_mm_s, acceleration_mm_s2, sample)
    t2, s2, _ = trapezoid(abs(pregrasp_width_mm - grasp_width_mm), hand_speed_mm_s,
                          4 * hand_speed_mm_s, sample)  # fmt: skip
    t3, s3, _ = trapezoid(lift_height_mm, speed_mm_s, acceleration_mm_s2, sample)
    n_settle = max(int(np.ceil(settle_s / sample)), 1)
    settle = np.linspace(0.0, settle_s, n_settle + 1)[1:]
    d_end = t1[-1] + settle_s
    s_end = d_end + t2[-1]
    t = np.r_[t1, t1[-1] + settle, d_end + t2[1:], s_end + t3[1:]]
    z = np.r_[z0 + approach_height_mm - s1, np.full(n_settle, z0), np.full(len(t2) - 1, z0),
              z0 + s3[1:]]  # fmt: skip
    sign = np.sign(grasp_width_mm - pregrasp_width_mm)
    width = np.r_[
        np.full(len(t1) + n_settle, pregrasp_width_mm),
        pregrasp_width_mm + sign * s2[1:],
        np.full(len(t3) - 1, grasp_width_mm),
    ]
    xyz = np.c_[np.full(len(t), x_mm), np.full(len(t), y_mm), z]
    yaw = np.full(len(t), yaw_rad)
    t, xyz, yaw, width = _hold(t, xyz, yaw, width, hold_s, sample)
    l_end = s_end + t3[-1]
    phases = (Phase("descend", 0.0, d_end), Phase("squeeze", d_end, s_end),
              Phase("lift", s_end, l_end), Phase("hold", l_end, l_end + hold_s))  # fmt: skip
    return HandPath(t, xyz, yaw, width, phases)


def path_from_trajectory(arm: Katana, trajectory: Trajectory, *, hold_s: float = 1.0) -> HandPath:
    """The hand's path of a Katana pick: its tool frame from the descend to the end of the lift,
    then `hold_s` at rest (the carry, lower and release are not simulated)."""
    start, end = trajectory.phase("descend").start_s, trajectory.phase("lift").end_s
    keep = (trajectory.t_s >= start - 1e-12) & (trajectory.t_s <= end + 1e-12)
    t = trajectory.t_s[keep]
    tool = arm.tool_pose(trajectory.q_rad[keep])
    yaw = np.unwrap(np.arctan2(tool[:, 1, 0], tool[:, 0, 0]))
    sample = float(np.median(np.diff(t)))
    t, xyz, yaw, width = _hold(t, tool[:, :3, 3], yaw, trajectory.width_mm[keep], hold_s, sample)
    phases = tuple(trajectory.phase(n) for n in ("descend", "squeeze", "lift"))
    return HandPath(t, xyz, yaw, width, (*phases, Phase("hold", end, end + hold_s)))
