"""The perceived polygon file (`results/polygons/{capture}.json`): its writer and its check.

Both check the ``polygon`` contract (`cagepipe/schemas/polygon.schema.yaml`). Vertices in mm:
`vertices` in the object frame, `vertices_base_mm` in the arm base (table) frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cagepipe import schemas
from cagepipe.errors import InputFileError
from cagepipe.files import write_json


def is_perceived_polygon(obj: object) -> bool:
    """True for the content of a perceived polygon file (it names its capture and verdict)."""
    return isinstance(obj, dict) and "verdict" in obj and "capture" in obj


def write_polygon_file(path: str | Path, content: dict) -> None:
    """Check `content` (`PerceivedPolygon.to_json`) against the contract; write it atomically."""
    write_json(path, check_polygon_file(content, source=f"perceived polygon {path}"))


def check_polygon_file(obj: object, *, source: str) -> dict:
    """`obj` when it is a valid perceived polygon; else InputFileError naming `source`."""
    return schemas.check(obj, "polygon", source=source)


def vertex_covariance_mm2(content: dict) -> np.ndarray:
    """(N, 2, 2) float64 covariance (mm², base frame) of the vertices `vertices_base_mm` of a
    checked perceived polygon file's content, in their order."""
    if content.get("verdict") != "target":
        raise InputFileError(f"perceived polygon {content.get('capture')!r} has no target")
    cov = np.asarray(content["vertex_covariance_mm2"], dtype=np.float64)
    n = len(content["vertices_base_mm"])
    if cov.shape != (n, 2, 2):
        raise InputFileError(
            f"perceived polygon {content.get('capture')!r}: vertex_covariance_mm2 has shape "
            f"{cov.shape}, expected ({n}, 2, 2) (one 2 × 2 block per vertex)"
        )
    return cov
