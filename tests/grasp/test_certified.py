"""Certified grasp planning: only proven cages are planned, at the largest certified margin;
a rejection carries the proof that was found."""

from __future__ import annotations

import functools
import itertools
from pathlib import Path

import numpy as np
import pytest

from cagepipe.caging.certify import CAGE, ESCAPE, UNDECIDED, Refinement
from cagepipe.caging.cspace import Grid
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.certified import certified_candidates
from cagepipe.grasp.maps import map_hand
from cagepipe.grasp.plan import PLANNED, REJECTED, check_plan, plan_grasp
from cagepipe.sensing.capture_reader import read_capture
from cagepipe.sensing.perception import perceive
from tests.escape import collision_free, find_escape

HAND = Hand()
AT = np.array([300.0, 20.0])


def disk(radius_mm: float, n: int = 96) -> Polygon:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return Polygon(np.c_[radius_mm * np.cos(a), radius_mm * np.sin(a)] + AT)


def rectangle(a: float, b: float) -> Polygon:
    return Polygon(
        np.array([[-a / 2, -b / 2], [a / 2, -b / 2], [a / 2, b / 2], [-a / 2, b / 2]]) + AT
    )


def disk_window(radius_mm: float) -> tuple[float, float]:
    """Open widths that cage the disk (h = 30 mm, r_f = 5 mm); empty when lo >= hi."""
    r = radius_mm + HAND.finger_radius_mm
    h = HAND.fixed_distance_mm / 2
    lo = 2 * np.sqrt(max(r * r - h * h, 0.0))
    hi = 2 * r if 2 * r > HAND.fixed_distance_mm else 0.0
    return lo, hi


SHAPES = {
    "disk_45": disk(22.5),
    "disk_60": disk(30.0),
    "rectangle_70x44": rectangle(70.0, 44.0),
}


@functools.cache
def planned(name: str):
    return plan_grasp(SHAPES[name], HAND, grid=Grid(), certify=Refinement())


@pytest.mark.parametrize("radius", [22.5, 30.0])
def test_disk_is_planned_inside_its_analytic_window(radius):
    plan = planned(f"disk_{2 * radius:g}")
    lo, hi = disk_window(radius)
    assert plan.verdict == PLANNED, plan.reason
    assert lo < plan.pregrasp_width_mm < hi
    content = check_plan(plan.to_json(), source="test")
    assert content["proof"] == CAGE
    assert content["margin_translation_mm"] > 0 and content["margin_rotation_deg"] > 0
    assert content["certified_resolution_mm"] <= Grid().cell_mm


@pytest.mark.parametrize("radius", [22.5, 30.0])
def test_disk_squeeze_on_the_fine_maps_holds_where_the_four_fingers_touch_it(radius):
    # the region vanishes once every finger reaches the disk: w = 2 √((R + r_f)² − (h/2)²),
    # the window's lower end; the hand closes in 2 mm steps, so it is held at the first step
    # below it, and every width above was a proven cage
    plan = planned(f"disk_{2 * radius:g}")
    lo, _ = disk_window(radius)
    sq = plan.squeeze
    assert sq.certified and sq.outcome == "held"
    assert lo - 2.0 < sq.end_width_mm < lo
    assert (sq.widths_mm[:-1] > lo).all() and (sq.region_boxes[:-1] > 0).all()
    assert plan.to_json()["grasp_width_mm"] == sq.end_width_mm


def test_undecided_candidates_get_a_second_pass_with_more_rounds_when_no_cage_is_proven():
    # at w = 67–68 mm the 60 mm disk is a true cage (window 63.2–70 mm) that 16 leak rounds
    # do not prove; with one round (and no second pass) nothing is decided
    hand = Hand(width_min_mm=67.0, width_max_mm=68.0)
    maps = map_hand(disk(30.0), hand, grid=Grid(), width_step_mm=1.0, n_b=0)
    once = certified_candidates(maps, refinement=Refinement(max_rounds=1), second_pass_rounds=1)
    assert [c.certificate.proof for c in once] == [UNDECIDED, UNDECIDED]
    again = certified_candidates(maps, refinement=Refinement(max_rounds=1))
    assert [c.certificate.proof for c in again] == [CAGE, CAGE]
    assert all(c.margins.translation_mm > 0 for c in again)


def test_rectangle_70_by_44_is_planned():
    plan = planned("rectangle_70x44")
    assert plan.verdict == PLANNED, plan.reason
    assert plan.to_json()["proof"] == CAGE


def test_disk_just_outside_its_window_is_rejected_with_a_proof_never_undecided():
    # the 60 mm disk cages for w in (63.2, 70) mm; a hand opening 71–75 mm lets it out
    # between the two fingers along x. With n_b = 0 every coarse region (a few boxes through
    # a sub-box passage) is a candidate, and each must be disproved
    hand = Hand(width_min_mm=71.0, width_max_mm=75.0)
    plan = plan_grasp(disk(30.0), hand, grid=Grid(), width_step_mm=1.0, n_b=0, certify=Refinement())
    assert plan.verdict == REJECTED
    assert plan.candidates
    content = check_plan(plan.to_json(), source="test")
    assert content["proof"] == ESCAPE, plan.reason
    assert "narrowest gap" in plan.reason
    assert all(c.certificate.proof == ESCAPE for c in plan.candidates)


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_planned_pregrasp_has_no_ompl_escape(name):
    plan = planned(name)
    local = plan.maps.local_polygon
    q = plan.configuration
    search = find_escape(local, plan.maps.formation(plan.chosen), (q.x_mm, q.y_mm, q.theta_rad),
                         budget_s=1.0)  # fmt: skip
    assert search.valid_start and not search.escaped


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_object_motions_within_the_certified_margins_stay_collision_free(name):
    plan = planned(name)
    content = plan.to_json()
    q = plan.configuration
    formation = plan.maps.formation(plan.chosen)
    rng = np.random.default_rng(11)
    a = rng.uniform(0, 2 * np.pi, 200)
    r = content["margin_translation_mm"] * np.sqrt(rng.uniform(size=200))
    phi = np.radians(content["margin_rotation_deg"]) * rng.uniform(-1, 1, 200)
    base = np.array([q.x_mm, q.y_mm, q.theta_rad])
    shifted = base + np.c_[r * np.cos(a), r * np.sin(a), np.zeros(200)]
    turned = base + np.c_[np.zeros((200, 2)), phi]
    assert collision_free(plan.maps.local_polygon, formation, shifted).all()
    assert collision_free(plan.maps.local_polygon, formation, turned).all()


RECORDINGS = sorted(Path(__file__).parents[2].joinpath("recordings").glob("*.mcap"))


@pytest.fixture(scope="module")
def recorded_plans():
    """The nine committed recordings, perceived and planned with certification, once."""
    plans = {}
    for path in RECORDINGS:
        seen = perceive(read_capture(path))
        plans[path.stem] = plan_grasp(seen.polygon, HAND, grid=Grid(), certify=Refinement())
    return plans


@pytest.mark.parametrize("name", [p.stem for p in RECORDINGS])
def test_each_recording_is_planned_or_rejected_with_a_proof_never_undecided(recorded_plans, name):
    plan = recorded_plans[name]
    content = check_plan(plan.to_json(), source=name)
    if plan.verdict == PLANNED:
        assert content["proof"] == CAGE
        assert content["margin_translation_mm"] > 0
        assert plan.squeeze.certified and content["squeeze"]["outcome"] == "held"
        return
    # rejected: not cageable on the coarse maps, or every candidate disproved
    assert content["proof"] != UNDECIDED, plan.reason
    assert plan.reason.startswith("not safely cageable") or content["proof"] == ESCAPE
    for c in plan.candidates or []:
        escape = c.certificate.escape
        if escape is None:
            continue
        # the proof is a path: free on the exact polygon (shapely), densely, and it gets out
        formation = plan.maps.formation(c.width_index)
        path = escape.configurations
        samples = np.concatenate([
            a + np.linspace(0, 1, 2 + int(
                (np.hypot(*(b[:2] - a[:2])) + formation.reach_mm * abs(b[2] - a[2]))
                / max(escape.narrowest_gap_mm, 1e-3)
            ))[:, None] * (b - a)
            for a, b in itertools.pairwise(path)
        ])  # fmt: skip
        assert collision_free(plan.maps.local_polygon, formation, samples).all(), name
        local = plan.maps.local_polygon
        centre = np.array(local.geometry.centroid.coords[0])
        radius = np.max(np.hypot(*(local.vertices_mm - centre).T))
        far = radius + formation.reach_mm + formation.finger_radius_mm  # no finger can touch
        assert np.hypot(*(path[-1, :2] - centre)) > far


def test_planned_recordings_have_no_ompl_escape_and_stay_free_within_their_margins(
    recorded_plans,
):
    planned_ones = {n: p for n, p in recorded_plans.items() if p.verdict == PLANNED}
    assert len(planned_ones) >= 5, sorted(recorded_plans)
    rng = np.random.default_rng(13)
    for name, plan in planned_ones.items():
        q = plan.configuration
        base = np.array([q.x_mm, q.y_mm, q.theta_rad])
        formation = plan.maps.formation(plan.chosen)
        local = plan.maps.local_polygon
        search = find_escape(local, formation, tuple(base), budget_s=0.5)
        assert search.valid_start and not search.escaped, name
        content = plan.to_json()
        a = rng.uniform(0, 2 * np.pi, 100)
        r = content["margin_translation_mm"] * np.sqrt(rng.uniform(size=100))
        phi = np.radians(content["margin_rotation_deg"]) * rng.uniform(-1, 1, 100)
        # each margin on its own: a translation, or a rotation about the hand centre
        shifted = base + np.c_[r * np.cos(a), r * np.sin(a), np.zeros(100)]
        turned = base + np.c_[np.zeros((100, 2)), phi]
        assert collision_free(local, formation, shifted).all(), name
        assert collision_free(local, formation, turned).all(), name
