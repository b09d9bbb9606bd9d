"""Physics pick speed: wall time per trial on one core, and trials per second on two.

    .venv/bin/python benchmarks/physics_speed.py [--trials 40] [--processes 2] [--seed 0]

A trial is the planned caging grasp of a triangle (the 8:3 hand) executed with a random pose
error of ±5 mm and ±5°: descend 40 mm, squeeze, lift 50 mm, hold 1 s (about 3 s simulated).
1. One core: median and p90 wall time (ms) of the scene build and of the simulation, per trial
   and scaled to 3 s of simulated time (also as CPU time, which a loaded machine inflates
   less), at a 2 ms and a 1 ms step; the outcomes.
2. Two processes: trials per second over --trials trials (scene build included).
The goal is ≤ 50 ms of wall time for 3 s of simulated time on one core.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from concurrent.futures import ProcessPoolExecutor

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from cagepipe.arm.pick_path import straight_pick
from cagepipe.caging.cspace import Grid
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.plan import plan_grasp
from cagepipe.physics.outcome import evaluate, finger_clearance_mm
from cagepipe.physics.pick import PhysicsSettings, run_pick
from cagepipe.physics.scene import ContactSettings, build_scene
from cagepipe.physics.simulate import simulate

TRIANGLE = Polygon(np.array([[-26.0, -15.0], [26.0, -15.0], [0.0, 30.0]]))
HAND = Hand()


def trials(n: int, seed: int):
    """(x, y, θ, width, grasp width) of n perturbed executions of the triangle's plan."""
    plan = plan_grasp(TRIANGLE, HAND, grid=Grid())
    x, y, theta = plan.pregrasp_mm_rad()
    rng = np.random.default_rng(seed)
    dx, dy = rng.uniform(-5.0, 5.0, (2, n))
    dth = np.radians(rng.uniform(-5.0, 5.0, n))
    w, g = plan.pregrasp_width_mm, plan.squeeze.end_width_mm
    return [(x + a, y + b, theta + c, w, g) for a, b, c in zip(dx, dy, dth, strict=True)]


def path_of(trial):
    x, y, theta, w, g = trial
    return straight_pick(x, y, theta, pregrasp_width_mm=w, grasp_width_mm=g, lift_height_mm=50.0)


def one_core(cases, settings: PhysicsSettings) -> None:
    hand = settings.hand_model(HAND)
    build, run, cpu, outcomes, simulated = [], [], [], {}, []
    for trial in cases:
        path = path_of(trial)
        gap = finger_clearance_mm(TRIANGLE, hand, *trial[:4])
        if gap < 0:
            outcomes["finger landed on the object"] = (
                outcomes.get("finger landed on the object", 0) + 1
            )
            continue
        t0 = time.perf_counter()
        scene = build_scene(settings.object_model(TRIANGLE), hand, settings.contact)
        t1, c1 = time.perf_counter(), time.process_time()
        sim = simulate(scene, path, overtravel_mm=settings.overtravel_mm)
        t2, c2 = time.perf_counter(), time.process_time()
        cpu.append(1e3 * (c2 - c1))
        build.append(1e3 * (t1 - t0))
        run.append(1e3 * (t2 - t1))
        simulated.append(path.t_s[-1] - path.t_s[0])
        kind = evaluate(sim, path, gap).failure or "lifted and held"
        outcomes[kind] = outcomes.get(kind, 0) + 1
    per3 = np.array(run) * 3.0 / np.array(simulated)
    cpu3 = np.array(cpu) * 3.0 / np.array(simulated)
    step_ms = 1e3 * settings.contact.timestep_s
    print(f"step {step_ms:g} ms, {len(run)} simulated trials of {np.median(simulated):.2f} s:")
    print(f"  scene build   median {np.median(build):6.1f} ms, p90 {np.percentile(build, 90):6.1f}")
    print(f"  simulation    median {np.median(run):6.1f} ms, p90 {np.percentile(run, 90):6.1f}")
    print(f"  per 3 s sim   median {np.median(per3):6.1f} ms, p90 {np.percentile(per3, 90):6.1f}")
    print(f"  per 3 s, CPU  median {np.median(cpu3):6.1f} ms, p90 {np.percentile(cpu3, 90):6.1f}")
    print(f"  outcomes      {outcomes}")


def _trial(trial) -> str:
    settings = PhysicsSettings()
    result = run_pick(TRIANGLE, settings.hand_model(HAND), path_of(trial), trial[:4], settings)
    return result.outcome.failure or "lifted and held"


def parallel(cases, processes: int) -> None:
    with ProcessPoolExecutor(processes) as pool:
        list(pool.map(_trial, cases[:processes]))  # start the workers and import
        t0 = time.perf_counter()
        results = list(pool.map(_trial, cases))
        wall = time.perf_counter() - t0
    held = results.count("lifted and held")
    print(f"{processes} processes: {len(cases)} trials in {wall:.2f} s = "
          f"{len(cases) / wall:.1f} trials/s ({held} held)")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=40)
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    cases = trials(args.trials, args.seed)
    base = PhysicsSettings()
    for step in (0.002, 0.001):
        contact = dataclasses.replace(ContactSettings(), timestep_s=step)
        one_core(cases, dataclasses.replace(base, contact=contact))
    parallel(cases, args.processes)
    print(f"load average during the run: {os.getloadavg()[0]:.1f} (2 cores)")


if __name__ == "__main__":
    main()
