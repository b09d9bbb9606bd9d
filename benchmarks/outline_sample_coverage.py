"""Calibration of the outline sampler: how often the true boundary lies in the samples' envelope.

Over the robustness objects (default config's object mix) at SR4000 noise 0x, 1x, 2x: simulate
a capture (`sr4000.simulate_capture`, the robustness experiment's frames), perceive it, draw K
outline samples from perception's error bound (`sensing.outline_samples`), and measure the
fraction of the true boundary inside the samples' central envelope at 50 / 90 / 95 %
(`envelope_coverage`). Prints one line per noise level, the mean over objects.

`--sensor point` makes the captures with another sensor model
(`point_sensor.simulate_point_capture`: point-sampled pixels, Student-t range errors that grow
with the range, a range bias that grows with the incidence), so perception and its error bound
meet data their own model did not make.

    python benchmarks/outline_sample_coverage.py [--captures 1] [--samples 64] [--sensor point]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from chance_full_set import full_set_options
from chance_sampler_fit import held_out_objects

from cagepipe.errors import CaptureError
from cagepipe.robustness.objects import object_set
from cagepipe.sensing.outline_samples import (
    SamplerSettings,
    envelope_coverage,
    sample_outlines,
)
from cagepipe.sensing.perception import perceive
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.sensing.point_sensor import PointSensorNoise, simulate_point_capture
from cagepipe.sensing.sr4000 import NoiseModel, simulate_capture

LEVELS = (0.5, 0.9, 0.95)
MPEG7_DIR = Path("../shared/data/mpeg7")
"""The workflow's default `shapes.mpeg7_dir`, relative to the checkout."""


def perceived_cases(noise: float, captures: int, frames: int, mpeg7_dir: Path, seed: int = 0,
                    sensor: str = "sr4000", held_out: bool = False):  # fmt: skip
    """(object id, truth, perceived polygon, bound mm, fused sigma mm) of each usable capture
    of the robustness objects (`held_out`: of `chance_sampler_fit.py`'s held-out objects)."""
    rng = np.random.default_rng(seed)
    objects = (held_out_objects(full_set_options(), 8, 16) if held_out else
               object_set(random_per_group=2, n_mpeg7=4, mpeg7_dir=mpeg7_dir))  # fmt: skip
    for obj in objects:
        for _ in range(captures):
            pose = np.array([300 + rng.uniform(-10, 10), rng.uniform(-10, 10),
                             rng.uniform(0, 2 * np.pi)])  # fmt: skip
            s = int(rng.integers(2**31))
            if sensor == "point":
                cap = simulate_point_capture(obj.polygon, pose, height_mm=obj.height_mm, seed=s,
                                             n_frames=frames,
                                             noise=PointSensorNoise(scale=noise))  # fmt: skip
            else:
                cap = simulate_capture(obj.polygon, pose, height_mm=obj.height_mm, seed=s,
                                       n_frames=frames, noise=NoiseModel(scale=noise))  # fmt: skip
            try:
                seen = perceive(cap, options=PerceptionOptions(seed=s))
            except CaptureError:
                continue
            bound = seen.quality.get("error_bound_mm") if seen.verdict == "target" else None
            if bound is None:
                continue
            sigma = seen.quality.get("fused_sigma_mm") or 0.0
            yield obj.id, obj.polygon.transformed(*pose), seen.polygon, float(bound), float(sigma)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--captures", type=int, default=1)
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--mpeg7-dir", type=Path, default=MPEG7_DIR)
    ap.add_argument("--sensor", choices=("sr4000", "point"), default="sr4000")
    ap.add_argument("--held-out", action="store_true",
                    help="the 40 held-out objects the sampler is fitted on")  # fmt: skip
    ap.add_argument("--noise", type=float, nargs="+", default=[0.0, 1.0, 2.0])
    ap.add_argument("--scale", type=float, default=SamplerSettings.scale)
    ap.add_argument("--outward", type=float, default=SamplerSettings.outward)
    ap.add_argument("--length", type=float, default=SamplerSettings.length_mm)
    ap.add_argument("--bend", type=float, default=SamplerSettings.bend)
    ap.add_argument("--floor", type=float, default=SamplerSettings.floor_mm)
    ap.add_argument("--dof", type=float, default=SamplerSettings.dof)
    args = ap.parse_args()
    settings = SamplerSettings(scale=args.scale, outward=args.outward, length_mm=args.length,
                               bend=args.bend, floor_mm=args.floor, dof=args.dof)  # fmt: skip
    print(f"sampler {settings}, K = {args.samples}, sensor {args.sensor}")
    for noise in args.noise:
        t0 = time.perf_counter()
        cover = {lv: [] for lv in LEVELS}
        for _, truth, seen, bound, sigma in perceived_cases(
            noise,
            args.captures,
            args.frames,
            args.mpeg7_dir,
            sensor=args.sensor,
            held_out=args.held_out,
        ):
            samples = sample_outlines(seen, args.samples, bound_mm=bound, pose_sigma_mm=sigma,
                                      settings=settings, seed=1)  # fmt: skip
            for lv, v in envelope_coverage(samples, truth, LEVELS).items():
                cover[lv].append(v)
        n = len(cover[LEVELS[0]])
        cells = "  ".join(f"{int(lv * 100)} %: {np.mean(cover[lv]):.3f}" for lv in LEVELS)
        print(f"noise {noise:g}x  n = {n} captures  coverage {cells}  "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
