"""Replay a grasp plan on the Katana: plan (table frame) → pick (arm base frame) → driver → report.

Frames: a plan lives in the table frame (plate at z = 0); `cagepipe.arm.frames.table_frame`
finds T_base_table from the plan's `frames`, or from the capture's object pose (its polygon
file), or places a shape-set object (centred at the origin) at `ReplaySettings.place`. The
Rerun log's samples are in `cagepipe.arm.animation`. Millimetres and radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cagepipe import schemas
from cagepipe.arm.drivers import DRIVER_NAMES, Execution, KatanaDriver
from cagepipe.arm.drivers.mujoco import MujocoDriver, PhysicsExecution
from cagepipe.arm.drivers.ros1 import Ros1Driver
from cagepipe.arm.drivers.ros2 import Ros2Driver
from cagepipe.arm.drivers.sim import SimDriver
from cagepipe.arm.frames import base_to_table, read_capture_pose, table_frame, to_base
from cagepipe.arm.katana import Katana, TopDownPose, pose_error
from cagepipe.arm.replay_settings import ReplaySettings
from cagepipe.arm.trajectory import GraspTask, Trajectory, grasp_trajectory
from cagepipe.errors import InputFileError, KinematicsError
from cagepipe.files import read_json, write_json
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon, polygon_from_json
from cagepipe.grasp.plan_file import read_plan
from cagepipe.physics.pick import PhysicsSettings

REPORT_VERSION = 1


def hand_of(plan: dict) -> Hand:
    """The plan's hand (fields it lacks take Hand's defaults)."""
    return Hand.from_json(plan.get("hand", {}), source="plan hand")


def write_report(path: str | Path, report: dict) -> None:
    """Check `report` against the ``replay_report`` contract and write it atomically."""
    write_json(path, schemas.check(report, "replay_report", source=f"replay report {path}"))


def read_report(path: str | Path) -> dict:
    """Read and check a replay report (`write_report`)."""
    return schemas.check(read_json(path), "replay_report", source=str(path))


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
