"""Do the robustness trials' slips keep going? Their picks re-simulated with a longer hold.

A pick fails as "slipped in the hold" when the object moves more than 1 mm in the hand during
the 1 s hold (`physics.outcome`). That could be an object settling in the hand rather than
slipping out of it. This re-simulates every slipped trial of the given methods (any
condition) on the true object with the trial's executed configuration and a hold of
`--hold` seconds, and prints how far the object moved in the first second and after it.
Methods that squeeze to the hand's minimum width only (caging_chance, antipodal): the other
caging methods squeeze to their plan's width, which the trial table does not hold.

    .venv/bin/python benchmarks/slip_persistence.py \
        --trials results/robustness_full/trials/*.parquet \
        --objects results/robustness_full/objects.json [--method caging_chance] [--hold 4] \
        [--noslip 0]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from cagepipe.arm.pick_path import straight_pick
from cagepipe.physics.outcome import SLIPPED, motion_in_hand_mm
from cagepipe.physics.pick import PhysicsSettings, run_pick
from cagepipe.physics.scene import ContactSettings
from cagepipe.robustness.objects import read_objects
from cagepipe.robustness.options import RobustnessOptions
from cagepipe.robustness.trials import read_trials


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", nargs="+", required=True)
    ap.add_argument("--objects", required=True)
    ap.add_argument("--method", nargs="+", default=["caging_chance"],
                    choices=["caging_chance", "antipodal"])  # fmt: skip
    ap.add_argument("--hold", type=float, default=4.0, help="hold (s, > 1)")
    ap.add_argument("--noslip", type=int, default=ContactSettings().noslip_iterations,
                    help="MuJoCo noslip iterations (0: soft friction alone)")  # fmt: skip
    args = ap.parse_args()
    options = RobustnessOptions()
    contact = dataclasses.replace(ContactSettings(), noslip_iterations=args.noslip)
    objects = {o.id: o for o in read_objects(args.objects)}
    trials = read_trials(args.trials)
    slipped = trials[(trials.physics_failure == SLIPPED) & trials.method.isin(args.method)]
    first, later = [], []
    for _, t in slipped.iterrows():
        obj = objects[t.object]
        truth = obj.polygon.transformed(t.pose_x_mm, t.pose_y_mm, t.pose_theta_rad)
        hand = options.jaw if t.method == "antipodal" else options.hand
        settings = PhysicsSettings(
            contact=contact, object_height_mm=obj.height_mm, hold_s=args.hold
        )
        q = (t.plan_x_mm + t.error_x_mm, t.plan_y_mm + t.error_y_mm,
             t.plan_theta_rad + t.error_theta_rad)  # fmt: skip
        path = straight_pick(*q, pregrasp_width_mm=t.width_mm, grasp_width_mm=hand.width_min_mm,
                             hold_s=args.hold)  # fmt: skip
        sim = run_pick(
            truth, settings.hand_model(hand), path, (*q, t.width_mm), settings
        ).simulation
        start = path.phase("hold").start_s
        one_s, end = (sim.index(start + t) for t in (1.0, args.hold))
        first.append(motion_in_hand_mm(sim, sim.index(start), one_s))
        later.append(motion_in_hand_mm(sim, one_s, end))
    first, later = np.array(first), np.array(later)
    print(
        f"{len(first)} slipped trials of {', '.join(args.method)}: in the first 1 s of the hold "
        f"the object moved median {np.median(first):.2f} mm; over the next {args.hold - 1:g} s "
        f"{int((later > 1.0).sum())} moved > 1 mm more (still slipping), "
        f"{int((later <= 1.0).sum())} <= 1 mm (come to rest); median {np.median(later):.2f} mm"
    )


if __name__ == "__main__":
    main()
