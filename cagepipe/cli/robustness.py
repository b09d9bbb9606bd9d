"""`cagepipe robustness objects|run|summarise`: the robustness experiment."""

from __future__ import annotations

import argparse
import json
import time

from cagepipe import robustness
from cagepipe.cli.args import add_options_argument, number, numbers, pair, seed
from cagepipe.errors import ConfigError
from cagepipe.options import from_section, section_from_json
from cagepipe.shapes.shape import DIAMETER_MM
from cagepipe.stats import N_BOOT_MAX


def robustness_options(args: argparse.Namespace) -> robustness.RobustnessOptions:
    """RobustnessOptions of sections ``robustness``, ``hand`` and ``grid`` (``--options``), flags
    on top."""
    section = dict(section_from_json(args.options, name="robustness"))
    if "hand" in section:
        raise ConfigError("robustness.hand: unknown key; the hand is config section hand")
    section["hand"] = section_from_json(args.options, name="hand")
    grid = section_from_json(args.options, name="grid")
    for key, field in (("n_b_boxes", "n_b"), ("ntheta_boxes", "ntheta_boxes")):
        if key in grid:
            section[field] = grid[key]
    given = {k: v for k, v in vars(args).items() if k in _FIELDS}
    for flag, (first, second) in _PAIRS.items():
        value = given.pop(flag, None)
        if value is not None:
            given[first], given[second] = value
    if given.get("demo") is not None:
        given["demo_objects"] = [d for d in given["demo"].split(",") if d]
    given.pop("demo", None)
    if given.get("hand") is not None:
        keys = ("fixed_distance_mm", "width_min_mm", "width_max_mm", "finger_radius_mm")
        given["hand"] = dict(zip(keys, given["hand"], strict=True))
    return from_section(robustness.RobustnessOptions, section, name="robustness", **given)


def run_robustness(args: argparse.Namespace) -> int:
    """`cagepipe robustness objects|run|summarise`: the noise-robustness experiment."""
    if args.action == "summarise":
        table = robustness.summarise(args.trials, args.out_dir, n_boot=args.n_boot,
                                     min_success=args.min_success)  # fmt: skip
        print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
        return 0
    options = robustness_options(args)
    if args.action == "objects":
        objects = robustness.object_set(
            demo=options.demo_objects,
            random_per_group=options.random_per_group,
            random_seed=options.random_seed,
            n_mpeg7=options.mpeg7_shapes,
            mpeg7_dir=args.mpeg7_dir,
            mpeg7_seed=options.mpeg7_seed,
            diameter_mm=args.diameter,
        )
        robustness.write_objects(args.out, objects)
        print(json.dumps({"objects": [o.id for o in objects]}))
        return 0
    t0 = time.perf_counter()
    obj, trials, failures = robustness.run_object_file(
        args.objects, args.object, options, options.grid
    )
    robustness.write_trials(args.out, trials)
    if args.rerun:
        from cagepipe.viz.robustness import record_failures

        record_failures(args.rerun, obj.id, failures, limit=options.max_failure_logs)
    summary = {
        "object": obj.id,
        "trials": len(trials),
        "failures": len(failures),
        "elapsed_s": round(time.perf_counter() - t0, 1),
        "success_rate": robustness.success_by_level(trials),
        "options": robustness.options_json(options),
    }
    print(json.dumps(summary))
    return 0


# flags that override one field (argparse dest -> field), and the two-number flags
_FIELDS = {
    "captures", "noise_levels", "control_error", "pose_jitter_mm", "n_frames", "width_step_mm",
    "hand", "friction", "approach_margin_mm", "antipodal_steps", "seed", "max_failure_logs",
    "grid_boxes_xy", "grid_extent_mm", "n_b", "demo", "random_per_group", "random_seed",
    "mpeg7_shapes", "mpeg7_seed", "pose_errors_mm", "combined_level",
}  # fmt: skip
_PAIRS = {
    "control_error": ("control_xy_mm", "control_theta_deg"),
    "antipodal_steps": ("antipodal_theta_step_deg", "antipodal_offset_step_mm"),
}


def _add_robustness(sub: argparse._SubParsersAction) -> None:
    d = robustness.RobustnessOptions()
    p = sub.add_parser("robustness", help="grasp robustness under SR4000 noise")
    actions = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    obj = actions.add_parser("objects", help="the seeded object mix, as JSON")
    demo = ",".join(d.demo_objects)
    add_options_argument(obj)
    obj.add_argument("--demo", default=None, help=f"demo objects (default {demo})")
    obj.add_argument(
        "--random-per-group",
        type=int,
        default=None,
        metavar="N",
        help=f"per group a, b, c ({d.random_per_group})",
    )
    obj.add_argument("--random-seed", type=seed, default=None, metavar="S")
    obj.add_argument(
        "--mpeg7",
        dest="mpeg7_shapes",
        type=int,
        default=None,
        metavar="N",
        help=f"one per class ({d.mpeg7_shapes})",
    )
    obj.add_argument("--mpeg7-dir", default=None, metavar="D", help="folder of the MPEG-7 GIFs")
    obj.add_argument("--mpeg7-seed", type=seed, default=None, metavar="S")
    obj.add_argument(
        "--diameter",
        type=number(0, lo_open=True, unit="mm"),
        default=DIAMETER_MM,
        metavar="MM",
        help=f"shapes' circle ({DIAMETER_MM:g})",
    )
    obj.add_argument("--out", required=True, metavar="OBJECTS.json")
    run = actions.add_parser("run", help="every trial of one object -> trial table (parquet)")
    add_options_argument(run)
    run.add_argument("--objects", required=True, metavar="OBJECTS.json")
    run.add_argument("--object", required=True, metavar="ID", help="object id in OBJECTS.json")
    h = d.hand
    flags = [
        ("--captures", "captures", int, d.captures, "N", "captures (object poses) per object"),
        (
            "--noise-levels",
            "noise_levels",
            numbers,
            d.noise_levels,
            "A,B,..",
            "SR4000 noise scales of the shape condition",
        ),
        (
            "--control-error",
            "control_error",
            pair,
            (d.control_xy_mm, d.control_theta_deg),
            "MM,DEG",
            "uniform control error bounds of the combined condition",
        ),
        (
            "--pose-jitter",
            "pose_jitter_mm",
            float,
            d.pose_jitter_mm,
            "MM",
            "object centre within ±MM of (300, 0)",
        ),
        ("--frames", "n_frames", int, d.n_frames, "N", "frames per capture"),
        (
            "--pose-errors",
            "pose_errors_mm",
            numbers,
            d.pose_errors_mm,
            "E,..",
            "rigid pose errors of the pose condition (mm and degrees)",
        ),
        (
            "--combined-level",
            "combined_level",
            float,
            d.combined_level,
            "S",
            "noise scale of the combined condition",
        ),
        (
            "--width-step",
            "width_step_mm",
            float,
            d.width_step_mm,
            "MM",
            "step of the caging hand's widths",
        ),
        (
            "--hand",
            "hand",
            numbers,
            (h.fixed_distance_mm, h.width_min_mm, h.width_max_mm, h.finger_radius_mm),
            "H,WMIN,WMAX,RF",
            "the one-actuator hand",
        ),
        (
            "--friction",
            "friction",
            float,
            d.friction,
            "MU",
            "friction coefficient of the antipodal baseline",
        ),
        (
            "--approach-margin",
            "approach_margin_mm",
            float,
            d.approach_margin_mm,
            "MM",
            "jaw clearance beyond the contacts",
        ),
        (
            "--antipodal-steps",
            "antipodal_steps",
            pair,
            (d.antipodal_theta_step_deg, d.antipodal_offset_step_mm),
            "DEG,MM",
            "antipodal closing-line search",
        ),
        ("--seed", "seed", seed, d.seed, "S", "seed of poses, control errors and captures"),
        (
            "--max-failure-logs",
            "max_failure_logs",
            int,
            d.max_failure_logs,
            "N",
            "failed trials logged to Rerun",
        ),
        ("--grid-xy", "grid_boxes_xy", int, d.grid_boxes_xy, "N", "C-space boxes along x and y"),
        (
            "--extent",
            "grid_extent_mm",
            float,
            d.grid_extent_mm,
            "L",
            "C-space x and y range [-L, L] in mm",
        ),
        ("--nb", "n_b", int, d.n_b, "N", "caged when the largest region has more than N boxes"),
    ]
    for flag, dest, kind, default, metavar, text in flags:
        shown = ",".join(f"{v:g}" for v in default) if isinstance(default, tuple) else default
        run.add_argument(
            flag,
            dest=dest,
            type=kind,
            default=None,
            metavar=metavar,
            help=f"{text} (default {shown})",
        )
    run.add_argument("--out", required=True, metavar="TRIALS.parquet")
    run.add_argument("--rerun", default=None, metavar="R.rrd", help="log the failed trials here")
    summ = actions.add_parser("summarise", help="rates, claims rows and plot from trial tables")
    summ.add_argument("--trials", nargs="+", required=True, metavar="TRIALS.parquet")
    summ.add_argument("--out-dir", required=True, metavar="DIR")
    summ.add_argument(
        "--n-boot",
        type=number(100, N_BOOT_MAX, integral=True),
        default=2000,
        metavar="N",
        help="bootstrap resamples (2000)",
    )
    summ.add_argument(
        "--min-success",
        type=number(0, 1),
        default=0.9,
        metavar="P",
        help="the run's caging_chance acceptance level, for check_levels.csv (0.9)",
    )
    p.set_defaults(handler=run_robustness)
