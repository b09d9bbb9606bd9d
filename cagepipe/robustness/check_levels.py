"""caging_chance's trials re-decided at other levels of its MuJoCo check (the table:
`summary.check_levels`).

The check's level (`plan.chance_physics_alpha`, `grasp.physics_check.refutes`) only decides
whether the chosen pre-grasp is refused: it changes neither the choice nor the estimate, and
every caging_chance trial records the chosen pre-grasp's executed outcome, accepted or not
(`observed_success`). So the rates at another level follow exactly from the trials: a plan is
accepted when its interval's lower end is >= min_success and its check's holds do not reject
min_success at that level, and it succeeds when accepted and its executed pick held (physics
score).

The check's held and simulated picks are the trial columns `chance_physics_held`,
`chance_physics_picks`. Trials written before those columns (2026-12-23) take them from the
reason of a refused plan ("MuJoCo held h/n"); their accepted plans had no slip, as they were
run at level 1.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from cagepipe.grasp.physics_check import refutes
from cagepipe.robustness.chance_method import METHOD

LEVELS = (1.0, 0.2, 0.05, 0.01)
"""Check levels tabulated (1: a plan is refused at any slip)."""
RIVALS = ("caging_wide", "caging_square", "antipodal")
"""The methods caging_chance is tested against at each level."""


def check_picks(chance: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """(held, picks) of every caging_chance trial's MuJoCo check (module docstring)."""
    if "chance_physics_held" in chance and chance["chance_physics_held"].notna().all():
        return (chance["chance_physics_held"].to_numpy(int),
                chance["chance_physics_picks"].to_numpy(int))  # fmt: skip
    noted = chance["reason"].fillna("").str.extract(r"MuJoCo held (\d+)/(\d+)").astype(float)
    return noted[0].fillna(0).to_numpy(int), noted[1].fillna(0).to_numpy(int)


def at_level(trials: pd.DataFrame, alpha: float, min_success: float) -> pd.DataFrame:
    """caging_chance's trials with `accepted` and `physics_success` re-decided at `alpha`."""
    chance = trials[trials["method"] == METHOD].copy()
    held, picks = check_picks(chance)
    refuted = np.array(
        [refutes(h, n, min_success, alpha) for h, n in zip(held, picks, strict=True)], bool
    )
    low = chance["chance_low"].to_numpy(float)
    accepted = np.isfinite(low) & (np.nan_to_num(low) >= min_success) & ~refuted
    executed = chance["observed_success"].astype("boolean").fillna(False).to_numpy(bool)
    chance["accepted"] = accepted
    chance["physics_success"] = accepted & executed
    return chance
