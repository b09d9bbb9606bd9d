"""Physics picks against hand calculations and the planner: lifted, held, or why not."""

import dataclasses
import functools

import numpy as np
import pytest

from cagepipe.arm.pick_path import straight_pick
from cagepipe.caging.cspace import Grid
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.parallel_jaw import ParallelJaw
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.antipodal import JawGrasp, close_jaws
from cagepipe.grasp.plan import PLANNED, plan_grasp
from cagepipe.physics.outcome import DROPPED, LANDED, SLIPPED, SQUEEZED_OUT
from cagepipe.physics.pick import PhysicsSettings, run_pick
from cagepipe.physics.scene import ContactSettings
from cagepipe.robustness.objects import DEMO_DIAMETER_MM
from cagepipe.shapes.demo import DEMO_OUTLINES, fit_circle

SETTINGS = PhysicsSettings()
JAW = ParallelJaw()
G_M_S2 = 9.81
TRIANGLE = Polygon(np.array([[-26, -15], [26, -15], [0, 30]], float))
L_SHAPE = Polygon(np.array([[-30, -30], [30, -30], [30, -10], [-10, -10], [-10, 30], [-30, 30]]))
U_SHAPE = Polygon(
    15.0 * np.array([[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3]], float)
)


def disk(radius_mm: float, n: int = 64) -> Polygon:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return Polygon(np.c_[radius_mm * np.cos(a), radius_mm * np.sin(a)])


def pick(polygon, hand, x, y, theta, width, grasp_width, settings=SETTINGS):
    path = straight_pick(x, y, theta, pregrasp_width_mm=width, grasp_width_mm=grasp_width)
    return run_pick(polygon, settings.hand_model(hand), path, (x, y, theta, width), settings)


@functools.cache
def caging_plan(name: str, square: bool = False):
    polygon = {"triangle": TRIANGLE, "L": L_SHAPE}[name]
    plan = plan_grasp(polygon, Hand(square=square), grid=Grid())
    assert plan.verdict == PLANNED, plan.reason
    return polygon, plan


@pytest.mark.parametrize(("factor", "held"), [(0.5, False), (0.9, False), (1.1, True), (2.0, True)])
def test_a_squeezed_disk_drops_below_the_friction_limit_and_holds_above(factor, held):
    """Two fingers hold a disk of mass m when each squeezes with more than m g / (2 μ): the
    simulated limit lies within 10 % of the hand calculation."""
    obj = SETTINGS.object_model(disk(20.0))
    limit_n = obj.mass_kg * G_M_S2 / (2 * SETTINGS.contact.friction)
    settings = dataclasses.replace(SETTINGS, force_limit_n=factor * limit_n)
    outcome = pick(disk(20.0), JAW, 0.0, 0.0, 0.0, 60.0, 50.0, settings).outcome
    assert outcome.fingers_in_contact == 2
    assert outcome.held is held
    assert outcome.failure == (None if held else DROPPED)


def test_fingers_stop_at_the_true_concave_boundary_not_at_the_hull():
    """Jaws closing across the U's notch: one finger enters the notch and stops at its floor."""
    grasp = JawGrasp(22.5, 7.5, np.pi / 2, 70.0)  # halfway between the U's base and notch floor
    exact = close_jaws(U_SHAPE, grasp, JAW)
    exact_mm = float(np.hypot(*(exact.centres_mm[0] - exact.centres_mm[1])))
    hull_mm = 45.0 + 2 * JAW.finger_radius_mm  # the U is 45 mm deep: what its hull would give
    result = pick(U_SHAPE, JAW, 22.5, 7.5, np.pi / 2, 70.0, 10.0)
    sim = result.simulation
    at = sim.index(straight_pick(0, 0, 0, pregrasp_width_mm=70.0, grasp_width_mm=10.0)
                   .phase("squeeze").end_s)  # fmt: skip
    assert exact_mm == pytest.approx(25.0, abs=0.01)
    closed_mm = float(np.linalg.norm(np.subtract(*sim.fingers_mm[at, :, :2])))
    squeezed_in = 2 * result.outcome.peak_penetration_mm + 0.2  # soft contacts give a little
    assert closed_mm == pytest.approx(exact_mm, abs=squeezed_in)
    assert result.outcome.peak_penetration_mm < 1.0
    assert closed_mm < hull_mm - 20.0


@pytest.mark.parametrize("name", ["triangle", "L"])
def test_a_planned_caging_grasp_lifts_and_holds(name):
    polygon, plan = caging_plan(name)
    x, y, theta = plan.pregrasp_mm_rad()
    outcome = pick(polygon, Hand(), x, y, theta, plan.pregrasp_width_mm,
                   plan.squeeze.end_width_mm).outcome  # fmt: skip
    assert outcome.lifted and outcome.held, outcome.reason
    assert outcome.failure is None
    assert outcome.slip_mm <= SETTINGS.criteria.slip_tolerance_mm
    assert outcome.peak_force_n > 0
    assert 0 < outcome.peak_penetration_mm < 2.0


def test_the_square_hand_lifts_its_planned_triangle():
    polygon, plan = caging_plan("triangle", square=True)
    x, y, theta = plan.pregrasp_mm_rad()
    outcome = pick(polygon, Hand(square=True), x, y, theta, plan.pregrasp_width_mm,
                   plan.squeeze.end_width_mm).outcome  # fmt: skip
    assert outcome.held, outcome.reason
    assert outcome.fingers_in_contact >= 3  # all four close on it: it cannot be a pinch


def test_the_squeeze_pulls_an_offset_triangle_into_the_grasp():
    polygon, plan = caging_plan("triangle")
    x, y, theta = plan.pregrasp_mm_rad()
    outcome = pick(polygon, Hand(), x + 5.0, y, theta + np.radians(5.0), plan.pregrasp_width_mm,
                   plan.squeeze.end_width_mm).outcome  # fmt: skip
    assert outcome.held, outcome.reason
    assert outcome.moved_in_hand_mm > 2.0  # it was moved by the fingers, not left where it stood


@pytest.mark.parametrize("name", ["triangle", "L"])
def test_a_plan_shifted_so_a_finger_lands_on_the_object_fails_with_that_reason(name):
    polygon, plan = caging_plan(name)
    x, y, theta = plan.pregrasp_mm_rad()
    finger = Hand().formation(plan.pregrasp_width_mm).fingers_at(np.array([x, y, theta]))[0]
    inner = np.array(polygon.geometry.representative_point().coords[0])
    shift = inner - finger  # finger 0 comes down inside the object
    result = pick(polygon, Hand(), x + shift[0], y + shift[1], theta, plan.pregrasp_width_mm,
                  plan.squeeze.end_width_mm)  # fmt: skip
    assert result.outcome.failure == LANDED
    assert result.outcome.clearance_mm < 0
    assert result.simulation is None  # decided before the descent


def test_a_jaw_on_a_triangle_it_cannot_hold_fails():
    """Across the two slanted faces the contact normals lie outside the friction cone."""
    c = TRIANGLE.geometry.centroid.coords[0]
    assert not close_jaws(TRIANGLE, JawGrasp(c[0], c[1], 0.0, 78.0), JAW).held
    outcome = pick(TRIANGLE, JAW, c[0], c[1], 0.0, 78.0, 10.0).outcome
    assert not outcome.lifted
    assert outcome.failure in (SQUEEZED_OUT, DROPPED)


def test_the_same_pick_gives_the_same_outcome():
    polygon, plan = caging_plan("triangle")
    x, y, theta = plan.pregrasp_mm_rad()
    args = (polygon, Hand(), x + 2.0, y - 1.0, theta + 0.03, plan.pregrasp_width_mm,
            plan.squeeze.end_width_mm)  # fmt: skip
    first, second = pick(*args), pick(*args)
    assert first.outcome == second.outcome
    np.testing.assert_array_equal(first.simulation.object_mm, second.simulation.object_mm)


def test_the_configured_contact_settings_hold_where_mujoco_defaults_creep():
    """MuJoCo's defaults (pyramidal cone, impratio 1, solref 0.02) let a held disk slip."""
    held = pick(disk(20.0), JAW, 0.0, 0.0, 0.0, 60.0, 50.0).outcome
    loose = dataclasses.replace(SETTINGS, contact=ContactSettings.mujoco_defaults())
    crept = pick(disk(20.0), JAW, 0.0, 0.0, 0.0, 60.0, 50.0, loose).outcome
    assert held.held and held.slip_mm < 0.5
    assert crept.failure == SLIPPED and crept.slip_mm > 1.0


def test_the_noslip_solver_stops_creep_but_not_a_slide_past_the_friction_limit():
    """An L squeezed off-centre creeps 1.2 mm in the hold under soft friction alone (impratio
    10, elliptic cone); with the noslip solver it holds. With μ = 0.1 and 1 N, too little to
    carry its weight, it still drops."""
    outline, height = DEMO_OUTLINES["concave_l"]
    truth = Polygon(fit_circle(outline, DEMO_DIAMETER_MM)).transformed(305.357, 2.131, 1.778)
    x, y, theta, width = 317.671, -1.285, 2.767, 76.681
    settings = PhysicsSettings(object_height_mm=height)
    soft = dataclasses.replace(settings, contact=ContactSettings(noslip_iterations=0))
    weak = dataclasses.replace(settings, contact=ContactSettings(friction=0.1), force_limit_n=1.0)
    creep, hold, drop = (
        pick(truth, Hand(), x, y, theta, width, Hand().width_min_mm, s).outcome
        for s in (soft, settings, weak)
    )
    assert creep.failure == SLIPPED and creep.slip_mm > 1.0
    assert hold.held and hold.slip_mm < 0.2
    assert drop.failure == DROPPED
