"""The paper's claims on the formation study, checked against the rate tables: one function
per claim, in the list `CLAIMS`."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from cagepipe.files import atomic_path, write_text
from cagepipe.study.certified_claims import (
    as_detail,
    certified_basic_claim,
    certified_ratio_claim,
    certified_sample_text,
    design_basic_claim,
    design_ratio_claim,
    proven_cage_claim,
)
from cagepipe.study.claim_rows import (
    BAR_RATE,
    DESIGN_BASIC,
    Claim,
    ci_text,
    pct,
    pooled_rate,
    sample_text,
)
from cagepipe.study.sizes import SMALL_QUANTILE
from cagepipe.study.tables import ALL_SETS, BAND_POINTS


def tiny_or_thin_claim(sizes: pd.DataFrame) -> tuple[str, str, bool | None, str]:
    """(key, paper, verdict or None, measured) of the claim that the failures are tiny or thin,
    from the study's ``failure_sizes`` table (`cagepipe.study.sizes.size_tables`)."""
    by = sizes.set_index(["set", "outcome"])
    failing = [s for s in dict.fromkeys(sizes["set"]) if (s, "uncaged") in by.index]
    parts = []
    for s in failing:
        u = by.loc[(s, "uncaged")]
        c = by.loc[(s, "caged")] if (s, "caged") in by.index else None
        text = f"{s}: {int(u['n_shapes'])} uncaged, {pct(u['share_tiny_or_thin'])} tiny or thin"
        if c is not None:
            text += (
                f" (caged {pct(c['share_tiny_or_thin'])}); median min width "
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


class ClaimTables:
    """The tables the claims are checked on, and what several claims read from them.

    study: the study's tables (``basic_rate``, ``row_rate``, ``comparison``; optional
    ``failure_sizes``, ``certified_shares``, ``certified_basic_rate``,
    ``certified_design_rate``); sweep: the sweep's (``sweep_optimum``; optional
    ``sweep_fixed_h``); diameter_mm: the background circle D; sweep_design: the sweep's design
    name, quoted in the sweep claims' sample.
    """

    def __init__(self, study, sweep, *, diameter_mm: float, sweep_design: str = "sweep"):
        self.study, self.sweep, self.diameter_mm = study, sweep, diameter_mm
        self.basic = study["basic_rate"].set_index("set")
        self.optimum = sweep["sweep_optimum"].set_index("set")
        self.sets = [s for s in self.basic.index if s != ALL_SETS]
        self.randoms = [s for s in self.sets if s.startswith("random_")]
        self.study_sample = sample_text("study", self.basic.loc[self.sets, "n_shapes"])
        self.sweep_sample = sample_text(sweep_design, self.optimum.drop(index=ALL_SETS)["n_shapes"])
        self.design = study.get("certified_design_rate")


def basic_design_claim(t: ClaimTables) -> list[Claim]:
    """The basic design cages more than `BAR_RATE` of every set."""
    return [
        (
            "basic_design_above_90",
            "the basic design (20 formations) cages more than 90 % of the shapes of every set",
            bool((t.basic.loc[t.sets, "rate"] > BAR_RATE).all()),
            "; ".join(f"{s} {ci_text(t.basic.loc[s])}" for s in t.sets),
            t.study_sample,
        )
    ]


def mpeg7_claims(t: ClaimTables) -> list[Claim]:
    """MPEG-7 above the random shapes pooled (the paper: "objects from our random generator are
    harder to be caged comparing with MPEG-7 shapes"), with one detail row against each random
    group; none without MPEG-7 or random sets."""
    if "mpeg7" not in t.basic.index or not t.randoms:
        return []
    mpeg7 = t.basic.loc["mpeg7"]
    pooled = pooled_rate(t.basic, t.randoms)
    out = [
        (
            "mpeg7_easier_than_random",
            "random shapes are harder to cage than MPEG-7 shapes (random shapes pooled)",
            bool(mpeg7["rate"] > pooled["rate"]),
            f"mpeg7 {ci_text(mpeg7)} vs random pooled ({int(pooled['n_shapes'])} shapes) "
            f"{ci_text(pooled)}",
            t.study_sample,
        )
    ]
    for s in t.randoms:
        out.append(
            (
                f"mpeg7_easier_than_{s}",
                f"detail: MPEG-7 against {s} alone",
                bool(mpeg7["rate"] > t.basic.loc[s, "rate"]),
                f"mpeg7 {ci_text(mpeg7)} vs {s} {ci_text(t.basic.loc[s])}",
                t.study_sample,
            )
        )
    return out


def group_b_claim(t: ClaimTables) -> list[Claim]:
    """Random group (b) below (a) and (c); none unless the three are studied."""
    groups = ("random_a", "random_b", "random_c")
    if not set(groups) <= set(t.sets):
        return []
    r = t.basic["rate"]
    return [
        (
            "group_b_hardest",
            "random group (b) is harder than groups (a) and (c)",
            bool(r["random_b"] < r["random_a"] and r["random_b"] < r["random_c"]),
            "; ".join(f"{s} {ci_text(t.basic.loc[s])}" for s in groups),
            t.study_sample,
        )
    ]


def failure_size_claim(t: ClaimTables) -> list[Claim]:
    """`tiny_or_thin_claim`, when the study has its ``failure_sizes`` table."""
    if "failure_sizes" not in t.study:
        return []
    return [(*tiny_or_thin_claim(t.study["failure_sizes"]), t.study_sample)]


def proven_cage_claims(t: ClaimTables) -> list[Claim]:
    """`proven_cage_claim`, when the study has the certified sample's ``certified_shares``."""
    if "certified_shares" not in t.study:
        return []
    return [proven_cage_claim(t.study["certified_shares"])]


def certified_basic_claims(t: ClaimTables) -> list[Claim]:
    """The basic design's 90 % claim with proven cages: judged on the design-level table
    (`design_basic_claim`) when it has the basic design, with the product estimator's verdict
    (`certified_basic_claim`) as a detail row (``…_product``); else on the product estimator."""
    has_product = "certified_basic_rate" in t.study
    if t.design is not None and (t.design["design"] == DESIGN_BASIC).any():
        out = [design_basic_claim(t.design)]
        if has_product:
            out.append(as_detail(certified_basic_claim(t.study["certified_basic_rate"])))
        return out
    return [certified_basic_claim(t.study["certified_basic_rate"])] if has_product else []


def third_row_claim(t: ClaimTables) -> list[Claim]:
    """The third row (h = 3D/8) of the basic design is the best row, pooled."""
    rows = t.study["row_rate"]
    pooled_rows = rows[rows["set"] == ALL_SETS].sort_values("h_mm")
    heights = list(pooled_rows["h_mm"])
    best_h = float(pooled_rows.loc[pooled_rows["best"], "h_mm"].iloc[0])
    third = heights[2] if len(heights) >= 3 else None
    per_set_best = rows[rows["best"] & (rows["set"] != ALL_SETS)]
    return [
        (
            "third_row_best",
            "the third row (h = 3D/8) of the basic design cages the most shapes",
            third is not None and best_h == third,
            f"pooled best row h = {best_h:g} mm; "
            + "; ".join(f"{r.set} h = {r.h_mm:g} mm" for r in per_set_best.itertuples())
            + "; pooled rows "
            + ", ".join(f"h {r.h_mm:g}: {pct(r.rate)}" for r in pooled_rows.itertuples()),
            t.study_sample,
        )
    ]


def ratio_claim(t: ClaimTables) -> list[Claim]:
    """h/D = 3/8 inside the sweep's `BAND_POINTS` band of the pooled optimum."""
    p = t.optimum.loc[ALL_SETS]
    return [
        (
            "ratio_8_to_3",
            "the best fixed distance is h = 3D/8 (D : h = 8 : 3)",
            bool(p["band_h_over_D_low"] - 1e-9 <= 3 / 8 <= p["band_h_over_D_high"] + 1e-9),
            f"sweep pooled optimum h = {p['best_h_mm']:g} mm (h/D = {p['best_h_over_D']:.3f}, "
            f"D : h = {1 / p['best_h_over_D']:.2f} : 1) at {pct(p['best_rate'])}; within "
            f"{100 * BAND_POINTS:g} points: h/D "
            f"{p['band_h_over_D_low']:.3f}..{p['band_h_over_D_high']:.3f}",
            t.sweep_sample,
        )
    ]


def certified_ratio_claims(t: ClaimTables) -> list[Claim]:
    """The 8:3 claim with proven cages: judged on the design-level rows (`design_ratio_claim`)
    when h = 3D/8 is one of them, with the product estimator's verdict
    (`certified_ratio_claim`, needs ``sweep_fixed_h``) as a detail row; else on the product."""
    out = []
    ratio = None if t.design is None else design_ratio_claim(t.design, diameter_mm=t.diameter_mm)
    judged = ratio is not None and ratio[2] is not None
    if judged:
        out.append(ratio)
    if "certified_shares" in t.study and "sweep_fixed_h" in t.sweep:
        product = (
            *certified_ratio_claim(t.sweep["sweep_fixed_h"], t.study["certified_shares"]),
            f"{t.sweep_sample}; {certified_sample_text(t.study['certified_shares'])}",
        )
        out.append(as_detail(product) if judged else product)
    return out


def squares_claim(t: ClaimTables) -> list[Claim]:
    """The simplified design (best row, w free) above the Fig. 1(d) squares in every set; none
    when the comparison has no squares."""
    comp = t.study["comparison"]
    simplified = comp[comp["design"].str.startswith("simplified")].set_index("set")
    squares = comp[comp["design"].str.startswith("Fig. 1(d)")].set_index("set")
    if not len(squares):
        return []
    return [
        (
            "simplified_beats_squares",
            "the simplified design (best row, w free) cages more than the Fig. 1(d) squares",
            bool((simplified.loc[t.sets, "rate"] > squares.loc[t.sets, "rate"]).all()),
            "; ".join(
                f"{s} {ci_text(simplified.loc[s])} vs {ci_text(squares.loc[s])}"
                for s in [*t.sets, ALL_SETS]
            ),
            t.study_sample,
        )
    ]


def quarter_to_half_claim(t: ClaimTables) -> list[Claim]:
    """Every fixed h with h/D in [1/4, 1/2] above `BAR_RATE` in every set (footnote 5: "a value
    between 4:1 and 2:1 will always do"); not tested when the sweep has no h in that range."""
    quarter = t.optimum.drop(index=ALL_SETS)["min_rate_h_over_D_quarter_to_half"]
    return [
        (
            "ratio_2_to_4_always_does",
            "any D : h between 4 : 1 and 2 : 1 will do (above 90 % with w free, every set)",
            None if quarter.isna().any() else bool((quarter > BAR_RATE).all()),
            "lowest one-actuator rate over h/D in [1/4, 1/2]: "
            + "; ".join(f"{s} {pct(v)}" for s, v in quarter.items()),
            t.sweep_sample,
        )
    ]


CLAIMS = (
    basic_design_claim,
    mpeg7_claims,
    group_b_claim,
    failure_size_claim,
    proven_cage_claims,
    certified_basic_claims,
    third_row_claim,
    ratio_claim,
    certified_ratio_claims,
    squares_claim,
    quarter_to_half_claim,
)
"""The claims in the order of the claims table; each gives its rows (none when its tables are
missing) from `ClaimTables`."""


def _verdict(ok: bool | str | None) -> str:
    if isinstance(ok, str):
        return ok
    return "not tested" if ok is None else "reproduced" if ok else "not reproduced"


def claims(
    study: dict[str, pd.DataFrame],
    sweep: dict[str, pd.DataFrame],
    *,
    diameter_mm: float,
    sweep_design: str = "sweep",
) -> pd.DataFrame:
    """Each claim of the paper (`CLAIMS`) with the measured numbers, a verdict and the sample
    behind it: columns claim, paper, measured, verdict, sample.

    Verdicts compare point estimates (the intervals are quoted beside them): "reproduced",
    "not reproduced", "not tested", or "undetermined" when a certified claim holds with the
    undecided verdicts as cages but not as escapes. Column ``sample`` names the design whose
    tables a verdict rests on and its shapes per set (the study's tables for the study claims,
    `sweep_design`'s for the sweep claims).
    """
    t = ClaimTables(study, sweep, diameter_mm=diameter_mm, sweep_design=sweep_design)
    keys = ("claim", "paper", "measured", "verdict", "sample")
    return pd.DataFrame(
        [
            dict(zip(keys, (key, text, measured, _verdict(ok), sample), strict=True))
            for claim in CLAIMS
            for key, text, ok, measured, sample in claim(t)
        ]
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
