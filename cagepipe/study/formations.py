"""Formations of the study and of the fine sweep, and the formation file every shard reads.

w is the inter-finger distance along x (the actuated one), h along y (fixed); lengths in mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cagepipe import schemas
from cagepipe.errors import FormationError, InputFileError
from cagepipe.files import read_json, write_json
from cagepipe.geometry.formation import basic_design_grid
from cagepipe.limits import check_memory
from cagepipe.options import repeated

FORMAT_VERSION = 1


KINDS = ("basic", "square", "sweep")
FORMATION_BYTES = 1024
"""Bytes one formation holds while a study runs (the object, its JSON, its result rows)."""


@dataclass(frozen=True)
class StudyFormation:
    """One formation of the study.

    Attributes
    ----------
    id : str
        ``basic-w48-h30``, ``square-w32-h32``, ``sweep-w15-h70``.
    kind : {'basic', 'square', 'sweep'}
    w_mm, h_mm : float
        Inter-finger distances along x (actuated) and y (fixed).
    """

    id: str
    kind: str
    w_mm: float
    h_mm: float

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or not self.id:
            raise FormationError(f"formation id must be a non-empty string, got {self.id!r}")
        if self.kind not in KINDS:
            raise FormationError(
                f"formation {self.id}: kind {self.kind!r} is not one of {', '.join(KINDS)}"
            )
        for key in ("w_mm", "h_mm"):
            value = getattr(self, key)
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            if not (ok and math.isfinite(value) and value > 0):
                raise FormationError(
                    f"formation {self.id}: {key} = {value!r} is out of range; "
                    "valid: a finite number > 0 mm"
                )


def _formation(kind: str, w: float, h: float) -> StudyFormation:
    return StudyFormation(f"{kind}-w{w:g}-h{h:g}", kind, float(w), float(h))


def study_formations(
    widths_mm: list[float], heights_mm: list[float], square_sides_mm: list[float] = ()
) -> list[StudyFormation]:
    """The basic design grid (row-major: h rows, w columns) followed by the squares."""
    grid = basic_design_grid(tuple(widths_mm), tuple(heights_mm))
    return [_formation("basic", w, h) for w, h in grid] + [
        _formation("square", s, s) for s in square_sides_mm
    ]


def sweep_formations(min_mm: float, max_mm: float, step_mm: float) -> list[StudyFormation]:
    """Every (w, h) with w and h in min..max (both included), `step_mm` apart."""
    if not 0 < min_mm <= max_mm or step_mm <= 0:
        raise FormationError(
            f"sweep needs 0 < min <= max and step > 0, got {min_mm}..{max_mm} step {step_mm}"
        )
    n = ((max_mm - min_mm) / step_mm + 1) ** 2
    check_memory(
        f"study.sweep.step_mm = {step_mm:g}: a sweep of {n:.3g} formations",
        n * FORMATION_BYTES,
        fix="raise the sweep step",
    )
    values = np.round(np.arange(min_mm, max_mm + step_mm / 2, step_mm), 9)
    return [_formation("sweep", w, h) for h in values for w in values]


def write_formations(
    path: str | Path,
    formations: list[StudyFormation],
    *,
    finger_radius_mm: float,
    diameter_mm: float,
) -> None:
    """Write the formation list that every shard of a study reads (JSON, atomic); the list is
    checked as `read_formations` checks it (FormationError)."""
    check_formation_list(formations, finger_radius_mm, diameter_mm, source=f"formation list {path}")
    content = {
        "version": FORMAT_VERSION,
        "finger_radius_mm": float(finger_radius_mm),
        "diameter_mm": float(diameter_mm),
        "formations": [f.__dict__ for f in formations],
    }
    write_json(path, schemas.check(content, "study", source=f"formation list {path}"))


def read_formations(path: str | Path) -> tuple[list[StudyFormation], float, float]:
    """(formations, finger radius mm, background diameter mm) of a formation file."""
    obj = read_json(path)
    if not isinstance(obj, dict) or obj.get("version") != FORMAT_VERSION:
        raise InputFileError(f"{path}: not a version-{FORMAT_VERSION} study formation file")
    schemas.check(obj, "study", source=str(path))
    try:
        formations = [StudyFormation(**f) for f in obj["formations"]]
        radius, diameter = float(obj["finger_radius_mm"]), float(obj["diameter_mm"])
        check_formation_list(formations, radius, diameter, source=str(path))
    except (KeyError, TypeError, FormationError) as exc:
        raise InputFileError(f"{path}: malformed formation file ({exc})") from None
    return formations, radius, diameter


def check_formation_list(
    formations: list[StudyFormation], finger_radius_mm: float, diameter_mm: float, *, source: str
) -> None:
    """FormationError naming `source` unless the list is non-empty with distinct ids, the
    finger radius finite >= 0 and the background diameter finite > 0 (mm)."""
    if not formations:
        raise FormationError(f"{source}: no formations; valid: a non-empty list")
    twice = repeated(f.id for f in formations)
    if twice:
        raise FormationError(
            f"{source}: formation id {twice[0]!r} is repeated; valid: distinct ids"
        )
    if not (math.isfinite(finger_radius_mm) and finger_radius_mm >= 0):
        raise FormationError(
            f"{source}: finger_radius_mm = {finger_radius_mm!r} is out of range; "
            "valid: a finite number >= 0 mm"
        )
    if not (math.isfinite(diameter_mm) and diameter_mm > 0):
        raise FormationError(
            f"{source}: diameter_mm = {diameter_mm!r} is out of range; "
            "valid: a finite number > 0 mm"
        )
