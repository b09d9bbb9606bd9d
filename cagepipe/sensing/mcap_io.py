"""SR4000 captures as MCAP files: writers and readers for ROS 2, ROS 1 and Foxglove encodings.

A capture holds what the ROS `swissranger_camera` driver publishes: an organised 176 × 144
point cloud (float32 x, y, z, intensity, confidence; NaN for invalid points), distance,
intensity and confidence images, the camera info and the camera-to-arm-base transform on
`/tf_static`. Encodings: `ros2` (cdr, `sensor_msgs/msg/PointCloud2`), `ros1` (ros1msg, as
`mcap convert` makes of a ROS 1 bag) and `foxglove` (protobuf `foxglove.PointCloud`).
Metres (and ROS time) at this boundary, millimetres inside; the conversion happens here, once.
Simulated captures carry their ground truth in the metadata record `cagepipe/ground_truth`.
"""

from __future__ import annotations

import contextlib
import io
import json
import struct
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import mcap.writer
import numpy as np
import yaml
import zstandard
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory
from mcap_ros1.decoder import DecoderFactory as Ros1DecoderFactory
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory
from scipy.spatial.transform import Rotation
from zstandard import ZstdError

from cagepipe.errors import CaptureError, InputFileError, one_line
from cagepipe.files import atomic_path, read_text
from cagepipe.geometry.rigid import quaternion_rotation
from cagepipe.sensing import rosbag1
from cagepipe.sensing.sr4000 import CONFIDENCE_MIN, CameraModel, Capture, Frame, GroundTruth

ENCODINGS = ("ros2", "ros1", "foxglove")
GROUND_TRUTH_METADATA = "cagepipe/ground_truth"
_FLOAT32 = 7  # sensor_msgs/PointField.FLOAT32 and foxglove.PackedElementField.FLOAT32
_CLOUD_FIELDS = ("x", "y", "z", "intensity", "confidence")
_CHUNK_BYTES = 8 << 20  # MCAP chunk size: a 20-frame image recording is one chunk
ZSTD_LEVELS = (1, 22)
_CLOUD_TYPES = {"sensor_msgs/msg/PointCloud2", "sensor_msgs/PointCloud2", "foxglove.PointCloud"}
_IMAGE_TYPES = {"sensor_msgs/msg/Image", "sensor_msgs/Image", "foxglove.RawImage"}
# the driver's image encodings, with the scale of a pixel value to metres / amplitude / 0..1
_IMAGE_SCALE = {"distance": ("32FC1", 1.0), "intensity": ("mono16", 1e-4)}
_IMAGE_SCALE["confidence"] = ("mono16", 1.0 / 65535.0)


@dataclass(frozen=True)
class Topics:
    """Topic names of a capture (the `swissranger_camera` driver's defaults)."""

    pointcloud: str = "/swissranger/pointcloud2_raw"
    camera_info: str = "/swissranger/camera_info"
    distance: str = "/swissranger/distance/image_raw"
    intensity: str = "/swissranger/intensity/image_raw"
    confidence: str = "/swissranger/confidence/image_raw"
    tf: str = "/tf_static"


# ---------------------------------------------------------------- message definitions
_SEP = "\n" + "=" * 80 + "\n"
_TIME2 = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec"
_HEADER2 = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id"
_HEADER1 = "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id"
_POINTFIELD = (
    "MSG: sensor_msgs/PointField\nuint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\n"
    "uint8 INT32=5\nuint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\n"
    "string name\nuint32 offset\nuint8 datatype\nuint32 count"
)
_ROI = (
    "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\n"
    "uint32 width\nbool do_rectify"
)
_GEOMETRY = (
    "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\n"
    "geometry_msgs/Transform transform",
    "MSG: geometry_msgs/Transform\ngeometry_msgs/Vector3 translation\n"
    "geometry_msgs/Quaternion rotation",
    "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z",
    "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w",
)
_CLOUD = (
    "std_msgs/Header header\nuint32 height\nuint32 width\nsensor_msgs/PointField[] fields\n"
    "bool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense"
)
_IMAGE = (
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\n"
    "uint32 step\nuint8[] data"
)


def _camera_info_def(names: str) -> str:
    d, k, r, p = names.split()
    return (
        f"std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
        f"float64[] {d}\nfloat64[9] {k}\nfloat64[9] {r}\nfloat64[12] {p}\nuint32 binning_x\n"
        "uint32 binning_y\nsensor_msgs/RegionOfInterest roi"
    )


def _msgdefs(ros: int) -> dict[str, tuple[str, str]]:
    """{kind: (type name, full message definition)} for ROS 2 or ROS 1."""
    header = [_HEADER2, _TIME2] if ros == 2 else [_HEADER1]
    pkg = "/msg/" if ros == 2 else "/"
    info = _camera_info_def("d k r p" if ros == 2 else "D K R P")
    return {
        "cloud": (f"sensor_msgs{pkg}PointCloud2", _SEP.join([_CLOUD, *header, _POINTFIELD])),
        "image": (f"sensor_msgs{pkg}Image", _SEP.join([_IMAGE, *header])),
        "info": (f"sensor_msgs{pkg}CameraInfo", _SEP.join([info, *header, _ROI])),
        "tf": (
            f"tf2_msgs{pkg}TFMessage",
            _SEP.join(["geometry_msgs/TransformStamped[] transforms", *_GEOMETRY, *header]),
        ),
    }


# ---------------------------------------------------------------- writing
def _quaternion_xyzw(T: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(T[:3, :3]).as_quat()


def _cloud_bytes(frame: Frame) -> bytes:
    xyz_m = frame.xyz_mm.astype(np.float64) / 1000.0
    cloud = np.concatenate(
        [xyz_m, frame.intensity[..., None], frame.confidence[..., None]], axis=-1
    ).astype("<f4")
    return cloud.tobytes()


def _images(frame: Frame) -> dict[str, tuple[str, int, bytes]]:
    """{kind: (encoding, step bytes, data)} of the driver's three images."""
    distance_m = np.linalg.norm(frame.xyz_mm.astype(np.float64), axis=-1) / 1000.0
    distance_m = np.round(distance_m * 4096.0) / 4096.0  # the sensor's 2^-12 m range step
    intensity = np.clip(frame.intensity * 10000.0, 0, 65535).astype("<u2")
    confidence = np.clip(frame.confidence * 65535.0, 0, 65535).astype("<u2")
    w = frame.xyz_mm.shape[1]
    return {
        "distance": ("32FC1", 4 * w, distance_m.astype("<f4").tobytes()),
        "intensity": ("mono16", 2 * w, intensity.tobytes()),
        "confidence": ("mono16", 2 * w, confidence.tobytes()),
    }


def _ros_messages(
    capture: Capture, ros: int, cloud: bool = True
) -> list[tuple[str, str, int, dict]]:
    """(kind, topic key, log time ns, message as nested dicts) in time order; without the
    point clouds when `cloud` is False."""
    cam = capture.camera
    frame_id = capture.camera_frame

    def header(t_ns: int, fid: str = frame_id, seq: int = 0) -> dict:
        sec, nsec = divmod(int(t_ns), 1_000_000_000)
        stamp = {"sec": sec, "nanosec": nsec} if ros == 2 else {"secs": sec, "nsecs": nsec}
        return {"stamp": stamp, "frame_id": fid} | ({} if ros == 2 else {"seq": seq})

    fields = [
        {"name": n, "offset": 4 * i, "datatype": _FLOAT32, "count": 1}
        for i, n in enumerate(_CLOUD_FIELDS)
    ]
    K = cam.K
    P = np.c_[K, np.zeros(3)]
    d, k, r, p = ("d", "k", "r", "p") if ros == 2 else ("D", "K", "R", "P")
    out = []
    t0 = capture.frames[0].t_ns
    if capture.T_base_camera is not None:
        q = _quaternion_xyzw(capture.T_base_camera)
        t_m = capture.T_base_camera[:3, 3] / 1000.0
        transform = {
            "header": header(t0, capture.base_frame),
            "child_frame_id": frame_id,
            "transform": {
                "translation": dict(zip("xyz", map(float, t_m), strict=True)),
                "rotation": dict(zip("xyzw", map(float, q), strict=True)),
            },
        }
        out.append(("tf", "tf", t0, {"transforms": [transform]}))
    for seq, frame in enumerate(capture.frames):
        h, w = frame.xyz_mm.shape[:2]
        hdr = header(frame.t_ns, seq=seq)
        out.append(
            (
                "info",
                "camera_info",
                frame.t_ns,
                {
                    "header": hdr,
                    "height": h,
                    "width": w,
                    "distortion_model": "plumb_bob",
                    d: [0.0] * 5,
                    k: K.ravel().tolist(),
                    r: np.eye(3).ravel().tolist(),
                    p: P.ravel().tolist(),
                    "binning_x": 0,
                    "binning_y": 0,
                    "roi": {
                        "x_offset": 0,
                        "y_offset": 0,
                        "height": 0,
                        "width": 0,
                        "do_rectify": False,
                    },
                },
            )
        )
        out += [
            (
                "cloud",
                "pointcloud",
                frame.t_ns,
                {
                    "header": hdr,
                    "height": h,
                    "width": w,
                    "fields": fields,
                    "is_bigendian": False,
                    "point_step": 4 * len(_CLOUD_FIELDS),
                    "row_step": 4 * len(_CLOUD_FIELDS) * w,
                    "data": _cloud_bytes(frame),
                    "is_dense": False,
                },
            )
        ][: int(cloud)]
        for kind, (encoding, step, data) in _images(frame).items():
            image = {
                "header": hdr,
                "height": h,
                "width": w,
                "encoding": encoding,
                "is_bigendian": 0,
                "step": step,
                "data": data,
            }
            out.append(("image", kind, frame.t_ns, image))
    return out


def _ground_truth_metadata(truth: GroundTruth) -> dict[str, str]:
    return {
        "polygon_table_m": json.dumps((truth.polygon_table_mm / 1000.0).tolist()),
        "pose_table": json.dumps(
            {
                "x_m": truth.pose_table[0] / 1000.0,
                "y_m": truth.pose_table[1] / 1000.0,
                "theta_rad": float(truth.pose_table[2]),
            }
        ),
        "height_m": repr(truth.height_mm / 1000.0),
        "name": truth.name,
        "note": "simulated SR4000 capture (cagepipe.sr4000.simulate_capture)",
    }


def _write_ros2(stream, capture: Capture, topics: Topics, cloud: bool) -> None:
    from mcap_ros2.writer import Writer

    writer = Writer(stream, chunk_size=_CHUNK_BYTES)
    schemas = {kind: writer.register_msgdef(*defn) for kind, defn in _msgdefs(2).items()}
    for kind, key, t_ns, msg in _ros_messages(capture, 2, cloud):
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

    defs = _msgdefs(1)
    classes = {kind: generate_dynamic(*defn) for kind, defn in defs.items()}
    writer = Writer(stream, chunk_size=_CHUNK_BYTES)
    for kind, key, t_ns, msg in _ros_messages(capture, 1, cloud):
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
        q = _quaternion_xyzw(capture.T_base_camera)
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
                timestamp=stamp(t), frame_id=fid, point_stride=20, data=_cloud_bytes(frame)
            )
            points.pose.orientation.w = 1.0
            for i, name in enumerate(_CLOUD_FIELDS):
                points.fields.append(PackedElementField(name=name, offset=4 * i, type=_FLOAT32))
            writer.write_message(topics.pointcloud, points, log_time=t, publish_time=t)
        for kind, (encoding, step, data) in _images(frame).items():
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
        writer.add_metadata(GROUND_TRUTH_METADATA, _ground_truth_metadata(capture.truth))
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
        messages = _ros_messages(capture, 1, cloud)
        named = [(k, getattr(topics, key), t, m) for k, key, t, m in messages]
        rosbag1.write_bag(path, rosbag1.capture_messages(named))
        return
    with atomic_path(path) as tmp, open(tmp, "wb") as stream, _zstd_level(zstd_level):
        writers[encoding](stream, capture, topics, cloud)


# ---------------------------------------------------------------- reading
def _mcap_file(path: Path) -> Path:
    """The .mcap file of `path` (a file, or a rosbag2 directory holding one)."""
    if path.is_dir():
        found = sorted(path.glob("*.mcap"))
        if len(found) != 1:
            raise InputFileError(
                f"{path}: a rosbag2 directory must hold one .mcap file, found {len(found)}"
            )
        return found[0]
    if not path.exists():
        raise InputFileError(f"{path}: no such capture file")
    return path


def _cloud_array(path: Path, topic: str, fields, step: int, count: int, data: bytes):
    """(count, 5) float32: x, y, z, intensity, confidence (NaN / 1 where absent)."""
    layout = {f[0]: (f[1], f[2]) for f in fields}
    found = ", ".join(f"{n}@{o}:type{t}" for n, (o, t) in layout.items()) or "none"
    missing = [n for n in "xyz" if n not in layout or layout[n][1] != _FLOAT32]
    if missing or step <= 0 or len(data) < step * count:
        raise CaptureError(
            f"{path}: topic {topic}: unusable point layout (fields {found}, point step {step}, "
            f"{len(data)} bytes for {count} points); need float32 x, y, z"
        )
    raw = np.frombuffer(data, dtype=np.uint8, count=step * count).reshape(count, step)
    out = np.full((count, 5), np.nan, dtype=np.float32)
    out[:, 4] = 1.0
    for i, name in enumerate(_CLOUD_FIELDS):
        if name in layout and layout[name][1] == _FLOAT32 and layout[name][0] + 4 <= step:
            o = layout[name][0]
            out[:, i] = raw[:, o : o + 4].copy().view("<f4")[:, 0]
    return out


def _frame_from_message(path: Path, topic: str, msg, t_ns: int, camera: CameraModel) -> Frame:
    h, w = camera.height_px, camera.width_px
    if hasattr(msg, "point_stride"):  # foxglove.PointCloud: unorganised, row-major pixels
        fields = [(f.name, f.offset, f.type) for f in msg.fields]
        step, count = msg.point_stride, len(msg.data) // max(msg.point_stride, 1)
    else:
        if msg.is_bigendian:
            raise CaptureError(f"{path}: topic {topic}: big-endian point clouds are not read")
        fields = [(f.name, f.offset, f.datatype) for f in msg.fields]
        step, count = msg.point_step, msg.height * msg.width
        if msg.height > 1 and (msg.height, msg.width) != (h, w):
            raise CaptureError(
                f"{path}: topic {topic}: cloud is {msg.width} × {msg.height}, "
                f"camera info says {w} × {h}"
            )
    if count != h * w:
        raise CaptureError(
            f"{path}: topic {topic}: {count} points, an organised {w} × {h} "
            f"SR4000 cloud has {h * w}"
        )
    cloud = _cloud_array(path, topic, fields, step, count, bytes(msg.data)).reshape(h, w, 5)
    xyz_mm = cloud[..., :3] * np.float32(1000.0)
    return Frame(int(t_ns), xyz_mm, cloud[..., 3].copy(), cloud[..., 4].copy())


def _image_array(path: Path, topic: str, kind: str, msg, camera: CameraModel) -> np.ndarray:
    """(H, W) float32 of a driver image in metres (distance), amplitude or 0..1 (confidence)."""
    encoding, scale = _IMAGE_SCALE[kind]
    h, w = camera.height_px, camera.width_px
    dtype = np.dtype("<f4" if encoding == "32FC1" else "<u2")
    if getattr(msg, "is_bigendian", 0):
        dtype = dtype.newbyteorder(">")
    if msg.encoding != encoding or (msg.height, msg.width) != (h, w):
        raise CaptureError(
            f"{path}: topic {topic}: {msg.encoding} image of {msg.width} × {msg.height}; "
            f"expected {encoding} of {w} × {h} (the camera info's size)"
        )
    if msg.step < w * dtype.itemsize or len(msg.data) < msg.step * h:
        raise CaptureError(
            f"{path}: topic {topic}: {len(msg.data)} bytes with a row step of {msg.step}; "
            f"a {w} × {h} {encoding} image needs at least {w * dtype.itemsize * h}"
        )
    rows = np.frombuffer(bytes(msg.data), dtype=np.uint8, count=msg.step * h)
    rows = rows.reshape(h, msg.step)[:, : w * dtype.itemsize].copy()
    return (rows.view(dtype).astype(np.float64) * scale).astype(np.float32)


def _frame_from_images(
    path: Path, topics: Topics, images: dict, t_ns: int, camera: CameraModel
) -> Frame:
    """The organised cloud the driver computes from its distance image: each point at its
    radial distance along the pixel's unit ray, NaN where the confidence is below
    `CONFIDENCE_MIN` (and where the distance is not a positive number)."""
    topic = {"distance": topics.distance, "intensity": topics.intensity}
    topic["confidence"] = topics.confidence
    arrays = {k: _image_array(path, topic[k], k, m, camera) for k, m in images.items()}
    h, w = camera.height_px, camera.width_px
    distance_mm = arrays["distance"].astype(np.float64) * 1000.0
    confidence = arrays.get("confidence", np.ones((h, w), np.float32))
    intensity = arrays.get("intensity", np.full((h, w), np.nan, np.float32))
    rays = camera.rays()
    unit = rays / np.linalg.norm(rays, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore"):
        valid = (confidence >= CONFIDENCE_MIN) & (distance_mm > 0.0)
    xyz_mm = np.where(valid[..., None], unit * distance_mm[..., None], np.nan)
    return Frame(int(t_ns), xyz_mm.astype(np.float32), intensity, confidence)


def _transform(msg, path: Path) -> tuple[str, str, np.ndarray]:
    """(parent, child, T_parent_child mm) of a TransformStamped or foxglove.FrameTransform."""
    if hasattr(msg, "parent_frame_id"):
        parent, child, tr, rot = (
            msg.parent_frame_id,
            msg.child_frame_id,
            msg.translation,
            msg.rotation,
        )
    else:
        parent, child = msg.header.frame_id, msg.child_frame_id
        tr, rot = msg.transform.translation, msg.transform.rotation
    parent, child = parent.lstrip("/"), child.lstrip("/")
    T = np.eye(4)
    frame = f"{path}: tf {parent} -> {child}"
    T[:3, :3] = quaternion_rotation([rot.x, rot.y, rot.z, rot.w], frame=frame)
    T[:3, 3] = np.array([tr.x, tr.y, tr.z]) * 1000.0
    if not np.isfinite(T).all():
        raise CaptureError(f"{frame}: the translation is not finite")
    return parent, child, T


def _ground_truth(records: dict[str, dict[str, str]]) -> GroundTruth | None:
    data = records.get(GROUND_TRUTH_METADATA)
    if data is None:
        return None
    pose = json.loads(data["pose_table"])
    return GroundTruth(
        np.asarray(json.loads(data["polygon_table_m"]), dtype=np.float64) * 1000.0,
        np.array([pose["x_m"] * 1000.0, pose["y_m"] * 1000.0, pose["theta_rad"]]),
        float(data["height_m"]) * 1000.0,
        data.get("name", ""),
    )


def read_capture(
    path: str | Path,
    *,
    topics: Topics | None = None,
    calibration: str | Path | None = None,
    cloud_topic_required: bool = False,
) -> Capture:
    """Read an SR4000 capture from an MCAP file, a rosbag2 directory holding one, or a ROS 1
    `.bag` (as `rosbag record` of the ROS 1 `swissranger_camera` driver writes it).

    Reads ROS 2 (cdr), ROS 1 (ros1msg) and foxglove protobuf encodings. Without the point-cloud
    topic, the cloud is rebuilt from the driver's distance image (`32FC1`, m) and camera info:
    each point at its distance along the pixel's unit ray, NaN where the confidence image is
    below `sr4000.CONFIDENCE_MIN`. The camera transform
    is the calibration file's when one is given (`read_calibration`), else the `/tf_static`
    transform whose child is the cloud's frame (None when absent); the camera model is the
    camera info's (the SR4000 default when absent). With `cloud_topic_required` (a topic the
    user named), a capture without that point-cloud topic is refused, not read from images.

    Raises
    ------
    CaptureError
        Truncated or corrupt file, neither a point-cloud topic nor a distance image (the
        message lists the topics that exist), a cloud layout without float32 x, y, z, an
        image of another encoding or size, or no frame at all.
    """
    topics = topics or Topics()
    path = Path(path)
    images = {topics.distance: "distance", topics.intensity: "intensity"}
    images[topics.confidence] = "confidence"
    wanted = [topics.pointcloud, topics.camera_info, topics.tf, *images]
    if path.suffix == ".bag":
        available, records = rosbag1.read_bag(path, wanted)
        metadata: dict[str, dict[str, str]] = {}
    else:
        path = _mcap_file(path)
        available, records, metadata = _read_mcap(path, wanted)
    if cloud_topic_required and topics.pointcloud not in available:
        listing = ", ".join(sorted(available)) or "none"
        raise CaptureError(
            f"{path}: --topic {topics.pointcloud} is not in the capture; its topics: {listing}"
        )
    from_images = topics.pointcloud not in available and topics.distance in available
    source = topics.distance if from_images else topics.pointcloud
    if source not in available:
        listing = ", ".join(f"{t} ({s})" for t, s in sorted(available.items())) or "none"
        raise CaptureError(
            f"{path}: no topic {topics.pointcloud} (nor a distance image {topics.distance}); "
            f"topics in the file: {listing}"
        )
    valid_types = _IMAGE_TYPES if from_images else _CLOUD_TYPES
    if available[source] not in valid_types:
        raise CaptureError(
            f"{path}: topic {source} holds {available[source]}, "
            f"expected one of {', '.join(sorted(valid_types))}"
        )
    camera, transforms, clouds = CameraModel(), [], []
    by_time: dict[int, dict[str, object]] = {}
    for topic, t_ns, msg in records:
        if topic == topics.tf:
            transforms += [_transform(t, path) for t in getattr(msg, "transforms", [msg])]
        elif topic == topics.camera_info:
            K = np.asarray(msg.k if hasattr(msg, "k") else msg.K).reshape(3, 3)
            camera = CameraModel.from_K(K, msg.width, msg.height)
        elif topic == topics.pointcloud:
            clouds.append((t_ns, msg))
        elif from_images and available[topic] in _IMAGE_TYPES:
            by_time.setdefault(int(t_ns), {})[images[topic]] = msg
    if from_images:
        clouds = [(t, m) for t, m in sorted(by_time.items()) if "distance" in m]
    if not clouds:
        raise CaptureError(f"{path}: topic {source} holds no messages")
    if from_images:
        frames = tuple(_frame_from_images(path, topics, m, t, camera) for t, m in clouds)
        cloud_frame = _frame_id(clouds[0][1]["distance"])
    else:
        frames = tuple(
            _frame_from_message(path, topics.pointcloud, m, t, camera) for t, m in clouds
        )
        cloud_frame = _frame_id(clouds[0][1])
    T, base = None, "base_link"
    for parent, child, T_pc in transforms:
        if child == cloud_frame:
            T, base = T_pc, parent
    if calibration is not None:
        base, child, T = read_calibration(calibration)
        if child.lstrip("/") != cloud_frame:
            raise InputFileError(
                f"{calibration}: calibrates frame {child!r}, but the cloud of "
                f"{path} is in frame {cloud_frame!r}"
            )
    try:
        truth = _ground_truth(metadata)
    except (KeyError, ValueError, TypeError) as exc:
        raise CaptureError(f"{path}: unreadable ground-truth metadata ({exc})") from None
    return Capture(frames, camera, T, base, cloud_frame, truth, path.stem)


def _read_mcap(path: Path, topics: list[str]):
    """(topic → schema name, [(topic, log time ns, decoded message)], metadata records)."""
    decoders = [Ros2DecoderFactory(), Ros1DecoderFactory(), ProtobufDecoderFactory()]
    try:  # the ROS 2 schema parser prints its own complaint; the error below says it once
        with open(path, "rb") as stream, contextlib.redirect_stderr(io.StringIO()):
            reader = make_reader(stream, validate_crcs=True, decoder_factories=decoders)
            summary = reader.get_summary()
            if summary is None:
                raise CaptureError(
                    f"{path}: MCAP file has no summary section (unfinished "
                    "recording?); re-index it with `mcap recover`"
                )
            available = {
                c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()
            }
            wanted = [t for t in topics if t in available]
            records = [
                (channel.topic, message.log_time, msg)
                for _, channel, message, msg in reader.iter_decoded_messages(topics=wanted)
            ]
            metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    except (
        McapError,
        ZstdError,
        struct.error,
        EOFError,
        ValueError,
        KeyError,
        IndexError,
        RuntimeError,
    ) as exc:  # RuntimeError: lz4 chunks
        raise CaptureError(
            f"{path}: not a readable MCAP capture (truncated or corrupt: "
            f"{type(exc).__name__}: {exc})"
        ) from None
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read ({exc.strerror})") from None
    except CaptureError:
        raise
    except Exception as exc:  # the decoders' own errors: a schema or message that does not parse
        raise CaptureError(
            f"{path}: a schema or message in the capture cannot be decoded "
            f"({type(exc).__name__}: {exc})"
        ) from None
    return available, records, metadata


def _frame_id(msg) -> str:
    """The frame id of a ROS message (its header's) or a foxglove message."""
    fid = msg.header.frame_id if hasattr(msg, "header") else msg.frame_id
    return fid.lstrip("/")


def read_calibration(path: str | Path) -> tuple[str, str, np.ndarray]:
    """Camera extrinsics from a YAML (or JSON) file, for captures without `/tf_static`.

    The file holds `parent_frame`, `child_frame`, `translation_m: [x, y, z]` and
    `rotation_xyzw: [x, y, z, w]` (as a tf transform). Returns (parent, child, T mm).
    """
    path = Path(path)
    try:
        obj = yaml.safe_load(read_text(path))
    except yaml.YAMLError as exc:
        raise InputFileError(f"{path}: not valid YAML ({one_line(exc)})") from None
    keys = ("parent_frame", "child_frame", "translation_m", "rotation_xyzw")
    if not isinstance(obj, dict) or any(k not in obj for k in keys):
        raise InputFileError(f"{path}: a calibration needs the keys {', '.join(keys)}")
    try:
        t = np.asarray(obj["translation_m"], dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(t)):
            raise ValueError("not finite")
    except (TypeError, ValueError) as exc:
        raise InputFileError(f"{path}: translation_m must be 3 finite numbers ({exc})") from None
    frame = f"{path}: rotation_xyzw of frame {obj['child_frame']} in {obj['parent_frame']}"
    T = np.eye(4)
    T[:3, :3] = quaternion_rotation(obj["rotation_xyzw"], frame=frame)
    T[:3, 3] = t * 1000.0
    return str(obj["parent_frame"]), str(obj["child_frame"]), T


def calibration_yaml(parent: str, child: str, T_mm: np.ndarray) -> str:
    """The calibration-file text of a transform (inverse of `read_calibration`)."""
    return yaml.safe_dump(
        {
            "parent_frame": parent,
            "child_frame": child,
            "translation_m": (T_mm[:3, 3] / 1000.0).tolist(),
            "rotation_xyzw": _quaternion_xyzw(T_mm).tolist(),
        },
        sort_keys=False,
    )
