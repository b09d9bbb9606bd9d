"""Rigid transforms read from files: unit quaternions and orthonormal rotations, checked.

A transform that crosses a file boundary (a capture's tf, a calibration, a plan's table
frame) is checked where it is read; the error names the frame it belongs to.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from cagepipe.errors import InputFileError

QUATERNION_NORM_TOLERANCE = 1e-3
"""A quaternion whose norm is within this of 1 is normalised; further off it is refused
(written as a rotation, a norm of 0.5 or 2 is a bug upstream, not rounding)."""

ORTHONORMAL_TOLERANCE = 1e-6
"""Largest |R^T R - I| entry and |det R - 1| of a rotation accepted as orthonormal."""


def quaternion_rotation(xyzw: object, *, frame: str) -> np.ndarray:
    """The (3, 3) rotation of quaternion (x, y, z, w) of `frame`, normalised when its norm is
    within `QUATERNION_NORM_TOLERANCE` of 1; InputFileError naming `frame` otherwise."""
    try:
        q = np.asarray(xyzw, dtype=np.float64).reshape(4)
    except (TypeError, ValueError):
        raise InputFileError(f"{frame}: a rotation quaternion is 4 numbers x, y, z, w") from None
    if not np.isfinite(q).all():
        raise InputFileError(f"{frame}: rotation quaternion {q.tolist()} is not finite")
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise InputFileError(
            f"{frame}: rotation quaternion {q.tolist()} has norm {norm:.6g}; valid: a unit "
            f"quaternion (norm 1 ± {QUATERNION_NORM_TOLERANCE:g})"
        )
    return Rotation.from_quat(q / norm).as_matrix()


def rigid_transform(matrix: object, *, frame: str) -> np.ndarray:
    """`matrix` as a (4, 4) float64 rigid transform [R t; 0 1] (R orthonormal, det +1, within
    `ORTHONORMAL_TOLERANCE`); InputFileError naming `frame` if it is not one (a scaled,
    sheared or mirrored frame, a non-finite entry, a wrong shape)."""
    try:
        T = np.asarray(matrix, dtype=np.float64).reshape(4, 4)
    except (TypeError, ValueError):
        raise InputFileError(f"{frame}: a transform is a 4 × 4 matrix of numbers") from None
    if not np.isfinite(T).all():
        raise InputFileError(f"{frame}: the transform has a non-finite entry")
    if not np.allclose(T[3], (0.0, 0.0, 0.0, 1.0), rtol=0.0, atol=ORTHONORMAL_TOLERANCE):
        raise InputFileError(f"{frame}: the transform's last row is {T[3].tolist()}, not 0 0 0 1")
    R = T[:3, :3]
    off = float(np.abs(R.T @ R - np.eye(3)).max())
    det = float(np.linalg.det(R))
    if off > ORTHONORMAL_TOLERANCE or abs(det - 1.0) > ORTHONORMAL_TOLERANCE:
        scales = np.linalg.norm(R, axis=0)
        raise InputFileError(
            f"{frame}: the rotation is not orthonormal (column norms "
            f"{', '.join(f'{s:.6g}' for s in scales)}, det {det:.6g}): a scaled, sheared or "
            f"mirrored frame; valid: a rigid transform (within {ORTHONORMAL_TOLERANCE:g})"
        )
    return T
