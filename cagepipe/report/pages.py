"""The result pages of docs/results/, written from a results/ tree.

One Markdown page per run: the default target's `study`, `robustness` and `timings` (Snakemake's
benchmark TSVs), and the long runs' `sweep_full`, `certified`, `certified_design`,
`robustness_full` and `robustness_refined`. Every page opens with a stamp: the commit of the
checkout that wrote it, the date it was written and the date of its newest input. A default page
whose inputs are missing is an error; a long run's page is written only when its results exist,
so the last page of a long run stays until the run is made again. Pages are written atomically,
all together.
"""

from __future__ import annotations

import datetime as dt
import math
import subprocess
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from cagepipe.errors import InputFileError
from cagepipe.files import output_set, write_text
from cagepipe.report.markdown import need, pct, read_csv, table
from cagepipe.report.robustness_sections import (
    calibration_section,
    check_levels_section,
    paired_section,
    perception_comparison_section,
    robustness_rates_section,
    run_extent,
)

PAGES_DIR = "docs/results"
"""Where the pages go, relative to the repository."""


@dataclass(frozen=True)
class Stamp:
    """Who wrote a page and from what: `commit` (short hash, or a note when there is none),
    `written` (UTC date, YYYY-MM-DD) and `results` (UTC date of the page's newest input)."""

    commit: str
    written: str
    results: str = ""

    def line(self) -> str:
        """The page's first paragraph."""
        dated = f"; newest input from {self.results}" if self.results else ""
        return (
            f"_Written by `snakemake docs` (`cagepipe report pages`) at commit {self.commit} on "
            f"{self.written}{dated}. Generated from results/: do not edit by hand._"
        )


def checkout_stamp(repo: str | Path = ".") -> Stamp:
    """The stamp of the git checkout at `repo`, dated today (UTC). Changes outside
    docs/results/ not yet committed are noted; outside a git checkout the commit is 'unknown'."""

    def git(*args: str) -> str | None:
        try:
            done = subprocess.run(
                ["git", *args], cwd=repo, capture_output=True, text=True, check=True
            )
        except (OSError, subprocess.CalledProcessError):
            return None
        return done.stdout.strip()

    commit = git("rev-parse", "--short=10", "HEAD")
    if commit is None:
        commit = "unknown (not a git checkout)"
    elif git("status", "--porcelain", "--untracked-files=no", "--", ".", f":!{PAGES_DIR}"):
        commit += " with uncommitted changes"
    return Stamp(commit=commit, written=_utc_date(dt.datetime.now(dt.UTC).timestamp()))


def _utc_date(seconds: float) -> str:
    return dt.datetime.fromtimestamp(seconds, dt.UTC).strftime("%Y-%m-%d")


def duration(seconds: float) -> str:
    """'4.2 s', '3 min 5 s' or '1 h 14 min'."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, secs = divmod(round(seconds), 60)
    if minutes < 60:
        return f"{minutes} min {secs} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes} min"


# ---------------------------------------------------------------- sections


def claims_section(path: Path) -> list[str]:
    """The claims table of a `claims.csv` (study or robustness)."""
    df = need(read_csv(path), ["claim", "paper", "measured", "verdict"], path)
    header = ["claim of the paper", "measured", "verdict"]
    has_sample = "sample" in df.columns
    if has_sample:
        header.append("sample")
    rows = []
    for r in df.itertuples():
        row = [f"{r.paper} (`{r.claim}`)", r.measured, f"**{r.verdict}**"]
        rows.append([*row, r.sample] if has_sample else row)
    return table(rows, header)


def rate_section(path: Path, *, by: Sequence[str], title: dict[str, str]) -> list[str]:
    """A rate table (n_shapes, rate, ci_low, ci_high) with the key columns `by`."""
    df = need(read_csv(path), [*by, "n_shapes", "rate", "ci_low", "ci_high"], path)
    rows = [
        [*(r[c] for c in by), int(r["n_shapes"]), pct(r["rate"], r["ci_low"], r["ci_high"])]
        for _, r in df.iterrows()
    ]
    return table(rows, [*(title.get(c, c) for c in by), "shapes", "caged [95 %]"])


def timings_section(benchmarks: Path) -> list[str]:
    """Per rule (robustness rules per experiment) of Snakemake's benchmark TSVs: jobs,
    job wall time summed and at most, CPU time summed and the peak resident memory."""
    groups: dict[str, list[pd.DataFrame]] = {}
    for tsv in sorted(benchmarks.rglob("*.tsv")):
        df = need(_read_csv_tsv(tsv), ["s", "cpu_time", "max_rss"], tsv)
        groups.setdefault(_rule_of(tsv.relative_to(benchmarks)), []).append(df.iloc[:1])
    if not groups:
        raise InputFileError(f"{benchmarks}: no benchmark TSV (run the default target first)")
    rows, wall_all, cpu_all = [], 0.0, 0.0
    for rule, parts in groups.items():
        df = pd.concat(parts, ignore_index=True)
        wall, cpu = float(df["s"].sum()), float(pd.to_numeric(df["cpu_time"], "coerce").sum())
        wall_all, cpu_all = wall_all + wall, cpu_all + cpu
        rss = pd.to_numeric(df["max_rss"], errors="coerce").max()
        peak = "–" if math.isnan(rss) else f"{rss:.0f}"
        rows.append(
            [f"`{rule}`", len(df), duration(wall), duration(df["s"].max()), duration(cpu), peak]
        )
    lines = [
        "Job times as Snakemake's `benchmark:` files record them (`results/benchmarks/`). Jobs "
        "run side by side, so the sums are job time, not the run's wall time.",
        "",
    ]
    lines += table(
        rows, ["rule", "jobs", "wall, summed", "wall, longest job", "CPU, summed", "peak RSS MB"]
    )
    return [*lines, "", f"All jobs: {duration(wall_all)} wall summed, {duration(cpu_all)} CPU."]


EXPERIMENTS = ("robustness", "robustness_full", "robustness_refined", "robustness_full_refined")
"""Sub-folders of a rule's benchmarks that name an experiment, timed apart."""


def _rule_of(relative: Path) -> str:
    """'plan' for plan/box.tsv, 'study_shard' for study_shard/random_a/0.tsv,
    'robustness_trials/robustness_full' for robustness_trials/robustness_full/box.tsv."""
    rule, *rest = relative.parts
    return f"{rule}/{rest[0]}" if len(rest) > 1 and rest[0] in EXPERIMENTS else rule


def _read_csv_tsv(path: Path) -> pd.DataFrame:
    try:
        return pd.read_csv(path, sep="\t")
    except (OSError, ValueError) as exc:
        raise InputFileError(f"{path}: cannot read as TSV ({exc})") from None


def generic_section(path: Path, columns: Sequence[str]) -> list[str]:
    """The `columns` of a table (those present), fractions in `*rate*`/`share*` columns as %."""
    df = read_csv(path)
    cols = [c for c in columns if c in df.columns]
    if not cols:
        raise InputFileError(f"{path}: none of the columns {', '.join(columns)}")

    def fmt(col: str, v: object) -> object:
        if isinstance(v, float) and ("rate" in col or col.startswith("share") or "ci_" in col):
            return pct(v)
        if isinstance(v, float):
            return "–" if math.isnan(v) else f"{v:.4g}"
        return v

    return table([[fmt(c, r[c]) for c in cols] for _, r in df.iterrows()], cols)


# ---------------------------------------------------------------- pages


@dataclass(frozen=True)
class Page:
    """One page: file `name`.md, its `title`, the files under results/ it needs (`inputs`),
    whether it is a long run's (kept when its inputs are absent) and its `body`."""

    name: str
    title: str
    inputs: tuple[str, ...]
    long_run: bool
    body: Callable[[Path], list[str]]


def _study(results: Path) -> list[str]:
    tables = results / "study/tables"
    by = {"set": "set", "h_mm": "h mm"}
    return [
        "## Claims",
        "",
        *claims_section(results / "study/claims.csv"),
        "",
        "## Basic design (any of the 20 formations)",
        "",
        *rate_section(tables / "basic_rate.csv", by=["set"], title=by),
        "",
        "## One-actuator rows (h fixed, w free)",
        "",
        *rate_section(tables / "row_rate.csv", by=["set", "h_mm"], title=by),
    ]


def _robustness(experiment: str, baseline: str | None = None) -> Callable[[Path], list[str]]:
    """A robustness run's page body; with `baseline`, the run it is compared against first."""

    def body(results: Path) -> list[str]:
        folder = results / experiment
        compared = []
        if baseline is not None:
            compared = [
                "## Against the top view's outline",
                "",
                *perception_comparison_section(
                    folder / "rates.csv", results / baseline / "rates.csv"
                ),
                "",
            ]
        return [
            *run_extent(folder),
            *compared,
            "## Claims",
            "",
            *claims_section(folder / "claims.csv"),
            "",
            "## Rates",
            "",
            *robustness_rates_section(folder / "rates.csv"),
            "",
            "## Paired tests",
            "",
            *paired_section(folder / "mcnemar.csv"),
            "",
            "## Calibration of the chance planner",
            "",
            *calibration_section(folder / "calibration.csv"),
            "",
            "## The chance planner's MuJoCo check level",
            "",
            *check_levels_section(folder / "check_levels.csv"),
        ]

    return body


def _sweep_full(results: Path) -> list[str]:
    folder = results / "study/sweep_full"
    optimum = ["set", "best_h_mm", "best_h_over_D", "best_rate", "best_ci_low", "best_ci_high"]
    optimum += ["band_h_over_D_low", "band_h_over_D_high", "min_rate_h_over_D_quarter_to_half"]
    optimum += ["n_shapes"]
    return [
        "## Claims at full strength",
        "",
        *claims_section(folder / "claims.csv"),
        "",
        "## One-actuator optimum per set",
        "",
        *generic_section(folder / "tables/sweep_optimum.csv", optimum),
    ]


def _certified(results: Path) -> list[str]:
    cols = ["set", "h_mm", "n_certified", "share_cage", "cage_ci_low", "cage_ci_high"]
    cols += ["share_escape", "share_undecided"]
    return [
        "Shares of the sampled plain-rule caged verdicts proven cage, proven escape or undecided.",
        "",
        *generic_section(results / "study/certified/tables/certified_shares.csv", cols),
    ]


def _certified_design(results: Path) -> list[str]:
    path = results / "study/certified_design/tables/certified_design_rate.csv"
    cols = ["design", "set", "n_shapes", "plain_rate", "certified_rate", "certified_ci_low"]
    cols += ["certified_ci_high", "certified_rate_upper", "share_marginal", "share_undecided"]
    cols += ["mean_tried"]
    cols += ["max_tried", "median_cpu_ms"]
    return [
        "Per design and set: a shape counts when one of its plain-caged formations is proven a "
        "cage (`certified_rate`; `certified_rate_upper` counts marginal and undecided shapes as "
        "caged; marginal: a thin escape, for fingers thinner by at most 2δ, and no cage).",
        "",
        *generic_section(path, cols),
    ]


PAGES = (
    Page("study", "Formation study", ("study/claims.csv", "study/tables"), False, _study),
    Page(
        "robustness",
        "Robustness (default target)",
        (
            "robustness/claims.csv",
            "robustness/rates.csv",
            "robustness/mcnemar.csv",
            "robustness/calibration.csv",
        ),
        False,
        _robustness("robustness"),
    ),
    Page(
        "timings",
        "Job timings",
        ("benchmarks",),
        False,
        lambda r: timings_section(r / "benchmarks"),
    ),
    Page(
        "sweep_full",
        "Full sweep (target `sweep_full`)",
        ("study/sweep_full/claims.csv", "study/sweep_full/tables/sweep_optimum.csv"),
        True,
        _sweep_full,
    ),
    Page(
        "certified",
        "Certified sample (target `certified`)",
        ("study/certified/tables/certified_shares.csv",),
        True,
        _certified,
    ),
    Page(
        "certified_design",
        "Design-level certification (target `certified_design`)",
        ("study/certified_design/tables/certified_design_rate.csv",),
        True,
        _certified_design,
    ),
    Page(
        "robustness_full",
        "Robustness, full object set (target `robustness_full`)",
        (
            "robustness_full/claims.csv",
            "robustness_full/rates.csv",
            "robustness_full/mcnemar.csv",
            "robustness_full/calibration.csv",
        ),
        True,
        _robustness("robustness_full"),
    ),
    Page(
        "robustness_refined",
        "Robustness, perceived with the outline fit (target `robustness_refined`)",
        (
            "robustness_refined/claims.csv",
            "robustness_refined/rates.csv",
            "robustness_refined/mcnemar.csv",
            "robustness_refined/calibration.csv",
        ),
        True,
        _robustness("robustness_refined", baseline="robustness"),
    ),
    Page(
        "robustness_full_refined",
        "Robustness, full object set perceived with the outline fit (target "
        "`robustness_full_refined`)",
        (
            "robustness_full_refined/claims.csv",
            "robustness_full_refined/rates.csv",
            "robustness_full_refined/mcnemar.csv",
            "robustness_full_refined/calibration.csv",
        ),
        True,
        _robustness("robustness_full_refined", baseline="robustness_full"),
    ),
)
"""Every page, the default target's first."""


def _newest(paths: Iterable[Path]) -> float:
    times = []
    for path in paths:
        files = path.rglob("*") if path.is_dir() else [path]
        times += [f.stat().st_mtime for f in files if f.is_file()]
    return max(times, default=0.0)


def render(page: Page, results: Path, stamp: Stamp) -> str:
    """The Markdown of `page` from `results`, stamped with `stamp` and its inputs' date."""
    newest = _newest(results / p for p in page.inputs)
    stamp = Stamp(stamp.commit, stamp.written, _utc_date(newest) if newest else "")
    return "\n".join([f"# {page.title}", "", stamp.line(), "", *page.body(results), ""])


def write_pages(
    results: str | Path, out_dir: str | Path, stamp: Stamp, *, pages: Sequence[Page] = PAGES
) -> tuple[list[str], list[str]]:
    """Write `pages` from `results` into `out_dir` (all together, atomically). Returns the
    names written and the long-run pages kept because their results are absent. A default
    page with a missing input is an InputFileError naming it."""
    results, out_dir = Path(results), Path(out_dir)
    written, kept = [], []
    texts = {}
    for page in pages:
        missing = [p for p in page.inputs if not (results / p).exists()]
        if missing and page.long_run:
            kept.append(page.name)
            continue
        if missing:
            raise InputFileError(
                f"{results / missing[0]}: missing; page {page.name} needs it "
                "(run the default target first)"
            )
        texts[page.name] = render(page, results, stamp)
    with output_set():
        for name, text in texts.items():
            write_text(out_dir / f"{name}.md", text)
            written.append(name)
    return written, kept
