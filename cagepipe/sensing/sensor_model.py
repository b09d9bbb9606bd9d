"""A differentiable forward model of the SR4000 looking at an extruded polygon on the plate.

The model renders the pixels near an outline as the capture simulator (`sr4000`) and a real
time-of-flight camera do: each pixel integrates its footprint, here S × S sub-rays of which each
stands for its sub-square; a sub-ray meets the object's top face, a side wall or the plate. The
pixel reports the amplitude-weighted mean of its sub-rays' depths (camera z, mm) plus the
capture's range bias, and the mean of their amplitudes (reflectivity × cosine of incidence ×
vignetting × inverse square of the distance, 1 = a white plate at 0.8 m on the optical axis).

A sub-ray's coverage of a surface is a linear ramp of its signed distance to the outline
(positive inside) over `ramp_mm`, the sub-square's size: the box-filtered coverage of a
straight edge, continuous in the vertices, so that least squares can move them. Wider ramps
widen the basin of the fit (continuation from coarse to fine).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from cagepipe.sensing.sr4000 import CameraModel

SUBRAYS = 4
"""Sub-rays per pixel side."""

REFERENCE_DISTANCE_MM = 800.0
"""Distance at which a white plate on the optical axis has amplitude 1."""


@dataclass(frozen=True, eq=False)
class PixelRays:
    """The sub-rays of a set of P pixels, in the base (table) frame.

    Attributes
    ----------
    pixels : (P, 2) int ndarray
        (row v, column u) of each pixel.
    eye_mm : (3,) ndarray
        Camera centre.
    dirs : (P, R, 3) ndarray
        Sub-ray directions, scaled so that the ray parameter is the camera depth (mm).
    norm : (P, R) ndarray
        Length of each direction (= distance / depth).
    plate_z_mm : float
    """

    pixels: np.ndarray
    eye_mm: np.ndarray
    dirs: np.ndarray
    norm: np.ndarray
    plate_z_mm: float

    @classmethod
    def of(
        cls,
        camera: CameraModel,
        T_base_camera: np.ndarray,
        pixels: np.ndarray,
        *,
        plate_z_mm: float = 0.0,
        subrays: int = SUBRAYS,
    ) -> PixelRays:
        """The sub-rays of `pixels` ((P, 2) rows v, columns u) for a camera at T_base_camera."""
        o = (np.arange(subrays) + 0.5) / subrays - 0.5
        du, dv = (a.ravel() for a in np.meshgrid(o, o))
        u = pixels[:, 1, None] + du[None, :]
        v = pixels[:, 0, None] + dv[None, :]
        rays = np.stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy], axis=-1)
        rays = np.concatenate([rays, np.ones((*u.shape, 1))], axis=-1)
        dirs = rays @ T_base_camera[:3, :3].T
        return cls(
            pixels, T_base_camera[:3, 3].copy(), dirs, np.linalg.norm(rays, axis=-1), plate_z_mm
        )

    def plane_points(self, z_mm: float) -> tuple[np.ndarray, np.ndarray]:
        """(depth (P, R), xy (P, R, 2)) where the sub-rays meet the plane z = z_mm."""
        t = (z_mm - self.eye_mm[2]) / self.dirs[..., 2]
        return t, self.eye_mm[:2] + t[..., None] * self.dirs[..., :2]

    def amplitude_factor(self, depth_mm: np.ndarray, cos_incidence: np.ndarray) -> np.ndarray:
        """Amplitude of a unit-reflectivity surface at `depth_mm` (the simulator's law)."""
        dist = depth_mm * self.norm
        return cos_incidence * self.norm**-4 * (REFERENCE_DISTANCE_MM / dist) ** 2


@numba.njit(cache=True, nogil=True)
def signed_distance(points: np.ndarray, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(signed distance mm, positive inside; index of the nearest edge) of (M, 2) points to the
    closed outline (N, 2); edge i runs from vertex i to vertex i + 1. Inside by crossing number."""
    m, n = len(points), len(vertices)
    sd = np.empty(m)
    nearest = np.empty(m, dtype=np.int64)
    for p in range(m):
        x, y = points[p, 0], points[p, 1]
        best, arg, inside = np.inf, 0, False
        for i in range(n):
            ax, ay = vertices[i, 0], vertices[i, 1]
            bx, by = vertices[(i + 1) % n, 0], vertices[(i + 1) % n, 1]
            ex, ey = bx - ax, by - ay
            wx, wy = x - ax, y - ay
            ee = ex * ex + ey * ey
            t = (wx * ex + wy * ey) / ee if ee > 1e-24 else 0.0
            t = min(max(t, 0.0), 1.0)
            dx, dy = wx - t * ex, wy - t * ey
            d2 = dx * dx + dy * dy
            if d2 < best:
                best, arg = d2, i
            if (ay > y) != (by > y) and x < ax + (y - ay) * ex / (by - ay):
                inside = not inside
        d = np.sqrt(best)
        sd[p] = d if inside else -d
        nearest[p] = arg
    return sd, nearest


@dataclass(frozen=True)
class SceneParameters:
    """What the model needs besides the outline: object height, range bias and reflectivities.

    Attributes
    ----------
    height_mm : float
        Extrusion height above the plate.
    bias_mm : float
        Range bias added to every depth.
    plate_reflectivity, object_reflectivity : float
        Amplitude of the plate and the object relative to the unit-reflectivity law.
    """

    height_mm: float
    bias_mm: float
    plate_reflectivity: float
    object_reflectivity: float


def render(
    rays: PixelRays,
    vertices: np.ndarray,
    scene: SceneParameters,
    *,
    ramp_mm: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Expected (depth mm, amplitude) of each pixel, (P,) each."""
    shape = rays.norm.shape
    t_plate, p_plate = rays.plane_points(rays.plate_z_mm)
    t_top, p_top = rays.plane_points(rays.plate_z_mm + scene.height_mm)
    sd_top, _ = signed_distance(p_top.reshape(-1, 2), vertices)
    sd_low, edge = signed_distance(p_plate.reshape(-1, 2), vertices)
    sd_top, sd_low = sd_top.reshape(shape), sd_low.reshape(shape)
    c_top = np.clip(0.5 + sd_top / ramp_mm, 0.0, 1.0)
    c_low = np.clip(0.5 + sd_low / ramp_mm, 0.0, 1.0)
    on_top = c_top
    on_wall = (1.0 - c_top) * c_low
    on_plate = (1.0 - c_top) * (1.0 - c_low)
    # a wall hit lies between the top and plate points, where the ray crosses the outline
    out_top, in_low = np.maximum(-sd_top, 0.0), np.maximum(sd_low, 0.0)
    s = np.where(out_top + in_low > 1e-9, out_top / np.maximum(out_top + in_low, 1e-9), 0.5)
    t_wall = t_top + s * (t_plate - t_top)
    unit = rays.dirs / rays.norm[..., None]
    cos_flat = -unit[..., 2]
    e = np.roll(vertices, -1, axis=0) - vertices
    normal = np.c_[e[:, 1], -e[:, 0]] / np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-9)
    cos_wall = np.abs(np.sum(normal[edge].reshape(*shape, 2) * unit[..., :2], axis=-1))
    a_plate = scene.plate_reflectivity * rays.amplitude_factor(t_plate, cos_flat) * on_plate
    a_top = scene.object_reflectivity * rays.amplitude_factor(t_top, cos_flat) * on_top
    a_wall = scene.object_reflectivity * rays.amplitude_factor(t_wall, cos_wall) * on_wall
    total = a_plate + a_top + a_wall
    weighted = a_plate * t_plate + a_top * t_top + a_wall * t_wall
    depth = weighted.sum(axis=1) / np.maximum(total.sum(axis=1), 1e-12) + scene.bias_mm
    return depth, total.mean(axis=1)
