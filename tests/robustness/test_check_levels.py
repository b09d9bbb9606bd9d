"""caging_chance re-decided at other MuJoCo check levels: refusals follow the binomial test,
successes follow the executed outcome, and the rivals are paired by trial."""

import pandas as pd
import pytest

from cagepipe.robustness.check_levels import at_level
from cagepipe.robustness.summary import check_levels

# (chance_low, held, picks, executed outcome) of four caging_chance trials
CHANCE = [(0.95, 7, 8, True), (0.95, 5, 8, True), (0.80, 8, 8, True), (0.95, 8, 8, False)]


def _trials(with_columns=True):
    rows = []
    for i, (low, held, picks, executed) in enumerate(CHANCE):
        row = {"object": f"o{i}", "capture": 0, "condition": "shape", "level": 1.0,
               "method": "caging_chance", "chance_low": low, "observed_success": executed,
               "geometric_success": None, "physics_success": False,
               "accepted": held == picks and low >= 0.9,
               "reason": f"refused: estimated …, MuJoCo held {held}/{picks}); …"}  # fmt: skip
        if with_columns:
            row |= {"chance_physics_held": held, "chance_physics_picks": picks}
        rows.append(row)
        for rival in ("caging_wide", "caging_square", "antipodal"):
            rows.append({"object": f"o{i}", "capture": 0, "condition": "shape", "level": 1.0,
                         "method": rival, "geometric_success": None,
                         "physics_success": i == 3})  # fmt: skip
    df = pd.DataFrame(rows)
    df["observed_success"] = df["observed_success"].astype("boolean")
    return df


def test_a_slip_in_eight_refuses_only_at_level_one_and_five_holds_refuse_at_005():
    strict = at_level(_trials(), 1.0, 0.9).set_index("object")
    tested = at_level(_trials(), 0.05, 0.9).set_index("object")
    assert strict["accepted"].tolist() == [False, False, False, True]
    assert tested["accepted"].tolist() == [True, False, False, True]  # o2: its estimate is low
    assert tested["physics_success"].tolist() == [True, False, False, False]


def test_trials_without_the_check_columns_read_the_reason():
    assert at_level(_trials(False), 0.05, 0.9)["accepted"].tolist() == [True, False, False, True]


def test_the_table_pairs_each_rival_by_trial():
    table = check_levels(_trials(), 0.9).set_index("alpha")
    row = table.loc[0.05]
    assert row["accepted_rate"] == pytest.approx(0.5) and row["unsafe_rate"] == pytest.approx(0.25)
    assert row["success_given_accepted"] == pytest.approx(0.5)
    # chance alone succeeds on o0, the rivals alone on o3
    assert (row["only_chance_caging_wide"], row["only_caging_wide"]) == (1, 1)
    assert table.loc[1.0, "success_rate"] == 0.0
