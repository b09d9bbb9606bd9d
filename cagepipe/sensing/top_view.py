"""The top view: the frames' target points projected on the plate, fused into a point density
raster, and the outline traced at its edge level (simplified with `approxPolyDP`).

The density is the object's top face blurred by the smoothing (and the pixel footprint). A
straight edge of a wide part lies at density 1/2; a part narrower than the blur never
reaches 1, and its edges lie at a lower level: for a strip whose blurred peak is P, the edge
is at ½·erf(2·erf⁻¹(P)) (0.5 for P = 1, tending to P as the strip thins). Each cell is
therefore cut at that level of its local peak (the density's maximum within
`RIDGE_RADIUS_MM`), so thin parts and thin objects keep their extent instead of shrinking to
their ridge or vanishing; where the local peak is below `MIN_RIDGE` (stray points) the level
stays 1/2.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.special import erf, erfinv

from cagepipe.errors import PolygonError
from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing.frame_segmentation import FrameResult
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.sensing.sr4000 import Capture

RIDGE_RADIUS_MM = 2.0
"""Radius of the local peak (mm). Chosen on `robustness_full`'s 155 objects at 1× (capture 0,
top view): 1.5 / 2.0 / 2.5 mm gave median Hausdorff 7.2 / 7.8 / 8.6 mm and median p95 perceived
→ true 2.62 / 2.49 / 2.47 mm (1/2 everywhere: 9.0 and 2.46 mm, three captures without a target)."""
MIN_RIDGE = 0.15
"""Local peaks below this are stray points: their cells keep the level 1/2."""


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


@dataclass(frozen=True, eq=False)
class TopView:
    """The frames' target points projected on the plate and fused into one raster.

    Attributes
    ----------
    density : (H, W) float32 ndarray
        Point density relative to a fully covered surface (1 inside, 0 outside, 1/2 at edges).
    mask : (H, W) uint8 ndarray
        The largest 8-connected blob of density at or above the edge level (rows y, columns x).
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
    on a grid of `options.cell_mm`; None when no cell reaches its edge level."""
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
    fused = (density >= _edge_level(density, options)).astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(fused, connectivity=8)
    if count < 2:
        return None
    keep = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return TopView(density, (labels == keep).astype(np.uint8), origin, footprint)


def _edge_level(density: np.ndarray, options: PerceptionOptions) -> np.ndarray:
    """Per cell, the edge level ½·erf(2·erf⁻¹(P)) of its local peak P (module docstring)."""
    r = max(1, round(RIDGE_RADIUS_MM / options.cell_mm))
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    peak = np.clip(cv2.dilate(density, disk), 0.0, 1.0 - 1e-9)
    level = 0.5 * erf(2.0 * erfinv(peak))
    return np.where(peak >= MIN_RIDGE, level, 0.5)


def trace_outline(view: TopView, options: PerceptionOptions) -> tuple[np.ndarray, np.ndarray]:
    """(raw contour in pixels, simplified outline vertices in mm) of the top view's blob."""
    contours, _ = cv2.findContours(view.mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    contour = max(contours, key=cv2.contourArea)
    simple = cv2.approxPolyDP(contour, options.simplify_tolerance_mm / options.cell_mm, True)
    vertices = view.origin_mm + (simple[:, 0, :].astype(np.float64) + 0.5) * options.cell_mm
    return contour, vertices


def frame_outlines(
    capture: Capture, used: list[FrameResult], options: PerceptionOptions
) -> list[Polygon]:
    """Each usable frame's own outline (`fuse_top_view` of that frame alone);
    frames without one are left out."""
    out = []
    for frame in used:
        view = fuse_top_view(capture, [frame], options)
        if view is None:
            continue
        _, vertices = trace_outline(view, options)
        try:
            out.append(Polygon(vertices))
        except PolygonError:
            continue
    return out
