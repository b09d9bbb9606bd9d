"""The robustness pages' sections: rates per condition and method, paired tests, the chance
planner's calibration, and the line naming a partial run."""

from __future__ import annotations

import math
from pathlib import Path

from cagepipe.report.markdown import need, pct, read_csv, table
from cagepipe.robustness.objects import read_objects


def _condition_label(condition: str, level: float, scoring: str) -> str:
    if condition == "pose":
        return f"pose {level:g} mm, {scoring}"
    if condition == "oracle":
        return f"oracle, {scoring}"
    return f"{condition} {level:g}×, {scoring}"


def robustness_rates_section(path: Path) -> list[str]:
    """`rates.csv` of a robustness run as condition × method cells: accepted % / success
    given accepted % / success % [object-bootstrap 95 % interval of the last]."""
    keys = ["method", "condition", "level", "scoring"]
    rates = ["accepted_rate", "success_given_accepted", "success_rate", "ci_low", "ci_high"]
    df = need(read_csv(path), [*keys, "n", *rates], path)
    methods = list(dict.fromkeys(df["method"]))
    cells: dict[tuple[str, str], str] = {}
    for r in df.itertuples():
        label = _condition_label(r.condition, r.level, r.scoring)
        given = (
            "–" if math.isnan(r.success_given_accepted) else f"{100 * r.success_given_accepted:.0f}"
        )
        cells[label, r.method] = (
            f"{100 * r.accepted_rate:.0f} / {given} / {100 * r.success_rate:.0f} "
            f"[{100 * r.ci_low:.0f}, {100 * r.ci_high:.0f}]"
        )
    labels = list(dict.fromkeys(label for label, _ in cells))
    n = df.groupby(["condition", "level", "scoring"])["n"].max()
    lines = [
        f"Trials per cell: {_span(int(n.min()), int(n.max()))}. A cell is accepted % / success "
        "given accepted % / success % [95 % interval of the last, objects resampled].",
        "",
    ]
    return lines + table(
        [[label, *(cells.get((label, m)) for m in methods)] for label in labels],
        ["condition", *methods],
    )


def paired_section(path: Path, *, condition: str = "combined", level: float = 1.0) -> list[str]:
    """`mcnemar.csv`'s physics tests in one condition: per reference and rival, the discordant
    pairs and the exact p-value."""
    cols = ["reference", "method", "condition", "level", "scoring", "pairs", "only_reference"]
    df = need(read_csv(path), [*cols, "only_method", "p_value"], path)
    df = df[(df["condition"] == condition) & (df["level"] == level) & (df["scoring"] == "physics")]
    rows = [
        [r.reference, r.method, int(r.pairs), int(r.only_reference), int(r.only_method),
         f"{r.p_value:.2g}"]
        for r in df.itertuples()
    ]  # fmt: skip
    header = ["reference", "rival", "pairs", "reference only", "rival only", "p"]
    note = f"{condition} {level:g}×, physics score, exact McNemar tests."
    return [note, "", *table(rows, header)]


def calibration_section(path: Path) -> list[str]:
    """`calibration.csv`'s pooled bins: trials, mean prediction, observed success [Wilson]."""
    cols = ["condition", "bin_low", "bin_high", "n", "predicted", "observed", "observed_low"]
    df = need(read_csv(path), [*cols, "observed_high", "difference", "brier"], path)
    pooled = df[df["condition"] == "all"]
    if pooled.empty:
        return ["No caging_chance trial has an observed outcome."]
    rows = [
        [f"{r.bin_low:.1f}–{r.bin_high:.1f}", int(r.n), pct(r.predicted),
         pct(r.observed, r.observed_low, r.observed_high), f"{100 * r.difference:+.1f}"]
        for r in pooled.itertuples()
    ]  # fmt: skip
    return [
        f"caging_chance's predicted success against the physics outcome of its chosen pre-grasp "
        f"(refused ones too), all conditions pooled; Brier score {pooled['brier'].iloc[0]:.3f}.",
        "",
        *table(rows, ["predicted bin", "trials", "mean prediction", "observed [95 %]", "points"]),
    ]


HEADLINE = (("shape", 1.0), ("combined", 1.0))


def check_levels_section(path: Path, *, conditions=HEADLINE) -> list[str]:
    """`check_levels.csv` in the headline conditions: caging_chance's rates at each level of
    its MuJoCo check, and its McNemar p-values against the rivals."""
    if not path.is_file():
        return ["No check levels: this run's summary predates them."]
    df = read_csv(path)
    if df.empty:
        return ["No caging_chance trial has an observed outcome."]
    rivals = [c.removeprefix("p_") for c in df.columns if c.startswith("p_")]
    keep = df[[(r.condition, r.level) in conditions for r in df.itertuples()]]
    rows = [
        [f"{r.alpha:g}", _condition_label(r.condition, r.level, "physics"),
         pct(r.accepted_rate), pct(r.success_given_accepted), pct(r.unsafe_rate),
         pct(r.success_rate), *(f"{getattr(r, 'p_' + m):.2g}" for m in rivals)]
        for r in keep.itertuples()
    ]  # fmt: skip
    header = ["level", "condition", "accepted", "given accepted", "unsafe", "success"]
    header += [f"p vs {m}" for m in rivals]
    return [
        "caging_chance re-decided at each level of its MuJoCo check "
        "(`plan.chance_physics_alpha`; 1 refuses a plan at any slip): the level changes "
        "neither the choice nor the estimate, and every chosen pre-grasp was executed, so "
        "these rates follow exactly from the trials (`robustness.check_levels`). The last "
        "columns are exact McNemar p-values against each rival.",
        "",
        *table(rows, header),
    ]


def perception_comparison_section(
    refined: Path,
    baseline: Path,
    *,
    methods=("caging_chance", "caging_optimal", "caging_wide", "antipodal"),
) -> list[str]:
    """Two robustness runs of one object set side by side, physics score, in the conditions
    that perceive (shape, combined): accepted and success % of `methods` in `baseline`'s
    `rates.csv` (the top view's outline) and in `refined`'s (the outline fit)."""
    if not baseline.is_file():
        target = baseline.parent.name
        return [f"No comparison: {baseline} is absent (run `snakemake {target}` first)."]
    keys = ["method", "condition", "level"]
    runs = []
    for path in (baseline, refined):
        df = need(read_csv(path), [*keys, "scoring", "accepted_rate", "success_rate"], path)
        df = df[(df["scoring"] == "physics") & df["condition"].isin(["shape", "combined"])]
        runs.append(df.set_index(keys))
    both = runs[0].merge(runs[1], left_index=True, right_index=True, suffixes=("_top", "_fit"))
    rows = [
        [_condition_label(c, lv, "physics"), m, pct(r.accepted_rate_top, digits=0),
         pct(r.accepted_rate_fit, digits=0), pct(r.success_rate_top, digits=0),
         pct(r.success_rate_fit, digits=0)]
        for (m, c, lv), r in both.iterrows()
        if m in methods
    ]  # fmt: skip
    rows.sort(key=lambda row: (row[0], methods.index(row[1])))
    header = ["condition", "method", "accepted, top view", "accepted, fit", "success, top view"]
    return [
        f"The same objects, captures and seeds perceived by the top view's outline "
        f"(`{baseline.parent.name}`, the default) and by the outline fit (this run).",
        "",
        *table(rows, [*header, "success, fit"]),
    ]


def _span(low: int, high: int) -> str:
    return f"{low}" if low == high else f"{low}–{high}"


def run_extent(folder: Path) -> list[str]:
    """A line naming a partial run: fewer objects in `rates.csv` than in `objects.json`."""
    listed = folder / "objects.json"
    if not listed.is_file():
        return []
    planned = len(read_objects(listed))
    ran = int(read_csv(folder / "rates.csv")["objects"].max())
    if ran >= planned:
        return []
    return [
        f"**Partial run:** these tables rest on {ran} of the {planned} objects of "
        "`objects.json` (the run was stopped before every object's trials were made).",
        "",
    ]
