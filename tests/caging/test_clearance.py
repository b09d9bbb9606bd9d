"""Distance to a caging region's surface (θ periodic, θ as arc length) and the clearance."""

from __future__ import annotations

import numpy as np
import pytest

from cagepipe.caging.clearance import (
    distance_to_surface,
    exact_clearance_mm,
    metric_spacing_mm,
    optimal_configuration,
)
from cagepipe.caging.cspace import Grid
from cagepipe.geometry.formation import rectangle
from cagepipe.geometry.polygon import Polygon, distance

GRID = Grid(40, 40, 36, 20.0)


def test_theta_is_periodic_and_counted_as_arc_length():
    mask = np.zeros((36, 9, 9), dtype=bool)
    mask[:, 1:8, 1:8] = True  # a full turn in θ: only x–y walls
    d = distance_to_surface(mask, spacing_mm=(100.0, 1.0, 1.0))
    assert d[0, 4, 4] == pytest.approx(4.0)
    assert d[35, 4, 4] == pytest.approx(4.0)  # the seam is no wall
    mask[[20, 34, 35]] = False  # θ walls: slice 1 is 2 slices from 35 across the seam
    d = distance_to_surface(mask, spacing_mm=(0.5, 1.0, 1.0))
    assert d[1, 4, 4] == pytest.approx(1.0)
    assert d[33, 4, 4] == pytest.approx(0.5)
    assert d[10, 4, 4] == pytest.approx(4.0)  # 10 slices (5 mm) from 20: the x–y wall wins


def test_metric_spacing_uses_the_reach_and_the_box():
    formation = rectangle(40, 30)
    spacing = metric_spacing_mm(GRID, formation)
    assert spacing == pytest.approx((25.0 * GRID.dtheta_rad, GRID.cell_mm, GRID.cell_mm))


def test_exact_clearance_bounds_the_finger_motion_of_any_step_in_the_ball():
    polygon = Polygon([[-12, -12], [12, -12], [12, 12], [-12, 12]])
    formation = rectangle(40, 30, 2.0)
    q = np.array([0.4, -0.3, 0.1])
    eps = float(exact_clearance_mm(polygon, formation, q))
    assert eps > 0
    rng = np.random.default_rng(3)
    u = rng.normal(size=(2000, 3))
    u *= eps / np.linalg.norm(u, axis=1, keepdims=True)
    u[:, 2] /= formation.reach_mm
    gaps = distance(polygon, formation.fingers_at(q + u)) - formation.finger_radius_mm
    assert gaps.min() > 0
    # at q = 0 each finger (±20, ±15) is √(8² + 3²) mm from the square; |f_k| = reach
    at_centre = exact_clearance_mm(polygon, formation, np.zeros(3))
    assert at_centre == pytest.approx((np.sqrt(73.0) - 2.0) / np.sqrt(2.0))


def test_optimal_configuration_is_the_deepest_box_and_never_overstates():
    polygon = Polygon([[-12, -12], [12, -12], [12, 12], [-12, 12]])
    formation = rectangle(40, 30, 2.0)
    t, i, j = np.meshgrid(np.arange(36), np.arange(15, 25), np.arange(17, 23), indexing="ij")
    component = np.ravel_multi_index((t.ravel(), i.ravel(), j.ravel()), GRID.shape)
    q = optimal_configuration(component, GRID, formation, polygon)
    assert q.box[1] in (19, 20) and q.box[2] in (19, 20)  # the middle of the slab
    assert q.clearance_mm == min(q.grid_clearance_mm, q.exact_clearance_mm)
    gap = distance(polygon, formation.fingers_at(np.array([q.x_mm, q.y_mm, q.theta_rad])))
    assert q.clearance_mm <= gap.min() - formation.finger_radius_mm
