"""How far a perceived outline is from a reference (the truth, or the fused polygon): boundary
distances, their percentiles, IoU and Hausdorff distance (mm)."""

from __future__ import annotations

import numpy as np
import shapely

from cagepipe.geometry.polygon import Polygon

SAMPLE_MM = 0.5
"""Spacing of the boundary points the distances are measured at."""


def boundary_distances_mm(polygon: Polygon, reference: Polygon) -> np.ndarray:
    """Distances (mm) of points every SAMPLE_MM along `polygon`'s boundary to `reference`'s."""
    pts = shapely.get_coordinates(shapely.segmentize(polygon.geometry.boundary, SAMPLE_MM))
    return shapely.distance(reference.geometry.boundary, shapely.points(pts))


def boundary_error_mm(perceived: Polygon, truth: Polygon, *, percentile: float = 95.0) -> float:
    """The `percentile` of the distances of the perceived boundary to the true one (mm): what
    `error_bound.ErrorBound.bound_mm` estimates."""
    return float(np.percentile(boundary_distances_mm(perceived, truth), percentile))


def iou(a: shapely.Geometry, b: shapely.Geometry) -> float:
    """Intersection over union of two areas (0 when both are empty)."""
    union = shapely.union(a, b).area
    return float(shapely.intersection(a, b).area / union) if union > 0 else 0.0


def polygon_error(perceived: Polygon, truth: Polygon) -> dict[str, float]:
    """IoU, Hausdorff distance (mm) and centroid error (mm) of a polygon against the truth."""
    a, b = perceived.geometry, truth.geometry
    return {
        "iou": iou(a, b),
        "hausdorff_mm": float(shapely.hausdorff_distance(a.boundary, b.boundary, densify=0.05)),
        "centroid_error_mm": float(shapely.distance(a.centroid, b.centroid)),
    }
