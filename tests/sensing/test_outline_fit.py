"""Model-based outline refinement: sub-pixel edges, thin parts, corners, fallback, covariance."""

import numpy as np
import pytest
import shapely

from cagepipe.errors import CaptureError, InputFileError
from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing import outline_fit
from cagepipe.sensing.perception import perceive
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.sensing.polygon_file import check_polygon_file, vertex_covariance_mm2
from cagepipe.sensing.sr4000 import Frame, NoiseModel, simulate_capture

REFINED = PerceptionOptions(refine_outline=True)
SQUARE = np.array([[-25.0, -25.0], [25.0, -25.0], [25.0, 25.0], [-25.0, 25.0]])


def _capture(outline, pose, *, noise: float, seed: int = 5, frames: int = 20):
    return simulate_capture(
        outline, pose, height_mm=30.0, n_frames=frames, seed=seed, noise=NoiseModel(scale=noise)
    )


@pytest.mark.parametrize("offset_px", [0.0, 0.25, 0.5])
def test_a_straight_edge_at_a_sub_pixel_offset_is_located_within_0_3_mm(offset_px):
    side_mm = 3.44  # a pixel's footprint on a 30 mm high top at 0.8 m
    capture = _capture(SQUARE, (300.0 + offset_px * side_mm, 2.0, 0.1), noise=1.0)
    seen = perceive(capture, options=REFINED)
    assert seen.quality["outline_method"] == "refined"
    a, b = capture.truth.polygon_table_mm[1:3]  # the edge facing away from the camera
    along = (b - a) / np.linalg.norm(b - a)
    normal = np.array([along[1], -along[0]])
    pts = shapely.get_coordinates(shapely.segmentize(seen.polygon.geometry.boundary, 0.25))
    s, d = (pts - a) @ along, (pts - a) @ normal
    middle = (s > 10.0) & (s < 40.0) & (np.abs(d) < 3.0)
    assert middle.sum() > 40
    assert abs(float(np.median(d[middle]))) < 0.3


def test_a_4_mm_wide_spike_is_kept_at_1x():
    spike = np.array(
        [[-20, -20], [20, -20], [20, -2], [42, -2], [42, 2], [20, 2], [20, 20], [-20, 20]], float
    )
    capture = _capture(spike, (300.0, 0.0, 0.3), noise=1.0, seed=2)
    seen = perceive(capture, options=REFINED)
    truth = Polygon(capture.truth.polygon_table_mm)
    assert seen.quality["outline_method"] == "refined"
    thin = shapely.intersection(truth.geometry, shapely.Point(*truth.vertices_mm[3]).buffer(18.0))
    kept = shapely.intersection(thin, seen.polygon.geometry).area / thin.area
    assert kept > 0.8
    tip = shapely.Point(*(0.5 * (truth.vertices_mm[3] + truth.vertices_mm[4])))
    assert shapely.distance(tip, seen.polygon.geometry) < 1.0
    assert seen.quality["boundary_p95_true_to_perceived_mm"] < 1.5


@pytest.mark.xfail(
    strict=True, reason="issue 22 target not met yet: one corner of the square is 0.91 mm off"
)
def test_a_corner_is_not_rounded_by_more_than_0_5_mm_at_0x():
    capture = _capture(SQUARE, (300.0, 3.0, 0.5), noise=0.0)
    seen = perceive(capture, options=REFINED)
    assert seen.quality["outline_method"] == "refined"
    gaps = [
        shapely.distance(shapely.Point(*c), seen.polygon.geometry.boundary)
        for c in capture.truth.polygon_table_mm
    ]
    assert max(gaps) < 0.5


def test_the_fallback_is_taken_and_named_when_the_fit_fails(monkeypatch):
    capture = _capture(SQUARE, (300.0, 0.0, 0.2), noise=1.0, frames=6)
    top_view = perceive(capture, options=PerceptionOptions(refine_outline=False))
    assert top_view.quality["outline_method"] == "fallback"

    def folding(fun, x0, **kwargs):  # a fit that folds the outline onto itself
        x = np.array(x0, dtype=float)
        n = len(x) - 4
        x[:n] = np.where(np.arange(n) % 2 == 0, 40.0, -40.0)
        return type("Result", (), {"x": x, "cost": 1.0, "fun": np.zeros(3), "jac": np.eye(len(x))})

    monkeypatch.setattr(outline_fit, "least_squares", folding)
    seen = perceive(capture, options=REFINED)
    assert seen.quality["outline_method"] == "fallback"
    assert "not a simple polygon" in seen.quality["outline_fallback_reason"]
    np.testing.assert_allclose(seen.polygon.vertices_mm, top_view.polygon.vertices_mm)
    assert seen.quality["error_bound_mm"] == top_view.quality["error_bound_mm"]


def test_bad_and_degenerate_frames_keep_their_clear_errors():
    capture = _capture(SQUARE, (300.0, 0.0, 0.0), noise=1.0, frames=3)
    nan = tuple(
        Frame(f.t_ns, np.full_like(f.xyz_mm, np.nan), f.intensity, f.confidence)
        for f in capture.frames
    )
    with pytest.raises(CaptureError, match="all NaN"):
        perceive(type(capture)(nan, capture.camera, capture.T_base_camera), options=REFINED)
    one = perceive(_capture(SQUARE, (300.0, 0.0, 0.0), noise=1.0, frames=1), options=REFINED)
    assert one.verdict == "target"  # one frame: no spread to measure, still an outline
    assert one.quality["outline_method"] in {"refined", "fallback"}


def test_the_covariance_is_one_2x2_block_per_vertex_in_the_polygon_file():
    capture = _capture(SQUARE, (300.0, 0.0, 0.3), noise=1.0, frames=10)
    seen = perceive(capture, options=REFINED)
    content = check_polygon_file(seen.to_json(capture="c", base_frame="base_link"), source="c")
    cov = vertex_covariance_mm2(content)
    assert cov.shape == (len(content["vertices_base_mm"]), 2, 2)
    np.testing.assert_allclose(cov, np.transpose(cov, (0, 2, 1)))
    assert np.all(np.linalg.eigvalsh(cov) >= -1e-12)
    assert 0.0 < float(np.max(cov)) < 4.0  # a sub-millimetre outline, not an arbitrary one
    content["vertex_covariance_mm2"] = content["vertex_covariance_mm2"][:-1]
    with pytest.raises(InputFileError, match="expected"):
        vertex_covariance_mm2(content)


def test_the_refined_bound_covers_the_true_p95_and_grows_with_the_depth_noise():
    bounds = []
    for noise in (0.0, 1.0, 2.0):
        seen = perceive(_capture(SQUARE, (300.0, 1.0, 0.4), noise=noise, seed=3), options=REFINED)
        assert seen.quality["outline_method"] == "refined"
        assert seen.quality["error_bound_mm"] >= seen.quality["boundary_p95_perceived_to_true_mm"]
        bounds.append(seen.quality["error_bound_mm"])
    assert bounds[0] < bounds[1] < bounds[2]
