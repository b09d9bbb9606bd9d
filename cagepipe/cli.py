"""`cagepipe <verb>`: the command line that Snakemake rules, users and checks call.

Every verb reports bad input as one line `cagepipe <verb>: error: <input>: <problem>` on
stderr and exits with status 2; no traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Iterator

from cagepipe.caging import cage_test
from cagepipe.cspace import Grid, offline_map
from cagepipe.errors import CagepipeError, InputFileError
from cagepipe.formation import rectangle
from cagepipe.polygon import polygon_from_json, read_polygon

EXIT_BAD_INPUT = 2

Handler = Callable[[argparse.Namespace], int]


def _pair(text: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected two numbers 'A,B', got {text!r}") from None
    return a, b


def _triple(text: str) -> tuple[int, int, int]:
    try:
        a, b, c = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected three integers 'NX,NY,NTH', got {text!r}"
        ) from None
    return a, b, c


def add_grid_arguments(parser: argparse.ArgumentParser) -> None:
    """C-space options shared by every verb that runs the caging test."""
    parser.add_argument(
        "--grid",
        type=_triple,
        default=(150, 150, 144),
        metavar="NX,NY,NTH",
        help="C-space boxes along x, y, θ (default 150,150,144)",
    )
    parser.add_argument(
        "--extent",
        type=float,
        default=100.0,
        metavar="L",
        help="x and y range [-L, L] in mm (default 100)",
    )
    parser.add_argument(
        "--nb",
        type=int,
        default=25,
        metavar="N",
        help="caged when the largest region has more than N boxes (default 25)",
    )
    parser.add_argument(
        "--certified",
        action="store_true",
        help="mark a box only when all of it collides (sound 'caged' verdicts)",
    )


def grid_from_args(args: argparse.Namespace) -> Grid:
    """The Grid named by --grid and --extent."""
    nx, ny, nth = args.grid
    return Grid(nx, ny, nth, args.extent)


def _iter_polygon_lines(path: str) -> Iterator[tuple[object, dict | None, str | None]]:
    """(id, decoded object or None, error or None) for each non-blank line of a JSONL file."""
    try:
        handle = open(path)  # noqa: SIM115 - streamed line by line below
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read ({exc.strerror})") from None
    with handle:
        for number, line in enumerate(handle, start=1):
            if not line.strip():
                continue
            try:
                obj = json.loads(line)
            except json.JSONDecodeError as exc:
                yield f"line {number}", None, f"{path}:{number}: not valid JSON ({exc.msg})"
                continue
            ident = obj.get("id", f"line {number}") if isinstance(obj, dict) else f"line {number}"
            yield ident, obj, None


def run_cage(args: argparse.Namespace) -> int:
    """`cagepipe cage`: one verdict for --polygon, or one per line for --polygons."""
    grid = grid_from_args(args)
    w, h = args.formation
    omap = offline_map(rectangle(w, h, args.finger_radius), grid)
    if args.polygon:
        result = cage_test(read_polygon(args.polygon), omap, n_b=args.nb, certified=args.certified)
        print(json.dumps(result.to_json()))
        return 0
    failures = 0
    for ident, obj, error in _iter_polygon_lines(args.polygons):
        if error is None:
            try:
                polygon = polygon_from_json(obj, source=f"{args.polygons} id {ident}")
                result = cage_test(polygon, omap, n_b=args.nb, certified=args.certified)
                print(json.dumps({"id": ident, **result.to_json()}), flush=True)
                continue
            except CagepipeError as exc:
                error = str(exc)
        failures += 1
        print(json.dumps({"id": ident, "error": error}), flush=True)
    return 1 if failures else 0


def _add_cage(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("cage", help="caging test of a polygon by a four-finger formation")
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--polygon", metavar="P.json", help='{"vertices": [[x, y], ...]} in mm')
    source.add_argument(
        "--polygons",
        metavar="FILE.jsonl",
        help='one {"id": ..., "vertices": ...} per line; one verdict per line',
    )
    p.add_argument(
        "--formation",
        type=_pair,
        required=True,
        metavar="W,H",
        help="inter-finger distances w (x) and h (y) in mm",
    )
    p.add_argument(
        "--finger-radius",
        type=float,
        default=0.0,
        metavar="R",
        help="finger radius r_f in mm (default 0: point fingers)",
    )
    add_grid_arguments(p)
    p.set_defaults(handler=run_cage)


def build_parser() -> argparse.ArgumentParser:
    """The `cagepipe` parser with every verb."""
    parser = argparse.ArgumentParser(prog="cagepipe", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="verb", required=True, metavar="VERB")
    _add_cage(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except CagepipeError as exc:
        print(f"cagepipe {args.verb}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
