"""How a claim's row reads: the rate bar, percentages, Wilson intervals, sample labels and
the verdict of a claim checked at two bounds."""

from __future__ import annotations

import numpy as np
import pandas as pd

from cagepipe.stats import wilson

DESIGN_BASIC = "basic"
"""The basic design's name in the design-level table (`cagepipe.study.certification.designs.BASIC`;
that module loads the certifier, so claims does not import it)."""

BAR_RATE = 0.90
"""The paper's bar for a design that does the job: above 90 % of the shapes caged."""


def pct(rate: float) -> str:
    """'91.0 %' of a fraction."""
    return f"{100 * rate:.1f} %"


def ci_text(row: pd.Series) -> str:
    """'91.0 % [84.0, 95.2]': a row's rate with its interval (columns rate, ci_low, ci_high)."""
    return f"{pct(row['rate'])} [{100 * row['ci_low']:.1f}, {100 * row['ci_high']:.1f}]"


def sample_text(design: str, n_shapes: pd.Series, unit: str = "shapes") -> str:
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


Claim = tuple[str, str, bool | str | None, str, str]
"""(key, paper, verdict, measured, sample) of one claim: verdict True / False / None (not
tested) or a verdict string (`UNDETERMINED`); sample names the tables the verdict rests on."""


UNDETERMINED = "undetermined"
"""Verdict of a certified claim whose bounds disagree: it holds when the undecided verdicts are
cages and fails when they are escapes."""


def bounded_verdict(holds_low: bool, holds_high: bool) -> str:
    """Verdict from the claim evaluated with undecided verdicts as escapes (low) and as cages
    (high)."""
    if holds_low and holds_high:
        return "reproduced"
    if not holds_low and not holds_high:
        return "not reproduced"
    return UNDETERMINED
