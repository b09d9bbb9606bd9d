"""Physics replay of every committed recording: is the planned caging grasp picked up?

    .venv/bin/python benchmarks/physics_captures.py [--recordings recordings] [--out DIR]

Each recording is perceived and planned as the pipeline does (`cagepipe perceive`, `cagepipe
plan`), then replayed with the mujoco driver twice: on the perceived outline (what the planner
saw) and on the true outline from the capture's ground truth, at the true height. Prints one
row per recording (plan verdict, then the physics outcome and the object's motion in the hand
for both outlines) and the counts.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

from cagepipe.arm.replay import read_plan, replay
from cagepipe.arm.replay_settings import ReplaySettings
from cagepipe.cli import main as cli
from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing.capture_reader import read_capture


def outcome_text(physics: dict) -> str:
    if physics["failure"] is not None:
        return physics["failure"]
    return f"held (moved {physics['moved_in_hand_mm']:.1f} mm, slip {physics['slip_mm']:.2f})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recordings", type=Path, default=Path("recordings"))
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="physics_captures_"))
    counts: dict[str, int] = {}
    for capture in sorted(args.recordings.glob("*.mcap")):
        name = capture.stem
        polygon, plan_path = out / f"{name}_polygon.json", out / f"{name}_plan.json"
        cli(["perceive", "--capture", str(capture), "--out", str(polygon)])
        if not polygon.is_file() or cli(["plan", "--polygon", str(polygon),
                                         "--out", str(plan_path)]) != 0:  # fmt: skip
            print(f"{name:16s} no plan")
            continue
        plan = read_plan(plan_path)
        if plan["verdict"] != "planned":
            print(f"{name:16s} rejected: {plan['reason'][:70]}")
            counts["rejected"] = counts.get("rejected", 0) + 1
            continue
        truth = read_capture(capture).truth
        settings = ReplaySettings()
        seen = replay(plan_path, "mujoco", out / name / "perceived", settings,
                      capture_polygon=polygon).report  # fmt: skip
        at_height = dataclasses.replace(
            settings, physics=dataclasses.replace(settings.physics,
                                                  object_height_mm=truth.height_mm)
        )  # fmt: skip
        real = replay(plan_path, "mujoco", out / name / "true", at_height,
                      capture_polygon=polygon,
                      object_polygon_base=Polygon(truth.polygon_table_mm)).report  # fmt: skip
        for key, report in (("perceived", seen), ("true", real)):
            kind = (report["physics"]["failure"] or "held") if "physics" in report else "not run"
            counts[f"{key}: {kind}"] = counts.get(f"{key}: {kind}", 0) + 1
        print(f"{name:16s} perceived: {outcome_text(seen['physics']):34s} "
              f"true: {outcome_text(real['physics'])}")  # fmt: skip
    print("counts:", dict(sorted(counts.items())))
    print(f"files under {out}")


if __name__ == "__main__":
    main()
