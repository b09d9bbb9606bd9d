"""Camera extrinsics files: the camera-to-arm-base transform of captures without `/tf_static`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from cagepipe.errors import InputFileError
from cagepipe.files import read_text


def read_calibration(path: str | Path) -> tuple[str, str, np.ndarray]:
    """Camera extrinsics from a YAML (or JSON) file, for captures without `/tf_static`.

    The file holds `parent_frame`, `child_frame`, `translation_m: [x, y, z]` and
    `rotation_xyzw: [x, y, z, w]` (as a tf transform). Returns (parent, child, T mm).
    """
    path = Path(path)
    try:
        obj = yaml.safe_load(read_text(path))
    except yaml.YAMLError as exc:
        raise InputFileError(f"{path}: not valid YAML ({exc})") from None
    keys = ("parent_frame", "child_frame", "translation_m", "rotation_xyzw")
    if not isinstance(obj, dict) or any(k not in obj for k in keys):
        raise InputFileError(f"{path}: a calibration needs the keys {', '.join(keys)}")
    try:
        t = np.asarray(obj["translation_m"], dtype=np.float64).reshape(3)
        q = np.asarray(obj["rotation_xyzw"], dtype=np.float64).reshape(4)
        if not np.all(np.isfinite(t)) or not np.isfinite(q).all() or np.linalg.norm(q) < 1e-9:
            raise ValueError("not finite or zero quaternion")
    except (TypeError, ValueError) as exc:
        raise InputFileError(
            f"{path}: translation_m must be 3 numbers and rotation_xyzw a "
            f"non-zero quaternion of 4 ({exc})"
        ) from None
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(q).as_matrix()
    T[:3, 3] = t * 1000.0
    return str(obj["parent_frame"]), str(obj["child_frame"]), T


def calibration_yaml(parent: str, child: str, T_mm: np.ndarray) -> str:
    """The calibration-file text of a transform (inverse of `read_calibration`)."""
    return yaml.safe_dump(
        {
            "parent_frame": parent,
            "child_frame": child,
            "translation_m": (T_mm[:3, 3] / 1000.0).tolist(),
            "rotation_xyzw": Rotation.from_matrix(T_mm[:3, :3]).as_quat().tolist(),
        },
        sort_keys=False,
    )
