"""The Swiss Ranger SR4000 time-of-flight camera: sensor model, captures, capture simulator.

A capture is what the ROS `swissranger_camera` driver records while the camera looks down at
the plate: organised 176 × 144 point clouds (x, y, z, intensity, confidence; NaN where the
confidence is low), the intrinsics and the camera-to-arm-base transform. Inside the project a
capture holds millimetres; `capture_writer` and `capture_reader` convert to metres at the
file boundary.

Frames: the camera frame is the optical frame (x right, y down, z along the view); the base
frame is the arm base = table frame (z up, plate at z = 0). `T_base_camera` maps camera
coordinates to base coordinates: p_base = R p_camera + t (mm).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely

from cagepipe.errors import CaptureError
from cagepipe.geometry.polygon import Polygon
from cagepipe.limits import check_memory

BASE_FRAME = "base_link"
CAMERA_FRAME = "swissranger"
RANGE_STEP_MM = 1000.0 / 4096.0  # coordinates are digitised to 2^-12 m (SR4000: 14 bit over 5 m)
CONFIDENCE_MIN = 0.25  # the driver's threshold: points of lower confidence (0..1) are NaN
_LEVEL_STEP = 1.0 / 256.0  # amplitude and confidence are digitised to 2^-8
_SUBSAMPLES = 4  # rays per pixel side when rendering (mixed pixels come from their spread)


@dataclass(frozen=True)
class CameraModel:
    """Pinhole intrinsics of the SR4000 (no distortion: the driver publishes rectified points).

    Attributes
    ----------
    width_px, height_px : int
        Image size (176 × 144).
    fov_x_deg, fov_y_deg : float
        Full horizontal and vertical field of view (43.6° × 34.6°).
    """

    width_px: int = 176
    height_px: int = 144
    fov_x_deg: float = 43.6
    fov_y_deg: float = 34.6

    @property
    def fx(self) -> float:
        """Focal length along x in pixels."""
        return 0.5 * self.width_px / np.tan(np.radians(0.5 * self.fov_x_deg))

    @property
    def fy(self) -> float:
        """Focal length along y in pixels."""
        return 0.5 * self.height_px / np.tan(np.radians(0.5 * self.fov_y_deg))

    @property
    def cx(self) -> float:
        """Principal point x (pixels; pixel centres at integers)."""
        return 0.5 * (self.width_px - 1)

    @property
    def cy(self) -> float:
        """Principal point y (pixels)."""
        return 0.5 * (self.height_px - 1)

    @property
    def K(self) -> np.ndarray:
        """(3, 3) float64 intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @classmethod
    def from_K(cls, K: np.ndarray, width_px: int, height_px: int) -> CameraModel:
        """The model with the field of view that the intrinsic matrix K gives."""
        fx, fy = float(K[0][0]), float(K[1][1])
        if fx <= 0 or fy <= 0:
            raise CaptureError(f"camera intrinsics have non-positive focal lengths {fx}, {fy}")
        return cls(
            width_px,
            height_px,
            float(np.degrees(2 * np.arctan(0.5 * width_px / fx))),
            float(np.degrees(2 * np.arctan(0.5 * height_px / fy))),
        )

    def rays(self, subsamples: int = 1) -> np.ndarray:
        """(H·s, W·s, 3) float64 ray directions with z = 1, s = subsamples per pixel side."""
        s = subsamples
        u = (np.arange(self.width_px * s) + 0.5) / s - 0.5
        v = (np.arange(self.height_px * s) + 0.5) / s - 0.5
        uu, vv = np.meshgrid(u, v)
        return np.stack(
            [(uu - self.cx) / self.fx, (vv - self.cy) / self.fy, np.ones_like(uu)], axis=-1
        )


@dataclass(frozen=True)
class NoiseModel:
    """SR4000 measurement errors (datasheet and paper), all scaled together by `scale`.

    Attributes
    ----------
    depth_bias_mm : float
        Bound of the absolute range error: one offset per capture drawn from ±depth_bias_mm.
    depth_sigma_mm : float
        Range repeatability (1σ) at the reference amplitude (a plate pixel at the image
        centre); it grows as 1 / amplitude (darker, farther, grazing, image corners).
    lateral_sigma_mm : float
        Horizontal error per point and frame (1σ); ±7 mm is taken as its 2σ bound.
    confidence_min : float
        Pixels whose confidence (0..1) falls below this are NaN.
    scale : float
        Multiplies the three error sizes (1 = the sensor as specified, 0 = ideal).
    """

    depth_bias_mm: float = 10.0
    depth_sigma_mm: float = 4.0
    lateral_sigma_mm: float = 3.5
    confidence_min: float = CONFIDENCE_MIN
    scale: float = 1.0


@dataclass(frozen=True)
class Frame:
    """One organised SR4000 frame.

    Attributes
    ----------
    t_ns : int
        Capture time, nanoseconds since the epoch (the MCAP log time).
    xyz_mm : (H, W, 3) float32 ndarray
        Points in the camera optical frame, mm; NaN where invalid.
    intensity : (H, W) float32 ndarray
        Amplitude, 1 = a white plate at 0.8 m on the optical axis.
    confidence : (H, W) float32 ndarray
        Confidence in [0, 1].
    """

    t_ns: int
    xyz_mm: np.ndarray
    intensity: np.ndarray
    confidence: np.ndarray


@dataclass(frozen=True)
class GroundTruth:
    """What a simulated capture shows.

    Attributes
    ----------
    polygon_table_mm : (N, 2) float64 ndarray
        The target's outline in the table (= arm base) frame, mm.
    pose_table : (3,) float64 ndarray
        (x_mm, y_mm, theta_rad) placing the object's own outline on the table.
    height_mm : float
        Extrusion height of the target.
    name : str
        Shape name.
    """

    polygon_table_mm: np.ndarray
    pose_table: np.ndarray
    height_mm: float
    name: str = ""


@dataclass(frozen=True)
class Capture:
    """A recording of one scene: frames, intrinsics, extrinsics, optional ground truth.

    Attributes
    ----------
    frames : tuple of Frame
        In time order.
    camera : CameraModel
    T_base_camera : (4, 4) float64 ndarray or None
        Camera-to-base transform (mm); None when the recording has none.
    base_frame, camera_frame : str
        The transform's parent and child frame ids.
    truth : GroundTruth or None
    name : str
    """

    frames: tuple[Frame, ...]
    camera: CameraModel = field(default_factory=CameraModel)
    T_base_camera: np.ndarray | None = None
    base_frame: str = BASE_FRAME
    camera_frame: str = CAMERA_FRAME
    truth: GroundTruth | None = None
    name: str = ""


def look_at(eye_mm: Sequence[float], target_mm: Sequence[float]) -> np.ndarray:
    """(4, 4) T_base_camera of a camera at `eye_mm` whose optical axis passes `target_mm`.

    The image x axis is kept horizontal (it points to base −y when looking along +x).
    """
    eye = np.asarray(eye_mm, dtype=np.float64)
    z = np.asarray(target_mm, dtype=np.float64) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [1.0, 0.0, 0.0]) if abs(z[0]) < 0.99 else np.cross(z, [0.0, 1.0, 0.0])
    x = -x if x[1] > 0 else x
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.c_[x, y, z]
    T[:3, 3] = eye
    return T


def default_camera_pose(
    *, target_mm: Sequence[float] = (300.0, 0.0, 0.0), height_mm: float = 800.0
) -> np.ndarray:
    """T_base_camera of the SR4000 above the arm: `height_mm` up, 100 mm behind the target."""
    tx, ty, _ = target_mm
    return look_at((tx - 100.0, ty, height_mm), target_mm)


@dataclass(frozen=True)
class _Scene:
    objects: tuple[tuple[np.ndarray, float], ...]  # (outline (N, 2) table mm, height mm)
    plate_reflectivity: float = 0.5
    object_reflectivity: float = 0.8


def _cast(scene: _Scene, origin: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, ...]:
    """Hit parameter t (p = origin + t·dir), cosine of incidence, reflectivity: (M,) each."""
    dz = dirs[:, 2]
    if np.any(dz >= 0):
        raise CaptureError("camera must look down at the plate (every ray needs dz < 0)")
    unit = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    t_plate = -origin[2] / dz
    t_best = t_plate.copy()  # the plate, z = 0
    cos_best = -unit[:, 2]
    refl = np.full(len(dirs), scene.plate_reflectivity)
    for outline, height in scene.objects:
        geom = shapely.Polygon(outline)
        shapely.prepare(geom)
        t_top = (height - origin[2]) / dz
        p_top = origin[:2] + t_top[:, None] * dirs[:, :2]
        top = shapely.intersects_xy(geom, p_top[:, 0], p_top[:, 1]) & (t_top < t_best)
        t_best[top] = t_top[top]
        cos_best[top] = -unit[top, 2]
        refl[top] = scene.object_reflectivity
        # side walls: the ray's way down from z = height to z = 0, seen from above
        p_low = origin[:2] + t_plate[:, None] * dirs[:, :2]
        lo = np.minimum(p_top, p_low)
        hi = np.maximum(p_top, p_low)
        xmin, ymin, xmax, ymax = geom.bounds
        near = ~top & np.all(lo <= [xmax, ymax], axis=1) & np.all(hi >= [xmin, ymin], axis=1)
        idx = np.flatnonzero(near)
        if idx.size == 0:
            continue
        a, b = p_top[idx], p_low[idx]
        e0 = outline
        e1 = np.roll(outline, -1, axis=0)
        d = b - a  # (m, 2)
        e = e1 - e0  # (n, 2)
        denom = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
        w = e0[None, :, :] - a[:, None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / denom
            r = (w[..., 0] * d[:, None, 1] - w[..., 1] * d[:, None, 0]) / denom
        hit = (s >= 0) & (s <= 1) & (r >= 0) & (r <= 1) & np.isfinite(s)
        s = np.where(hit, s, np.inf)
        k = np.argmin(s, axis=1)
        s_min = s[np.arange(len(idx)), k]
        ok = np.isfinite(s_min)
        idx, k, s_min = idx[ok], k[ok], s_min[ok]
        t_wall = t_top[idx] + s_min * (t_plate[idx] - t_top[idx])
        closer = t_wall < t_best[idx]
        idx, k, t_wall = idx[closer], k[closer], t_wall[closer]
        normal = np.c_[e[k, 1], -e[k, 0]]
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        t_best[idx] = t_wall
        cos_best[idx] = np.abs(np.sum(normal * unit[idx, :2], axis=1))
        refl[idx] = scene.object_reflectivity
    return t_best, cos_best, refl


def _render(
    scene: _Scene,
    camera: CameraModel,
    T_base_camera: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ideal depth (camera z, mm), amplitude and depth spread per pixel, (H, W) each."""
    s = _SUBSAMPLES
    rays = camera.rays(s).reshape(-1, 3)
    R, t = T_base_camera[:3, :3], T_base_camera[:3, 3]
    dirs = rays @ R.T  # z = 1 in the camera frame, so the ray parameter is the camera depth
    depth, cos_inc, refl = _cast(scene, t, dirs)
    dist = depth * np.linalg.norm(rays, axis=1)
    vignette = (1.0 / np.linalg.norm(rays, axis=1)) ** 4
    amp = refl * cos_inc * vignette * (800.0 / dist) ** 2 / scene.plate_reflectivity
    h, w = camera.height_px, camera.width_px
    amp = amp.reshape(h, s, w, s).transpose(0, 2, 1, 3).reshape(h, w, s * s)
    depth = depth.reshape(h, s, w, s).transpose(0, 2, 1, 3).reshape(h, w, s * s)
    weight = amp / np.maximum(amp.sum(axis=-1, keepdims=True), 1e-12)
    mixed = np.sum(weight * depth, axis=-1)  # a pixel seeing two depths reports their blend
    spread = np.sqrt(np.sum(weight * (depth - mixed[..., None]) ** 2, axis=-1))
    return mixed, amp.mean(axis=-1), spread


def check_scene(
    n_frames: int, height_mm: float, rate_hz: float, pose_table: Sequence[float], scale: float
) -> None:
    """CaptureError naming the first argument of a simulated capture that is out of range."""
    if n_frames < 1:
        raise CaptureError(f"n_frames must be at least 1, got {n_frames}")
    if not (math.isfinite(height_mm) and height_mm > 0):
        raise CaptureError(f"object height_mm = {height_mm} is out of range; valid: finite > 0 mm")
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise CaptureError(f"frame rate_hz = {rate_hz} is out of range; valid: finite > 0 Hz")
    if not all(math.isfinite(float(v)) for v in pose_table):
        raise CaptureError(f"object pose must be finite (x mm, y mm, θ rad), got {pose_table}")
    if not (math.isfinite(scale) and scale >= 0):
        raise CaptureError(f"noise scale must be a finite number >= 0, got {scale}")


def simulate_capture(
    polygon_mm: Polygon | np.ndarray,
    pose_table: Sequence[float] = (300.0, 0.0, 0.0),
    *,
    height_mm: float = 30.0,
    seed: int = 0,
    n_frames: int = 3,
    noise: NoiseModel | None = None,
    T_base_camera: np.ndarray | None = None,
    camera: CameraModel | None = None,
    rate_hz: float = 20.0,
    t0_ns: int = 1_700_000_000_000_000_000,
    extra_objects: Sequence[tuple[np.ndarray, float]] = (),
    name: str = "",
) -> Capture:
    """Simulate SR4000 frames of an extruded polygon standing on the plate.

    Parameters
    ----------
    polygon_mm : Polygon or (N, 2) array
        The object's outline in its own frame, mm.
    pose_table : (x_mm, y_mm, theta_rad)
        Where the outline is placed on the table (arm base frame): p = R(θ) p_obj + (x, y).
    height_mm : float
        Extrusion height.
    seed : int
        Seeds every random draw (bias, per-frame noise).
    n_frames : int
        Number of frames, timestamped `t0_ns + i / rate_hz`.
    noise : NoiseModel, optional
        The sensor's errors (default NoiseModel(): the SR4000 as specified); its `scale`
        multiplies every error size (0: an ideal sensor).
    T_base_camera : (4, 4) array, optional
        Camera pose (mm); default `default_camera_pose()` (0.8 m above, looking at x = 300 mm).
    extra_objects : sequence of ((M, 2) table-frame outline mm, height mm)
        Further objects in the scene (e.g. a second object touching the target).

    Returns
    -------
    Capture
        With `truth` set to the target's outline and pose.
    """
    check_scene(n_frames, height_mm, rate_hz, pose_table, 1.0 if noise is None else noise.scale)
    model = camera or CameraModel()
    camera_bytes = model.width_px * model.height_px * 20  # xyz, intensity, confidence
    check_memory(
        f"{n_frames} frames", n_frames * camera_bytes, fix="record fewer frames (--frames)"
    )
    outline = polygon_mm if isinstance(polygon_mm, Polygon) else Polygon(polygon_mm)
    x, y, theta = (float(v) for v in pose_table)
    placed = outline.transformed(x, y, theta)
    camera = camera or CameraModel()
    T = default_camera_pose() if T_base_camera is None else np.asarray(T_base_camera, float)
    noise = noise or NoiseModel()
    objects = (
        (placed.vertices_mm, float(height_mm)),
        *((np.asarray(o, dtype=np.float64), float(h)) for o, h in extra_objects),
    )
    depth, amp, spread = _render(_Scene(objects), camera, T)

    rng = np.random.default_rng(seed)
    bias = noise.scale * noise.depth_bias_mm * rng.uniform(-1.0, 1.0)
    sigma = noise.scale * noise.depth_sigma_mm / np.maximum(amp, 0.05)
    conf = np.clip(amp, 0.0, 1.0) * np.exp(-spread / 20.0)
    conf = (np.round(conf / _LEVEL_STEP) * _LEVEL_STEP).astype(np.float32)
    invalid = conf < noise.confidence_min
    rays = camera.rays()
    frames = []
    for i in range(n_frames):
        d = depth + bias + sigma * rng.standard_normal(depth.shape)
        xyz = rays * d[..., None]
        xyz[..., :2] += noise.scale * noise.lateral_sigma_mm * rng.standard_normal((*d.shape, 2))
        intensity = amp * (1.0 + 0.02 * rng.standard_normal(amp.shape))
        xyz = np.round(xyz / RANGE_STEP_MM) * RANGE_STEP_MM
        intensity = np.round(np.clip(intensity, 0.0, 8.0) / _LEVEL_STEP) * _LEVEL_STEP
        xyz[invalid] = np.nan
        frames.append(
            Frame(
                t_ns=int(t0_ns + round(i * 1e9 / rate_hz)),
                xyz_mm=xyz.astype(np.float32),
                intensity=intensity.astype(np.float32),
                confidence=conf,
            )
        )
    truth = GroundTruth(placed.vertices_mm, np.array([x, y, theta]), float(height_mm), name)
    return Capture(tuple(frames), camera, T, truth=truth, name=name)
