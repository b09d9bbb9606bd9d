"""Replay a grasp plan on the Katana: plan (table frame) → pick (arm base frame) → driver → report.

Frames: a plan lives in the table frame (plate at z = 0); `table_frame` finds T_base_table
from the plan's `frames`, or from the capture's object pose (its polygon file), or places a
shape-set object (centred at the origin) at `ReplaySettings.place`. Millimetres and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cagepipe import schemas
from cagepipe.arm.drivers import DRIVER_NAMES, Execution, KatanaDriver
from cagepipe.arm.drivers.mujoco import MujocoDriver, PhysicsExecution
from cagepipe.arm.drivers.ros1 import Ros1Driver
from cagepipe.arm.drivers.ros2 import Ros2Driver
from cagepipe.arm.drivers.sim import SimDriver
from cagepipe.arm.katana import LINK_NAMES, Katana, TopDownPose, pose_error
from cagepipe.arm.trajectory import GraspTask, MotionLimits, Trajectory, grasp_trajectory
from cagepipe.arm.urdf import UrdfArm
from cagepipe.errors import InputFileError, KinematicsError, PlanError
from cagepipe.files import read_json, write_json
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon, polygon_from_json
from cagepipe.grasp.plan_file import read_plan
from cagepipe.options import require
from cagepipe.physics.pick import PhysicsSettings

REPORT_VERSION = 1
BASE_CLEARANCE_MM = 100.0
CAPTURE_MATCH_MM = 1.0
_MAX_TILT_DEG = 5.0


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


def hand_of(plan: dict) -> Hand:
    """The plan's hand (fields it lacks take Hand's defaults)."""
    return Hand.from_json(plan.get("hand", {}), source="plan hand")


def _planar(x_mm: float, y_mm: float, theta_rad: float) -> np.ndarray:
    t = np.eye(4)
    c, s = np.cos(theta_rad), np.sin(theta_rad)
    t[:2, :2] = [[c, -s], [s, c]]
    t[:2, 3] = (x_mm, y_mm)
    return t


def write_report(path: str | Path, report: dict) -> None:
    """Check `report` against the ``replay_report`` contract and write it atomically."""
    write_json(path, schemas.check(report, "replay_report", source=f"replay report {path}"))


def read_report(path: str | Path) -> dict:
    """Read and check a replay report (`write_report`)."""
    return schemas.check(read_json(path), "replay_report", source=str(path))


def read_capture_pose(path: str | Path) -> tuple[float, float, float]:
    """(x_mm, y_mm, theta_rad) of a capture's object frame in the arm base frame.

    Read from the `pose` of a capture's polygon file (results/polygons/{capture}.json).
    """
    polygon = read_json(path)  # only the pose is needed: a pose-only file is enough
    try:
        pose = polygon["pose"]
        return float(pose["x_mm"]), float(pose["y_mm"]), float(pose["theta_rad"])
    except (KeyError, TypeError, ValueError):
        raise InputFileError(
            f"{path}: no object pose (pose.x_mm, y_mm, theta_rad): is it a capture's polygon "
            f"with a target?"
        ) from None


def table_frame(
    plan: dict, settings: ReplaySettings, *, capture_pose: tuple[float, float, float] | None = None
) -> tuple[np.ndarray, str]:
    """(T_base_table (4, 4) mm, how it was found).

    In order: the plan's `frames` ("plan frames"); with `capture_pose` (the capture's object
    frame in the base frame), the plan's object centroid tells which frame the plan is in:
    at the capture's pose → "arm base", at the origin → "capture pose"; without one, an
    object on the arm's own base (a shape set's, centred at the origin) is placed at
    `settings.place` ("placed"); otherwise the table frame is the arm base frame ("arm base").
    """
    if "frames" in plan:
        return np.asarray(plan["frames"]["T_base_table"], dtype=np.float64), "plan frames"
    polygon = polygon_from_json(plan["polygon"], source="plan polygon")
    centre = np.array(polygon.geometry.centroid.coords[0])
    if capture_pose is not None:
        x, y, th = capture_pose
        if np.hypot(*(centre - (x, y))) <= CAPTURE_MATCH_MM:
            return np.eye(4), "arm base"
        if np.hypot(*centre) <= CAPTURE_MATCH_MM:
            return _planar(x, y, th), "capture pose"
        raise PlanError(
            f"the plan's object centroid ({centre[0]:.1f}, {centre[1]:.1f}) mm is neither at the "
            f"capture's object pose ({x:.1f}, {y:.1f}) mm nor at its object-frame origin: is it "
            f"the plan of that capture?"
        )
    if np.hypot(*centre) < BASE_CLEARANCE_MM:
        return _planar(*settings.place), "placed"
    return np.eye(4), "arm base"


def to_base(
    T_base_table: np.ndarray, x_mm: float, y_mm: float, theta_rad: float, height_mm: float
) -> TopDownPose:
    """A formation pose on the plate (table frame) as a top-down tool pose in the base frame."""
    tilt = np.degrees(np.arccos(np.clip(T_base_table[2, 2], -1, 1)))
    if tilt > _MAX_TILT_DEG:
        raise PlanError(
            f"the plate is tilted {tilt:.1f}° in the arm base frame; top-down grasps need a "
            f"level plate (<= {_MAX_TILT_DEG}°)"
        )
    p = T_base_table @ np.array([x_mm, y_mm, height_mm, 1.0])
    axis = T_base_table[:3, :3] @ np.array([np.cos(theta_rad), np.sin(theta_rad), 0.0])
    return TopDownPose(float(p[0]), float(p[1]), float(p[2]), float(np.arctan2(axis[1], axis[0])))


def base_to_table(polygon: Polygon, T_base_table: np.ndarray) -> Polygon:
    """An outline on the plate given in the arm base frame, in the table frame."""
    v = polygon.vertices_mm
    homogeneous = np.c_[v, np.zeros(len(v)), np.ones(len(v))]
    return Polygon((homogeneous @ np.linalg.inv(T_base_table).T)[:, :2])


def grasp_task(plan: dict, settings: ReplaySettings, T_base_table: np.ndarray) -> GraspTask:
    """The pick of a planned plan in the arm base frame."""
    pre = plan["pregrasp"]
    hand = hand_of(plan)
    gx, gy, gth = settings.goal
    return GraspTask(
        pregrasp=to_base(
            T_base_table, pre["x_mm"], pre["y_mm"], pre["theta_rad"], settings.grasp_height_mm
        ),
        goal=TopDownPose(gx, gy, settings.grasp_height_mm, gth),
        pregrasp_width_mm=float(pre["width_mm"]),
        grasp_width_mm=float(plan["grasp_width_mm"]),
        approach_height_mm=settings.approach_height_mm,
        lift_height_mm=settings.lift_height_mm,
        symmetry_order=hand.formation(float(pre["width_mm"])).rotation_order(),
    )


def tracking_error(
    arm: Katana, trajectory: Trajectory, execution: Execution
) -> tuple[float, float]:
    """Largest distance (mm) and rotation (deg) of the executed tool pose from the commanded one."""
    done = arm.tool_pose(execution.q_rad)
    wanted = arm.tool_pose(trajectory.at(execution.t_s)[0])
    distance = np.linalg.norm(done[:, :3, 3] - wanted[:, :3, 3], axis=-1)
    relative = np.einsum("nji,njk->nik", wanted[:, :3, :3], done[:, :3, :3])
    cos_angle = np.clip((np.trace(relative, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return float(distance.max()), float(np.degrees(np.arccos(cos_angle)).max())


def make_driver(
    name: str,
    hand: Hand,
    *,
    control_rate_hz: float = 100.0,
    polygon: Polygon | None = None,
    T_base_table: np.ndarray | None = None,
    arm: Katana | None = None,
    physics: PhysicsSettings | None = None,
) -> KatanaDriver:
    """The backend called `name` (one of DRIVER_NAMES); `mujoco` needs the object `polygon`
    (table frame) and `T_base_table`."""
    if name == "sim":
        return SimDriver(control_rate_hz=control_rate_hz)
    if name == "ros2":
        return Ros2Driver(hand=hand)
    if name == "ros1":
        return Ros1Driver(hand=hand)
    if name == "mujoco":
        if polygon is None or T_base_table is None:
            raise InputFileError("the mujoco driver needs the object polygon and T_base_table")
        return MujocoDriver(hand, polygon, np.asarray(T_base_table, dtype=np.float64),
                            arm or Katana(), physics or PhysicsSettings())  # fmt: skip
    raise InputFileError(f"unknown driver {name!r}; valid drivers: {', '.join(DRIVER_NAMES)}")


@dataclass(frozen=True)
class Replay:
    """A replayed plan: the report, and what the Rerun log draws (None parts when not run).

    Attributes
    ----------
    report : dict
        The JSON report (see `replay`).
    arm : Katana
    T_base_table : (4, 4) ndarray or None
    trajectory : Trajectory or None
    execution : Execution or None
    """

    report: dict
    arm: Katana
    T_base_table: np.ndarray | None = None
    trajectory: Trajectory | None = None
    execution: Execution | None = None


def replay(
    plan_path: str | Path,
    driver_name: str,
    out_dir: str | Path,
    settings: ReplaySettings | None = None,
    *,
    capture_polygon: str | Path | None = None,
    control_rate_hz: float = 100.0,
    object_polygon: Polygon | None = None,
    object_polygon_base: Polygon | None = None,
) -> Replay:
    """Replay one plan file with one driver and write out_dir/report.json.

    The report holds driver, verdict ("replayed" | "rejected" | "unreachable"), reason,
    reached (pre-grasp within tolerance and no limit violation), pregrasp_error_mm and
    pregrasp_error_deg (of the executed motion at the end of the descend; null when nothing
    ran), limit_violations, goal_error_mm/deg (at the end of the lower), the largest
    tracking_error_max_mm/deg of the executed tool pose from the commanded one, the frames,
    phases and files. `capture_polygon` is the capture's
    polygon file (results/polygons/{capture}.json), whose object pose locates a capture plan
    made in the object frame (see `table_frame`). A rejected plan replays nothing;
    an unreachable one (KinematicsError) is reported with the joint and by how much.
    The `mujoco` driver simulates the object `object_polygon` (the true outline, table frame),
    or `object_polygon_base` (the true outline in the arm base frame, as a simulated capture's
    ground truth gives it), else the plan's (perceived) polygon, and adds the report's
    `physics` section.
    """
    settings = settings or ReplaySettings()
    out_dir = Path(out_dir)
    plan = read_plan(plan_path)
    arm = Katana(tool_length_mm=settings.tool_length_mm)
    report = {
        "version": REPORT_VERSION,
        "plan": str(plan_path),
        "driver": driver_name,
        "reached": False,
        "pregrasp_error_mm": None,
        "pregrasp_error_deg": None,
        "limit_violations": [],
        "tool_length_mm": settings.tool_length_mm,
    }
    if plan["verdict"] == "rejected":
        report |= {"verdict": "rejected", "reason": f"plan rejected: {plan.get('reason', '')}"}
        write_report(out_dir / "report.json", report)
        return Replay(report, arm)
    if driver_name not in DRIVER_NAMES:
        raise InputFileError(
            f"unknown driver {driver_name!r}; valid drivers: {', '.join(DRIVER_NAMES)}"
        )
    pose = None if capture_polygon is None else read_capture_pose(capture_polygon)
    T_base_table, how = table_frame(plan, settings, capture_pose=pose)
    report |= {"table_frame": how, "T_base_table": T_base_table.tolist()}
    task = grasp_task(plan, settings, T_base_table)
    report |= {"pregrasp_base": vars(task.pregrasp), "goal_base": vars(task.goal)}
    try:
        trajectory = grasp_trajectory(arm, task, limits=settings.limits)
    except KinematicsError as exc:
        report |= {"verdict": "unreachable", "reason": str(exc)}
        write_report(out_dir / "report.json", report)
        return Replay(report, arm, T_base_table)
    if object_polygon is None and object_polygon_base is not None:
        object_polygon = base_to_table(object_polygon_base, T_base_table)
    truth = object_polygon is not None
    polygon = object_polygon if truth else polygon_from_json(plan["polygon"], source="plan polygon")
    driver = make_driver(driver_name, hand_of(plan), control_rate_hz=control_rate_hz,
                         polygon=polygon, T_base_table=T_base_table, arm=arm,
                         physics=settings.physics)  # fmt: skip
    execution = driver.execute(trajectory, out_dir)
    at = trajectory.phase("descend").end_s
    error_mm, error_deg = pose_error(
        arm.tool_pose(execution.state_at(at)), task.pregrasp, symmetry_order=task.symmetry_order
    )
    goal_mm, goal_deg = pose_error(
        arm.tool_pose(execution.state_at(trajectory.phase("lower").end_s)), task.goal,
        symmetry_order=task.symmetry_order,
    )  # fmt: skip
    track_mm, track_deg = tracking_error(arm, trajectory, execution)
    reached = (
        error_mm <= settings.tolerance_mm
        and error_deg <= settings.tolerance_deg
        and not execution.limit_violations
    )
    report |= {
        "verdict": "replayed",
        "reason": (
            f"{execution.source} pre-grasp error {error_mm:.3f} mm, {error_deg:.3f}° "
            f"(tolerance {settings.tolerance_mm} mm, {settings.tolerance_deg}°), "
            f"{len(execution.limit_violations)} limit violation(s)"
        ),
        "reached": bool(reached),
        "pregrasp_error_mm": error_mm,
        "pregrasp_error_deg": error_deg,
        "goal_error_mm": goal_mm,
        "goal_error_deg": goal_deg,
        "tracking_error_max_mm": track_mm,
        "tracking_error_max_deg": track_deg,
        "error_source": execution.source,
        "limit_violations": execution.limit_violations,
        "duration_s": trajectory.duration_s,
        "phases": [vars(p) for p in trajectory.phases],
        "files": execution.files,
    }
    if isinstance(execution, PhysicsExecution):
        report["physics"] = physics_report(execution, settings.physics, truth=truth)
    write_report(out_dir / "report.json", report)
    return Replay(report, arm, T_base_table, trajectory, execution)


def physics_report(execution: PhysicsExecution, physics: PhysicsSettings, *, truth: bool) -> dict:
    """The report's `physics` section: the outcome, the object and hand it used, the settings."""
    section = execution.outcome.to_json()
    section["object"] = {
        "outline": "true" if truth else "perceived",
        "height_mm": physics.object_height_mm,
        "density_kg_m3": physics.density_kg_m3,
    }
    if execution.scene is not None:
        scene = execution.scene
        section["object"] |= {
            "mass_kg": scene.obj.mass_kg,
            "convex_pieces": len(scene.object_geoms),
        }
        section["hand"] = {
            "name": scene.hand.name,
            "fingers": len(scene.hand.base_mm),
            "force_limit_n": scene.hand.force_limit_n,
            "finger_length_mm": scene.hand.finger_length_mm,
        }
    section["contact"] = vars(physics.contact)
    section["criteria"] = vars(physics.criteria)
    return section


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
