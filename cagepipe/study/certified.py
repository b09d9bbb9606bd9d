"""How many of the study's plain-rule cages are real: a certified, stratified sample.

The box-centre rule closes passages narrower than a box, so some "caged" verdicts are false.
A seeded sample of the caged verdicts of the basic design, stratified by set and row h, is
certified (`cagepipe.caging.certify.certify_verdict`: the largest region, seeded at its optimal
configuration, refined until proven a cage, proven an escape, or undecided at the floor).

The sample is cut into chunks (per set, `chunk_size` verdicts of the sorted sample each) that
run as separate jobs; a set's sample depends only on the seed, the set and its rows, so the
chunks of every set concatenated are the unsharded sample. The shares of each proof per set
and row are in `certified_shares`; rows pooled over strata are weighted by the strata's sizes
(the caged verdicts of each set and row), because every row gets the same quota.
"""

from __future__ import annotations

import time
import zlib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from cagepipe import parquet_tables
from cagepipe.caging.certify import Refinement, certify_verdict
from cagepipe.caging.cspace import Grid, offline_map
from cagepipe.caging.regions import cage_test
from cagepipe.errors import CagepipeError, InputFileError
from cagepipe.geometry.formation import rectangle
from cagepipe.shapes.shape import ShapeSet
from cagepipe.stats import Z_95, wilson
from cagepipe.study.tables import ALL_SETS

PROOFS = ("cage", "escape", "undecided")
"""The certifier's answers; a verdict whose region has no collision-free seed, or whose
certification failed (column error), counts as 'undecided'."""


PROOF_ONLY = Refinement(polish_levels=0)
"""The certifier's default schedule without the polish of a proven cage (margins, not proof)."""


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

VERDICT_FAILURES = (CagepipeError, ArithmeticError, LookupError, ValueError, MemoryError)
"""Failures of one verdict's certification that are recorded (column error), not raised, so
that one bad verdict does not end a chunk of hundreds."""


def sample_caged(results: pd.DataFrame, *, per_set: int, seed: int = 0) -> pd.DataFrame:
    """Seeded sample of the basic design's caged verdicts, stratified by set and row h.

    Each set's `per_set` draws are split evenly over its rows (the first rows take the
    remainder); a row with fewer caged verdicts gives all of them. A stratum's draw depends only
    on `seed`, its set and its h, not on the other strata (nor on the other sets' shards).

    Parameters
    ----------
    results : DataFrame
        Shard rows (`cagepipe.study.shards.RESULT_COLUMNS`).
    per_set : int
        Verdicts drawn per set (>= 1).
    seed : int

    Returns
    -------
    DataFrame
        The sampled rows plus column stratum_caged (caged verdicts of the row's set and h),
        sorted by set, h_mm, shape_id, formation_id.
    """
    if per_set < 1:
        raise InputFileError(f"certified sample: per_set = {per_set} is out of range; valid: >= 1")
    caged = results[(results["kind"] == "basic") & results["caged"]]
    parts = []
    for name, by_set in caged.groupby("set", sort=False):
        rows = sorted(by_set["h_mm"].unique())
        quota = [per_set // len(rows) + (k < per_set % len(rows)) for k in range(len(rows))]
        for h, k in zip(rows, quota, strict=True):
            stratum = by_set[by_set["h_mm"] == h].sort_values(["shape_id", "formation_id"])
            rng = np.random.default_rng([seed, zlib.crc32(name.encode()), round(1000 * h)])
            pick = np.sort(rng.choice(len(stratum), min(k, len(stratum)), replace=False))
            parts.append(stratum.iloc[pick].assign(stratum_caged=len(stratum)))
    if not parts:
        return caged.iloc[:0].assign(stratum_caged=pd.Series(dtype="int64"))
    return (
        pd.concat(parts)
        .sort_values(["set", "h_mm", "shape_id", "formation_id"])
        .reset_index(drop=True)
    )


def sample_chunk(sample: pd.DataFrame, *, chunk: int, chunk_size: int) -> pd.DataFrame:
    """Chunk `chunk` of each set's sample: its rows chunk·size … (chunk + 1)·size − 1 in the
    sample's order (empty past the end). Column chunk records it."""
    if chunk < 0 or chunk_size < 1:
        raise InputFileError(
            f"certified sample: chunk {chunk}, chunk size {chunk_size} out of range; "
            "valid: chunk >= 0, chunk size >= 1"
        )
    position = sample.groupby("set", sort=False).cumcount()
    keep = (position >= chunk * chunk_size) & (position < (chunk + 1) * chunk_size)
    return sample[keep].assign(chunk=chunk).reset_index(drop=True)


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
        record = {"proof": None, "error": ""}
        try:
            result = cage_test(shape.polygon, maps[r.formation_id], n_b=n_b)
            if not result.caged:
                raise InputFileError(
                    f"{r.shape_id} with {r.formation_id} is not caged on {grid} (the sample "
                    "and the grid disagree)"
                )
            fields = certify_verdict(shape.polygon, formation, result, refinement=refinement)
            record["passes"] = 1
            if retry is not None and fields["proof"] == "undecided":
                fields = certify_verdict(shape.polygon, formation, result, refinement=retry)
                record["passes"] = 2
            record |= {_KNOWN.get(k, k): v for k, v in fields.items() if np.isscalar(v)}
        except VERDICT_FAILURES as exc:
            record["error"] = f"{type(exc).__name__}: {exc}"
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


def stratified_share(k: np.ndarray, n: np.ndarray, size: np.ndarray) -> tuple[float, float, float]:
    """Share and 95 % interval of a stratified sample: k of n per stratum of `size` verdicts.

    The share is Σ W_h k_h/n_h with W_h = size_h/Σ size; the interval is Wilson's at the
    effective sample size p(1 − p)/Var (Var = Σ W_h² p_h(1 − p_h)/n_h), or at Σ n when the
    variance is 0 (every stratum all or nothing). One stratum: the plain Wilson interval.
    """
    k, n, size = (np.asarray(a, dtype=np.float64) for a in (k, n, size))
    used = n > 0
    if not used.any():
        return np.nan, np.nan, np.nan
    k, n, size = k[used], n[used], size[used]
    w = size / size.sum()
    p_h = k / n
    p = float(np.sum(w * p_h))
    var = float(np.sum(w**2 * p_h * (1 - p_h) / n))
    n_eff = p * (1 - p) / var if var > 0 else n.sum()
    low, high = wilson(np.array([p * n_eff]), np.array([n_eff]), Z_95)
    return p, float(low[0]), float(high[0])


def stratified_shares(certified: pd.DataFrame) -> dict[str, tuple[float, float, float]]:
    """Share of each proof of `certified` (one domain: any strata), with its 95 % interval,
    weighted by the strata (set, h_mm) sizes in column stratum_caged."""
    strata = certified.groupby(["set", "h_mm"], sort=False)
    size = strata["stratum_caged"].first().to_numpy()
    n = strata.size().to_numpy()
    return {
        p: stratified_share(strata["proof"].agg(lambda s, p=p: (s == p).sum()).to_numpy(), n, size)
        for p in PROOFS
    }


def certified_shares(certified: pd.DataFrame) -> pd.DataFrame:
    """Per set (and pooled, set 'all') and row h (h_mm NaN: every row), the number certified,
    the count and share of each proof and the 95 % interval of each share.

    A set's row is one stratum (plain Wilson interval); rows pooled over strata (h_mm NaN, or
    set 'all') weight each stratum by its size (`stratified_shares`).

    Columns: set, h_mm, n_certified, n_cage, n_escape, n_undecided, n_error, share_cage,
    share_escape, share_undecided, {cage,escape,undecided}_ci_low/_ci_high, median_verdict_ms,
    max_verdict_ms.
    """
    if "stratum_caged" not in certified:  # one stratum a (set, h): equal weights are exact
        certified = certified.assign(stratum_caged=1)
    if "error" not in certified:
        certified = certified.assign(error="")
    if "verdict_ms" not in certified:
        certified = certified.assign(verdict_ms=np.nan)
    sets = list(dict.fromkeys(certified["set"]))
    heights = sorted(certified["h_mm"].unique())
    rows = []
    for name in [*sets, ALL_SETS]:
        in_set = certified if name == ALL_SETS else certified[certified["set"] == name]
        for h in [*heights, np.nan]:
            d = in_set if np.isnan(h) else in_set[in_set["h_mm"] == h]
            if d.empty:
                continue
            row = {"set": name, "h_mm": h, "n_certified": len(d)}
            for p in PROOFS:
                row[f"n_{p}"] = int((d["proof"] == p).sum())
            row["n_error"] = int((d["error"].fillna("") != "").sum())
            for p, (share, low, high) in stratified_shares(d).items():
                row |= {f"share_{p}": share, f"{p}_ci_low": low, f"{p}_ci_high": high}
            row["median_verdict_ms"] = float(d["verdict_ms"].median())
            row["max_verdict_ms"] = float(d["verdict_ms"].max())
            rows.append(row)
    return pd.DataFrame(rows)


def retry_refinement(refinement: Refinement, rounds: int) -> Refinement | None:
    """The second pass's schedule: `refinement` with `rounds` leak rounds, or None when that
    is no more than the first pass's."""
    return replace(refinement, max_rounds=rounds) if rounds > refinement.max_rounds else None


def write_certified(path: str | Path, certified: pd.DataFrame, **metadata) -> None:
    """Write certified verdicts (parquet, atomic) with `metadata` (version added) under key
    ``cagepipe.certified``."""
    _FORMAT.write(path, pa.Table.from_pandas(certified, preserve_index=False), **metadata)


def read_certified(paths: list[str | Path]) -> pd.DataFrame:
    """Concatenate certified chunk files; a file that is not one of this version is an error."""
    return _FORMAT.read(paths)


def certify_file(
    shard_paths: list[str | Path],
    shape_paths: list[str | Path],
    formations_path: str | Path,
    out: str | Path,
    *,
    per_set: int,
    seed: int,
    chunk: int = 0,
    chunk_size: int | None = None,
    supersample: int = 3,
    refinement: Refinement = PROOF_ONLY,
    retry_rounds: int = 0,
) -> dict:
    """Chunk `chunk` (of `chunk_size` verdicts a set; None: the whole sample) of the seeded
    sample of the shards' caged verdicts, certified on the grid and n_b the shards carry, the
    undecided ones again with `retry_rounds` leak refinements when that exceeds the first
    pass's; written at `out` (parquet). Returns a JSON-ready summary: verdicts, proofs,
    seconds."""
    from cagepipe.shapes.io import read_shape_set
    from cagepipe.study.formations import read_formations
    from cagepipe.study.shards import read_results, read_shard_metadata

    grid, n_b = read_shard_metadata(shard_paths[0])
    _, finger_radius, _ = read_formations(formations_path)
    sample = sample_caged(read_results(shard_paths), per_set=per_set, seed=seed)
    size = chunk_size or max(len(sample), 1)
    part = sample_chunk(sample, chunk=chunk, chunk_size=size)
    start = time.perf_counter()
    certified = certify_sample(
        part,
        [read_shape_set(p) for p in shape_paths],
        finger_radius_mm=finger_radius,
        grid=grid,
        n_b=n_b,
        supersample=supersample,
        refinement=refinement,
        retry=retry_refinement(refinement, retry_rounds),
    )
    seconds = time.perf_counter() - start
    write_certified(
        out,
        certified,
        grid=grid.describe(),
        n_b=n_b,
        per_set=per_set,
        seed=seed,
        chunk=chunk,
        chunk_size=size,
        retry_rounds=retry_rounds,
    )
    return {
        "verdicts": len(certified),
        **{p: int((certified["proof"] == p).sum()) for p in PROOFS},
        "errors": int((certified["error"] != "").sum()),
        "retried": int((certified["passes"] == 2).sum()),
        "seconds": round(seconds, 3),
    }
