"""The seeded samples the certification runs on, and their chunks.

Two samples: of the basic design's caged verdicts, stratified by set and row h
(`sample_caged`), and of each set's shapes, caged or not (`sample_shapes`). Either is cut
into chunks per set (`sample_chunk`) that run as separate jobs; a set's sample depends only on
the seed and the set, so the chunks of every set concatenated are the unsharded sample.
"""

from __future__ import annotations

import zlib

import numpy as np
import pandas as pd

from cagepipe.errors import InputFileError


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


def sample_chunk(sample: pd.DataFrame, *, chunk: int, chunk_size: int) -> pd.DataFrame:
    """Chunk `chunk` of each set's sample (verdicts or shapes): its rows chunk·size …
    (chunk + 1)·size − 1 in the sample's order (empty past the end). Column chunk records it."""
    if chunk < 0 or chunk_size < 1:
        raise InputFileError(
            f"certification sample: chunk {chunk}, chunk size {chunk_size} out of range; "
            "valid: chunk >= 0, chunk size >= 1"
        )
    position = sample.groupby("set", sort=False).cumcount()
    keep = (position >= chunk * chunk_size) & (position < (chunk + 1) * chunk_size)
    return sample[keep].assign(chunk=chunk).reset_index(drop=True)
