"""The chance planner's targets are judged from the tables: paired tests against its rivals and
calibration per decile bin."""

import pandas as pd
import pytest

from cagepipe import robustness
from cagepipe.robustness.chance_targets import chance_target_rows

NONE = pd.DataFrame(columns=["condition", "n", "difference"])


def _trials(rival_success: int, n: int = 12) -> pd.DataFrame:
    """n (object, capture) pairs under combined error: caging_chance accepts all but the last
    and lifts every object it accepts; each rival lifts the first `rival_success`."""
    rows = []
    for k in range(n):
        for method in ("caging_chance", "caging_wide", "caging_square", "antipodal"):
            chance = method == "caging_chance"
            ok = k < n - 1 if chance else k < rival_success
            rows.append({"object": f"O{k % 6}", "kind": "demo", "source": "x",
                         "condition": "combined", "level": 1.0, "capture": k // 6,
                         "method": method, "accepted": ok or not chance,
                         "geometric_success": None, "physics_success": ok})  # fmt: skip
    df = pd.DataFrame(rows)
    for c in ("accepted", "geometric_success", "physics_success"):
        df[c] = df[c].astype("boolean")
    return df


def _combined_row(trials: pd.DataFrame) -> pd.Series:
    rows = chance_target_rows(robustness.rates(trials, n_boot=50), robustness.paired_tests(trials),
                              NONE)  # fmt: skip
    return rows.set_index("claim").loc["chance_plan_under_combined_error"]


def test_the_chance_plan_must_beat_every_rival_in_a_paired_test():
    trials = _trials(rival_success=3)
    tests = robustness.paired_tests(trials)
    t = tests[(tests["reference"] == "caging_chance") & (tests["method"] == "caging_wide")
              & (tests["scoring"] == "physics")].iloc[0]  # fmt: skip
    assert (t["only_reference"], t["only_method"]) == (8, 0)
    assert t["p_value"] == pytest.approx(2 * 0.5**8)
    assert _combined_row(trials)["verdict"] == "met"
    # a rival that lifts everything, the refused object too, is not beaten
    strong = _trials(rival_success=12)
    row = _combined_row(strong)
    assert row["verdict"] == "not met" and "antipodal 0 vs 1" in row["measured"]


def test_calibration_is_judged_on_bins_with_enough_trials():
    def bins(gap: float) -> pd.DataFrame:
        return pd.DataFrame({"condition": "all", "bin_low": [0.5, 0.9], "bin_high": [0.6, 1.0],
                             "n": [10, 40], "predicted": [0.55, 0.95],
                             "observed": [0.95, 0.95 + gap], "difference": [0.4, gap],
                             "brier": 0.05})  # fmt: skip

    empty = pd.DataFrame()
    ok = chance_target_rows(empty, empty, bins(-0.03)).iloc[0]
    assert ok["claim"] == "chance_plan_is_calibrated" and ok["verdict"] == "met"
    off = chance_target_rows(empty, empty, bins(-0.08)).iloc[0]
    assert off["verdict"] == "not met" and "-8.0 points" in off["measured"]
