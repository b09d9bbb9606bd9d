"""`cagepipe study formations|run|tables|figures|certify|certified-tables|certify-design|
certified-design-tables|claims|rerun`: the formation study."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from dataclasses import replace

from cagepipe import shapes, study
from cagepipe.cli.args import (
    COUNT,
    POSITIVE,
    add_grid_arguments,
    add_options_argument,
    grid_options,
    number,
    numbers,
    seed,
)
from cagepipe.errors import FormationError
from cagepipe.options import from_section, section_from_json
from cagepipe.study.options import DESIGNS, StudyOptions


def run_study(args: argparse.Namespace) -> int:
    """`cagepipe study formations|run|tables|figures|claims|rerun`: the formation study."""
    return _STUDY_STEPS[args.step](args)


def study_options(args: argparse.Namespace) -> StudyOptions:
    """StudyOptions of config section ``study`` (``--options``), with the verb's flags on top."""
    options = from_section(
        StudyOptions,
        section_from_json(args.options, name="study"),
        name="study",
        widths_mm=getattr(args, "widths", None),
        heights_mm=getattr(args, "heights", None),
        square_sides_mm=getattr(args, "squares", None),
        finger_radius_mm=getattr(args, "finger_radius", None),
    )
    sweep = getattr(args, "sweep", None)
    if sweep:
        if len(sweep) != 3:
            raise FormationError(f"--sweep needs MIN,MAX,STEP, got {sweep}")
        lo, hi, step = sweep
        options = replace(options, sweep=replace(options.sweep, min_mm=lo, max_mm=hi, step_mm=step))
    return options


def _study_formations(args: argparse.Namespace) -> int:
    options = study_options(args)
    design = "sweep" if args.sweep else args.design
    diameter = args.diameter or section_from_json(args.options, name="shapes").get(
        "diameter_mm", shapes.DIAMETER_MM
    )
    formations = options.formations(design)
    study.write_formations(
        args.out, formations, finger_radius_mm=options.finger_radius_mm, diameter_mm=diameter
    )
    print(f"{args.out}: {len(formations)} formations")
    return 0


def _study_run(args: argparse.Namespace) -> int:
    g = grid_options(args)
    shard_size, sample, sample_seed = study_options(args).sharding(args.design)
    summary = study.run_shard_file(
        args.shapes,
        args.formations,
        args.out,
        shard=args.shard,
        shard_size=args.shard_size or shard_size,
        sample=args.sample or sample,
        sample_seed=sample_seed if args.sample_seed is None else args.sample_seed,
        grid=g.grid,
        n_b=g.n_b_boxes,
        certified=bool(args.certified),
        supersample=g.supersample,
    )
    print(json.dumps(summary))
    return 0


def _study_tables(args: argparse.Namespace) -> int:
    tests = study.tables_file(
        args.shards, args.formations, args.out_dir, sweep=args.sweep, shape_paths=args.shapes
    )
    print(f"{args.out_dir}: tables of {tests} tests")
    return 0


def _study_figures(args: argparse.Namespace) -> int:
    from cagepipe.study import figures  # matplotlib takes ~1 s to import: only figure jobs pay it

    if args.sweep:
        figures.sweep_figures(args.tables, args.out_dir)
    elif args.certified:
        figures.certified_figures(args.tables, args.out_dir)
    else:
        figures.study_figures(
            args.tables, args.formations, args.shapes, args.out_dir, examples=args.examples
        )
    return 0


def _study_certify(args: argparse.Namespace) -> int:
    from cagepipe.study.certification.files import certify_file  # the certifier's kernels

    options = study_options(args)
    g = grid_options(args)
    summary = certify_file(
        args.shards,
        args.shapes,
        args.formations,
        args.out,
        per_set=args.per_set or options.certify_per_set,
        seed=options.certify_seed if args.seed is None else args.seed,
        chunk=args.chunk,
        chunk_size=None if args.chunk_size == 0 else args.chunk_size or options.certify_per_chunk,
        supersample=g.supersample,
        retry_rounds=options.certify_retry_rounds
        if args.retry_rounds is None
        else args.retry_rounds,
    )
    print(json.dumps(summary))
    return 0


def _study_certified_tables(args: argparse.Namespace) -> int:
    from cagepipe.study.certification.files import certified_tables_file

    shares = certified_tables_file(args.verdicts, args.study_tables, args.out, args.tables_dir)
    print(shares.to_string(index=False))
    return 0


def _study_certify_design(args: argparse.Namespace) -> int:
    from cagepipe.study.certification.files import certify_file  # the certifier's kernels
    from cagepipe.study.certification.verdict import PROOF_ONLY

    o = study_options(args).certified_design
    g = grid_options(args)
    summary = certify_file(
        args.shards,
        args.shapes,
        args.formations,
        args.out,
        design=args.design,
        per_set=args.per_set or o.shapes_per_set,
        seed=o.seed if args.seed is None else args.seed,
        chunk=args.chunk,
        chunk_size=None if args.chunk_size == 0 else args.chunk_size or o.shapes_per_chunk,
        supersample=g.supersample,
        refinement=replace(PROOF_ONLY, method=o.method, delta_mm=o.delta_mm),
        retry_rounds=o.retry_rounds if args.retry_rounds is None else args.retry_rounds,
    )
    print(json.dumps(summary))
    return 0


def _study_certified_design_tables(args: argparse.Namespace) -> int:
    from cagepipe.study.certification.files import design_tables_file

    rates = design_tables_file(args.proofs, args.out, args.tables_dir)
    print(rates.to_string(index=False))
    return 0


def _study_claims(args: argparse.Namespace) -> int:
    table = study.claims_file(
        args.study_tables,
        args.sweep_tables,
        args.formations,
        args.out,
        certified_tables=args.certified_tables,
        certified_design_tables=args.certified_design_tables,
    )
    print(table.to_string(index=False))
    return 0


def _study_rerun(args: argparse.Namespace) -> int:
    from cagepipe.viz.study import record_study

    grid, n_b = study.read_shard_metadata(args.shards[0])
    formations, finger_radius, diameter = study.read_formations(args.formations)
    shape_set = shapes.read_shape_set(args.shapes)
    results = study.read_results(args.shards)
    examples = study.explain_failures(
        results,
        shape_set,
        formations,
        finger_radius_mm=finger_radius,
        grid=grid,
        n_b=n_b,
        count=args.examples,
    )
    summary = study.rates_by_formation(results, formations)
    record_study(
        args.out,
        args.failures_dir,
        shape_set.name,
        summary,
        examples,
        diameter_mm=diameter,
        n_b=n_b,
    )
    return 0


def _listed(values) -> str:
    return ",".join(f"{v:g}" for v in values)


_STUDY_STEPS: dict[str, Callable[[argparse.Namespace], int]] = {
    "formations": _study_formations,
    "run": _study_run,
    "tables": _study_tables,
    "figures": _study_figures,
    "certify": _study_certify,
    "certified-tables": _study_certified_tables,
    "certify-design": _study_certify_design,
    "certified-design-tables": _study_certified_design_tables,
    "claims": _study_claims,
    "rerun": _study_rerun,
}


def _add_study(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("study", help="the formation study: shards, tables, figures, claims")
    steps = p.add_subparsers(dest="step", required=True, metavar="STEP")
    d = StudyOptions()
    form = steps.add_parser("formations", help="write the formation list of a study or sweep")
    add_options_argument(form)
    form.add_argument("--design", choices=DESIGNS, default="study", help="(default study)")
    form.add_argument(
        "--widths",
        type=numbers,
        default=None,
        metavar="W,...",
        help=f"basic design widths (default {_listed(d.widths_mm)})",
    )
    form.add_argument(
        "--heights",
        type=numbers,
        default=None,
        metavar="H,...",
        help=f"basic design heights (default {_listed(d.heights_mm)})",
    )
    form.add_argument(
        "--squares",
        type=numbers,
        default=None,
        metavar="S,...",
        help=f"Fig. 1(d) square sides (default {_listed(d.square_sides_mm)})",
    )
    form.add_argument(
        "--sweep",
        type=numbers,
        metavar="MIN,MAX,STEP",
        help="the fine sweep over these w and h instead",
    )
    form.add_argument(
        "--finger-radius",
        type=float,
        default=None,
        metavar="R",
        help=f"finger radius in mm (default {d.finger_radius_mm:g})",
    )
    form.add_argument(
        "--diameter",
        type=number(0, lo_open=True, unit="mm"),
        default=None,
        metavar="D",
        help=f"background circle in mm (default {shapes.DIAMETER_MM:g})",
    )
    form.add_argument("--out", required=True, metavar="F.json")
    run = steps.add_parser("run", help="caging test of one shard with every formation")
    run.add_argument("--shapes", required=True, metavar="SET.parquet")
    run.add_argument("--formations", required=True, metavar="F.json")
    run.add_argument(
        "--design",
        choices=DESIGNS,
        default="study",
        help="whose sharding and sample (default study)",
    )
    run.add_argument("--shard", type=COUNT, default=0, metavar="K")
    run.add_argument(
        "--shard-size",
        type=POSITIVE,
        default=None,
        metavar="N",
        help=f"shapes per shard (default {d.shapes_per_shard}, sweep {d.sweep.shapes_per_shard})",
    )
    run.add_argument(
        "--sample",
        type=POSITIVE,
        default=None,
        metavar="N",
        help=f"seeded sample first (default: none, sweep {d.sweep.shapes_per_set})",
    )
    run.add_argument("--sample-seed", type=seed, default=None, metavar="S")
    run.add_argument("--out", required=True, metavar="SHARD.parquet")
    add_grid_arguments(run)
    tables = steps.add_parser("tables", help="rate tables of the study (or --sweep)")
    tables.add_argument("--shards", nargs="+", required=True)
    tables.add_argument("--formations", required=True, metavar="F.json")
    tables.add_argument("--sweep", action="store_true")
    tables.add_argument(
        "--shapes",
        nargs="*",
        default=[],
        metavar="SET.parquet",
        help="shape sets whose sizes the study's failure tables compare (not with --sweep)",
    )
    tables.add_argument("--out-dir", required=True)
    figs = steps.add_parser("figures", help="PNG figures from the tables")
    figs.add_argument("--tables", required=True, metavar="DIR")
    figs.add_argument("--formations", required=True, metavar="F.json")
    figs.add_argument("--shapes", nargs="*", default=[], metavar="SET.parquet")
    figs.add_argument("--examples", type=COUNT, default=4, help="failure examples per set")
    figs.add_argument("--sweep", action="store_true")
    figs.add_argument(
        "--certified",
        action="store_true",
        help="Fig. 8-11 with the certified rates (--tables: the certified tables folder)",
    )
    figs.add_argument("--out-dir", required=True)
    cert = steps.add_parser(
        "certify", help="certify a chunk of the stratified sample of the caged verdicts"
    )
    cert.add_argument("--shards", nargs="+", required=True)
    cert.add_argument("--shapes", nargs="+", required=True, metavar="SET.parquet")
    cert.add_argument("--formations", required=True, metavar="F.json")
    cert.add_argument(
        "--per-set", type=POSITIVE, default=None, metavar="N", help=f"(default {d.certify_per_set})"
    )
    cert.add_argument("--seed", type=seed, default=None, help=f"(default {d.certify_seed})")
    cert.add_argument(
        "--chunk", type=COUNT, default=0, metavar="K", help="chunk of each set's sample (default 0)"
    )
    cert.add_argument(
        "--chunk-size",
        type=COUNT,
        default=None,
        metavar="N",
        help=f"verdicts per chunk and set (default {d.certify_per_chunk}; 0: the whole sample)",
    )
    cert.add_argument(
        "--retry-rounds",
        type=COUNT,
        default=None,
        metavar="R",
        help=f"second pass of the undecided verdicts (default {d.certify_retry_rounds}; 0: none)",
    )
    cert.add_argument("--out", required=True, metavar="CHUNK.parquet")
    add_grid_arguments(cert)
    ct = steps.add_parser(
        "certified-tables", help="join certified chunks; proof shares and certified rates"
    )
    ct.add_argument("--verdicts", nargs="+", required=True, metavar="CHUNK.parquet")
    ct.add_argument("--study-tables", required=True, metavar="DIR")
    ct.add_argument("--out", required=True, metavar="VERDICTS.parquet")
    ct.add_argument("--tables-dir", required=True, metavar="DIR")
    dc = steps.add_parser(
        "certify-design",
        help="decide per sampled shape whether a design cages it with a proven cage (a chunk)",
    )
    dc.add_argument("--shards", nargs="+", required=True, help="the shards of one or more sets")
    dc.add_argument("--shapes", nargs="+", required=True, metavar="SET.parquet")
    dc.add_argument("--formations", required=True, metavar="F.json", help="the shards' formations")
    dc.add_argument(
        "--design",
        default="basic",
        metavar="basic|hMM",
        help="the basic design or a one-actuator row, e.g. h30 (default basic)",
    )
    dcd = d.certified_design
    dc.add_argument(
        "--per-set",
        type=POSITIVE,
        default=None,
        metavar="N",
        help=f"(default {dcd.shapes_per_set})",
    )
    dc.add_argument("--seed", type=seed, default=None, help=f"(default {dcd.seed})")
    dc.add_argument(
        "--chunk", type=COUNT, default=0, metavar="K", help="chunk of each set's sample (default 0)"
    )
    dc.add_argument(
        "--chunk-size",
        type=COUNT,
        default=None,
        metavar="N",
        help=f"shapes per chunk and set (default {dcd.shapes_per_chunk}; 0: the whole sample)",
    )
    dc.add_argument(
        "--retry-rounds",
        type=COUNT,
        default=None,
        metavar="R",
        help=f"second pass of the undecided (default {dcd.retry_rounds}; 0: none)",
    )
    dc.add_argument("--out", required=True, metavar="CHUNK.parquet")
    add_grid_arguments(dc)
    dt = steps.add_parser(
        "certified-design-tables", help="join design proofs; design-level certified rates"
    )
    dt.add_argument("--proofs", nargs="+", required=True, metavar="CHUNK.parquet")
    dt.add_argument("--out", required=True, metavar="SHAPES.parquet")
    dt.add_argument("--tables-dir", required=True, metavar="DIR")
    cl = steps.add_parser("claims", help="the paper's claims vs the measured rates")
    cl.add_argument("--study-tables", required=True, metavar="DIR")
    cl.add_argument("--sweep-tables", required=True, metavar="DIR")
    cl.add_argument("--formations", required=True, metavar="F.json")
    cl.add_argument(
        "--certified-tables", default=None, metavar="DIR", help="adds the proven-cage claim"
    )
    cl.add_argument(
        "--certified-design-tables",
        default=None,
        metavar="DIR",
        help="judge the certified 90 %% and 8:3 claims on the design-level rates",
    )
    cl.add_argument("--out", required=True, metavar="claims.md")
    rr_ = steps.add_parser("rerun", help="Rerun summary of a set and its failure examples")
    rr_.add_argument("--shards", nargs="+", required=True)
    rr_.add_argument("--shapes", required=True, metavar="SET.parquet")
    rr_.add_argument("--formations", required=True, metavar="F.json")
    rr_.add_argument("--examples", type=COUNT, default=4)
    rr_.add_argument("--out", required=True, metavar="R.rrd")
    rr_.add_argument("--failures-dir", required=True, metavar="DIR")
    p.set_defaults(handler=run_study)
