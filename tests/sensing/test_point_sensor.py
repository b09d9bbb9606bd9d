"""The second sensor model (point-sampled pixels) and captures written by rosbags."""

import numpy as np
import pytest

from cagepipe.errors import OutputError
from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing.capture_reader import read_capture
from cagepipe.sensing.outline_accuracy import polygon_error
from cagepipe.sensing.perception import perceive
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.sensing.point_sensor import PointSensorNoise, simulate_point_capture
from cagepipe.sensing.rosbag2 import write_rosbag2

BOX = np.array([[-30.0, -20.0], [30.0, -20.0], [30.0, 20.0], [-30.0, 20.0]])


def test_pixels_are_point_sampled_so_no_point_blends_top_and_plate():
    capture = simulate_point_capture(BOX, (300.0, 0.0, 0.4), height_mm=30.0, n_frames=1,
                                     noise=PointSensorNoise(scale=0.0))  # fmt: skip
    T = capture.T_base_camera
    xyz = capture.frames[0].xyz_mm.reshape(-1, 3).astype(np.float64)
    base = xyz[np.isfinite(xyz[:, 2])] @ T[:3, :3].T + T[:3, 3]
    on_top = np.abs(base[:, 2] - 30.0) < 0.5
    on_plate = np.abs(base[:, 2]) < 0.5
    assert on_top.sum() > 50 and on_plate.sum() > 1000
    # the walls, seen at grazing incidence, are too dark to pass the confidence cut; a pixel
    # integrating its footprint over the edge (as `sr4000` renders it) would lie in between
    assert np.all(on_top | on_plate)


def test_capture_written_by_rosbags_is_read_and_perceived(tmp_path):
    capture = simulate_point_capture(BOX, (300.0, 5.0, 0.3), height_mm=30.0, seed=2,
                                     n_frames=4)  # fmt: skip
    write_rosbag2(tmp_path / "bag", capture)
    assert {p.suffix for p in (tmp_path / "bag").iterdir()} == {".mcap", ".yaml"}
    back = read_capture(tmp_path / "bag")
    assert [f.t_ns for f in back.frames] == [f.t_ns for f in capture.frames]
    np.testing.assert_array_equal(back.frames[3].xyz_mm, capture.frames[3].xyz_mm)
    np.testing.assert_allclose(back.T_base_camera, capture.T_base_camera, atol=1e-9)
    seen = perceive(back, options=PerceptionOptions(seed=2))
    assert seen.verdict == "target"
    assert polygon_error(seen.polygon, Polygon(capture.truth.polygon_table_mm))["iou"] > 0.85
    with pytest.raises(OutputError, match="exists already"):
        write_rosbag2(tmp_path / "bag", capture)
