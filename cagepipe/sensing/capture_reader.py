"""Reading SR4000 captures: MCAP files (ROS 2, ROS 1, Foxglove encodings), rosbag2
directories holding one, and ROS 1 bags; the cloud as recorded or rebuilt from the images.

Metres (and ROS time) at this boundary, millimetres inside; the conversion happens here, once.
"""

from __future__ import annotations

import contextlib
import io
import struct
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory
from mcap_ros1.decoder import DecoderFactory as Ros1DecoderFactory
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory
from zstandard import ZstdError

from cagepipe.errors import CagepipeError, CaptureError, InputFileError
from cagepipe.geometry.rigid import quaternion_rotation
from cagepipe.limits import check_capture_memory
from cagepipe.sensing import rosbag1
from cagepipe.sensing.calibration_file import read_calibration
from cagepipe.sensing.capture_messages import (
    CLOUD_FIELDS,
    FLOAT32,
    Topics,
    ground_truth_from_metadata,
)
from cagepipe.sensing.sr4000 import CONFIDENCE_MIN, CameraModel, Capture, Frame

_CLOUD_TYPES = {"sensor_msgs/msg/PointCloud2", "sensor_msgs/PointCloud2", "foxglove.PointCloud"}
_IMAGE_TYPES = {"sensor_msgs/msg/Image", "sensor_msgs/Image", "foxglove.RawImage"}
# the driver's image encodings, with the scale of a pixel value to metres / amplitude / 0..1
_IMAGE_SCALE = {"distance": ("32FC1", 1.0), "intensity": ("mono16", 1e-4)}
_IMAGE_SCALE["confidence"] = ("mono16", 1.0 / 65535.0)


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
    missing = [n for n in "xyz" if n not in layout or layout[n][1] != FLOAT32]
    if missing or step <= 0 or len(data) < step * count:
        raise CaptureError(
            f"{path}: topic {topic}: unusable point layout (fields {found}, point step {step}, "
            f"{len(data)} bytes for {count} points); need float32 x, y, z"
        )
    raw = np.frombuffer(data, dtype=np.uint8, count=step * count).reshape(count, step)
    out = np.full((count, 5), np.nan, dtype=np.float32)
    out[:, 4] = 1.0
    for i, name in enumerate(CLOUD_FIELDS):
        if name in layout and layout[name][1] == FLOAT32 and layout[name][0] + 4 <= step:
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

    The capture is read whole, so its uncompressed content (the MCAP chunk indexes' sizes, a
    bag's size on disk) times `limits.CAPTURE_BYTES_PER_BYTE` must fit the memory budget.

    Raises
    ------
    ResourceLimitError
        A capture over the memory budget, refused before a message is decoded.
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
        if path.is_file():  # a bag's chunks are mostly stored uncompressed: its size on disk
            check_capture_memory(path, path.stat().st_size)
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
        truth = ground_truth_from_metadata(metadata)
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
            chunks = summary.chunk_indexes
            stored = sum(c.uncompressed_size for c in chunks) if chunks else path.stat().st_size
            check_capture_memory(path, stored)  # before a message is decoded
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
    except CagepipeError:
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
