"""The caging test at paper resolution: analytic disks, invariance, symmetry, certified mode."""

import numpy as np
import pytest

from cagepipe.caging.cspace import Grid, offline_map
from cagepipe.caging.regions import ESCAPE, OBSTACLE, cage_test
from cagepipe.errors import GridError
from cagepipe.geometry.formation import Formation, rectangle
from cagepipe.geometry.polygon import Polygon, contains

GRID = Grid()


def disk(radius_mm: float, centre=(0.0, 0.0), n: int = 512) -> Polygon:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return Polygon(np.c_[centre[0] + radius_mm * np.cos(a), centre[1] + radius_mm * np.sin(a)])


def star(seed: int, n_rays: int = 8, radius_mm: float = 40.0) -> Polygon:
    rng = np.random.default_rng(seed)
    a = np.arange(n_rays) * 2 * np.pi / n_rays
    r = radius_mm * rng.integers(3, 11, n_rays) / 10
    return Polygon(np.c_[r * np.cos(a), r * np.sin(a)])


L_SHAPE = Polygon([[-30, -30], [30, -30], [30, -10], [-10, -10], [-10, 30], [-30, 30]])
TRIANGLE = Polygon([[-35, -25], [35, -25], [0, 35]])


def _disk_cases():
    """(r, w, h) with the analytic answer at least 3 mm away from both boundaries."""
    rng = np.random.default_rng(7)
    cases = []
    while len(cases) < 24:
        r = rng.uniform(12, 35)
        w, h = rng.uniform(8, 70, 2)
        lo, hi = max(w, h), np.hypot(w, h)
        if min(abs(2 * r - lo), abs(2 * r - hi)) > 3 and (hi - lo) > 8:
            cases.append((round(r, 2), round(w, 2), round(h, 2)))
    return cases


@pytest.mark.parametrize(("r", "w", "h"), _disk_cases())
def test_disk_caged_iff_between_side_and_diagonal(r, w, h):
    expected = max(w, h) < 2 * r < np.hypot(w, h)
    result = cage_test(disk(r), offline_map(rectangle(w, h), GRID))
    assert result.caged == expected, (result.regions[:3], expected)
    if expected:
        labels = result.labels()
        assert np.all((labels == 1).any(axis=(1, 2))), "the cage of a disk holds at every θ"


def test_disk_region_is_box_of_centres_that_keep_fingers_outside():
    r, w, h = 25.0, 40.0, 30.0
    result = cage_test(disk(r), offline_map(rectangle(w, h), GRID))
    labels = result.labels()
    f = rectangle(w, h)
    t, i, j = np.argwhere(labels == 1)[::97].T
    q = np.stack([GRID.x_mm()[i], GRID.y_mm()[j], GRID.theta_rad()[t]], axis=-1)
    fingers = f.fingers_at(q)
    assert not contains(disk(r), fingers).any()
    assert np.all(np.hypot(q[:, 0], q[:, 1]) < r)


@pytest.mark.parametrize(
    "polygon",
    [L_SHAPE, TRIANGLE, star(1), star(2, n_rays=16)],
    ids=["L", "triangle", "star8", "star16"],
)
@pytest.mark.parametrize("formation", [(48, 30), (32, 20), (64, 40)])
def test_verdict_invariant_under_rigid_motion_and_mirroring(polygon, formation):
    omap = offline_map(rectangle(*formation), GRID)
    base = cage_test(polygon, omap)
    for x, y, theta, mirror in [
        (7.3, -4.1, 0.0, False),
        (0, 0, 1.1, False),
        (-3.7, 5.2, 2.6, False),
        (0, 0, 0, True),
        (2.2, 1.9, 4.0, True),
    ]:
        moved = cage_test(polygon.transformed(x, y, theta, mirror), omap)
        assert moved.caged == base.caged, (x, y, theta, mirror, base.regions[:3], moved.regions[:3])
        if base.caged:  # sizes move with the discretisation of thin passages, not wholesale
            assert 0.5 < moved.largest_region / base.largest_region < 2


@pytest.mark.parametrize("seed", range(6))
def test_symmetry_gives_the_same_regions_as_the_full_grid(seed):
    polygon = star(seed, n_rays=[4, 8, 16][seed % 3])
    for formation in (rectangle(40, 30), rectangle(30, 30), rectangle(64, 20)):
        fast = cage_test(polygon, offline_map(formation, GRID))
        full = cage_test(polygon, offline_map(formation, GRID, use_symmetry=False))
        assert fast.order > 1 and full.order == 1
        assert np.array_equal(fast.regions, full.regions)
        a, b = fast.labels(), full.labels()
        assert np.array_equal(a == OBSTACLE, b == OBSTACLE)
        assert np.array_equal(a == ESCAPE, b == ESCAPE)
        pairs = np.unique(np.c_[a[a > 0], b[b > 0]], axis=0)
        assert len(pairs) == len(fast.regions)  # one-to-one between the two labellings


def test_regions_are_enclosed_and_sorted():
    result = cage_test(star(3), offline_map(rectangle(48, 30), GRID))
    labels = result.labels()
    sizes = [(labels == k).sum() for k in range(1, len(result.regions) + 1)]
    assert sizes == list(result.regions)
    assert sizes == sorted(sizes, reverse=True)
    border = np.concatenate(
        [
            labels[:, 0].ravel(),
            labels[:, -1].ravel(),
            labels[:, :, 0].ravel(),
            labels[:, :, -1].ravel(),
        ]
    )
    assert np.all(border == ESCAPE)


def test_asymmetric_formation_of_three_fingers():
    a = np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])
    for ring_mm, expected in [(21.5, True), (24.0, False)]:
        fingers = Formation(ring_mm * np.c_[np.cos(a), np.sin(a)])
        result = cage_test(disk(20), offline_map(fingers, GRID))
        assert result.order == 1
        # a 40 mm disk passes between two fingers when the chord ring·√3 exceeds 40 mm
        assert result.caged == expected, result.regions[:3]


def test_certified_mode_is_conservative():
    rng = np.random.default_rng(3)
    moved = 0
    for seed in range(8):
        polygon = star(seed, n_rays=int(rng.choice([4, 8, 16])))
        omap = offline_map(rectangle(48, 30), GRID)
        plain = cage_test(polygon, omap)
        sure = cage_test(polygon, omap, certified=True)
        assert sure.obstacles.occupied.sum() <= plain.obstacles.occupied.sum()
        if sure.caged:  # its certainly-free boxes are enclosed in the plain C-space too
            assert plain.regions.sum() >= sure.largest_region
        moved += plain.caged != sure.caged
    assert moved < 8


def test_grid_too_small_is_an_error():
    with pytest.raises(GridError, match="grid too small"):
        cage_test(disk(35), offline_map(rectangle(80, 40), Grid(extent_mm=60)))


def test_region_at_matches_the_label_map():
    result = cage_test(star(4), offline_map(rectangle(48, 30), GRID))
    labels = result.labels()
    rng = np.random.default_rng(0)
    boxes = [tuple(b) for b in np.argwhere(labels > 0)[::53]]
    boxes += [tuple(int(v) for v in rng.integers(0, 144, 3)) for _ in range(300)]
    for box in boxes:
        assert result.region_at(box) == labels[box]
