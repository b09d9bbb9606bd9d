"""Which shapes a design cages with a proven cage: design-level certification of a shape sample.

A design cages a shape when any of its formations does: the basic design's 20 formations, or a
one-actuator row (h fixed, every width of the shards at that h). The certified sample
(`cagepipe.study.certification.verdicts`) measures the share of single caged verdicts that are
real; a shape needs only one real cage among its caged formations, so this module decides it
per shape.

For a seeded sample of shapes per set (all shapes, caged or not), each design's plain-rule caged
formations of the shape are certified one after the other, smallest caging region first (in the
certified sample, a quarter of the verdicts with the smallest regions are 45 % cages against
30 % for the largest quarter, and they are certified faster), until one is a proven cage. When
none is, the undecided ones get a second pass with a larger round budget. The shape's design
proof (`design_proof`) is then

- ``cage``: one formation is a proven cage (column proof_formation_id names it);
- ``escape``: every plain-caged formation is a proven escape, or the plain rule cages none;
- ``marginal`` (with a tolerance δ): no cage, at least one marginal and none undecided;
- ``undecided``: otherwise (no cage proven, at least one formation undecided).
"""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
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
from cagepipe.study.certification.verdict import (
    PROOF_ONLY,
    PROOFS,
    VerdictCertification,
    certify_caged,
)

BASIC = "basic"
"""Name of the basic design (its formations: the shards' rows of kind 'basic')."""

_ROW = re.compile(r"h(\d+(?:\.\d+)?)")

FORMAT_VERSION = 2
"""Version of a design-certification file (metadata key ``cagepipe.certified_design``)."""

DESIGN_COLUMNS = (
    "set",
    "shape_id",
    "design",
    "h_mm",
    "set_shapes",
    "chunk",
    "n_formations",
    "n_caged",
    "plain_caged",
    "tried",
    "n_cage",
    "n_escape",
    "n_marginal",
    "n_undecided",
    "proof",
    "proof_formation_id",
    "passes",
    "retried",
    "error",
    "cpu_ms",
    "wall_ms",
)
"""Columns of a design-certification file, one row a (shape, design): set, shape_id, design
(`BASIC` or 'h30': the one-actuator row at h = 30 mm), h_mm (the row's h; NaN for the basic
design), set_shapes (shapes of the set: the stratum's size), chunk, n_formations (the design's
formations tested on the shape), n_caged (of them caged by the plain rule), plain_caged
(n_caged > 0), tried (formations certified), n_cage / n_escape / n_marginal / n_undecided (their
final answers), proof (`design_proof`), proof_formation_id (the proven cage, else empty), passes
(0: nothing to certify, 1, or 2 when the undecided were certified again), retried
(certifications of the second pass), error (messages of failed certifications, counted as
undecided), cpu_ms (process CPU time of the shape's design, maps aside) and wall_ms."""

_FORMAT = parquet_tables.TableFormat(
    b"cagepipe.certified_design", FORMAT_VERSION, "study_certified_design", "design proofs",
    DESIGN_COLUMNS,
)  # fmt: skip


def design_row(design: str) -> float | None:
    """h in mm of a row design ('h30' → 30.0), None for `BASIC`.

    Raises
    ------
    InputFileError
        `design` is neither 'basic' nor 'h' followed by a height in mm.
    """
    if design == BASIC:
        return None
    m = _ROW.fullmatch(design)
    if m is None or float(m.group(1)) <= 0:
        raise InputFileError(
            f"design {design!r} is not valid; valid: 'basic' or a row 'h<mm>' (e.g. 'h30')"
        )
    return float(m.group(1))


def design_proof(proofs: Sequence[str]) -> str:
    """A design's proof for a shape from the final answers of its plain-caged formations.

    ``cage`` when any is a proven cage, ``escape`` when all are proven escapes (an empty list:
    the plain rule cages the shape with none), ``marginal`` when the others are, else
    ``undecided``.
    """
    unknown = set(proofs) - set(PROOFS)
    if unknown:
        raise InputFileError(f"design proof: unknown answers {sorted(unknown)}; valid: {PROOFS}")
    if "cage" in proofs:
        return "cage"
    if all(p == "escape" for p in proofs):
        return "escape"
    if "undecided" not in proofs:
        return "marginal"
    return "undecided"


def design_formations(results: pd.DataFrame, design: str) -> pd.DataFrame:
    """The shard rows of `design`'s formations: kind 'basic' for `BASIC`, else every
    formation but the squares at the row's h."""
    h = design_row(design)
    if h is None:
        return results[results["kind"] == "basic"]
    return results[(results["kind"] != "square") & np.isclose(results["h_mm"], h)]


@dataclass
class _Candidate:
    """A plain-caged formation of a shape's design and its certification so far."""

    formation_id: str
    w_mm: float
    h_mm: float
    certification: VerdictCertification = field(default_factory=VerdictCertification)
    tried: bool = False

    @property
    def proof(self) -> str:
        return self.certification.proof

    @property
    def error(self) -> str:
        e = self.certification.error
        return f"{self.formation_id}: {e}" if e else ""

    def recertifiable(self) -> bool:
        """Undecided, and its rerun test exists and cages (it can be certified again)."""
        result = self.certification.result
        return self.proof == "undecided" and result is not None and result.caged


def certify_designs(
    sample: pd.DataFrame,
    results: pd.DataFrame,
    shape_sets: list[ShapeSet],
    *,
    designs: Sequence[str],
    finger_radius_mm: float,
    grid: Grid,
    n_b: int,
    supersample: int = 3,
    refinement: Refinement = PROOF_ONLY,
    retry: Refinement | None = None,
) -> pd.DataFrame:
    """Each design's proof for each sampled shape (`DESIGN_COLUMNS`).

    Parameters
    ----------
    sample : DataFrame
        Shapes (set, shape_id, set_shapes; `sample_shapes`, chunk optional).
    results : DataFrame
        Shard rows of the shapes (`cagepipe.study.shards.RESULT_COLUMNS`) with every formation
        of the designs.
    shape_sets : list of ShapeSet
    designs : sequence of str
        `BASIC` and/or rows 'h<mm>'.
    finger_radius_mm : float
    grid : Grid
        The shards' grid (the caging test is rerun on it for the regions).
    n_b : int
    supersample : int
    refinement : Refinement
        The first pass.
    retry : Refinement or None
        The second pass over the undecided formations of a shape with no proven cage.
    """
    shapes = {(s.name, shape.id): shape for s in shape_sets for shape in s.shapes}
    by_shape = {key: rows for key, rows in results.groupby(["set", "shape_id"], sort=False)}
    maps = {}
    records = []
    for s in sample.itertuples():
        shape = shapes.get((s.set, s.shape_id))
        rows = by_shape.get((s.set, s.shape_id))
        if shape is None or rows is None:
            what = "shape" if shape is None else "shard rows"
            raise InputFileError(
                f"design certification: {what} of {s.shape_id} ({s.set}) not found"
            )
        for design in designs:
            own = design_formations(rows, design)
            if own.empty:
                raise InputFileError(
                    f"design certification: no formation of design {design} in the shards of "
                    f"{s.shape_id} ({s.set})"
                )
            caged = own[own["caged"]].sort_values(["largest_region", "formation_id"])
            cpu, wall = time.process_time(), time.perf_counter()
            candidates = [
                _Candidate(r.formation_id, float(r.w_mm), float(r.h_mm)) for r in caged.itertuples()
            ]
            passes, retried = 0, 0
            for budget, todo in ((refinement, candidates), (retry, None)):
                if budget is None or any(c.proof == "cage" for c in candidates):
                    break
                if todo is None:  # the second pass: the undecided ones the grid cages
                    todo = [c for c in candidates if c.recertifiable()]
                if not todo:
                    break
                passes += 1
                for c in todo:
                    formation = rectangle(c.w_mm, c.h_mm, finger_radius_mm)
                    if c.formation_id not in maps:
                        maps[c.formation_id] = offline_map(formation, grid, supersample=supersample)
                    certify_caged(
                        shape.polygon, formation, maps[c.formation_id], n_b=n_b,
                        refinements=(budget,), label=f"{s.shape_id} with {c.formation_id}",
                        so_far=c.certification,
                    )  # fmt: skip
                    c.tried = True
                    retried += passes == 2
                    if c.proof == "cage":
                        break
            answers = [c.proof for c in candidates if c.tried]
            records.append(
                {
                    "set": s.set,
                    "shape_id": s.shape_id,
                    "design": design,
                    "h_mm": np.nan if design_row(design) is None else design_row(design),
                    "set_shapes": int(s.set_shapes),
                    "chunk": int(getattr(s, "chunk", 0)),
                    "n_formations": len(own),
                    "n_caged": len(caged),
                    "plain_caged": bool(len(caged)),
                    "tried": len(answers),
                    **{f"n_{p}": answers.count(p) for p in PROOFS},
                    "proof": design_proof(answers),
                    "proof_formation_id": next(
                        (c.formation_id for c in candidates if c.proof == "cage"), ""
                    ),
                    "passes": passes,
                    "retried": retried,
                    "error": "; ".join(c.error for c in candidates if c.error),
                    "cpu_ms": 1000 * (time.process_time() - cpu),
                    "wall_ms": 1000 * (time.perf_counter() - wall),
                }
            )
    return pd.DataFrame(records, columns=list(DESIGN_COLUMNS))


def write_design_proofs(path: str | Path, proofs: pd.DataFrame, **metadata) -> None:
    """Write design proofs (parquet, atomic) with `metadata` (version added) under key
    ``cagepipe.certified_design``."""
    _FORMAT.write(path, pa.Table.from_pandas(proofs, preserve_index=False), **metadata)


def read_design_proofs(paths: list[str | Path]) -> pd.DataFrame:
    """Concatenate design-certification files; one not of this version is an error."""
    return _FORMAT.read(paths)
