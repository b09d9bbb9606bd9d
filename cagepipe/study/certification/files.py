"""The certification jobs: the study's shards in, certified chunks and their tables out."""

from __future__ import annotations

import time
from pathlib import Path

import pandas as pd

from cagepipe.caging.certify import Refinement
from cagepipe.study.certification.designs import (
    certify_designs,
    design_row,
    read_design_proofs,
    write_design_proofs,
)
from cagepipe.study.certification.rates import certified_rate_tables, design_rate_table
from cagepipe.study.certification.samples import sample_caged, sample_chunk, sample_shapes
from cagepipe.study.certification.shares import certified_shares
from cagepipe.study.certification.verdict import PROOF_ONLY, PROOFS, retry_refinement
from cagepipe.study.certification.verdicts import certify_sample, read_certified, write_certified


def certify_file(
    shard_paths: list[str | Path],
    shape_paths: list[str | Path],
    formations_path: str | Path,
    out: str | Path,
    *,
    per_set: int,
    seed: int,
    design: str | None = None,
    chunk: int = 0,
    chunk_size: int | None = None,
    supersample: int = 3,
    refinement: Refinement = PROOF_ONLY,
    retry_rounds: int = 0,
) -> dict:
    """Certify chunk `chunk` of a seeded sample of the shards, written at `out` (parquet).

    design None: the sample of the basic design's caged verdicts (`sample_caged`), each one
    certified (`certify_sample`); else the sample of each set's shapes (`sample_shapes`),
    `design` ('basic' or a row 'h<mm>') decided for each (`certify_designs`). `chunk_size`
    verdicts or shapes a set (None: the whole sample); the shards' grid and n_b; the undecided
    again with `retry_rounds` leak refinements when that exceeds the first pass's.

    Returns
    -------
    dict
        JSON-ready summary. Verdicts: verdicts, the count of each proof, errors, retried,
        seconds (wall). Design: shapes, the count of each design proof, certified
        (formations), errors, cpu_seconds.
    """
    from cagepipe.shapes.io import read_shape_set
    from cagepipe.study.formations import read_formations
    from cagepipe.study.shards import read_results, read_shard_metadata

    if design is not None:
        design_row(design)  # a bad name fails before the shards are read
    grid, n_b = read_shard_metadata(shard_paths[0])
    _, finger_radius, _ = read_formations(formations_path)
    results = read_results(shard_paths)
    draw = sample_caged if design is None else sample_shapes
    sample = draw(results, per_set=per_set, seed=seed)
    size = chunk_size or max(len(sample), 1)
    part = sample_chunk(sample, chunk=chunk, chunk_size=size)
    kw = {
        "finger_radius_mm": finger_radius,
        "grid": grid,
        "n_b": n_b,
        "supersample": supersample,
        "refinement": refinement,
        "retry": retry_refinement(refinement, retry_rounds),
    }
    shape_sets = [read_shape_set(p) for p in shape_paths]
    meta = {"grid": grid.describe(), "n_b": n_b}
    rest = {
        "per_set": per_set, "seed": seed, "chunk": chunk, "chunk_size": size,
        "retry_rounds": retry_rounds,
    }  # fmt: skip
    if design is None:
        start = time.perf_counter()
        certified = certify_sample(part, shape_sets, **kw)
        seconds = time.perf_counter() - start
        write_certified(out, certified, **meta, **rest)
        return {
            "verdicts": len(certified),
            **{p: int((certified["proof"] == p).sum()) for p in PROOFS},
            "errors": int((certified["error"] != "").sum()),
            "retried": int((certified["passes"] == 2).sum()),
            "seconds": round(seconds, 3),
        }
    keys = pd.MultiIndex.from_frame(part[["set", "shape_id"]])
    mine = results[pd.MultiIndex.from_frame(results[["set", "shape_id"]]).isin(keys)]
    start = time.process_time()
    proofs = certify_designs(part, mine, shape_sets, designs=[design], **kw)
    cpu = time.process_time() - start
    write_design_proofs(out, proofs, **meta, design=design, method=refinement.method,
                        delta_mm=refinement.delta_mm, **rest)  # fmt: skip
    return {
        "shapes": len(proofs),
        **{p: int((proofs["proof"] == p).sum()) for p in PROOFS},
        "certified": int(proofs["tried"].sum()),
        "errors": int((proofs["error"] != "").sum()),
        "cpu_seconds": round(cpu, 3),
    }


def certified_tables_file(
    certified_paths: list[str | Path],
    study_tables: str | Path,
    out: str | Path,
    tables_dir: str | Path,
) -> pd.DataFrame:
    """The certified chunks joined into one verdict file at `out`, and into `tables_dir` the
    shares (`certified_shares`) and the certified rate tables of the study's tables folder.
    Returns the shares table."""
    from cagepipe.study.tables import read_table, write_tables

    certified = read_certified(certified_paths)
    write_certified(out, certified, chunks=len(certified_paths))
    study = {n: read_table(study_tables, n) for n in ("basic_rate", "row_rate", "formation_rate")}
    shares = certified_shares(certified)
    write_tables(
        {"certified_shares": shares, **certified_rate_tables(study, certified)}, tables_dir
    )
    return shares


def design_tables_file(
    proof_paths: list[str | Path], out: str | Path, tables_dir: str | Path
) -> pd.DataFrame:
    """The design-certification chunks joined at `out` and their rates written into
    `tables_dir` as ``certified_design_rate`` (csv + parquet). Returns the rate table."""
    from cagepipe.study.tables import write_tables

    proofs = read_design_proofs(proof_paths)
    write_design_proofs(out, proofs, chunks=len(proof_paths))
    rates = design_rate_table(proofs)
    write_tables({"certified_design_rate": rates}, tables_dir)
    return rates
