"""The robustness experiment: scoring on the true object, the trial table, rates, claims, the
Rerun failure log, the CLI and a small configuration through Snakemake."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from rerun.chunk import RrdReader

from cagepipe import robustness, viz
from cagepipe.caging.certify import Refinement, workspace_gap_mm
from cagepipe.caging.clearance import optimal_configuration
from cagepipe.caging.cspace import Grid
from cagepipe.cli import main
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import distance
from cagepipe.grasp.plan import PLANNED, plan_grasp
from cagepipe.grasp.squeeze import HELD
from cagepipe.robustness.conditions import ExecutionDraw
from cagepipe.robustness.wide import sweep_clearance
from cagepipe.study import wilson
from tests.paths import REPO

ROOT = REPO
MPEG7 = ROOT.parent / "shared" / "data" / "mpeg7"
GRID = Grid(98, 98, 72, 130.0)  # coarse: 2.65 mm cells, 5° in θ
STEP_MM = 5.0
HAND = Hand()
POSE = (300.0, 10.0, 0.7)


@pytest.fixture(scope="module")
def triangle():
    """The demo triangle at POSE on the table, its certified plan (maps, width k, pre-grasp q
    in the table frame), and the deepest box q_coarse of the coarse maps' largest region."""
    obj = {o.id: o for o in robustness.object_set(n_mpeg7=0, random_per_group=0)}
    truth = obj["demo-triangle"].polygon.transformed(*POSE)
    plan = plan_grasp(truth, HAND, grid=GRID, width_step_mm=STEP_MM, certify=Refinement())
    assert plan.verdict == PLANNED, plan.reason
    maps = plan.maps
    widest = int(np.argmax(maps.largest()))
    deepest = optimal_configuration(
        maps.width_map(widest).component(1), GRID, maps.formation(widest), maps.local_polygon
    )
    cx, cy = maps.centre_mm
    coarse = (widest, np.array([deepest.x_mm + cx, deepest.y_mm + cy, deepest.theta_rad]))
    return truth, maps, int(plan.chosen), np.array(plan.pregrasp_mm_rad()), coarse


def test_certified_pregrasp_is_proven_caged_and_held_on_the_true_object(triangle):
    _, maps, k, q, _ = triangle
    score = robustness.score_caging(maps, k, q)
    assert score.collision_free and score.caged and score.squeeze_held, score.reason
    assert score.proof == "cage" and score.squeeze == HELD and score.region_boxes > 0
    assert score.clearance_mm > 0
    # the same score from the true maps without coarse tests (what the trials use)
    bare = robustness.true_maps(maps.polygon, HAND, grid=GRID, width_step_mm=STEP_MM, n_b=maps.n_b)
    again = robustness.TrueCages(bare).score(k, q)
    assert (again.caged, again.squeeze_held, again.proof) == (True, True, "cage")


def test_a_false_cage_of_the_coarse_maps_is_not_caged(triangle):
    """The deepest box of the coarse maps' largest region (more than n_b boxes: the old
    box-centre score called it caged) is a proven escape on the true polygon."""
    _, maps, _, _, (k, q) = triangle
    assert maps.largest()[k] > maps.n_b
    score = robustness.score_caging(maps, k, q)
    assert score.collision_free and not score.caged and not score.squeeze_held
    assert score.proof == "escape" and "escapes" in score.reason


def test_free_configuration_on_a_coarse_obstacle_box_is_scored_by_the_certifier(triangle):
    """A configuration exactly clear of the object whose coarse box counts as C-obstacle (the
    old box-centre score failed it) is caged and held: the certifier decides, not the box."""
    _, maps, k, q, _ = triangle
    formation = maps.formation(k)
    local = q - [*maps.centre_mm, 0.0]
    # slide the hand towards the object until a finger is 0.05 mm from it
    centroid = np.array(maps.local_polygon.geometry.centroid.coords[0])
    finger = formation.fingers_at(local)
    nearest = finger[np.argmin(distance(maps.local_polygon, finger))]
    step = np.append((centroid - nearest) / np.linalg.norm(centroid - nearest), 0.0)

    def gap(t):
        return float(workspace_gap_mm(maps.local_polygon, formation, local + t * step))

    lo, hi = 0.0, 20.0
    assert gap(lo) > 0.05 and gap(hi) < 0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) > 0.05 else (lo, mid)
    near = local + lo * step
    t, i, j = GRID.box_of(*near)
    label = maps.width_map(k).labels_at(np.array([np.ravel_multi_index((t, i, j), GRID.shape)]))
    assert label[0] <= 0  # the coarse map has no caging region there
    score = robustness.score_caging(maps, k, near + np.array([*maps.centre_mm, 0.0]))
    assert 0 < score.clearance_mm < 0.06
    assert score.collision_free and score.caged and score.squeeze_held, score.reason


def test_configuration_with_a_finger_in_the_object_collides(triangle):
    truth, maps, k, _, _ = triangle
    f0 = maps.formation(k).offsets_mm[0]
    centre = np.array(truth.geometry.centroid.coords[0])
    q = np.array([*(centre - f0), 0.0])  # finger 0 on the centroid
    assert float(distance(truth, maps.formation(k).fingers_at(q)[0])) == 0.0
    score = robustness.score_caging(maps, k, q)
    assert not score.collision_free and not score.caged and not score.squeeze_held
    assert "collide" in score.reason and score.proof is None and score.clearance_mm < 0


def test_configuration_beside_the_object_is_a_proven_escape(triangle):
    truth, maps, k, _, _ = triangle
    q = np.array([maps.centre_mm[0] + 70.0, maps.centre_mm[1], 0.0])
    fingers = maps.formation(k).fingers_at(q)
    assert np.all(distance(truth, fingers) > HAND.finger_radius_mm)
    score = robustness.score_caging(maps, k, q)
    assert score.collision_free and not score.caged and not score.squeeze_held
    assert score.proof == "escape" and "escape" in score.reason


def test_object_set_ids_follow_the_counts_and_are_seeded():
    if not MPEG7.is_dir():
        pytest.skip("no MPEG-7 folder")
    a = robustness.object_set(random_per_group=1, n_mpeg7=2, mpeg7_dir=MPEG7)
    ids = [o.id for o in a]
    # the workflow derives the same ids from the config alone (common.smk robustness_items)
    demo = [f"demo-{d}" for d in robustness.DEMO_NAMES]
    assert ids == [*demo, "random_a-0000", "random_b-0000", "random_c-0000", "mpeg7_0", "mpeg7_1"]
    mpeg7 = [o for o in a if o.kind == "mpeg7"]
    assert mpeg7[0].source.rsplit("-", 1)[0] != mpeg7[1].source.rsplit("-", 1)[0]  # 2 classes
    b = robustness.object_set(random_per_group=1, n_mpeg7=2, mpeg7_dir=MPEG7)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.polygon.vertices_mm, y.polygon.vertices_mm)
    for o in a:  # every object fits the hand's 80 mm circle
        r = np.hypot(*o.polygon.vertices_mm.T).max()
        assert r <= 40.0 + 1e-6


ORACLE_GRID = Grid(130, 130, 96, 130.0)  # 2 mm cells, 3.75° in θ: plans are accepted


def _options(**kw):
    return robustness.RobustnessOptions(
        **{
            "captures": 1,
            "width_step_mm": 4.0,
            "antipodal_theta_step_deg": 10.0,
            "antipodal_offset_step_mm": 3.0,
            **kw,
        }
    )


POLYGONS = {
    o.id: o.polygon
    for o in robustness.object_set(demo=(), random_per_group=1, n_mpeg7=0)
    if o.id in ("random_a-0000", "random_b-0000", "random_c-0000")
}


@pytest.fixture(scope="module")
def oracle_trials():
    """Oracle and pose 7 mm trials (no perception noise) of three objects plans accept."""
    options = _options(noise_levels=(0.0,), pose_errors_mm=(7.0,), n_frames=2, physics=False,
                       combined_level=0.0)  # fmt: skip
    objects = robustness.object_set(demo=(), random_per_group=1, n_mpeg7=0)
    keep = [o for o in objects if o.id in POLYGONS]
    return pd.concat([robustness.run_object(o, options, ORACLE_GRID)[0] for o in keep])


def test_oracle_succeeds_whenever_it_accepts_under_geometric_scoring(oracle_trials):
    oracle = oracle_trials[oracle_trials["condition"] == "oracle"]
    for method in robustness.GEOMETRIC_METHODS:
        rows = oracle[oracle["method"] == method]
        accepted = rows[rows["accepted"].astype(bool)]
        assert len(accepted) >= 1, method  # the check below must have something to check
        assert accepted["geometric_success"].astype(bool).all(), accepted["reason"].tolist()
    # every accepted caging plan is a proven cage with a positive certified margin; the random
    # configuration is another one of the same cage (exactly collision-free: checked above)
    proven = oracle["method"].str.startswith("caging") & (oracle["method"] != "caging_chance")
    caging = oracle[proven & oracle["accepted"].astype(bool)]
    assert (caging["proof"] == "cage").all() and (caging["margin_mm"] > 0).all()
    plans = caging.set_index(["object", "method"])
    for obj in caging["object"].unique():
        if (obj, "caging_random") in plans.index:
            random, optimal = plans.loc[(obj, "caging_random")], plans.loc[(obj, "caging_optimal")]
            assert (random["plan_x_mm"], random["plan_y_mm"]) != (
                optimal["plan_x_mm"],
                optimal["plan_y_mm"],
            )
    # ... and the certifier proves each executed configuration's cage on the true polygon
    certified = [m for m in robustness.GEOMETRIC_METHODS if m != "antipodal"]
    geometric = oracle[oracle["method"].isin(certified) & oracle["accepted"].astype(bool)]
    assert (geometric["true_proof"] == "cage").all() and (geometric["true_squeeze"] == HELD).all()
    # caging_wide descends at the optimal configuration, no narrower than its pre-grasp and
    # with every finger's sweep down to it clear of the (true = perceived) polygon
    wide = oracle[(oracle["method"] == "caging_wide") & oracle["accepted"].astype(bool)]
    assert len(wide) >= 1
    for _, row in wide.iterrows():
        optimal = plans.loc[(row["object"], "caging_optimal")]
        assert row["width_mm"] >= optimal["width_mm"]
        assert row["opening_limit"] in ("hand maximum", "perceived polygon")
        truth = POLYGONS[row["object"]].transformed(
            row["pose_x_mm"], row["pose_y_mm"], row["pose_theta_rad"]
        )
        q = row[["plan_x_mm", "plan_y_mm", "plan_theta_rad"]].to_numpy(float)
        assert sweep_clearance(truth, HAND, q, optimal["width_mm"], row["width_mm"]) > 0
    # refusals are not successes, and caging_wide has no geometric score
    refused = oracle[~oracle["accepted"].astype(bool)]
    assert not refused["geometric_success"].fillna(False).astype(bool).any()
    assert oracle.loc[oracle["method"] == "caging_wide", "geometric_success"].isna().all()


def test_conditions_share_captures_and_bound_their_errors(oracle_trials):
    t = oracle_trials
    for _, g in t.groupby("object"):
        assert (g[["pose_x_mm", "pose_y_mm", "pose_theta_rad", "seed"]].nunique() == 1).all()
    zero = t[t["condition"].isin(["oracle", "shape"])]
    assert (zero[["error_x_mm", "error_y_mm", "error_theta_rad"]] == 0).all().all()
    pose = t[t["condition"] == "pose"]
    assert np.all(np.hypot(pose["error_x_mm"], pose["error_y_mm"]) <= 7.0 + 1e-9)
    assert np.all(np.abs(np.degrees(pose["error_theta_rad"])) <= 7.0 + 1e-9)
    assert pose["error_x_mm"].abs().max() > 0
    # with the shape known, pose levels reuse the oracle's plans: the same planned configuration
    plans = t[t["condition"].isin(["oracle", "pose"]) & t["accepted"].astype(bool)]
    assert (plans.groupby(["object", "method"])["plan_x_mm"].nunique() == 1).all()


def test_combined_error_is_the_uniform_control_error():
    unit = robustness.conditions(robustness.RobustnessOptions())[-1]
    assert unit.name == "combined" and unit.noise == 1.0
    rng = np.random.default_rng(0)
    errors = np.array(
        [unit.error(ExecutionDraw.draw(rng), robustness.RobustnessOptions()) for _ in range(500)]
    )
    assert np.all(np.abs(errors[:, :2]) <= 2.0) and np.all(np.abs(errors[:, 2]) <= np.radians(2))
    assert np.abs(errors[:, 0]).max() > 1.8  # fills the box, not a disc of radius 2 / √2


def test_trial_table_round_trips(tmp_path, oracle_trials):
    path = tmp_path / "t.parquet"
    robustness.write_trials(path, oracle_trials.reset_index(drop=True))
    pd.testing.assert_frame_equal(
        robustness.read_trials([path]), oracle_trials.reset_index(drop=True)
    )


def _table(outcomes):
    """A hand-made trial table: (object, method, accepted, geometric, physics) per trial."""
    rows = []
    for capture, (obj, method, accepted, geometric, physics) in enumerate(outcomes):
        rows.append(
            {
                "object": obj, "kind": "demo", "source": obj, "condition": "combined",
                "level": 1.0, "capture": capture // 2, "method": method, "accepted": accepted,
                "geometric_success": geometric, "physics_success": physics,
                "margin_mm": 1.0 + capture % 3,
            }
        )  # fmt: skip
    df = pd.DataFrame(rows)
    for c in ("accepted", "geometric_success", "physics_success"):
        df[c] = df[c].astype("boolean")
    return df


def test_rates_refusals_and_clustered_intervals_from_a_trial_table():
    # object A: accepted 3 of 4, 2 successes; object B: accepted 2 of 2, 2 successes
    a = [("A", "caging_optimal", *r) for r in [(1, 1, 1), (1, 0, 0), (1, 1, 1), (0, 0, 0)]]
    b = [("B", "caging_optimal", *r) for r in [(1, 1, 1), (1, 1, 1)]]
    table = robustness.rates(_table([(o, m, bool(x), bool(g), bool(p)) for o, m, x, g, p in a + b]))
    row = table[table["scoring"] == "physics"].iloc[0]
    assert {"method", "condition", "level", "scoring", "n", "accepted_rate",
            "success_given_accepted", "unsafe_rate", "success_rate", "ci_low",
            "ci_high"} <= set(table.columns)  # fmt: skip
    assert row["n"] == 6 and row["accepted_rate"] == pytest.approx(5 / 6)
    assert row["success_given_accepted"] == pytest.approx(4 / 5)
    assert row["unsafe_rate"] == pytest.approx(1 / 6)  # the refusal is not unsafe
    assert row["success_rate"] == pytest.approx(4 / 6)
    # two objects: a resample is AA (2/4), AB (4/6) or BB (2/2), with chance 1/4, 1/2, 1/4;
    # the 2.5 % and 97.5 % quantiles are AA's and BB's rates (Wilson on 6 trials would not be)
    assert (row["ci_low"], row["ci_high"]) == (pytest.approx(0.5), pytest.approx(1.0))
    assert row["success_given_accepted_low"] == pytest.approx(2 / 3)
    assert row["success_given_accepted_high"] == pytest.approx(1.0)
    low, _ = wilson(4, 6)
    assert not np.isclose(row["ci_low"], float(low))


@pytest.mark.parametrize("accepted", [(False, False, False), (False, True, False)])
def test_claims_state_caging_robusts_refusals_with_the_error_bounds(accepted):
    trials = _table([(o, "caging_robust", a, a, a) for o, a in zip("ABC", accepted, strict=True)])
    trials["condition"] = "shape"
    trials["perceived"] = pd.array([True, True, True], dtype="boolean")
    trials["error_bound_mm"] = [3.5, 3.7, 3.6]
    trials["boundary_error_mm"] = [2.0, 2.4, 2.2]
    table = robustness.rates(trials, n_boot=200)
    row = robustness.summary.robust_finding(trials, table)
    n = sum(accepted)
    assert f"accepts {n} of 3 captures" in row["measured"]
    assert "median 3.60 mm (range 3.50–3.70 mm over 3 captures" in row["measured"]
    assert "boundary error median 2.20 mm" in row["measured"]
    assert row["verdict"] == ("finding: refuses every capture" if n == 0 else "finding")


def test_paired_tests_and_coverage_from_a_trial_table():
    outcomes = []
    for k in range(8):  # 8 pairs: optimal holds in all, antipodal in 1
        obj = f"O{k % 4}"
        outcomes.append((obj, "caging_optimal", True, True, True))
        outcomes.append((obj, "antipodal", True, k == 0, k == 0))
    trials = _table(outcomes)
    trials["capture"] = np.repeat(np.arange(8), 2)
    tests = robustness.paired_tests(trials)
    t = tests[(tests["method"] == "antipodal") & (tests["scoring"] == "physics")].iloc[0]
    assert (t["pairs"], t["only_reference"], t["only_method"]) == (8, 7, 0)
    assert t["p_value"] == pytest.approx(2 * 0.5**7)
    curve = robustness.coverage(trials, thresholds_mm=[0.0, 2.0, 3.5])
    c = curve[(curve["method"] == "caging_optimal") & (curve["scoring"] == "physics")]
    margins = trials.loc[trials["method"] == "caging_optimal", "margin_mm"]
    assert c["coverage"].tolist() == pytest.approx(
        [1.0, float((margins >= 2).mean()), float((margins >= 3.5).mean())]
    )
    assert (curve["method"] != "antipodal").all()  # the jaw's margin is not in mm


def test_failure_log_holds_truth_perception_and_fingers(tmp_path):
    record = robustness.TrialRecord(
        "demo-box/noise1/000",
        "caging_optimal",
        np.array([[0, 0], [10, 0], [0, 10]], float),
        np.array([[0, 0], [11, 0], [0, 9]], float),
        np.zeros((4, 2)),
        np.ones((4, 2)),
        5.0,
        "fingers collide",
    )
    path = tmp_path / "f.rrd"
    os.environ.pop("RERUN", None)
    with viz.recording(path, "robustness-demo-box", viz.robustness_blueprint()) as rec:
        viz.log_robustness_failure(rec, 0, record)
    entities = {ch.entity_path for ch in RrdReader(path).stream()}
    for e in (
        "/world/plate/object",
        "/world/plate/perceived",
        "/world/plate/caging_optimal/planned",
        "/world/plate/caging_optimal/executed",
        "/trial",
    ):
        assert e in entities, entities


def test_unknown_object_is_one_error_line_and_no_output(tmp_path, capsys):
    objects = tmp_path / "objects.json"
    robustness.write_objects(objects, robustness.object_set(n_mpeg7=0, random_per_group=0))
    out = tmp_path / "t.parquet"
    status = main(
        [
            "robustness",
            "run",
            "--objects",
            str(objects),
            "--object",
            "demo-sphere",
            "--out",
            str(out),
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1
    assert "no object 'demo-sphere'" in err[0] and "demo-box" in err[0]
    assert not out.exists()


@pytest.mark.slow
def test_small_configuration_runs_end_to_end(tmp_path):
    if not MPEG7.is_dir():
        pytest.skip("no MPEG-7 folder")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    snakemake = shutil.which("snakemake", path=env["PATH"])
    subprocess.run(
        [
            snakemake,
            "--snakefile",
            str(ROOT / "Snakefile"),
            "--directory",
            str(tmp_path),
            "--configfile",
            str(ROOT / "tests/configs/robustness-small.yaml"),
            "--cores",
            "2",
            "robustness",
        ],
        check=True,
        env=env,
        cwd=ROOT,
        capture_output=True,
    )
    results = tmp_path / "results" / "robustness"
    table = pd.read_csv(results / "rates.csv")
    assert list(table.columns[:6]) == ["method", "condition", "level", "scoring", "n", "objects"]
    for c in ("accepted_rate", "success_given_accepted", "unsafe_rate", "success_rate"):
        assert {c, f"{c}_low", f"{c}_high"} <= set(table.columns)
    assert set(table["method"]) == set(robustness.METHODS)
    assert set(table["condition"]) == set(robustness.CONDITIONS)
    assert set(table["scoring"]) == set(robustness.SCORINGS)
    assert (table["n"] == 3).all()  # 3 objects x 1 capture
    assert (
        (table["ci_low"] <= table["success_rate"]) & (table["success_rate"] <= table["ci_high"])
    ).all()
    assert not ((table["method"] == "caging_wide") & (table["scoring"] == "geometric")).any()
    claims = pd.read_csv(results / "claims.csv")
    assert list(claims.columns) == ["claim", "paper", "measured", "verdict"]
    assert (results / "rates.png").stat().st_size > 10_000
    assert (results / "coverage.png").exists() and (results / "mcnemar.csv").exists()
    for item in ("demo-box", "demo-triangle", "mpeg7_0"):
        assert (tmp_path / "results" / "rerun" / "robustness" / f"{item}.rrd").exists()
        log = tmp_path / "logs" / "robustness_trials" / "robustness" / f"{item}.log"
        assert log.exists()
        bench = tmp_path / "results" / "benchmarks" / "robustness_trials" / "robustness"
        assert (bench / f"{item}.tsv").exists()


def test_workflow_object_ids_are_the_object_sets_ids():
    demo = ("triangle", "box")
    objects = robustness.object_set(demo=demo, random_per_group=2, n_mpeg7=0)
    assert sorted(o.id for o in objects) == sorted(robustness.object_ids(demo, 2, 0))


def test_refine_outline_perceives_with_the_model_based_fit_and_says_so():
    from cagepipe.robustness.conditions import Condition
    from cagepipe.robustness.trials import see

    box = {o.id: o for o in robustness.object_set(n_mpeg7=0, random_per_group=0)}["demo-box"]
    pose = np.array([300.0, 0.0, 0.3])
    truth = box.polygon.transformed(*pose)
    shape_1x = Condition("shape", 1.0, 1.0)
    methods = {}
    for refine in (False, True):
        options = robustness.RobustnessOptions(refine_outline=refine, n_frames=8)
        seen = see(box, pose, truth, shape_1x, 7, options)
        methods[refine] = (seen.figures["outline_method"], seen.figures["iou"])
    assert methods[False][0] == "fallback" and methods[True][0] == "refined"
    assert methods[True][1] > methods[False][1]  # the fit recovers the box's corners
