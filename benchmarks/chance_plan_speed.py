"""Speed of the chance planner (`grasp.chance.plan_chance`) at K = 32, one core.

Perceived polygons of the robustness objects (default object mix, one capture each at SR4000
noise 1x, 20 frames, as the robustness experiment sees them; `outline_sample_coverage.py`'s
cases), each planned over its error bound with the default options (K = 32 ranking samples,
384 confirmation samples, 24 orientations x 7 openings of wide descents). The certified cages
a certified plan adds as candidates (one to three) are left out: they change the candidate
count by < 2 %, and the certified plan's own time is the `plans` stage's (plan_speed.py).
The MuJoCo check of the choice (`grasp.physics_check`) runs as configured by default (4
candidates, 8 samples; `--physics-candidates 0`: the outcome model alone).
Prints median, p90 and max of wall and CPU time per plan. Run it on one core:

    OMP_NUM_THREADS=1 taskset -c 0 python benchmarks/chance_plan_speed.py
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from cagepipe.geometry.formation import Hand
from cagepipe.grasp.chance import ChanceOptions, plan_chance
from cagepipe.physics.pick import PhysicsSettings

sys.path.insert(0, str(Path(__file__).resolve().parent))
from outline_sample_coverage import MPEG7_DIR, perceived_cases


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=32)
    ap.add_argument("--physics-candidates", type=int, default=4)
    ap.add_argument("--physics-samples", type=int, default=8)
    ap.add_argument("--mpeg7-dir", type=Path, default=MPEG7_DIR)
    args = ap.parse_args()
    cases = list(perceived_cases(1.0, 1, 20, args.mpeg7_dir))
    options = ChanceOptions(samples=args.samples, physics_candidates=args.physics_candidates,
                            physics_samples=args.physics_samples)  # fmt: skip
    physics = PhysicsSettings()
    hand = Hand()
    plan_chance(cases[0][2], hand, bound_mm=cases[0][3], options=options, physics=physics)  # warm
    wall, cpu, accepted = [], [], 0
    for _, _, seen, bound, sigma in cases:
        t0, c0 = time.perf_counter(), time.process_time()
        plan = plan_chance(seen, hand, bound_mm=bound, pose_sigma_mm=sigma, options=options,
                           physics=physics)  # fmt: skip
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        accepted += plan.accepted
    for name, v in (("wall", wall), ("cpu", cpu)):
        p50, p90, top = np.percentile(v, [50, 90, 100])
        print(f"{name}: median {p50:.2f} s, p90 {p90:.2f} s, max {top:.2f} s over {len(v)} plans")
    print(f"K = {args.samples}: accepted {accepted} of {len(cases)}")


if __name__ == "__main__":
    main()
