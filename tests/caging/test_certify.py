"""Cage certification on refined grids: proven cages hold for the exact polygon, proven
escapes are exact paths, and the analytic disk window is decided both ways."""

from __future__ import annotations

import functools
import itertools
import json
import subprocess
import sys

import numpy as np
import pytest

from cagepipe.caging.certify import (
    CAGE,
    ESCAPE,
    FREE,
    MARGINAL,
    MARGINAL_FACTOR,
    UNDECIDED,
    WALL,
    CertifyError,
    Refinement,
    best_configuration,
    certify,
    margins,
)
from cagepipe.caging.certify.levels import Level
from cagepipe.caging.cspace import Grid
from cagepipe.geometry.formation import rectangle
from cagepipe.geometry.polygon import Polygon
from tests.escape import collision_free, find_escape

H, R_F = 30.0, 5.0


def disk(radius_mm: float, n: int = 96) -> Polygon:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return Polygon(np.c_[radius_mm * np.cos(a), radius_mm * np.sin(a)])


def disk_window(radius_mm: float) -> tuple[float, float]:
    """Open widths w that cage a disk at the formation centre (8:3 hand, h = 30, r_f = 5):
    the disk fits inside the four fingers and cannot pass between the two along x."""
    inner = 2 * np.sqrt((radius_mm + R_F) ** 2 - (H / 2) ** 2)
    return inner, 2 * (radius_mm + R_F)


@functools.cache
def certified(radius_mm: float, width_mm: float):
    return certify(disk(radius_mm), rectangle(width_mm, H, R_F), np.zeros(3))


def inside_window(radius_mm: float) -> float:
    lo, hi = disk_window(radius_mm)
    return round(0.5 * (lo + hi) * 2) / 2


@pytest.mark.parametrize("radius", [28.0, 30.0])
def test_disk_inside_the_analytic_window_is_a_proven_cage(radius):
    cert = certified(radius, inside_window(radius))
    assert cert.proof == CAGE
    assert cert.region_volume_mm2_rad > 0
    assert cert.level.cell_mm <= Grid().cell_mm


@pytest.mark.parametrize("radius", [28.0, 30.0])
def test_disk_just_outside_the_window_is_a_proven_escape(radius):
    _, hi = disk_window(radius)
    cert = certified(radius, hi + 2.0)
    assert cert.proof == ESCAPE
    path = cert.escape.configurations
    # independent check on the exact geometry (shapely), densely along the path
    formation = rectangle(hi + 2.0, H, R_F)
    samples = np.concatenate([np.linspace(a, b, 40) for a, b in itertools.pairwise(path)])
    assert collision_free(disk(radius), formation, samples).all()
    far = radius + formation.reach_mm + R_F
    assert np.hypot(*path[-1, :2]) > far
    assert 0 < cert.escape.narrowest_gap_mm < 2.0


@pytest.mark.parametrize("width", [67.0, 68.0])
def test_disk_near_the_window_edge_is_a_proven_cage_with_the_default_rounds(width):
    # the 60 mm disk is caged for 63.2 < w < 70 mm; 2–3 mm from the upper edge its leaks
    # close only at the finest levels, through ~50 of them: the rounds after the first few
    # go on with the kept search and split several leaks each
    lo, hi = disk_window(30.0)
    assert lo < width < hi
    cert = certify(disk(30.0), rectangle(width, H, R_F), np.zeros(3), refinement=Refinement())
    assert cert.proof == CAGE
    assert cert.region_volume_mm2_rad > 0
    # a fresh search of the final partition from q is exhausted inside the proven boxes
    part = cert.region.partition
    fresh = part.search(part.owner(np.zeros(3))[None, :], connect26=True, cap=10**7)
    assert fresh.outcome == 0
    proven = {tuple(b) for b in cert.region.boxes.tolist()}
    assert {tuple(b) for b in fresh.boxes[:, :4].tolist()} <= proven


def polyline_samples(path: np.ndarray, reach_mm: float, step_mm: float) -> np.ndarray:
    """Points along the polyline with no finger moving more than about step_mm between two."""
    pieces = []
    for a, b in itertools.pairwise(path):
        travel = np.hypot(*(b[:2] - a[:2])) + reach_mm * abs(b[2] - a[2])
        u = np.linspace(0, 1, max(2, int(np.ceil(travel / step_mm)) + 1))
        pieces.append(a + u[:, None] * (b - a))
    return np.concatenate(pieces)


@pytest.mark.parametrize("excess_mm", [0.05, 0.1])
def test_escape_through_a_passage_narrower_than_the_floor_box_margins_is_proven(excess_mm):
    # the 96-gon (apothem 29.984 mm) passes between two fingers along x once
    # w > 2 (apothem + r_f): a passage of at most excess/2 + 0.016 mm a side, far narrower
    # than the box margins ρ of the floor level (>= 0.15 mm): no certainly-free chain exists
    radius, width = 30.0, 2 * (30.0 + R_F) + excess_mm
    apothem = radius * np.cos(np.pi / 96)
    formation = rectangle(width, H, R_F)
    cert = certify(disk(radius), formation, np.zeros(3))
    assert cert.proof == ESCAPE
    widest_side_gap = (width - 2 * (apothem + R_F)) / 2
    assert 0 < cert.escape.narrowest_gap_mm <= widest_side_gap
    path = cert.escape.configurations
    samples = polyline_samples(path, formation.reach_mm, step_mm=cert.escape.narrowest_gap_mm)
    assert collision_free(disk(radius), formation, samples).all()
    assert np.hypot(*path[-1, :2]) > radius + formation.reach_mm + R_F


def test_every_certified_wall_collides_and_every_free_box_is_free_on_the_exact_polygon():
    cert = certified(30.0, inside_window(30.0))
    lo, hi, status = cert.region.classified_boxes()
    rng = np.random.default_rng(3)
    formation = rectangle(inside_window(30.0), H, R_F)
    for kind, expect in ((WALL, False), (FREE, True)):
        pick = rng.choice(np.flatnonzero(status == kind), size=200, replace=False)
        u = rng.uniform(size=(len(pick), 12, 3))
        u[:, :8] = np.array(np.meshgrid([0, 1], [0, 1], [0, 1])).reshape(3, 8).T  # corners
        q = lo[pick, None] + u * (hi[pick] - lo[pick])[:, None]
        assert (collision_free(disk(30.0), formation, q) == expect).all(), kind


def test_proven_cage_has_no_ompl_escape():
    width = inside_window(30.0)
    cert = certified(30.0, width)
    q, _ = best_configuration(cert.region)
    search = find_escape(disk(30.0), rectangle(width, H, R_F), tuple(q), budget_s=2.0)
    assert search.valid_start
    assert not search.escaped


def test_motions_within_the_certified_margins_stay_collision_free():
    width = inside_window(30.0)
    cert = certified(30.0, width)
    q, m = best_configuration(cert.region)
    assert m.translation_mm > 0 and m.rotation_deg > 0
    assert margins(cert.region, q) == m
    rng = np.random.default_rng(5)
    formation = rectangle(width, H, R_F)
    a = rng.uniform(0, 2 * np.pi, 300)
    r = m.translation_mm * np.sqrt(rng.uniform(size=300))
    shifted = q + np.c_[r * np.cos(a), r * np.sin(a), np.zeros(300)]
    turned = q + np.c_[np.zeros((300, 2)), np.radians(m.rotation_deg) * rng.uniform(-1, 1, 300)]
    assert collision_free(disk(30.0), formation, shifted).all()
    assert collision_free(disk(30.0), formation, turned).all()
    # and the margins are not vacuous: twice the translation margin reaches a finger
    beyond = q + np.c_[np.cos(a), np.sin(a), np.zeros(300)] * (m.translation_mm + 5.0)
    assert not collision_free(disk(30.0), formation, beyond).all()


def test_colliding_start_configuration_is_refused():
    with pytest.raises(CertifyError, match="collides with the polygon"):
        certify(disk(30.0), rectangle(60.0, H, R_F), np.zeros(3))


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("start_level", -1, "start_level must be an integer >= 0"),
        ("floor_cell_mm", 0.0, "floor_cell_mm must be > 0"),
        ("max_boxes", 10, "max_boxes must be >= 1000"),
        ("max_rounds", 0, "max_rounds must be an integer >= 1"),
        ("escape_chains", 0, "escape_chains must be an integer >= 1"),
        ("delta_mm", 0.0, "delta_mm must be >= 0.01 mm"),
    ],
)
def test_bad_refinement_is_refused_with_the_range(field, value, match):
    with pytest.raises(CertifyError, match=match):
        Refinement(**{field: value})


def test_refinement_levels_stop_at_the_floor():
    offsets = rectangle(60.0, H, R_F).offsets_mm
    levels = Refinement(floor_cell_mm=0.3, floor_dtheta_deg=0.1).levels(Grid(), offsets)
    assert levels == [0, 1, 2]  # 1.33 / 2² = 0.33 mm >= 0.3 mm, / 2³ would be below


def test_cli_cage_certify_adds_the_proof(tmp_path):
    polygon = tmp_path / "disk.json"
    polygon.write_text(json.dumps(disk(30.0).to_json()))
    w = inside_window(30.0)
    out = subprocess.run(
        [sys.executable, "-m", "cagepipe", "cage", "--polygon", str(polygon),
         "--formation", f"{w},{H}", "--finger-radius", str(R_F), "--certify"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    verdict = json.loads(out.stdout)
    assert verdict["proof"] == CAGE
    assert verdict["certified_region_volume_mm2_rad"] > 0
    assert verdict["certified_resolution_mm"] <= Grid().cell_mm


DELTA = 0.5  # a coarse tolerance keeps the δ tests' floors (and their run time) small
# the disk's passage is open at every θ: a cage for fingers thinner by δ closes along all of
# them, past the default rounds
PATIENT = 64


def side_gap_width(radius_mm: float, gap_mm: float) -> float:
    """Width w at which the disk passes between the two fingers along x with `gap_mm` a side
    (negative: the true fingers overlap it by that much at the narrowest)."""
    return 2 * (radius_mm + R_F + gap_mm)


def test_delta_floor_is_the_first_level_with_margins_below_half_delta():
    offsets = rectangle(66.0, H, R_F).offsets_mm
    for delta in (0.05, DELTA):
        levels = Refinement(delta_mm=delta).levels(Grid(), offsets)
        floor = Level.of(Grid(), levels[-1]).margins_mm(offsets).max()
        above = Level.of(Grid(), levels[-1] - 1).margins_mm(offsets).max()
        assert floor <= (MARGINAL_FACTOR - 1) * delta / 2 < above


@pytest.mark.parametrize("delta", [0.05, DELTA])
def test_delta_cage_of_the_disk_window_holds_with_fingers_thinner_by_delta(delta):
    width = inside_window(30.0)
    cert = certify(disk(30.0), rectangle(width, H, R_F), np.zeros(3),
                   refinement=Refinement(delta_mm=delta, max_rounds=PATIENT))  # fmt: skip
    assert cert.proof == CAGE
    assert cert.to_json()["certify_delta_mm"] == delta
    thinner = rectangle(width, H, R_F - delta)
    assert certify(disk(30.0), thinner, np.zeros(3)).proof == CAGE
    q, _ = best_configuration(cert.region)
    search = find_escape(disk(30.0), thinner, tuple(q), budget_s=2.0)
    assert search.valid_start and not search.escaped


@pytest.mark.parametrize("gap", [DELTA / 4, DELTA, 2.0])
def test_delta_passages_of_half_delta_two_delta_and_wide_are_exact_escapes(gap):
    # passages δ/2, 2δ and 4 mm wide (`gap` a side, so twice that in all)
    formation = rectangle(side_gap_width(30.0, gap), H, R_F)
    cert = certify(disk(30.0), formation, np.zeros(3), refinement=Refinement(delta_mm=DELTA))
    assert cert.proof == ESCAPE
    assert 0 < cert.escape.narrowest_gap_mm <= gap + 0.02  # the 96-gon's apothem is 16 µm in
    path = cert.escape.configurations
    samples = polyline_samples(path, formation.reach_mm, step_mm=cert.escape.narrowest_gap_mm)
    assert collision_free(disk(30.0), formation, samples).all()
    assert np.hypot(*path[-1, :2]) > 30.0 + formation.reach_mm + R_F


@pytest.mark.parametrize("overlap", [DELTA / 4, DELTA])
def test_delta_passage_closed_by_an_overlap_below_two_delta_is_marginal(overlap):
    # fingers thinner by δ pass (overlap δ/4) or just touch (overlap δ): no robust cage, and
    # no exact escape for the true fingers: an escape proven for fingers thinner by < 2δ
    formation = rectangle(side_gap_width(30.0, -overlap), H, R_F)
    cert = certify(disk(30.0), formation, np.zeros(3), refinement=Refinement(delta_mm=DELTA))
    assert cert.proof == MARGINAL
    assert -MARGINAL_FACTOR * DELTA < cert.marginal_gap_mm <= -overlap + 0.02
    assert cert.to_json()["marginal_gap_mm"] == cert.marginal_gap_mm
    thinner = rectangle(side_gap_width(30.0, -overlap), H, R_F + cert.marginal_gap_mm - 0.05)
    assert certify(disk(30.0), thinner, np.zeros(3)).proof == ESCAPE


def test_delta_passage_closed_by_an_overlap_above_two_delta_is_a_cage():
    formation = rectangle(side_gap_width(30.0, -2.5 * DELTA), H, R_F)
    refinement = Refinement(delta_mm=DELTA, max_rounds=PATIENT)
    cert = certify(disk(30.0), formation, np.zeros(3), refinement=refinement)
    assert cert.proof == CAGE
    thinner = rectangle(side_gap_width(30.0, -2.5 * DELTA), H, R_F - DELTA)
    assert certify(disk(30.0), thinner, np.zeros(3)).proof == CAGE


@pytest.mark.parametrize("overlap", [DELTA / 4, DELTA])
def test_delta_rounds_spent_on_a_passage_closed_below_two_delta_still_decide_it_marginal(overlap):
    # one round leaves the leak in coarse boxes: without δ that is undecided; with δ an exact
    # path for fingers thinner by 2δ through the leak proves the marginal answer
    formation = rectangle(side_gap_width(30.0, -overlap), H, R_F)
    hurried = certify(disk(30.0), formation, np.zeros(3), refinement=Refinement(max_rounds=1))
    assert hurried.proof == UNDECIDED
    cert = certify(disk(30.0), formation, np.zeros(3),
                   refinement=Refinement(delta_mm=DELTA, max_rounds=1))  # fmt: skip
    assert cert.proof == MARGINAL
    assert -MARGINAL_FACTOR * DELTA < cert.marginal_gap_mm <= -overlap + 0.02
    thinner = rectangle(side_gap_width(30.0, -overlap), H, R_F + cert.marginal_gap_mm - 0.05)
    assert certify(disk(30.0), thinner, np.zeros(3)).proof == ESCAPE


def test_delta_rounds_spent_on_a_passage_closed_above_two_delta_stay_undecided():
    formation = rectangle(side_gap_width(30.0, -2.5 * DELTA), H, R_F)
    cert = certify(disk(30.0), formation, np.zeros(3),
                   refinement=Refinement(delta_mm=DELTA, max_rounds=1))  # fmt: skip
    assert cert.proof == UNDECIDED
