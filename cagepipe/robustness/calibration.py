"""Calibration of caging_chance: its predicted success against the observed physics success.

Every caging_chance trial with a physics outcome of its chosen pre-grasp (`observed_success`:
the trial's own pick when accepted, a pick of the refused pre-grasp otherwise) is put in the
decile bin of its predicted success (`chance_success`, bins [0, 0.1), ..., [0.9, 1.0]); per bin
the table gives the trials, the mean prediction, the observed success with its Wilson
interval and their difference, and, over all trials, the Brier score (mean squared
difference of prediction and outcome). One table per condition and one over all ("all").
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from cagepipe.files import atomic_path
from cagepipe.robustness.chance_method import METHOD
from cagepipe.stats import wilson

BINS = np.round(np.linspace(0.0, 1.0, 11), 1)


def _observed(trials: pd.DataFrame) -> pd.DataFrame:
    if "observed_success" not in trials:
        return trials.iloc[:0]
    t = trials[(trials["method"] == METHOD) & trials["observed_success"].notna()]
    return t.assign(observed=t["observed_success"].astype(float),
                    predicted=t["chance_success"].astype(float))  # fmt: skip


def calibration(trials: pd.DataFrame) -> pd.DataFrame:
    """The table of the module docstring: condition, bin_low, bin_high, n, predicted,
    observed, observed_low, observed_high, difference, brier (the condition's, every row)."""
    t = _observed(trials)
    out = []
    groups = [("all", t), *((c, g) for c, g in t.groupby("condition", sort=False))]
    for condition, g in groups:
        if g.empty:
            continue
        brier = float(np.mean((g["predicted"] - g["observed"]) ** 2))
        decile = np.clip(np.digitize(g["predicted"], BINS[1:-1]), 0, len(BINS) - 2)
        for b, h in g.groupby(decile):
            k, n = float(h["observed"].sum()), len(h)
            low, high = wilson(k, n)
            out.append({
                "condition": condition, "bin_low": BINS[b], "bin_high": BINS[b + 1], "n": n,
                "predicted": float(h["predicted"].mean()), "observed": k / n,
                "observed_low": float(low), "observed_high": float(high),
                "difference": k / n - float(h["predicted"].mean()), "brier": brier,
            })  # fmt: skip
    return pd.DataFrame(out)


def plot_calibration(table: pd.DataFrame, path: str | Path) -> None:
    """Reliability diagram: observed against predicted success per decile bin (Wilson bars),
    one series per condition, the diagonal for reference; PNG written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 5))
    ax.plot([0, 100], [0, 100], color="grey", lw=1, ls="--", label="calibrated")
    for condition, g in table.groupby("condition", sort=False):
        y = 100 * g["observed"].to_numpy()
        err = np.abs(100 * np.vstack([g["observed_low"], g["observed_high"]]) - y)
        brier = g["brier"].iloc[0]
        ax.errorbar(100 * g["predicted"], y, yerr=err, marker="o", capsize=3,
                    label=f"{condition} (Brier {brier:.3f})")  # fmt: skip
    ax.set(xlabel="predicted success (%)", ylabel="observed physics success (%)",
           title=f"{METHOD}: calibration per decile", xlim=(-2, 102), ylim=(-2, 102))  # fmt: skip
    ax.legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
