"""The paper's claims on the formation study, checked against the rate tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from cagepipe.files import atomic_path, write_text
from cagepipe.stats import wilson
from cagepipe.study.sizes import SMALL_QUANTILE
from cagepipe.study.tables import ALL_SETS, BAND_POINTS

DESIGN_BASIC = "basic"
"""The basic design's name in the design-level table (`cagepipe.study.certification.designs.BASIC`;
that module loads the certifier, so claims does not import it)."""

BAR_RATE = 0.90
"""The paper's bar for a design that does the job: above 90 % of the shapes caged."""


def _pct(rate: float) -> str:
    return f"{100 * rate:.1f} %"


def _ci(row: pd.Series) -> str:
    return f"{_pct(row['rate'])} [{100 * row['ci_low']:.1f}, {100 * row['ci_high']:.1f}]"


def _sample(design: str, n_shapes: pd.Series, unit: str = "shapes") -> str:
    """'sweep: 25 shapes per set (100)' or 'study: random_a 1000, ..., mpeg7 1100 (4100)'."""
    counts = n_shapes.astype(int)
    total = int(counts.sum())
    if counts.nunique() == 1:
        return f"{design}: {counts.iloc[0]} {unit} per set ({total})"
    return f"{design}: " + ", ".join(f"{s} {n}" for s, n in counts.items()) + f" ({total})"


def pooled_rate(basic_rate: pd.DataFrame, sets: list[str]) -> pd.Series:
    """n_shapes, n_caged, rate, ci_low, ci_high of the shapes of `sets` taken together
    (`basic_rate` indexed by set)."""
    n = int(basic_rate.loc[sets, "n_shapes"].sum())
    k = int(basic_rate.loc[sets, "n_caged"].sum())
    low, high = wilson(np.array([k]), np.array([n]))
    return pd.Series(
        {"n_shapes": n, "n_caged": k, "rate": k / n, "ci_low": low[0], "ci_high": high[0]}
    )


def claims(
    study: dict[str, pd.DataFrame],
    sweep: dict[str, pd.DataFrame],
    *,
    diameter_mm: float,
    sweep_design: str = "sweep",
) -> pd.DataFrame:
    """Each claim of the paper with the measured numbers, a verdict and the sample behind it.

    Verdict rules (point estimates; the intervals are quoted beside them):
    basic > 90 % in every set; MPEG-7 above the random shapes pooled (the paper: "objects from
    our random generator are harder to be caged comparing with MPEG-7 shapes"), with one detail
    row against each random group; (b) below (a) and (c); the shapes the basic design fails are
    tiny or thin: in every set with failures, most uncaged shapes are tiny or thin
    (`cagepipe.study.sizes`; needs the study's ``failure_sizes`` table); the third row
    (h = 3D/8) best, pooled; h/D = 3/8 inside the sweep's 2-point band of the pooled optimum;
    the best row above the squares in every set; every fixed h with h/D in [1/4, 1/2] above
    90 % in every set (footnote 5: "a value between 4:1 and 2:1 will always do"); "not tested"
    when the sweep has no h in that range. With the certified sample's tables in `study`
    (``certified_shares``, ``certified_basic_rate``): no sampled verdict a proven escape
    (`proven_cage_claim`), and the basic-design and 8:3 claims on certified rates
    (`certified_basic_claim`, `certified_ratio_claim`; needs ``sweep_fixed_h`` in `sweep`),
    "undetermined" when they hold with undecided verdicts as cages but not as escapes. With the
    design-level table (``certified_design_rate``, `cagepipe.study.certification.designs`) those two
    are judged on it (`design_basic_claim`, `design_ratio_claim`) and the product estimator's
    verdicts follow as detail rows (``…_product``).

    Column ``sample`` names the design whose tables a verdict rests on and its shapes per set
    (the study's tables for the study claims, `sweep_design`'s for the sweep claims).
    """
    basic = study["basic_rate"].set_index("set")
    rows = study["row_rate"]
    comp = study["comparison"]
    opt = sweep["sweep_optimum"].set_index("set")
    sets = [s for s in basic.index if s != ALL_SETS]
    randoms = [s for s in sets if s.startswith("random_")]
    study_sample = _sample("study", basic.loc[sets, "n_shapes"])
    sweep_sample = _sample(sweep_design, opt.drop(index=ALL_SETS)["n_shapes"])
    out = []

    def claim(
        key: str, text: str, ok: bool | str | None, measured: str, sample: str = study_sample
    ) -> None:
        if isinstance(ok, str):
            verdict = ok
        else:
            verdict = "not tested" if ok is None else "reproduced" if ok else "not reproduced"
        out.append(
            {
                "claim": key,
                "paper": text,
                "measured": measured,
                "verdict": verdict,
                "sample": sample,
            }
        )

    claim(
        "basic_design_above_90",
        "the basic design (20 formations) cages more than 90 % of the shapes of every set",
        bool((basic.loc[sets, "rate"] > BAR_RATE).all()),
        "; ".join(f"{s} {_ci(basic.loc[s])}" for s in sets),
    )
    if "mpeg7" in basic.index and randoms:
        mpeg7 = basic.loc["mpeg7"]
        pooled = pooled_rate(basic, randoms)
        claim(
            "mpeg7_easier_than_random",
            "random shapes are harder to cage than MPEG-7 shapes (random shapes pooled)",
            bool(mpeg7["rate"] > pooled["rate"]),
            f"mpeg7 {_ci(mpeg7)} vs random pooled ({int(pooled['n_shapes'])} shapes) {_ci(pooled)}",
        )
        for s in randoms:
            claim(
                f"mpeg7_easier_than_{s}",
                f"detail: MPEG-7 against {s} alone",
                bool(mpeg7["rate"] > basic.loc[s, "rate"]),
                f"mpeg7 {_ci(mpeg7)} vs {s} {_ci(basic.loc[s])}",
            )
    if {"random_a", "random_b", "random_c"} <= set(sets):
        r = basic["rate"]
        claim(
            "group_b_hardest",
            "random group (b) is harder than groups (a) and (c)",
            bool(r["random_b"] < r["random_a"] and r["random_b"] < r["random_c"]),
            "; ".join(f"{s} {_ci(basic.loc[s])}" for s in ("random_a", "random_b", "random_c")),
        )
    if "failure_sizes" in study:
        claim(*tiny_or_thin_claim(study["failure_sizes"]))
    if "certified_shares" in study:
        claim(*proven_cage_claim(study["certified_shares"]))
    design = study.get("certified_design_rate")
    if design is not None and (design["design"] == DESIGN_BASIC).any():
        claim(*design_basic_claim(design))
        if "certified_basic_rate" in study:
            claim(*_as_detail(certified_basic_claim(study["certified_basic_rate"])))
    elif "certified_basic_rate" in study:
        claim(*certified_basic_claim(study["certified_basic_rate"]))
    pooled_rows = rows[rows["set"] == ALL_SETS].sort_values("h_mm")
    heights = list(pooled_rows["h_mm"])
    best_h = float(pooled_rows.loc[pooled_rows["best"], "h_mm"].iloc[0])
    third = heights[2] if len(heights) >= 3 else None
    per_set_best = rows[rows["best"] & (rows["set"] != ALL_SETS)]
    claim(
        "third_row_best",
        "the third row (h = 3D/8) of the basic design cages the most shapes",
        third is not None and best_h == third,
        f"pooled best row h = {best_h:g} mm; "
        + "; ".join(f"{r.set} h = {r.h_mm:g} mm" for r in per_set_best.itertuples())
        + "; pooled rows "
        + ", ".join(f"h {r.h_mm:g}: {_pct(r.rate)}" for r in pooled_rows.itertuples()),
    )
    p = opt.loc[ALL_SETS]
    claim(
        "ratio_8_to_3",
        "the best fixed distance is h = 3D/8 (D : h = 8 : 3)",
        bool(p["band_h_over_D_low"] - 1e-9 <= 3 / 8 <= p["band_h_over_D_high"] + 1e-9),
        f"sweep pooled optimum h = {p['best_h_mm']:g} mm (h/D = {p['best_h_over_D']:.3f}, "
        f"D : h = {1 / p['best_h_over_D']:.2f} : 1) at {_pct(p['best_rate'])}; within "
        f"{100 * BAND_POINTS:g} points: h/D "
        f"{p['band_h_over_D_low']:.3f}..{p['band_h_over_D_high']:.3f}",
        sweep_sample,
    )
    ratio = None if design is None else design_ratio_claim(design, diameter_mm=diameter_mm)
    if ratio is not None and ratio[2] is not None:
        claim(*ratio)
    if "certified_shares" in study and "sweep_fixed_h" in sweep:
        product = (
            *certified_ratio_claim(sweep["sweep_fixed_h"], study["certified_shares"]),
            f"{sweep_sample}; {_certified_sample(study['certified_shares'])}",
        )
        claim(*(_as_detail(product) if ratio is not None and ratio[2] is not None else product))
    simplified = comp[comp["design"].str.startswith("simplified")].set_index("set")
    squares = comp[comp["design"].str.startswith("Fig. 1(d)")].set_index("set")
    if len(squares):
        claim(
            "simplified_beats_squares",
            "the simplified design (best row, w free) cages more than the Fig. 1(d) squares",
            bool((simplified.loc[sets, "rate"] > squares.loc[sets, "rate"]).all()),
            "; ".join(
                f"{s} {_ci(simplified.loc[s])} vs {_ci(squares.loc[s])}" for s in [*sets, ALL_SETS]
            ),
        )
    quarter = opt.drop(index=ALL_SETS)["min_rate_h_over_D_quarter_to_half"]
    claim(
        "ratio_2_to_4_always_does",
        "any D : h between 4 : 1 and 2 : 1 will do (above 90 % with w free, every set)",
        None if quarter.isna().any() else bool((quarter > BAR_RATE).all()),
        "lowest one-actuator rate over h/D in [1/4, 1/2]: "
        + "; ".join(f"{s} {_pct(v)}" for s, v in quarter.items()),
        sweep_sample,
    )
    return pd.DataFrame(out)


def proven_cage_claim(shares: pd.DataFrame) -> tuple[str, str, bool | None, str, str]:
    """(key, paper, verdict or None, measured, sample) of the claim that a caged verdict of
    the box-centre rule is a cage, from ``certified_shares``
    (`cagepipe.study.certification.shares`): reproduced when the certifier proves no sampled
    verdict an escape."""
    every_row = shares[shares["h_mm"].isna()].set_index("set")
    sets = [s for s in every_row.index if s != ALL_SETS]
    parts = [
        f"{s}: cage {_pct(r['share_cage'])} [{100 * r['cage_ci_low']:.1f}, "
        f"{100 * r['cage_ci_high']:.1f}], escape {_pct(r['share_escape'])}, undecided "
        f"{_pct(r['share_undecided'])}"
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
        _sample("certified", counts, unit="verdicts"),
    )


UNDETERMINED = "undetermined"
"""Verdict of a certified claim whose bounds disagree: it holds when the undecided verdicts are
cages and fails when they are escapes."""


def _bounded(holds_low: bool, holds_high: bool) -> str:
    """Verdict from the claim evaluated with undecided verdicts as escapes (low) and as cages
    (high)."""
    if holds_low and holds_high:
        return "reproduced"
    if not holds_low and not holds_high:
        return "not reproduced"
    return UNDETERMINED


def _certified_sample(shares: pd.DataFrame) -> str:
    """'certified: 500 verdicts per set (2000)' of a ``certified_shares`` table."""
    every_row = shares[shares["h_mm"].isna() & (shares["set"] != ALL_SETS)].set_index("set")
    return _sample("certified", every_row["n_certified"], unit="verdicts")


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
        else _bounded(bool((low > BAR_RATE).all()), bool((high > BAR_RATE).all()))
    )
    measured = "; ".join(
        f"{s} plain {_pct(r['rate'])}, certified {_pct(r['certified_rate'])} "
        f"[{100 * r['certified_ci_low']:.1f}, {100 * r['certified_ci_high']:.1f}] "
        f"(undecided as cages {_pct(r['certified_rate_upper'])})"
        for s, r in t.loc[[*sets, ALL_SETS]].iterrows()
    )
    sample = (
        f"{_sample('study', t.loc[sets, 'n_shapes'])}; "
        f"{_sample('certified', t.loc[sets, 'n_certified'], unit='verdicts')}"
    )
    return (
        "basic_design_above_90_certified",
        "the basic design cages more than 90 % of every set, with the certified rate (plain "
        "rate × the set's proven-cage share)",
        ok,
        measured,
        sample,
    )


def _as_detail(row: tuple) -> tuple:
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
        f"certified {_pct(r['certified_rate'])} [{100 * r['certified_ci_low']:.1f}, "
        f"{100 * r['certified_ci_high']:.1f}] (undecided as cages "
        f"{_pct(r['certified_rate_upper'])}; plain {_pct(r['plain_rate'])})"
    )


def _design_sample(t: pd.DataFrame) -> str:
    """'certified_design: 100 shapes per set (400)' of one design's rows (indexed by set)."""
    return _sample("certified_design", t.drop(index=ALL_SETS, errors="ignore")["n_shapes"])


def design_basic_claim(rates: pd.DataFrame) -> tuple[str, str, bool | str | None, str, str]:
    """(key, paper, verdict, measured, sample) of the basic design's 90 % claim on the
    design-level certified rate (``certified_design_rate``): a shape counts when one of its
    plain-caged formations is a proven cage; checked with undecided shapes as not caged
    (certified_rate) and as caged (certified_rate_upper), "undetermined" when the two disagree.
    The plain rate beside it is on the same sampled shapes."""
    t = rates[rates["design"] == DESIGN_BASIC].set_index("set")
    sets = [s for s in t.index if s != ALL_SETS]
    low, high = t.loc[sets, "certified_rate"], t.loc[sets, "certified_rate_upper"]
    ok = _bounded(bool((low > BAR_RATE).all()), bool((high > BAR_RATE).all()))
    measured = "; ".join(
        f"{s} {_design_cell(t.loc[s])}, undecided {_pct(t.loc[s, 'share_undecided'])}"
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
    ok = _bounded(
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
    high = rate * (rows.loc[heights, "share_cage"] + rows.loc[heights, "share_undecided"])
    h38 = third[0]
    measured = "; ".join(
        f"h {h:g}: plain {_pct(rate[h])}, certified {_pct(low[h])}..{_pct(high[h])}"
        for h in heights
    )
    measured += (
        f"; best certified h = {low.idxmax():g} mm (undecided as escapes), "
        f"{high.idxmax():g} mm (as cages)"
    )
    ok = _bounded(
        bool(low[h38] >= low.max() - BAND_POINTS - 1e-12),
        bool(high[h38] >= high.max() - BAND_POINTS - 1e-12),
    )
    return "ratio_8_to_3_certified", text, ok, measured


def tiny_or_thin_claim(sizes: pd.DataFrame) -> tuple[str, str, bool | None, str]:
    """(key, paper, verdict or None, measured) of the claim that the failures are tiny or thin,
    from the study's ``failure_sizes`` table (`cagepipe.study.sizes.size_tables`)."""
    by = sizes.set_index(["set", "outcome"])
    failing = [s for s in dict.fromkeys(sizes["set"]) if (s, "uncaged") in by.index]
    parts = []
    for s in failing:
        u = by.loc[(s, "uncaged")]
        c = by.loc[(s, "caged")] if (s, "caged") in by.index else None
        text = f"{s}: {int(u['n_shapes'])} uncaged, {_pct(u['share_tiny_or_thin'])} tiny or thin"
        if c is not None:
            text += (
                f" (caged {_pct(c['share_tiny_or_thin'])}); median min width "
                f"{u['minimum_width_mm_median']:.1f} vs {c['minimum_width_mm_median']:.1f} mm, "
                f"enclosing diameter {u['enclosing_diameter_mm_median']:.1f} vs "
                f"{c['enclosing_diameter_mm_median']:.1f} mm, area "
                f"{u['area_mm2_median']:.0f} vs {c['area_mm2_median']:.0f} mm²"
            )
        parts.append(text)
    ok = (
        None
        if not failing
        else all(by.loc[(s, "uncaged"), "share_tiny_or_thin"] > 0.5 for s in failing)
    )
    return (
        "failures_tiny_or_thin",
        "the shapes the basic design fails to cage are tiny or thin (most uncaged shapes below "
        f"the caged shapes' {100 * SMALL_QUANTILE:g} % quantile of enclosing diameter or of "
        "minimum width)",
        ok,
        "; ".join(parts) if parts else "no uncaged shape",
    )


def write_claims(table: pd.DataFrame, path: str | Path, *, note: str) -> None:
    """Write the claims table as Markdown at `path` and as CSV beside it (atomic)."""
    lines = [
        "# Claims of the paper, checked against this run",
        "",
        note,
        "",
        "| claim | paper | measured | verdict | sample |",
        "| --- | --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r.claim} | {r.paper} | {r.measured} | **{r.verdict}** | {r.sample} |"
        for r in table.itertuples()
    ]
    write_text(path, "\n".join(lines) + "\n")
    with atomic_path(Path(path).with_suffix(".csv")) as tmp:
        table.to_csv(tmp, index=False)


def claims_file(
    study_tables: str | Path,
    sweep_tables: str | Path,
    formations_path: str | Path,
    out: str | Path,
    *,
    certified_tables: str | Path | None = None,
    certified_design_tables: str | Path | None = None,
) -> pd.DataFrame:
    """`claims` of the study's and the sweep's table folders (and, when given, the certified
    sample's ``certified_shares`` and ``certified_basic_rate`` with the sweep's
    ``sweep_fixed_h``, and the design-level ``certified_design_rate``), written by
    `write_claims` at `out`."""
    from cagepipe.study.formations import read_formations
    from cagepipe.study.tables import read_table

    names = ("basic_rate", "row_rate", "comparison")
    tables = {n: read_table(study_tables, n) for n in names}
    if (Path(study_tables) / "failure_sizes.parquet").exists():
        tables["failure_sizes"] = read_table(study_tables, "failure_sizes")
    sweep = {"sweep_optimum": read_table(sweep_tables, "sweep_optimum")}
    if certified_tables is not None:
        for name in ("certified_shares", "certified_basic_rate"):
            tables[name] = read_table(certified_tables, name)
        sweep["sweep_fixed_h"] = read_table(sweep_tables, "sweep_fixed_h")
    if certified_design_tables is not None:
        tables["certified_design_rate"] = read_table(
            certified_design_tables, "certified_design_rate"
        )
    _, _, diameter = read_formations(formations_path)
    # the sweep's design is the name of its result folder (results/study/{design}/tables)
    design = Path(sweep_tables).resolve().parent.name
    table = claims(tables, sweep, diameter_mm=diameter, sweep_design=design)
    note = (
        f"Computed by `cagepipe study claims` from {study_tables} and {sweep_tables}; "
        f"background circle D = {diameter:g} mm. Verdicts compare point estimates; the brackets "
        f"are Wilson 95 % intervals. Column *sample* names the tables (design and shapes per "
        f"set) each verdict rests on."
    )
    write_claims(table, out, note=note)
    return table
