"""The error bound perception reports for its own polygon, from the fusion and its residuals.

Each frame alone gives an outline (`fuse_top_view` of that frame, `trace_outline`); its
boundary's distances to the fused polygon are the frame's residuals. Frames are independent
draws of the same boundary, so the RMS residual r of N frames about their fusion estimates
the per-frame boundary spread σ = r / √(1 − 1/N), and the fused boundary's random error
σ / √N = r / √(N − 1). The bound adds what fusion cannot remove: the simplification residual
(the contour's Hausdorff distance to the polygon) and one top-view cell:

    bound_mm = simplification_mm + cell_mm + 3 r / √(N − 1)

It stands for the 95th percentile of the boundary error (distance of a boundary point of the
perceived polygon to the true outline), not for the largest error: corners are rounded by the
smoothing and stick out beyond it. With one frame there is no spread to measure and the bound
is NaN (unknown).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing.outline_accuracy import boundary_distances_mm

SPREAD_FACTOR = 3.0
"""Multiple of the fused boundary's standard error in the bound."""


@dataclass(frozen=True)
class ErrorBound:
    """Perception's estimate of its boundary error for one capture (mm).

    Attributes
    ----------
    bound_mm : float
        The bound (NaN with fewer than two usable frame outlines).
    frame_rms_mm : float
        RMS distance of the frames' own outlines to the fused polygon.
    fused_sigma_mm : float
        Standard error of the fused boundary, frame_rms_mm / √(N − 1).
    n_frames : int
        Frames with an outline of their own.
    simplification_mm, cell_mm : float
        The parts of the bound fusion cannot shrink.
    """

    bound_mm: float
    frame_rms_mm: float
    fused_sigma_mm: float
    n_frames: int
    simplification_mm: float
    cell_mm: float

    def to_json(self) -> dict:
        """Rounded figures for the polygon file's quality block (NaN as None)."""
        return {
            k: (None if isinstance(v, float) and not np.isfinite(v) else round(v, 3))
            for k, v in (
                ("error_bound_mm", self.bound_mm),
                ("frame_residual_rms_mm", self.frame_rms_mm),
                ("fused_sigma_mm", self.fused_sigma_mm),
                ("bound_frames", self.n_frames),
            )
        }


def error_bound(
    fused: Polygon,
    frame_outlines: Sequence[Polygon],
    *,
    simplification_mm: float,
    cell_mm: float,
) -> ErrorBound:
    """The bound of the module docstring from the fused polygon and the frames' own outlines."""
    if len(frame_outlines) < 2:
        return ErrorBound(np.nan, np.nan, np.nan, len(frame_outlines), simplification_mm, cell_mm)
    residuals = np.concatenate([boundary_distances_mm(p, fused) for p in frame_outlines])
    rms = float(np.sqrt(np.mean(residuals**2)))
    sigma = rms / np.sqrt(len(frame_outlines) - 1)
    bound = simplification_mm + cell_mm + SPREAD_FACTOR * sigma
    return ErrorBound(bound, rms, sigma, len(frame_outlines), simplification_mm, cell_mm)
