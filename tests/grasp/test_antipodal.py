"""The antipodal baseline: exact jaw closing, the friction-cone check, and the planner."""

import numpy as np
import pytest

from cagepipe.errors import PlanError
from cagepipe.geometry.parallel_jaw import ParallelJaw
from cagepipe.geometry.polygon import Polygon, distance
from cagepipe.grasp.antipodal import JawGrasp, _close_many, close_jaws, plan_antipodal

BOX = Polygon([[-25, -15], [25, -15], [25, 15], [-25, 15]])  # 50 x 30 mm
JAW = ParallelJaw()  # r_f = 5 mm, 10..80 mm, μ = 0.4 (cone half-angle 21.8°)


def test_box_grasped_across_its_faces_holds():
    closing = close_jaws(BOX, JawGrasp(0.0, 0.0, np.pi / 2, 45.0), JAW)
    assert closing.collision_free and closing.contacts and closing.held
    np.testing.assert_allclose(closing.contacts_mm, [[0, 15], [0, -15]], atol=1e-9)
    np.testing.assert_allclose(closing.centres_mm, [[0, 20], [0, -20]], atol=1e-9)
    assert not closing.corner.any()
    np.testing.assert_allclose(closing.angle_rad, 0.0, atol=1e-9)


def test_oblique_closing_line_is_outside_the_friction_cone():
    # 30° through the centre of an 80 x 30 box: both fingers land on the long faces, at
    # x = ±20 / tan 30°, and the squeeze line is atan(2 x / 30) = 66.6° off their normals
    box = Polygon([[-40, -15], [40, -15], [40, 15], [-40, 15]])
    jaw = ParallelJaw(width_max_mm=100.0)
    grasp = JawGrasp(0.0, 0.0, np.radians(30), 100.0)
    closing = close_jaws(box, grasp, jaw)
    assert closing.contacts and not closing.corner.any()
    x = 20 / np.tan(np.radians(30))
    np.testing.assert_allclose(closing.contacts_mm, [[x, 15], [-x, -15]], atol=1e-9)
    np.testing.assert_allclose(closing.angle_rad, np.arctan2(2 * x, 30))
    assert not closing.in_friction_cone and not closing.held
    # the friction coefficient is what decides: μ = 3 (71.6°) holds the same grasp
    assert close_jaws(box, grasp, ParallelJaw(width_max_mm=100.0, friction=3.0)).held


def test_finger_caught_on_a_corner_off_its_normal_fails():
    # the closing line runs 2 mm above the top face: each disc meets a top corner with its rim,
    # so the contact normal (vertex to disc centre) is asin(2/5) = 23.6° off the squeeze line
    closing = close_jaws(BOX, JawGrasp(0.0, 17.0, 0.0, 70.0), JAW)
    assert closing.contacts and closing.corner.all()
    np.testing.assert_allclose(closing.contacts_mm, [[25, 15], [-25, 15]], atol=1e-9)
    np.testing.assert_allclose(np.degrees(closing.angle_rad), np.degrees(np.arcsin(0.4)))
    assert not closing.held


def test_approach_onto_the_object_collides():
    closing = close_jaws(BOX, JawGrasp(0.0, 0.0, np.pi / 2, 36.0), JAW)  # fingers 2 mm deep
    assert not closing.collision_free and not closing.held


def test_jaws_closing_beside_the_object_touch_nothing():
    closing = close_jaws(BOX, JawGrasp(0.0, 30.0, 0.0, 70.0), JAW)
    assert closing.collision_free and not closing.touched.any() and not closing.held
    # they stop at the closed width
    np.testing.assert_allclose(np.hypot(*np.subtract(*closing.centres_mm)), JAW.width_min_mm)


def test_disc_contact_is_exact_on_a_random_star():
    rng = np.random.default_rng(3)
    a = np.arange(11) * 2 * np.pi / 11
    r = 40 * rng.uniform(0.3, 1.0, 11)
    star = Polygon(np.c_[r * np.cos(a), r * np.sin(a)])
    grasps = [JawGrasp(*rng.uniform(-15, 15, 2), rng.uniform(0, np.pi), 120.0) for _ in range(200)]
    closings = _close_many(star, grasps, ParallelJaw(width_max_mm=130.0))
    for g, c in zip(grasps, closings, strict=True):
        assert c.collision_free
        for f in range(2):
            if c.touched[f]:  # the disc touches: centre exactly r_f from the polygon
                d = float(distance(star, c.centres_mm[f]))
                assert d == pytest.approx(5.0, abs=1e-6)
                assert float(distance(star, c.contacts_mm[f])) < 1e-6
        assert close_jaws(star, g, ParallelJaw(width_max_mm=130.0)).touched.tolist() == (
            c.touched.tolist()
        )


def test_planner_grasps_a_box_across_the_centre_within_the_cone():
    placed = BOX.transformed(300.0, 20.0, np.radians(20))  # a face normal among the directions
    plan = plan_antipodal(placed, JAW)
    assert plan.planned and plan.closing.held
    assert plan.closing.margin_rad == pytest.approx(JAW.cone_half_angle_rad)
    mid = np.mean(plan.closing.contacts_mm, axis=0)
    assert np.hypot(mid[0] - 300.0, mid[1] - 20.0) < 1.5
    assert JAW.width_min_mm <= plan.grasp.opening_mm <= JAW.width_max_mm
    # replanned closing of the chosen grasp on the same polygon holds
    assert close_jaws(placed, plan.grasp, JAW).held


def test_planner_finds_nothing_when_the_object_is_wider_than_the_jaws():
    big = Polygon([[-50, -50], [50, -50], [50, 50], [-50, 50]])
    plan = plan_antipodal(big, JAW)
    assert not plan.planned and plan.feasible == 0
    assert "no antipodal grasp" in plan.reason


def test_bad_options_are_one_clear_error():
    with pytest.raises(PlanError, match="friction coefficient"):
        ParallelJaw(friction=0.0)
    with pytest.raises(PlanError, match="width range"):
        ParallelJaw(width_min_mm=90.0)
    with pytest.raises(PlanError, match="search steps"):
        plan_antipodal(BOX, JAW, theta_step_deg=0.0)
