"""The certified sample of the study's cages: stratified seeded draws, chunks, the shares of
proofs, the certified rates next to the plain ones and the claims on them."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from cagepipe import study
from cagepipe.caging.certify import Refinement
from cagepipe.errors import InputFileError
from cagepipe.study.certification.samples import sample_caged, sample_chunk
from cagepipe.study.certification.shares import certified_shares
from tests.tiny_study import GRID, write_tiny_study

COARSE = Refinement(floor_cell_mm=1.0, floor_dtheta_deg=2.0, polish_levels=0)


def _caged_results(per_row: dict[str, dict[float, int]]) -> pd.DataFrame:
    """Shard-like rows: per_row[set][h] caged basic verdicts (w = 16 + index), plus one
    uncaged basic row and one caged square row per set that the sample must never draw."""
    rows = []
    for name, rows_h in per_row.items():
        for h, n in rows_h.items():
            for k in range(n):
                w = 16.0 + k
                rows.append((name, f"{name}-{k}", f"basic-w{w:g}-h{h:g}", "basic", w, h, True))
        rows.append((name, f"{name}-x", "basic-w16-h10", "basic", 16.0, 10.0, False))
        rows.append((name, f"{name}-y", "square-w16-h16", "square", 16.0, 16.0, True))
    df = pd.DataFrame(rows, columns=list(study.RESULT_COLUMNS[:7]))
    return df.assign(largest_region=100, n_regions=1, test_ms=1.0)


def test_the_sample_splits_each_set_evenly_over_its_rows_and_draws_only_caged_basic_verdicts():
    results = _caged_results({"random_a": {10.0: 50, 20.0: 50, 30.0: 2}, "mpeg7": {30.0: 40}})
    sample = sample_caged(results, per_set=12)
    counts = sample.groupby(["set", "h_mm"]).size().to_dict()
    # 12 over 3 rows is 4 each; the 2-verdict row gives all it has
    assert counts == {
        ("mpeg7", 30.0): 12,
        ("random_a", 10.0): 4,
        ("random_a", 20.0): 4,
        ("random_a", 30.0): 2,
    }
    assert sample["caged"].all() and (sample["kind"] == "basic").all()
    assert not sample.duplicated(["set", "shape_id", "formation_id"]).any()


def test_the_sample_is_seeded_and_a_stratum_does_not_depend_on_the_others():
    results = _caged_results({"random_a": {10.0: 60, 20.0: 60}})
    one = sample_caged(results, per_set=10, seed=3)
    assert one.equals(sample_caged(results, per_set=10, seed=3))
    assert not one.equals(sample_caged(results, per_set=10, seed=4))
    more = _caged_results({"random_a": {10.0: 60, 20.0: 60}, "random_b": {10.0: 60}})
    again = sample_caged(more, per_set=10, seed=3)
    assert again[again["set"] == "random_a"].reset_index(drop=True).equals(one)
    with pytest.raises(InputFileError, match="per_set = 0 is out of range; valid: >= 1"):
        sample_caged(results, per_set=0)


def test_shares_per_stratum_are_plain_and_pooled_shares_weight_the_strata_by_size():
    # random_a: row 10 has 900 caged verdicts, row 30 only 100; each row got 4 draws
    certified = pd.DataFrame(
        {
            "set": ["random_a"] * 8 + ["mpeg7"] * 2,
            "h_mm": [10.0] * 4 + [30.0] * 4 + [30.0] * 2,
            "stratum_caged": [900] * 4 + [100] * 4 + [50] * 2,
            "proof": ["cage"] * 4 + ["escape", "escape", "escape", "undecided", "cage", "cage"],
        }
    )
    t = certified_shares(certified).set_index(["set", "h_mm"])
    row = t.loc[("random_a", 30.0)]
    assert row[["n_cage", "n_escape", "n_undecided"]].tolist() == [0, 3, 1]
    low, high = study.wilson(np.array([3]), np.array([4]))
    assert row[["escape_ci_low", "escape_ci_high"]].tolist() == pytest.approx([low[0], high[0]])
    every_row = t.loc[("random_a", np.nan)]
    assert every_row["n_certified"] == 8 and every_row["n_cage"] == 4
    assert every_row["share_cage"] == pytest.approx(0.9)  # not 4 of 8
    assert every_row["share_escape"] == pytest.approx(0.075)
    assert every_row["cage_ci_low"] < 0.9 < every_row["cage_ci_high"]
    pooled = t.loc[("all", 30.0)]  # random_a 0 of 4 (100 verdicts), mpeg7 2 of 2 (50)
    assert pooled["n_certified"] == 6 and pooled["share_cage"] == pytest.approx(1 / 3)
    shares = t[["share_cage", "share_escape", "share_undecided"]].sum(axis=1)
    assert np.allclose(shares, 1.0)


def test_certified_rate_is_the_rate_times_the_cage_share_with_undecided_as_the_upper_bound():
    from cagepipe.study.certification.rates import MIN_FORMATION_VERDICTS, certified_rate_tables

    n = MIN_FORMATION_VERDICTS
    # random_a row 20: 2n verdicts of one formation, half cages, a quarter undecided
    proofs = ["cage"] * n + ["undecided"] * (n // 2) + ["escape"] * (n - n // 2)
    certified = pd.DataFrame(
        {
            "set": "random_a",
            "h_mm": 20.0,
            "formation_id": ["basic-w32-h20"] * (2 * n - 1) + ["basic-w48-h20"],
            "stratum_caged": 400,
            "proof": proofs,
        }
    )
    rate = {"n_shapes": 100, "n_caged": 80, "rate": 0.8, "ci_low": 0.7, "ci_high": 0.9}
    sets = ("random_a", "all")
    tables = {
        "basic_rate": pd.DataFrame([{"set": s, **rate} for s in sets]),
        "row_rate": pd.DataFrame(
            [{"set": s, "h_mm": h, **rate} for s in sets for h in (20.0, 30.0)]
        ),
        "formation_rate": pd.DataFrame(
            [
                {"set": s, "formation_id": f"basic-w{w}-h20", "kind": "basic", "w_mm": w, **rate}
                for s in sets
                for w in (32, 48)
            ]
        ),
    }
    out = certified_rate_tables(tables, certified)
    rows = out["certified_row_rate"].set_index(["set", "h_mm"])
    r = rows.loc[("random_a", 20.0)]
    assert r["share_cage"] == 0.5 and r["certified_rate"] == pytest.approx(0.4)
    assert r["certified_rate_upper"] == pytest.approx(0.8 * (n + n // 2) / (2 * n))
    assert r["certified_ci_low"] == pytest.approx(0.7 * r["cage_ci_low"])
    assert r["certified_ci_high"] == pytest.approx(0.9 * r["cage_ci_high"])
    assert rows.loc[("random_a", 30.0), "n_certified"] == 0
    assert np.isnan(rows.loc[("random_a", 30.0), "certified_rate"])
    basic = out["certified_basic_rate"].set_index("set")
    assert basic.loc["all", "certified_rate"] == pytest.approx(0.4)
    forms = out["certified_formation_rate"].set_index(["set", "formation_id"])
    assert forms.loc[("random_a", "basic-w32-h20"), "n_certified"] == 2 * n - 1
    assert forms.loc[("random_a", "basic-w32-h20"), "certified_rate"] > 0.4
    # one sampled verdict is too few for a formation's own rate
    assert forms.loc[("random_a", "basic-w48-h20"), "n_certified"] == 1
    assert np.isnan(forms.loc[("random_a", "basic-w48-h20"), "certified_rate"])


def test_certified_claims_hold_fail_or_stay_undetermined_with_the_undecided_verdicts():
    from cagepipe.study.certified_claims import certified_basic_claim, certified_ratio_claim

    def basic(low: float, high: float) -> pd.DataFrame:
        cols = {"rate": 0.95, "ci_low": 0.9, "ci_high": 0.97, "n_shapes": 100, "n_certified": 8}
        cols |= {"certified_ci_low": low - 0.05, "certified_ci_high": high}
        return pd.DataFrame(
            [
                {"set": "random_a", **cols, "certified_rate": 0.93, "certified_rate_upper": 0.95},
                {"set": "mpeg7", **cols, "certified_rate": low, "certified_rate_upper": high},
                {"set": "all", **cols, "certified_rate": low, "certified_rate_upper": high},
            ]
        )

    verdicts = [certified_basic_claim(basic(lo, hi))[2] for lo, hi in ((0.92, 0.95), (0.8, 0.85))]
    assert verdicts == ["reproduced", "not reproduced"]
    key, _, ok, measured, sample = certified_basic_claim(basic(0.8, 0.95))
    assert (key, ok) == ("basic_design_above_90_certified", "undetermined")
    assert "mpeg7 plain 95.0 %, certified 80.0 %" in measured
    assert sample == "study: 100 shapes per set (200); certified: 8 verdicts per set (16)"

    fixed = pd.DataFrame(
        {"set": "all", "h_mm": [20.0, 30.0], "h_over_D": [0.25, 0.375], "rate": [0.9, 0.88]}
    )

    def shares(cage30: float, undecided30: float) -> pd.DataFrame:
        return pd.DataFrame(
            {
                "set": "all",
                "h_mm": [20.0, 30.0, np.nan],
                "share_cage": [0.5, cage30, 0.5],
                "share_undecided": [0.1, undecided30, 0.1],
            }
        )

    # h = 20: 45..54 %; h = 30 at 3/8 must come within 2 points of the best
    assert certified_ratio_claim(fixed, shares(0.6, 0.1))[2] == "reproduced"  # 52.8..61.6 %
    assert certified_ratio_claim(fixed, shares(0.3, 0.05))[2] == "not reproduced"  # 26.4..30.8
    assert certified_ratio_claim(fixed, shares(0.4, 0.3))[2] == "undetermined"  # 35.2..61.6
    no_third = shares(0.6, 0.1).assign(h_mm=[20.0, 40.0, np.nan])
    assert certified_ratio_claim(fixed, no_third)[2] is None


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    """Two tiny random sets with two shards each on a coarse grid, as files (shapes, formations,
    shards), and their results."""
    folder = tmp_path_factory.mktemp("certified")
    files, results = write_tiny_study(folder, {"a": 5, "b": 2})
    return folder, files, results


def test_chunks_of_the_sample_concatenated_are_the_sample():
    results = _caged_results({"random_a": {10.0: 30, 20.0: 30}, "mpeg7": {10.0: 3}})
    sample = sample_caged(results, per_set=9, seed=2)
    chunks = [sample_chunk(sample, chunk=k, chunk_size=4) for k in range(4)]
    assert [len(c) for c in chunks] == [4 + 3, 4, 1, 0]  # mpeg7 has 3 caged verdicts only
    joined = pd.concat(chunks).sort_values(["set", "h_mm", "shape_id", "formation_id"])
    pd.testing.assert_frame_equal(
        joined.drop(columns="chunk").reset_index(drop=True), sample.reset_index(drop=True)
    )
    assert sample.set_index(["set", "h_mm"])["stratum_caged"].to_dict() == {
        ("mpeg7", 10.0): 3,
        ("random_a", 10.0): 30,
        ("random_a", 20.0): 30,
    }
    with pytest.raises(InputFileError, match="chunk -1, chunk size 4 out of range"):
        sample_chunk(sample, chunk=-1, chunk_size=4)


def test_the_sharded_certified_sample_equals_the_unsharded_one(tiny_study, tmp_path):
    from cagepipe.study.certification.files import certify_file
    from cagepipe.study.certification.verdict import PROOFS
    from cagepipe.study.certification.verdicts import read_certified

    folder, files, results = tiny_study
    kw = {"per_set": 3, "seed": 1, "refinement": COARSE}
    whole = tmp_path / "whole.parquet"
    certify_file(files["shards"], files["shapes"], folder / "formations.json", whole, **kw)
    parts = []
    for name in ("random_a", "random_b"):  # one job per set and chunk, as the workflow runs
        shards = [p for p in files["shards"] if p.name.startswith(name)]
        shape = [p for p in files["shapes"] if p.stem == name]
        for k in range(2):
            parts.append(tmp_path / f"{name}-{k}.parquet")
            out = certify_file(
                shards, shape, folder / "formations.json", parts[-1], chunk=k, chunk_size=2, **kw
            )
            assert out["verdicts"] == len(pd.read_parquet(parts[-1]))
    timing = ["certify_ms", "verdict_ms", "chunk"]
    keys = ["set", "h_mm", "shape_id", "formation_id"]
    one = read_certified([whole]).drop(columns=timing).sort_values(keys, ignore_index=True)
    many = read_certified(parts).drop(columns=timing).sort_values(keys, ignore_index=True)
    pd.testing.assert_frame_equal(one, many)
    assert len(one) == len(sample_caged(results, per_set=3, seed=1)) >= 5  # chunk 1 not empty
    assert one["proof"].isin(PROOFS).all()
    assert (one["error"] == "").all() and one["resolution_mm"].gt(0).all()


def test_a_verdict_the_grid_does_not_cage_is_recorded_undecided_with_its_reason(tiny_study):
    from cagepipe import shapes
    from cagepipe.study.certification.verdicts import certify_sample, read_certified

    _, files, results = tiny_study
    uncaged = results[(results["kind"] == "basic") & ~results["caged"]].head(1)
    assert len(uncaged) == 1
    sets = [shapes.read_shape_set(p) for p in files["shapes"]]
    kw = {"finger_radius_mm": 0.0, "grid": GRID, "n_b": 25, "refinement": COARSE}
    out = certify_sample(uncaged, sets, **kw)
    assert out["proof"].tolist() == ["undecided"] and not out["seeded"].iloc[0]
    assert "is not caged on" in out["error"].iloc[0]
    with pytest.raises(InputFileError, match="not version-1 certified verdicts"):
        read_certified(files["shards"][:1])


def test_the_proven_cage_claim_fails_on_one_proven_escape_and_names_its_sample():
    from cagepipe.study.certified_claims import proven_cage_claim

    proofs = pd.DataFrame(
        {"set": ["random_a"] * 3 + ["mpeg7"] * 3, "h_mm": [10.0] * 6, "proof": ["cage"] * 6}
    )
    key, _, ok, measured, sample = proven_cage_claim(certified_shares(proofs))
    assert (key, ok) == ("plain_rule_cages_are_cages", True)
    assert sample == "certified: 3 verdicts per set (6)"
    assert measured.startswith("random_a: cage 100.0 %")
    proofs.loc[4, "proof"] = "escape"
    _, _, ok, measured, _ = proven_cage_claim(certified_shares(proofs))
    assert ok is False and "mpeg7: cage 66.7 %" in measured and "escape 33.3 %" in measured


def test_a_second_pass_with_more_rounds_reruns_only_the_undecided_verdicts(tiny_study):
    from dataclasses import replace

    from cagepipe import shapes
    from cagepipe.study.certification.verdicts import certify_sample

    _, files, results = tiny_study
    sample = sample_caged(results, per_set=3, seed=1)
    sets = [shapes.read_shape_set(p) for p in files["shapes"]]
    kw = {"finger_radius_mm": 0.0, "grid": GRID, "n_b": 25, "refinement": COARSE}
    first = certify_sample(sample, sets, **kw)
    again = certify_sample(sample, sets, retry=replace(COARSE, max_rounds=17), **kw)
    undecided = (first["proof"] == "undecided").to_numpy()
    assert undecided.any() and not undecided.all()
    assert (again["passes"] == np.where(undecided, 2, 1)).all()
    assert again["proof"][~undecided].tolist() == first["proof"][~undecided].tolist()
