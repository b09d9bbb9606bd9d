"""The outline sampler: its envelope covers a truth drawn with known noise, and not a far one."""

import numpy as np
import pytest
import shapely

from cagepipe.errors import PolygonError
from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing.outline_samples import (
    Z_95_HALF_NORMAL,
    SamplerSettings,
    envelope_coverage,
    sample_outlines,
)


def _circle(radius_mm: float, n: int = 180) -> Polygon:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return Polygon(np.c_[300 + radius_mm * np.cos(a), radius_mm * np.sin(a)])


def _radii(outline) -> np.ndarray:
    """Distances (mm) of an outline sample's vertices from the test circles' centre (300, 0)."""
    return np.hypot(*(np.asarray(outline.exterior.coords) - [300, 0]).T)


def _noisy(polygon: Polygon, sigma_mm: float, seed: int) -> Polygon:
    """A 'true' outline: the polygon's boundary displaced along its normals by correlated
    Gaussian noise of standard deviation sigma (the model the sampler assumes)."""
    exact = SamplerSettings(scale=1.0, outward=0.0)
    samples = sample_outlines(polygon, 1, bound_mm=1.96 * sigma_mm, settings=exact, seed=seed)
    return Polygon(np.asarray(samples.outlines[0].exterior.coords)[:-1])


def test_envelope_covers_a_truth_of_known_noise():
    perceived = _circle(30.0)
    truth = _noisy(perceived, 1.0, seed=123)
    samples = sample_outlines(perceived, 200, bound_mm=1.96,
                              settings=SamplerSettings(scale=1.0, outward=0.0), seed=7)  # fmt: skip
    cover = envelope_coverage(samples, truth, (0.5, 0.95))
    assert cover[0.95] > 0.85
    assert 0.25 < cover[0.5] < 0.75


def test_envelope_misses_a_truth_beyond_the_noise():
    perceived = _circle(30.0)
    truth = _circle(36.0)  # 6 mm out, six standard deviations
    samples = sample_outlines(perceived, 100, bound_mm=1.96,
                              settings=SamplerSettings(scale=1.0, outward=0.0), seed=7)  # fmt: skip
    assert envelope_coverage(samples, truth, (0.95,))[0.95] < 0.05


def test_per_vertex_covariance_sets_the_spread_where_it_is():
    perceived = _circle(30.0, n=40)
    cov = np.tile(np.eye(2) * 1e-4, (40, 1, 1))
    cov[:20] = np.eye(2) * 4.0  # 2 mm on the first half, nearly exact on the second
    samples = sample_outlines(perceived, 50, covariance_mm2=cov, seed=1,
                              settings=SamplerSettings(floor_mm=0.01, outward=0.0))  # fmt: skip
    assert samples.rests_on == "per-vertex covariance"
    first = samples.sigma_mm[: len(samples.sigma_mm) // 2 - 2]
    second = samples.sigma_mm[len(samples.sigma_mm) // 2 + 2 :]
    assert np.allclose(first, 2.0, atol=0.05) and np.all(second < 0.05)
    radii = [_radii(o) for o in samples.outlines]
    assert np.std(np.concatenate(radii)) > 0.5


def test_samples_are_valid_polygons_and_carry_their_poses():
    samples = sample_outlines(_circle(20.0), 16, bound_mm=3.0, pose_sigma_mm=1.0, seed=2)
    assert len(samples) == 16 and samples.poses_mm_rad.shape == (16, 3)
    assert all(shapely.is_valid(o) for o in samples.outlines)
    assert np.std(samples.poses_mm_rad[:, 0]) > 0.2


def test_samples_carry_the_control_error_within_its_bounds():
    bounds = (3.0, 3.0, np.radians(5.0))
    samples = sample_outlines(_circle(20.0), 200, bound_mm=1.0, control_mm_rad=bounds, seed=4)
    spread = np.abs(samples.poses_mm_rad)
    assert np.all(spread <= np.array(bounds) + 1e-12)
    assert np.all(spread.max(axis=0) > 0.9 * np.array(bounds))  # uniform: it fills the box
    exact = sample_outlines(_circle(20.0), 8, bound_mm=1.0, seed=4)
    same = sample_outlines(_circle(20.0), 8, bound_mm=1.0, control_mm_rad=(0, 0, 0), seed=4)
    assert not exact.poses_mm_rad.any()
    assert all(a.equals_exact(b, 0) for a, b in zip(exact.outlines, same.outlines, strict=True))
    with pytest.raises(PolygonError, match="control error"):
        sample_outlines(_circle(20.0), 4, bound_mm=1.0, control_mm_rad=(-1.0, 0.0, 0.0))


def test_sampler_needs_an_error_model():
    with pytest.raises(PolygonError, match="error bound"):
        sample_outlines(_circle(20.0), 4, bound_mm=float("nan"))
    with pytest.raises(PolygonError, match="shape"):
        sample_outlines(_circle(20.0, n=10), 4, covariance_mm2=np.zeros((9, 2, 2)))


def test_bend_moves_corners_out_and_hollows_in():
    # an L: five convex corners and one concave; the mean sample, per point, against the L
    ell = Polygon([[0, 0], [60, 0], [60, 20], [20, 20], [20, 60], [0, 60]])
    bent = SamplerSettings(scale=1.0, outward=0.0, bend=1.0, floor_mm=0.01)
    samples = sample_outlines(ell, 200, bound_mm=1.96, settings=bent, seed=3)

    def mean_offset(x, y):  # mean signed distance of the samples' boundaries near (x, y)
        p = shapely.Point(x, y)
        d = [o.exterior.distance(p) * (1 if o.contains(p) else -1) for o in samples.outlines]
        return float(np.mean(d))  # > 0: the samples pass outside the point

    assert mean_offset(60, 0) > 0.5  # convex corner: pushed out by about σ · τ
    assert mean_offset(20, 20) < -0.5  # the hollow: pulled in
    assert abs(mean_offset(40, 0)) < 0.25  # a straight edge stays where it is


@pytest.mark.parametrize("dof", [2.5, 6.0])
def test_heavy_tailed_draws_follow_the_student_t(dof):
    from scipy.stats import t as student_t

    circle = _circle(60.0, n=360)  # radius 60 mm: a normal shift is a radial one
    heavy = SamplerSettings(scale=1.0, outward=0.0, floor_mm=0.01, dof=dof)
    samples = sample_outlines(circle, 400, bound_mm=1.96, settings=heavy, seed=5)
    radial = np.concatenate([_radii(o) for o in samples.outlines]) - 60.0
    expected = student_t.ppf([0.9, 0.975, 0.995], dof)  # σ_n = 1 mm
    assert np.allclose(np.quantile(radial, [0.9, 0.975, 0.995]), expected, rtol=0.12)
    plain = SamplerSettings(scale=1.0, outward=0.0, floor_mm=0.01)
    gaussian = sample_outlines(circle, 400, bound_mm=1.96, settings=plain, seed=5)
    tail = np.concatenate([_radii(o) for o in gaussian.outlines]) - 60.0
    assert np.quantile(tail, 0.995) < 0.85 * expected[2]


def test_heavy_tails_scale_whole_outlines_not_single_bumps():
    """Most heavy-tailed samples stay as close as a Gaussian's, a few are far off all along."""
    circle = _circle(60.0, n=360)

    def spread_per_sample(dof: float) -> np.ndarray:
        cfg = SamplerSettings(scale=1.0, outward=0.0, floor_mm=0.01, dof=dof)
        samples = sample_outlines(circle, 200, bound_mm=1.96, settings=cfg, seed=9)
        return np.array([np.std(_radii(o)) for o in samples.outlines])

    heavy, gaussian = spread_per_sample(2.5), spread_per_sample(np.inf)
    assert np.quantile(heavy, 0.9) / np.quantile(heavy, 0.1) > 3.0
    assert np.quantile(gaussian, 0.9) / np.quantile(gaussian, 0.1) < 2.0
    assert np.median(heavy) < 1.2 * np.median(gaussian)


def test_floor_is_the_smallest_spread_and_dof_must_be_positive():
    cfg = SamplerSettings(scale=1.0, outward=0.0, floor_mm=0.5)
    exact = sample_outlines(_circle(20.0), 2, bound_mm=0.0, settings=cfg)
    noisy = sample_outlines(_circle(20.0), 2, bound_mm=Z_95_HALF_NORMAL * 1.2, settings=cfg)
    assert np.allclose(exact.sigma_mm, 0.5) and np.allclose(noisy.sigma_mm, 1.2)
    with pytest.raises(PolygonError, match="dof"):
        SamplerSettings(dof=0.0)
