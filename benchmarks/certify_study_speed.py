"""Speed and answers of the δ certifier on a seeded sample of the study's plain-rule cages.

The study's formations (the basic design grid, w 16–80 × h 10–40 mm, point fingers) and
shapes (random sets a, b, c at the study's seeds, and any shape-set files given with
`--shapes`, e.g. results/shapes/mpeg7.parquet) at the paper's resolution (150 × 150 × 144,
n_b = 25, supersample 3). For `--shapes-per-set` shapes of a seeded draw of each set, the
plain caging test runs with every formation; `--sample` of the caged verdicts (seeded) are
certified as the study does (`certify_verdict`: the largest region seeded at its optimal
configuration, the study's schedule `PROOF_ONLY`) to the tolerance `--delta-mm`, on one core,
by the box certifier or (`--method slabs`) the θ-slab one.
Prints how long the plain tests took, then the median / p90 / max certification time (CPU
of `certify_verdict`, which is what the wall time is on an idle core; and the certifier's own
wall time) and the share of each answer; the slowest verdicts are listed.

`--save FILE` writes each verdict's answer as JSON; `--compare FILE` checks the answers
against a file saved by another version of the code (a speed-up must not change any) and exits
1 naming every verdict that differs.

    .venv/bin/python benchmarks/certify_study_speed.py [--sample 200] [--delta-mm 0.05]
        [--method boxes|slabs]
        [--shapes results/shapes/mpeg7.parquet] [--save FILE | --compare FILE]
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import os
import sys
import time

import numpy as np

from cagepipe.caging.certify import certify_verdict
from cagepipe.caging.certify.answers import METHODS
from cagepipe.caging.cspace import Grid, offline_map
from cagepipe.caging.regions import cage_test
from cagepipe.geometry.formation import basic_design_grid, rectangle
from cagepipe.shapes import random_set, read_shape_set
from cagepipe.study.certification.verdict import PROOF_ONLY

STUDY_SEEDS = {"a": 1, "b": 2, "c": 3}  # workflow/config.yaml shapes.random_seeds
STUDY_RANDOM_SHAPES = 1000  # shapes.random_shapes
N_B, SUPERSAMPLE = 25, 3  # grid.n_b_boxes, grid.supersample


def _caged(shape_sets, maps, per_set: int, seed: int) -> list[tuple]:
    """(shape, formation id, formation, CageResult) of every plain-rule cage found with
    `per_set` shapes of a seeded draw of each set."""
    caged = []
    for k, shape_set in enumerate(shape_sets):
        order = np.random.default_rng([seed, k]).permutation(len(shape_set.shapes))
        for index in order[:per_set]:
            shape = shape_set.shapes[index]
            for fid, (formation, omap) in maps.items():
                result = cage_test(shape.polygon, omap, n_b=N_B)
                if result.caged:
                    caged.append((shape, fid, formation, result))
    return caged


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sample", type=int, default=200, help="caged verdicts certified")
    parser.add_argument("--shapes-per-set", type=int, default=40)
    parser.add_argument("--shapes", nargs="*", default=[], help="further shape-set files")
    parser.add_argument("--delta-mm", type=float, default=0.05)
    parser.add_argument(
        "--method",
        choices=METHODS,
        default="boxes",
        help="boxes (rounds.certify) or slabs (the θ-slab certifier)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--slowest", type=int, default=10)
    parser.add_argument("--verbose", action="store_true", help="print every verdict's answer")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--save")
    group.add_argument("--compare")
    args = parser.parse_args()
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    grid = Grid()
    refinement = dataclasses.replace(PROOF_ONLY, delta_mm=args.delta_mm, method=args.method)

    w0 = time.perf_counter()
    shape_sets = [random_set(g, STUDY_RANDOM_SHAPES, seed=s) for g, s in STUDY_SEEDS.items()]
    shape_sets += [read_shape_set(path) for path in args.shapes]
    maps = {}
    for w, h in basic_design_grid():
        formation = rectangle(w, h, 0.0)
        maps[f"basic-w{w:g}-h{h:g}"] = (formation, offline_map(formation, grid, supersample=3))
    caged = _caged(shape_sets, maps, args.shapes_per_set, args.seed)
    pick = np.sort(np.random.default_rng(args.seed).permutation(len(caged))[: args.sample])
    print(
        f"{len(caged)} plain-rule cages in {len(shape_sets)} sets × {args.shapes_per_set} shapes "
        f"× {len(maps)} formations ({time.perf_counter() - w0:.0f} s); certifying {len(pick)} "
        f"with δ = {args.delta_mm:g} mm ({args.method})"
    )
    first = caged[pick[0]]  # compile the numba kernels
    certify_verdict(first[0].polygon, first[2], first[3], refinement=refinement)

    answers, rows = {}, []
    for n in pick:
        shape, fid, formation, result = caged[n]
        c0 = time.process_time()
        fields = certify_verdict(shape.polygon, formation, result, refinement=refinement)
        cpu = (time.process_time() - c0) * 1e3
        key = f"{shape.id} {fid}"
        answers[key] = fields["proof"]
        rows.append((key, fields["proof"], fields.get("certify_ms", 0.0), cpu))
        if args.verbose:
            print(f"  {key:<36} {fields['proof']:<9} {cpu:8.1f} ms cpu", flush=True)

    proofs = collections.Counter(r[1] for r in rows)
    print(f"answers of {len(rows)}: " + ", ".join(
        f"{p} {proofs[p]} ({100 * proofs[p] / len(rows):.1f} %)"
        for p in ("cage", "escape", "marginal", "undecided", None) if proofs[p]
    ))  # fmt: skip
    for label, col in (("cpu", 3), ("wall", 2)):
        v = np.array([r[col] for r in rows])
        print(
            f"  {label:<8} median {np.median(v):8.1f} ms   p90 {np.percentile(v, 90):8.1f} ms"
            f"   max {v.max():8.1f} ms   total {v.sum() / 1e3:6.1f} s"
        )
    print("slowest:")
    for key, proof, _, ms in sorted(rows, key=lambda r: -r[3])[: args.slowest]:
        print(f"  {key:<36} {proof:<9} {ms:8.1f} ms cpu")

    if args.save:
        with open(args.save, "w") as f:
            json.dump(answers, f, indent=1, sort_keys=True)
    if args.compare:
        with open(args.compare) as f:
            saved = json.load(f)
        changed = [k for k in sorted(set(saved) | set(answers)) if saved.get(k) != answers.get(k)]
        for key in changed:
            print(f"  changed: {key}: {saved.get(key)} -> {answers.get(key)}")
        print(f"{len(changed)} of {len(answers)} answers changed")
        if changed:
            sys.exit(1)


if __name__ == "__main__":
    main()
