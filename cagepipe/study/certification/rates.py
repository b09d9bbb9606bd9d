"""Certified caging rates: the study's plain rates scaled by the certified sample's shares,
and the design-level rates of the design proofs.

For a design level (the basic design, a row h, a formation) of a set, the certified rate is

    certified_rate = rate × share_cage,

the plain rate (`cagepipe.study.tables`) times the share of that level's sampled caged
verdicts the certifier proves cages (`cagepipe.study.certification.verdicts`); undecided
(and marginal) verdicts count as escapes, and ``certified_rate_upper = rate × (share_cage +
share_undecided + share_marginal)`` counts them as cages, so the two bracket the rate the
certifier could reach. For a formation the product
estimates the rate of proven cages (each caged shape has one verdict). For a row or the basic
design it is an approximation: a shape is caged when any of its formations is, and one real
cage among them suffices (the product, counting each caged shape real with the share of a
random caged verdict, leans low), while shapes caged by many formations weigh more in a sample
of verdicts (which leans either way).

Interval: the product of the bounds of the rate's Wilson interval and the share's interval
(Wilson; stratified shares at their effective sample size), wider than either alone.

Design-level rates (`design_rate_table`) are shares of sampled shapes with each design proof
(`cagepipe.study.certification.designs`), sets as strata weighted by their shapes.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from cagepipe.study.certification.designs import BASIC, design_row
from cagepipe.study.certification.shares import stratified_share, stratified_shares
from cagepipe.study.certification.verdict import PROOFS
from cagepipe.study.tables import ALL_SETS

MIN_FORMATION_VERDICTS = 10
"""Fewest sampled verdicts of a formation for its own certified rate (else NaN: the sample
is stratified by row, about a fifth of a row's quota falls on each formation)."""

RATE_COLUMNS = (
    "n_certified",
    "share_cage",
    "share_escape",
    "share_undecided",
    "share_marginal",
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
    s = pd.DataFrame(shares, index=table.index).reindex(columns=RATE_COLUMNS[:7])
    s["n_certified"] = s["n_certified"].fillna(0).astype(int)
    out = pd.concat([table, s], axis=1)
    out["certified_rate"] = out["rate"] * out["share_cage"]
    out["certified_ci_low"] = out["ci_low"] * out["cage_ci_low"]
    out["certified_ci_high"] = out["ci_high"] * out["cage_ci_high"]
    out["certified_rate_upper"] = out["rate"] * (
        out["share_cage"] + out["share_undecided"] + out["share_marginal"]
    )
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
        Certified verdicts (`cagepipe.study.certification.verdicts.certify_sample`, with
        stratum_caged).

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


DESIGN_RATE_COLUMNS = (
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
    "n_marginal",
    "n_undecided",
    "n_error",
    "certified_rate",
    "certified_ci_low",
    "certified_ci_high",
    "certified_rate_upper",
    "upper_ci_low",
    "upper_ci_high",
    "share_undecided",
    "share_marginal",
    "mean_tried",
    "max_tried",
    "median_cpu_ms",
    "p90_cpu_ms",
    "total_cpu_s",
)
"""Columns of ``certified_design_rate``: per design and set (and pooled, set 'all'), the
sampled shapes, the plain rate on them, the counts of each design proof, the design-level
certified rate (proven cages; undecided and marginal as escapes) and its upper value (as
cages), each with its Wilson 95 % interval, the undecided and marginal shares, formations
certified per shape (mean, max) and CPU time per shape (median, p90, total in s). Rates are
fractions."""


def _share(d: pd.DataFrame, mask: pd.Series) -> tuple[float, float, float]:
    """Share of `mask` among the shapes `d` with its 95 % interval, sets as strata weighted by
    their shapes (one set: the plain Wilson interval)."""
    strata = mask.astype(int).groupby(d["set"])
    size = d.groupby("set")["set_shapes"].first()
    return stratified_share(strata.sum(), strata.size(), size.loc[strata.size().index])


def design_rate_table(proofs: pd.DataFrame) -> pd.DataFrame:
    """Design-level rates of design proofs (`DESIGN_RATE_COLUMNS`), one row a design and set.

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
            marginal = _share(d, d["proof"] == "marginal")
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
                    "share_marginal": marginal[0],
                    "mean_tried": float(d["tried"].mean()),
                    "max_tried": int(d["tried"].max()),
                    "median_cpu_ms": float(d["cpu_ms"].median()),
                    "p90_cpu_ms": float(d["cpu_ms"].quantile(0.9)),
                    "total_cpu_s": float(d["cpu_ms"].sum() / 1000),
                }
            )
    return pd.DataFrame(rows, columns=list(DESIGN_RATE_COLUMNS))
