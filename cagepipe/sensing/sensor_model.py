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

    def subset(self, pixels: np.ndarray) -> PixelRays:
        """The rays of the pixels at `pixels` (indices into this set)."""
        return PixelRays(
            self.pixels[pixels], self.eye_mm, self.dirs[pixels], self.norm[pixels],
            self.plate_z_mm,
        )  # fmt: skip

    def plane_points(self, z_mm: float) -> tuple[np.ndarray, np.ndarray]:
        """(depth (P, R), xy (P, R, 2)) where the sub-rays meet the plane z = z_mm."""
        t = (z_mm - self.eye_mm[2]) / self.dirs[..., 2]
        return t, self.eye_mm[:2] + t[..., None] * self.dirs[..., :2]

    def amplitude_factor(self, depth_mm: np.ndarray, cos_incidence: np.ndarray) -> np.ndarray:
        """Amplitude of a unit-reflectivity surface at `depth_mm` (the simulator's law)."""
        dist = depth_mm * self.norm
        return cos_incidence * self.norm**-4 * (REFERENCE_DISTANCE_MM / dist) ** 2


@numba.njit(cache=True, nogil=True)
def _point_distance(x: float, y: float, vertices: np.ndarray) -> tuple[float, int]:
    """(signed distance mm, positive inside; nearest edge) of one point (`signed_distance`)."""
    n = len(vertices)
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
    return (d if inside else -d), arg


@numba.njit(cache=True, nogil=True)
def signed_distance(points: np.ndarray, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(signed distance mm, positive inside; index of the nearest edge) of (M, 2) points to the
    closed outline (N, 2); edge i runs from vertex i to vertex i + 1. Inside by crossing number."""
    m = len(points)
    sd = np.empty(m)
    nearest = np.empty(m, dtype=np.int64)
    for p in range(m):
        sd[p], nearest[p] = _point_distance(points[p, 0], points[p, 1], vertices)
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


def render_parts(
    rays: PixelRays, vertices: np.ndarray, height_mm: float, *, ramp_mm: float
) -> np.ndarray:
    """(4, P) per pixel, summed over its sub-rays for unit reflectivities: the plate's and the
    object's (top and walls) amplitude A_plate, A_object and amplitude-weighted depth W_plate,
    W_object. `compose` makes depth and amplitude of them; they also give the derivatives in
    the reflectivities."""
    return _render_parts(rays.eye_mm, rays.dirs, rays.norm, rays.plate_z_mm,
                         np.ascontiguousarray(vertices), height_mm, ramp_mm)  # fmt: skip


def compose(parts: np.ndarray, scene: SceneParameters, subrays: int) -> tuple[np.ndarray, ...]:
    """(depth mm, amplitude) of pixels from their `render_parts` (`subrays` sub-rays each)."""
    a_plate, a_object, w_plate, w_object = parts
    total = scene.plate_reflectivity * a_plate + scene.object_reflectivity * a_object
    weighted = scene.plate_reflectivity * w_plate + scene.object_reflectivity * w_object
    return weighted / np.maximum(total, 1e-12) + scene.bias_mm, total / subrays


@numba.njit(cache=True, nogil=True)
def _render_parts(eye, dirs, norm, plate_z, vertices, height, ramp):
    """`render_parts`, one sub-ray at a time: the sub-ray's coverage of top, wall and plate
    (ramps of its top and plate points' signed distances), their amplitudes and depths."""
    n_pix, n_sub = norm.shape
    n = len(vertices)
    out = np.zeros((4, n_pix))
    for p in range(n_pix):
        for r in range(n_sub):
            dx, dy, dz = dirs[p, r, 0], dirs[p, r, 1], dirs[p, r, 2]
            q = norm[p, r]
            t_plate = (plate_z - eye[2]) / dz
            t_top = (plate_z + height - eye[2]) / dz
            sd_top, _ = _point_distance(eye[0] + t_top * dx, eye[1] + t_top * dy, vertices)
            sd_low, edge = _point_distance(eye[0] + t_plate * dx, eye[1] + t_plate * dy,
                                           vertices)  # fmt: skip
            c_top = min(max(0.5 + sd_top / ramp, 0.0), 1.0)
            c_low = min(max(0.5 + sd_low / ramp, 0.0), 1.0)
            on_wall = (1.0 - c_top) * c_low
            on_plate = (1.0 - c_top) * (1.0 - c_low)
            # a wall hit lies between the top and plate points, where the ray crosses the outline
            out_top, in_low = max(-sd_top, 0.0), max(sd_low, 0.0)
            s = out_top / max(out_top + in_low, 1e-9) if out_top + in_low > 1e-9 else 0.5
            t_wall = t_top + s * (t_plate - t_top)
            cos_flat = -dz / q
            ex = vertices[(edge + 1) % n, 0] - vertices[edge, 0]
            ey = vertices[(edge + 1) % n, 1] - vertices[edge, 1]
            length = max(np.sqrt(ex * ex + ey * ey), 1e-9)
            cos_wall = abs(ey * dx - ex * dy) / (length * q)
            g = q**-4 * (REFERENCE_DISTANCE_MM / q) ** 2  # amplitude_factor without t and cos
            a_plate = cos_flat * g / t_plate**2 * on_plate
            a_top = cos_flat * g / t_top**2 * c_top
            a_wall = cos_wall * g / t_wall**2 * on_wall
            out[0, p] += a_plate
            out[1, p] += a_top + a_wall
            out[2, p] += a_plate * t_plate
            out[3, p] += a_top * t_top + a_wall * t_wall
    return out
