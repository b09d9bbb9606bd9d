"""How many of the study's plain-rule cages are real: the certified sample of caged verdicts.

A seeded sample of the caged verdicts of the basic design, stratified by set and row h
(`cagepipe.study.certification.samples.sample_caged`), is certified: the largest region,
seeded at its optimal configuration, refined until proven a cage, proven an escape, or
undecided at the floor. The shares of each proof per set and row are in
`cagepipe.study.certification.shares.certified_shares`.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from cagepipe import parquet_tables
from cagepipe.caging.certify import Refinement
from cagepipe.caging.cspace import Grid, offline_map
from cagepipe.errors import InputFileError
from cagepipe.geometry.formation import rectangle
from cagepipe.shapes.shape import ShapeSet
from cagepipe.study.certification.verdict import PROOF_ONLY, PROOFS, certify_caged

FORMAT_VERSION = 1
"""Version of a certified chunk file (metadata key ``cagepipe.certified``)."""

CERTIFIED_COLUMNS = (
    "stratum_caged",
    "chunk",
    "proof",
    "seeded",
    "error",
    "resolution_mm",
    "resolution_deg",
    "region_volume_mm2_rad",
    "escape_gap_mm",
    "certify_ms",
    "verdict_ms",
    "passes",
)
"""Columns a certified chunk adds to the sampled shard rows: stratum_caged (caged verdicts of
the verdict's set and row: the stratum's size), chunk, proof (one of `PROOFS`), seeded (False:
no collision-free configuration in the region), error (message of a failed certification, else
empty), resolution_mm / resolution_deg (box size and Δθ of the level decided at, the floor
level when undecided), region_volume_mm2_rad (certified free volume of a proven cage),
escape_gap_mm (narrowest clearance along a proven escape), certify_ms (the certifier's own
time, of the last pass), verdict_ms (wall time of the verdict: caging test rerun, seed,
certification passes; the formation's off-line map, built once a chunk, aside) and passes (1,
or 2 when an undecided verdict was certified again with a larger round budget). Further
scalar figures the certifier reports (`Certificate.to_json`) are kept under their own names."""

_FORMAT = parquet_tables.TableFormat(
    b"cagepipe.certified", FORMAT_VERSION, "study_certified", "certified verdicts",
    ("set", "h_mm", *CERTIFIED_COLUMNS),
)  # fmt: skip

_KNOWN = {
    "proof": "proof",
    "certified_resolution_mm": "resolution_mm",
    "certified_resolution_deg": "resolution_deg",
    "certified_region_volume_mm2_rad": "region_volume_mm2_rad",
    "escape_gap_mm": "escape_gap_mm",
    "certify_ms": "certify_ms",
}


def certify_sample(
    sample: pd.DataFrame,
    shape_sets: list[ShapeSet],
    *,
    finger_radius_mm: float,
    grid: Grid,
    n_b: int,
    supersample: int = 3,
    refinement: Refinement = PROOF_ONLY,
    retry: Refinement | None = None,
) -> pd.DataFrame:
    """Certify each sampled verdict: `sample` plus the proof columns (`CERTIFIED_COLUMNS`).

    The caging test is rerun on `grid` to get the verdict's regions (one off-line map per
    formation, built once). A verdict left undecided by `refinement` is certified once more
    with `retry` (a larger round budget), when given; column passes says how many were run,
    and verdict_ms covers both. A verdict the rerun no longer finds caged, or whose
    certification fails, is recorded as undecided with its message in column error.
    """
    shapes = {(s.name, shape.id): shape for s in shape_sets for shape in s.shapes}
    maps = {}
    records = []
    for r in sample.itertuples():
        shape = shapes.get((r.set, r.shape_id))
        if shape is None:
            raise InputFileError(f"certified sample: shape {r.shape_id} of {r.set} not found")
        formation = rectangle(r.w_mm, r.h_mm, finger_radius_mm)
        if r.formation_id not in maps:
            maps[r.formation_id] = offline_map(formation, grid, supersample=supersample)
        start = time.perf_counter()
        c = certify_caged(
            shape.polygon, formation, maps[r.formation_id], n_b=n_b,
            refinements=(refinement, retry), label=f"{r.shape_id} with {r.formation_id}",
        )  # fmt: skip
        record = {"proof": None, "error": c.error}
        if c.passes:
            record["passes"] = c.passes
        record |= {_KNOWN.get(k, k): v for k, v in c.fields.items() if np.isscalar(v)}
        record["verdict_ms"] = 1000 * (time.perf_counter() - start)
        record["seeded"] = record["proof"] is not None
        if record["proof"] not in PROOFS:
            record["proof"] = "undecided"
        records.append(record)
    proofs = pd.DataFrame(records, index=sample.index)
    out = sample.copy()
    for col in CERTIFIED_COLUMNS:
        if col in proofs:
            out[col] = proofs[col]
        elif col not in out:
            out[col] = np.nan
    extra = [c for c in proofs.columns if c not in out.columns]
    return pd.concat([out, proofs[extra]], axis=1)


def write_certified(path: str | Path, certified: pd.DataFrame, **metadata) -> None:
    """Write certified verdicts (parquet, atomic) with `metadata` (version added) under key
    ``cagepipe.certified``."""
    _FORMAT.write(path, pa.Table.from_pandas(certified, preserve_index=False), **metadata)


def read_certified(paths: list[str | Path]) -> pd.DataFrame:
    """Concatenate certified chunk files; a file that is not one of this version is an error."""
    return _FORMAT.read(paths)
