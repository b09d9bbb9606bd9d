"""`cagepipe replay`: a plan onto a Katana driver."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from cagepipe import viz
from cagepipe.arm.animation import animation
from cagepipe.arm.drivers import DRIVER_NAMES
from cagepipe.arm.joint_limits import JOINT_NAMES
from cagepipe.arm.options import ReplayOptions
from cagepipe.arm.replay import replay
from cagepipe.arm.urdf import UrdfArm
from cagepipe.cli.args import add_options_argument, triple_float
from cagepipe.errors import PhysicsError, PlanError
from cagepipe.files import current_output_set
from cagepipe.geometry.polygon import Polygon, read_polygon
from cagepipe.grasp.plan_file import read_plan
from cagepipe.options import from_section, section_from_json
from cagepipe.sensing.capture_reader import read_capture


def physics_pairs(text: str) -> dict[str, str]:
    """`KEY=VALUE,KEY=VALUE` → dict (values checked by PhysicsSettings.from_mapping)."""
    pairs = {}
    for item in filter(None, text.split(",")):
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {item!r}")
        pairs[key.strip()] = value.strip()
    return pairs


REPLAY_FILES = (
    "report.json",
    "joint_states.parquet",
    "trajectory.mcap",
    "trajectory.bag",
    "physics_states.parquet",
)
"""Every file a replay may leave in DIR: a new run removes the ones it did not write."""


def run_replay(args: argparse.Namespace) -> int:
    """`cagepipe replay`: one plan on the Katana through a driver; DIR/report.json."""
    outputs = current_output_set()
    if outputs is not None:
        outputs.own_folder(args.out, REPLAY_FILES)
    options = replay_options(args)
    settings = options.settings()
    for flag, value in (("--object", args.object), ("--truth", args.truth)):
        if value and args.driver != "mujoco":
            raise PhysicsError(f"{flag} is for the mujoco driver, not {args.driver!r}")
    if args.object and args.truth:
        raise PhysicsError(
            f"--object {args.object} and --truth {args.truth} both give the true object; give one"
        )
    if args.polygon and "frames" in (plan := read_plan(args.plan)):
        T = plan["frames"]["T_base_table"]
        raise PlanError(
            f"--polygon {args.polygon}: redundant with {args.plan}'s frames.T_base_table "
            f"(table origin at {T[0][3]:g}, {T[1][3]:g} mm), which places the plan; drop "
            "--polygon"
        )
    truth = read_polygon(args.object) if args.object else None
    truth_base = None
    if args.truth and truth is None:
        ground = read_capture(args.truth).truth  # None for a real (not simulated) capture
        if ground is not None:
            truth_base = Polygon(ground.polygon_table_mm)
            physics = dataclasses.replace(settings.physics, object_height_mm=ground.height_mm)
            settings = dataclasses.replace(settings, physics=physics)
    result = replay(args.plan, args.driver, args.out, settings, capture_polygon=args.polygon,
                    control_rate_hz=options.control_rate_hz, object_polygon=truth,
                    object_polygon_base=truth_base)  # fmt: skip
    if args.rerun:
        with viz.recording(args.rerun, Path(args.plan).stem, viz.replay_blueprint()) as rec:
            viz.log_replay_report(rec, result.report)
            if result.trajectory is not None:
                urdf = UrdfArm.load(args.urdf) if args.urdf and Path(args.urdf).is_file() else None
                plan = read_plan(args.plan)
                anim = animation(result, plan, urdf=urdf, urdf_path=args.urdf or "")
                viz.log_replay_arm(rec, anim)
                viz.log_replay_hand(rec, anim)
                viz.log_replay_object(rec, anim)
                viz.log_replay_joints(rec, anim, JOINT_NAMES)
                if getattr(result.execution, "simulation", None) is not None:
                    viz.log_physics(rec, result.execution.scene, result.execution.simulation)
    report = result.report
    keys = ("driver", "verdict", "reached", "pregrasp_error_mm", "pregrasp_error_deg")
    summary = {k: report[k] for k in keys} | {"violations": len(report["limit_violations"])}
    if "physics" in report:
        summary["physics"] = {k: report["physics"][k] for k in ("lifted", "held", "failure")}
    print(json.dumps(summary))
    if not report["reached"]:
        print(f"cagepipe replay: not reached: {report['reason']}", file=sys.stderr)
    return 0


def replay_options(args: argparse.Namespace) -> ReplayOptions:
    """ReplayOptions of config section ``replay`` (from ``--options``) with the flags on top."""
    section = section_from_json(args.options, name="replay")
    pose = {"place": args.place, "goal": args.goal}
    poses = {
        k: None if v is None else dict(zip(_POSE_KEYS, v, strict=True)) for k, v in pose.items()
    }
    physics = {**section.get("physics", {}), **args.physics} if args.physics else None
    return from_section(
        ReplayOptions,
        section,
        name="replay",
        tool_length_mm=args.tool_length,
        grasp_height_mm=args.grasp_height,
        approach_height_mm=args.approach_height,
        lift_height_mm=args.lift_height,
        velocity_scale=args.velocity_scale,
        acceleration_rad_s2=args.acceleration,
        control_rate_hz=args.control_rate,
        physics=physics,
        **poses,
    )


_POSE_KEYS = ("x_mm", "y_mm", "theta_rad")


def _add_replay(sub: argparse._SubParsersAction) -> None:
    d = ReplayOptions()
    p = sub.add_parser(
        "replay", help="replay a grasp plan on the Katana (sim, ros2 MCAP, ros1 bag, mujoco)"
    )
    p.add_argument("--plan", required=True, metavar="PLAN.json")
    p.add_argument("--driver", required=True, choices=DRIVER_NAMES)
    p.add_argument("--polygon", default=None, metavar="POLYGON.json",
                   help="the capture's polygon file: its object pose locates the plan")  # fmt: skip
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="DIR/report.json (+ joint_states.parquet | trajectory.mcap | trajectory.bag | "
        "physics_states.parquet)",
    )
    p.add_argument("--object", default=None, metavar="POLYGON.json",
                   help="mujoco: the true object outline (table frame, mm); default: the "
                   "plan's (perceived) polygon")  # fmt: skip
    p.add_argument("--truth", default=None, metavar="CAPTURE.mcap",
                   help="mujoco: a simulated capture, whose true outline and height "
                   "are the object (default: the perceived outline)")  # fmt: skip
    p.add_argument("--physics", type=physics_pairs, default=None, metavar="KEY=VALUE,...",
                   help="mujoco: physics settings (config replay.physics keys, e.g. "
                   "friction=0.5,force_limit_n=20)")  # fmt: skip
    p.add_argument(
        "--tool-length",
        type=float,
        default=None,
        metavar="MM",
        help=f"flange to finger tips (default {d.tool_length_mm:g})",
    )
    p.add_argument(
        "--grasp-height",
        type=float,
        default=None,
        metavar="MM",
        help=f"finger tips above the plate (default {d.grasp_height_mm})",
    )
    p.add_argument(
        "--approach-height",
        type=float,
        default=None,
        metavar="MM",
        help=f"above the pre-grasp (default {d.approach_height_mm})",
    )
    p.add_argument(
        "--lift-height",
        type=float,
        default=None,
        metavar="MM",
        help=f"carry height above the plate (default {d.lift_height_mm})",
    )
    p.add_argument(
        "--place",
        type=triple_float,
        default=None,
        metavar="X,Y,TH",
        help="where a shape-set object (centred at the origin) goes on the plate, "
        "arm base frame mm, mm, rad (default 250,0,0)",
    )
    p.add_argument(
        "--goal",
        type=triple_float,
        default=None,
        metavar="X,Y,TH",
        help="put-down formation pose, arm base frame (default 200,-200,0)",
    )
    p.add_argument(
        "--velocity-scale",
        type=float,
        default=None,
        help="fraction of the joint velocity limits used (default 0.5)",
    )
    p.add_argument(
        "--acceleration",
        type=float,
        default=None,
        metavar="RAD_S2",
        help="joint acceleration limit (default 1.5)",
    )
    p.add_argument(
        "--control-rate",
        type=float,
        default=None,
        metavar="HZ",
        help="sim driver control rate (default 100)",
    )
    p.add_argument(
        "--urdf",
        default=None,
        metavar="ARM.urdf",
        help="Rerun: draw the arm from this URDF if it exists",
    )
    p.add_argument("--rerun", default=None, metavar="R.rrd", help="write a Rerun log here")
    add_options_argument(p)
    p.set_defaults(handler=run_replay)
