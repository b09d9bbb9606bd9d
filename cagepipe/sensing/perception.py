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
from typing import ClassVar

import cv2
import numpy as np
import shapely

from cagepipe.errors import CaptureError, PolygonError
from cagepipe.geometry.polygon import Polygon
from cagepipe.options import require, require_seed
from cagepipe.sensing.error_bound import error_bound, frame_outlines
from cagepipe.sensing.sr4000 import Capture

POLYGON_FORMAT_VERSION = 1
_RANSAC_SAMPLE = 2000  # points that score each plane hypothesis
_RANSAC_HYPOTHESES = 64
_REFIT_SAMPLE = 8000  # points of the least-squares refits


@dataclass(frozen=True)
class PerceptionOptions:
    """Thresholds of the perception stages (mm unless named otherwise).

    Attributes
    ----------
    plane_tolerance_mm : float
        Inlier band of the table plane (± distance).
    min_height_mm : float
        Points higher than this above the plane are candidates for objects.
    min_cluster_px : int
        Smaller clusters of candidate pixels are noise.
    target : int
        0 = the largest cluster, k = the (k+1)-th largest.
    cell_mm : float
        Top-view mask resolution.
    smoothing_mm : float
        Gaussian σ of the top-view point density; its half level is the outline.
    simplify_tolerance_mm : float
        `approxPolyDP` tolerance (largest distance of the contour from the polygon).
    max_diameter_mm : float
        A target whose smallest enclosing circle is wider cannot be grasped by the hand (and
        usually is several touching objects).
    max_height_spread_mm : float
        Least spread (90th − 10th percentile) of the top heights that means two objects of
        different heights touch; the test uses the larger of this and 4 σ of the plane noise.
    min_valid_points : int
        Frames with fewer valid points are skipped.
    seed : int
        Seeds the RANSAC samples.
    plate_z_mm : float
        Height of the plate in the base frame.
    calibrate_range : bool
        Scale each cloud about the camera centre so that its fitted plate lies at
        `plate_z_mm` (removes the absolute range error); False keeps the cloud as measured.
    """

    plane_tolerance_mm: float = 12.0
    min_height_mm: float = 12.0
    min_cluster_px: int = 8
    target: int = 0
    cell_mm: float = 0.5
    smoothing_mm: float = 3.0
    simplify_tolerance_mm: float = 1.5
    max_diameter_mm: float = 100.0
    max_height_spread_mm: float = 12.0
    min_valid_points: int = 500
    seed: int = 0
    plate_z_mm: float = 0.0
    calibrate_range: bool = True

    WORKFLOW_KEYS: ClassVar[tuple[str, ...]] = (
        "recordings_dir",
        "extra_dir",
        "topic",
        "calibration",
    )
    """Keys of the config section ``capture`` that name inputs, not perception settings."""

    def __post_init__(self) -> None:
        c = "capture"
        for key in ("plane_tolerance_mm", "cell_mm", "smoothing_mm", "max_diameter_mm"):
            require(getattr(self, key) > 0, f"{c}.{key}", getattr(self, key), "> 0 mm")
        for key in ("min_height_mm", "simplify_tolerance_mm", "max_height_spread_mm"):
            require(getattr(self, key) >= 0, f"{c}.{key}", getattr(self, key), ">= 0 mm")
        require(self.min_cluster_px >= 1, f"{c}.min_cluster_px", self.min_cluster_px, ">= 1")
        require(self.target >= 0, f"{c}.target", self.target, ">= 0")
        require(self.min_valid_points >= 1, f"{c}.min_valid_points", self.min_valid_points, ">= 1")
        require_seed(self.seed, f"{c}.seed")


@dataclass(frozen=True)
class Plane:
    """The table plane n·p + d = 0 in the base frame (n unit, pointing up), mm.

    `fitted_offset_mm` is d as fitted, before the range calibration moved the plane.
    """

    normal: np.ndarray
    offset_mm: float
    rms_mm: float
    inlier_fraction: float
    fitted_offset_mm: float

    def height_mm(self, points: np.ndarray) -> np.ndarray:
        """Signed height (mm) of (…, 3) base-frame points above the plane."""
        return points @ self.normal + self.offset_mm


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
        Figures that say how much to trust the result.
    elapsed_ms : float
        Perception time of the whole capture.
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


def fit_plane(
    points_mm: np.ndarray, *, tolerance_mm: float, rng: np.random.Generator
) -> Plane | None:
    """Robust plane through (N, 3) points: RANSAC on a sample, then least-squares refits on the
    inliers (total least squares: the scatter matrix's smallest eigenvector).

    Returns None when fewer than 3 points or no plane holds a third of them.
    """
    n = len(points_mm)
    if n < 3:
        return None
    sample = points_mm[rng.integers(0, n, size=min(n, _RANSAC_SAMPLE))]
    triples = sample[rng.integers(0, len(sample), size=(_RANSAC_HYPOTHESES, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    norm = np.linalg.norm(normals, axis=1)
    ok = norm > 1e-9
    if not ok.any():
        return None
    normals = normals[ok] / norm[ok, None]
    offsets = -np.sum(normals * triples[ok, 0], axis=1)
    scores = np.sum(np.abs(sample @ normals.T + offsets) < tolerance_mm, axis=0)
    best = int(np.argmax(scores))
    normal, offset = normals[best], offsets[best]
    refit = points_mm if n <= _REFIT_SAMPLE else points_mm[rng.integers(0, n, _REFIT_SAMPLE)]
    for _ in range(2):  # refit on the inliers
        inliers = refit[np.abs(refit @ normal + offset) < tolerance_mm]
        if len(inliers) < 3:
            return None
        centre = inliers.mean(axis=0)
        d = inliers - centre
        normal = np.linalg.eigh(d.T @ d)[1][:, 0]  # least-squares normal: smallest eigenvector
        offset = -float(centre @ normal)
    if normal[2] < 0:
        normal, offset = -normal, -offset
    residual = inliers @ normal + offset
    fraction = len(inliers) / len(refit)
    if fraction < 1 / 3:
        return None
    return Plane(normal, offset, float(np.sqrt(np.mean(residual**2))), float(fraction), offset)


def _range_calibrated(
    points: np.ndarray, plane: Plane, eye_mm: np.ndarray, plate_z_mm: float
) -> tuple[np.ndarray, Plane]:
    """Scale the cloud about the camera centre so that the fitted plate lies at `plate_z_mm`.

    The SR4000's absolute range error (±10 mm) moves the plate along the rays; the known plate
    height measures it, and the scale removes it from every point (and from their x, y).
    """
    measured = float(plane.normal @ eye_mm + plane.offset_mm)  # camera height above the plate
    true = (eye_mm[2] - plate_z_mm) * float(plane.normal[2])
    s = true / measured
    offset = -(1.0 - s) * float(plane.normal @ eye_mm) + s * plane.offset_mm
    scaled = Plane(plane.normal, offset, plane.rms_mm * s, plane.inlier_fraction, plane.offset_mm)
    return eye_mm + (points - eye_mm) * s, scaled


def _frame_result(frame, T: np.ndarray, options: PerceptionOptions, rng) -> FrameResult:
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
        points, plane = _range_calibrated(points, plane, T[:3, 3], options.plate_z_mm)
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


def _footprint_area_mm2(capture: Capture, frames) -> float:
    """Area (mm²) that one pixel covers on the target's top face (points per mm² = 1 / it)."""
    cam, T = capture.camera, capture.T_base_camera
    f = frames[0]
    v, u = np.argwhere(f.target).mean(axis=0)  # depth below is the calibrated cloud's
    depth = float(np.median((f.points_base_mm[f.target] - T[:3, 3]) @ T[:3, 2]))
    corners = np.array([[-0.5, -0.5], [0.5, -0.5], [-0.5, 0.5]]) + np.array([u, v])
    rays = np.c_[(corners[:, 0] - cam.cx) / cam.fx, (corners[:, 1] - cam.cy) / cam.fy, np.ones(3)]
    p = depth * rays @ T[:3, :3].T
    return float(np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0])))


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

    Steps: each frame's plate plane and target cluster (`_frame_result`), the plane quality of
    the capture (`plane_quality`), the fused top view of the frames (`fuse_top_view`), the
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
    bound = error_bound(
        polygon,
        frame_outlines(capture, used, options),
        simplification_mm=quality["simplification_mm"],
        cell_mm=options.cell_mm,
    )
    quality |= bound.to_json()
    centroid = np.array(polygon.geometry.centroid.coords[0])
    m = cv2.moments(view.mask, binaryImage=True)
    theta = 0.5 * np.arctan2(2 * m["mu11"], m["mu20"] - m["mu02"])
    return PerceivedPolygon(
        "target",
        None,
        polygon,
        np.array([centroid[0], centroid[1], theta]),
        float(np.median([f.top_height_mm for f in used])),
        view.mask.T.astype(bool),
        view.origin_mm,
        tuple(frames),
        quality,
        (time.perf_counter() - t0) * 1e3,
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
    frames = [_frame_result(f, T, options, rng) for f in capture.frames]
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
        "plane_rms_mm": _round(np.median([p.rms_mm for p in planes])),
        "plane_inlier_fraction": _round(np.median([p.inlier_fraction for p in planes])),
        "plane_tilt_deg": _round(tilt),
        "fitted_plate_z_mm": _round(-np.median([p.fitted_offset_mm for p in planes])),
    }


@dataclass(frozen=True, eq=False)
class TopView:
    """The frames' target points projected on the plate and fused into one raster.

    Attributes
    ----------
    density : (H, W) float32 ndarray
        Point density relative to a fully covered surface (1 inside, 0 outside, 1/2 at edges).
    mask : (H, W) uint8 ndarray
        The largest 8-connected blob of density >= 1/2 (rows y, columns x).
    origin_mm : (2,) ndarray
        Base-frame (x, y) of pixel (0, 0)'s corner.
    footprint_mm2 : float
        Area one camera pixel covers on the target, summed over its pixels.
    """

    density: np.ndarray
    mask: np.ndarray
    origin_mm: np.ndarray
    footprint_mm2: float


def fuse_top_view(
    capture: Capture, used: list[FrameResult], options: PerceptionOptions
) -> TopView | None:
    """Project each frame's target along its plane normal and fuse the frames' point density
    on a grid of `options.cell_mm`; None when no pixel reaches half coverage."""
    pts = []
    for f in used:
        p = f.points_base_mm[f.target]
        pts.append(p - np.outer(f.plane.height_mm(p), f.plane.normal))
    allxy = np.vstack(pts)[:, :2]
    footprint = _footprint_area_mm2(capture, used)
    margin = 4 * options.smoothing_mm + 2 * np.sqrt(footprint)
    origin = allxy.min(axis=0) - margin
    shape = np.ceil((allxy.max(axis=0) + margin - origin) / options.cell_mm).astype(int)
    ij = np.floor((allxy - origin) / options.cell_mm).astype(int)
    counts = np.bincount(ij[:, 1] * shape[0] + ij[:, 0], minlength=shape[0] * shape[1])
    density = cv2.GaussianBlur(
        counts.reshape(shape[1], shape[0]).astype(np.float32),
        (0, 0),
        options.smoothing_mm / options.cell_mm,
    ) * (footprint / options.cell_mm**2 / len(used))
    fused = (density >= 0.5).astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(fused, connectivity=8)
    if count < 2:
        return None
    keep = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return TopView(density, (labels == keep).astype(np.uint8), origin, footprint)


def trace_outline(view: TopView, options: PerceptionOptions) -> tuple[np.ndarray, np.ndarray]:
    """(raw contour in pixels, simplified outline vertices in mm) of the top view's blob."""
    contours, _ = cv2.findContours(view.mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    contour = max(contours, key=cv2.contourArea)
    simple = cv2.approxPolyDP(contour, options.simplify_tolerance_mm / options.cell_mm, True)
    vertices = view.origin_mm + (simple[:, 0, :].astype(np.float64) + 0.5) * options.cell_mm
    return contour, vertices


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


def polygon_error(perceived: Polygon, truth: Polygon) -> dict[str, float]:
    """IoU, Hausdorff distance (mm) and centroid error (mm) of a polygon against the truth."""
    a, b = perceived.geometry, truth.geometry
    union = shapely.union(a, b).area
    return {
        "iou": float(shapely.intersection(a, b).area / union) if union > 0 else 0.0,
        "hausdorff_mm": float(shapely.hausdorff_distance(a.boundary, b.boundary, densify=0.05)),
        "centroid_error_mm": float(shapely.distance(a.centroid, b.centroid)),
    }
