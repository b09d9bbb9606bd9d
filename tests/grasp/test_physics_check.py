"""The chance planner's MuJoCo check: a squeeze the outcome model calls held but that slips
in MuJoCo is not chosen, and a plan whose choice slipped too often is refused."""

import dataclasses

import numpy as np
import pytest
import shapely

from cagepipe.errors import PlanError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.chance import ChanceOptions, plan_chance
from cagepipe.grasp.outcome_model import predict
from cagepipe.grasp.physics_check import (
    CHECK_TOLERANCE_MM,
    PhysicsCheck,
    choose,
    mujoco_held,
    refutes,
)
from cagepipe.physics.outcome import SLIPPED, finger_clearance_mm
from cagepipe.physics.pick import PhysicsSettings
from cagepipe.physics.scene import ContactSettings
from cagepipe.robustness.objects import DEMO_DIAMETER_MM
from cagepipe.robustness.scoring import score_physics
from cagepipe.shapes.demo import DEMO_OUTLINES, fit_circle

HAND = Hand()
L_SHAPE, HEIGHT_MM = DEMO_OUTLINES["concave_l"]
TRUTH = Polygon(fit_circle(L_SHAPE, DEMO_DIAMETER_MM)).transformed(305.357, 2.131, 1.778)
# Soft friction alone (noslip off), in which SLIPS creeps out of the 1 mm hold: the check's
# mechanics do not depend on why a pick fails in MuJoCo.
SETTINGS = PhysicsSettings(object_height_mm=HEIGHT_MM, contact=ContactSettings(noslip_iterations=0))
# found by benchmarks/outcome_model_agreement.py: the first slips in the hold, the second holds
SLIPS = np.array([317.671, -1.285, 2.767, 76.681])
HOLDS = np.array([317.382, -1.556, -0.549, 59.076])


def test_the_outcome_model_calls_held_a_squeeze_that_slips_in_mujoco():
    _, held = predict([TRUTH.geometry], HAND, np.array([SLIPS, HOLDS]))
    assert held[:, 0].tolist() == [True, True]
    assert not mujoco_held(TRUTH.geometry, HAND, SLIPS, SETTINGS)
    assert mujoco_held(TRUTH.geometry, HAND, HOLDS, SETTINGS)


def _wiggly(outline, amplitude_mm: float, n: int = 600):
    """`outline` resampled at n points, each moved along the boundary's normal by up to
    ±amplitude_mm (seeded): the small concavities of an outline sample."""
    ring = outline.exterior
    points = np.array([ring.interpolate(d).coords[0]
                       for d in np.linspace(0, ring.length, n, endpoint=False)])  # fmt: skip
    tangent = np.roll(points, -1, axis=0) - np.roll(points, 1, axis=0)
    normal = np.c_[tangent[:, 1], -tangent[:, 0]] / np.hypot(*tangent.T)[:, None]
    shift = np.random.default_rng(0).uniform(-amplitude_mm, amplitude_mm, n)
    return shapely.Polygon(points + shift[:, None] * normal)


def test_the_check_simplifies_away_wiggles_but_keeps_the_slip_and_the_hold():
    wiggly = _wiggly(TRUTH.geometry, 0.1)
    assert len(wiggly.exterior.coords) > 500
    assert len(wiggly.simplify(CHECK_TOLERANCE_MM).exterior.coords) < 60
    assert not mujoco_held(wiggly, HAND, SLIPS, SETTINGS)
    assert mujoco_held(wiggly, HAND, HOLDS, SETTINGS)


def test_the_check_keeps_a_spike_that_lands_a_finger():
    """A sliver 0.3 mm wide from the outline to a finger's centre lands the finger, with the
    check's simplification as without it."""
    model = SETTINGS.hand_model(HAND)
    x, y, theta, width = HOLDS
    c, s = np.cos(theta), np.sin(theta)
    finger = model.fingers_mm(width)[0] @ np.array([[c, s], [-s, c]]) + [x, y]
    ring = np.asarray(TRUTH.geometry.exterior.coords)[:-1]
    near = int(np.argmin(np.hypot(*(ring - finger).T)))
    spike = ring[near] + 1.0 * (finger - ring[near])  # up to the finger's centre
    edge = np.roll(ring, -1, axis=0)[near] - ring[near]
    base = ring[near] + 0.3 * edge / np.hypot(*edge)
    spiked = shapely.Polygon(np.insert(ring, near + 1, [spike, base], axis=0))
    assert spiked.is_valid
    assert finger_clearance_mm(Polygon(np.asarray(spiked.exterior.coords)[:-1]), model,
                               *HOLDS) < 0  # fmt: skip
    assert not mujoco_held(spiked, HAND, HOLDS, SETTINGS)
    assert mujoco_held(spiked, HAND, HOLDS, SETTINGS, tolerance_mm=0.0) is False


def test_the_check_and_the_scorer_hold_as_long_as_the_settings_say():
    """A slip shows only when the hold is long enough: 0.2 s is too short for SLIPS to slip."""
    short = dataclasses.replace(SETTINGS, hold_s=0.2)
    assert mujoco_held(TRUTH.geometry, HAND, SLIPS, short)
    assert not mujoco_held(TRUTH.geometry, HAND, SLIPS, SETTINGS)
    picks = [score_physics(TRUTH, s.hand_model(HAND), SLIPS[:3], SLIPS[3], HAND.width_min_mm, s)
             for s in (short, SETTINGS)]  # fmt: skip
    assert picks[1].simulated_s - picks[0].simulated_s == pytest.approx(0.8, abs=0.02)
    assert picks[0].held and picks[1].failure == SLIPPED


def test_the_check_passes_over_the_best_ranked_candidate_when_it_slips():
    candidates = np.array([SLIPS, HOLDS])
    model_held = np.ones((2, 1), bool)
    outlines = np.array([TRUTH.geometry], dtype=object)
    check = PhysicsCheck(candidates=2, samples=1, settings=SETTINGS)
    assert choose(np.array([0, 1]), candidates, model_held, outlines, HAND, check) == (1, 1, 1)
    # checking only the first: it stays the choice, with its slip on record (then refused)
    one = PhysicsCheck(candidates=1, samples=1, settings=SETTINGS)
    assert choose(np.array([0, 1]), candidates, model_held, outlines, HAND, one) == (0, 0, 1)


def test_a_chance_plan_whose_choice_slips_in_mujoco_is_refused(monkeypatch):
    # every candidate slips in "MuJoCo": the estimate alone would accept the block
    from cagepipe.grasp import physics_check

    block = Polygon(np.array([[280, -20], [320, -20], [320, 20], [280, 20]], dtype=float))
    fast = {"samples": 8, "confirm_samples": 40, "n_orientations": 4}
    sure = plan_chance(block, HAND, bound_mm=0.5, options=ChanceOptions(**fast),
                       physics=SETTINGS)  # fmt: skip
    assert sure.accepted and sure.physics_picks == 0  # no check asked
    monkeypatch.setattr(physics_check, "mujoco_held", lambda *a: False)
    checked = ChanceOptions(**fast, physics_candidates=3, physics_samples=2)
    slipped = plan_chance(block, HAND, bound_mm=0.5, options=checked, physics=SETTINGS)
    assert not slipped.accepted and slipped.success == sure.success
    assert (slipped.physics_held, slipped.physics_picks) == (0, 2)
    assert "slipped in MuJoCo too often" in slipped.reason and "MuJoCo held 0/2" in slipped.reason


def test_the_check_refuses_only_slips_that_reject_min_success():
    # P(at most h of 8 | 0.9): 7 → 0.57, 6 → 0.19, 5 → 0.038
    assert [refutes(h, 8, 0.9, 0.05) for h in (8, 7, 6, 5, 0)] == [False, False, False, True, True]
    assert [refutes(h, 8, 0.9, 1.0) for h in (8, 7)] == [False, True]  # level 1: any slip
    assert not refutes(0, 0, 0.9, 1.0)  # nothing simulated


def test_a_plan_that_slipped_once_in_eight_is_refused_only_at_level_one(monkeypatch):
    from cagepipe.grasp import physics_check

    block = Polygon(np.array([[280, -20], [320, -20], [320, 20], [280, 20]], dtype=float))
    picks = iter([False] + [True] * 100)  # the first pick slips, every later one holds
    monkeypatch.setattr(physics_check, "mujoco_held", lambda *a: next(picks))
    fast = {"samples": 8, "confirm_samples": 40, "n_orientations": 4,
            "physics_candidates": 1, "physics_samples": 8}  # fmt: skip
    tested = plan_chance(block, HAND, bound_mm=0.5, options=ChanceOptions(**fast),
                         physics=SETTINGS)  # fmt: skip
    assert tested.accepted and (tested.physics_held, tested.physics_picks) == (7, 8)
    picks = iter([False] + [True] * 100)
    strict = plan_chance(block, HAND, bound_mm=0.5, physics=SETTINGS,
                         options=ChanceOptions(**fast, physics_alpha=1.0))  # fmt: skip
    assert not strict.accepted and "slipped in MuJoCo too often" in strict.reason


def test_a_check_level_outside_zero_to_one_is_refused_by_name():
    for alpha in (0.0, 1.5, float("nan")):
        with pytest.raises(PlanError, match=r"plan\.chance_physics_alpha must be in \(0, 1\]"):
            ChanceOptions(physics_alpha=alpha)
