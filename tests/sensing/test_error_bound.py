"""Perception's own error bound: fusing more frames shrinks the boundary error and the bound."""

import numpy as np
import pytest

from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing.error_bound import error_bound
from cagepipe.sensing.outline_accuracy import boundary_distances_mm, boundary_error_mm
from cagepipe.sensing.perception import perceive
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.sensing.sr4000 import NoiseModel, simulate_capture
from cagepipe.shapes import DEMO_OUTLINES, fit_circle

L_SHAPE = Polygon(fit_circle(DEMO_OUTLINES["concave_l"][0], 75.0))
POSE = np.array([300.0, 5.0, 0.7])
SEEDS = (1, 2, 3)


def _perceived(n_frames: int, seed: int):
    capture = simulate_capture(
        L_SHAPE, POSE, seed=seed, n_frames=n_frames, noise=NoiseModel(scale=1.5)
    )
    seen = perceive(capture, options=PerceptionOptions(seed=seed))
    assert seen.verdict == "target", seen.reason
    return seen


@pytest.fixture(scope="module")
def by_frames():
    """{frames: [(mean boundary error mm, reported bound mm), ...] over SEEDS}."""
    truth = L_SHAPE.transformed(*POSE)
    out = {}
    for n in (2, 20):
        out[n] = []
        for seed in SEEDS:
            seen = _perceived(n, seed)
            mean = float(np.mean(boundary_distances_mm(seen.polygon, truth)))
            out[n].append((mean, seen.quality["error_bound_mm"]))
    return out


def test_fusing_more_frames_shrinks_the_measured_boundary_error(by_frames):
    two = np.mean([e for e, _ in by_frames[2]])
    twenty = np.mean([e for e, _ in by_frames[20]])
    # fusion averages the per-frame lateral noise; without it the errors would be alike
    assert twenty < 0.75 * two, (two, twenty)


def test_the_reported_bound_shrinks_with_the_frames_and_stays_above_its_fixed_part(by_frames):
    options = PerceptionOptions()
    for n in (2, 20):
        for _, bound in by_frames[n]:
            assert bound > options.cell_mm
    assert max(b for _, b in by_frames[20]) < min(b for _, b in by_frames[2])


def test_bound_is_unknown_with_one_frame_and_grows_with_the_spread():
    square = Polygon(np.array([[0, 0], [40, 0], [40, 40], [0, 40]], float))
    one = error_bound(square, [square], simplification_mm=1.0, cell_mm=0.5)
    assert np.isnan(one.bound_mm)
    near = [square.transformed(d, 0, 0) for d in (-0.5, 0.5)]
    far = [square.transformed(d, 0, 0) for d in (-2.0, 2.0)]
    b_near = error_bound(square, near, simplification_mm=1.0, cell_mm=0.5).bound_mm
    b_far = error_bound(square, far, simplification_mm=1.0, cell_mm=0.5).bound_mm
    assert 1.5 < b_near < b_far


def test_boundary_error_of_a_shifted_polygon_is_the_shift():
    square = Polygon(np.array([[0, 0], [40, 0], [40, 40], [0, 40]], float))
    # shifting by 1 mm along x: the vertical sides are 1 mm off, the horizontal ones 0
    assert boundary_error_mm(square.transformed(1.0, 0, 0), square) == pytest.approx(1.0, abs=0.05)
    assert boundary_error_mm(square, square) == pytest.approx(0.0, abs=1e-9)
