"""Size measures used to explain which shapes fail to be caged."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cagepipe.geometry.measures import enclosing_diameter_mm, minimum_width_mm, size_measures
from cagepipe.geometry.polygon import Polygon


def test_rectangle_measures_are_its_diagonal_area_and_short_side():
    m = size_measures(Polygon(np.array([[0, 0], [40, 0], [40, 10], [0, 10]], float)))
    assert m["enclosing_diameter_mm"] == pytest.approx(np.hypot(40, 10), rel=1e-6)
    assert m["area_mm2"] == pytest.approx(400)
    assert m["minimum_width_mm"] == pytest.approx(10)


def test_equilateral_triangle_width_is_its_height_not_a_side():
    a = np.radians([90, 210, 330])
    tri = Polygon(20 * np.c_[np.cos(a), np.sin(a)])
    assert minimum_width_mm(tri) == pytest.approx(30.0)  # 1.5 × circumradius
    assert enclosing_diameter_mm(tri) == pytest.approx(40.0, rel=1e-6)


@settings(max_examples=40, deadline=None)
@given(w=st.floats(2, 60), h=st.floats(2, 60), turn=st.floats(0, np.pi), notch=st.floats(0.1, 0.9))
def test_width_is_rotation_invariant_and_ignores_concavities(w, h, turn, notch):
    # a rectangle with a rectangular notch cut into its top side has the rectangle's width
    v = np.array([[0, 0], [w, 0], [w, h], [0.6 * w, h], [0.6 * w, (1 - notch) * h],
                  [0.4 * w, (1 - notch) * h], [0.4 * w, h], [0, h]])  # fmt: skip
    c, s = np.cos(turn), np.sin(turn)
    turned = Polygon(v @ np.array([[c, s], [-s, c]]))
    assert minimum_width_mm(turned) == pytest.approx(min(w, h), rel=1e-9, abs=1e-9)
