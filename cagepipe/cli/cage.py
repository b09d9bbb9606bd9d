"""`cagepipe cage`: the caging test of one polygon or a JSONL batch."""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterator
from dataclasses import replace

from cagepipe.caging.certify import certify_verdict
from cagepipe.caging.certify.answers import METHODS
from cagepipe.caging.cspace import offline_map
from cagepipe.caging.regions import cage_test
from cagepipe.cli.args import (
    LENGTH_MAX_MM,
    add_certify_arguments,
    add_grid_arguments,
    certify_options,
    grid_options,
    number,
    positive_pair,
)
from cagepipe.errors import CagepipeError, InputFileError
from cagepipe.geometry.formation import rectangle
from cagepipe.geometry.polygon import polygon_from_json, read_polygon

MAX_LINE_BYTES = 4 * 2**20
"""Longest line of a `--polygons` batch (4 MiB: a polygon of `MAX_VERTICES` vertices at full
float precision is about 1 MiB); a longer line is an error record, read past in bounded memory."""


def _iter_polygon_lines(path: str) -> Iterator[tuple[object, dict | None, str | None]]:
    """(id, decoded object or None, error or None) for each non-blank line of a JSONL file.

    A line that is not UTF-8, not JSON or longer than `MAX_LINE_BYTES` is an error record for
    that line; the batch goes on.
    """
    try:
        handle = open(path, "rb")  # noqa: SIM115 - streamed line by line below
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read ({exc.strerror})") from None
    with handle:
        line_no = 0
        while raw := handle.readline(MAX_LINE_BYTES + 1):
            line_no += 1
            where = f"line {line_no}"
            if len(raw) > MAX_LINE_BYTES:
                size = len(raw)
                while not raw.endswith(b"\n") and (raw := handle.readline(MAX_LINE_BYTES)):
                    size += len(raw)
                yield (
                    where,
                    None,
                    (
                        f"{path}:{line_no}: line of {size} bytes is longer than the limit of "
                        f"{MAX_LINE_BYTES} bytes"
                    ),
                )
                continue
            try:
                line = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                yield where, None, f"{path}:{line_no}: not UTF-8 text (byte {exc.start})"
                continue
            if not line.strip():
                continue
            try:
                obj = json.loads(line)
            except (json.JSONDecodeError, RecursionError) as exc:
                msg = getattr(exc, "msg", "nested too deeply")
                yield where, None, f"{path}:{line_no}: not valid JSON ({msg})"
                continue
            ident = obj.get("id", where) if isinstance(obj, dict) else where
            if not isinstance(ident, str | int) or isinstance(ident, bool):
                ident = where
            yield ident, obj, None


def run_cage(args: argparse.Namespace) -> int:
    """`cagepipe cage`: one verdict for --polygon, or one per line for --polygons."""
    g = grid_options(args)
    n_b, certified = g.n_b_boxes, bool(args.certified)
    w, h = args.formation
    omap = offline_map(rectangle(w, h, args.finger_radius), g.grid, supersample=g.supersample)
    refinement = replace(certify_options(args).refinement, method=args.method)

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
        type=positive_pair,
        required=True,
        metavar="W,H",
        help="inter-finger distances w (x) and h (y) in mm",
    )
    p.add_argument(
        "--finger-radius",
        type=number(0, LENGTH_MAX_MM, unit="mm"),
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
    p.add_argument(
        "--method",
        choices=METHODS,
        default="boxes",
        help="the certifier: boxes (refined grids; the proven region's volume) or slabs "
        "(δ-complete on exact θ-slabs, to --delta-mm or 0.05 mm: cage, escape or marginal, "
        "never undecided; no region volume)",
    )
    p.set_defaults(handler=run_cage)
