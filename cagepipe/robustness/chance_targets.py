"""The chance planner's targets, judged on the robustness tables (claims rows of the product,
not of the paper).

- ``chance_plan_picks_at_sr4000_noise``: at shape 1× (physics), caging_chance succeeds in
  ≥ 95 % of the trials it accepts, is unsafe (accepted, then failed) in ≤ 3 % of all trials and
  accepts ≥ 90 %, so that its unconditional success is ≥ 85 % (point estimates);
- ``chance_plan_under_combined_error``: under combined error at 1× (physics) it succeeds in
  ≥ 90 % of what it accepts and has more paired successes than caging_wide, the square hand
  and the antipodal jaw, each with McNemar p < 0.05;
- ``chance_plan_is_calibrated``: in every decile bin of predicted success with ≥ 20 trials
  (all conditions pooled), predicted and observed success differ by ≤ 5 points.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from cagepipe.robustness.chance_method import METHOD

RIVALS = ("caging_wide", "caging_square", "antipodal")
MIN_BIN_TRIALS = 20
MAX_BIN_GAP = 0.05


def _at(table: pd.DataFrame, condition: str, level: float) -> pd.Series | None:
    if table.empty:
        return None
    hit = table[(table["method"] == METHOD) & (table["condition"] == condition)
                & np.isclose(table["level"], level) & (table["scoring"] == "physics")]  # fmt: skip
    return None if hit.empty else hit.iloc[0]


def _pct(v: float) -> str:
    return f"{100 * v:.1f} %"


def _picks(r: pd.Series, level: float) -> dict:
    met = (
        r["success_given_accepted"] >= 0.95
        and r["unsafe_rate"] <= 0.03
        and r["accepted_rate"] >= 0.90
        and r["success_rate"] >= 0.85
    )
    return {
        "claim": "chance_plan_picks_at_sr4000_noise",
        "paper": "(the product's target) at the SR4000's noise the chance plan succeeds in "
        "≥ 95 % of what it accepts, unsafe ≤ 3 %, accepts ≥ 90 %, succeeds in ≥ 85 %",
        "measured": f"shape {level:g}×, physics: given accepted "
        f"{_pct(r['success_given_accepted'])}, unsafe {_pct(r['unsafe_rate'])}, accepted "
        f"{_pct(r['accepted_rate'])}, success {_pct(r['success_rate'])} "
        f"[{_pct(r['ci_low'])}, {_pct(r['ci_high'])}] (n = {int(r['n'])})",
        "verdict": "met" if met else "not met",
    }


def _combined(r: pd.Series, tests: pd.DataFrame, level: float) -> dict:
    t = tests[(tests["reference"] == METHOD) & (tests["condition"] == "combined")
              & np.isclose(tests["level"], level) & (tests["scoring"] == "physics")]  # fmt: skip
    beats, parts = [], []
    for rival in RIVALS:
        row = t[t["method"] == rival]
        if row.empty:
            beats.append(False)
            continue
        row = row.iloc[0]
        won = row["only_reference"] > row["only_method"] and row["p_value"] < 0.05
        beats.append(bool(won))
        parts.append(
            f"{rival} {int(row['only_reference'])} vs {int(row['only_method'])}, "
            f"p = {row['p_value']:.2g}"
        )
    met = r["success_given_accepted"] >= 0.90 and all(beats)
    return {
        "claim": "chance_plan_under_combined_error",
        "paper": "(the product's target) under combined perception and control error the "
        "chance plan succeeds in ≥ 90 % of what it accepts and beats caging_wide, the square "
        "hand and the antipodal jaw (McNemar p < 0.05)",
        "measured": f"combined {level:g}×, physics: given accepted "
        f"{_pct(r['success_given_accepted'])}, success {_pct(r['success_rate'])}, accepted "
        f"{_pct(r['accepted_rate'])}; discordant pairs (chance only vs rival only): "
        + "; ".join(parts),
        "verdict": "met" if met else "not met",
    }


def _calibrated(reliability: pd.DataFrame) -> dict | None:
    pooled = reliability[reliability["condition"] == "all"]
    if pooled.empty:
        return None
    judged = pooled[pooled["n"] >= MIN_BIN_TRIALS]
    worst = judged.loc[judged["difference"].abs().idxmax()] if not judged.empty else None
    met = worst is not None and abs(worst["difference"]) <= MAX_BIN_GAP
    figures = (
        "no bin has 20 trials"
        if worst is None
        else f"{len(judged)} bins with ≥ {MIN_BIN_TRIALS} trials; the widest gap is "
        f"{100 * worst['difference']:+.1f} points (bin {worst['bin_low']:.1f}–"
        f"{worst['bin_high']:.1f}: predicted {_pct(worst['predicted'])}, observed "
        f"{_pct(worst['observed'])}, n = {int(worst['n'])})"
    )
    return {
        "claim": "chance_plan_is_calibrated",
        "paper": "(the product's target) predicted and observed success differ by ≤ 5 points "
        "in every decile bin with ≥ 20 trials",
        "measured": f"{figures}; Brier score {pooled['brier'].iloc[0]:.3f} over "
        f"{int(pooled['n'].sum())} trials",
        "verdict": "met" if met else "not met",
    }


def chance_target_rows(
    table: pd.DataFrame, tests: pd.DataFrame, reliability: pd.DataFrame, *, level: float = 1.0
) -> pd.DataFrame:
    """The rows of the module docstring that the tables allow (claim, paper, measured,
    verdict)."""
    out = []
    shape, combined = _at(table, "shape", level), _at(table, "combined", level)
    if shape is not None:
        out.append(_picks(shape, level))
    if combined is not None and not tests.empty:
        out.append(_combined(combined, tests, level))
    if not reliability.empty:
        row = _calibrated(reliability)
        if row is not None:
            out.append(row)
    return pd.DataFrame(out, columns=["claim", "paper", "measured", "verdict"])
