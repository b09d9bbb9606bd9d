"""Print what the shard jobs of a study design, and the certified sample, cost, from a finished
run's own records.

Reads the JSON summary each `cagepipe study run` job prints into logs/{design}_shard/ (tests,
seconds inside the job) and Snakemake's benchmark TSVs in results/benchmarks/{design}_shard/
(wall seconds, CPU seconds, mean CPU load of the job in %), and prints their totals: the number
of shards and tests, the summed job wall and CPU time, tests per second per job, and the jobs'
mean CPU share (below 100 % when other work shared the cores). For `certified` it reads the
joined verdicts (results/study/certified/verdicts.parquet: each verdict's wall time) and the
chunk jobs' TSVs (results/benchmarks/study_certified_chunk/); for `certified_design` the joined
design proofs (results/study/certified_design/shapes.parquet: each shape's CPU time per design)
and the TSVs of results/benchmarks/study_certified_design_chunk/. The wall time of a target is
the `time` of the Snakemake run itself (README).

    .venv/bin/python benchmarks/study_jobs.py [DESIGN ...]
    # default: study sweep sweep_full certified certified_design
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd


def _benchmarks(rule: str) -> pd.DataFrame:
    tsvs = sorted(Path("results", "benchmarks", rule).rglob("*.tsv"))
    return pd.concat([pd.read_csv(t, sep="\t") for t in tsvs]) if tsvs else pd.DataFrame()


def _snakemake_line(bench: pd.DataFrame) -> str:
    if not len(bench):
        return ""
    return (
        f"; Snakemake: {len(bench)} jobs, {bench['s'].sum() / 60:.1f} job-minutes wall, "
        f"{bench['cpu_time'].sum() / 60:.1f} CPU-minutes, mean CPU share "
        f"{bench['mean_load'].mean():.0f} %"
    )


def certified_line() -> str:
    path = Path("results", "study", "certified", "verdicts.parquet")
    if not path.exists():
        return f"certified: no {path}"
    v = pd.read_parquet(path)
    ms = v["verdict_ms"]
    proofs = v["proof"].value_counts().reindex(["cage", "escape", "undecided"], fill_value=0)
    slowest = v.loc[ms.idxmax()]
    line = (
        f"certified: {len(v)} verdicts ({', '.join(f'{p} {n}' for p, n in proofs.items())}; "
        f"{int((v['error'].fillna('') != '').sum())} errors); per verdict median "
        f"{ms.median() / 1000:.2f} s, p90 {ms.quantile(0.9) / 1000:.2f} s, max "
        f"{ms.max() / 1000:.1f} s ({slowest['set']} {slowest['shape_id']} "
        f"{slowest['formation_id']}), sum {ms.sum() / 60000:.1f} job-minutes"
    )
    return line + _snakemake_line(_benchmarks("study_certified_chunk"))


def certified_design_lines() -> list[str]:
    path = Path("results", "study", "certified_design", "shapes.parquet")
    if not path.exists():
        return [f"certified_design: no {path}"]
    d = pd.read_parquet(path)
    lines = []
    for design, own in d.groupby("design", sort=False):
        ms = own["cpu_ms"]
        proofs = own["proof"].value_counts().reindex(["cage", "escape", "undecided"], fill_value=0)
        slowest = own.loc[ms.idxmax()]
        lines.append(
            f"certified_design {design}: {len(own)} shapes "
            f"({', '.join(f'{p} {n}' for p, n in proofs.items())}); {own['tried'].sum()} "
            f"formations certified ({own['retried'].sum()} in a second pass); CPU per shape "
            f"median {ms.median() / 1000:.2f} s, p90 {ms.quantile(0.9) / 1000:.2f} s, max "
            f"{ms.max() / 1000:.1f} s ({slowest['set']} {slowest['shape_id']}), sum "
            f"{ms.sum() / 60000:.1f} CPU-minutes"
        )
    jobs = _snakemake_line(_benchmarks("study_certified_design_chunk"))
    return [*lines, f"certified_design jobs{jobs}"]


for design in sys.argv[1:] or ["study", "sweep", "sweep_full", "certified", "certified_design"]:
    if design == "certified":
        print(certified_line())
        continue
    if design == "certified_design":
        print("\n".join(certified_design_lines()))
        continue
    logs = sorted(Path("logs", f"{design}_shard").glob("*/*.log"))
    summaries = []
    for log in logs:
        lines = [line for line in log.read_text().splitlines() if line.startswith("{")]
        if lines:
            summaries.append(json.loads(lines[-1]))
    if not summaries:
        print(f"{design}: no finished shard logs under logs/{design}_shard/")
        continue
    tests = sum(s["tests"] for s in summaries)
    inside = sum(s["seconds"] for s in summaries)
    rate = np.median([s["tests_per_s"] for s in summaries])
    line = (
        f"{design}: {len(summaries)} shards, {tests} tests; {inside / 60:.1f} job-minutes inside "
        f"the jobs, median {rate:.0f} tests/s per job ({1000 / rate:.2f} ms of job time a "
        f"test)"
    )
    print(line + _snakemake_line(_benchmarks(f"{design}_shard")))
