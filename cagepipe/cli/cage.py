"""`cagepipe cage`: the caging test of one polygon or a JSONL batch."""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterator

from cagepipe.caging.certify import certify_verdict
from cagepipe.caging.cspace import offline_map
from cagepipe.caging.regions import cage_test
from cagepipe.cli.args import (
    add_certify_arguments,
    add_grid_arguments,
    certify_options,
    grid_options,
    pair,
)
from cagepipe.errors import CagepipeError, InputFileError
from cagepipe.geometry.formation import rectangle
from cagepipe.geometry.polygon import polygon_from_json, read_polygon


def _iter_polygon_lines(path: str) -> Iterator[tuple[object, dict | None, str | None]]:
    """(id, decoded object or None, error or None) for each non-blank line of a JSONL file.

    A line that is not UTF-8 or not JSON is an error record for that line; the batch goes on.
    """
    try:
        handle = open(path, "rb")  # noqa: SIM115 - streamed line by line below
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read ({exc.strerror})") from None
    with handle:
        for number, raw in enumerate(handle, start=1):
            try:
                line = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                yield f"line {number}", None, f"{path}:{number}: not UTF-8 text (byte {exc.start})"
                continue
            if not line.strip():
                continue
            try:
                obj = json.loads(line)
            except (json.JSONDecodeError, RecursionError) as exc:
                msg = getattr(exc, "msg", "nested too deeply")
                yield f"line {number}", None, f"{path}:{number}: not valid JSON ({msg})"
                continue
            ident = obj.get("id", f"line {number}") if isinstance(obj, dict) else f"line {number}"
            if not isinstance(ident, str | int) or isinstance(ident, bool):
                ident = f"line {number}"
            yield ident, obj, None


def run_cage(args: argparse.Namespace) -> int:
    """`cagepipe cage`: one verdict for --polygon, or one per line for --polygons."""
    g = grid_options(args)
    n_b, certified = g.n_b_boxes, bool(args.certified)
    w, h = args.formation
    omap = offline_map(rectangle(w, h, args.finger_radius), g.grid, supersample=g.supersample)
    refinement = certify_options(args).refinement

    def verdict(polygon) -> dict:
        result = cage_test(polygon, omap, n_b=n_b, certified=certified)
        out = result.to_json()
        if args.certify:
            out.update(certify_verdict(polygon, omap.formation, result, refinement=refinement))
        return out

    if args.polygon:
        print(json.dumps(verdict(read_polygon(args.polygon))))
        return 0
    lines = failures = 0
    for ident, obj, error in _iter_polygon_lines(args.polygons):
        lines += 1
        if error is None:
            try:
                polygon = polygon_from_json(obj, source=f"{args.polygons} id {ident}")
                print(json.dumps({"id": ident, **verdict(polygon)}), flush=True)
                continue
            except CagepipeError as exc:
                error = str(exc)
        failures += 1
        print(json.dumps({"id": ident, "error": error}), flush=True)
    # the last record: an output without it is an incomplete batch
    summary = {"lines": lines, "ok": lines - failures, "errors": failures}
    print(json.dumps({"summary": summary}), flush=True)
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
        type=pair,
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
    p.add_argument(
        "--certify",
        action="store_true",
        help="certify the largest region on refined grids: proof cage | escape | marginal",
    )
    add_certify_arguments(p)
    p.set_defaults(handler=run_cage)
