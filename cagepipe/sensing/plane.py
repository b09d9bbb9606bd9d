"""The table plane of one frame: a robust fit (RANSAC on a sample, least-squares refits on the
inliers) and the range calibration that moves the fitted plate to its known height."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_RANSAC_SAMPLE = 2000  # points that score each plane hypothesis
_RANSAC_HYPOTHESES = 64
_REFIT_SAMPLE = 8000  # points of the least-squares refits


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


def range_calibrated(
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
