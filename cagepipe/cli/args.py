"""Argument types and option groups shared by several verbs."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from cagepipe.caging.certify.options import CertifyOptions
from cagepipe.geometry.formation import Hand
from cagepipe.grasp.options import PlanOptions
from cagepipe.options import SEED_MAX, GridOptions, from_section, section_from_json


def number(
    lo: float | None = None,
    hi: float | None = None,
    *,
    integral: bool = False,
    lo_open: bool = False,
    unit: str = "",
) -> Callable[[str], float]:
    """An argparse type: a finite number (an integer if `integral`) in [lo, hi] (lo excluded
    if `lo_open`); a value outside is a usage error naming the flag and the range."""
    if lo is not None and hi is not None and not lo_open:
        bounds = f"{lo:g}..{hi:.0f}" if integral else f"{lo:g}..{hi:g}"
    else:
        parts = [] if lo is None else [f"{'>' if lo_open else '>='} {lo:g}"]
        bounds = " and ".join(parts + ([] if hi is None else [f"<= {hi:g}"]))
    valid = f"{'an integer' if integral else 'a finite number'} {bounds} {unit}".strip()

    def parse(text: str) -> float:
        try:
            value = int(text) if integral else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {valid}") from None
        ok = integral or math.isfinite(value)
        ok = ok and (lo is None or (value > lo if lo_open else value >= lo))
        ok = ok and (hi is None or value <= hi)
        if not ok:
            shown = text if len(text) <= 24 else f"{text[:20]}... ({len(text)} characters)"
            raise argparse.ArgumentTypeError(f"{shown} is out of range; valid: {valid}")
        return value

    return parse


seed = number(0, SEED_MAX, integral=True)
"""An argparse type: a seed, 0..2³² − 1."""

COUNT_MAX = 10**9
"""Largest count a flag takes (shapes, samples, chunks, frames): beyond it, a typo."""

COUNT = number(0, COUNT_MAX, integral=True)
"""An argparse type: a count or index, 0..10⁹."""

POSITIVE = number(1, COUNT_MAX, integral=True)
"""An argparse type: a count of at least one, 1..10⁹."""


LENGTH_MAX_MM = 1e6
"""Longest length a formation flag takes (1 km): beyond it, finger offsets on the C-space
lattice overflow its integers."""


def positive_pair(text: str) -> tuple[float, float]:
    """'A,B' of two lengths in (0, `LENGTH_MAX_MM`] (a formation's w and h, mm)."""
    a, b = pair(text)
    if not all(0 < v <= LENGTH_MAX_MM for v in (a, b)):  # also refuses NaN
        raise argparse.ArgumentTypeError(
            f"{text} is out of range; valid: w,h > 0 and <= {LENGTH_MAX_MM:g} mm"
        )
    return a, b


def pair(text: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected two numbers 'A,B', got {text!r}") from None
    return a, b


def triple(text: str) -> tuple[int, int, int]:
    try:
        a, b, c = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected three integers 'NX,NY,NTH', got {text!r}"
        ) from None
    return a, b, c


def add_options_argument(parser: argparse.ArgumentParser) -> None:
    """``--options``: the stage's config sections as one JSON object (what a rule hands over)."""
    parser.add_argument(
        "--options",
        default=None,
        metavar="JSON",
        help='config sections as JSON, e.g. \'{"grid": {...}, "plan": {...}}\'; flags override',
    )


def add_certify_arguments(parser: argparse.ArgumentParser) -> None:
    """``--delta-mm``: the certification tolerance (overrides ``certify.delta_mm``)."""
    parser.add_argument(
        "--delta-mm",
        type=float,
        default=None,
        metavar="MM",
        help="certification tolerance δ: cages hold with fingers thinner by δ, what is neither "
        "a cage nor an exact escape is marginal, e.g. 0.05 (default: config certify.delta_mm; "
        "none: no tolerance)",
    )


def certify_options(args: argparse.Namespace) -> CertifyOptions:
    """CertifyOptions of config section ``certify`` (from ``--options``), ``--delta-mm`` on top."""
    return from_section(
        CertifyOptions,
        section_from_json(args.options, name="certify"),
        name="certify",
        delta_mm=getattr(args, "delta_mm", None),
    )


def add_grid_arguments(parser: argparse.ArgumentParser) -> None:
    """C-space options shared by every verb that runs the caging test (override ``grid``)."""
    d = GridOptions()
    add_options_argument(parser)
    parser.add_argument(
        "--grid",
        type=triple,
        default=None,
        metavar="NX,NY,NTH",
        help=f"C-space boxes along x, y, θ (default {d.nx_boxes},{d.ny_boxes},{d.ntheta_boxes})",
    )
    parser.add_argument(
        "--extent",
        type=float,
        default=None,
        metavar="L",
        help=f"x and y range [-L, L] in mm (default {d.extent_mm:g})",
    )
    parser.add_argument(
        "--nb",
        type=int,
        default=None,
        metavar="N",
        help=f"caged when the largest region has more than N boxes (default {d.n_b_boxes})",
    )
    parser.add_argument(
        "--certified",
        action="store_true",
        default=None,
        help="mark a box only when all of it collides (sound 'caged' verdicts)",
    )


def grid_options(args: argparse.Namespace, section: dict | None = None) -> GridOptions:
    """GridOptions of config section ``grid`` (`section`, else from ``--options``), with
    --grid, --extent and --nb on top."""
    if section is None:
        section = section_from_json(args.options, name="grid")
    nx, ny, nth = args.grid if args.grid is not None else (None, None, None)
    return from_section(
        GridOptions,
        section,
        name="grid",
        nx_boxes=nx,
        ny_boxes=ny,
        ntheta_boxes=nth,
        extent_mm=args.extent,
        n_b_boxes=args.nb,
    )


def triple_float(text: str) -> tuple[float, float, float]:
    try:
        a, b, c = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'X,Y,THETA', got {text!r}") from None
    if not all(math.isfinite(v) for v in (a, b, c)):
        raise argparse.ArgumentTypeError(f"{text} is out of range; valid: three finite numbers")
    return a, b, c


def numbers(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers 'A,B,...', got {text!r}") from None


def add_hand_arguments(parser: argparse.ArgumentParser) -> None:
    """The hand of `cagepipe cspace` and `cagepipe plan` (override sections ``hand`` and
    ``plan``)."""
    d, h = PlanOptions(), Hand()
    parser.add_argument(
        "--fixed-distance",
        type=float,
        default=None,
        metavar="H",
        help=f"fixed inter-finger distance h along y in mm (default {h.fixed_distance_mm:g})",
    )
    parser.add_argument(
        "--width-range",
        type=pair,
        default=None,
        metavar="MIN,MAX",
        help="actuated inter-finger distance w along x in mm "
        f"(default {h.width_min_mm:g},{h.width_max_mm:g})",
    )
    parser.add_argument(
        "--finger-radius",
        type=float,
        default=None,
        metavar="R",
        help=f"finger radius r_f in mm (default {h.finger_radius_mm:g}, an assumption)",
    )
    parser.add_argument(
        "--square", action="store_true", default=None, help="the Fig. 1(d) hand: w = h"
    )
    parser.add_argument(
        "--width-step",
        type=float,
        default=None,
        metavar="MM",
        help="step of the open widths planned over and closed through "
        f"(default {d.width_step_mm:g})",
    )
    add_grid_arguments(parser)


def hand_options(args: argparse.Namespace) -> Hand:
    """The hand of config section ``hand`` (from ``--options``) with the hand flags on top."""
    w_min, w_max = args.width_range if args.width_range is not None else (None, None)
    return from_section(
        Hand,
        section_from_json(args.options, name="hand"),
        name="hand",
        fixed_distance_mm=args.fixed_distance,
        width_min_mm=w_min,
        width_max_mm=w_max,
        finger_radius_mm=args.finger_radius,
    )


def plan_options(args: argparse.Namespace) -> PlanOptions:
    """PlanOptions of config sections ``hand`` and ``plan`` (from ``--options``) with the hand
    and plan flags on top."""
    return from_section(
        PlanOptions,
        section_from_json(args.options, name="plan"),
        name="plan",
        hand=hand_options(args),
        square=args.square,
        width_step_mm=args.width_step,
        certified=args.certified,
        certify=getattr(args, "certify", None),
    )
