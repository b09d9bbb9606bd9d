"""Which shapes a design cages with a proven cage: design-level certification of a shape sample.

A design cages a shape when any of its formations does: the basic design's 20 formations, or a
one-actuator row (h fixed, every width of the shards at that h). The certified sample
(`cagepipe.study.certified`) measures the share of single caged verdicts that are real; a
shape needs only one real cage among its caged formations, so this module decides it per shape.

For a seeded sample of shapes per set (all shapes, caged or not), each design's plain-rule caged
formations of the shape are certified (`certify_verdict`) one after the other, smallest caging
region first (in the certified sample, a quarter of the verdicts with the smallest regions are
45 % cages against 30 % for the largest quarter, and they are certified faster), until one is
a proven cage. When none is, the undecided ones get a second pass with a larger round budget.
The shape's design proof (`design_proof`) is then

- ``cage``: one formation is a proven cage (column proof_formation_id names it);
- ``escape``: every plain-caged formation is a proven escape, or the plain rule cages none;
- ``undecided``: otherwise (no cage proven, at least one formation undecided).

The sample is cut into chunks per set (`chunk_size` shapes of the set's sample in draw
order); a set's draw depends only on the seed and the set, so the chunks joined are the
unsharded sample, every design is decided on the same shapes, and a larger sample extends a
smaller one.
"""

from __future__ import annotations

import re
import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from cagepipe import parquet_tables
from cagepipe.caging.certify import Refinement, certify_verdict
from cagepipe.caging.cspace import Grid, offline_map
from cagepipe.caging.regions import CageResult, cage_test
from cagepipe.errors import InputFileError
from cagepipe.geometry.formation import rectangle
from cagepipe.shapes.shape import ShapeSet
from cagepipe.study.certified import (
    PROOF_ONLY,
    PROOFS,
    VERDICT_FAILURES,
    retry_refinement,
    stratified_share,
)
from cagepipe.study.tables import ALL_SETS

BASIC = "basic"
"""Name of the basic design (its formations: the shards' rows of kind 'basic')."""

_ROW = re.compile(r"h(\d+(?:\.\d+)?)")

FORMAT_VERSION = 1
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
(n_caged > 0), tried (formations certified), n_cage / n_escape / n_undecided (their final
answers), proof (`design_proof`), proof_formation_id (the proven cage, else empty), passes
(0: nothing to certify, 1, or 2 when the undecided were certified again), retried
(certifications of the second pass), error (messages of failed certifications, counted as
undecided), cpu_ms (process CPU time of the shape's design, maps aside) and wall_ms."""

_FORMAT = parquet_tables.TableFormat(
    b"cagepipe.certified_design", FORMAT_VERSION, "study_certified_design", "design proofs",
    DESIGN_COLUMNS,
)  # fmt: skip


def design_name(h_mm: float | None) -> str:
    """`BASIC` for None, else the row's name ('h30' for 30 mm)."""
    return BASIC if h_mm is None else f"h{h_mm:g}"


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
    the plain rule cages the shape with none), else ``undecided``.
    """
    unknown = set(proofs) - set(PROOFS)
    if unknown:
        raise InputFileError(f"design proof: unknown answers {sorted(unknown)}; valid: {PROOFS}")
    if "cage" in proofs:
        return "cage"
    if all(p == "escape" for p in proofs):
        return "escape"
    return "undecided"


def design_formations(results: pd.DataFrame, design: str) -> pd.DataFrame:
    """The shard rows of `design`'s formations: kind 'basic' for `BASIC`, else every
    formation but the squares at the row's h."""
    h = design_row(design)
    if h is None:
        return results[results["kind"] == "basic"]
    return results[(results["kind"] != "square") & np.isclose(results["h_mm"], h)]


def sample_shapes(results: pd.DataFrame, *, per_set: int, seed: int = 0) -> pd.DataFrame:
    """Seeded sample of `per_set` shapes of each set of the shard rows (all if fewer).

    A set's sample is the first `per_set` shapes of a seeded permutation of its sorted shape
    ids, kept in draw order: it depends only on `seed`, the set's name and its shape ids (the
    shards of other designs over the same shapes give the same sample), and a larger
    `per_set` extends a smaller one (its first chunks are the same).

    Returns
    -------
    DataFrame
        Columns set, shape_id, set_shapes (the set's shapes); sets sorted, shapes in draw
        order.
    """
    if per_set < 1:
        raise InputFileError(
            f"design certification: per_set = {per_set} is out of range; valid: >= 1"
        )
    parts = []
    for name in sorted(results["set"].unique()):
        ids = np.sort(results.loc[results["set"] == name, "shape_id"].unique())
        order = np.random.default_rng([seed, zlib.crc32(name.encode())]).permutation(len(ids))
        picks = ids[order[:per_set]]
        parts.append(pd.DataFrame({"set": name, "shape_id": picks, "set_shapes": len(ids)}))
    if not parts:
        return pd.DataFrame({"set": [], "shape_id": [], "set_shapes": []})
    return pd.concat(parts, ignore_index=True)


@dataclass
class _Candidate:
    """A plain-caged formation of a shape's design, its rerun test and its latest answer."""

    formation_id: str
    w_mm: float
    h_mm: float
    result: CageResult | None = None
    proof: str = "undecided"
    error: str = ""
    tried: bool = False


def _caged(c: _Candidate) -> bool:
    """The candidate's rerun test exists and cages (it can be certified again)."""
    return c.result is not None and c.result.caged


def _certify(shape, c: _Candidate, omap, *, n_b: int, r_f: float, refinement: Refinement):
    """Certify candidate `c` in place with `refinement` (its caging test rerun once)."""
    formation = rectangle(c.w_mm, c.h_mm, r_f)
    try:
        if c.result is None:
            c.result = cage_test(shape.polygon, omap, n_b=n_b)
            if not c.result.caged:
                raise InputFileError(
                    f"{c.formation_id} does not cage the shape on {omap.grid} (the shards and "
                    "the grid disagree)"
                )
        proof = certify_verdict(shape.polygon, formation, c.result, refinement=refinement)["proof"]
        c.proof, c.error = (proof if proof in PROOFS else "undecided"), ""
    except VERDICT_FAILURES as exc:
        c.proof, c.error = "undecided", f"{c.formation_id}: {type(exc).__name__}: {exc}"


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
                    todo = [c for c in candidates if c.proof == "undecided" and _caged(c)]
                if not todo:
                    break
                passes += 1
                for c in todo:
                    if c.formation_id not in maps:
                        formation = rectangle(c.w_mm, c.h_mm, finger_radius_mm)
                        maps[c.formation_id] = offline_map(formation, grid, supersample=supersample)
                    _certify(
                        shape, c, maps[c.formation_id], n_b=n_b, r_f=finger_radius_mm,
                        refinement=budget,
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


def sample_chunk(sample: pd.DataFrame, *, chunk: int, chunk_size: int) -> pd.DataFrame:
    """Chunk `chunk` of each set's shape sample: its shapes chunk·size … (chunk + 1)·size − 1
    in the sample's order (empty past the end). Column chunk records it."""
    if chunk < 0 or chunk_size < 1:
        raise InputFileError(
            f"design certification: chunk {chunk}, chunk size {chunk_size} out of range; "
            "valid: chunk >= 0, chunk size >= 1"
        )
    position = sample.groupby("set", sort=False).cumcount()
    keep = (position >= chunk * chunk_size) & (position < (chunk + 1) * chunk_size)
    return sample[keep].assign(chunk=chunk).reset_index(drop=True)


def write_design_proofs(path: str | Path, proofs: pd.DataFrame, **metadata) -> None:
    """Write design proofs (parquet, atomic) with `metadata` (version added) under key
    ``cagepipe.certified_design``."""
    _FORMAT.write(path, pa.Table.from_pandas(proofs, preserve_index=False), **metadata)


def read_design_proofs(paths: list[str | Path]) -> pd.DataFrame:
    """Concatenate design-certification files; one not of this version is an error."""
    return _FORMAT.read(paths)


RATE_COLUMNS = (
    "design",
    "h_mm",
    "set",
    "n_shapes",
    "set_shapes",
    "n_plain_caged",
    "plain_rate",
    "plain_ci_low",
    "plain_ci_high",
    "n_cage",
    "n_escape",
    "n_undecided",
    "n_error",
    "certified_rate",
    "certified_ci_low",
    "certified_ci_high",
    "certified_rate_upper",
    "upper_ci_low",
    "upper_ci_high",
    "share_undecided",
    "mean_tried",
    "max_tried",
    "median_cpu_ms",
    "p90_cpu_ms",
    "total_cpu_s",
)
"""Columns of ``certified_design_rate``: per design and set (and pooled, set 'all'), the
sampled shapes, the plain rate on them, the counts of each design proof, the design-level
certified rate (proven cages; undecided as escapes) and its upper value (undecided as cages),
each with its Wilson 95 % interval, the undecided share, formations certified per shape
(mean, max) and CPU time per shape (median, p90, total in s). Rates are fractions."""


def _share(d: pd.DataFrame, mask: pd.Series) -> tuple[float, float, float]:
    """Share of `mask` among the shapes `d` with its 95 % interval, sets as strata weighted by
    their shapes (one set: the plain Wilson interval)."""
    strata = mask.astype(int).groupby(d["set"])
    size = d.groupby("set")["set_shapes"].first()
    return stratified_share(strata.sum(), strata.size(), size.loc[strata.size().index])


def design_rate_table(proofs: pd.DataFrame) -> pd.DataFrame:
    """Design-level rates of design proofs (`RATE_COLUMNS`), one row a design and set.

    A set is one stratum (plain Wilson intervals); the pooled row (set 'all') weights the sets
    by their shapes (set_shapes), with Wilson's interval at the effective sample size.
    """
    rows = []
    designs = sorted(proofs["design"].unique(), key=lambda d: (d != BASIC, design_row(d) or 0))
    sets = sorted(proofs["set"].unique())
    for design in designs:
        own = proofs[proofs["design"] == design]
        for name in [*sets, ALL_SETS]:
            d = own if name == ALL_SETS else own[own["set"] == name]
            if d.empty:
                continue
            size = d.groupby("set")["set_shapes"].first()
            plain = _share(d, d["plain_caged"])
            cage = _share(d, d["proof"] == "cage")
            upper = _share(d, d["proof"] != "escape")
            undecided = _share(d, d["proof"] == "undecided")
            rows.append(
                {
                    "design": design,
                    "h_mm": design_row(design) if design != BASIC else np.nan,
                    "set": name,
                    "n_shapes": len(d),
                    "set_shapes": int(size.sum()),
                    "n_plain_caged": int(d["plain_caged"].sum()),
                    "plain_rate": plain[0],
                    "plain_ci_low": plain[1],
                    "plain_ci_high": plain[2],
                    **{f"n_{p}": int((d["proof"] == p).sum()) for p in PROOFS},
                    "n_error": int((d["error"].fillna("") != "").sum()),
                    "certified_rate": cage[0],
                    "certified_ci_low": cage[1],
                    "certified_ci_high": cage[2],
                    "certified_rate_upper": upper[0],
                    "upper_ci_low": upper[1],
                    "upper_ci_high": upper[2],
                    "share_undecided": undecided[0],
                    "mean_tried": float(d["tried"].mean()),
                    "max_tried": int(d["tried"].max()),
                    "median_cpu_ms": float(d["cpu_ms"].median()),
                    "p90_cpu_ms": float(d["cpu_ms"].quantile(0.9)),
                    "total_cpu_s": float(d["cpu_ms"].sum() / 1000),
                }
            )
    return pd.DataFrame(rows, columns=list(RATE_COLUMNS))


def certify_design_file(
    shard_paths: list[str | Path],
    shape_paths: list[str | Path],
    formations_path: str | Path,
    out: str | Path,
    *,
    design: str,
    per_set: int,
    seed: int,
    chunk: int = 0,
    chunk_size: int | None = None,
    supersample: int = 3,
    refinement: Refinement = PROOF_ONLY,
    retry_rounds: int = 0,
) -> dict:
    """Chunk `chunk` (of `chunk_size` shapes a set; None: the whole sample) of the seeded shape
    sample of the shards, `design` decided for each shape on the shards' grid and n_b (the
    undecided formations of a shape without a proven cage again with `retry_rounds` leak
    refinements when that exceeds the first pass's); written at `out`. Returns a JSON-ready
    summary: shapes, design proofs, formations certified, CPU seconds."""
    from cagepipe.shapes.io import read_shape_set
    from cagepipe.study.formations import read_formations
    from cagepipe.study.shards import read_results, read_shard_metadata

    design_row(design)  # a bad name fails before the shards are read
    grid, n_b = read_shard_metadata(shard_paths[0])
    _, finger_radius, _ = read_formations(formations_path)
    results = read_results(shard_paths)
    sample = sample_shapes(results, per_set=per_set, seed=seed)
    size = chunk_size or max(len(sample), 1)
    part = sample_chunk(sample, chunk=chunk, chunk_size=size)
    retry = retry_refinement(refinement, retry_rounds)
    keys = pd.MultiIndex.from_frame(part[["set", "shape_id"]])
    mine = results[pd.MultiIndex.from_frame(results[["set", "shape_id"]]).isin(keys)]
    start = time.process_time()
    proofs = certify_designs(
        part,
        mine,
        [read_shape_set(p) for p in shape_paths],
        designs=[design],
        finger_radius_mm=finger_radius,
        grid=grid,
        n_b=n_b,
        supersample=supersample,
        refinement=refinement,
        retry=retry,
    )
    cpu = time.process_time() - start
    write_design_proofs(
        out,
        proofs,
        grid=grid.describe(),
        n_b=n_b,
        design=design,
        per_set=per_set,
        seed=seed,
        chunk=chunk,
        chunk_size=size,
        retry_rounds=retry_rounds,
    )
    return {
        "shapes": len(proofs),
        **{p: int((proofs["proof"] == p).sum()) for p in PROOFS},
        "certified": int(proofs["tried"].sum()),
        "errors": int((proofs["error"] != "").sum()),
        "cpu_seconds": round(cpu, 3),
    }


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
