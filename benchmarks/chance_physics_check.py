"""caging_chance without the certified plan, checked in physics: predicted vs observed success.

The robustness objects (default mix) perceived from simulated SR4000 captures at each noise
level (`outline_sample_coverage.perceived_cases`), planned by `grasp.chance.plan_chance` over
perception's error bound with wide descents only (no certified cages: the certified plan is
what makes a robustness trial slow), and the chosen pre-grasp picked in MuJoCo on the TRUE
object (`robustness.scoring.score_physics`, squeeze to the minimum width), accepted or not.
Prints acceptance, success given accepted, unconditional success, the mean prediction and the
Brier score per noise level.

    python benchmarks/chance_physics_check.py [--captures 2] [--noise 1 2]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cagepipe.geometry.formation import Hand
from cagepipe.grasp.chance import plan_chance
from cagepipe.physics.pick import PhysicsSettings
from cagepipe.robustness.scoring import score_physics

sys.path.insert(0, str(Path(__file__).resolve().parent))
from outline_sample_coverage import MPEG7_DIR, perceived_cases


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--captures", type=int, default=2)
    ap.add_argument("--noise", type=float, nargs="+", default=[1.0, 2.0])
    ap.add_argument("--mpeg7-dir", type=Path, default=MPEG7_DIR)
    args = ap.parse_args()
    hand, settings = Hand(), PhysicsSettings()
    model = settings.hand_model(hand)
    for noise in args.noise:
        rows = []
        for _, truth, seen, bound, sigma in perceived_cases(noise, args.captures, 20,
                                                             args.mpeg7_dir):  # fmt: skip
            plan = plan_chance(seen, hand, bound_mm=bound, pose_sigma_mm=sigma)
            x, y, theta, width = plan.pregrasp
            o = score_physics(truth, model, np.array([x, y, theta]), width, hand.width_min_mm,
                              settings)  # fmt: skip
            rows.append((plan.accepted, o.lifted and o.held, plan.success, o.failure))
        acc, ok, p = (np.array([r[i] for r in rows], float) for i in range(3))
        fails = [r[3] for r in rows if r[0] and not r[1]]
        print(f"noise {noise:g}x: n = {len(rows)}, accepted {acc.mean():.3f}, success given "
              f"accepted {ok[acc == 1].mean():.3f}, unconditional {(ok * acc).mean():.3f}, "
              f"mean prediction {p.mean():.3f}, observed {ok.mean():.3f}, Brier "
              f"{np.mean((p - ok) ** 2):.3f}; accepted failures {fails}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
