"""What the Rerun log of a replay draws: the arm's links, the fingers and the carried object,
sampled on the replay timeline (arm base frame, mm)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cagepipe.arm.katana import LINK_NAMES
from cagepipe.arm.replay import Replay, hand_of
from cagepipe.arm.urdf import UrdfArm


@dataclass(frozen=True)
class ReplayAnimation:
    """What the Rerun log of a replay draws, sampled on the replay timeline (base frame, mm).

    Attributes
    ----------
    t_s : (F,) float64 ndarray
        Frame times (replay_time).
    link_names : tuple of str
        Links along the arm, base first, the hand's tool frame last.
    link_frames : (F, L, 4, 4) float64 ndarray
        T_base_link of every link at every frame.
    finger_poles_mm : (F, K, 2, 3) float64 ndarray
        Each finger as a segment from its tip up along the hand.
    finger_radius_mm : float
    object_mm : (F, N, 3) float64 ndarray
        The object outline on the plate (it moves with the hand while held).
    goal_mm : (3,) float64 ndarray
        Put-down point of the tool.
    joint_t_s : (M,) float64 ndarray
    joint_q_rad : (M, 5) float64 ndarray
        The executed joint positions, for the joint plots.
    model : str
        Where the link frames come from: the URDF path, or "cagepipe link model".
    """

    t_s: np.ndarray
    link_names: tuple[str, ...]
    link_frames: np.ndarray
    finger_poles_mm: np.ndarray
    finger_radius_mm: float
    object_mm: np.ndarray
    goal_mm: np.ndarray
    joint_t_s: np.ndarray
    joint_q_rad: np.ndarray
    model: str


def animation(
    result: Replay,
    plan: dict,
    *,
    urdf: UrdfArm | None = None,
    urdf_path: str = "",
    rate_hz: float = 10.0,
    finger_length_mm: float = 40.0,
) -> ReplayAnimation:
    """Sample a replayed plan for drawing: links (from `urdf` when given), fingers, object."""
    traj, run, arm = result.trajectory, result.execution, result.arm
    t = np.arange(0.0, traj.duration_s + 1e-9, 1.0 / rate_hz)
    q = np.stack([np.interp(t, run.t_s, c) for c in run.q_rad.T], axis=-1)
    width = np.interp(t, run.t_s, run.width_mm)
    own = arm.frames(q)
    if urdf is None:
        names, frames, model = LINK_NAMES, own, "cagepipe link model"
    else:
        chain = urdf.path_to("katana_motor5_wrist_roll_link")
        per_frame = [urdf.link_frames(qk) for qk in q]
        frames = np.stack(
            [
                np.stack([f[n] for n in chain] + [f[chain[-1]] @ arm.T_flange_tool()])
                for f in per_frame
            ]
        )
        names, model = (*chain, LINK_NAMES[-1]), urdf_path
    tool = frames[:, -1]
    hand = hand_of(plan)
    poles = np.empty((len(t), 4, 2, 3))
    for k in range(len(t)):
        f = hand.formation(float(width[k])).offsets_mm
        tips = np.c_[f[:, 0], -f[:, 1], np.zeros(len(f)), np.ones(len(f))] @ tool[k].T
        tops = (
            np.c_[f[:, 0], -f[:, 1], np.full(len(f), -finger_length_mm), np.ones(len(f))]
            @ tool[k].T
        )
        poles[k, :, 0], poles[k, :, 1] = tips[:, :3], tops[:, :3]
    outline = np.asarray(plan["polygon"]["vertices"], dtype=np.float64)
    start = np.c_[outline, np.zeros(len(outline)), np.ones(len(outline))] @ result.T_base_table.T
    held_from, held_to = traj.phase("squeeze").end_s, traj.phase("release").start_s
    grasp_tool = tool[int(np.argmin(np.abs(t - held_from)))]
    moving = np.clip(t, held_from, held_to)
    carry = [tool[int(np.argmin(np.abs(t - tk)))] @ np.linalg.inv(grasp_tool) for tk in moving]
    obj = np.stack([(start @ c.T)[:, :3] for c in carry])
    goal = result.report["goal_base"]
    return ReplayAnimation(
        t,
        tuple(names),
        frames,
        poles,
        hand.finger_radius_mm,
        obj,
        np.array([goal["x_mm"], goal["y_mm"], goal["z_mm"]]),
        run.t_s,
        run.q_rad,
        model,
    )
