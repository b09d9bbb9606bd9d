"""Agreement of the chance planner's outcome model with the MuJoCo pick.

(object, pre-grasp) pairs: the robustness objects (default object mix) at a random pose near
(300, 0) mm, the one-actuator hand descending at (x, y) within 5 mm of the object's centroid
(the chance planner descends over the perceived centroid), a random θ and a random opening
in [w_min + 10 mm, w_max], squeezing to w_min (force-limited) and lifting
(`robustness.scoring.score_physics`). Each pair's MuJoCo outcome (lifted and held) is cached
in --cache; the outcome model (`grasp.outcome_model.predict`) is then scored against it:
agreement over all pairs and over the pairs whose descent is clear (where the squeeze
decides).

    python benchmarks/outcome_model_agreement.py --pairs 2000 --cache /tmp/outcome_pairs.npz
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from cagepipe.geometry.formation import Hand
from cagepipe.physics.outcome import FAILURES
from cagepipe.physics.pick import PhysicsSettings
from cagepipe.robustness.objects import object_set
from cagepipe.robustness.scoring import score_physics

MPEG7_DIR = Path("../shared/data/mpeg7")
"""The workflow's default `shapes.mpeg7_dir`, relative to the checkout."""


def draw_pairs(n: int, mpeg7_dir: Path, seed: int = 0):
    """(objects, object index (n,), poses (n, 3), pre-grasps (n, 4)) of n random pairs."""
    hand = Hand()
    objects = object_set(random_per_group=2, n_mpeg7=4, mpeg7_dir=mpeg7_dir)
    rng = np.random.default_rng(seed)
    index = rng.integers(len(objects), size=n)
    poses = np.c_[300 + rng.uniform(-10, 10, n), rng.uniform(-10, 10, n),
                  rng.uniform(0, 2 * np.pi, n)]  # fmt: skip
    pregrasps = np.empty((n, 4))
    for i in range(n):
        truth = objects[index[i]].polygon.transformed(*poses[i])
        c = np.array(truth.geometry.centroid.coords[0])
        pregrasps[i] = [*(c + rng.uniform(-5, 5, 2)), rng.uniform(0, np.pi),
                        rng.uniform(hand.width_min_mm + 10, hand.width_max_mm)]  # fmt: skip
    return objects, index, poses, pregrasps


def physics_outcomes(objects, index, poses, pregrasps) -> dict[str, np.ndarray]:
    """Per pair: held (the MuJoCo pick lifted and held the object), failure (FAILURES
    index, -1 when held), fingers in contact when the squeeze ends, turn in the hand (deg)."""
    hand = Hand()
    n = len(index)
    out = {"held": np.zeros(n, bool), "failure": np.full(n, -1), "contacts": np.zeros(n, int),
           "turned_deg": np.zeros(n)}  # fmt: skip
    for i in range(n):
        obj = objects[index[i]]
        settings = PhysicsSettings(object_height_mm=obj.height_mm)
        truth = obj.polygon.transformed(*poses[i])
        o = score_physics(truth, settings.hand_model(hand), pregrasps[i, :3], pregrasps[i, 3],
                          hand.width_min_mm, settings)  # fmt: skip
        out["held"][i] = o.lifted and o.held
        out["failure"][i] = -1 if o.failure is None else FAILURES.index(o.failure)
        out["contacts"][i] = o.fingers_in_contact
        out["turned_deg"][i] = o.turned_in_hand_deg
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=2000)
    ap.add_argument("--cache", type=Path, default=Path("/tmp/outcome_pairs.npz"))
    ap.add_argument("--mpeg7-dir", type=Path, default=MPEG7_DIR)
    args = ap.parse_args()
    objects, index, poses, pregrasps = draw_pairs(args.pairs, args.mpeg7_dir)
    if args.cache.exists() and len(np.load(args.cache)["held"]) == args.pairs:
        physics = dict(np.load(args.cache))
    else:
        t0 = time.perf_counter()
        physics = physics_outcomes(objects, index, poses, pregrasps)
        print(f"MuJoCo: {args.pairs} picks in {time.perf_counter() - t0:.0f} s")
        np.savez(args.cache, **physics)
    held = physics["held"]
    from cagepipe.grasp.outcome_model import predict

    hand = Hand()
    t0 = time.perf_counter()
    clear, predicted = np.zeros(len(index), bool), np.zeros(len(index), bool)
    for i in range(len(index)):
        truth = objects[index[i]].polygon.transformed(*poses[i])
        c, h = predict([truth.geometry], hand, pregrasps[i : i + 1])
        clear[i], predicted[i] = c[0, 0], h[0, 0]
    ms = (time.perf_counter() - t0) * 1e3 / len(index)
    agree = predicted == held
    print(f"pairs {len(index)}: MuJoCo held {held.mean():.3f}, model held {predicted.mean():.3f}")
    print(f"agreement all pairs: {agree.mean():.4f} ({agree.sum()}/{len(agree)})")
    print(f"agreement clear descents: {agree[clear].mean():.4f} ({agree[clear].sum()}/"
          f"{clear.sum()}); false held {np.sum(predicted & ~held)}, false dropped "
          f"{np.sum(~predicted & held)}; {ms:.2f} ms per pair")  # fmt: skip


if __name__ == "__main__":
    main()
