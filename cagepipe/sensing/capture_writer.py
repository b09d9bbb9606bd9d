"""Writing SR4000 captures: MCAP files in ROS 2, ROS 1 or Foxglove encoding, or ROS 1 bags.

Encodings: `ros2` (cdr, `sensor_msgs/msg/PointCloud2`), `ros1` (ros1msg, as `mcap convert`
makes of a ROS 1 bag) and `foxglove` (protobuf `foxglove.PointCloud`). The messages are
`capture_messages`'; chunks are zstd-compressed; files are written atomically.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from types import SimpleNamespace

import mcap.writer
import numpy as np
import zstandard

from cagepipe.errors import CaptureError
from cagepipe.files import atomic_path
from cagepipe.sensing import rosbag1
from cagepipe.sensing.capture_messages import (
    CLOUD_FIELDS,
    FLOAT32,
    GROUND_TRUTH_METADATA,
    Topics,
    cloud_bytes,
    driver_images,
    ground_truth_metadata,
    msgdefs,
    quaternion_xyzw,
    ros_messages,
)
from cagepipe.sensing.sr4000 import Capture

ENCODINGS = ("ros2", "ros1", "foxglove")
ZSTD_LEVELS = (1, 22)
_CHUNK_BYTES = 8 << 20  # MCAP chunk size: a 20-frame image recording is one chunk


def _write_ros2(stream, capture: Capture, topics: Topics, cloud: bool) -> None:
    from mcap_ros2.writer import Writer

    writer = Writer(stream, chunk_size=_CHUNK_BYTES)
    schemas = {kind: writer.register_msgdef(*defn) for kind, defn in msgdefs(2).items()}
    for kind, key, t_ns, msg in ros_messages(capture, 2, cloud):
        writer.write_message(
            getattr(topics, key), schemas[kind], msg, log_time=t_ns, publish_time=t_ns
        )
    _finish(writer, capture)


def _ros1_build(classes: dict, typename: str, value: dict):
    """A genpy message of `typename` from nested dicts."""
    from mcap_ros1._vendor.genpy import Time

    cls = classes[typename]
    kwargs = {}
    for slot, slot_type in zip(cls.__slots__, cls._slot_types, strict=True):
        v = value[slot]
        base = slot_type.split("[")[0]
        if base == "time":
            kwargs[slot] = Time(v["secs"], v["nsecs"])
        elif base in classes:
            kwargs[slot] = (
                [_ros1_build(classes, base, e) for e in v]
                if "[" in slot_type
                else _ros1_build(classes, base, v)
            )
        else:
            kwargs[slot] = v
    return cls(**kwargs)


def _write_ros1(stream, capture: Capture, topics: Topics, cloud: bool) -> None:
    from mcap_ros1._vendor.genpy.dynamic import generate_dynamic
    from mcap_ros1.writer import Writer

    defs = msgdefs(1)
    classes = {kind: generate_dynamic(*defn) for kind, defn in defs.items()}
    writer = Writer(stream, chunk_size=_CHUNK_BYTES)
    for kind, key, t_ns, msg in ros_messages(capture, 1, cloud):
        message = _ros1_build(classes[kind], defs[kind][0], msg)
        writer.write_message(getattr(topics, key), message, log_time=t_ns, publish_time=t_ns)
    _finish(writer, capture)


def _write_foxglove(stream, capture: Capture, topics: Topics, cloud: bool) -> None:
    from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
    from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
    from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
    from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
    from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
    from google.protobuf.timestamp_pb2 import Timestamp
    from mcap_protobuf.writer import Writer

    def stamp(t_ns: int) -> Timestamp:
        ts = Timestamp()
        ts.FromNanoseconds(int(t_ns))
        return ts

    writer = Writer(stream, chunk_size=_CHUNK_BYTES)
    fid = capture.camera_frame
    if capture.T_base_camera is not None:
        q = quaternion_xyzw(capture.T_base_camera)
        tm = capture.T_base_camera[:3, 3] / 1000.0
        tf = FrameTransform(
            timestamp=stamp(capture.frames[0].t_ns),
            parent_frame_id=capture.base_frame,
            child_frame_id=fid,
        )
        tf.translation.x, tf.translation.y, tf.translation.z = map(float, tm)
        tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = map(float, q)
        writer.write_message(
            topics.tf, tf, log_time=capture.frames[0].t_ns, publish_time=capture.frames[0].t_ns
        )
    cam = capture.camera
    for frame in capture.frames:
        t = frame.t_ns
        info = CameraCalibration(
            timestamp=stamp(t),
            frame_id=fid,
            width=cam.width_px,
            height=cam.height_px,
            distortion_model="plumb_bob",
            D=[0.0] * 5,
            K=cam.K.ravel().tolist(),
            R=np.eye(3).ravel().tolist(),
            P=np.c_[cam.K, np.zeros(3)].ravel().tolist(),
        )
        writer.write_message(topics.camera_info, info, log_time=t, publish_time=t)
        if cloud:
            points = PointCloud(
                timestamp=stamp(t), frame_id=fid, point_stride=20, data=cloud_bytes(frame)
            )
            points.pose.orientation.w = 1.0
            for i, name in enumerate(CLOUD_FIELDS):
                points.fields.append(PackedElementField(name=name, offset=4 * i, type=FLOAT32))
            writer.write_message(topics.pointcloud, points, log_time=t, publish_time=t)
        for kind, (encoding, step, data) in driver_images(frame).items():
            image = RawImage(
                timestamp=stamp(t),
                frame_id=fid,
                width=cam.width_px,
                height=cam.height_px,
                encoding=encoding,
                step=step,
                data=data,
            )
            writer.write_message(getattr(topics, kind), image, log_time=t, publish_time=t)
    _finish(writer, capture)


def _finish(writer, capture: Capture) -> None:
    if capture.truth is not None:
        writer.add_metadata(GROUND_TRUTH_METADATA, ground_truth_metadata(capture.truth))
    writer.finish()


@contextlib.contextmanager
def _zstd_level(level: int | None):
    """Compress MCAP chunks at zstd `level` (None: the mcap library's default, 3).

    mcap (1.6) calls `zstandard.compress(chunk)` with no level option, so the module it calls
    is swapped for the duration of one write.
    """
    if level is None:
        yield
        return
    saved = mcap.writer.zstandard
    compressor = zstandard.ZstdCompressor(level=level)
    mcap.writer.zstandard = SimpleNamespace(compress=compressor.compress)
    try:
        yield
    finally:
        mcap.writer.zstandard = saved


def write_capture(
    path: str | Path,
    capture: Capture,
    *,
    encoding: str = "ros2",
    topics: Topics | None = None,
    cloud: bool = True,
    zstd_level: int | None = None,
) -> None:
    """Write `capture` as an MCAP file (zstd-compressed chunks), or as a ROS 1 bag when `path`
    ends in `.bag` (ground truth is not kept there: a bag has no metadata records), atomically.

    Parameters
    ----------
    encoding : {"ros2", "ros1", "foxglove"}
        ROS 2 cdr, ROS 1 ros1msg, or foxglove protobuf messages (MCAP only).
    topics : Topics, optional
        Topic names (default: the driver's).
    cloud : bool
        Write the point-cloud topic (default). Without it the file holds the driver's images,
        camera info and transform, from which `read_capture` rebuilds the cloud: about a third
        of the size, but each point lies on its pixel's ray (only the range error survives).
    zstd_level : int, optional
        zstd level of the MCAP chunks, 1..22 (default: the mcap library's, 3); 19 makes a
        20-frame image recording about a fifth smaller, at about 1 s per recording.
    """
    writers = {"ros2": _write_ros2, "ros1": _write_ros1, "foxglove": _write_foxglove}
    if encoding not in writers:
        raise CaptureError(f"unknown encoding {encoding!r}; valid: {', '.join(ENCODINGS)}")
    if not capture.frames:
        raise CaptureError(f"{path}: a capture needs at least one frame")
    lo, hi = ZSTD_LEVELS
    if zstd_level is not None and not lo <= zstd_level <= hi:
        raise CaptureError(f"zstd level {zstd_level} is out of range; valid: {lo}..{hi}")
    topics = topics or Topics()
    if Path(path).suffix == ".bag":
        messages = ros_messages(capture, 1, cloud)
        named = [(k, getattr(topics, key), t, m) for k, key, t, m in messages]
        rosbag1.write_bag(path, rosbag1.capture_messages(named))
        return
    with atomic_path(path) as tmp, open(tmp, "wb") as stream, _zstd_level(zstd_level):
        writers[encoding](stream, capture, topics, cloud)
