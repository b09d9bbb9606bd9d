"""The options of perception (config section `capture`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from cagepipe.options import require, require_seed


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
        Gaussian σ of the top-view point density; its edge level is the outline (`top_view`).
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
    refine_outline : bool
        Refine the fused top view's outline with the sensor's forward model (`outline_fit`);
        False (the default, while the refined outlines move plans of the committed recordings
        and cost 1.5-3 s a capture) keeps the top view's outline, named "fallback" in the
        polygon's quality.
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
    refine_outline: bool = False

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
