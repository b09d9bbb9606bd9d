"""Per frame: the cloud in the base (table) frame, its plate plane (range-calibrated), the
points above it, their connected clusters in the image grid and the selected target."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from cagepipe.errors import CaptureError
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.sensing.plane import Plane, fit_plane, range_calibrated
from cagepipe.sensing.sr4000 import Capture


@dataclass(frozen=True)
class FrameResult:
    """What perception saw in one frame (for quality figures and the Rerun log).

    Attributes
    ----------
    t_ns : int
    points_base_mm : (H, W, 3) float64 ndarray
        The cloud in the base frame after the range calibration (NaN where invalid).
    plane : Plane or None
    candidate : (H, W) bool ndarray
        Pixels above the plane.
    target : (H, W) bool ndarray
        Pixels of the selected target.
    n_valid, n_plane, n_candidate, n_target : int
        Point counts.
    n_clusters : int
    top_height_mm : float
        Median height of the target's inner pixels (NaN without target).
    inner_heights_mm : (M,) float64 ndarray
        Heights of the target's inner pixels (those not on its image outline).
    reason : str or None
        Why the frame has no target.
    """

    t_ns: int
    points_base_mm: np.ndarray
    plane: Plane | None
    candidate: np.ndarray
    target: np.ndarray
    n_valid: int
    n_plane: int
    n_candidate: int
    n_target: int
    n_clusters: int
    top_height_mm: float
    inner_heights_mm: np.ndarray
    reason: str | None = None


def frame_result(frame, T: np.ndarray, options: PerceptionOptions, rng) -> FrameResult:
    """What perception sees in one frame (`FrameResult`); T = T_base_camera (mm)."""
    valid = np.isfinite(frame.xyz_mm[..., 2])  # an invalid point is NaN in x, y and z
    points = frame.xyz_mm[valid].astype(np.float64) @ T[:3, :3].T + T[:3, 3]
    n_valid = len(points)
    base = np.full(frame.xyz_mm.shape, np.nan)
    base[valid] = points
    empty = np.zeros(valid.shape, dtype=bool)

    def without(reason, plane=None, n_plane=0, candidate=empty, n_clusters=0):
        return FrameResult(
            frame.t_ns,
            base,
            plane,
            candidate,
            empty,
            n_valid,
            n_plane,
            int(candidate.sum()),
            0,
            n_clusters,
            float("nan"),
            np.empty(0),
            reason,
        )

    if n_valid < options.min_valid_points:
        return without(f"{n_valid} valid points (fewer than {options.min_valid_points})")
    plane = fit_plane(points, tolerance_mm=options.plane_tolerance_mm, rng=rng)
    if plane is None:
        return without("no table plane holds a third of the points")
    if options.calibrate_range:
        points, plane = range_calibrated(points, plane, T[:3, 3], options.plate_z_mm)
        base[valid] = points
    height = np.full(valid.shape, np.nan)
    height[valid] = plane.height_mm(points)
    n_plane = int(np.sum(np.abs(height) < options.plane_tolerance_mm))
    candidate = valid & (height > options.min_height_mm)
    _, labels, stats, _ = cv2.connectedComponentsWithStats(
        candidate.astype(np.uint8), connectivity=8
    )
    sizes = stats[1:, cv2.CC_STAT_AREA]
    order = np.argsort(-sizes, kind="stable")
    order = order[sizes[order] >= options.min_cluster_px]
    if len(order) <= options.target:
        top = float(np.nanmax(height)) if n_valid else float("nan")
        return without(
            f"nothing above the plate (clusters: {len(order)}, highest point {top:.1f} mm)",
            plane,
            n_plane,
            candidate,
            len(order),
        )
    label = order[options.target] + 1
    x0, y0, w, h = stats[label, :4]
    cluster = labels == label
    if x0 == 0 or y0 == 0 or x0 + w == labels.shape[1] or y0 + h == labels.shape[0]:
        return without("the target leaves the field of view", plane, n_plane, candidate, len(order))
    inner = cv2.erode(cluster.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    inner_heights = height[inner if inner.any() else cluster]
    top_height = float(np.median(inner_heights))
    # mixed pixels count when they see the object over more than half their area
    target = cluster & (height > 0.5 * top_height)
    return FrameResult(
        frame.t_ns,
        base,
        plane,
        candidate,
        target,
        n_valid,
        n_plane,
        int(candidate.sum()),
        int(target.sum()),
        len(order),
        top_height,
        inner_heights,
    )


def frame_results(capture: Capture, options: PerceptionOptions) -> list[FrameResult]:
    """Plate plane and target cluster of every frame (base frame, mm).

    Raises
    ------
    CaptureError
        No camera transform, or no frame with `options.min_valid_points` valid points.
    """
    T = capture.T_base_camera
    if T is None:
        raise CaptureError(
            f"{capture.name or 'capture'}: no camera transform to frame "
            f"{capture.camera_frame!r}; give a calibration file"
        )
    rng = np.random.default_rng(options.seed)
    frames = [frame_result(f, T, options, rng) for f in capture.frames]
    readable = [f for f in frames if f.plane is not None or f.n_valid >= options.min_valid_points]
    if not readable:
        raise CaptureError(
            f"{capture.name or 'capture'}: no frame has {options.min_valid_points} valid points "
            f"(valid per frame: {', '.join(str(f.n_valid) for f in frames)}; all NaN?)"
        )
    return frames


def plane_quality(frames: list[FrameResult]) -> dict:
    """Median plate-plane fit of the frames: rms (mm), inlier fraction, tilt (deg), plate z."""
    planes = [f.plane for f in frames if f.plane is not None]
    if not planes:
        return dict.fromkeys(
            ("plane_rms_mm", "plane_inlier_fraction", "plane_tilt_deg", "fitted_plate_z_mm")
        )
    tilt = np.degrees(np.arccos(min(1.0, np.median([p.normal[2] for p in planes]))))
    return {
        "plane_rms_mm": round(float(np.median([p.rms_mm for p in planes])), 3),
        "plane_inlier_fraction": round(float(np.median([p.inlier_fraction for p in planes])), 3),
        "plane_tilt_deg": round(float(tilt), 3),
        "fitted_plate_z_mm": round(float(-np.median([p.fitted_offset_mm for p in planes])), 3),
    }
