"""Where the plate is in the arm base frame: T_base_table, and poses and outlines moved between
the table frame (a plan's, plate at z = 0) and the arm base frame (the replay's). Millimetres
and radians.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cagepipe.arm.katana import TopDownPose
from cagepipe.arm.replay_settings import ReplaySettings
from cagepipe.errors import InputFileError, PlanError
from cagepipe.files import read_json
from cagepipe.geometry.polygon import Polygon, polygon_from_json

BASE_CLEARANCE_MM = 100.0
CAPTURE_MATCH_MM = 1.0
_MAX_TILT_DEG = 5.0


def _planar(x_mm: float, y_mm: float, theta_rad: float) -> np.ndarray:
    t = np.eye(4)
    c, s = np.cos(theta_rad), np.sin(theta_rad)
    t[:2, :2] = [[c, -s], [s, c]]
    t[:2, 3] = (x_mm, y_mm)
    return t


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
