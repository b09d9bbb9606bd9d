"""The seeded mix of objects of the robustness experiment, and its object-list file.

Demo objects (section V outlines), random shapes of groups a, b, c and MPEG-7 silhouettes;
outlines in mm in the object's own frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cagepipe import shapes
from cagepipe.errors import CagepipeError, InputFileError
from cagepipe.files import read_json, write_json
from cagepipe.geometry.polygon import Polygon, polygon_from_json
from cagepipe.options import repeated
from cagepipe.shapes.shape import DIAMETER_MM

FORMAT_VERSION = 1


KINDS = ("demo", "random", "mpeg7")
DEMO_DIAMETER_MM = 75.0


@dataclass(frozen=True, eq=False)
class TargetObject:
    """One object of the experiment.

    Attributes
    ----------
    id : str
        ``demo-box``, ``random_b-0003``, ``mpeg7_2`` (the third MPEG-7 pick), ...
    kind : str
        ``demo``, ``random`` or ``mpeg7``.
    source : str
        Where the outline comes from (demo name, ``seed=S index=I``, MPEG-7 file name).
    polygon : Polygon
        Outline in the object's own frame (mm), centred on its smallest enclosing circle.
    height_mm : float
        Extrusion height seen by the camera.
    """

    id: str
    kind: str
    source: str
    polygon: Polygon
    height_mm: float = 30.0

    def __post_init__(self) -> None:
        h = self.height_mm
        if (
            isinstance(h, bool)
            or not isinstance(h, int | float)
            or not (math.isfinite(h) and h > 0)
        ):
            raise InputFileError(
                f"object {self.id}: height_mm = {h!r} is out of range; "
                "valid: a finite number > 0 mm"
            )
        if not isinstance(self.id, str) or not self.id:
            raise InputFileError(f"object id must be a non-empty string, got {self.id!r}")


DEMO_NAMES = tuple(shapes.DEMO_OUTLINES)


def object_ids(demo: Sequence[str], random_per_group: int, n_mpeg7: int) -> list[str]:
    """Ids of `object_set`'s objects from the counts alone (the workflow's items): ``demo-{name}``,
    ``random_{g}-{k:04d}`` for groups a, b, c, ``mpeg7_{k}``."""
    ids = [f"demo-{name}" for name in demo]
    ids += [f"random_{g}-{k:04d}" for g in sorted(shapes.GROUPS) for k in range(random_per_group)]
    return ids + [f"mpeg7_{k}" for k in range(n_mpeg7)]


def object_set(
    *,
    demo: Sequence[str] = DEMO_NAMES,
    random_per_group: int = 2,
    random_seed: int = 8,
    n_mpeg7: int = 4,
    mpeg7_dir: str | Path | None = None,
    mpeg7_seed: int = 8,
    diameter_mm: float = DIAMETER_MM,
    height_mm: float = 30.0,
) -> list[TargetObject]:
    """The seeded mix of objects: demo objects, random shapes of groups a, b, c, MPEG-7 shapes.

    Random shape k of a group is index k of the group's stream for `random_seed`
    (`shapes.random_shape`); the MPEG-7 shapes are the first `n_mpeg7` importable files of a
    seeded permutation of the folder's files, one per class. Ids depend on the counts only
    (``demo-{name}``, ``random_{g}-{k:04d}``, ``mpeg7_{k}``), so the workflow knows them
    before the folder is read (`object_ids`).
    """
    unknown = sorted(set(demo) - set(DEMO_NAMES))
    if unknown:
        raise InputFileError(
            f"unknown demo object(s) {', '.join(unknown)}; valid: {', '.join(DEMO_NAMES)}"
        )
    out = [
        TargetObject(
            f"demo-{name}", "demo", name, Polygon(shapes.fit_circle(v, DEMO_DIAMETER_MM)), h
        )
        for name, (v, h) in shapes.DEMO_OUTLINES.items()
        if name in demo
    ]
    for group in sorted(shapes.GROUPS):
        for k in range(random_per_group):
            polygon, _ = shapes.random_shape(group, k, seed=random_seed, diameter_mm=diameter_mm)
            source = f"seed={random_seed} index={k}"
            out.append(
                TargetObject(f"random_{group}-{k:04d}", "random", source, polygon, height_mm)
            )
    if n_mpeg7 > 0:
        if mpeg7_dir is None:
            raise InputFileError("MPEG-7 objects asked for, but no MPEG-7 folder given")
        files = shapes.mpeg7_files(mpeg7_dir)
        order = np.random.default_rng(mpeg7_seed).permutation(len(files))
        classes: set[str] = set()
        for index in order:
            path = files[index]
            label = shapes.mpeg7_class(path.name)
            if label in classes:
                continue
            try:
                polygon, _ = shapes.silhouette_polygon(
                    shapes.read_silhouette(path), diameter_mm=diameter_mm, name=path.name
                )
            except (shapes.SilhouetteSkipped, CagepipeError):
                continue
            out.append(
                TargetObject(f"mpeg7_{len(classes)}", "mpeg7", path.name, polygon, height_mm)
            )
            classes.add(label)
            if len(classes) == n_mpeg7:
                break
    return out


def write_objects(path: str | Path, objects: Sequence[TargetObject]) -> None:
    """Write the objects as JSON (atomically); the set is checked as `read_objects` checks it."""
    check_object_set(objects, source=f"object list {path}")
    write_json(
        path,
        {
            "version": FORMAT_VERSION,
            "objects": [
                {
                    "id": o.id,
                    "kind": o.kind,
                    "source": o.source,
                    "height_mm": o.height_mm,
                    "vertices": o.polygon.vertices_mm.tolist(),
                }
                for o in objects
            ],
        },
    )


def read_objects(path: str | Path) -> list[TargetObject]:
    """Read objects written by `write_objects`."""
    obj = read_json(path)
    if not isinstance(obj, dict) or obj.get("version") != FORMAT_VERSION:
        raise InputFileError(f"{path}: not a robustness object list of version {FORMAT_VERSION}")
    try:
        objects = [
            TargetObject(
                o["id"],
                o["kind"],
                o["source"],
                polygon_from_json(o, source=f"object {o['id']}"),
                o["height_mm"],
            )
            for o in obj["objects"]
        ]
    except (KeyError, TypeError, ValueError, CagepipeError) as exc:
        raise InputFileError(f"{path}: malformed robustness object list ({exc})") from None
    check_object_set(objects, source=str(path))
    return objects


def check_object_set(objects: Sequence[TargetObject], *, source: str) -> None:
    """InputFileError naming `source` unless the set is non-empty with distinct ids."""
    if not objects:
        raise InputFileError(f"{source}: no objects; valid: a non-empty object set")
    twice = repeated(o.id for o in objects)
    if twice:
        raise InputFileError(f"{source}: object id {twice[0]!r} is repeated; valid: distinct ids")
