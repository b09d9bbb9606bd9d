"""MCAP captures: round trips in three encodings, third-party readers and writers, bad files."""

import warnings

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag1 import Reader as BagReader1
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import Reader as BagReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from cagepipe.errors import CaptureError, InputFileError, ResourceLimitError
from cagepipe.sensing import rosbag1
from cagepipe.sensing.calibration_file import calibration_yaml
from cagepipe.sensing.capture_messages import Topics
from cagepipe.sensing.capture_reader import read_capture
from cagepipe.sensing.capture_writer import write_capture
from cagepipe.sensing.sr4000 import simulate_capture

BOX = np.array([[-30.0, -20.0], [30.0, -20.0], [30.0, 20.0], [-30.0, 20.0]])


@pytest.fixture(scope="module")
def capture():
    return simulate_capture(BOX, (300.0, 5.0, 0.2), n_frames=2, seed=3, name="box")


@pytest.mark.parametrize("encoding", ["ros2", "ros1", "foxglove"])
def test_round_trip_keeps_points_transform_camera_and_truth(tmp_path, capture, encoding):
    path = tmp_path / f"c_{encoding}.mcap"
    write_capture(path, capture, encoding=encoding)
    back = read_capture(path)
    assert len(back.frames) == 2 and back.frames[1].t_ns == capture.frames[1].t_ns
    np.testing.assert_array_equal(back.frames[0].xyz_mm, capture.frames[0].xyz_mm)
    np.testing.assert_array_equal(back.frames[0].confidence, capture.frames[0].confidence)
    np.testing.assert_allclose(back.T_base_camera, capture.T_base_camera, atol=1e-9)
    assert (back.base_frame, back.camera_frame) == ("base_link", "swissranger")
    assert back.camera.fov_x_deg == pytest.approx(43.6)
    np.testing.assert_allclose(back.truth.polygon_table_mm, capture.truth.polygon_table_mm)
    assert back.truth.name == "box"


def test_ros2_file_is_metres_and_reads_cleanly_with_mcap_and_rosbags(tmp_path, capture):
    path = tmp_path / "c.mcap"
    write_capture(path, capture)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with open(path, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            topics = {c.topic for c in reader.get_summary().channels.values()}
            msgs = list(reader.iter_decoded_messages(topics=["/swissranger/pointcloud2_raw"]))
        store = get_typestore(Stores.ROS2_HUMBLE)
        with BagReader(path) as bag:
            conns = [c for c in bag.connections if c.topic == "/swissranger/pointcloud2_raw"]
            _, _, raw = next(bag.messages(connections=conns))
            cloud = store.deserialize_cdr(raw, conns[0].msgtype)
            tf = [c for c in bag.connections if c.topic == "/tf_static"]
            tf_msg = store.deserialize_cdr(next(bag.messages(connections=tf))[2], tf[0].msgtype)
    assert {"/tf_static", "/swissranger/camera_info", "/swissranger/distance/image_raw"} <= topics
    assert len(msgs) == 2
    assert (cloud.height, cloud.width, cloud.point_step) == (144, 176, 20)
    z = np.frombuffer(cloud.data, "<f4").reshape(-1, 5)[:, 2]
    assert 0.7 < np.nanmedian(z) < 0.9  # metres at the boundary
    assert tf_msg.transforms[0].transform.translation.z == pytest.approx(0.8)


def _driver_messages(store, capture):
    """(topic, type, message, log time ns) as the swissranger_camera driver publishes them,
    built with rosbags' own types (ROS 1 and ROS 2 share these field names)."""
    from scipy.spatial.transform import Rotation

    types = store.types
    Header, Time = types["std_msgs/msg/Header"], types["builtin_interfaces/msg/Time"]
    T = capture.T_base_camera
    q = Rotation.from_matrix(T[:3, :3]).as_quat()
    ros1 = any(name == "seq" for name, _ in store.fielddefs["std_msgs/msg/Header"][1])
    ts = types["geometry_msgs/msg/TransformStamped"](
        header=Header(
            stamp=Time(sec=1, nanosec=0), frame_id="base_link", **({"seq": 0} if ros1 else {})
        ),
        child_frame_id="swissranger",
        transform=types["geometry_msgs/msg/Transform"](
            translation=types["geometry_msgs/msg/Vector3"](*(T[:3, 3] / 1000.0)),
            rotation=types["geometry_msgs/msg/Quaternion"](*q),
        ),
    )
    out = [("/tf_static", "tf2_msgs/msg/TFMessage", types["tf2_msgs/msg/TFMessage"]([ts]), 1)]
    fields = [
        types["sensor_msgs/msg/PointField"](name=n, offset=4 * k, datatype=7, count=1)
        for k, n in enumerate(["x", "y", "z", "intensity", "confidence"])
    ]
    for i, frame in enumerate(capture.frames):
        data = np.concatenate(
            [frame.xyz_mm / 1000.0, frame.intensity[..., None], frame.confidence[..., None]],
            axis=-1,
        ).astype("<f4")
        header = {"stamp": Time(sec=1, nanosec=i), "frame_id": "swissranger"}
        header |= {"seq": i} if ros1 else {}
        pc = types["sensor_msgs/msg/PointCloud2"](
            header=Header(**header),
            height=144,
            width=176,
            fields=fields,
            is_bigendian=False,
            point_step=20,
            row_step=20 * 176,
            data=data.reshape(-1).view(np.uint8),
            is_dense=False,
        )
        out.append(("/swissranger/pointcloud2_raw", "sensor_msgs/msg/PointCloud2", pc, 2 + i))
    return out


def _assert_same_cloud_and_transform(back, capture):
    assert len(back.frames) == 2 and back.truth is None
    np.testing.assert_allclose(back.frames[0].xyz_mm, capture.frames[0].xyz_mm, atol=1e-3)
    np.testing.assert_allclose(back.T_base_camera, capture.T_base_camera, atol=1e-6)


def test_capture_written_by_rosbags_rosbag2_mcap_is_read(tmp_path, capture):
    store = get_typestore(Stores.ROS2_HUMBLE)
    bag = tmp_path / "bag"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {}
        for topic, typ, msg, t_ns in _driver_messages(store, capture):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, typ, typestore=store)
            writer.write(conns[topic], t_ns, store.serialize_cdr(msg, typ))
    _assert_same_cloud_and_transform(read_capture(bag), capture)  # the rosbag2 directory


def test_ros1_bag_recorded_from_the_driver_is_read(tmp_path, capture):
    store = rosbag1.typestore()  # ROS 1 Noetic types (+ tf2_msgs/TFMessage)
    bag = tmp_path / "swissranger.bag"
    with Bag1Writer(bag) as writer:
        conns = {}
        for topic, typ, msg, t_ns in _driver_messages(store, capture):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, typ, typestore=store)
            writer.write(conns[topic], t_ns, store.serialize_ros1(msg, typ))
    _assert_same_cloud_and_transform(read_capture(bag), capture)


def test_bag_round_trip_reads_back_like_the_mcap(tmp_path, capture):
    write_capture(tmp_path / "c.bag", capture)
    write_capture(tmp_path / "c.mcap", capture, encoding="ros1")
    bag, mcap = read_capture(tmp_path / "c.bag"), read_capture(tmp_path / "c.mcap")
    assert [f.t_ns for f in bag.frames] == [f.t_ns for f in mcap.frames]
    for a, b in zip(bag.frames, mcap.frames, strict=True):
        np.testing.assert_array_equal(a.xyz_mm, b.xyz_mm)
        np.testing.assert_array_equal(a.confidence, b.confidence)
    assert bag.camera == mcap.camera and bag.camera_frame == mcap.camera_frame
    np.testing.assert_allclose(bag.T_base_camera, mcap.T_base_camera, atol=1e-9)
    with BagReader1(tmp_path / "c.bag") as reader:  # what `rosbag play` would publish
        kinds = {c.topic: c.msgtype for c in reader.connections}
    assert kinds["/swissranger/pointcloud2_raw"] == "sensor_msgs/msg/PointCloud2"
    assert kinds["/tf_static"] == "tf2_msgs/msg/TFMessage"


def test_a_file_that_is_not_a_bag_is_one_clear_error(tmp_path):
    path = tmp_path / "broken.bag"
    path.write_bytes(b"#ROSBAG V2.0\n" + b"\x00" * 64)
    with pytest.raises(CaptureError, match=r"broken\.bag: not a readable ROS 1 bag"):
        read_capture(path)


def test_configurable_topic_and_missing_topic_lists_the_topics(tmp_path, capture):
    path = tmp_path / "c.mcap"
    topics = Topics(pointcloud="/sr/points", distance="/sr/distance")
    write_capture(path, capture, topics=topics)
    assert len(read_capture(path, topics=topics).frames) == 2
    with pytest.raises(CaptureError, match=r"no topic /swissranger/pointcloud2_raw.*/sr/points"):
        read_capture(path)


@pytest.mark.parametrize(
    "suffix, encoding", [(".mcap", "ros2"), (".mcap", "foxglove"), (".bag", "")]
)
def test_without_the_cloud_the_reader_rebuilds_it_from_the_distance_image(
    tmp_path, capture, suffix, encoding
):
    path = tmp_path / f"c_{encoding}{suffix}"
    write_capture(path, capture, encoding=encoding or "ros2", cloud=False)
    back = read_capture(path)
    assert [f.t_ns for f in back.frames] == [f.t_ns for f in capture.frames]
    for seen, made in zip(back.frames, capture.frames, strict=True):
        valid = np.isfinite(made.xyz_mm[..., 0])
        np.testing.assert_array_equal(np.isfinite(seen.xyz_mm[..., 0]), valid)
        assert 0 < valid.sum() < valid.size  # the dark plate corners are NaN
        # the range survives to its 2^-12 m step; the direction is the pixel's own ray
        r_seen = np.linalg.norm(seen.xyz_mm[valid], axis=-1)
        r_made = np.linalg.norm(made.xyz_mm[valid], axis=-1)
        np.testing.assert_allclose(r_seen, r_made, atol=0.13)
        rays = capture.camera.rays()[valid]
        unit = rays / np.linalg.norm(rays, axis=-1, keepdims=True)
        np.testing.assert_allclose(seen.xyz_mm[valid] / r_seen[:, None], unit, atol=1e-6)
        np.testing.assert_allclose(seen.confidence, made.confidence, atol=1 / 65535)
        np.testing.assert_allclose(seen.intensity, made.intensity, atol=1e-4)
    np.testing.assert_allclose(back.T_base_camera, capture.T_base_camera, atol=1e-9)
    assert back.camera_frame == "swissranger"


def test_the_rebuilt_cloud_drops_the_points_the_confidence_image_rejects(tmp_path, capture):
    """A real driver's distance image holds a value at every pixel; the threshold is applied
    to the confidence image, not read from NaNs in the distance."""
    frame = capture.frames[0]
    rays = capture.camera.rays()
    filled = np.where(np.isfinite(frame.xyz_mm), frame.xyz_mm, 900.0 * rays)
    low = np.zeros_like(frame.confidence, dtype=bool)
    low[60:70, 80:90] = True
    confidence = np.where(low, np.float32(0.2), np.maximum(frame.confidence, np.float32(0.3)))
    dense = type(frame)(frame.t_ns, filled.astype(np.float32), frame.intensity, confidence)
    path = tmp_path / "dense.mcap"
    write_capture(path, type(capture)((dense,), capture.camera, capture.T_base_camera), cloud=False)
    seen = read_capture(path).frames[0]
    np.testing.assert_array_equal(np.isnan(seen.xyz_mm[..., 2]), low)


def test_a_file_without_cloud_or_distance_image_names_both_topics(tmp_path, capture):
    path = tmp_path / "c.mcap"
    write_capture(path, capture, topics=Topics(distance="/sr/distance"), cloud=False)
    with pytest.raises(CaptureError, match=r"no topic /swissranger/pointcloud2_raw \(nor a dis"):
        read_capture(path)
    with pytest.raises(CaptureError, match=r"zstd level 30 is out of range; valid: 1\.\.22"):
        write_capture(tmp_path / "z.mcap", capture, zstd_level=30)


def test_truncated_or_corrupt_file_is_one_clear_error(tmp_path, capture):
    path = tmp_path / "c.mcap"
    write_capture(path, capture)
    data = path.read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[: len(data) // 2])
    with pytest.raises(CaptureError, match=r"cut\.mcap"):
        read_capture(tmp_path / "cut.mcap")
    flipped = bytearray(data)
    flipped[len(data) // 3 : len(data) // 3 + 16] = bytes(range(16))  # inside a chunk
    (tmp_path / "flipped.mcap").write_bytes(bytes(flipped))
    with pytest.raises(CaptureError, match=r"flipped\.mcap: not a readable MCAP"):
        read_capture(tmp_path / "flipped.mcap")
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all" * 10)
    with pytest.raises(CaptureError, match=r"junk\.mcap"):
        read_capture(tmp_path / "junk.mcap")
    with pytest.raises(InputFileError, match="no such capture"):
        read_capture(tmp_path / "missing.mcap")


@pytest.mark.parametrize("suffix", [".mcap", ".bag"])
def test_a_capture_over_the_memory_budget_is_refused_with_its_size(
    tmp_path, capture, suffix, monkeypatch
):
    path = tmp_path / f"c{suffix}"
    write_capture(path, capture)
    monkeypatch.setenv("CAGEPIPE_MEMORY_MB", "1")  # two frames are about 1.4 MiB uncompressed
    with pytest.raises(
        ResourceLimitError,
        match=rf"c\{suffix}: capture of 1\.\d+ MiB uncompressed needs about 2\.\d+ MiB, more "
        r"than the memory budget of 1 MiB \(CAGEPIPE_MEMORY_MB\); record fewer frames",
    ):
        read_capture(path)
    monkeypatch.setenv("CAGEPIPE_MEMORY_MB", "4")
    assert len(read_capture(path).frames) == 2


def test_cloud_without_float32_xyz_is_refused(tmp_path):
    store = get_typestore(Stores.ROS2_HUMBLE)
    t = store.types
    bag = tmp_path / "bag"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        c = writer.add_connection(
            "/swissranger/pointcloud2_raw", "sensor_msgs/msg/PointCloud2", typestore=store
        )
        fields = [
            t["sensor_msgs/msg/PointField"](name=n, offset=8 * k, datatype=8, count=1)
            for k, n in enumerate("xyz")
        ]
        pc = t["sensor_msgs/msg/PointCloud2"](
            header=t["std_msgs/msg/Header"](
                stamp=t["builtin_interfaces/msg/Time"](sec=1, nanosec=0), frame_id="swissranger"
            ),
            height=144,
            width=176,
            fields=fields,
            is_bigendian=False,
            point_step=24,
            row_step=24 * 176,
            data=np.zeros(24 * 176 * 144, np.uint8),
            is_dense=False,
        )
        writer.write(c, 1, store.serialize_cdr(pc, "sensor_msgs/msg/PointCloud2"))
    with pytest.raises(CaptureError, match="need float32 x, y, z"):
        read_capture(bag)


def test_calibration_file_replaces_a_missing_transform(tmp_path, capture):
    from dataclasses import replace

    path = tmp_path / "c.mcap"
    write_capture(path, replace(capture, T_base_camera=None))
    assert read_capture(path).T_base_camera is None
    calib = tmp_path / "calib.yaml"
    calib.write_text(calibration_yaml("base_link", "swissranger", capture.T_base_camera))
    back = read_capture(path, calibration=calib)
    np.testing.assert_allclose(back.T_base_camera, capture.T_base_camera, atol=1e-9)
    calib.write_text("parent_frame: base_link\n")
    with pytest.raises(InputFileError, match="needs the keys"):
        read_capture(path, calibration=calib)


def test_write_is_atomic_on_bad_encoding(tmp_path, capture):
    with pytest.raises(CaptureError, match="valid: ros2, ros1, foxglove"):
        write_capture(tmp_path / "c.mcap", capture, encoding="ros3")
    assert list(tmp_path.iterdir()) == []


def test_committed_recordings_read_with_their_own_message_definitions_and_truth():
    from pathlib import Path

    from rosbags.highlevel import AnyReader

    files = sorted(Path("recordings").glob("*.mcap"))
    assert len(files) == 9 and sum(f.stat().st_size for f in files) < 10e6
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with AnyReader(files[:1], default_typestore=get_typestore(Stores.EMPTY)) as bag:
            decoded = {c.topic: bag.deserialize(raw, c.msgtype) for c, _, raw in bag.messages()}
    assert "/swissranger/pointcloud2_raw" not in decoded  # images only: the reader rebuilds it
    assert decoded["/swissranger/distance/image_raw"].encoding == "32FC1"
    assert decoded["/swissranger/camera_info"].k[0] == pytest.approx(220.0, abs=0.1)
    for f in files:
        cap = read_capture(f)
        assert len(cap.frames) >= 20
        assert cap.truth is not None and cap.truth.name == f.stem
        assert cap.T_base_camera[2, 3] == pytest.approx(800.0)
