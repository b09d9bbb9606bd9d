"""Camera extrinsics files: the camera-to-arm-base transform of captures without `/tf_static`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from cagepipe.errors import InputFileError, one_line
from cagepipe.files import read_text
from cagepipe.geometry.rigid import quaternion_rotation


def read_calibration(path: str | Path) -> tuple[str, str, np.ndarray]:
    """Camera extrinsics from a YAML (or JSON) file, for captures without `/tf_static`.

    The file holds `parent_frame`, `child_frame`, `translation_m: [x, y, z]` and
    `rotation_xyzw: [x, y, z, w]` (as a tf transform). Returns (parent, child, T mm).
    """
    path = Path(path)
    try:
        obj = yaml.safe_load(read_text(path))
    except yaml.YAMLError as exc:
        raise InputFileError(f"{path}: not valid YAML ({one_line(exc)})") from None
    keys = ("parent_frame", "child_frame", "translation_m", "rotation_xyzw")
    if not isinstance(obj, dict) or any(k not in obj for k in keys):
        raise InputFileError(f"{path}: a calibration needs the keys {', '.join(keys)}")
    try:
        t = np.asarray(obj["translation_m"], dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(t)):
            raise ValueError("not finite")
    except (TypeError, ValueError) as exc:
        raise InputFileError(f"{path}: translation_m must be 3 finite numbers ({exc})") from None
    frame = f"{path}: rotation_xyzw of frame {obj['child_frame']} in {obj['parent_frame']}"
    T = np.eye(4)
    T[:3, :3] = quaternion_rotation(obj["rotation_xyzw"], frame=frame)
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
