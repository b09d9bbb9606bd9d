"""`cagepipe plan`: a grasp plan by caging with the one-actuator hand."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from cagepipe import viz
from cagepipe.cli.args import (
    add_certify_arguments,
    add_hand_arguments,
    certify_options,
    grid_options,
    plan_options,
)
from cagepipe.errors import ConfigError
from cagepipe.grasp import maps as cspace_maps
from cagepipe.grasp import plan


def run_plan(args: argparse.Namespace) -> int:
    """`cagepipe plan`: a grasp plan by caging, checked against the plan schema."""
    polygon = plan.read_object(args.polygon)
    options = plan_options(args)
    if args.robust is not None:
        return _run_robust(args, polygon, options)
    if args.cspace:  # the maps carry the hand, grid, n_b and rule they were made with
        maps = cspace_maps.read_cspace(args.cspace)
        _check_against_maps(args, options, maps)
        hand, grid, n_b, certified = maps.hand, maps.grid, maps.n_b, maps.certified
        supersample = maps.supersample
    else:
        grid_opts = grid_options(args)
        maps, hand, grid, n_b = None, options.hand, grid_opts.grid, grid_opts.n_b_boxes
        certified, supersample = options.certified, grid_opts.supersample
    result = plan.plan_grasp(
        polygon,
        hand,
        grid=grid,
        width_step_mm=options.width_step_mm,
        n_b=n_b,
        certified=certified,
        maps=maps,
        supersample=supersample,
        certify=certify_options(args).refinement if options.certify else None,
    )
    certified = result
    if args.chance is not None:
        result = _chance(args, polygon, certified, options)
    content = plan.write_plan(args.out, result)
    if args.rerun:
        item = args.item or Path(args.polygon).stem
        with viz.recording(args.rerun, item, viz.plan_blueprint()) as rec:
            viz.log_plan(rec, certified)
    print(json.dumps({k: content[k] for k in ("verdict", "reason", "pregrasp", "elapsed_ms")}))
    return 0


# flags whose value --cspace maps carry (argparse dest -> flag)
_MAP_FLAGS = {
    "fixed_distance": "--fixed-distance",
    "width_range": "--width-range",
    "finger_radius": "--finger-radius",
    "square": "--square",
    "grid": "--grid",
    "extent": "--extent",
    "nb": "--nb",
    "certified": "--certified",
}


def _check_against_maps(args: argparse.Namespace, options, maps) -> None:
    """Refuse what --cspace maps make redundant or contradict.

    A flag of the hand, grid, n_b or rule is redundant (the maps' value is used) and refused
    with both values; config sections (--options) that describe other maps than these are a
    conflict naming both values (remake the maps, or fix the config).
    """
    hand, grid, g = maps.hand, maps.grid, grid_options(args)
    made = {
        "fixed_distance": hand.fixed_distance_mm,
        "width_range": (hand.width_min_mm, hand.width_max_mm),
        "finger_radius": hand.finger_radius_mm,
        "square": hand.square,
        "grid": (grid.nx, grid.ny, grid.ntheta),
        "extent": grid.extent_mm,
        "nb": maps.n_b,
        "certified": maps.certified,
    }
    for dest, flag in _MAP_FLAGS.items():
        value = getattr(args, dest)
        if value is not None:
            raise ConfigError(
                f"{flag} {_shown(value)}: redundant with --cspace {args.cspace}, whose maps "
                f"were made with {_shown(made[dest])}; drop the flag (the maps' value is used)"
            )
    asked = {
        "hand.fixed_distance_mm": (options.hand.fixed_distance_mm, hand.fixed_distance_mm),
        "hand.width_min_mm": (options.hand.width_min_mm, hand.width_min_mm),
        "hand.width_max_mm": (options.hand.width_max_mm, hand.width_max_mm),
        "hand.finger_radius_mm": (options.hand.finger_radius_mm, hand.finger_radius_mm),
        "plan.square": (options.hand.square, hand.square),
        "plan.certified": (options.certified, maps.certified),
        "grid.nx_boxes": (g.nx_boxes, grid.nx),
        "grid.ny_boxes": (g.ny_boxes, grid.ny),
        "grid.ntheta_boxes": (g.ntheta_boxes, grid.ntheta),
        "grid.extent_mm": (g.extent_mm, grid.extent_mm),
        "grid.n_b_boxes": (g.n_b_boxes, maps.n_b),
        "grid.supersample": (g.supersample, maps.supersample),
    }
    for key, (config, file) in asked.items():
        if not math.isclose(config, file, rel_tol=1e-9, abs_tol=1e-9):
            raise ConfigError(
                f"{key} = {_shown(config)} contradicts --cspace {args.cspace}, made with "
                f"{_shown(file)}; remake the maps or fix the config"
            )


def _shown(value: object) -> str:
    if isinstance(value, tuple):
        return ",".join(_shown(v) for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def _chance(args: argparse.Namespace, polygon, certified, options):
    """`plan --chance [MM]`: the certified plan with the chance plan on top (`grasp.chance`)."""
    from cagepipe.errors import PlanError
    from cagepipe.files import read_json
    from cagepipe.grasp.chance import plan_chance
    from cagepipe.grasp.chance_file import ChancePlanFile, certified_pregrasps, error_model
    from cagepipe.physics.pick import PhysicsSettings

    try:
        bound = None if args.chance == "file" else float(args.chance)
    except ValueError:
        raise PlanError(f"--chance takes a bound in mm, got {args.chance!r}") from None
    model = error_model(args.polygon, bound)
    height = (read_json(args.polygon).get("pose") or {}).get("height_mm")
    height = height or PhysicsSettings().object_height_mm
    chance = plan_chance(polygon, certified.maps.hand, **model, options=options.chance,
                         certified_pregrasps=certified_pregrasps(certified),
                         physics=PhysicsSettings(object_height_mm=float(height)))  # fmt: skip
    return ChancePlanFile(certified, chance)


def _run_robust(args: argparse.Namespace, polygon, options) -> int:
    """`plan --robust [MM]`: a plan certified over ±MM (default: the polygon file's bound)."""
    from cagepipe.errors import PlanError
    from cagepipe.files import read_json
    from cagepipe.grasp.plan_file import write_plan
    from cagepipe.grasp.robust import plan_robust

    if args.cspace:
        raise PlanError("--robust plans on the eroded polygon's own maps; drop --cspace")
    if args.robust == "file":
        quality = read_json(args.polygon).get("quality") or {}
        bound = quality.get("error_bound_mm")
        if bound is None:
            raise PlanError(
                f"{args.polygon}: no error_bound_mm in its quality block (a perceived polygon "
                f"of two or more frames has one); give the bound: --robust MM"
            )
    else:
        try:
            bound = float(args.robust)
        except ValueError:
            raise PlanError(f"--robust takes a bound in mm, got {args.robust!r}") from None
    grid_opts = grid_options(args)
    result = plan_robust(
        polygon,
        options.hand,
        float(bound),
        grid=grid_opts.grid,
        width_step_mm=options.width_step_mm,
        n_b=grid_opts.n_b_boxes,
    )
    content = write_plan(args.out, result)
    print(json.dumps({k: content[k] for k in ("verdict", "reason", "pregrasp", "robust")}))
    return 0


def _add_plan(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="grasp plan by caging with the one-actuator hand")
    p.add_argument(
        "--polygon",
        required=True,
        metavar="P.json",
        help='object polygon, table frame, mm: {"vertices": ...} or a perceived polygon file',
    )
    p.add_argument(
        "--cspace",
        default=None,
        metavar="MAPS.npz",
        help="C-space maps from `cagepipe cspace` (default: computed here)",
    )
    p.add_argument(
        "--robust",
        nargs="?",
        const="file",
        default=None,
        metavar="MM",
        help="certify the cage for every outline within ±MM of the polygon (default MM: the "
        "perceived polygon's error_bound_mm)",
    )
    p.add_argument(
        "--chance",
        nargs="?",
        const="file",
        default=None,
        metavar="MM",
        help="plan the pre-grasp with the best estimated success over outline samples of "
        "perception's error (bound MM; default: the perceived polygon file's error model); "
        "accepted when its 95 %% interval's lower end is >= plan.min_success",
    )
    p.add_argument("--out", required=True, metavar="PLAN.json")
    p.add_argument(
        "--certify",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="plan only proven cages (refined-grid certification), the largest certified margin"
        " (default: on; --no-certify plans on the coarse certified check)",
    )
    add_certify_arguments(p)
    p.add_argument("--rerun", default=None, metavar="R.rrd", help="write a Rerun log here")
    p.add_argument("--item", default=None, help="recording id (default: the polygon file stem)")
    add_hand_arguments(p)
    p.set_defaults(handler=run_plan)
