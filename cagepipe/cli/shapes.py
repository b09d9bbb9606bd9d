"""`cagepipe shapes random|mpeg7|fetch|gallery`: the shape sets."""

from __future__ import annotations

import argparse
import json
import sys
import warnings

from cagepipe import shapes, viz
from cagepipe.cli.args import add_options_argument, seed
from cagepipe.options import from_section, section_from_json
from cagepipe.shapes.options import ShapesOptions


def run_shapes(args: argparse.Namespace) -> int:
    """`cagepipe shapes random|mpeg7|fetch|gallery`: make, fetch or draw a shape set."""
    if args.source == "fetch":
        folder = shapes.download_mpeg7(args.url, args.out, sha256=args.sha256)
        print(f"{folder}: {shapes.MPEG7_FILES} MPEG-7 GIFs unpacked and checked")
        return 0
    if args.source == "gallery":
        shape_set = shapes.read_shape_set(args.shapes)
        with viz.recording(args.out, f"shapes-{shape_set.name}", viz.shapes_blueprint()) as rec:
            viz.log_shape_gallery(rec, shape_set)
        return 0
    options = shapes_options(args)
    if args.source == "random":
        seed = options.seed_of(args.group) if args.seed is None else args.seed
        shape_set = shapes.random_set(
            args.group, options.random_shapes, seed=seed, diameter_mm=options.diameter_mm
        )
    else:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            shape_set = shapes.mpeg7_set(
                args.dir,
                sample=None if options.mpeg7_all else options.mpeg7_shapes,
                seed=options.mpeg7_seed,
                diameter_mm=options.diameter_mm,
                tolerance_mm=options.mpeg7_tolerance_mm,
                border=options.mpeg7_border,
            )
        for w in caught:
            print(f"cagepipe shapes mpeg7: warning: {w.message}", file=sys.stderr)
    shapes.write_shape_set(shape_set, args.out)
    summary = {k: v for k, v in shape_set.metadata.items() if k != "skipped"}
    print(json.dumps({"set": shape_set.name, "n_shapes": len(shape_set.shapes), **summary}))
    return 0


def shapes_options(args: argparse.Namespace) -> ShapesOptions:
    """ShapesOptions of config section ``shapes`` (from ``--options``) with the flags on top."""
    section = section_from_json(args.options, name="shapes")
    if args.source == "random":
        return from_section(
            ShapesOptions, section, name="shapes", random_shapes=args.n, diameter_mm=args.diameter
        )
    return from_section(
        ShapesOptions,
        section,
        name="shapes",
        mpeg7_shapes=args.n,
        mpeg7_all=args.all,
        mpeg7_seed=args.seed,
        mpeg7_tolerance_mm=args.tolerance,
        mpeg7_border=args.border,
        diameter_mm=args.diameter,
    )


def _add_shapes(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("shapes", help="shape sets: Alg. 1 random shapes, MPEG-7 silhouettes")
    kinds = p.add_subparsers(dest="source", required=True, metavar="SOURCE")
    rnd = kinds.add_parser("random", help="random shapes of generator group a, b or c (Alg. 1)")
    rnd.add_argument("--group", required=True, choices=sorted(shapes.GROUPS))
    d = ShapesOptions()
    rnd.add_argument(
        "--n", type=int, default=None, help=f"number of shapes (default {d.random_shapes})"
    )
    rnd.add_argument(
        "--seed", type=seed, default=None, help="seed (default: shapes.random_seeds of the group)"
    )
    mp7 = kinds.add_parser("mpeg7", help="MPEG-7 CE-Shape-1 silhouettes as polygons")
    mp7.add_argument("--dir", required=True, metavar="D", help="folder of the 1400 GIFs")
    mp7.add_argument("--all", action="store_true", default=None, help="take all imported shapes")
    mp7.add_argument(
        "--n", type=int, default=None, help=f"class-stratified sample size ({d.mpeg7_shapes})"
    )
    mp7.add_argument(
        "--seed", type=seed, default=None, help=f"seed of the sample (default {d.mpeg7_seed})"
    )
    mp7.add_argument(
        "--tolerance",
        type=float,
        default=None,
        metavar="MM",
        help=f"simplification tolerance after scaling (default {d.mpeg7_tolerance_mm:g} mm)",
    )
    mp7.add_argument(
        "--border",
        choices=shapes.BORDER_RULES,
        default=None,
        help="silhouettes touching the image frame: import (pad, default) or skip",
    )
    for q in (rnd, mp7):
        add_options_argument(q)
        q.add_argument(
            "--diameter",
            type=float,
            default=None,
            metavar="D",
            help=f"background circle diameter in mm (default {d.diameter_mm:g})",
        )
        q.add_argument("--out", required=True, metavar="F.parquet", help="also writes F.jsonl")
    fetch = kinds.add_parser("fetch", help="download, check and unpack the MPEG-7 archive")
    fetch.add_argument("--url", required=True)
    fetch.add_argument("--sha256", default=None, help="expected SHA-256 of the archive")
    fetch.add_argument("--out", required=True, metavar="DIR")
    gallery = kinds.add_parser("gallery", help="Rerun gallery of a shape set")
    gallery.add_argument("--shapes", required=True, metavar="F.parquet")
    gallery.add_argument("--out", required=True, metavar="R.rrd")
    p.set_defaults(handler=run_shapes)
