"""Certified caging rates: the study's plain rates scaled by the certified sample's shares.

For a design level (the basic design, a row h, a formation) of a set, the certified rate is

    certified_rate = rate × share_cage,

the plain rate (`cagepipe.study.tables`) times the share of that level's sampled caged
verdicts the certifier proves cages (`cagepipe.study.certified`); undecided verdicts count as
escapes, and ``certified_rate_upper = rate × (share_cage + share_undecided)`` counts them as
cages, so the two bracket the rate the certifier could reach. For a formation the product
estimates the rate of proven cages (each caged shape has one verdict). For a row or the basic
design it is an approximation: a shape is caged when any of its formations is, and one real
cage among them suffices (the product, counting each caged shape real with the share of a
random caged verdict, leans low), while shapes caged by many formations weigh more in a sample
of verdicts (which leans either way).

Interval: the product of the bounds of the rate's Wilson interval and the share's interval
(Wilson; stratified shares at their effective sample size), wider than either alone.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from cagepipe.study.certified import PROOFS, stratified_shares
from cagepipe.study.tables import ALL_SETS

MIN_FORMATION_VERDICTS = 10
"""Fewest sampled verdicts of a formation for its own certified rate (else NaN: the sample
is stratified by row, about a fifth of a row's quota falls on each formation)."""

RATE_COLUMNS = (
    "n_certified",
    "share_cage",
    "share_escape",
    "share_undecided",
    "cage_ci_low",
    "cage_ci_high",
    "certified_rate",
    "certified_ci_low",
    "certified_ci_high",
    "certified_rate_upper",
)
"""Columns the certified tables add to a study rate table (shares and rates are fractions)."""


def _shares(domain: pd.DataFrame, sizes: pd.Series | None = None) -> dict:
    """n_certified and the shares with the cage share's interval of one domain's verdicts;
    `sizes` (indexed by set) replaces the strata sizes when the domain's strata are sets."""
    if domain.empty:
        return {"n_certified": 0}
    if sizes is not None:
        domain = domain.assign(stratum_caged=domain["set"].map(sizes).to_numpy())
    shares = stratified_shares(domain)
    out = {"n_certified": len(domain)}
    for p in PROOFS:
        out[f"share_{p}"] = shares[p][0]
    out["cage_ci_low"], out["cage_ci_high"] = shares["cage"][1:]
    return out


def _with_rates(table: pd.DataFrame, shares: list[dict]) -> pd.DataFrame:
    s = pd.DataFrame(shares, index=table.index).reindex(columns=RATE_COLUMNS[:6])
    s["n_certified"] = s["n_certified"].fillna(0).astype(int)
    out = pd.concat([table, s], axis=1)
    out["certified_rate"] = out["rate"] * out["share_cage"]
    out["certified_ci_low"] = out["ci_low"] * out["cage_ci_low"]
    out["certified_ci_high"] = out["ci_high"] * out["cage_ci_high"]
    out["certified_rate_upper"] = out["rate"] * (out["share_cage"] + out["share_undecided"])
    return out


def certified_rate_tables(
    study: dict[str, pd.DataFrame], certified: pd.DataFrame
) -> dict[str, pd.DataFrame]:
    """The study's rate tables with the certified rate next to the plain one.

    Parameters
    ----------
    study : dict of DataFrame
        The study's ``basic_rate``, ``row_rate`` and ``formation_rate``
        (`cagepipe.study.tables.study_tables`).
    certified : DataFrame
        Certified verdicts (`cagepipe.study.certified.certify_sample`, with stratum_caged).

    Returns
    -------
    dict with ``certified_basic_rate``, ``certified_row_rate`` and ``certified_formation_rate``
    (basic formations only): the study table's rows and columns plus `RATE_COLUMNS`. A set's
    row h is one stratum; the basic design and the pooled set weight the strata by size; a
    formation with fewer than `MIN_FORMATION_VERDICTS` sampled verdicts has NaN shares.
    """

    def in_set(name: str) -> pd.DataFrame:
        return certified if name == ALL_SETS else certified[certified["set"] == name]

    basic = study["basic_rate"].reset_index(drop=True)
    rows = study["row_rate"].reset_index(drop=True)
    forms = study["formation_rate"]
    forms = forms[forms["kind"] == "basic"].reset_index(drop=True)
    basic_shares = [_shares(in_set(r.set)) for r in basic.itertuples()]
    row_shares = [
        _shares(in_set(r.set)[in_set(r.set)["h_mm"] == r.h_mm]) for r in rows.itertuples()
    ]
    # a formation's verdicts across sets: weighted by the formation's caged verdicts per set
    caged_per_set = forms[forms["set"] != ALL_SETS].set_index(["formation_id", "set"])["n_caged"]
    form_shares = []
    for r in forms.itertuples():
        d = in_set(r.set)
        d = d[d["formation_id"] == r.formation_id]
        if len(d) < MIN_FORMATION_VERDICTS:
            form_shares.append({"n_certified": len(d)})
            continue
        sizes = caged_per_set.loc[r.formation_id] if r.set == ALL_SETS else None
        form_shares.append(_shares(d, sizes))
    return {
        "certified_basic_rate": _with_rates(basic, basic_shares),
        "certified_row_rate": _with_rates(rows, row_shares),
        "certified_formation_rate": _with_rates(forms, form_shares),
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
    from cagepipe.study.certified import certified_shares, read_certified, write_certified
    from cagepipe.study.tables import read_table, write_tables

    certified = read_certified(certified_paths)
    write_certified(out, certified, chunks=len(certified_paths))
    study = {n: read_table(study_tables, n) for n in ("basic_rate", "row_rate", "formation_rate")}
    shares = certified_shares(certified)
    write_tables(
        {"certified_shares": shares, **certified_rate_tables(study, certified)}, tables_dir
    )
    return shares
