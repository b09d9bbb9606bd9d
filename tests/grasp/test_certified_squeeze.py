"""The squeeze followed on the certifier's fine maps breaks when the closing hand can leave
the object, and is unproven when the refinement cannot resolve what closes the cage.

The object is a bottle (a cavity with a neck) with the hand inside it: the hand's fingers
span w + 2 r_f along x and h + 2 r_f = 40 mm along y, so it leaves through the 35 mm neck
(44 mm long, longer than the hand) once w + 2 r_f < 35 mm, and not before: at any angle the
four finger centres span at least min(w, h) across the neck.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest

from cagepipe.caging.certify import CAGE, ESCAPE, Refinement, certify
from cagepipe.caging.cspace import Grid
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.maps import map_hand
from cagepipe.grasp.squeeze import BROKEN, UNPROVEN, certified_squeeze
from tests.escape import collision_free

HAND = Hand()
NECK_MM, NECK_TOP_MM = 35.0, 67.0
START_MM = 36.0  # the hand (46 × 40 mm) fits the 52 × 46 mm cavity and not the neck


def bottle() -> Polygon:
    """Cavity x ∈ [-26, 26], y ∈ [-23, 23] mm; neck x ∈ ±17.5, y ∈ [23, 67] mm."""
    n, top = NECK_MM / 2, NECK_TOP_MM
    outline = [(-34, -31), (34, -31), (34, top), (n, top), (n, 23), (26, 23), (26, -23),
               (-26, -23), (-26, 23), (-n, 23), (-n, top), (-34, top)]  # fmt: skip
    return Polygon(np.array(outline, dtype=np.float64))


def span_mm(width_mm: float) -> float:
    """Width of the four finger discs across the neck when the hand moves along it."""
    return width_mm + 2 * HAND.finger_radius_mm


@functools.cache
def hand_in_the_bottle():
    """The maps, the start width's index, the cavity centre (grid frame) and its proven cage."""
    maps = map_hand(bottle(), HAND, grid=Grid())
    k = int(np.flatnonzero(maps.widths_mm == START_MM)[0])
    q = np.array([-maps.centre_mm[0], -maps.centre_mm[1], 0.0])  # the cavity's centre
    cert = certify(maps.local_polygon, maps.formation(k), q, grid=maps.grid)
    assert cert.proof == CAGE
    return maps, k, q, cert.region


def test_hand_inside_a_bottle_slips_out_through_the_neck_once_narrower_than_it():
    maps, k, q, region = hand_in_the_bottle()
    sq = certified_squeeze(maps, k, region)
    assert sq.outcome == BROKEN
    # broken at the first 2 mm step whose span passes the neck; proven at every width above
    passes = [w for w in maps.widths_mm[k:] if span_mm(w) < NECK_MM]
    assert sq.end_width_mm == passes[0]
    assert sq.widths_mm[0] == START_MM and sq.widths_mm[-1] == sq.end_width_mm + 2.0
    assert all(span_mm(w) > NECK_MM for w in sq.widths_mm)
    assert (sq.region_boxes > 0).all()
    # the escape at that width, checked on the exact geometry (shapely) along the path
    formation = HAND.formation(sq.end_width_mm)
    escape = certify(maps.local_polygon, formation, q, grid=maps.grid)
    assert escape.proof == ESCAPE
    path = escape.escape.configurations
    step_mm = escape.escape.narrowest_gap_mm  # no finger moves farther between two samples
    pieces = []
    for a, b in itertools.pairwise(path):
        travel = np.hypot(*(b[:2] - a[:2])) + formation.reach_mm * abs(b[2] - a[2])
        u = np.linspace(0, 1, max(2, int(np.ceil(travel / step_mm)) + 1))
        pieces.append(a + u[:, None] * (b - a))
    samples = np.concatenate(pieces)
    assert collision_free(maps.local_polygon, formation, samples).all()
    far = np.hypot(*path[-1, :2]) - formation.reach_mm - formation.finger_radius_mm
    assert far > np.hypot(*maps.local_polygon.vertices_mm.T).max()


@pytest.mark.parametrize("floor_mm", [1.0])
def test_cage_closed_by_an_overlap_finer_than_the_floor_boxes_is_unproven(floor_mm):
    maps, k, _, region = hand_in_the_bottle()
    coarse = Refinement(floor_cell_mm=floor_mm, floor_dtheta_deg=2.0)
    offsets = maps.formation(k).offsets_mm
    assert coarse.levels(maps.grid, offsets) == [0]  # boxes of 1.33 mm, margins ρ > c/√2 = 0.94 mm
    sq = certified_squeeze(maps, k, region, refinement=coarse)
    assert sq.outcome == UNPROVEN
    # at the last width before the break the neck overlaps the hand by 0.5 mm a side, less
    # than the coarse boxes' margins: their walls cannot close it; the default floor does
    blocked = [w for w in maps.widths_mm[k:] if span_mm(w) > NECK_MM]
    narrowest = blocked[-1]
    assert (span_mm(narrowest) - NECK_MM) / 2 < maps.grid.cell_mm / np.sqrt(2)
    assert sq.end_width_mm == narrowest
    assert sq.widths_mm[-1] == narrowest + 2.0
    assert certified_squeeze(maps, k, region).widths_mm[-1] == narrowest
