"""Perception: plane, segmentation, target, polygon in the arm base frame; verdicts; CLI."""

from dataclasses import replace
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import shapely
import yaml
from rerun.chunk import RrdReader

from cagepipe.cli import main
from cagepipe.errors import CaptureError
from cagepipe.files import read_json
from cagepipe.geometry.polygon import Polygon, polygon_from_json
from cagepipe.sensing.capture_writer import write_capture
from cagepipe.sensing.outline_accuracy import polygon_error
from cagepipe.sensing.perception import perceive
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.sensing.plane import fit_plane
from cagepipe.sensing.sr4000 import Frame, simulate_capture

BOX = np.array([[-30.0, -20.0], [30.0, -20.0], [30.0, 20.0], [-30.0, 20.0]])
L_SHAPE = np.array([[0, 0], [60, 0], [60, 20], [20, 20], [20, 60], [0, 60]], float) - 25.0
SCHEMA = yaml.safe_load(Path("cagepipe/schemas/polygon.schema.yaml").read_text())


@pytest.fixture(scope="module")
def box_capture():
    return simulate_capture(
        BOX, (305.0, -8.0, 0.4), height_mm=35.0, n_frames=3, seed=11, name="box"
    )


def test_plane_fit_ignores_an_object_and_outliers():
    rng = np.random.default_rng(0)
    plate = np.c_[rng.uniform(0, 500, (3000, 2)), rng.normal(0, 4, 3000)]
    block = np.c_[rng.uniform(0, 50, (800, 2)), np.full(800, 40.0)]
    plane = fit_plane(np.vstack([plate, block]), tolerance_mm=12.0, rng=rng)
    assert plane.normal[2] > 0.999 and abs(plane.offset_mm) < 1.0
    assert 3.0 < plane.rms_mm < 5.0


def test_box_polygon_is_within_the_accuracy_goals(box_capture):
    result = perceive(box_capture)
    assert result.verdict == "target"
    err = polygon_error(result.polygon, Polygon(box_capture.truth.polygon_table_mm))
    assert err["centroid_error_mm"] < 3.0
    assert err["hausdorff_mm"] < 8.0
    assert err["iou"] > 0.85
    assert result.height_mm == pytest.approx(35.0, abs=3.0)
    np.testing.assert_allclose(result.pose_base[:2], (305.0, -8.0), atol=3.0)


def test_concave_shape_keeps_its_notch():
    cap = simulate_capture(L_SHAPE, (300.0, 0.0, 0.0), n_frames=3, seed=2)
    result = perceive(cap)
    notch = shapely.Point(300.0 + 15.0, 15.0)  # inside the hull, outside the L
    assert not result.polygon.geometry.contains(notch)
    err = polygon_error(result.polygon, Polygon(cap.truth.polygon_table_mm))
    assert err["iou"] > 0.8


@pytest.mark.parametrize("width_mm", [4.0, 5.0])
def test_an_object_narrower_than_the_blur_keeps_its_length_and_width(width_mm):
    # its density never reaches 1: cut at 1/2 it shrinks to its ridge (or vanishes)
    strip = np.array([[-20.0, -width_mm / 2], [20.0, -width_mm / 2], [20.0, width_mm / 2],
                      [-20.0, width_mm / 2]])  # fmt: skip
    cap = simulate_capture(strip, (300.0, 0.0, 0.7), height_mm=30.0, n_frames=20, seed=4)
    result = perceive(cap)
    assert result.verdict == "target"
    truth = Polygon(cap.truth.polygon_table_mm)
    err = polygon_error(result.polygon, truth)
    assert err["hausdorff_mm"] < 5.0
    assert err["iou"] > 0.55
    corners = np.asarray(result.polygon.geometry.minimum_rotated_rectangle.exterior.coords)
    sides = sorted(np.linalg.norm(np.diff(corners, axis=0), axis=1))
    assert sides[-1] > 32.0 and sides[0] < width_mm + 4.0  # 40 mm long, ends rounded


def test_two_targets_largest_by_default_second_by_id():
    small = Polygon(BOX * 0.5).transformed(300.0, 110.0, 0.0).vertices_mm
    cap = simulate_capture(BOX, (300.0, -20.0, 0.0), n_frames=2, extra_objects=[(small, 30.0)])
    big, other = perceive(cap), perceive(cap, options=PerceptionOptions(target=1))
    assert big.polygon.area_mm2 > 3 * other.polygon.area_mm2
    assert other.pose_base[1] == pytest.approx(110.0, abs=3.0)


def test_empty_plate_is_no_target():
    cap = simulate_capture(BOX, (300.0, 0.0, 0.0), height_mm=2.0, n_frames=2)
    result = perceive(cap)
    assert result.verdict == "no_target" and "nothing above the plate" in result.reason
    assert result.polygon is None


def test_touching_objects_are_no_target():
    beside = Polygon(BOX).transformed(360.0, 0.0, 0.0).vertices_mm  # shares the edge x = 330
    cap = simulate_capture(BOX, (300.0, 0.0, 0.0), n_frames=2, extra_objects=[(beside, 30.0)])
    result = perceive(cap)
    assert result.verdict == "no_target" and "touching objects" in result.reason
    tall = Polygon(BOX * 0.6).transformed(345.0, 0.0, 0.0).vertices_mm
    cap = simulate_capture(
        BOX * 0.6, (309.0, 0.0, 0.0), height_mm=25.0, n_frames=2, extra_objects=[(tall, 60.0)]
    )
    result = perceive(cap)
    assert result.verdict == "no_target" and "different heights" in result.reason


def _all_nan(capture):
    f = capture.frames[0]
    nan = Frame(f.t_ns, np.full_like(f.xyz_mm, np.nan), f.intensity, f.confidence)
    return replace(capture, frames=(nan,))


def test_all_nan_capture_is_an_error_and_an_all_nan_frame_is_skipped(box_capture):
    with pytest.raises(CaptureError, match="all NaN"):
        perceive(_all_nan(box_capture))
    mixed = replace(box_capture, frames=_all_nan(box_capture).frames + box_capture.frames[1:])
    result = perceive(mixed)
    assert result.verdict == "target"
    assert result.to_json(capture="x", base_frame="base_link")["point_counts"]["frames_used"] == 2


def test_missing_transform_is_an_error(box_capture):
    with pytest.raises(CaptureError, match="calibration"):
        perceive(replace(box_capture, T_base_camera=None))


def test_cli_writes_a_schema_valid_polygon_that_cage_reads(tmp_path, box_capture, capsys):
    mcap, out, rrd = tmp_path / "box.mcap", tmp_path / "box.json", tmp_path / "box.rrd"
    write_capture(mcap, box_capture)
    assert main(["perceive", "--capture", str(mcap), "--out", str(out), "--rerun", str(rrd)]) == 0
    obj = read_json(out)
    jsonschema.validate(obj, SCHEMA)
    assert obj["verdict"] == "target" and obj["frame"] == "base_link"
    local = polygon_from_json(obj)
    np.testing.assert_allclose(np.array(local.geometry.centroid.coords[0]), 0.0, atol=1e-2)
    base = np.array(obj["vertices_base_mm"])
    np.testing.assert_allclose(
        base - [obj["pose"]["x_mm"], obj["pose"]["y_mm"]], local.vertices_mm, atol=2e-3
    )
    entities = {str(ch.entity_path) for ch in RrdReader(rrd).stream()}
    assert {
        "/world/camera/points",
        "/world/camera/image",
        "/world/plate/plane",
        "/world/plate/segmented",
        "/topview/mask",
        "/topview/polygon",
        "/world/plate/object",
    } <= entities


def test_cli_bad_input_is_one_line_and_leaves_no_file(tmp_path, capsys):
    cut = tmp_path / "cut.mcap"
    cap = simulate_capture(BOX, n_frames=1)
    write_capture(cut, cap)
    cut.write_bytes(cut.read_bytes()[:5000])
    empty = tmp_path / "empty.mcap"
    write_capture(empty, simulate_capture(BOX, height_mm=2.0, n_frames=1))
    for path, match in ((cut, "truncated or corrupt"), (empty, "no target: nothing above")):
        out = tmp_path / "out.json"
        assert main(["perceive", "--capture", str(path), "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("cagepipe perceive: error:") and match in err
        assert "\n" not in err and "Traceback" not in err
        assert not out.exists() and not list(tmp_path.glob(".out.json*"))
