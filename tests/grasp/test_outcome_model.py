"""The chance planner's outcome model against the MuJoCo pick, and its landing rule."""

import numpy as np
import shapely

from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.outcome_model import predict
from cagepipe.physics.pick import PhysicsSettings
from cagepipe.robustness.scoring import score_physics

HAND = Hand()


def _bar(length_mm: float, thickness_mm: float) -> Polygon:
    """A bar along x centred on (300, 0)."""
    x, y = length_mm / 2, thickness_mm / 2
    return Polygon(np.array([[300 - x, -y], [300 + x, -y], [300 + x, y], [300 - x, y]]))


def _mujoco_held(truth: Polygon, pregrasp) -> bool:
    settings = PhysicsSettings()
    outcome = score_physics(truth, settings.hand_model(HAND), np.array(pregrasp[:3]),
                            pregrasp[3], HAND.width_min_mm, settings)  # fmt: skip
    return outcome.lifted and outcome.held


def test_a_squeeze_that_drops_the_object_in_mujoco_is_predicted_to_fail():
    bar = _bar(60.0, 8.0)  # passes between the finger pairs (|y| < 10 mm is never touched)
    pregrasp = (300.0, 0.0, 0.0, 76.0)
    assert not _mujoco_held(bar, pregrasp)
    clear, held = predict([bar.geometry], HAND, np.array([pregrasp]))
    assert clear[0, 0] and not held[0, 0]


def test_a_squeeze_that_holds_in_mujoco_is_predicted_to_hold():
    block = _bar(40.0, 40.0)
    pregrasp = (300.0, 0.0, 0.0, 76.0)
    assert _mujoco_held(block, pregrasp)
    clear, held = predict([block.geometry], HAND, np.array([pregrasp]))
    assert clear[0, 0] and held[0, 0]


def test_a_finger_landing_on_a_sample_fails_on_that_sample_only():
    small, large = _bar(40.0, 40.0), _bar(70.0, 40.0)  # the 70 mm bar is under the fingers
    pregrasp = np.array([[300.0, 0.0, 0.0, 66.0]])
    clear, held = predict([small.geometry, large.geometry], HAND, pregrasp)
    assert clear[0].tolist() == [True, False]
    assert held[0].tolist() == [True, False]


def test_an_object_wider_than_the_opening_is_never_clear():
    disc = shapely.Point(300, 0).buffer(50.0)
    clear, held = predict([disc], HAND, np.array([[300.0, 0.0, t, 80.0] for t in (0, 1, 2)]))
    assert not clear.any() and not held.any()
