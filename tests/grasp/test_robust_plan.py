"""Robust caging plans: certified for every outline within ±bound of the perceived one."""

import json

import numpy as np
import pytest

from cagepipe.caging.certify import CAGE
from cagepipe.caging.cspace import Grid
from cagepipe.cli import main
from cagepipe.errors import PlanError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon, distance
from cagepipe.grasp.maps import map_hand
from cagepipe.grasp.plan import PLANNED, REJECTED
from cagepipe.grasp.plan_file import read_plan
from cagepipe.grasp.robust import offset_polygon, plan_robust
from cagepipe.grasp.squeeze import HELD, squeeze
from cagepipe.shapes import DEMO_OUTLINES, fit_circle
from tests.escape import find_escape

GRID = Grid(130, 130, 96, 130.0)
HAND = Hand()
TRIANGLE = Polygon(fit_circle(DEMO_OUTLINES["triangle"][0], 75.0)).transformed(300.0, 0.0, 0.7)


def test_offset_polygon_grows_and_shrinks_by_the_offset():
    square = Polygon(np.array([[0, 0], [40, 0], [40, 40], [0, 40]], float))
    assert offset_polygon(square, -2.0).area_mm2 == pytest.approx(36.0**2)
    grown = offset_polygon(square, 2.0)
    assert 44.0**2 - 4 * 4 < grown.area_mm2 < 44.0**2  # rounded corners
    assert offset_polygon(square, -25.0) is None


@pytest.mark.parametrize("bound_mm", [0.0, 1.5])
def test_a_robust_plan_clears_the_dilated_outline_and_cages_every_outline_in_the_band(bound_mm):
    plan = plan_robust(TRIANGLE, HAND, bound_mm, grid=GRID, width_step_mm=4.0)
    assert plan.verdict == PLANNED, plan.reason
    formation = HAND.formation(plan.pregrasp_width_mm)
    fingers = formation.fingers_at(plan.pregrasp_mm_rad)
    gap = distance(TRIANGLE, fingers) - HAND.finger_radius_mm
    # the fingers keep the margin beyond the bound from the perceived outline
    assert gap.min() == pytest.approx(bound_mm + plan.margin_mm, abs=0.05)
    assert plan.margin_mm > 0
    # an outline inside the band (here: the eroded one and one in the middle) is caged and held
    for offset in (-bound_mm, -bound_mm / 2):
        inner = offset_polygon(TRIANGLE, offset)
        maps = map_hand(inner, HAND, grid=GRID, width_step_mm=4.0)
        t, i, j = GRID.box_of(*(plan.pregrasp_mm_rad - [*maps.centre_mm, 0.0]))
        flat = np.ravel_multi_index((t, i, j), GRID.shape)
        label = int(maps.width_map(plan.chosen).labels_at(np.array([flat]))[0])
        assert label > 0 and maps.regions[plan.chosen][label - 1] > maps.n_b
        held = squeeze(maps, plan.chosen, maps.width_map(plan.chosen).component(label))
        assert held.outcome == HELD


@pytest.mark.parametrize("bound_mm", [0.0, 1.5])
def test_the_robust_cage_of_the_eroded_outline_is_proven_and_its_margins_are_against_the_bound(
    bound_mm,
):
    plan = plan_robust(TRIANGLE, HAND, bound_mm, grid=GRID, width_step_mm=4.0)
    assert plan.verdict == PLANNED and plan.certificate.proof == CAGE, plan.reason
    # an independent search (OMPL, exact geometry) finds no escape of the eroded outline
    eroded = offset_polygon(TRIANGLE, -bound_mm)
    formation = HAND.formation(plan.pregrasp_width_mm)
    centre = np.array([*plan.maps.centre_mm, 0.0])
    local = eroded.transformed(-centre[0], -centre[1], 0.0)
    search = find_escape(local, formation, tuple(plan.pregrasp_mm_rad - centre), budget_s=0.5)
    assert search.valid_start and not search.escaped
    # margins never exceed the finger gap beyond the bound (translation, and as a rotation)
    m = plan.margins
    assert 0 < m.translation_mm <= plan.margin_mm + 1e-9
    assert 0 < np.radians(m.rotation_deg) * formation.reach_mm <= plan.margin_mm + 1e-9
    content = plan.to_json()
    assert content["proof"] == CAGE and content["margin_translation_mm"] == m.translation_mm


def test_a_bound_wider_than_any_cage_is_refused_with_the_bound_in_the_reason():
    plan = plan_robust(TRIANGLE, HAND, 8.0, grid=GRID, width_step_mm=4.0)
    assert plan.verdict == REJECTED and plan.pregrasp_mm_rad is None
    assert "8.00 mm" in plan.reason


@pytest.mark.parametrize("bound", [float("nan"), -1.0])
def test_an_unknown_or_negative_bound_is_an_error(bound):
    with pytest.raises(PlanError, match="finite error bound >= 0 mm"):
        plan_robust(TRIANGLE, HAND, bound, grid=GRID)


def test_plan_verb_writes_a_robust_plan_in_the_plan_contract(tmp_path, capsys):
    polygon = tmp_path / "tri.json"
    polygon.write_text(json.dumps({"vertices": TRIANGLE.vertices_mm.tolist()}))
    out = tmp_path / "plan.json"
    args = ["plan", "--polygon", str(polygon), "--out", str(out), "--width-step", "4"]
    assert main([*args, "--robust", "1.5"]) == 0
    content = read_plan(out)  # validated against the plan schema
    assert content["verdict"] == "planned" and content["robust"]["bound_mm"] == 1.5
    assert content["clearance_exact_mm"] == pytest.approx(1.5 + content["robust"]["margin_mm"])
    capsys.readouterr()
    # a bare polygon has no error bound of its own: one error line, no file
    out.unlink()
    assert main([*args, "--robust"]) == 2
    err = capsys.readouterr().err
    assert "no error_bound_mm" in err and not out.exists()
