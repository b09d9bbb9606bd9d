"""caging_wide's opening: the widest from which closing to the pre-grasp sweeps no finger
across the perceived polygon."""

import numpy as np
import pytest

from cagepipe.errors import PlanError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon, distance
from cagepipe.robustness.wide import HAND_MAXIMUM, POLYGON, sweep_clearance, widest_opening

HAND = Hand()  # h = 30 mm, w 10..80 mm, r_f = 5 mm


def _bar_with_posts(post_x_mm: float) -> Polygon:
    """A bar along x (|y| <= 4 mm) whose ends rise into posts at |x| in [post_x, post_x + 6],
    |y| <= 24 mm: the fingers (±w/2, ±15) clear the bar, and a wide opening lands on a post."""
    a, b = post_x_mm, post_x_mm + 6.0
    return Polygon(
        np.array(
            [
                [-b, -24], [-a, -24], [-a, -4], [a, -4], [a, -24], [b, -24],
                [b, 24], [a, 24], [a, 4], [-a, 4], [-a, 24], [-b, 24],
            ],
            dtype=float,
        )
    )  # fmt: skip


@pytest.mark.parametrize("theta", [0.0, 0.4])
def test_opening_stops_before_a_finger_would_land_on_the_object(theta):
    bar = _bar_with_posts(30.0).transformed(5.0, -3.0, theta)
    q = np.array([5.0, -3.0, theta])
    pregrasp = 36.0
    assert sweep_clearance(bar, HAND, q, pregrasp, pregrasp) > 0
    fingers_wide = HAND.formation(HAND.width_max_mm).fingers_at(q)
    assert np.min(distance(bar, fingers_wide)) < HAND.finger_radius_mm  # max opening collides
    opening = widest_opening(bar, HAND, q, pregrasp)
    assert opening.limited_by == POLYGON
    assert pregrasp <= opening.width_mm < HAND.width_max_mm
    fingers = HAND.formation(opening.width_mm).fingers_at(q)
    assert np.min(distance(bar, fingers)) - HAND.finger_radius_mm == pytest.approx(
        opening.clearance_mm, abs=1e-9
    )
    assert opening.clearance_mm > 0
    # every opening in between is clear too, and a slightly wider one is not
    for w in np.linspace(pregrasp, opening.width_mm, 25):
        assert np.min(distance(bar, HAND.formation(w).fingers_at(q))) > HAND.finger_radius_mm
    wider = HAND.formation(opening.width_mm + 0.01).fingers_at(q)
    assert np.min(distance(bar, wider)) <= HAND.finger_radius_mm


def test_the_whole_range_is_used_when_nothing_is_in_the_way():
    bar = _bar_with_posts(60.0)  # posts beyond the fully open fingers (40 + 5 mm)
    q = np.array([0.0, 0.0, 0.0])
    opening = widest_opening(bar, HAND, q, 30.0)
    assert (opening.width_mm, opening.limited_by) == (HAND.width_max_mm, HAND_MAXIMUM)


def test_a_post_between_pregrasp_and_maximum_limits_the_opening_though_the_maximum_is_clear():
    """A thin post the fingers would sweep across while closing from the fully open hand."""
    bar = _bar_with_posts(28.0)  # posts at |x| in [28, 34] mm; fully open fingers at |x| = 40
    q = np.array([0.0, 0.0, 0.0])
    fingers_wide = HAND.formation(HAND.width_max_mm).fingers_at(q)
    assert np.min(distance(bar, fingers_wide)) > HAND.finger_radius_mm
    opening = widest_opening(bar, HAND, q, 30.0)
    assert opening.limited_by == POLYGON
    # the fingers' discs reach the posts' inner faces at w/2 + r_f = 28 mm
    assert opening.width_mm == pytest.approx(2 * (28.0 - HAND.finger_radius_mm), abs=2e-3)


def test_a_pregrasp_that_collides_has_no_opening():
    bar = _bar_with_posts(30.0)
    q = np.array([0.0, 0.0, 0.0])
    with pytest.raises(PlanError, match="overlap"):
        widest_opening(bar, HAND, q, 62.0)
    with pytest.raises(PlanError, match="range"):
        widest_opening(bar, HAND, q, 90.0)
