"""The paper's claims checked with proven cages: the certified sample's shares, the certified
rates (plain rate × proven-cage share) and the design-level rates of the design proofs."""

from __future__ import annotations

import pandas as pd

from cagepipe.study.claim_rows import (
    BAR_RATE,
    DESIGN_BASIC,
    bounded_verdict,
    pct,
    sample_text,
)
from cagepipe.study.tables import ALL_SETS, BAND_POINTS


def proven_cage_claim(shares: pd.DataFrame) -> tuple[str, str, bool | None, str, str]:
    """(key, paper, verdict or None, measured, sample) of the claim that a caged verdict of
    the box-centre rule is a cage, from ``certified_shares``
    (`cagepipe.study.certification.shares`): reproduced when the certifier proves no sampled
    verdict an escape."""
    every_row = shares[shares["h_mm"].isna()].set_index("set")
    sets = [s for s in every_row.index if s != ALL_SETS]
    parts = [
        f"{s}: cage {pct(r['share_cage'])} [{100 * r['cage_ci_low']:.1f}, "
        f"{100 * r['cage_ci_high']:.1f}], escape {pct(r['share_escape'])}, undecided "
        f"{pct(r['share_undecided'])}"
        for s, r in every_row.loc[[*sets, ALL_SETS]].iterrows()
    ]
    pooled = every_row.loc[ALL_SETS]
    counts = every_row.loc[sets, "n_certified"].astype(int)
    return (
        "plain_rule_cages_are_cages",
        "a caged verdict of the box-centre rule is a cage (certified sample of the basic "
        "design's caged verdicts, stratified by set and row)",
        None if pooled["n_certified"] == 0 else bool(pooled["n_escape"] == 0),
        "; ".join(parts),
        sample_text("certified", counts, unit="verdicts"),
    )


def certified_sample_text(shares: pd.DataFrame) -> str:
    """'certified: 500 verdicts per set (2000)' of a ``certified_shares`` table."""
    every_row = shares[shares["h_mm"].isna() & (shares["set"] != ALL_SETS)].set_index("set")
    return sample_text("certified", every_row["n_certified"], unit="verdicts")


def certified_basic_claim(rates: pd.DataFrame) -> tuple[str, str, bool | str | None, str, str]:
    """(key, paper, verdict, measured, sample) of the basic design's 90 % claim on the certified
    rate (``certified_basic_rate``, `cagepipe.study.certification.rates`): checked with undecided
    verdicts as escapes (certified_rate) and as cages (certified_rate_upper); "undetermined"
    when the two disagree, None when a set has no certified verdict."""
    t = rates.set_index("set")
    sets = [s for s in t.index if s != ALL_SETS]
    low, high = t.loc[sets, "certified_rate"], t.loc[sets, "certified_rate_upper"]
    ok = (
        None
        if low.isna().any()
        else bounded_verdict(bool((low > BAR_RATE).all()), bool((high > BAR_RATE).all()))
    )
    measured = "; ".join(
        f"{s} plain {pct(r['rate'])}, certified {pct(r['certified_rate'])} "
        f"[{100 * r['certified_ci_low']:.1f}, {100 * r['certified_ci_high']:.1f}] "
        f"(undecided as cages {pct(r['certified_rate_upper'])})"
        for s, r in t.loc[[*sets, ALL_SETS]].iterrows()
    )
    sample = (
        f"{sample_text('study', t.loc[sets, 'n_shapes'])}; "
        f"{sample_text('certified', t.loc[sets, 'n_certified'], unit='verdicts')}"
    )
    return (
        "basic_design_above_90_certified",
        "the basic design cages more than 90 % of every set, with the certified rate (plain "
        "rate × the set's proven-cage share)",
        ok,
        measured,
        sample,
    )


def as_detail(row: tuple) -> tuple:
    """A certified claim on the product estimator as a detail row beside the design-level one."""
    key, text, *rest = row
    return (
        f"{key}_product",
        f"detail: the same on the product estimator, which leans low ({text})",
        *rest,
    )


def _design_cell(r: pd.Series) -> str:
    """'certified 91.0 % [84.0, 95.2] (undecided as cages 97.0 %; plain 99.0 %)'."""
    return (
        f"certified {pct(r['certified_rate'])} [{100 * r['certified_ci_low']:.1f}, "
        f"{100 * r['certified_ci_high']:.1f}] (undecided as cages "
        f"{pct(r['certified_rate_upper'])}; plain {pct(r['plain_rate'])})"
    )


def _design_sample(t: pd.DataFrame) -> str:
    """'certified_design: 100 shapes per set (400)' of one design's rows (indexed by set)."""
    return sample_text("certified_design", t.drop(index=ALL_SETS, errors="ignore")["n_shapes"])


def design_basic_claim(rates: pd.DataFrame) -> tuple[str, str, bool | str | None, str, str]:
    """(key, paper, verdict, measured, sample) of the basic design's 90 % claim on the
    design-level certified rate (``certified_design_rate``): a shape counts when one of its
    plain-caged formations is a proven cage; checked with undecided shapes as not caged
    (certified_rate) and as caged (certified_rate_upper), "undetermined" when the two disagree.
    The plain rate beside it is on the same sampled shapes."""
    t = rates[rates["design"] == DESIGN_BASIC].set_index("set")
    sets = [s for s in t.index if s != ALL_SETS]
    low, high = t.loc[sets, "certified_rate"], t.loc[sets, "certified_rate_upper"]
    ok = bounded_verdict(bool((low > BAR_RATE).all()), bool((high > BAR_RATE).all()))
    measured = "; ".join(
        f"{s} {_design_cell(t.loc[s])}, undecided {pct(t.loc[s, 'share_undecided'])}"
        for s in [*sets, ALL_SETS]
        if s in t.index
    )
    return (
        "basic_design_above_90_certified",
        "the basic design cages more than 90 % of every set, with proven cages (a sampled shape "
        "counts when one of its plain-caged formations is certified a cage)",
        ok,
        measured,
        _design_sample(t),
    )


def design_ratio_claim(
    rates: pd.DataFrame, *, diameter_mm: float
) -> tuple[str, str, bool | str | None, str, str] | None:
    """(key, paper, verdict, measured, sample) of the 8:3 claim on the design-level certified
    rates of the one-actuator rows (``certified_design_rate``, pooled set): h = 3D/8 holds
    when its rate lies within `BAND_POINTS` of the best certified row's, checked with undecided
    shapes as not caged and as caged; verdict None when h = 3D/8 is not a certified row, and
    None (no claim) when the table has no rows."""
    t = rates[(rates["design"] != DESIGN_BASIC) & (rates["set"] == ALL_SETS)]
    if t.empty:
        return None
    t = t.set_index("h_mm").sort_index()
    text = (
        "the best fixed distance is h = 3D/8, with proven cages (a sampled shape counts for a "
        "row when one of its plain-caged widths at that h is certified a cage)"
    )
    own = rates[rates["design"] == t["design"].iloc[0]].set_index("set")
    sample = _design_sample(own) + ", rows h = " + "/".join(f"{h:g}" for h in t.index) + " mm"
    third = [h for h in t.index if abs(h / diameter_mm - 3 / 8) < 1e-9]
    if not third:
        return "ratio_8_to_3_certified", text, None, "h = 3D/8 is not a certified row", sample
    low, high = t["certified_rate"], t["certified_rate_upper"]
    h38 = third[0]
    measured = "; ".join(f"h {h:g}: {_design_cell(t.loc[h])}" for h in t.index)
    measured += (
        f"; best certified h = {low.idxmax():g} mm (undecided as not caged), "
        f"{high.idxmax():g} mm (as caged)"
    )
    ok = bounded_verdict(
        bool(low[h38] >= low.max() - BAND_POINTS - 1e-12),
        bool(high[h38] >= high.max() - BAND_POINTS - 1e-12),
    )
    return "ratio_8_to_3_certified", text, ok, measured, sample


def certified_ratio_claim(
    fixed_h: pd.DataFrame, shares: pd.DataFrame
) -> tuple[str, str, bool | str | None, str]:
    """(key, paper, verdict, measured) of the 8:3 claim on certified rates: the sweep's pooled
    one-actuator rate (``sweep_fixed_h``) at each h the certified sample has a row for, times
    that row's pooled proven-cage share (``certified_shares``). h = 3D/8 holds when it lies
    within `BAND_POINTS` of the best such h, checked with undecided verdicts as escapes (every
    h at its low bound) and as cages (every h at its high bound); None when h = 3D/8 is not
    among the certified rows."""
    pooled = fixed_h[fixed_h["set"] == ALL_SETS].set_index("h_mm")
    rows = shares[(shares["set"] == ALL_SETS) & shares["h_mm"].notna()].set_index("h_mm")
    heights = [h for h in rows.index if h in pooled.index]
    text = (
        "the best fixed distance is h = 3D/8, with certified rates (the sweep's one-actuator "
        "rate at each h of the basic rows, times that row's proven-cage share)"
    )
    third = [h for h in heights if abs(pooled.loc[h, "h_over_D"] - 3 / 8) < 1e-9]
    if not third:
        return "ratio_8_to_3_certified", text, None, "h = 3D/8 is not a row of the certified sample"
    rate = pooled.loc[heights, "rate"]
    low = rate * rows.loc[heights, "share_cage"]
    high = rate * (
        rows.loc[heights, "share_cage"]
        + rows.loc[heights, "share_undecided"]
        + rows.loc[heights].get("share_marginal", 0.0)
    )
    h38 = third[0]
    measured = "; ".join(
        f"h {h:g}: plain {pct(rate[h])}, certified {pct(low[h])}..{pct(high[h])}" for h in heights
    )
    measured += (
        f"; best certified h = {low.idxmax():g} mm (undecided as escapes), "
        f"{high.idxmax():g} mm (as cages)"
    )
    ok = bounded_verdict(
        bool(low[h38] >= low.max() - BAND_POINTS - 1e-12),
        bool(high[h38] >= high.max() - BAND_POINTS - 1e-12),
    )
    return "ratio_8_to_3_certified", text, ok, measured
