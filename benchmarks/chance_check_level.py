"""caging_chance's rates at other levels of its MuJoCo check, from a robustness run's trials.

The check's level (`plan.chance_physics_alpha`, `grasp.physics_check.refutes`) only decides
whether the chosen pre-grasp is refused; it changes neither the choice nor the estimate, and
every trial records the chosen pre-grasp's executed outcome, accepted or not
(`observed_success`). So the rates at another level follow exactly from the trials: a plan
is accepted when its interval's lower end is >= min_success and its check's holds do not
reject min_success at that level, and it succeeds when accepted and its executed pick
held. Prints, per condition and level: accepted, success given accepted, unsafe and success
(%), and the paired McNemar tests against caging_wide, caging_square and antipodal.

The check's held / simulated picks are the trial columns `chance_physics_held`,
`chance_physics_picks`; trials written before those columns take them from the refusal's
reason ("MuJoCo held h/n"), and an accepted plan of such a run had no slip (it was run at
level 1, which refuses any).

    python benchmarks/chance_check_level.py results/robustness_full [--alpha 1 0.2 0.05]
        [--min-success 0.9]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from cagepipe.grasp.physics_check import refutes
from cagepipe.robustness.trials import read_trials
from cagepipe.stats import mcnemar

METHOD = "caging_chance"
RIVALS = ("caging_wide", "caging_square", "antipodal")
KEY = ["object", "capture", "condition", "level"]


def check_picks(trials: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """(held, picks) of every caging_chance trial's MuJoCo check (module docstring)."""
    if "chance_physics_held" in trials and trials["chance_physics_held"].notna().all():
        return trials["chance_physics_held"].to_numpy(int), trials["chance_physics_picks"].to_numpy(
            int
        )
    noted = trials["reason"].fillna("").str.extract(r"MuJoCo held (\d+)/(\d+)").astype(float)
    held = noted[0].fillna(0).to_numpy(int)
    picks = noted[1].fillna(0).to_numpy(int)
    return held, picks


def at_level(trials: pd.DataFrame, alpha: float, min_success: float) -> pd.DataFrame:
    """caging_chance's trials with `accepted` and `physics_success` re-decided at `alpha`."""
    chance = trials[trials["method"] == METHOD].copy()
    held, picks = check_picks(chance)
    refuted = np.array(
        [refutes(h, n, min_success, alpha) for h, n in zip(held, picks, strict=True)]
    )
    planned = chance["chance_low"].notna().to_numpy()
    accepted = planned & (chance["chance_low"].to_numpy(float) >= min_success) & ~refuted
    chance["accepted"] = accepted
    chance["physics_success"] = accepted & chance["observed_success"].fillna(False).to_numpy(bool)
    return chance


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "results", type=Path, help="a robustness run's directory (trials/*.parquet)"
    )
    parser.add_argument("--alpha", type=float, nargs="+", default=[1.0, 0.2, 0.05])
    parser.add_argument("--min-success", type=float, default=0.9)
    args = parser.parse_args()
    trials = read_trials(sorted((args.results / "trials").glob("*.parquet")))
    rivals = trials[trials["method"].isin(RIVALS)]
    print(f"{trials['object'].nunique()} objects; rates in %, McNemar: chance-only v rival-only, p")
    for alpha in args.alpha:
        chance = at_level(trials, alpha, args.min_success)
        print(f"\nlevel {alpha:g}")
        for (condition, level), group in chance.groupby(["condition", "level"]):
            acc, ok = group["accepted"], group["physics_success"]
            tests = []
            for rival in RIVALS:
                other = rivals[rivals["method"] == rival][[*KEY, "physics_success"]]
                paired = group[[*KEY, "physics_success"]].merge(other, on=KEY, suffixes=("", "_r"))
                m = mcnemar(paired["physics_success"], paired["physics_success_r"].astype(bool))
                tests.append(f"{rival} {m.only_a}v{m.only_b} p={m.p_value:.3f}")
            print(
                f"  {condition} {level:g}: accepted {100 * acc.mean():.1f}, given accepted "
                f"{100 * ok.sum() / max(acc.sum(), 1):.1f}, unsafe {100 * (acc & ~ok).mean():.1f}, "
                f"success {100 * ok.mean():.1f}; " + "; ".join(tests)
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
