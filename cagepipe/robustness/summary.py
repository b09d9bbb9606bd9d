"""Rates, paired tests, coverage curves and claims of the robustness experiment, from its
trial tables.

Per method × condition × level × scoring (geometric | physics), over n trials of which some
were accepted (a plan was made):
``accepted_rate`` = accepted / n; ``success_given_accepted`` = successes / accepted;
``unsafe_rate`` = (accepted and failed) / n; ``success_rate`` = successes / n. A refusal is
neither success nor unsafe. Every interval is the 95 % percentile interval of a bootstrap that
resamples objects (`stats.cluster_bootstrap`): trials of one object are not independent.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from cagepipe.files import atomic_path
from cagepipe.robustness.calibration import calibration, plot_calibration
from cagepipe.robustness.chance_method import METHOD as CHANCE
from cagepipe.robustness.chance_targets import chance_target_rows
from cagepipe.robustness.check_levels import LEVELS, RIVALS, at_level
from cagepipe.robustness.conditions import CONDITIONS
from cagepipe.robustness.figures import plot_coverage, plot_rates
from cagepipe.robustness.scoring import METHODS, SCORINGS
from cagepipe.robustness.trials import read_trials
from cagepipe.stats import cluster_bootstrap, mcnemar

KEYS = ["method", "condition", "level", "scoring"]
REFERENCE = "caging_optimal"


def scored(trials: pd.DataFrame) -> pd.DataFrame:
    """The trial table in long form: one row per trial and scoring with `accepted`,
    `success` (bool) and `unsafe` (accepted and not success); trials a scoring does not judge
    (caging_wide under geometric, physics switched off) are left out."""
    parts = []
    for scoring in SCORINGS:
        col = trials[f"{scoring}_success"]
        part = trials[col.notna()].copy()
        part["scoring"] = scoring
        part["success"] = part[f"{scoring}_success"].astype(bool)
        parts.append(part)
    out = pd.concat(parts, ignore_index=True)
    out["accepted"] = out["accepted"].astype(bool)
    out["unsafe"] = out["accepted"] & ~out["success"]
    return out


def _order(df: pd.DataFrame) -> pd.DataFrame:
    rank = {
        "method": {m: i for i, m in enumerate(METHODS)},
        "condition": {c: i for i, c in enumerate(CONDITIONS)},
        "scoring": {s: i for i, s in enumerate(SCORINGS)},
    }
    return df.sort_values(
        [k for k in KEYS if k in df.columns],
        key=lambda c: c.map(rank[c.name]) if c.name in rank else c,
    ).reset_index(drop=True)


def rates(trials: pd.DataFrame, *, n_boot: int = 2000, seed: int = 0) -> pd.DataFrame:
    """The rates of the module docstring with their object-clustered 95 % intervals, one row
    per method × condition × level × scoring (columns `KEYS`, n, objects, each rate with
    ``_low``/``_high``; ``ci_low``/``ci_high`` are the interval of success_rate)."""
    out = []
    for key, g in scored(trials).groupby(KEYS, sort=False):
        ones = np.ones(len(g))
        acc, suc, uns = (g[c].to_numpy(float) for c in ("accepted", "success", "unsafe"))
        row = dict(zip(KEYS, key, strict=True)) | {"n": len(g), "objects": g["object"].nunique()}
        for name, num, den in (
            ("accepted_rate", acc, ones),
            ("success_given_accepted", suc, acc),
            ("unsafe_rate", uns, ones),
            ("success_rate", suc, ones),
        ):
            rate, low, high = cluster_bootstrap(
                num, den, g["object"].to_numpy(), n_boot=n_boot, seed=seed
            )
            row |= {name: rate, f"{name}_low": low, f"{name}_high": high}
        row["ci_low"], row["ci_high"] = row["success_rate_low"], row["success_rate_high"]
        out.append(row)
    return _order(pd.DataFrame(out))


def paired_tests(
    trials: pd.DataFrame, references: Sequence[str] = (REFERENCE, CHANCE)
) -> pd.DataFrame:
    """Exact McNemar tests of each of `references` against every other method on unconditional
    success, paired on (object, capture) within each condition × level × scoring."""
    long = scored(trials)
    out = []
    for (condition, level, scoring), g in long.groupby(KEYS[1:], sort=False):
        success = g.pivot_table(
            index=["object", "capture"], columns="method", values="success", aggfunc="first"
        )
        for reference, other in (
            (r, m) for r in references if r in success for m in METHODS
            if m != r and m in success
        ):  # fmt: skip
            both = success[[reference, other]].dropna()
            test = mcnemar(both[reference].astype(bool), both[other].astype(bool))
            out.append(
                {
                    "method": other, "reference": reference, "condition": condition,
                    "level": level, "scoring": scoring, "pairs": len(both),
                    "only_reference": test.only_a, "only_method": test.only_b,
                    "p_value": test.p_value,
                }
            )  # fmt: skip
    return _order(pd.DataFrame(out)) if out else pd.DataFrame()


def check_levels(trials: pd.DataFrame, min_success: float) -> pd.DataFrame:
    """Per check level (`check_levels.LEVELS`), condition and level: trials, accepted /
    success given accepted / unsafe / success rates of caging_chance re-decided at that level
    (`check_levels.at_level`), and its physics McNemar tests against each rival
    (`only_chance_{rival}`, `only_{rival}`, `p_{rival}`; `paired_tests`). Empty without
    caging_chance physics trials."""
    chance_trials = trials[trials["method"] == CHANCE]
    if chance_trials.empty or chance_trials["observed_success"].isna().all():
        return pd.DataFrame()
    rivals = trials[trials["method"].isin(RIVALS)]
    rows = []
    for alpha in LEVELS:
        chance = at_level(trials, alpha, min_success)
        tests = paired_tests(pd.concat([rivals, chance], ignore_index=True), (CHANCE,))
        tests = tests[tests["scoring"] == "physics"].set_index(["condition", "level", "method"])
        for (condition, level), group in chance.groupby(["condition", "level"], sort=False):
            acc, ok = group["accepted"], group["physics_success"]
            row = {"alpha": alpha, "condition": condition, "level": level, "n": len(group),
                   "accepted_rate": acc.mean(),
                   "success_given_accepted": ok.sum() / acc.sum() if acc.any() else np.nan,
                   "unsafe_rate": (acc & ~ok).mean(), "success_rate": ok.mean()}  # fmt: skip
            for rival in RIVALS:
                test = tests.loc[(condition, level, rival)]
                row |= {f"only_chance_{rival}": test["only_reference"],
                        f"only_{rival}": test["only_method"],
                        f"p_{rival}": test["p_value"]}  # fmt: skip
            rows.append(row)
    return pd.DataFrame(rows)


def coverage(trials: pd.DataFrame, thresholds_mm: Sequence[float] | None = None) -> pd.DataFrame:
    """Coverage against success over the margin threshold: accepting only trials whose
    planned margin (`margin_mm`: the combined certified margin of the caging configuration,
    for the robust plan against the bound) is at least t, the fraction of trials covered and
    the success among them, per caging method × condition × level × scoring."""
    long = scored(trials)
    long = long[long["method"].str.startswith("caging") & long["margin_mm"].notna()]
    if thresholds_mm is None:
        thresholds_mm = np.arange(0.0, 8.01, 0.5)
    out = []
    for key, g in long.groupby(KEYS, sort=False):
        n = len(trials[(trials["method"] == key[0]) & (trials["condition"] == key[1])
                       & (trials["level"] == key[2])])  # fmt: skip
        for t in thresholds_mm:
            kept = g[g["accepted"] & (g["margin_mm"] >= t)]
            out.append(
                dict(zip(KEYS, key, strict=True))
                | {
                    "threshold_mm": float(t),
                    "coverage": len(kept) / n if n else np.nan,
                    "success_given_covered": kept["success"].mean() if len(kept) else np.nan,
                }
            )
    return _order(pd.DataFrame(out))


def _at(table, method, condition, level, scoring) -> pd.Series | None:
    hit = table[(table["method"] == method) & (table["condition"] == condition)
                & np.isclose(table["level"], level) & (table["scoring"] == scoring)]  # fmt: skip
    return None if hit.empty else hit.iloc[0]


def _text(r: pd.Series) -> str:
    pct = lambda v: f"{100 * v:.1f}"  # noqa: E731
    return (
        f"{r['method']} ({r['scoring']}) success {pct(r['success_rate'])} % "
        f"[{pct(r['ci_low'])}, {pct(r['ci_high'])}], given accepted "
        f"{pct(r['success_given_accepted'])} % [{pct(r['success_given_accepted_low'])}, "
        f"{pct(r['success_given_accepted_high'])}], accepted {pct(r['accepted_rate'])} %, "
        f"unsafe {pct(r['unsafe_rate'])} % (n = {int(r['n'])}, {int(r['objects'])} objects)"
    )


def claims(table: pd.DataFrame, tests: pd.DataFrame, *, level: float = 1.0) -> pd.DataFrame:
    """Rows for the claims table (claim, paper, measured, verdict).

    - caging tolerates ±7 mm perception noise: the optimal caging plan at 1× SR4000 noise
      (shape condition) succeeds unconditionally in more than 90 % of trials under physics
      scoring (point estimate); the geometric figure is quoted too.
    - the one-actuator hand is more robust than force closure: under combined noise and
      control error at 1×, physics scoring, the 8:3 hand has more paired successes than the
      antipodal jaw with McNemar p < 0.05.
    """
    out = []
    phys = _at(table, REFERENCE, "shape", level, "physics")
    geo = _at(table, REFERENCE, "shape", level, "geometric")
    if phys is not None:
        out.append(
            {
                "claim": "caging_tolerates_7mm_perception_noise",
                "paper": "grasping by caging works with the SR4000's ±7 mm noise (more than 90 % "
                "of grasps succeed)",
                "measured": f"shape {level:g}×: {_text(phys)}"
                + ("" if geo is None else f"; {_text(geo)}"),
                "verdict": "reproduced" if phys["success_rate"] > 0.9 else "not reproduced",
            }
        )
    if not tests.empty:
        t = tests[
            (tests["reference"] == REFERENCE)
            & (tests["method"] == "antipodal")
            & (tests["condition"] == "combined")
            & np.isclose(tests["level"], level)
            & (tests["scoring"] == "physics")
        ]
        a = _at(table, REFERENCE, "combined", level, "physics")
        b = _at(table, "antipodal", "combined", level, "physics")
        if not t.empty and a is not None and b is not None:
            t = t.iloc[0]
            ok = t["only_reference"] > t["only_method"] and t["p_value"] < 0.05
            out.append(
                {
                    "claim": "one_actuator_hand_more_robust_than_force_closure",
                    "paper": 'force closure planned on the noisy polygon is "quite tough"; the '
                    "one-actuator caging hand is robust",
                    "measured": f"combined {level:g}×: {_text(a)} vs {_text(b)}; McNemar "
                    f"{int(t['only_reference'])} vs {int(t['only_method'])} discordant pairs, "
                    f"p = {t['p_value']:.3g}",
                    "verdict": "reproduced" if ok else "not reproduced",
                }
            )
    return pd.DataFrame(out, columns=["claim", "paper", "measured", "verdict"])


ROBUST = "caging_robust"


def robust_finding(trials: pd.DataFrame, table: pd.DataFrame, *, level: float = 1.0) -> dict | None:
    """The claims row of `caging_robust` under shape noise at `level` (a finding, not a claim
    of the paper): how often it plans, and perception's error bound it must cage against
    (median and range over the perceived captures, mm), next to the true 95th-percentile
    boundary error. None without such trials."""
    row = _at(table, ROBUST, "shape", level, "physics")
    if row is None:
        row = _at(table, ROBUST, "shape", level, "geometric")
    t = trials[(trials["method"] == ROBUST) & (trials["condition"] == "shape")
               & np.isclose(trials["level"], level)]  # fmt: skip
    if row is None or t.empty:
        return None
    seen = t[t["perceived"].fillna(False).astype(bool)]
    bound, error = seen["error_bound_mm"].dropna(), seen["boundary_error_mm"].dropna()
    figures = (
        "no capture perceived"
        if bound.empty
        else f"perception's error bound median {bound.median():.2f} mm (range "
        f"{bound.min():.2f}–{bound.max():.2f} mm over {len(bound)} captures; true 95th-"
        f"percentile boundary error median {error.median():.2f} mm)"
    )
    accepted = int(t["accepted"].astype(bool).sum())
    return {
        "claim": "robust_caging_plans_at_sr4000_noise",
        "paper": "(no claim: a finding) a cage certified for every outline within perception's "
        "error bound",
        "measured": f"shape {level:g}×: {ROBUST} accepts {accepted} of {len(t)} captures "
        f"({100 * row['accepted_rate']:.1f} % [{100 * row['accepted_rate_low']:.1f}, "
        f"{100 * row['accepted_rate_high']:.1f}]); {figures}",
        "verdict": "finding: refuses every capture" if accepted == 0 else "finding",
    }


def write_csv(path: str | Path, table: pd.DataFrame) -> None:
    """Write a table as CSV (atomically)."""
    with atomic_path(path) as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")


def write_claims(path: str | Path, table: pd.DataFrame) -> None:
    """The claims rows as a Markdown table at `path` (``claims.md``; the study's layout)."""
    lines = [
        "# Robustness claims of the paper, checked against this run",
        "",
        "Intervals: 95 %, bootstrap over objects. Success counts refusals as no success.",
        "",
        "| claim | paper | measured | verdict |",
        "| --- | --- | --- | --- |",
        *(
            f"| {r.claim} | {r.paper} | {r.measured} | **{r.verdict}** |"
            for r in table.itertuples()
        ),
    ]
    with atomic_path(path) as tmp:
        Path(tmp).write_text("\n".join(lines) + "\n")


def success_by_level(trials: pd.DataFrame) -> dict[str, float]:
    """Physics success per method, condition and level of one trial table (for logs)."""
    g = trials.groupby(["method", "condition", "level"], sort=False)["physics_success"]
    return {f"{m} {c} {lv:g}": round(float(v), 3) for (m, c, lv), v in g.mean().items()}


def summarise(
    trial_paths: Sequence[str | Path],
    out_dir: str | Path,
    *,
    n_boot: int = 2000,
    min_success: float = 0.9,
) -> pd.DataFrame:
    """rates.csv, per_object.csv, mcnemar.csv, coverage.csv, calibration.csv,
    check_levels.csv (caging_chance re-decided at other check levels, with the run's
    `min_success`), claims.csv, claims.md, rates.png, coverage.png and calibration.png in
    `out_dir`; returns the rates."""
    trials = read_trials(trial_paths)
    out_dir = Path(out_dir)
    table = rates(trials, n_boot=n_boot)
    tests = paired_tests(trials)
    curve = coverage(trials)
    long = scored(trials)
    per_object = (
        long.groupby(["object", "kind", "source", *KEYS], sort=False)
        .agg(n=("success", "size"), accepted=("accepted", "sum"), successes=("success", "sum"))
        .reset_index()
    )
    per_object["success_rate"] = per_object["successes"] / per_object["n"]
    write_csv(out_dir / "rates.csv", table)
    write_csv(out_dir / "per_object.csv", per_object)
    write_csv(out_dir / "mcnemar.csv", tests)
    write_csv(out_dir / "coverage.csv", curve)
    reliability = calibration(trials)
    rows = claims(table, tests)
    finding = robust_finding(trials, table)
    if finding is not None:
        rows = pd.concat([rows, pd.DataFrame([finding])], ignore_index=True)
    targets = chance_target_rows(table, tests, reliability)
    rows = pd.concat([rows, targets], ignore_index=True) if not targets.empty else rows
    write_csv(out_dir / "claims.csv", rows)
    write_claims(out_dir / "claims.md", rows)
    plot_rates(table, out_dir / "rates.png")
    plot_coverage(curve, out_dir / "coverage.png")
    write_csv(out_dir / "calibration.csv", reliability)
    plot_calibration(reliability, out_dir / "calibration.png")
    write_csv(out_dir / "check_levels.csv", check_levels(trials, min_success))
    return table
