"""Does simplifying an outline sample change the MuJoCo check's pick, and what does it save?

The chance planner's MuJoCo check (`grasp.physics_check`) picks outline samples. A sample is
the perceived outline resampled every `SamplerSettings.spacing_mm` and perturbed, about 100
vertices with small wiggles; each wiggle is a concavity, so the object's convex decomposition
has ~30 pieces and every step solves their contacts with the plate. Simplifying the sample
(shapely, Douglas–Peucker) at a tolerance far below the sampler's spread removes the wiggles.

Pairs: `outcome_model_agreement.draw_pairs` (the robustness objects at random poses, random
pre-grasps near the centroid, so that some squeezes slip or drop), each on one outline sample
of the true outline at error bound `--bound` (perception's at 1x); pairs whose fingers land on
the sample are skipped (nothing to simulate) until `--pairs` are drawn. Each pair is picked three
times: on the sample as drawn, on the sample simplified at `--tolerance`, and on the sample
moved by 0.01 mm (what MuJoCo itself makes of a change no one would call one). Prints the
agreement of the simplified and of the moved picks with the drawn one, and CPU per pick.

    OMP_NUM_THREADS=1 taskset -c 0 python benchmarks/check_outline_simplify.py [--pairs 300]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import shapely.affinity

from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.physics_check import CHECK_TOLERANCE_MM, mujoco_held
from cagepipe.physics.outcome import finger_clearance_mm
from cagepipe.physics.pick import PhysicsSettings
from cagepipe.sensing.outline_samples import sample_outlines

sys.path.insert(0, str(Path(__file__).resolve().parent))
from outcome_model_agreement import MPEG7_DIR, draw_pairs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=300)
    ap.add_argument("--bound", type=float, default=2.5, help="error bound of the samples (mm)")
    ap.add_argument("--tolerance", type=float, default=CHECK_TOLERANCE_MM)
    ap.add_argument("--mpeg7-dir", type=Path, default=MPEG7_DIR)
    args = ap.parse_args()
    hand = Hand()
    objects, index, poses, pregrasps = draw_pairs(20 * args.pairs, args.mpeg7_dir, seed=7)
    model = PhysicsSettings().hand_model(hand)
    held = np.zeros((args.pairs, 3), bool)
    cpu = np.zeros(3)
    vertices = np.zeros((args.pairs, 2), int)
    n = 0
    for i in range(len(index)):
        obj = objects[index[i]]
        truth = obj.polygon.transformed(*poses[i])
        sample = sample_outlines(truth, 1, bound_mm=args.bound, seed=i).outlines[0]
        drawn = Polygon(np.asarray(sample.exterior.coords)[:-1])
        if finger_clearance_mm(drawn, model, *pregrasps[i]) < 0:
            continue
        versions = (sample, sample.simplify(args.tolerance),
                    shapely.affinity.translate(sample, 0.01, 0.0))  # fmt: skip
        vertices[n] = len(versions[0].exterior.coords) - 1, len(versions[1].exterior.coords) - 1
        settings = PhysicsSettings(object_height_mm=obj.height_mm)
        for v, outline in enumerate(versions):
            c0 = time.process_time()
            held[n, v] = mujoco_held(outline, hand, pregrasps[i], settings, tolerance_mm=0.0)
            cpu[v] += time.process_time() - c0
        if len(set(held[n])) > 1:
            print(f"pair {i} ({obj.id}, pre-grasp {np.round(pregrasps[i], 2).tolist()}): held "
                  f"as drawn / simplified / moved {held[n].tolist()}")  # fmt: skip
        n += 1
        if n == args.pairs:
            break
    held, vertices = held[:n], vertices[:n]
    print(f"{n} clear descents, samples at bound {args.bound:g} mm: held {held[:, 0].sum()} "
          f"(vertices median {np.median(vertices[:, 0]):.0f} -> "
          f"{np.median(vertices[:, 1]):.0f} simplified at {args.tolerance:g} mm)")  # fmt: skip
    for v, name in ((1, f"simplified at {args.tolerance:g} mm"), (2, "moved 0.01 mm")):
        same = held[:, v] == held[:, 0]
        print(f"{name}: agrees on {same.sum()}/{n} = {same.mean():.3f} (held {held[:, v].sum()})")
    for v, name in enumerate(("as drawn", "simplified", "moved")):
        print(f"CPU per pick, {name}: {cpu[v] / n:.3f} s")


if __name__ == "__main__":
    main()
