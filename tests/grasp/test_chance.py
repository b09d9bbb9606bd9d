"""The chance planner: it accepts on the lower end of the Wilson interval, it counts landings."""

import json

import numpy as np
import pytest

from cagepipe.cli import main
from cagepipe.errors import PlanError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.chance import CERTIFIED, WIDE, ChanceOptions, plan_chance
from cagepipe.grasp.plan_file import read_plan
from cagepipe.stats import wilson

HAND = Hand()


def _square(side_mm: float) -> Polygon:
    h = side_mm / 2
    return Polygon(np.array([[300 - h, -h], [300 + h, -h], [300 + h, h], [300 - h, h]]))


def test_min_success_refuses_a_plan_whose_interval_falls_below_it():
    block = _square(40.0)
    fast = {"samples": 8, "confirm_samples": 40, "n_orientations": 4}
    sure = plan_chance(block, HAND, bound_mm=0.5, options=ChanceOptions(**fast))
    low, _ = wilson(40, 40)
    assert sure.success == 1.0 and sure.interval[0] == pytest.approx(float(low))
    assert sure.accepted  # 0.912 >= 0.9
    strict = plan_chance(block, HAND, bound_mm=0.5,
                         options=ChanceOptions(**fast, min_success=0.95))  # fmt: skip
    assert not strict.accepted
    assert "refused" in strict.reason and "40/40" in strict.reason and "0.95" in strict.reason


def test_an_object_the_fingers_land_on_in_most_samples_is_refused():
    # 64 mm wide: the open hand (80 mm, 5 mm fingers) clears it by 3 mm; a 4 mm bound puts a
    # finger on most samples, which are scored failures
    wide = Polygon(np.array([[268, -10], [332, -10], [332, 10], [268, 10]], dtype=float))
    fast = {"samples": 16, "confirm_samples": 48, "n_orientations": 1}
    calm = plan_chance(wide, HAND, bound_mm=0.3, options=ChanceOptions(**fast))
    rough = plan_chance(wide, HAND, bound_mm=6.0, options=ChanceOptions(**fast))
    assert calm.success > 0.9
    assert rough.success < 0.5 and not rough.accepted


def test_a_control_error_wider_than_the_clearance_lowers_the_estimate():
    # the open hand clears the 64 mm block by 3 mm on each side; a ±6 mm control error in x
    # puts a finger on the block in about half the samples, which the plan must count
    wide = Polygon(np.array([[268, -10], [332, -10], [332, 10], [268, 10]], dtype=float))
    fast = {"samples": 16, "confirm_samples": 48, "n_orientations": 1}
    exact = plan_chance(wide, HAND, bound_mm=0.3, options=ChanceOptions(**fast))
    shaky = plan_chance(wide, HAND, bound_mm=0.3,
                        options=ChanceOptions(**fast, control_xy_mm=6.0))  # fmt: skip
    assert exact.success > 0.9
    assert shaky.success < 0.75 and not shaky.accepted
    assert "control error ±6 mm" in shaky.rests_on
    with pytest.raises(PlanError, match="chance_control_mm"):
        ChanceOptions(control_xy_mm=-1.0)


def test_a_certified_cage_is_a_candidate_and_ties_go_to_the_clearer_descent():
    block = _square(40.0)
    cage = np.array([[300.0, 0.0, 0.0, 80.0]])  # as clear as the best wide descent
    options = ChanceOptions(samples=8, confirm_samples=40, n_orientations=4)
    plan = plan_chance(block, HAND, bound_mm=0.5, certified_pregrasps=cage, options=options)
    assert plan.kind == CERTIFIED and plan.pregrasp == tuple(cage[0])
    assert plan.n_candidates == 1 + 4 * 7
    narrow = plan_chance(block, HAND, bound_mm=0.5, options=options,
                         certified_pregrasps=np.array([[300.0, 0.0, 0.0, 60.0]]))  # fmt: skip
    assert narrow.kind == WIDE and narrow.pregrasp[3] == 80.0  # the clearer of equals
    assert plan.to_json()["rests_on"].startswith("outline samples")


def test_options_are_checked():
    with pytest.raises(PlanError, match="min_success"):
        ChanceOptions(min_success=1.5)
    with pytest.raises(PlanError, match="one-actuator"):
        plan_chance(_square(40.0), Hand(square=True), bound_mm=1.0)


def test_plan_verb_writes_a_chance_plan_in_the_plan_contract(tmp_path, capsys):
    polygon = tmp_path / "block.json"
    polygon.write_text(json.dumps({"vertices": _square(40.0).vertices_mm.tolist()}))
    out = tmp_path / "plan.json"
    args = ["plan", "--polygon", str(polygon), "--out", str(out), "--width-step", "4"]
    assert main([*args, "--chance", "1.0"]) == 0
    content = read_plan(out)  # validated against the plan schema
    chance = content["chance"]
    assert content["verdict"] == "planned" and chance["accepted"]
    assert content["pregrasp"] == chance["pregrasp"] and chance["samples"] == 32
    assert chance["interval"][0] >= 0.9 and "error bound 1.00 mm" in chance["rests_on"]
    assert content["proof"] == "cage" and chance["certified_verdict"] == "planned"
    capsys.readouterr()
    out.unlink()
    strict = json.dumps({"plan": {"min_success": 0.995}})  # 384/384 gives 0.990
    assert main([*args, "--chance", "1.0", "--options", strict]) == 0
    content = read_plan(out)
    assert content["verdict"] == "rejected" and "below min_success = 0.995" in content["reason"]
    assert content["proof"] == "cage"  # the certified proof stays in the file
    capsys.readouterr()
    out.unlink()
    assert main([*args, "--chance"]) == 2  # a bare polygon has no error model of its own
    assert "no error_bound_mm" in capsys.readouterr().err and not out.exists()


def test_a_top_view_outline_is_sampled_with_the_top_views_fitted_model(tmp_path):
    from cagepipe.grasp.chance_file import error_model
    from cagepipe.sensing.outline_samples import TOP_VIEW_SAMPLER, SamplerSettings

    cov = np.tile(np.eye(2), (4, 1, 1)).tolist()
    path = tmp_path / "polygon.json"
    for method, expected in (("fallback", "bound_mm"), ("refined", "covariance_mm2")):
        quality = {"outline_method": method, "error_bound_mm": 3.0, "fused_sigma_mm": 0.2}
        path.write_text(json.dumps({"quality": quality, "vertex_covariance_mm2": cov}))
        model = error_model(str(path), None)
        assert expected in model and model["pose_sigma_mm"] == 0.2
        assert model["sampler"] == (TOP_VIEW_SAMPLER if method == "fallback" else
                                    SamplerSettings())  # fmt: skip
    assert error_model(str(path), 1.5)["bound_mm"] == 1.5
