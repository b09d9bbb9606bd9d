"""The simulated SR4000: geometry of the pinhole, the scene it sees, its errors, its seeds."""

import numpy as np
import pytest

from cagepipe.errors import CaptureError
from cagepipe.sensing.sr4000 import CameraModel, NoiseModel, default_camera_pose, simulate_capture

IDEAL = NoiseModel(scale=0.0)
"""A sensor without errors."""

BOX = np.array([[-30.0, -20.0], [30.0, -20.0], [30.0, 20.0], [-30.0, 20.0]])


def _base(capture, frame=0):
    T = capture.T_base_camera
    return capture.frames[frame].xyz_mm.astype(float) @ T[:3, :3].T + T[:3, 3]


def test_camera_has_the_sr4000_resolution_and_field_of_view():
    cam = CameraModel()
    rays = cam.rays()
    assert rays.shape == (144, 176, 3)
    # outer pixel edges span 43.6° × 34.6°
    assert 2 * np.degrees(np.arctan((cam.width_px / 2) / cam.fx)) == pytest.approx(43.6)
    assert 2 * np.degrees(np.arctan((cam.height_px / 2) / cam.fy)) == pytest.approx(34.6)
    back = CameraModel.from_K(cam.K, 176, 144)
    assert back.fov_x_deg == pytest.approx(43.6) and back.fov_y_deg == pytest.approx(34.6)


def test_default_camera_is_0_8_m_above_the_plate_looking_down():
    T = default_camera_pose()
    assert T[2, 3] == pytest.approx(800.0)
    assert T[:3, 2] @ [0, 0, -1] > 0.95  # optical axis points down
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)


def test_noise_free_capture_shows_the_plate_at_zero_and_the_box_top_at_its_height():
    cap = simulate_capture(
        BOX, (300.0, 0.0, 0.0), height_mm=40.0, noise=NoiseModel(scale=0.0), n_frames=1
    )
    p = _base(cap)
    assert cap.frames[0].xyz_mm.shape == (144, 176, 3)
    inside = (np.abs(p[..., 0] - 300) < 25) & (np.abs(p[..., 1]) < 15)
    far = (np.abs(p[..., 0] - 300) > 60) | (np.abs(p[..., 1]) > 50)
    np.testing.assert_allclose(p[inside, 2], 40.0, atol=0.3)
    np.testing.assert_allclose(p[far & np.isfinite(p[..., 2]), 2], 0.0, atol=0.3)


def test_edges_give_mixed_pixels_between_top_and_plate():
    cap = simulate_capture(
        BOX, (300.0, 0.0, 0.0), height_mm=40.0, noise=NoiseModel(scale=0.0), n_frames=1
    )
    z = _base(cap)[..., 2]
    mixed = np.isfinite(z) & (z > 5) & (z < 35)
    assert 10 < mixed.sum() < 200  # a ring of flying pixels, not a smear


def test_repeatability_is_about_4_mm_on_the_plate_and_frames_differ():
    cap = simulate_capture(BOX, (300.0, 0.0, 0.0), n_frames=2, seed=1)
    z0, z1 = _base(cap, 0)[..., 2], _base(cap, 1)[..., 2]
    plate = np.isfinite(z0) & np.isfinite(z1) & (np.abs(z0) < 25) & (np.abs(z1) < 25)
    sd = np.std(z0[plate] - z1[plate]) / np.sqrt(2)
    assert 3.5 < sd < 7.0  # 4 mm at the image centre, more where the amplitude falls
    assert cap.frames[1].t_ns - cap.frames[0].t_ns == 50_000_000  # 20 Hz


def test_low_confidence_pixels_are_nan():
    cap = simulate_capture(BOX, n_frames=1, noise=NoiseModel(confidence_min=0.9))
    f = cap.frames[0]
    low = f.confidence < 0.9
    assert low.any() and np.all(np.isnan(f.xyz_mm[low]))
    assert np.all(np.isfinite(f.xyz_mm[~low]))


def test_same_seed_same_capture_other_seed_other_noise():
    a = simulate_capture(BOX, seed=5, n_frames=1).frames[0].xyz_mm
    b = simulate_capture(BOX, seed=5, n_frames=1).frames[0].xyz_mm
    c = simulate_capture(BOX, seed=6, n_frames=1).frames[0].xyz_mm
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(np.nan_to_num(a), np.nan_to_num(c))


def test_truth_is_the_placed_outline():
    cap = simulate_capture(BOX, (310.0, -5.0, np.pi / 2), height_mm=30.0, n_frames=1)
    v = cap.truth.polygon_table_mm
    assert v[:, 0].min() == pytest.approx(290.0) and v[:, 1].max() == pytest.approx(25.0)
    assert cap.truth.height_mm == 30.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"n_frames": 0}, "n_frames"), ({"height_mm": -1.0}, "height"), ({"rate_hz": 0}, "rate")],
)
def test_bad_simulation_requests_are_refused(kwargs, match):
    with pytest.raises(CaptureError, match=match):
        simulate_capture(BOX, **kwargs)


def test_cli_simulate_writes_a_capture_with_its_truth(tmp_path):
    from cagepipe.cli import main
    from cagepipe.sensing.capture_reader import read_capture

    polygon = tmp_path / "tri.json"
    polygon.write_text('{"vertices": [[-30, -25], [35, -20], [0, 30]]}')
    out = tmp_path / "tri.mcap"
    args = ["capture", "simulate", "--polygon", str(polygon), "--pose", "290,12,0.5"]
    assert main([*args, "--frames", "2", "--seed", "4", "--name", "tri", "--out", str(out)]) == 0
    cap = read_capture(out)
    assert len(cap.frames) == 2 and cap.truth.name == "tri"
    np.testing.assert_allclose(cap.truth.pose_table, (290.0, 12.0, 0.5))
