"""Run a pick in a MuJoCo scene: the hand follows a prescribed path, the fingers squeeze.

The hand's four joints (x, y, z, yaw) are set from the path at every step, positions and
velocities both, so the contact solver sees the hand's true motion and the hand behaves as a
kinematic body (the arm stays kinematic). The width actuator follows the path's width, except
that during and after the squeeze it is commanded `overtravel_mm` further closed: a position-
controlled gripper squeezes with its force limit only when told to close past the contact.

Millimetres, radians, seconds; the world is the arm base frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from cagepipe.errors import PhysicsError
from cagepipe.physics.hand_path import HandPath
from cagepipe.physics.scene import Scene

_MM = 1e-3

STEPS_MAX = 1_000_000
"""Most integration steps of one pick (2000 s of physics at the default 2 ms step, about a
minute of CPU); a longer path is a typo in the hold, the timestep or the motion limits."""


@dataclass(frozen=True, eq=False)
class Simulation:
    """What happened in a simulated pick, sampled at `sample_hz` (world frame, mm, N).

    Peaks (penetration, force) are those of the samples, not of every integration step.

    Attributes
    ----------
    t_s : (S,) float64 ndarray
        Sample times (the path's clock: sim_time).
    object_mm : (S, 3) float64 ndarray
        Object body origin (its outline's centroid on its base).
    object_rot : (S, 3, 3) float64 ndarray
        R_world_object.
    hand_mm : (S, 3) float64 ndarray
    hand_yaw_rad : (S,) float64 ndarray
    width_mm : (S,) float64 ndarray
        The fingers' actual width (finger 0's joint).
    fingers_mm : (S, K, 3) float64 ndarray
        Finger tip centres (world), each finger where its own joint put it.
    finger_contact : (S, K) bool ndarray
        Finger k touches the object.
    penetration_mm : (S,) float64 ndarray
        Deepest finger–object penetration (0 without contact).
    force_n : (S,) float64 ndarray
        Largest normal force of one finger on the object (summed over its contacts).
    contact_points_mm, contact_forces_n : list of (C, 3) float64 ndarray
        Per sample, every finger–object contact and the force on the object (world).
    steps : int
        Integration steps taken.
    """

    t_s: np.ndarray
    object_mm: np.ndarray
    object_rot: np.ndarray
    hand_mm: np.ndarray
    hand_yaw_rad: np.ndarray
    width_mm: np.ndarray
    fingers_mm: np.ndarray
    finger_contact: np.ndarray
    penetration_mm: np.ndarray
    force_n: np.ndarray
    contact_points_mm: list = field(default_factory=list)
    contact_forces_n: list = field(default_factory=list)
    steps: int = 0

    def index(self, t_s: float) -> int:
        """The sample nearest to time t_s."""
        return int(np.argmin(np.abs(self.t_s - t_s)))


def width_command(path: HandPath, t_s: np.ndarray, overtravel_mm: float) -> np.ndarray:
    """Commanded width at t_s: the path's, closed `overtravel_mm` further from the squeeze on
    (ramped in over the squeeze, so an open hand is commanded exactly)."""
    squeeze = path.phase("squeeze")
    _, _, width = path.at(t_s)
    w_open, w_grasp = path.at(np.array([squeeze.start_s, squeeze.end_s]))[2]
    if abs(w_open - w_grasp) > 1e-9:
        ramp = np.clip((w_open - width) / (w_open - w_grasp), 0.0, 1.0)
    else:
        ramp = np.ones_like(width)
    ramp = np.where(t_s < squeeze.start_s, 0.0, np.where(t_s >= squeeze.end_s, 1.0, ramp))
    return width - overtravel_mm * ramp


def simulate(
    scene: Scene, path: HandPath, *, overtravel_mm: float = 10.0, sample_hz: float = 100.0
) -> Simulation:
    """Run `path` in `scene` from its first to its last time; see the module docstring."""
    if overtravel_mm < 0:
        raise PhysicsError(f"squeeze overtravel must be >= 0 mm, got {overtravel_mm}")
    model = scene.model
    dt = model.opt.timestep
    every = max(round(1.0 / (sample_hz * dt)), 1)
    duration_s = path.t_s[-1] - path.t_s[0]
    if not duration_s / dt <= STEPS_MAX:  # also refuses NaN
        raise PhysicsError(
            f"a pick of {duration_s:.4g} s at timestep_s = {dt:g} is {duration_s / dt:.3g} steps, "
            f"more than the limit of {STEPS_MAX}; shorten hold_s, raise timestep_s or the "
            "velocity scale"
        )
    n = int(np.ceil(duration_s / dt))
    t = path.t_s[0] + dt * np.arange(n + 1)
    xyz, yaw, _ = path.at(t)
    q_hand = np.c_[xyz * _MM, yaw]
    v_hand = np.gradient(q_hand, dt, axis=0)
    ctrl = scene.width_ctrl(width_command(path, t, overtravel_mm))
    data = mujoco.MjData(model)
    hand = scene.hand
    speeds = np.hypot(*hand.rate.T)
    k_fingers = len(speeds)
    f0 = scene.finger_qpos
    hq, hv = slice(scene.hand_qpos, scene.hand_qpos + 4), slice(scene.hand_dof, scene.hand_dof + 4)
    data.qpos[hq] = q_hand[0]
    data.qpos[f0 : f0 + k_fingers] = speeds * (path.width_mm[0] - hand.width_max_mm) * _MM
    data.ctrl[0] = ctrl[0]
    mujoco.mj_forward(model, data)
    finger_of = np.full(model.ngeom, -1)
    finger_of[scene.finger_geoms] = np.arange(len(scene.finger_geoms))
    is_object = np.zeros(model.ngeom, bool)
    is_object[scene.object_geoms] = True
    samples = []
    wrench = np.zeros(6)
    for i in range(n + 1):
        data.qpos[hq] = q_hand[i]
        data.qvel[hv] = v_hand[i]
        data.ctrl[0] = ctrl[i]
        sample = i % every == 0
        if sample:
            width = hand.width_max_mm + data.qpos[f0] / _MM / speeds[0]
        if i < n:
            mujoco.mj_step(model, data)  # positions and contacts stay those of the step's start
        else:
            mujoco.mj_forward(model, data)
        if sample:
            samples.append(
                _sample(scene, data, t[i], q_hand[i], width, finger_of, is_object, wrench)
            )
    cols = list(zip(*samples, strict=True))
    return Simulation(*(np.array(c) for c in cols[:10]), list(cols[10]), list(cols[11]), steps=n)


def _sample(scene: Scene, data, t, q_hand, width, finger_of, is_object, wrench):
    """One recorded state, from the positions and contacts of the last forward pass.
    `finger_of`: (ngeom,) finger index of each geom (-1: none); `is_object`: (ngeom,) bool."""
    k_fingers = len(scene.finger_geoms)
    contact = np.zeros(k_fingers, bool)
    points, forces = [], []
    depth = 0.0
    push = np.zeros(k_fingers)
    con = data.contact
    g1, g2 = con.geom1, con.geom2
    finger = np.where(finger_of[g1] >= 0, finger_of[g1], finger_of[g2])
    touching = (finger >= 0) & (is_object[g1] | is_object[g2]) & (con.efc_address >= 0)
    for c in np.flatnonzero(touching):
        mujoco.mj_contactForce(scene.model, data, int(c), wrench)
        on_second = con.frame[c].reshape(3, 3).T @ wrench[:3]
        on_object = on_second if is_object[g2[c]] else -on_second
        contact[finger[c]] = True
        depth = max(depth, -float(con.dist[c]) / _MM)
        push[finger[c]] += wrench[0]
        points.append(con.pos[c] / _MM)
        forces.append(on_object)
    tips = data.geom_xpos[scene.finger_geoms] / _MM
    tips[:, 2] = q_hand[2] / _MM
    body = scene.object_body
    return (
        t,
        data.xpos[body] / _MM,
        data.xmat[body].reshape(3, 3).copy(),
        q_hand[:3] / _MM,
        float(q_hand[3]),
        float(width),
        tips,
        contact,
        depth,
        float(push.max()),
        np.array(points).reshape(-1, 3),
        np.array(forces).reshape(-1, 3),
    )
