"""The θ-slab certifier: always decided, its cages hold for fingers thinner by δ, its escapes
are exact paths, and it never contradicts the box certifier."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import shapely

from cagepipe.caging.certify import CAGE, ESCAPE, MARGINAL, MARGINAL_FACTOR, CertifyError, certify
from cagepipe.caging.certify.answers import Refinement
from cagepipe.caging.certify.slab_sets import Slabs
from cagepipe.caging.certify.slabs import certify_slabs
from cagepipe.caging.clearance import optimal_configuration
from cagepipe.caging.cspace import Grid, offline_map
from cagepipe.caging.regions import cage_test
from cagepipe.geometry.formation import rectangle
from cagepipe.geometry.polygon import Polygon
from cagepipe.shapes import random_set
from tests.caging.test_certify import (
    DELTA,
    R_F,
    H,
    disk,
    disk_window,
    inside_window,
    polyline_samples,
    side_gap_width,
)
from tests.escape import collision_free, find_escape


def assert_exact_escape(polygon: Polygon, formation, cert) -> None:
    """The path is free on shapely's exact distances, densely, and ends far away."""
    path = cert.escape.configurations
    step = max(min(cert.escape.narrowest_gap_mm, 0.5), 1e-3)
    samples = polyline_samples(path, formation.reach_mm, step)
    assert collision_free(polygon, formation, samples).all()
    centre = np.array(polygon.geometry.centroid.coords[0])
    radius = np.max(np.hypot(*(polygon.vertices_mm - centre).T))
    far = radius + formation.reach_mm + formation.finger_radius_mm
    assert np.hypot(*(path[-1, :2] - centre)) > far


@pytest.mark.parametrize("radius", [28.0, 30.0])
def test_disk_inside_the_window_is_a_cage_that_holds_for_fingers_thinner_by_delta(radius):
    width = inside_window(radius)
    cert = certify_slabs(disk(radius), rectangle(width, H, R_F), np.zeros(3), delta_mm=0.05)
    assert cert.proof == CAGE
    thinner = rectangle(width, H, R_F - 0.05)
    assert certify(disk(radius), thinner, np.zeros(3)).proof == CAGE  # the box certifier
    search = find_escape(disk(radius), thinner, (0.0, 0.0, 0.0), budget_s=2.0)
    assert search.valid_start and not search.escaped


@pytest.mark.parametrize("radius", [28.0, 30.0])
def test_disk_outside_the_window_is_an_exact_escape(radius):
    _, hi = disk_window(radius)
    formation = rectangle(hi + 2.0, H, R_F)
    cert = certify_slabs(disk(radius), formation, np.zeros(3), delta_mm=0.05)
    assert cert.proof == ESCAPE
    assert 0 < cert.escape.narrowest_gap_mm < 2.0
    assert_exact_escape(disk(radius), formation, cert)


@pytest.mark.parametrize("gap", [DELTA / 4, DELTA, 2.0])
def test_passages_of_a_quarter_delta_delta_and_wide_are_exact_escapes(gap):
    formation = rectangle(side_gap_width(30.0, gap), H, R_F)
    cert = certify_slabs(disk(30.0), formation, np.zeros(3), delta_mm=DELTA)
    assert cert.proof == ESCAPE
    assert 0 < cert.escape.narrowest_gap_mm <= gap + 0.02  # the 96-gon's apothem is 16 µm in
    assert_exact_escape(disk(30.0), formation, cert)


@pytest.mark.parametrize("overlap", [DELTA / 4, DELTA])
def test_passage_closed_by_an_overlap_below_two_delta_is_marginal(overlap):
    formation = rectangle(side_gap_width(30.0, -overlap), H, R_F)
    cert = certify_slabs(disk(30.0), formation, np.zeros(3), delta_mm=DELTA)
    assert cert.proof == MARGINAL
    assert -MARGINAL_FACTOR * DELTA <= cert.marginal_gap_mm <= -overlap + 0.02
    assert cert.to_json()["marginal_gap_mm"] == cert.marginal_gap_mm
    # fingers thinner by the reported overlap (and a little) escape: the box certifier agrees
    thinner = rectangle(side_gap_width(30.0, -overlap), H, R_F + cert.marginal_gap_mm - 0.05)
    assert certify(disk(30.0), thinner, np.zeros(3)).proof == ESCAPE


def test_passage_closed_by_an_overlap_above_two_delta_is_a_cage():
    width = side_gap_width(30.0, -2.5 * DELTA)
    cert = certify_slabs(disk(30.0), rectangle(width, H, R_F), np.zeros(3), delta_mm=DELTA)
    assert cert.proof == CAGE
    thinner = rectangle(width, H, R_F - DELTA)
    assert certify(disk(30.0), thinner, np.zeros(3)).proof == CAGE


def test_a_finger_in_a_room_with_a_slit_is_decided_by_the_slit_width():
    # four coincident fingers of radius 0.2 mm (no turn moves them) in a 20 mm room of a
    # 40 mm block, with a slit through its wall: gap 0.02 mm a side, overlap 0.02 mm
    # (below 2δ) or 0.18 mm (above 2δ)
    def room(slit_mm: float) -> Polygon:
        block = shapely.box(-20, -20, 20, 20).difference(shapely.box(-10, -10, 10, 10))
        cut = shapely.box(9, -slit_mm / 2, 21, slit_mm / 2)
        return Polygon(np.asarray(block.difference(cut).exterior.coords)[:-1])

    finger = rectangle(1e-9, 1e-9, 0.2)
    answers = {}
    for slit, proof in ((0.44, ESCAPE), (0.36, MARGINAL), (0.04, CAGE)):
        answers[slit] = certify_slabs(room(slit), finger, np.zeros(3), delta_mm=0.05)
        assert answers[slit].proof == proof, slit
    assert 0 < answers[0.44].escape.narrowest_gap_mm <= 0.02 + 1e-6
    assert -0.1 <= answers[0.36].marginal_gap_mm <= -0.02 + 1e-6


def test_offsets_of_the_object_bound_its_signed_distance_as_the_slabs_assume():
    # GEOS cuts an offset's arcs into chords: O's obstacle must lie inside {sd ≤ L} bounds
    # and U's must hold {sd ≤ r_f + e}; sampled on a spiky random shape, every level
    shape = random_set("a", 1, seed=7).shapes[0].polygon
    rng = np.random.default_rng(0)
    pts = rng.uniform(-45, 45, size=(20000, 2))
    sd = shapely.distance(shape.geometry.boundary, shapely.points(pts))
    sd = np.where(shapely.contains_xy(shape.geometry, pts[:, 0], pts[:, 1]), -sd, sd)
    for r_f in (0.0, 5.0):
        slabs = Slabs(shape, rectangle(48, 30, r_f), 0.05)
        for level in range(0, slabs.floor + 1, 2):
            e = slabs.excursion(level)
            for kind, target in (("O", r_f - 0.05 - e), ("U", r_f + e), ("T", r_f + e - 0.1)):
                radius, quad_segs, low = slabs._buffer(kind, level)
                area = shapely.buffer(shape.geometry, radius, quad_segs=quad_segs)
                inside = shapely.contains_xy(area, pts[:, 0], pts[:, 1])
                if kind == "O":
                    assert np.all(sd[inside] <= target) and np.all(inside[sd <= low - 1e-9])
                else:
                    assert np.all(inside[sd <= target])


def test_never_contradicts_the_box_certifier_on_study_cages():
    grid = Grid()
    shapes = random_set("b", 3, seed=2).shapes
    seen = set()
    for w, h in [(32, 30), (48, 20), (16, 40)]:
        formation = rectangle(w, h)
        omap = offline_map(formation, grid, supersample=3)
        for shape in shapes:
            result = cage_test(shape.polygon, omap, n_b=25)
            if not result.caged:
                continue
            flat, region = result.region_boxes()
            seed = optimal_configuration(flat[region == 1], grid, formation, shape.polygon)
            q = np.array([seed.x_mm, seed.y_mm, seed.theta_rad])
            slab = certify_slabs(shape.polygon, formation, q, delta_mm=0.05)
            box = certify(shape.polygon, formation, q, refinement=Refinement(max_rounds=6))
            seen.add(slab.proof)
            if slab.proof == CAGE:  # a cage for thinner fingers is one for the true fingers
                assert box.proof != ESCAPE
            if slab.proof in (ESCAPE, MARGINAL) and box.proof == CAGE:
                assert slab.proof == MARGINAL  # only a thin escape may meet a true cage
            if slab.proof == ESCAPE:
                assert_exact_escape(shape.polygon, formation, slab)
    assert seen & {CAGE}


def test_a_colliding_configuration_and_a_bad_delta_are_refused():
    formation = rectangle(inside_window(30.0), H, R_F)
    with pytest.raises(CertifyError, match="collides"):
        certify_slabs(disk(30.0), formation, np.array([25.0, 0.0, 0.0]))
    with pytest.raises(CertifyError, match="delta_mm"):
        certify_slabs(disk(30.0), formation, np.zeros(3), delta_mm=0.0)


def test_cli_cage_certify_with_slabs_reports_the_delta_answer(tmp_path):
    polygon = tmp_path / "disk.json"
    polygon.write_text(json.dumps(disk(30.0).to_json()))
    narrow = side_gap_width(30.0, 0.1)  # plain-rule caged: its passage is within a box
    answers = {}
    for w in (inside_window(30.0), narrow):
        out = subprocess.run(
            [sys.executable, "-m", "cagepipe", "cage", "--polygon", str(polygon),
             "--formation", f"{w},{H}", "--finger-radius", str(R_F), "--certify",
             "--method", "slabs"],
            capture_output=True, text=True, check=True,
        )  # fmt: skip
        answers[w] = json.loads(out.stdout)
    assert answers[inside_window(30.0)]["proof"] == CAGE
    assert answers[inside_window(30.0)]["certify_delta_mm"] == 0.05
    assert answers[narrow]["caged"] and answers[narrow]["proof"] == ESCAPE
    assert 0 < answers[narrow]["escape_gap_mm"] <= 0.12
