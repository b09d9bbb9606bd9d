"""Design-level certification: a shape is caged by a design when one of its plain-caged
formations is a proven cage; the shape sample, its chunks, the rates and the claims on them."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from cagepipe import shapes, study
from cagepipe.caging.certify import Refinement
from cagepipe.caging.cspace import Grid
from cagepipe.errors import InputFileError
from cagepipe.study.certification.designs import (
    certify_designs,
    design_formations,
    design_proof,
    design_row,
    read_design_proofs,
)
from cagepipe.study.certification.files import certify_file
from cagepipe.study.certification.rates import design_rate_table
from cagepipe.study.certification.samples import sample_chunk, sample_shapes
from cagepipe.study.certification.verdict import PROOF_ONLY
from cagepipe.study.certification.verdicts import certify_sample
from tests.tiny_study import GRID, write_tiny_study

COARSE = Refinement(floor_cell_mm=1.0, floor_dtheta_deg=2.0, polish_levels=0)
STUDY_GRID = Grid(150, 150, 144, 100.0)


def test_one_proven_cage_makes_the_design_a_cage_and_only_all_escapes_an_escape():
    assert design_proof(["escape", "escape", "cage", "undecided"]) == "cage"
    assert design_proof(["escape", "escape"]) == "escape"
    assert design_proof(["escape", "undecided"]) == "undecided"
    assert design_proof(["undecided"]) == "undecided"
    assert design_proof(["escape", "marginal"]) == "marginal"  # a thin escape, no cage
    assert design_proof(["marginal", "undecided"]) == "undecided"
    assert design_proof(["marginal", "cage"]) == "cage"
    assert design_proof([]) == "escape"  # the plain rule cages the shape with no formation
    with pytest.raises(InputFileError, match=r"unknown answers \['caged'\]"):
        design_proof(["caged"])


def test_design_names_are_basic_or_a_row_height_and_select_their_formations():
    assert design_row("basic") is None and design_row("h30") == 30.0 and design_row("h12.5") == 12.5
    for bad in ("h", "h-3", "row30", "h0"):
        with pytest.raises(InputFileError, match="valid: 'basic' or a row 'h<mm>'"):
            design_row(bad)
    rows = pd.DataFrame(
        {
            "formation_id": ["basic-w16-h30", "sweep-w15-h30", "square-w30-h30", "sweep-w15-h20"],
            "kind": ["basic", "sweep", "square", "sweep"],
            "h_mm": [30.0, 30.0, 30.0, 20.0],
        }
    )
    assert (
        design_formations(rows, "h30")["formation_id"].tolist() == rows["formation_id"][:2].tolist()
    )
    assert design_formations(rows, "basic")["formation_id"].tolist() == ["basic-w16-h30"]


def _shard_rows(n_shapes: dict[str, int]) -> pd.DataFrame:
    rows = [
        (name, f"{name}-{k:04d}", f"basic-w16-h{h}", "basic", 16.0, float(h), k % 2 == 0)
        for name, n in n_shapes.items()
        for k in range(n)
        for h in (10, 20)
    ]
    df = pd.DataFrame(rows, columns=list(study.RESULT_COLUMNS[:7]))
    return df.assign(largest_region=100, n_regions=1, test_ms=1.0)


def test_the_shape_sample_is_seeded_takes_uncaged_shapes_too_and_grows_by_extension():
    results = _shard_rows({"random_a": 40, "mpeg7": 7})
    ten = sample_shapes(results, per_set=10, seed=3)
    assert ten.groupby("set").size().to_dict() == {"mpeg7": 7, "random_a": 10}
    assert ten.set_index("set")["set_shapes"].groupby(level=0).first().to_dict() == {
        "mpeg7": 7,
        "random_a": 40,
    }
    assert not ten.duplicated(["set", "shape_id"]).any()
    assert ten.equals(sample_shapes(results, per_set=10, seed=3))
    assert not ten.equals(sample_shapes(results, per_set=10, seed=4))
    # both caged and uncaged shapes are drawn (a rate's sample, not a sample of cages)
    caged = results.groupby("shape_id")["caged"].any()
    assert caged.loc[ten["shape_id"]].nunique() == 2
    # a larger sample extends the smaller one, and a set's draw ignores the other sets
    twenty = sample_shapes(results, per_set=20, seed=3)
    a = twenty[twenty["set"] == "random_a"].head(10).reset_index(drop=True)
    assert a.equals(ten[ten["set"] == "random_a"].reset_index(drop=True))
    alone = sample_shapes(results[results["set"] == "random_a"], per_set=10, seed=3)
    assert alone.equals(ten[ten["set"] == "random_a"].reset_index(drop=True))
    chunks = [sample_chunk(twenty, chunk=k, chunk_size=8) for k in range(4)]
    assert [len(c) for c in chunks] == [8 + 7, 8, 4, 0]
    joined = pd.concat(chunks).drop(columns="chunk").sort_values(["set", "shape_id"])
    assert joined.reset_index(drop=True).equals(
        twenty.sort_values(["set", "shape_id"]).reset_index(drop=True)
    )
    with pytest.raises(InputFileError, match="per_set = 0 is out of range; valid: >= 1"):
        sample_shapes(results, per_set=0)


def _proofs(name: str, proofs: list[str], set_shapes: int, plain: list[bool] | None = None):
    plain = [p != "escape" for p in proofs] if plain is None else plain
    return pd.DataFrame(
        {
            "set": name,
            "shape_id": [f"{name}-{k}" for k in range(len(proofs))],
            "design": "basic",
            "h_mm": np.nan,
            "set_shapes": set_shapes,
            "plain_caged": plain,
            "proof": proofs,
            "tried": 1,
            "error": "",
            "cpu_ms": 10.0,
        }
    )


def test_the_design_rate_is_the_proven_cage_share_with_undecided_as_the_upper_value():
    a = _proofs("random_a", ["cage"] * 6 + ["undecided"] * 2 + ["escape"] * 2, 1000)
    b = _proofs("mpeg7", ["cage"] * 2 + ["escape"] * 8, 3000, plain=[True] * 9 + [False])
    t = design_rate_table(pd.concat([a, b], ignore_index=True)).set_index("set")
    r = t.loc["random_a"]
    assert (r["n_shapes"], r["n_cage"], r["n_undecided"], r["n_escape"]) == (10, 6, 2, 2)
    assert r["certified_rate"] == pytest.approx(0.6)
    assert r["certified_rate_upper"] == pytest.approx(0.8)
    assert r["plain_rate"] == pytest.approx(0.8) and r["share_undecided"] == pytest.approx(0.2)
    low, high = study.wilson(np.array([6]), np.array([10]))
    assert [r["certified_ci_low"], r["certified_ci_high"]] == pytest.approx([low[0], high[0]])
    assert t.loc["mpeg7", "plain_rate"] == pytest.approx(0.9)
    pooled = t.loc["all"]  # the sets weighted by their shapes: 1 : 3, not by the sample
    assert pooled["certified_rate"] == pytest.approx(0.25 * 0.6 + 0.75 * 0.2)
    assert pooled["certified_rate_upper"] == pytest.approx(0.25 * 0.8 + 0.75 * 0.2)
    assert pooled["n_shapes"] == 20 and pooled["set_shapes"] == 4000
    assert pooled["certified_ci_low"] < pooled["certified_rate"] < pooled["certified_ci_high"]


def _design_table(rates: dict[tuple[str, str], tuple[float, float]]) -> pd.DataFrame:
    """certified_design_rate rows: (design, set) → (certified_rate, certified_rate_upper)."""
    rows = []
    for (design, name), (low, high) in rates.items():
        rows.append(
            {
                "design": design,
                "h_mm": np.nan if design == "basic" else design_row(design),
                "set": name,
                "n_shapes": 100,
                "plain_rate": 0.97,
                "certified_rate": low,
                "certified_ci_low": low - 0.05,
                "certified_ci_high": low + 0.05,
                "certified_rate_upper": high,
                "share_undecided": high - low,
            }
        )
    return pd.DataFrame(rows)


def test_the_basic_design_claim_on_design_level_rates_holds_fails_or_stays_undetermined():
    from cagepipe.study.certified_claims import design_basic_claim

    def verdict(mpeg7: tuple[float, float]) -> str:
        t = _design_table(
            {
                ("basic", "random_a"): (0.93, 0.96),
                ("basic", "mpeg7"): mpeg7,
                ("basic", "all"): (0.9, 0.95),
                ("h30", "all"): (0.5, 0.6),
            }
        )
        return design_basic_claim(t)[2]

    assert verdict((0.92, 0.95)) == "reproduced"
    assert verdict((0.80, 0.85)) == "not reproduced"
    assert verdict((0.80, 0.95)) == "undetermined"
    t = _design_table({("basic", "random_a"): (0.93, 0.96), ("basic", "all"): (0.93, 0.96)})
    key, _, _, measured, sample = design_basic_claim(t)
    assert key == "basic_design_above_90_certified"
    assert "random_a certified 93.0 % [88.0, 98.0] (undecided as cages 96.0 %; plain 97.0 %)" in (
        measured
    )
    assert sample == "certified_design: 100 shapes per set (100)"


def test_the_8_to_3_claim_on_design_level_rows_compares_h_3d_8_with_the_best_row():
    from cagepipe.study.certified_claims import design_ratio_claim

    def verdict(h30: tuple[float, float]) -> str | None:
        rows = {("h20", "all"): (0.50, 0.60), ("h30", "all"): h30, ("h40", "all"): (0.3, 0.4)}
        return design_ratio_claim(_design_table(rows), diameter_mm=80.0)[2]

    assert verdict((0.49, 0.61)) == "reproduced"  # within 2 points of h = 20 mm either way
    assert verdict((0.40, 0.50)) == "not reproduced"
    assert verdict((0.40, 0.70)) == "undetermined"
    no_third = _design_table({("h20", "all"): (0.5, 0.6), ("h40", "all"): (0.3, 0.4)})
    assert design_ratio_claim(no_third, diameter_mm=80.0)[2] is None
    assert design_ratio_claim(_design_table({("basic", "all"): (0.5, 0.6)}), diameter_mm=80) is None
    rows = _design_table({("h20", "all"): (0.5, 0.6), ("h30", "all"): (0.4, 0.45)})
    measured, sample = design_ratio_claim(rows, diameter_mm=80.0)[3:]
    assert "best certified h = 20 mm (undecided as not caged), 20 mm (as caged)" in measured
    assert sample.endswith("rows h = 20/30 mm")


def test_claims_judge_the_certified_rows_on_design_level_rates_and_keep_the_product_as_detail():
    from cagepipe.study.claims import claims

    sets = ["random_a", "all"]
    rate = {"n_shapes": 100, "n_caged": 95, "rate": 0.95, "ci_low": 0.9, "ci_high": 0.98}
    study_tables = {
        "basic_rate": pd.DataFrame([{"set": s, **rate} for s in sets]),
        "row_rate": pd.DataFrame(
            [{"set": s, "h_mm": h, "best": h == 30, **rate} for s in sets for h in (10, 20, 30)]
        ),
        "comparison": pd.DataFrame(
            [{"set": s, "design": d, **rate} for s in sets for d in ("simplified", "Fig. 1(d)")]
        ),
        "certified_basic_rate": pd.DataFrame(
            [
                {"set": s, **rate, "n_certified": 50, "certified_rate": 0.4}
                | {"certified_ci_low": 0.3, "certified_ci_high": 0.5, "certified_rate_upper": 0.7}
                for s in sets
            ]
        ),
        "certified_design_rate": _design_table(
            {("basic", "random_a"): (0.93, 0.97), ("basic", "all"): (0.93, 0.97)}
        ),
    }
    optimum = {"n_shapes": 25, "best_h_mm": 30.0, "best_h_over_D": 0.375, "best_rate": 0.9}
    optimum |= {"band_h_over_D_low": 0.3, "band_h_over_D_high": 0.4}
    optimum |= {"min_rate_h_over_D_quarter_to_half": 0.8}
    sweep = {"sweep_optimum": pd.DataFrame([{"set": s, **optimum} for s in sets])}
    t = claims(study_tables, sweep, diameter_mm=80.0).set_index("claim")
    assert t.loc["basic_design_above_90_certified", "verdict"] == "reproduced"
    assert t.loc["basic_design_above_90_certified", "sample"].startswith("certified_design")
    product = t.loc["basic_design_above_90_certified_product"]
    assert product["verdict"] == "not reproduced" and product["paper"].startswith("detail")
    # no rows in the design table: the 8:3 row is not judged on it
    assert "ratio_8_to_3_certified" not in t.index


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    """Two tiny random sets, two shards each, on a coarse grid, as files."""
    folder = tmp_path_factory.mktemp("certified_design")
    files, _ = write_tiny_study(folder, {"a": 5, "b": 7})
    return folder, files


def test_the_sharded_design_certification_equals_the_unsharded_one(tiny_study, tmp_path):
    folder, files = tiny_study
    kw = {"per_set": 2, "seed": 1, "refinement": COARSE, "retry_rounds": 20}
    for design in ("basic", "h30"):
        whole = tmp_path / f"whole-{design}.parquet"
        certify_file(
            files["shards"], files["shapes"], folder / "formations.json", whole, design=design, **kw
        )
        parts = []
        for name in ("random_a", "random_b"):  # a job per set and chunk, as the workflow runs
            shards = [p for p in files["shards"] if p.name.startswith(name)]
            shape = [p for p in files["shapes"] if p.stem == name]
            for k in range(2):
                parts.append(tmp_path / f"{name}-{design}-{k}.parquet")
                out = certify_file(
                    shards, shape, folder / "formations.json", parts[-1], design=design,
                    chunk=k, chunk_size=1, **kw,
                )  # fmt: skip
                assert out["shapes"] == len(pd.read_parquet(parts[-1]))
        timing = ["cpu_ms", "wall_ms", "chunk"]
        keys = ["set", "shape_id"]
        one = read_design_proofs([whole]).drop(columns=timing).sort_values(keys, ignore_index=True)
        many = read_design_proofs(parts).drop(columns=timing).sort_values(keys, ignore_index=True)
        pd.testing.assert_frame_equal(one, many)
        assert len(one) == 4 and (one["design"] == design).all()
        assert (one["tried"] <= one["n_caged"]).all() and (one["error"] == "").all()
        # a shape the plain rule does not cage is decided without certifying anything
        assert (one.loc[~one["plain_caged"], "tried"] == 0).all()
        assert (one.loc[~one["plain_caged"], "proof"] == "escape").all()
    with pytest.raises(InputFileError, match="not version-2 design proofs"):
        read_design_proofs(files["shards"][:1])


def test_the_second_pass_certifies_only_undecided_formations_of_shapes_without_a_cage(tiny_study):
    from dataclasses import replace

    _, files = tiny_study
    results = study.read_results(files["shards"])
    sets = [shapes.read_shape_set(p) for p in files["shapes"]]
    sample = sample_shapes(results, per_set=4)
    kw = {"designs": ["basic"], "finger_radius_mm": 0.0, "grid": GRID, "n_b": 25}
    first = certify_designs(sample, results, sets, refinement=COARSE, **kw)
    again = certify_designs(
        sample, results, sets, refinement=COARSE, retry=replace(COARSE, max_rounds=20), **kw
    )
    second = (first["proof"] == "undecided").to_numpy()
    assert second.any() and (first["proof"] == "cage").any()
    assert (again["passes"] == np.where(second, 2, (first["n_caged"] > 0).astype(int))).all()
    assert (again["retried"][second] == first["n_undecided"][second]).all()
    assert (again["retried"][~second] == 0).all()
    assert again["proof"][~second].tolist() == first["proof"][~second].tolist()


def test_a_shape_whose_first_plain_cage_is_false_is_caged_by_a_later_proven_cage():
    # study shapes (random_b-0326, random_c-0122, random_c-0379): the plain rule cages each
    # with a narrow-row formation that the certifier proves an escape (the smaller caging
    # region, so tried first) and with a formation it proves a cage
    cases = (("b", 2, 326, "basic-w48-h10", "basic-w32-h20"),)
    cases += (("c", 3, 122, "basic-w48-h10", "basic-w32-h30"),)
    cases += (("c", 3, 379, "basic-w48-h10", "basic-w32-h30"),)
    for group, seed, index, false_cage, real_cage in cases:
        full = shapes.random_set(group, index + 1, seed=seed)
        one = shapes.ShapeSet(full.name, [full.shapes[index]], full.metadata)
        ws = [int(f.split("-")[1][1:]) for f in (false_cage, real_cage)]
        hs = [int(f.split("-")[2][1:]) for f in (false_cage, real_cage)]
        formations = [
            f
            for f in study.study_formations(sorted(set(ws)), sorted(set(hs)), [])
            if f.id in (false_cage, real_cage)
        ]
        grid = {"finger_radius_mm": 0.0, "grid": STUDY_GRID, "n_b": 25}
        results = study.run_shard(one.name, one.shapes, formations, **grid)
        assert results["caged"].all()
        first = results.sort_values("largest_region")["formation_id"].iloc[0]
        assert first == false_cage
        each = certify_sample(results.assign(stratum_caged=1), [one], **grid, refinement=PROOF_ONLY)
        assert each.set_index("formation_id")["proof"].to_dict() == {
            false_cage: "escape",
            real_cage: "cage",
        }
        sample = sample_shapes(results, per_set=1)
        out = certify_designs(sample, results, [one], designs=["basic"], **grid).iloc[0]
        assert out["proof"] == "cage" and out["proof_formation_id"] == real_cage
        assert (out["tried"], out["n_escape"], out["n_cage"]) == (2, 1, 1)


def test_the_slab_certifier_decides_every_shape_of_every_design(tiny_study):
    # δ-complete: cage, escape or marginal for every formation, so no shape stays undecided
    _, files = tiny_study
    results = study.read_results(files["shards"])
    sets = [shapes.read_shape_set(p) for p in files["shapes"]]
    sample = sample_shapes(results, per_set=4)
    slabs = Refinement(method="slabs", delta_mm=0.05, polish_levels=0)
    kw = {"designs": ["basic", "h30"], "finger_radius_mm": 0.0, "grid": GRID, "n_b": 25}
    out = certify_designs(sample, results, sets, refinement=slabs, **kw)
    assert set(out["proof"]) <= {"cage", "escape", "marginal"} and (out["n_undecided"] == 0).all()
    assert (out["proof"] == "cage").any() and (out["passes"] <= 1).all()
    tried = out["n_cage"] + out["n_escape"] + out["n_marginal"]
    assert (tried == out["tried"]).all()
    rates = design_rate_table(out)
    pooled = rates[rates["set"] == "all"]
    assert (pooled["share_undecided"] == 0).all()
    share = pooled["certified_rate"] + pooled["share_marginal"]
    assert np.allclose(share, pooled["certified_rate_upper"])
