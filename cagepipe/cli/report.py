"""`cagepipe report pages`: the result pages of docs/results/ from a results/ tree."""

from __future__ import annotations

import argparse

from cagepipe.report.pages import PAGES_DIR, checkout_stamp, write_pages


def run_report(args: argparse.Namespace) -> int:
    """`cagepipe report pages`: write every page whose results exist; say which were kept."""
    written, kept = write_pages(args.results, args.out_dir, checkout_stamp())
    print(f"written: {', '.join(written)}")
    if kept:
        print(f"kept (their results are absent): {', '.join(kept)}")
    return 0


def _add_report(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="result pages of docs/results/ from results/")
    kinds = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    pages = kinds.add_parser("pages", help="write docs/results/*.md from results/, stamped")
    pages.add_argument(
        "--results", default="results", metavar="DIR", help="results tree (default results)"
    )
    pages.add_argument(
        "--out-dir", default=PAGES_DIR, metavar="DIR", help=f"pages folder (default {PAGES_DIR})"
    )
    pages.set_defaults(handler=run_report)
