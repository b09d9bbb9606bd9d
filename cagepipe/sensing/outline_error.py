"""The boundary error of a refined outline: the vertices' covariances from the fit's Jacobian,
the calibrated bound from them, and (for simulated captures) the measured error in both
directions.

A boundary point at parameter t of edge (a, b) has the normal standard error
σ² = (1 − t)² nᵀΣₐn + t² nᵀΣ_b n (the vertices' covariances, n the edge normal). The bound
stands for the 95th percentile of the boundary error (perceived → true) and is calibrated:

    bound_mm = MODEL_MM + SIGMA_FACTOR · σ₉₅ + NOISE_FACTOR · s_z

σ₉₅ is the 95th percentile of σ along the boundary and s_z the fit's median standard error of a
pixel's mean depth (mm; the capture's own depth noise over √frames). σ barely grows with the
noise (the reduced χ², which scales it, is dominated by the forward model's own error at low
noise), so the depth noise enters the bound directly; MODEL_MM stands for the model's error
left over. All three are calibrated on simulated captures.
"""

from __future__ import annotations

import numpy as np

from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing.outline_accuracy import SAMPLE_MM, boundary_error_mm

MODEL_MM = 0.05
"""The forward model's own boundary error (mm)."""
SIGMA_FACTOR = 11.0
"""Multiple of σ₉₅ in the bound."""
NOISE_FACTOR = 0.3
"""Multiple of the depth standard error s_z in the bound. The three are the round triple
(0.05 mm, 0.5 and 0.1 steps) of smallest mean bound whose coverage of the true p95 is 95-99 %
at each of 0×, 1× and 2× noise on captures 4-7 of the 15 robustness objects (seeds the trials
do not use; a grid search over the rows of `benchmarks/perception_refinement.py --captures 4
--first-capture 4 --tsv F`: bound, true p95, fit_depth_sigma_mm); captures 0-3 (the robustness
seeds among them) are held out from it."""


def vertex_normals(v: np.ndarray) -> np.ndarray:
    """(N, 2) outward unit normals of a counter-clockwise outline's vertices (edge bisectors)."""
    e = np.roll(v, -1, axis=0) - v
    n = np.c_[e[:, 1], -e[:, 0]] / np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-12)
    m = n + np.roll(n, 1, axis=0)
    length = np.linalg.norm(m, axis=1, keepdims=True)
    return np.where(length > 1e-6, m / np.maximum(length, 1e-12), n)


def vertex_covariance_mm2(res, normals: np.ndarray) -> np.ndarray:
    """(N, 2, 2) vertex covariances s² σᵢ² nᵢnᵢᵀ (mm²) from a least-squares result's Jacobian
    (its first N parameters: the vertices' normal offsets; s² ≥ 1)."""
    J = res.jac.toarray() if hasattr(res.jac, "toarray") else np.asarray(res.jac)
    dof = max(J.shape[0] - J.shape[1], 1)
    s2 = max(2.0 * res.cost / dof, 1.0)
    var = np.maximum(np.diag(np.linalg.pinv(J.T @ J))[: len(normals)], 0.0) * s2
    return var[:, None, None] * normals[:, :, None] * normals[:, None, :]


def boundary_sigma_mm(vertices_mm: np.ndarray, covariance_mm2: np.ndarray) -> np.ndarray:
    """Normal standard error (mm) of boundary points every SAMPLE_MM along the outline."""
    a, b = vertices_mm, np.roll(vertices_mm, -1, axis=0)
    ca, cb = covariance_mm2, np.roll(covariance_mm2, -1, axis=0)
    out = []
    for k in range(len(a)):
        e = b[k] - a[k]
        length = float(np.linalg.norm(e))
        if length < 1e-9:
            continue
        n = np.array([e[1], -e[0]]) / length
        t = np.linspace(0.0, 1.0, max(2, int(np.ceil(length / SAMPLE_MM)) + 1))
        var = (1 - t) ** 2 * (n @ ca[k] @ n) + t**2 * (n @ cb[k] @ n)
        out.append(np.sqrt(np.maximum(var, 0.0)))
    return np.concatenate(out)


def calibrated_bound_mm(
    vertices_mm: np.ndarray, covariance_mm2: np.ndarray, depth_sigma_mm: float
) -> float:
    """The bound of the module docstring (mm)."""
    sigma = boundary_sigma_mm(vertices_mm, covariance_mm2)
    return float(MODEL_MM + SIGMA_FACTOR * np.percentile(sigma, 95) + NOISE_FACTOR * depth_sigma_mm)


def two_way_boundary_p95_mm(perceived: Polygon, truth: Polygon) -> dict[str, float]:
    """The 95th percentiles (mm) of perceived → true and of true → perceived boundary distances
    (a missed thin part shows in the second only)."""
    return {
        "boundary_p95_perceived_to_true_mm": round(boundary_error_mm(perceived, truth), 3),
        "boundary_p95_true_to_perceived_mm": round(boundary_error_mm(truth, perceived), 3),
    }
