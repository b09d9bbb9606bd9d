"""From SR4000 point clouds to the target's calibrated top-view polygon.

Per frame: transform the organised cloud into the arm base (table) frame, fit the table plane
robustly (RANSAC hypotheses scored on a sample, least-squares refit on the inliers), calibrate
the range (scale the cloud about the camera so the plate lies at its known height), keep the
points above it, split them into connected clusters in the image grid and select the target
(largest, or the k-th largest). The frames are fused in a top-view point density (points
projected along the plane normal, counted per pixel footprint, Gaussian-smoothed); its half
level is the outline, whose outer contour is simplified (OpenCV `approxPolyDP`) into the
polygon, in mm, in the base frame (z up, plate at z = 0). The polygon comes with its own
error bound (`error_bound`: the frames' residuals about the fusion, in `quality`). A scene
without a usable target gives the verdict "no_target" with the reason, never a polygon.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np
import shapely

from cagepipe.errors import PolygonError
from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing.error_bound import error_bound
from cagepipe.sensing.frame_segmentation import FrameResult, frame_results, plane_quality
from cagepipe.sensing.outline_error import calibrated_bound_mm, two_way_boundary_p95_mm
from cagepipe.sensing.outline_fit import RefinedOutline, RefinementError, refine_outline
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.sensing.sr4000 import Capture
from cagepipe.sensing.top_view import TopView, frame_outlines, fuse_top_view, trace_outline

POLYGON_FORMAT_VERSION = 2


@dataclass(frozen=True)
class PerceivedPolygon:
    """The perception verdict of a capture.

    Attributes
    ----------
    verdict : {"target", "no_target"}
    reason : str or None
        Why there is no target.
    polygon : Polygon or None
        Top view of the target in the base frame (mm).
    pose_base : (3,) float64 ndarray or None
        (x_mm, y_mm, theta_rad): polygon centroid and principal-axis angle in the base frame.
    height_mm : float
        Target height above the plate (NaN without target).
    mask : (nx, ny) bool ndarray or None
        Fused top view; cell (i, j) centre = mask_origin_mm + (i + .5, j + .5) * cell_mm.
    mask_origin_mm : (2,) float64 ndarray or None
    frames : tuple of FrameResult
    quality : dict
        Figures that say how much to trust the result; `outline_method` is "refined" (the
        model-based fit, `outline_fit`) or "fallback" (the fused top view's outline, with
        `outline_fallback_reason`).
    elapsed_ms : float
        Perception time of the whole capture.
    vertex_covariance_mm2 : (N, 2, 2) float64 ndarray or None
        Covariance of each polygon vertex (base frame, mm²): the fit's, or for the fallback
        an isotropic one of standard deviation error_bound_mm / 1.96.
    """

    verdict: str
    reason: str | None
    polygon: Polygon | None
    pose_base: np.ndarray | None
    height_mm: float
    mask: np.ndarray | None
    mask_origin_mm: np.ndarray | None
    frames: tuple[FrameResult, ...]
    quality: dict = field(default_factory=dict)
    elapsed_ms: float = 0.0
    vertex_covariance_mm2: np.ndarray | None = None

    def to_json(self, *, capture: str, base_frame: str) -> dict:
        """The `results/polygons/{capture}.json` object (schema polygon.schema.yaml)."""
        used = [f for f in self.frames if f.reason is None]
        out = {
            "version": POLYGON_FORMAT_VERSION,
            "capture": capture,
            "frame": base_frame,
            "verdict": self.verdict,
        }
        if self.verdict == "target":
            x, y, th = self.pose_base
            # the object frame: base axes, origin at the polygon's centroid on the plate
            out["vertices"] = (self.polygon.vertices_mm - [x, y]).round(3).tolist()
            out["pose"] = {
                "x_mm": round(float(x), 3),
                "y_mm": round(float(y), 3),
                "theta_rad": 0.0,
                "height_mm": round(float(self.height_mm), 3),
                "principal_axis_rad": round(float(th), 6),
            }
            out["vertices_base_mm"] = self.polygon.vertices_mm.round(3).tolist()
            out["vertex_covariance_mm2"] = self.vertex_covariance_mm2.tolist()
        else:
            out["reason"] = self.reason
        out["point_counts"] = {
            "frames": len(self.frames),
            "frames_used": len(used),
            "valid": int(sum(f.n_valid for f in self.frames)),
            "plane": int(sum(f.n_plane for f in self.frames)),
            "above_plane": int(sum(f.n_candidate for f in self.frames)),
            "target": int(sum(f.n_target for f in self.frames)),
        }
        out["quality"] = self.quality
        out["elapsed_ms"] = round(self.elapsed_ms, 3)
        return out


def _no_target(reason, frames, quality, t0) -> PerceivedPolygon:
    return PerceivedPolygon(
        "no_target",
        reason,
        None,
        None,
        float("nan"),
        None,
        None,
        tuple(frames),
        quality,
        (time.perf_counter() - t0) * 1e3,
    )


def perceive(capture: Capture, *, options: PerceptionOptions | None = None) -> PerceivedPolygon:
    """Detect the target of a capture and extract its calibrated top-view polygon.

    Steps: each frame's plate plane and target cluster (`frame_result`), the plane quality
    of the capture (`plane_quality`), the fused top view of the frames (`fuse_top_view`), the
    target's outline in it (`trace_outline`), and the checks of its size and heights
    (`target_verdict`).

    Parameters
    ----------
    capture : Capture
        Needs `T_base_camera` (from `/tf_static` or a calibration file).
    options : PerceptionOptions, optional

    Returns
    -------
    PerceivedPolygon
        verdict "target" with the polygon (mm, base frame), or "no_target" with the reason.

    Raises
    ------
    CaptureError
        No camera transform, or no frame with enough valid points (e.g. all NaN).
    """
    options = options or PerceptionOptions()
    t0 = time.perf_counter()
    frames = frame_results(capture, options)
    used = [f for f in frames if f.reason is None]
    quality = plane_quality(frames)
    if not used:
        return _no_target(frames[0].reason, frames, quality, t0)
    if len(used) < len(frames):
        quality["frames_skipped"] = [f.reason for f in frames if f.reason is not None]
    view = fuse_top_view(capture, used, options)
    if view is None:
        return _no_target("the frames do not agree on a target", frames, quality, t0)
    contour, vertices = trace_outline(view, options)
    try:
        polygon = Polygon(vertices)
    except PolygonError as exc:
        return _no_target(f"target outline is degenerate ({exc})", frames, quality, t0)
    reason = target_verdict(polygon, vertices, contour, view, used, quality, options)
    if reason is not None:
        return _no_target(reason, frames, quality, t0)
    height = float(np.median([f.top_height_mm for f in used]))
    try:
        if not options.refine_outline:
            raise RefinementError("refinement switched off (capture.refine_outline)")
        refined = _refine(capture, frames, polygon, height, quality, options)
        polygon, height = Polygon(refined.vertices_mm), refined.scene.height_mm
        covariance = refined.covariance_mm2
        bound_mm = calibrated_bound_mm(refined.vertices_mm, covariance, refined.depth_sigma_mm)
        quality |= {"outline_method": "refined", "error_bound_mm": _round(bound_mm)}
    except (RefinementError, PolygonError) as exc:
        bound = error_bound(
            polygon,
            frame_outlines(capture, used, options),
            simplification_mm=quality["simplification_mm"],
            cell_mm=options.cell_mm,
        )
        quality |= bound.to_json()
        quality |= {"outline_method": "fallback", "outline_fallback_reason": str(exc)}
        sigma = (bound.bound_mm if np.isfinite(bound.bound_mm) else quality["simplification_mm"]
                 + options.cell_mm) / 1.96  # fmt: skip
        covariance = np.tile(np.eye(2) * sigma**2, (len(polygon.vertices_mm), 1, 1))
    if capture.truth is not None:
        quality |= two_way_boundary_p95_mm(polygon, Polygon(capture.truth.polygon_table_mm))
    centroid = np.array(polygon.geometry.centroid.coords[0])
    m = cv2.moments(view.mask, binaryImage=True)
    theta = 0.5 * np.arctan2(2 * m["mu11"], m["mu20"] - m["mu02"])
    return PerceivedPolygon(
        "target",
        None,
        polygon,
        np.array([centroid[0], centroid[1], theta]),
        height,
        view.mask.T.astype(bool),
        view.origin_mm,
        tuple(frames),
        quality,
        (time.perf_counter() - t0) * 1e3,
        covariance,
    )


def _refine(
    capture: Capture, frames, polygon: Polygon, height_mm: float, quality: dict, options
) -> RefinedOutline:
    """The model-based outline (`outline_fit.refine_outline`) from the fused top view's; adds
    the fit's figures to `quality`."""
    indices = [i for i, f in enumerate(frames) if f.reason is None]
    target = np.any([frames[i].target for i in indices], axis=0)
    refined = refine_outline(
        capture,
        indices,
        target,
        polygon.vertices_mm,
        height_mm,
        pixel_side_mm=float(np.sqrt(quality["pixel_footprint_mm2"])),
        plate_z_mm=options.plate_z_mm,
    )
    quality |= {
        "fit_reduced_chi2": _round(refined.reduced_chi2),
        "fit_pixels": refined.n_pixels,
        "fit_evaluations": refined.n_evaluations,
        "fit_range_bias_mm": _round(refined.scene.bias_mm),
        "fit_depth_sigma_mm": _round(refined.depth_sigma_mm, 4),
        "n_vertices": len(refined.vertices_mm),
    }
    return refined


def target_verdict(
    polygon: Polygon,
    vertices: np.ndarray,
    contour: np.ndarray,
    view: TopView,
    used: list[FrameResult],
    quality: dict,
    options: PerceptionOptions,
) -> str | None:
    """Add the outline's figures to `quality`; the reason it is no target (too wide, heights
    spread), or None when it is one."""
    top = np.concatenate([f.inner_heights_mm for f in used])
    spread = float(np.percentile(top, 90) - np.percentile(top, 10))
    (_, _), radius = cv2.minEnclosingCircle(vertices.astype(np.float32))
    contour_mm = view.origin_mm + (contour[:, 0, :] + 0.5) * options.cell_mm
    quality |= {
        "height_spread_mm": _round(spread),
        "enclosing_diameter_mm": _round(2 * radius),
        "polygon_area_mm2": _round(polygon.area_mm2),
        "n_vertices": len(vertices),
        "simplification_mm": _round(
            shapely.hausdorff_distance(shapely.LineString(contour_mm), polygon.geometry.boundary)
        ),
        "pixel_footprint_mm2": _round(view.footprint_mm2),
        "cell_mm": options.cell_mm,
        "inside_density": _round(float(np.median(view.density[view.mask > 0]))),
    }
    noise = 4.0 * (quality["plane_rms_mm"] or 0.0)
    if 2 * radius > options.max_diameter_mm:
        return (
            f"target spans {2 * radius:.0f} mm (smallest enclosing circle), more than the "
            f"{options.max_diameter_mm:.0f} mm the hand can cage: touching objects or too large"
        )
    if spread > max(options.max_height_spread_mm, noise):
        return (
            f"target heights spread over {spread:.0f} mm (10th to 90th percentile): "
            "objects of different heights touch"
        )
    return None


def _round(value, digits: int = 3):
    return None if value is None else round(float(value), digits)
