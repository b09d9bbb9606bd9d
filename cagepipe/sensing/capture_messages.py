"""The SR4000 capture's ROS messages: topic names, message definitions, and the conversion of
a capture to messages (as nested dicts) and of its ground truth to and from MCAP metadata.

What the ROS `swissranger_camera` driver publishes: an organised 176 × 144 point cloud (float32
x, y, z, intensity, confidence; NaN for invalid points), distance, intensity and confidence
images, the camera info and the camera-to-arm-base transform on `/tf_static`. Metres (and ROS
time) at this boundary, millimetres inside. Simulated captures carry their ground truth in the
metadata record `cagepipe/ground_truth`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from cagepipe.sensing.sr4000 import Capture, Frame, GroundTruth

GROUND_TRUTH_METADATA = "cagepipe/ground_truth"
FLOAT32 = 7  # sensor_msgs/PointField.FLOAT32 and foxglove.PackedElementField.FLOAT32
CLOUD_FIELDS = ("x", "y", "z", "intensity", "confidence")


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


def msgdefs(ros: int) -> dict[str, tuple[str, str]]:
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


def quaternion_xyzw(T: np.ndarray) -> np.ndarray:
    """(x, y, z, w) quaternion of the rotation of a 4 × 4 transform."""
    return Rotation.from_matrix(T[:3, :3]).as_quat()


def cloud_bytes(frame: Frame) -> bytes:
    xyz_m = frame.xyz_mm.astype(np.float64) / 1000.0
    cloud = np.concatenate(
        [xyz_m, frame.intensity[..., None], frame.confidence[..., None]], axis=-1
    ).astype("<f4")
    return cloud.tobytes()


def driver_images(frame: Frame) -> dict[str, tuple[str, int, bytes]]:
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


def ros_messages(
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
        {"name": n, "offset": 4 * i, "datatype": FLOAT32, "count": 1}
        for i, n in enumerate(CLOUD_FIELDS)
    ]
    K = cam.K
    P = np.c_[K, np.zeros(3)]
    d, k, r, p = ("d", "k", "r", "p") if ros == 2 else ("D", "K", "R", "P")
    out = []
    t0 = capture.frames[0].t_ns
    if capture.T_base_camera is not None:
        q = quaternion_xyzw(capture.T_base_camera)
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
                    "point_step": 4 * len(CLOUD_FIELDS),
                    "row_step": 4 * len(CLOUD_FIELDS) * w,
                    "data": cloud_bytes(frame),
                    "is_dense": False,
                },
            )
        ][: int(cloud)]
        for kind, (encoding, step, data) in driver_images(frame).items():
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


def ground_truth_metadata(truth: GroundTruth) -> dict[str, str]:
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


def ground_truth_from_metadata(records: dict[str, dict[str, str]]) -> GroundTruth | None:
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
