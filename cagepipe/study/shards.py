"""A shard of the study: a chunk of one shape set tested with every formation, and its file.

One OfflineMap per formation is built once, and each object's meta-objects once and reused
across the formations (they depend only on the lattice and the finger radius).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from cagepipe import parquet_tables
from cagepipe.caging.cspace import Grid, meta_objects, offline_map
from cagepipe.caging.regions import cage_test
from cagepipe.errors import InputFileError
from cagepipe.geometry.formation import rectangle
from cagepipe.options import N_B_BOXES
from cagepipe.shapes.shape import Shape, ShapeSet
from cagepipe.study.formations import FORMAT_VERSION, StudyFormation, read_formations

_FORMAT = parquet_tables.TableFormat(
    b"cagepipe.study", FORMAT_VERSION, "study_shard", "study results"
)


def shard_shapes(
    shape_set: ShapeSet,
    *,
    shard: int,
    shard_size: int,
    sample: int | None = None,
    sample_seed: int = 0,
) -> list[Shape]:
    """Shapes of one shard: chunk `shard` of `shard_size` (of a seeded sample, when given).

    A shard past the end of the set is empty (a set may import fewer shapes than configured).
    """
    if shard < 0 or shard_size < 1:
        raise InputFileError(f"shard must be >= 0 and shard size >= 1, got {shard}, {shard_size}")
    shapes = shape_set.shapes
    if sample is not None and sample < len(shapes):
        picks = np.sort(np.random.default_rng(sample_seed).choice(len(shapes), sample, False))
        shapes = [shapes[i] for i in picks]
    return shapes[shard * shard_size : (shard + 1) * shard_size]


_RESULT_SCHEMA = pa.schema(
    [
        ("set", pa.string()),
        ("shape_id", pa.string()),
        ("formation_id", pa.string()),
        ("kind", pa.string()),
        ("w_mm", pa.float64()),
        ("h_mm", pa.float64()),
        ("caged", pa.bool_()),
        ("largest_region", pa.int64()),
        ("n_regions", pa.int64()),
        ("test_ms", pa.float64()),
    ]
)


RESULT_COLUMNS = tuple(_RESULT_SCHEMA.names)
"""Columns of a shard's results, one row a (shape, formation) test."""


def run_shard(
    set_name: str,
    shapes: list[Shape],
    formations: list[StudyFormation],
    *,
    finger_radius_mm: float,
    grid: Grid,
    n_b: int = N_B_BOXES,
    certified: bool = False,
    supersample: int = 3,
) -> pd.DataFrame:
    """Caging test of every shape with every formation; one row a (shape, formation) pair.

    `supersample` refines the meta-object lattice of every formation's off-line map.
    """
    maps = [
        offline_map(rectangle(f.w_mm, f.h_mm, finger_radius_mm), grid, supersample=supersample)
        for f in formations
    ]
    rows = []
    for shape in shapes:
        # the certified rule's depths depend on the finger offsets, so only plain meta-objects
        # are shared across formations
        meta = None if certified else meta_objects(shape.polygon, maps[0])
        for f, omap in zip(formations, maps, strict=True):
            r = cage_test(shape.polygon, omap, n_b=n_b, certified=certified, meta=meta)
            rows.append(
                (
                    set_name,
                    shape.id,
                    f.id,
                    f.kind,
                    f.w_mm,
                    f.h_mm,
                    r.caged,
                    r.largest_region,
                    len(r.regions),
                    r.elapsed_ms["total"],
                )
            )
    return pd.DataFrame(rows, columns=list(RESULT_COLUMNS))


def write_results(path: str | Path, results: pd.DataFrame, *, grid: Grid, n_b: int) -> None:
    """Write a shard's results (parquet, atomic), with the grid and n_b in its metadata."""
    table = pa.Table.from_pandas(results, schema=_RESULT_SCHEMA, preserve_index=False)
    _FORMAT.write(path, table, grid=grid.describe(), n_b=n_b)


def read_results(paths: list[str | Path]) -> pd.DataFrame:
    """Concatenate shard results; a file that is not a shard of this version is an error."""
    return _FORMAT.read(paths)


def read_shard_metadata(path: str | Path) -> tuple[Grid, int]:
    """(grid, n_b) a shard was computed with, from its metadata (the ``study_shard`` contract)."""
    meta = parquet_tables.read_metadata(
        path, key=_FORMAT.key, contract=_FORMAT.contract, what=_FORMAT.what
    )
    g = meta["grid"]
    return Grid(g["nx"], g["ny"], g["ntheta"], g["extent_mm"]), int(meta["n_b"])


def run_shard_file(
    shapes_path: str | Path,
    formations_path: str | Path,
    out: str | Path,
    *,
    shard: int,
    shard_size: int,
    grid: Grid,
    n_b: int,
    sample: int | None = None,
    sample_seed: int = 0,
    certified: bool = False,
    supersample: int = 3,
) -> dict:
    """`run_shard` on chunk `shard` of a shape-set file with a formation file; writes `out`.

    Returns a JSON-ready summary: set, shard, shapes, formations, tests, seconds, tests_per_s.
    """
    from cagepipe.shapes.io import read_shape_set

    formations, finger_radius, _ = read_formations(formations_path)
    shape_set = read_shape_set(shapes_path)
    chunk = shard_shapes(
        shape_set, shard=shard, shard_size=shard_size, sample=sample, sample_seed=sample_seed
    )
    start = time.perf_counter()
    results = run_shard(
        shape_set.name,
        chunk,
        formations,
        finger_radius_mm=finger_radius,
        grid=grid,
        n_b=n_b,
        certified=certified,
        supersample=supersample,
    )
    seconds = time.perf_counter() - start
    write_results(out, results, grid=grid, n_b=n_b)
    tests = len(results)
    return {
        "set": shape_set.name,
        "shard": shard,
        "shapes": len(chunk),
        "formations": len(formations),
        "tests": tests,
        "seconds": round(seconds, 3),
        "tests_per_s": round(tests / seconds, 1) if seconds > 0 else None,
    }
