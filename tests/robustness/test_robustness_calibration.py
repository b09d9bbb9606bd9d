"""caging_chance's calibration table: decile bins, observed rates and the Brier score."""

import numpy as np
import pandas as pd
import pytest

from cagepipe.robustness.calibration import calibration


def _trials(predicted, observed, method="caging_chance"):
    n = len(predicted)
    return pd.DataFrame({
        "method": [method] * n, "condition": ["shape"] * n,
        "chance_success": predicted, "observed_success": pd.array(observed, dtype="boolean"),
    })  # fmt: skip


def test_bins_hold_their_trials_and_the_brier_score_is_the_mean_squared_error():
    predicted = [0.95] * 10 + [0.35] * 4
    observed = [True] * 9 + [False] + [True, False, False, False]
    table = calibration(_trials(predicted, observed))
    rows = table[table["condition"] == "all"].set_index("bin_low")
    assert rows.loc[0.9, "n"] == 10 and rows.loc[0.9, "observed"] == pytest.approx(0.9)
    assert rows.loc[0.3, "n"] == 4 and rows.loc[0.3, "observed"] == pytest.approx(0.25)
    brier = np.mean((np.array(predicted) - np.array(observed, float)) ** 2)
    assert rows["brier"].iloc[0] == pytest.approx(brier)
    assert rows.loc[0.9, "difference"] == pytest.approx(0.9 - 0.95)


def test_other_methods_and_trials_without_an_outcome_are_left_out():
    trials = pd.concat([_trials([0.5], [True], "caging_wide"), _trials([1.0], [None])])
    assert calibration(trials).empty
