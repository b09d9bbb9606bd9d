"""Result pages written from a tiny fake results/ tree: stamps, content, long runs kept."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pandas as pd
import pytest

from cagepipe import robustness
from cagepipe.cli import main
from cagepipe.errors import InputFileError
from cagepipe.report.pages import Stamp, checkout_stamp, duration, write_pages

STAMP = Stamp(commit="abc1234def", written="2026-12-18")


def _claims(path: Path, verdict: str, *, sample: bool = True) -> None:
    row = {
        "claim": "basic_design_above_90",
        "paper": "the basic design cages more than 90 %",
        "measured": "random_a 99.9 % [99.4, 100.0] | c 85.6 %",
        "verdict": verdict,
    }
    if sample:
        row["sample"] = "study: 1000 shapes per set (4000)"
    path.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame([row]).to_csv(path, index=False)


def _rates(path: Path, accepted: float) -> None:
    rows = []
    for method in ("caging_optimal", "antipodal"):
        for condition, level in (("oracle", 0), ("pose", 7), ("shape", 1)):
            rows.append(
                {
                    "method": method,
                    "condition": condition,
                    "level": level,
                    "scoring": "physics",
                    "n": 30,
                    "objects": 15,
                    "accepted_rate": accepted,
                    "success_given_accepted": float("nan") if accepted == 0 else 0.5,
                    "success_rate": accepted / 2,
                    "ci_low": 0.1,
                    "ci_high": 0.6,
                }
            )
    path.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(path, index=False)


def _paired_and_calibration(folder: Path) -> None:
    """mcnemar.csv (caging_chance against the jaw, combined 1×) and calibration.csv (two
    pooled bins) of a robustness run."""
    tests = [{"method": "antipodal", "reference": "caging_chance", "condition": c,
              "level": 1.0, "scoring": "physics", "pairs": 30, "only_reference": 9,
              "only_method": 1, "p_value": 0.0216} for c in ("shape", "combined")]  # fmt: skip
    pd.DataFrame(tests).to_csv(folder / "mcnemar.csv", index=False)
    bins = pd.DataFrame({"condition": "all", "bin_low": [0.8, 0.9], "bin_high": [0.9, 1.0],
                         "n": [12, 40], "predicted": [0.85, 0.97], "observed": [0.75, 0.95],
                         "observed_low": [0.47, 0.84], "observed_high": [0.91, 0.99],
                         "difference": [-0.1, -0.02], "brier": 0.061})  # fmt: skip
    bins.to_csv(folder / "calibration.csv", index=False)


def _rate_table(path: Path, **keys: list) -> None:
    df = pd.DataFrame(keys).assign(n_shapes=1000, n_caged=856, rate=0.856)
    df = df.assign(ci_low=0.833, ci_high=0.876)
    path.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(path, index=False)


def _benchmark(path: Path, seconds: float, cpu: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
        f"{seconds}\t0:00:01\t151.2\t1871.0\t66.0\t97.8\t0.00\t0.00\t35.2\t{cpu}\n"
    )


@pytest.fixture
def results(tmp_path: Path) -> Path:
    """The default target's results: study claims and tables, robustness, two rules' TSVs."""
    root = tmp_path / "results"
    _claims(root / "study/claims.csv", "not reproduced")
    _rate_table(root / "study/tables/basic_rate.csv", set=["random_c"])
    _rate_table(root / "study/tables/row_rate.csv", set=["random_c", "random_c"], h_mm=[20, 30])
    _claims(root / "robustness/claims.csv", "reproduced", sample=False)
    _rates(root / "robustness/rates.csv", accepted=0.9)
    _paired_and_calibration(root / "robustness")
    _benchmark(root / "benchmarks/plan/box.tsv", 2.0, 1.5)
    _benchmark(root / "benchmarks/plan/star_7.tsv", 70.0, 60.0)
    _benchmark(root / "benchmarks/robustness_trials/robustness/box.tsv", 10.0, 8.0)
    _benchmark(root / "benchmarks/sweep_shard/random_a/0.tsv", 5.0, 4.0)
    _benchmark(root / "benchmarks/sweep_shard/mpeg7/0.tsv", 5.0, 4.0)
    return root


def test_default_pages_carry_the_stamp_and_the_results(results: Path, tmp_path: Path) -> None:
    out = tmp_path / "pages"
    written, kept = write_pages(results, out, STAMP)
    assert written == ["study", "robustness", "timings"]
    assert kept == [
        "sweep_full",
        "certified",
        "certified_design",
        "robustness_full",
        "robustness_refined",
        "robustness_full_refined",
    ]
    for name in written:
        text = (out / f"{name}.md").read_text()
        assert "at commit abc1234def on 2026-12-18" in text.splitlines()[2]
        assert "newest input from 20" in text
    study = (out / "study.md").read_text()
    assert "| **not reproduced** |" in study
    assert "99.9 % [99.4, 100.0] \\| c 85.6 %" in study  # a '|' in a cell is escaped
    assert "| random_c | 30 | 1000 | 85.6 % [83.3, 87.6] |" in study
    robustness = (out / "robustness.md").read_text()
    assert "| pose 7 mm, physics | 90 / 50 / 45 [10, 60] | 90 / 50 / 45 [10, 60] |" in robustness
    assert "| shape 1×, physics |" in robustness
    assert "Trials per cell: 30." in robustness
    assert "| caging_chance | antipodal | 30 | 9 | 1 | 0.022 |" in robustness
    assert robustness.count("| caging_chance | antipodal |") == 1  # combined 1× only
    assert "Brier score 0.061" in robustness
    assert "| 0.9–1.0 | 40 | 97.0 % | 95.0 % [84.0, 99.0] | -2.0 |" in robustness
    timings = (out / "timings.md").read_text()
    assert "| `plan` | 2 | 1 min 12 s | 1 min 10 s | 1 min 2 s | 151 |" in timings
    assert "| `robustness_trials/robustness` | 1 | 10.0 s |" in timings
    assert "| `sweep_shard` | 2 | 10.0 s | 5.0 s | 8.0 s | 151 |" in timings
    assert "All jobs: 1 min 32 s wall summed, 1 min 18 s CPU." in timings
    assert not list(out.glob(".*part"))


def test_a_long_run_page_is_kept_until_its_results_exist(results: Path, tmp_path: Path) -> None:
    out = tmp_path / "pages"
    out.mkdir()
    by_hand = "# Robustness, full object set\n\nRecorded by hand.\n"
    (out / "robustness_full.md").write_text(by_hand)
    write_pages(results, out, STAMP)
    assert (out / "robustness_full.md").read_text() == by_hand
    assert not (out / "certified_design.md").exists()

    _claims(results / "robustness_full/claims.csv", "not reproduced", sample=False)
    _rates(results / "robustness_full/rates.csv", accepted=0.0)
    _paired_and_calibration(results / "robustness_full")
    written, kept = write_pages(results, out, STAMP)
    assert "robustness_full" in written and "robustness_full" not in kept
    text = (out / "robustness_full.md").read_text()
    assert "Recorded by hand" not in text and "abc1234def" in text
    assert "| oracle, physics | 0 / – / 0 [10, 60] |" in text
    assert "Partial run" not in text  # no objects.json: nothing to compare with


def test_the_outline_fit_page_sets_its_rates_beside_the_top_views(
    results: Path, tmp_path: Path
) -> None:
    folder = results / "robustness_refined"
    _claims(folder / "claims.csv", "not reproduced", sample=False)
    _rates(folder / "rates.csv", accepted=0.6)
    _paired_and_calibration(folder)
    written, _ = write_pages(results, tmp_path, STAMP)
    assert "robustness_refined" in written
    page = (tmp_path / "robustness_refined.md").read_text()
    # top view (the default run) accepted 90 %, succeeded in 45 %; the fit 60 % and 30 %
    assert "| shape 1×, physics | caging_optimal | 90 % | 60 % | 45 % | 30 % |" in page
    assert "| shape 1×, physics | antipodal | 90 % | 60 % | 45 % | 30 % |" in page
    assert "oracle, physics | caging_optimal | 90 %" not in page  # nothing perceived there


def test_the_full_outline_fit_page_compares_with_the_full_top_view_run(
    results: Path, tmp_path: Path
) -> None:
    for name, accepted in (("robustness_full", 0.3), ("robustness_full_refined", 0.6)):
        _claims(results / name / "claims.csv", "not reproduced", sample=False)
        _rates(results / name / "rates.csv", accepted=accepted)
        _paired_and_calibration(results / name)
    written, _ = write_pages(results, tmp_path, STAMP)
    assert "robustness_full_refined" in written
    page = (tmp_path / "robustness_full_refined.md").read_text()
    # the full top-view run accepted 30 %, the fit 60 % (not the default run's 90 %)
    assert "| shape 1×, physics | caging_optimal | 30 % | 60 % |" in page


def test_the_full_outline_fit_page_names_the_run_it_lacks(results: Path, tmp_path: Path) -> None:
    folder = results / "robustness_full_refined"
    _claims(folder / "claims.csv", "not reproduced", sample=False)
    _rates(folder / "rates.csv", accepted=0.6)
    _paired_and_calibration(folder)
    write_pages(results, tmp_path, STAMP)
    page = (tmp_path / "robustness_full_refined.md").read_text()
    assert "robustness_full/rates.csv is absent (run `snakemake robustness_full` first)" in page
    assert "| shape 1×, physics | caging_optimal | 90 %" not in page  # not the default run's


def test_a_partial_robustness_run_is_named_on_its_page(results: Path, tmp_path: Path) -> None:
    objects = robustness.object_set(demo=("box", "triangle"), random_per_group=6, n_mpeg7=0)
    assert len(objects) == 20  # the rates name 15 objects
    robustness.write_objects(results / "robustness/objects.json", objects)
    write_pages(results, tmp_path, STAMP)
    page = (tmp_path / "robustness.md").read_text()
    assert "**Partial run:** these tables rest on 15 of the 20 objects" in page
    robustness.write_objects(results / "robustness/objects.json", objects[:15])
    write_pages(results, tmp_path, STAMP)
    assert "Partial run" not in (tmp_path / "robustness.md").read_text()


def test_a_default_page_without_its_results_is_an_error(results: Path, tmp_path: Path) -> None:
    (results / "robustness/rates.csv").unlink()
    out = tmp_path / "pages"
    with pytest.raises(InputFileError, match=r"robustness/rates.csv: missing; page robustness"):
        write_pages(results, out, STAMP)
    assert not out.exists() or not list(out.iterdir())


def test_a_claims_file_without_its_columns_is_named(results: Path, tmp_path: Path) -> None:
    pd.DataFrame({"claim": ["x"]}).to_csv(results / "study/claims.csv", index=False)
    with pytest.raises(InputFileError, match=r"claims.csv: missing columns paper, measured"):
        write_pages(results, tmp_path / "pages", STAMP)


def test_the_stamp_names_the_checkout_commit(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    repo.mkdir()
    git = ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run([*git, "init", "-q"], check=True)
    (repo / "a.txt").write_text("a")
    subprocess.run([*git, "add", "a.txt"], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "a"], check=True)
    head = subprocess.run(
        [*git, "rev-parse", "--short=10", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert checkout_stamp(repo).commit == head
    (repo / "a.txt").write_text("b")
    assert checkout_stamp(repo).commit == f"{head} with uncommitted changes"
    assert checkout_stamp(tmp_path).commit.startswith("unknown")


def test_the_cli_writes_the_pages(results: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "pages"
    assert main(["report", "pages", "--results", str(results), "--out-dir", str(out)]) == 0
    assert "written: study, robustness, timings" in capsys.readouterr().out
    assert (out / "timings.md").exists()
    assert main(["report", "pages", "--results", str(tmp_path / "none"), "--out-dir", str(out)])
    assert "none/study/claims.csv: missing" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("seconds", "text"), [(4.24, "4.2 s"), (185, "3 min 5 s"), (4458, "1 h 14 min")]
)
def test_durations_read_like_the_readme(seconds: float, text: str) -> None:
    assert duration(seconds) == text
