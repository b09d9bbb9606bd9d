"""The formation study: formations, shards, rates with Wilson intervals, claims, the workflow."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from PIL import Image
from rerun.chunk import RrdReader

from cagepipe import shapes, study
from cagepipe.caging.cspace import Grid, offline_map
from cagepipe.caging.regions import cage_test
from cagepipe.cli import main
from cagepipe.geometry.formation import rectangle
from cagepipe.study.claims import tiny_or_thin_claim
from tests.paths import REPO

SMALL = REPO / "tests" / "configs" / "study-small.yaml"


def test_wilson_interval_matches_known_values_and_edges():
    low, high = study.wilson(np.array([0, 10, 5, 95]), np.array([10, 10, 10, 100]))
    np.testing.assert_allclose(low, [0.0, 0.722467, 0.236593, 0.888250], atol=1e-6)
    np.testing.assert_allclose(high, [0.277533, 1.0, 0.763407, 0.978456], atol=1e-6)
    assert study.wilson(np.array([0]), np.array([0])) == (0.0, 1.0)


def test_study_formations_are_the_4x5_grid_row_major_then_the_squares():
    f = study.study_formations([16, 32, 48, 64, 80], [10, 20, 30, 40], [16, 32])
    assert len(f) == 22
    assert [(x.w_mm, x.h_mm) for x in f[:6]] == [
        (16, 10),
        (32, 10),
        (48, 10),
        (64, 10),
        (80, 10),
        (16, 20),
    ]
    assert {x.kind for x in f[:20]} == {"basic"}
    assert [(x.kind, x.w_mm, x.h_mm) for x in f[20:]] == [("square", 16, 16), ("square", 32, 32)]
    assert len({x.id for x in f}) == 22


def test_sweep_has_225_formations_from_10_to_80_mm():
    f = study.sweep_formations(10, 80, 5)
    assert len(f) == 225
    assert sorted({x.w_mm for x in f}) == list(range(10, 85, 5))


def test_shared_meta_objects_give_the_verdicts_of_independent_tests():
    grid = Grid(60, 60, 24, 110.0)
    formations = study.study_formations([16, 48, 80], [10, 30])
    shape_set = shapes.random_set("b", 4, seed=9)
    results = study.run_shard(
        "random_b", shape_set.shapes, formations, finger_radius_mm=0.0, grid=grid
    )
    assert len(results) == 4 * 6
    for row in results.itertuples():
        shape = next(s for s in shape_set.shapes if s.id == row.shape_id)
        alone = cage_test(shape.polygon, offline_map(rectangle(row.w_mm, row.h_mm), grid))
        assert (alone.caged, alone.largest_region) == (row.caged, row.largest_region)


def test_a_formation_and_its_quarter_turn_give_the_same_verdicts():
    grid = Grid(60, 60, 24, 110.0)  # 24 θ slices: the quarter turn is a slice
    formations = [
        study.StudyFormation(f"w{w}-h{h}", "sweep", w, h)
        for w, h in ((20, 50), (50, 20), (15, 35), (35, 15))
    ]
    shape_set = shapes.random_set("c", 6, seed=4)
    r = study.run_shard("random_c", shape_set.shapes, formations, finger_radius_mm=0.0, grid=grid)
    pivot = r.pivot(index="shape_id", columns="formation_id", values="largest_region")
    assert (pivot["w20-h50"] == pivot["w50-h20"]).all()
    assert (pivot["w15-h35"] == pivot["w35-h15"]).all()


def _results(verdicts: dict[str, dict[str, list[int]]]) -> pd.DataFrame:
    """Shard-like results: verdicts[set][shape] = caged flags for the formations below."""
    formations = study.study_formations([20, 40], [10, 30], [20])
    rows = []
    for name, per_shape in verdicts.items():
        for shape_id, flags in per_shape.items():
            for f, caged in zip(formations, flags, strict=True):
                rows.append((name, shape_id, f.id, f.kind, f.w_mm, f.h_mm, bool(caged), 30, 1, 5.0))
    return pd.DataFrame(rows, columns=list(study.RESULT_COLUMNS))


#                 basic: (20,10) (40,10) (20,30) (40,30)  square (20,20)
VERDICTS = {
    "random_a": {"s1": [0, 0, 1, 0, 0], "s2": [1, 0, 0, 0, 1], "s3": [0, 0, 0, 0, 1]},
    "mpeg7": {"m1": [0, 0, 0, 1, 0], "m2": [0, 0, 1, 1, 0]},
}


def test_rate_tables_are_consistent_and_pool_every_set():
    t = study.study_tables(_results(VERDICTS), diameter_mm=80)
    basic = t["basic_rate"].set_index("set")
    assert basic.loc["random_a", ["n_shapes", "n_caged"]].tolist() == [3, 2]
    assert basic.loc["mpeg7", "rate"] == 1.0
    assert basic.loc["all", ["n_shapes", "n_caged"]].tolist() == [5, 4]
    assert ((basic["ci_low"] <= basic["rate"]) & (basic["rate"] <= basic["ci_high"])).all()
    rows = t["row_rate"]
    assert set(rows["h_mm"]) == {10, 30}
    for r in rows.itertuples():  # a row never beats the whole design
        assert r.rate <= basic.loc[r.set, "rate"]
    best = rows[rows["best"]].set_index("set")["h_mm"]
    assert best.to_dict() == {"random_a": 10, "mpeg7": 30, "all": 30}  # tie -> smaller h
    forms = t["formation_rate"]
    for r in forms[forms["kind"] == "basic"].itertuples():  # a formation never beats its row
        row = rows[(rows["set"] == r.set) & (rows["h_mm"] == r.h_mm)]
        assert r.rate <= row["rate"].iloc[0]
    comp = t["comparison"].set_index(["set", "design"])["rate"]
    assert comp["random_a", "Fig. 1(d) squares"] == pytest.approx(2 / 3)
    assert comp["mpeg7", "simplified (best row, w free)"] == 1.0
    assert t["failures"].to_dict("records") == [{"set": "random_a", "shape_id": "s3"}]


def _sweep_results() -> pd.DataFrame:
    rows = []
    for f in study.sweep_formations(10, 40, 10):
        for k in range(10):  # h = 30 cages all ten shapes, h = 20 nine, others five
            caged = k < {30: 10, 20: 9}.get(int(f.h_mm), 5) and f.w_mm == 40
            rows.append(("random_a", f"s{k}", f.id, f.kind, f.w_mm, f.h_mm, caged, 0, 0, 5.0))
    return pd.DataFrame(rows, columns=list(study.RESULT_COLUMNS))


def test_sweep_optimum_and_its_two_point_band():
    t = study.sweep_tables(_sweep_results(), diameter_mm=80)
    opt = t["sweep_optimum"].set_index("set").loc["random_a"]
    assert opt["best_h_mm"] == 30 and opt["best_h_over_D"] == pytest.approx(0.375)
    assert (opt["band_h_over_D_low"], opt["band_h_over_D_high"]) == (0.375, 0.375)
    assert opt["min_rate_h_over_D_quarter_to_half"] == pytest.approx(0.5)  # h = 40 in range
    fixed = t["sweep_fixed_h"]
    assert fixed.loc[fixed["set"] == "random_a", "rate"].tolist() == [0.5, 0.9, 1.0, 0.5]


def test_claims_are_computed_from_the_tables_with_plain_verdicts():
    t = study.study_tables(_results(VERDICTS), diameter_mm=80)
    sweep = study.sweep_tables(_sweep_results(), diameter_mm=80)
    claims = study.claims(t, sweep, diameter_mm=80).set_index("claim")
    assert claims.loc["mpeg7_easier_than_random", "verdict"] == "reproduced"  # 100 % vs 67 %
    assert claims.loc["basic_design_above_90", "verdict"] == "not reproduced"  # random_a 67 %
    assert "random_a 66.7 %" in claims.loc["basic_design_above_90", "measured"]
    assert claims.loc["ratio_8_to_3", "verdict"] == "reproduced"
    assert claims.loc["ratio_2_to_4_always_does", "verdict"] == "not reproduced"
    assert set(claims["verdict"]) <= {"reproduced", "not reproduced", "not tested"}


# random_a cages 3 of 3, random_b 1 of 3: pooled random 4 of 6 (67 %); MPEG-7 3 of 4 (75 %)
# lies above the pool but below the best group, so the two comparisons disagree.
POOLED = {
    "random_a": {"a1": [1, 0, 0, 0, 0], "a2": [0, 1, 0, 0, 0], "a3": [0, 0, 1, 0, 0]},
    "random_b": {"b1": [1, 0, 0, 0, 0], "b2": [0, 0, 0, 0, 0], "b3": [0, 0, 0, 0, 1]},
    "mpeg7": {"m1": [1, 0, 0, 0, 0], "m2": [0, 0, 1, 0, 0], "m3": [0, 1, 0, 0, 0], "m4": [0] * 5},
}


def test_mpeg7_is_compared_with_the_random_shapes_pooled_and_each_group_as_detail():
    t = study.study_tables(_results(POOLED), diameter_mm=80)
    sweep = study.sweep_tables(_sweep_results(), diameter_mm=80)
    claims = study.claims(t, sweep, diameter_mm=80).set_index("claim")
    pooled = claims.loc["mpeg7_easier_than_random"]
    assert pooled["verdict"] == "reproduced"  # 75 % > 4 / 6
    assert "random pooled (6 shapes) 66.7 %" in pooled["measured"]
    assert "mpeg7 75.0 %" in pooled["measured"]
    assert claims.loc["mpeg7_easier_than_random_a", "verdict"] == "not reproduced"  # 100 %
    assert claims.loc["mpeg7_easier_than_random_b", "verdict"] == "reproduced"  # 33 %
    low, high = study.wilson(np.array([4]), np.array([6]))
    assert f"[{100 * low[0]:.1f}, {100 * high[0]:.1f}]" in pooled["measured"]


def test_every_claim_names_the_sample_its_verdict_rests_on():
    t = study.study_tables(_results(POOLED), diameter_mm=80)
    sweep = study.sweep_tables(_sweep_results(), diameter_mm=80)
    claims = study.claims(t, sweep, diameter_mm=80, sweep_design="sweep_full")
    claims = claims.set_index("claim")
    assert claims.loc["basic_design_above_90", "sample"] == (
        "study: random_a 3, random_b 3, mpeg7 4 (10)"
    )
    for key in ("ratio_8_to_3", "ratio_2_to_4_always_does"):
        assert claims.loc[key, "sample"] == "sweep_full: 10 shapes per set (10)"


def _sizes(widths: dict[str, float]) -> pd.DataFrame:
    """Sizes of shapes whose minimum width is given; enclosing diameter 60 mm, area 1000 mm²."""
    return pd.DataFrame(
        [
            {
                "set": "random_c",
                "shape_id": k,
                "enclosing_diameter_mm": 60.0,
                "area_mm2": 1000.0,
                "minimum_width_mm": w,
            }
            for k, w in widths.items()
        ]
    )


def test_failures_thinner_than_the_caged_shapes_support_tiny_or_thin():
    caged = pd.DataFrame(
        {
            "set": "random_c",
            "shape_id": [f"s{i}" for i in range(12)],
            "caged": [True] * 10 + [False] * 2,
        }
    )
    widths = {f"s{i}": 20.0 + i for i in range(10)} | {"s10": 3.0, "s11": 4.0}
    t = study.size_tables(caged, _sizes(widths))
    per = t["failure_sizes"].set_index("outcome")
    assert per.loc["uncaged", "share_tiny_or_thin"] == 1.0
    assert per.loc["uncaged", "minimum_width_mm_median"] == pytest.approx(3.5)
    assert per.loc["caged", "n_shapes"] == 10
    # the 10 % quantile of 20..29 mm is 20.9 mm: only the 20 mm caged shape is thin
    assert per.loc["caged", "share_tiny_or_thin"] == pytest.approx(0.1)
    claim = tiny_or_thin_claim(t["failure_sizes"])
    assert claim[2] is True

    wide = widths | {"s10": 24.0, "s11": 27.0}  # failures as wide as the caged shapes
    t = study.size_tables(caged, _sizes(wide))
    assert t["failure_sizes"].set_index("outcome").loc["uncaged", "share_tiny_or_thin"] == 0.0
    assert tiny_or_thin_claim(t["failure_sizes"])[2] is False


def test_study_tables_with_shape_sizes_give_the_tiny_or_thin_claim():
    sizes = _sizes({"a1": 30.0})  # sizes of shapes outside the tables are ignored
    sizes = pd.concat(
        [
            sizes,
            pd.DataFrame(
                {
                    "set": ["random_b"] * 3,
                    "shape_id": ["b1", "b2", "b3"],
                    "enclosing_diameter_mm": [70.0, 20.0, 70.0],
                    "area_mm2": [900.0, 100.0, 800.0],
                    "minimum_width_mm": [25.0, 5.0, 4.0],
                }
            ),
        ]
    )
    t = study.study_tables(_results(POOLED), diameter_mm=80, sizes=sizes)
    shape_sizes = t["shape_sizes"].set_index("shape_id")
    assert set(shape_sizes.index) == {"b1", "b2", "b3"}
    assert not shape_sizes.loc["b2", "caged"] and shape_sizes.loc["b2", "tiny"]
    sweep = study.sweep_tables(_sweep_results(), diameter_mm=80)
    claims = study.claims(t, sweep, diameter_mm=80).set_index("claim")
    row = claims.loc["failures_tiny_or_thin"]
    assert row["verdict"] == "reproduced"
    assert row["measured"].startswith("random_b: 2 uncaged, 100.0 % tiny or thin")


def test_study_run_on_a_bad_shape_file_is_one_line_error(tmp_path, capsys):
    formations = tmp_path / "f.json"
    assert main(["study", "formations", "--out", str(formations)]) == 0
    bad = tmp_path / "bad.parquet"
    bad.write_text("nope")
    out = tmp_path / "shard.parquet"
    argv = [
        "study",
        "run",
        "--shapes",
        str(bad),
        "--formations",
        str(formations),
        "--out",
        str(out),
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("cagepipe study: error:") and "bad.parquet" in err[0]
    assert not out.exists()


# --- the workflow, end to end on the small config --------------------------------------------


def _snakemake(workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        "-s",
        str(REPO / "Snakefile"),
        "--directory",
        str(workdir),
        *args,
    ]
    run = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    if check and run.returncode != 0:
        raise AssertionError(f"snakemake failed:\n{run.stdout[-3000:]}\n{run.stderr[-3000:]}")
    return run


def _silhouettes(folder: Path) -> None:
    """Eight small GIF silhouettes of two classes (ellipses and crosses) in MPEG-7 naming."""
    folder.mkdir()
    yy, xx = np.mgrid[:64, :64]
    for i in range(1, 5):
        ellipse = ((xx - 32) / (10 + 4 * i)) ** 2 + ((yy - 32) / 12) ** 2 <= 1
        cross = ((abs(xx - 32) < 4 + i) & (abs(yy - 32) < 24)) | (
            (abs(yy - 32) < 4 + i) & (abs(xx - 32) < 24)
        )
        for name, mask in ((f"ellipse-{i}", ellipse), (f"cross-{i}", cross)):
            Image.fromarray(np.where(mask, 255, 0).astype(np.uint8)).save(folder / f"{name}.gif")


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    """The small config run end to end (targets study, sweep, claims) in a fresh folder."""
    work = tmp_path_factory.mktemp("study-small")
    _silhouettes(work / "mpeg7")
    extra = work / "local.yaml"
    extra.write_text(yaml.safe_dump({"shapes": {"mpeg7_dir": str(work / "mpeg7")}}))
    _snakemake(
        work, "--configfile", str(SMALL), str(extra), "--cores", "2", "study", "sweep", "claims"
    )
    return work


@pytest.mark.slow
def test_small_study_runs_end_to_end_with_consistent_tables(small_study):
    tables = small_study / "results" / "study" / "tables"
    basic = pd.read_csv(tables / "basic_rate.csv")
    assert list(basic.columns) == ["set", "n_shapes", "n_caged", "rate", "ci_low", "ci_high"]
    assert list(basic["set"]) == ["random_a", "random_b", "random_c", "mpeg7", "all"]
    assert (basic["n_shapes"] == [6, 6, 6, 6, 24]).all()
    assert basic["rate"].between(0, 1).all()
    assert ((basic["ci_low"] <= basic["rate"]) & (basic["rate"] <= basic["ci_high"])).all()
    rows = pd.read_csv(tables / "row_rate.csv")
    assert {"set", "h_mm", "h_over_D", "rate", "ci_low", "ci_high", "best"} <= set(rows.columns)
    top = basic.set_index("set")["rate"]
    assert all(r.rate <= top[r.set] + 1e-12 for r in rows.itertuples())
    assert rows.groupby("set")["best"].sum().eq(1).all()
    forms = pd.read_csv(tables / "formation_rate.csv")
    assert len(forms) == 5 * 25  # 20 basic + 5 squares, per set and pooled
    failures = pd.read_csv(tables / "failures.csv")
    expected = (basic["n_shapes"] - basic["n_caged"])[basic["set"] != "all"].sum()
    assert len(failures) == expected
    sizes = pd.read_csv(tables / "shape_sizes.csv")
    assert len(sizes) == 24 and sizes["caged"].sum() == basic.set_index("set").loc["all", "n_caged"]
    for name in (
        "fig08_basic_rate",
        "fig08_failures",
        "fig08_failure_sizes",
        "fig09_10_rows",
        "fig11_formations",
        "comparison",
    ):
        assert (small_study / "results" / "study" / "figures" / f"{name}.png").stat().st_size
    sweep = small_study / "results" / "study" / "sweep"
    assert len(pd.read_csv(sweep / "tables" / "sweep_rate.csv")) == 5 * 16
    assert (sweep / "figures" / "sweep_heatmap.png").stat().st_size
    claims = pd.read_csv(small_study / "results" / "study" / "claims.csv")
    # 7 claims, the detail rows of MPEG-7 against each random group, the failure sizes
    assert len(claims) == 7 + 3 + 1
    assert claims["sample"].str.startswith(("study: 6 shapes per set", "sweep: 4 shapes")).all()
    assert set(claims["verdict"]) <= {"reproduced", "not reproduced", "not tested"}
    text = (small_study / "results" / "study" / "claims.md").read_text()
    assert all(c in text for c in claims["claim"])
    for shard in (small_study / "results" / "study" / "random_a").glob("*.parquet"):
        assert len(pd.read_parquet(shard)) == 6 * 25


@pytest.mark.slow
def test_small_study_report_holds_the_figures(small_study):
    report = small_study / "report.zip"
    _snakemake(
        small_study, "--configfile", str(SMALL), "--report", str(report), "study", "sweep", "claims"
    )
    assert report.stat().st_size > 10_000


@pytest.mark.slow
def test_rerun_summary_and_failure_examples(small_study, tmp_path, monkeypatch):
    monkeypatch.delenv("RERUN", raising=False)
    res = small_study / "results"
    shards = sorted(str(p) for p in (res / "study" / "random_c").glob("*.parquet"))
    shape_file = str(res / "shapes" / "random_c.parquet")
    argv = [
        "study",
        "rerun",
        "--shards",
        *shards,
        "--shapes",
        shape_file,
        "--formations",
        str(res / "study" / "formations.json"),
        "--examples",
        "1",
        "--out",
        str(tmp_path / "s.rrd"),
        "--failures-dir",
        str(tmp_path / "fail"),
    ]
    assert main(argv) == 0
    entities = {ch.entity_path for ch in RrdReader(tmp_path / "s.rrd").stream()}
    assert {"/summary/rate_per_formation", "/summary/basic_grid"} <= entities
    failures = list((tmp_path / "fail").glob("*.rrd"))
    caged = pd.read_csv(res / "study" / "tables" / "basic_rate.csv").set_index("set")
    assert len(failures) == min(1, 6 - caged.loc["random_c", "n_caged"])
    for rrd in failures:
        entities = {ch.entity_path for ch in RrdReader(rrd).stream()}
        assert {"/world/plate/object", "/cspace/slice"} <= entities


def test_full_study_dry_run_plans_every_shard(tmp_path):
    config = str(REPO / "workflow" / "config.yaml")
    run = _snakemake(tmp_path, "--configfile", config, "-n", "study", "--quiet", "rules")
    words = (line.split() for line in run.stdout.splitlines())
    counts = {w[0]: int(w[1]) for w in words if len(w) == 2 and w[1].isdigit()}
    # 3 x 1000 random + 1100 MPEG-7 shapes in shards of 125: 8 + 8 + 8 + 9
    assert counts["study_shard"] == 33
    assert counts["shapes_random"] == 3 and counts["shapes_mpeg7"] == 1


def test_full_sweep_shards_every_shape_and_stays_out_of_rule_all(tmp_path):
    config = str(REPO / "workflow" / "config.yaml")

    def counts(*targets):
        run = _snakemake(tmp_path, "--configfile", config, "-n", *targets, "--quiet", "rules")
        words = (line.split() for line in run.stdout.splitlines())
        return {w[0]: int(w[1]) for w in words if len(w) == 2 and w[1].isdigit()}

    # 3 x 1000 random + 1100 MPEG-7 shapes in shards of 100: 10 + 10 + 10 + 11
    full = counts("sweep_full")
    assert full["sweep_full_shard"] == 41 and full["sweep_full_claims"] == 1
    assert "sweep_full_shard" not in counts()


def test_missing_mpeg7_folder_falls_back_to_the_download_rule_or_one_clear_error(tmp_path):
    config = str(REPO / "workflow" / "config.yaml")
    missing = tmp_path / "no-such-folder"
    fetch = tmp_path / "fetch.yaml"
    fetch.write_text(yaml.safe_dump({"shapes": {"mpeg7_dir": str(missing)}}))
    run = _snakemake(
        tmp_path, "--configfile", config, str(fetch), "-n", "results/shapes/mpeg7.parquet"
    )
    assert "mpeg7_download" in run.stdout
    neither = tmp_path / "neither.yaml"
    neither.write_text(yaml.safe_dump({"shapes": {"mpeg7_dir": str(missing), "mpeg7_url": None}}))
    run = _snakemake(tmp_path, "--configfile", config, str(neither), "-n", "shapes", check=False)
    assert run.returncode != 0
    assert (
        f"MPEG-7 folder {missing} not found and shapes.mpeg7_url is null" in run.stdout + run.stderr
    )
