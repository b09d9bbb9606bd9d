"""A second SR4000 model, built apart from the capture simulator (`sr4000`) and from the
refinement's forward model (`sensor_model`), so that perception is also measured on data its
own model did not make (issue 22: no inverse crime).

It differs from `sr4000.simulate_capture` in three ways:

- point-sampled pixels: one ray through each pixel centre, no footprint integration, so an
  edge pixel sees the top, a side wall or the plate, never a blend of them;
- another noise law: Student-t range errors (ν = 4 degrees of freedom) along the pixel's ray
  whose standard deviation grows with the range (`range_sigma_mm` at 0.8 m), and Student-t
  lateral errors of standard deviation `lateral_sigma_mm`;
- a range bias that grows with the angle of incidence: `incidence_bias_mm` × (1 − cos θ) on
  top of one offset per capture (±`depth_bias_mm`).

Rays meet the scene through shapely's predicates and intersections (not the simulator's own
intersection code). Amplitude follows the same photometric law (reflectivity × cosine of
incidence × vignetting × inverse square, 1 = a white plate at 0.8 m on the optical axis);
points whose confidence (the amplitude, clipped to 1) falls below `CONFIDENCE_MIN` are NaN.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing.sr4000 import (
    CONFIDENCE_MIN,
    RANGE_STEP_MM,
    CameraModel,
    Capture,
    Frame,
    GroundTruth,
    check_scene,
    default_camera_pose,
)

_DOF = 4.0  # Student-t degrees of freedom; its variance is ν / (ν − 2)
_LEVEL_STEP = 1.0 / 256.0
_REFERENCE_MM = 800.0


@dataclass(frozen=True)
class PointSensorNoise:
    """Errors of the point-sampled sensor, all multiplied by `scale`.

    Attributes
    ----------
    range_sigma_mm : float
        Standard deviation of the range error at 0.8 m; it grows in proportion to the range.
    lateral_sigma_mm : float
        Standard deviation of each horizontal (camera x, y) coordinate.
    depth_bias_mm : float
        Bound of the per-capture range offset, drawn from ±depth_bias_mm.
    incidence_bias_mm : float
        Range bias at grazing incidence: incidence_bias_mm × (1 − cos θ) is added to the range.
    amplitude_sigma : float
        Relative amplitude error per frame (1σ).
    scale : float
        Multiplies every error (0: an ideal point-sampling sensor).
    """

    range_sigma_mm: float = 4.0
    lateral_sigma_mm: float = 3.5
    depth_bias_mm: float = 10.0
    incidence_bias_mm: float = 6.0
    amplitude_sigma: float = 0.03
    scale: float = 1.0


def _student(rng: np.random.Generator, shape) -> np.ndarray:
    """Student-t draws scaled to unit standard deviation."""
    return rng.standard_t(_DOF, shape) / math.sqrt(_DOF / (_DOF - 2.0))


def _hits(outline: np.ndarray, height_mm: float, eye: np.ndarray, dirs: np.ndarray):
    """(ray parameter t, cosine of incidence, on-object mask) of the rays eye + t·dirs (M,)
    against the plate z = 0 and the prism of `outline` (N, 2) up to `height_mm`."""
    geom = shapely.Polygon(outline)
    boundary = geom.exterior
    shapely.prepare(geom)
    shapely.prepare(boundary)
    unit = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    t_plate = -eye[2] / dirs[:, 2]
    t_top = (height_mm - eye[2]) / dirs[:, 2]
    p_top = eye[:2] + t_top[:, None] * dirs[:, :2]
    p_low = eye[:2] + t_plate[:, None] * dirs[:, :2]
    t, cos = t_plate.copy(), -unit[:, 2]
    top = shapely.contains_xy(geom, p_top[:, 0], p_top[:, 1])
    t[top] = t_top[top]
    # the ray's way down from the top plane to the plate, seen from above: its first
    # crossing of the outline is where it meets a side wall
    candidates = np.flatnonzero(~top)
    paths = shapely.linestrings(np.stack([p_top[candidates], p_low[candidates]], axis=1))
    crossing = shapely.intersects(paths, boundary)
    idx = candidates[crossing]
    points, owner = shapely.get_coordinates(
        shapely.intersection(paths[crossing], boundary), return_index=True
    )
    reach = np.linalg.norm(points - p_top[idx][owner], axis=1)
    order = np.lexsort((reach, owner))
    first = order[np.r_[True, np.diff(owner[order]) > 0]]
    hit, wall_idx = points[first], idx[owner[first]]
    span = np.linalg.norm(p_low[wall_idx] - p_top[wall_idx], axis=1)
    s = reach[first] / np.maximum(span, 1e-12)
    t[wall_idx] = t_top[wall_idx] + s * (t_plate[wall_idx] - t_top[wall_idx])
    # the wall's normal: the outline edge nearest the crossing
    a, b = outline, np.roll(outline, -1, axis=0)
    e = b - a
    w = hit[:, None, :] - a[None]
    f = np.clip(np.sum(w * e, -1) / np.sum(e * e, -1), 0.0, 1.0)
    edge = np.argmin(np.linalg.norm(w - f[..., None] * e, axis=-1), axis=1)
    normal = np.c_[e[edge, 1], -e[edge, 0]] / np.linalg.norm(e[edge], axis=1, keepdims=True)
    cos[wall_idx] = np.abs(np.sum(normal * unit[wall_idx, :2], axis=1))
    on_object = top.copy()
    on_object[wall_idx] = True
    return t, cos, on_object


def simulate_point_capture(
    polygon_mm: Polygon | np.ndarray,
    pose_table: Sequence[float] = (300.0, 0.0, 0.0),
    *,
    height_mm: float = 30.0,
    seed: int = 0,
    n_frames: int = 3,
    noise: PointSensorNoise | None = None,
    plate_reflectivity: float = 0.5,
    object_reflectivity: float = 0.7,
    rate_hz: float = 20.0,
    t0_ns: int = 1_700_000_000_000_000_000,
    name: str = "",
) -> Capture:
    """Frames of the point-sampled sensor (module docstring) looking at an extruded polygon,
    from `sr4000.default_camera_pose()` with the default `CameraModel`.

    Parameters are those of `sr4000.simulate_capture`; `noise` is this model's.

    Returns
    -------
    Capture
        With `truth` set to the target's outline and pose.
    """
    noise = noise or PointSensorNoise()
    check_scene(n_frames, height_mm, rate_hz, pose_table, noise.scale)
    outline = polygon_mm if isinstance(polygon_mm, Polygon) else Polygon(polygon_mm)
    x, y, theta = (float(v) for v in pose_table)
    placed = outline.transformed(x, y, theta)
    camera, T = CameraModel(), default_camera_pose()
    rays = camera.rays()  # (H, W, 3), z = 1: the ray parameter is the camera depth
    norm = np.linalg.norm(rays, axis=-1)
    dirs = rays.reshape(-1, 3) @ T[:3, :3].T
    t, cos, on_object = _hits(placed.vertices_mm, float(height_mm), T[:3, 3], dirs)
    shape = rays.shape[:2]
    distance = t.reshape(shape) * norm
    cos = cos.reshape(shape)
    refl = np.where(on_object.reshape(shape), object_reflectivity, plate_reflectivity)
    amp = refl * cos * norm**-4 * (_REFERENCE_MM / distance) ** 2 / plate_reflectivity
    conf = np.round(np.clip(amp, 0.0, 1.0) / _LEVEL_STEP) * _LEVEL_STEP
    invalid = conf < CONFIDENCE_MIN

    rng = np.random.default_rng(seed)
    k = noise.scale
    bias = k * (noise.depth_bias_mm * rng.uniform(-1.0, 1.0) + noise.incidence_bias_mm * (1 - cos))
    sigma = k * noise.range_sigma_mm * distance / _REFERENCE_MM
    unit = rays / norm[..., None]
    frames = []
    for i in range(n_frames):
        r = distance + bias + sigma * _student(rng, shape)
        xyz = unit * r[..., None]
        xyz[..., :2] += k * noise.lateral_sigma_mm * _student(rng, (*shape, 2))
        xyz = np.round(xyz / RANGE_STEP_MM) * RANGE_STEP_MM
        xyz[invalid] = np.nan
        intensity = amp * (1.0 + k * noise.amplitude_sigma * rng.standard_normal(shape))
        intensity = np.round(np.clip(intensity, 0.0, 8.0) / _LEVEL_STEP) * _LEVEL_STEP
        frames.append(
            Frame(
                t_ns=int(t0_ns + round(i * 1e9 / rate_hz)),
                xyz_mm=xyz.astype(np.float32),
                intensity=intensity.astype(np.float32),
                confidence=conf.astype(np.float32),
            )
        )
    truth = GroundTruth(placed.vertices_mm, np.array([x, y, theta]), float(height_mm), name)
    return Capture(tuple(frames), camera, T, truth=truth, name=name)
