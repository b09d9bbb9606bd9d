"""A tiny formation study written as files, for the certified-sample tests: two random sets
of four shapes, two shards each, on a coarse grid."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from cagepipe import shapes, study
from cagepipe.caging.cspace import Grid

GRID = Grid(80, 80, 48, 110.0)


def write_tiny_study(folder: Path, seeds: dict[str, int]) -> tuple[dict, pd.DataFrame]:
    """Write formations.json, the shape sets of `seeds` (group -> seed) and their shards under
    `folder`; return the files ({"shards": [...], "shapes": [...]}) and the shards' results."""
    formations = study.study_formations([16, 32, 48], [20, 30])
    study.write_formations(
        folder / "formations.json", formations, finger_radius_mm=0.0, diameter_mm=80.0
    )
    files = {"shards": [], "shapes": []}
    frames = []
    for group, seed in seeds.items():
        shape_set = shapes.random_set(group, 4, seed=seed)
        files["shapes"].append(folder / f"{shape_set.name}.parquet")
        shapes.write_shape_set(shape_set, files["shapes"][-1])
        for k in (0, 1):
            chunk = shape_set.shapes[2 * k : 2 * k + 2]
            r = study.run_shard(shape_set.name, chunk, formations, finger_radius_mm=0.0, grid=GRID)
            files["shards"].append(folder / f"{shape_set.name}-{k}.parquet")
            study.write_results(files["shards"][-1], r, grid=GRID, n_b=25)
            frames.append(r)
    return files, pd.concat(frames, ignore_index=True)
