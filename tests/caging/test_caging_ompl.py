"""The caging test against an independent check: OMPL escape search on exact geometry.

From the deepest configuration of a reported caging region OMPL finds no escape within its
budget; from a collision-free configuration of the escape component next to the object it
finds one. The certified rule's regions are sound and always hold; the default rule's can be
grid artefacts (FALSE_CAGES, checked as escapes). Shapes: analytic disks and seeded random
star-shaped polygons, each with the basic design's formation that cages it best, with point
fingers and 5 mm fingers.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from cagepipe.caging.clearance import exact_clearance_mm, optimal_configuration
from cagepipe.caging.cspace import Grid, offline_map
from cagepipe.caging.regions import ESCAPE, cage_test
from cagepipe.geometry.formation import Formation, basic_design_grid, rectangle
from cagepipe.geometry.polygon import Polygon
from tests.escape import find_escape

GRID = Grid()
CAGED_BUDGET_S = 0.3
ESCAPE_BUDGET_S = 3.0
SHAPES = 24
# default-rule regions that OMPL escapes from: seed 5 with 64 x 30 mm, r_f = 5 mm has a
# 553-box region at 150 x 150 x 144 that shrinks to 2 boxes at 300 x 300 x 288; seed 0 with
# 32 x 20 mm point fingers (a 97-box region) has an exact escape with a 0.37 mm gap (the box
# certifier proves it; RRTConnect finds it in 4 of 5 seeds within 3 s, and the 0.3 s budget
# of the no-escape check made that check pass only when it missed it)
FALSE_CAGES = {0, 5}


def disk(radius_mm: float, centre=(0.0, 0.0), n: int = 64) -> Polygon:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return Polygon(np.c_[centre[0] + radius_mm * np.cos(a), centre[1] + radius_mm * np.sin(a)])


def random_star(seed: int) -> Polygon:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(6, 16))
    a = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(12, 40, n)
    return Polygon(np.c_[r * np.cos(a), r * np.sin(a)])


@functools.cache
def best_formation(seed: int) -> tuple[Polygon, Formation, np.ndarray]:
    """Shape `seed` with the basic-design formation giving the largest region, and its labels."""
    polygon = random_star(seed)
    finger_radius = 5.0 if seed % 2 else 0.0
    results = []
    for w, h in basic_design_grid():
        omap = offline_map(rectangle(w, h, finger_radius), GRID)
        results.append((cage_test(polygon, omap).largest_region, omap))
    _, omap = max(results, key=lambda r: r[0])
    return polygon, omap.formation, cage_test(polygon, omap).labels()


def escape_start(polygon: Polygon, formation: Formation, labels: np.ndarray) -> np.ndarray:
    """The escape-component box centre over the object with the largest exact clearance."""
    t, i, j = np.nonzero(labels == ESCAPE)
    x, y = GRID.x_mm()[i], GRID.y_mm()[j]
    over = np.hypot(x, y) < np.max(np.hypot(*polygon.vertices_mm.T))
    q = np.c_[x[over], y[over], GRID.theta_rad()[t[over]]]
    return q[np.argmax(exact_clearance_mm(polygon, formation, q))]


@pytest.mark.parametrize(
    ("radius", "w", "h"), [(22.5, 40, 30), (20, 36, 30), (30, 50, 40), (26, 44, 40)]
)
def test_disk_cage_has_no_escape_and_opening_it_does(radius, w, h):
    polygon = disk(radius)
    formation = rectangle(w, h)
    result = cage_test(polygon, offline_map(formation, GRID))
    assert result.caged
    q = optimal_configuration(np.flatnonzero(result.labels() == 1), GRID, formation, polygon)
    inside = find_escape(polygon, formation, (q.x_mm, q.y_mm, q.theta_rad), budget_s=0.3)
    assert inside.valid_start and not inside.escaped
    wide = rectangle(2 * radius + 4, h)  # max(w, h) > 2r: the disk slips out along y
    assert not cage_test(polygon, offline_map(wide, GRID)).caged
    opened = find_escape(polygon, wide, (0.0, 0.0, 0.0), budget_s=ESCAPE_BUDGET_S)
    assert opened.valid_start and opened.escaped


@pytest.mark.parametrize("seed", range(SHAPES))
def test_escape_component_next_to_the_object_escapes(seed):
    polygon, formation, labels = best_formation(seed)
    q = escape_start(polygon, formation, labels)
    search = find_escape(polygon, formation, q, budget_s=ESCAPE_BUDGET_S)
    assert search.valid_start and search.escaped


@pytest.mark.parametrize("seed", [s for s in range(SHAPES) if s not in FALSE_CAGES])
def test_caging_region_has_no_escape(seed):
    polygon, formation, labels = best_formation(seed)
    component = np.flatnonzero(labels == 1)
    if len(component) <= 25:
        pytest.skip("no formation of the basic design cages this shape")
    q = optimal_configuration(component, GRID, formation, polygon)
    search = find_escape(polygon, formation, (q.x_mm, q.y_mm, q.theta_rad), budget_s=CAGED_BUDGET_S)
    assert search.valid_start and not search.escaped


@pytest.mark.parametrize("seed", sorted(FALSE_CAGES))
def test_false_cage_of_the_default_rule_is_an_escape(seed):
    """The default (box-centre) rule is not sound: OMPL escapes, the certified rule agrees."""
    polygon, formation, labels = best_formation(seed)
    component = np.flatnonzero(labels == 1)
    assert len(component) > 25
    q = optimal_configuration(component, GRID, formation, polygon)
    search = find_escape(
        polygon, formation, (q.x_mm, q.y_mm, q.theta_rad), budget_s=ESCAPE_BUDGET_S
    )
    assert search.valid_start and search.escaped
    assert not cage_test(polygon, offline_map(formation, GRID), certified=True).caged


def best_certified(seed: int) -> tuple[Polygon, Formation, np.ndarray] | None:
    """Shape `seed` with the basic-design formation of the largest certified region, if caged."""
    polygon = random_star(seed)
    finger_radius = 5.0 if seed % 2 else 0.0
    best = None
    for w, h in basic_design_grid():
        formation = rectangle(w, h, finger_radius)
        result = cage_test(polygon, offline_map(formation, GRID), certified=True)
        if result.caged and (best is None or result.largest_region > best[0].largest_region):
            best = (result, formation)
    return None if best is None else (polygon, best[1], best[0].labels())


def test_certified_caging_regions_have_no_escape():
    caged = [found for found in map(best_certified, range(SHAPES)) if found is not None]
    assert len(caged) >= 3  # the sample holds certified cages (seeds 3, 5, 6, 19, 21)
    for polygon, formation, labels in caged:
        q = optimal_configuration(np.flatnonzero(labels == 1), GRID, formation, polygon)
        q = (q.x_mm, q.y_mm, q.theta_rad)
        search = find_escape(polygon, formation, q, budget_s=CAGED_BUDGET_S)
        assert search.valid_start and not search.escaped
