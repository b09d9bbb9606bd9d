"""Share of each proof in a certified sample, with its 95 % interval, weighted by strata.

Rows pooled over strata are weighted by the strata's sizes (the caged verdicts of each set and
row, or a set's shapes), because every stratum gets the same quota.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from cagepipe.stats import Z_95, wilson
from cagepipe.study.certification.verdict import PROOFS
from cagepipe.study.tables import ALL_SETS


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
