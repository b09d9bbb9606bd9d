"""Katana replay figures: FK agreement with the shared URDF, IK speed, workspace, sim accuracy.

    .venv/bin/python benchmarks/replay_katana.py [--n 200] [--seed 0]

1. FK: largest tool-flange distance (mm) between the project's model and the shared
   katana_driver URDF (yourdfpy) over --n random configurations within the limits.
2. IK: median µs per closed-form top-down solve.
3. Workspace: reachable tool radius range (mm) at the default grasp height (5 mm) and at the
   approach height (+40 mm), tool length 90 mm, any yaw for the two-fold hand.
4. Sim: --n random picks (pre-grasp radius 150..310 mm, bearing ±85°, any yaw): trajectory
   duration (s), build and simulation time (ms), pre-grasp error (mm, °) median / max, and
   the number of limit violations.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from cagepipe.arm.drivers.sim import SimDriver
from cagepipe.arm.joint_limits import LOWER_RAD, UPPER_RAD
from cagepipe.arm.katana import Katana, TopDownPose, pose_error
from cagepipe.arm.trajectory import GraspTask, grasp_trajectory
from cagepipe.errors import KinematicsError

URDF = Path(__file__).resolve().parents[2] / "shared/data/katana/katana_450_6m90a.urdf"


def fk_agreement(arm: Katana, n: int, rng: np.random.Generator) -> None:
    if not URDF.is_file():
        print(f"FK: shared URDF {URDF} not present, skipped")
        return
    import yourdfpy

    urdf = yourdfpy.URDF.load(str(URDF), load_meshes=False, build_collision_scene_graph=False,
                              load_collision_meshes=False)  # fmt: skip
    worst = 0.0
    for q in rng.uniform(LOWER_RAD, UPPER_RAD, size=(n, 5)):
        urdf.update_cfg(np.r_[q, 0.0, 0.0])
        theirs = 1000 * urdf.get_transform("katana_motor5_wrist_roll_link")[:3, 3]
        worst = max(worst, float(np.linalg.norm(arm.frames(q)[-2, :3, 3] - theirs)))
    print(f"FK: max flange distance to the URDF over {n} configurations: {worst:.2e} mm")


def workspace(arm: Katana) -> None:
    for z in (5.0, 45.0):
        radii = [r for r in np.arange(0.0, 340.0, 1.0) if _reachable(arm, r, z)]
        print(f"workspace at tool height {z:.0f} mm: radius {min(radii):.0f}..{max(radii):.0f} mm")


def _reachable(arm: Katana, r: float, z: float) -> bool:
    try:
        for theta in np.linspace(0, np.pi, 13):
            arm.top_down_ik(TopDownPose(r, 0.0, z, theta), symmetry_order=2)
    except KinematicsError:
        return False
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    arm = Katana()
    fk_agreement(arm, args.n, rng)

    poses = [TopDownPose(r * np.cos(b), r * np.sin(b), 5.0, th) for r, b, th in zip(
        rng.uniform(150, 310, args.n), rng.uniform(-1.48, 1.48, args.n),
        rng.uniform(0, 2 * np.pi, args.n), strict=True)]  # fmt: skip
    start = time.perf_counter()
    for p in poses:
        arm.top_down_ik(p, symmetry_order=2)
    print(f"IK: {1e6 * (time.perf_counter() - start) / len(poses):.0f} µs per top-down solve")
    workspace(arm)

    sim, goal = SimDriver(), TopDownPose(200.0, -200.0, 5.0, 0.0)
    build, run, dur, err_mm, err_deg, violations = [], [], [], [], [], 0
    for p in poses:
        task = GraspTask(p, goal, 60.0, 40.0, approach_height_mm=40.0, lift_height_mm=40.0)
        t0 = time.perf_counter()
        traj = grasp_trajectory(arm, task)
        t1 = time.perf_counter()
        ex = sim.simulate(traj)
        t2 = time.perf_counter()
        q = ex.state_at(traj.phase("descend").end_s)
        mm, deg = pose_error(arm.tool_pose(q), p, symmetry_order=2)
        build.append(1e3 * (t1 - t0))
        run.append(1e3 * (t2 - t1))
        dur.append(traj.duration_s)
        err_mm.append(mm)
        err_deg.append(deg)
        violations += len(ex.limit_violations)
    print(f"sim over {len(poses)} picks: duration {np.median(dur):.1f} s median "
          f"({min(dur):.1f}..{max(dur):.1f}); build {np.median(build):.0f} ms, "
          f"simulate {np.median(run):.0f} ms median")  # fmt: skip
    print(f"pre-grasp error: {np.median(err_mm):.4f} mm median, {max(err_mm):.4f} mm max; "
          f"{np.median(err_deg):.4f}° median, {max(err_deg):.4f}° max; "
          f"limit violations: {violations}")  # fmt: skip


if __name__ == "__main__":
    main()
