"""Model-based outline refinement: the outline's vertices (and the object's height, the range
bias, the reflectivities) fitted so that the SR4000 forward model (`sensor_model`) explains the
frames' mean depth and amplitude of the pixels near the outline.

1. Observation: per pixel, the mean camera depth of the frames (valid pixels only: the
   confidence cut leaves no depth) and the mean amplitude, with their standard errors (a
   floor stands for the range and amplitude quantisation). Depth carries no lateral noise.
2. Vertices where the data bend: the observed coverage of each pixel (where its mean depth
   lies between the plate and the top) has a sub-pixel half level, traced in the image and
   projected on the top plane; starting from the initial polygon, the contour's point farthest
   from the outline is inserted while it lies more than `INSERT_MM` away (thin parts the
   data show are kept).
3. Robust least squares (scipy `least_squares`, trust region, soft-L1 loss at `LOSS_SCALE`
   standard errors; forward-difference Jacobian over only the pixels a vertex's edges reach,
   exact for the bias, reflectivities and prior), from wide to narrow coverage ramps; then
   every vertex within two standard errors of its neighbours' chord is removed and refitted.
4. The covariance of the parameters is s² (JᵀJ)⁻¹ (s² the reduced χ² of the loss, J the
   loss-weighted Jacobian scipy returns); its 2 × 2 blocks are the vertices' covariances
   (mm², base frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import contourpy
import cv2
import numpy as np
import shapely
from scipy.optimize import least_squares
from scipy.sparse import csr_matrix

from cagepipe.errors import CagepipeError
from cagepipe.sensing.outline_accuracy import iou
from cagepipe.sensing.outline_error import vertex_covariance_mm2, vertex_normals
from cagepipe.sensing.sensor_model import (
    PixelRays,
    SceneParameters,
    compose,
    render_parts,
    signed_distance,
)
from cagepipe.sensing.sr4000 import RANGE_STEP_MM, Capture

INSERT_MM = 1.0
"""The observed contour's largest distance from the outline before a vertex is inserted."""
REMOVE_MM = 0.2
"""A fitted vertex closer than this (or two standard errors) to its neighbours' chord goes."""
MIN_EDGE_MM = 1.0
"""Vertices closer than this are merged (the initial polygon's and the inserted ones)."""
PRIOR_MM = 5.0
"""Standard deviation of a weak prior tying each vertex to its start (makes the tangential
position of a vertex on a straight edge well-defined)."""
CORNER_EDGE_PIXELS = 1.5
"""A fitted edge shorter than this many footprints between longer ones is a cut corner."""
MIN_IOU_WITH_INITIAL = 0.75
"""A fitted outline overlapping the start (initial outline with the inserted vertices) less
than this is a failed fit."""
BAND_PIXELS = 2.0
"""Pixels whose centre lies within this many footprints of the outline enter the fit."""
DEPTH_FLOOR_MM = RANGE_STEP_MM / np.sqrt(12.0)
AMPLITUDE_FLOOR = 2e-3
_STEP = np.sqrt(np.finfo(float).eps)
"""Relative forward-difference step of the Jacobian (scipy's '2-point' step)."""
LOSS_SCALE = 8.0
"""Standard errors beyond which the fit's soft-L1 loss turns linear (badly rendered walls,
heavy-tailed noise). Held out (captures 1-3, `benchmarks/perception_refinement.py`), 1x:
median Hausdorff 2.75 → 2.19 mm; point sensor p95 ~2.6 → 1.6 mm; 0x p95 0.60 → 0.65 mm."""
RAMPS = (2.0, 1.0)
"""Coverage ramp widths of the fit's stages, in sub-pixel footprints."""


class RefinementError(CagepipeError):
    """The fit did not give an outline (the reason is the message); perception falls back."""


@dataclass(frozen=True, eq=False)
class RefinedOutline:
    """The fitted outline and its uncertainty.

    Attributes
    ----------
    vertices_mm : (N, 2) float64 ndarray
        Counter-clockwise outline of the top face in the base (table) frame.
    covariance_mm2 : (N, 2, 2) float64 ndarray
        Each vertex's covariance, base frame.
    scene : SceneParameters
        Fitted height, range bias and reflectivities.
    reduced_chi2 : float
        Residual sum of squares per degree of freedom (1 when the model explains the data).
    n_pixels : int
        Pixels in the fit.
    n_evaluations : int
        Forward-model evaluations (of all pixels, or in the Jacobian of those one vertex reaches).
    depth_sigma_mm : float
        Median standard error of the fit's pixels' mean depth (noise / √frames, with the floor).
    """

    vertices_mm: np.ndarray
    covariance_mm2: np.ndarray
    scene: SceneParameters
    reduced_chi2: float
    n_pixels: int
    n_evaluations: int
    depth_sigma_mm: float


@dataclass(frozen=True, eq=False)
class _Observation:
    pixels: np.ndarray  # (P, 2) rows, columns
    depth_mm: np.ndarray  # (P,) NaN where no frame has a depth
    depth_sigma_mm: np.ndarray
    amplitude: np.ndarray
    amplitude_sigma: np.ndarray


def _frame_means(values: np.ndarray, floor: float) -> tuple[np.ndarray, np.ndarray]:
    """Mean over frames (axis 0) of finite values and its standard error (NaN with < 2)."""
    ok = np.isfinite(values)
    n = ok.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(ok, values, 0.0).sum(axis=0) / n
        var = np.where(ok, (values - mean) ** 2, 0.0).sum(axis=0) / np.maximum(n - 1, 1)
    sigma = np.sqrt(var / np.maximum(n, 1) + floor**2)
    half = n >= max(2, values.shape[0] // 2)
    return np.where(half, mean, np.nan), sigma


def _ccw(vertices: np.ndarray) -> np.ndarray:
    x, y = vertices.T
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return vertices if area > 0 else vertices[::-1].copy()


def _merge_close(vertices: np.ndarray) -> np.ndarray:
    keep = [vertices[0]]
    for v in vertices[1:]:
        if np.linalg.norm(v - keep[-1]) >= MIN_EDGE_MM:
            keep.append(v)
    if len(keep) > 3 and np.linalg.norm(keep[0] - keep[-1]) < MIN_EDGE_MM:
        keep.pop()
    return np.array(keep)


def _insert_from_contour(vertices: np.ndarray, contour: np.ndarray) -> np.ndarray:
    """Insert the contour point farthest from the outline while it is farther than INSERT_MM."""
    vertices = vertices.copy()
    for _ in range(4 * len(contour)):
        sd, edge = signed_distance(contour, vertices)
        far = int(np.argmax(np.abs(sd)))
        if abs(sd[far]) <= INSERT_MM or len(vertices) >= 400:
            break
        vertices = np.insert(vertices, edge[far] + 1, contour[far], axis=0)
    return vertices


class _Problem:
    """The least-squares problem of one vertex count."""

    def __init__(self, rays: PixelRays, obs: _Observation, v0: np.ndarray, side_mm: float):
        self.rays, self.obs, self.v0, self.side = rays, obs, v0, side_mm
        self.n = len(v0)
        self.normals = vertex_normals(v0)
        self.depth_ok = np.isfinite(obs.depth_mm)
        self.amp_ok = np.isfinite(obs.amplitude)
        self.ramp = side_mm
        self.evaluations = 0
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # (x, residuals)
        self._near: list[np.ndarray] = []  # per vertex: the pixels its edges reach

    def unpack(self, x: np.ndarray) -> tuple[np.ndarray, SceneParameters]:
        """(vertices (N, 2) mm: each moved along its normal by x[i], scene)."""
        v = self.v0 + x[: self.n, None] * self.normals
        return v, SceneParameters(*x[self.n :])

    def _pixel_residuals(self, x: np.ndarray, pixels: np.ndarray | None = None):
        """(depth, amplitude) residuals of `pixels` (indices; all when None), NaN where the
        observation has none, and the pixels' `render_parts`."""
        v, scene = self.unpack(x)
        self.evaluations += 1
        rays = self.rays if pixels is None else self.rays.subset(pixels)
        parts = render_parts(rays, v, scene.height_mm, ramp_mm=self.ramp)
        depth, amp = compose(parts, scene, rays.norm.shape[1])
        o = self.obs
        sel = slice(None) if pixels is None else pixels
        rz = (depth - o.depth_mm[sel]) / o.depth_sigma_mm[sel]
        return rz, (amp - o.amplitude[sel]) / o.amplitude_sigma[sel], parts

    def residuals(self, x: np.ndarray) -> np.ndarray:
        rz, ra, parts = self._pixel_residuals(x)
        out = np.concatenate([rz[self.depth_ok], ra[self.amp_ok], x[: self.n] / PRIOR_MM])
        self._last = (x.copy(), out, parts)
        return out

    def jacobian(self, x: np.ndarray) -> csr_matrix:
        """Forward differences for each vertex, over the pixels its two edges reach, and for
        the height; the range bias, the reflectivities and the prior exactly."""
        if self._last is None or not np.array_equal(self._last[0], x):
            self.residuals(x)
        _, f0, parts = self._last
        n_z, n_a = int(self.depth_ok.sum()), int(self.amp_ok.sum())
        row_z = np.cumsum(self.depth_ok) - 1
        row_a = n_z + np.cumsum(self.amp_ok) - 1
        rows, cols, vals = [], [], []

        def add(j: int, pixels: np.ndarray, dz: np.ndarray, da: np.ndarray) -> None:
            """Column j: d(depth residual), d(amplitude residual) of `pixels`."""
            for ok, d, row in ((self.depth_ok, dz, row_z), (self.amp_ok, da, row_a)):
                keep = ok[pixels]
                rows.append(row[pixels[keep]])
                cols.append(np.full(int(keep.sum()), j))
                vals.append(d[keep])

        everything = np.arange(len(self.depth_ok))
        for j in range(self.n + 1):  # the vertices, then the height
            pixels = self._near[j] if j < self.n else everything
            h = _STEP * max(1.0, abs(x[j]))
            x1 = x.copy()
            x1[j] += h
            h = x1[j] - x[j]
            rz, ra, _ = self._pixel_residuals(x1, None if j == self.n else pixels)
            add(j, pixels, (rz - self._f_depth(f0, pixels, row_z)) / h,
                (ra - self._f_amp(f0, pixels, row_a)) / h)  # fmt: skip
        # range bias and reflectivities: depth = (ρp Wp + ρo Wo) / T + bias, T = ρp Ap + ρo Ao
        o, (_, scene) = self.obs, self.unpack(x)
        a_plate, a_object, w_plate, w_object = parts
        total = np.maximum(scene.plate_reflectivity * a_plate
                           + scene.object_reflectivity * a_object, 1e-12)  # fmt: skip
        mean_depth = (scene.plate_reflectivity * w_plate
                      + scene.object_reflectivity * w_object) / total  # fmt: skip
        subrays = self.rays.norm.shape[1]
        add(self.n + 1, everything, 1.0 / o.depth_sigma_mm, np.zeros(len(everything)))
        for j, a, w in ((self.n + 2, a_plate, w_plate), (self.n + 3, a_object, w_object)):
            add(j, everything, (w - a * mean_depth) / total / o.depth_sigma_mm,
                a / subrays / o.amplitude_sigma)  # fmt: skip
        prior = np.arange(self.n)
        rows.append(n_z + n_a + prior)
        cols.append(prior)
        vals.append(np.full(self.n, 1.0 / PRIOR_MM))
        return csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(n_z + n_a + self.n, self.n + 4),
        )

    def _f_depth(self, f0: np.ndarray, pixels: np.ndarray, row_z: np.ndarray) -> np.ndarray:
        """The base depth residuals of `pixels` (NaN where none)."""
        return np.where(self.depth_ok[pixels], f0[np.maximum(row_z[pixels], 0)], np.nan)

    def _f_amp(self, f0: np.ndarray, pixels: np.ndarray, row_a: np.ndarray) -> np.ndarray:
        """The base amplitude residuals of `pixels` (NaN where none)."""
        return np.where(self.amp_ok[pixels], f0[np.maximum(row_a[pixels], 0)], np.nan)

    def reach(self, v: np.ndarray, height_mm: float) -> list[np.ndarray]:
        """Per vertex, the pixels near its two edges (the only ones it moves)."""
        _, p_top = self.rays.plane_points(self.rays.plate_z_mm + height_mm)
        _, p_low = self.rays.plane_points(self.rays.plate_z_mm)
        reach = 2.0 * self.ramp + 1.5 * self.side
        near = np.zeros((len(self.obs.pixels), self.n), dtype=bool)
        a, b = v, np.roll(v, -1, axis=0)
        for pts in (p_top, p_low):
            centre = pts.mean(axis=1)
            e = b - a
            w = centre[:, None, :] - a[None]
            t = np.clip(np.sum(w * e, -1) / np.sum(e * e, -1), 0, 1)
            d = np.linalg.norm(w - t[..., None] * e, axis=-1)
            near |= d < reach
        touches = near | np.roll(near, 1, axis=1)  # vertex j: edges j − 1 and j
        return [np.flatnonzero(touches[:, j]) for j in range(self.n)]

    def fit(self, x0: np.ndarray, ramp_mm: float, max_nfev: int):
        self.ramp = ramp_mm
        v, scene = self.unpack(x0)
        self._near = self.reach(v, scene.height_mm)
        self._last = None
        return least_squares(
            self.residuals,
            x0,
            jac=self.jacobian,
            method="trf",
            x_scale="jac",
            loss="soft_l1",
            f_scale=LOSS_SCALE,
            max_nfev=max_nfev,
            xtol=1e-6,
            ftol=1e-6,
        )


def _observation(capture: Capture, frame_indices: list[int], keep: np.ndarray):
    """(the `keep` pixels' observation, the whole image's mean depth (H, W) in mm)."""
    z = np.stack([capture.frames[i].xyz_mm[..., 2] for i in frame_indices]).astype(np.float64)
    a = np.stack([capture.frames[i].intensity for i in frame_indices]).astype(np.float64)
    depth, depth_sigma = _frame_means(z, DEPTH_FLOOR_MM)
    amp, amp_sigma = _frame_means(a, AMPLITUDE_FLOOR)
    pixels = np.argwhere(keep)
    r, c = pixels.T
    return _Observation(pixels, depth[r, c], depth_sigma[r, c], amp[r, c], amp_sigma[r, c]), depth


def _coverage_contour(
    capture: Capture, depth: np.ndarray, scene: SceneParameters, plate_z_mm: float
) -> np.ndarray:
    """The half level of the observed coverage (mean depth between plate and top), traced in
    the image and projected on the top plane: (M, 2) base-frame points of its longest line."""
    h, w = depth.shape
    grid = np.argwhere(np.ones((h, w), dtype=bool))
    rays = PixelRays.of(capture.camera, capture.T_base_camera, grid, plate_z_mm=plate_z_mm,
                        subrays=1)  # fmt: skip
    t_plate, _ = rays.plane_points(plate_z_mm)
    t_top, _ = rays.plane_points(plate_z_mm + scene.height_mm)
    plate = t_plate.reshape(h, w) + scene.bias_mm
    top = t_top.reshape(h, w) + scene.bias_mm
    coverage = np.nan_to_num((plate - depth) / (plate - top), nan=0.0)
    lines = contourpy.contour_generator(z=coverage).lines(0.5)
    if not lines:
        raise RefinementError("the observed coverage has no half level")
    line = max(lines, key=len)  # (x = column, y = row)
    cam, T = capture.camera, capture.T_base_camera
    ray = np.c_[(line[:, 0] - cam.cx) / cam.fx, (line[:, 1] - cam.cy) / cam.fy, np.ones(len(line))]
    dirs = ray @ T[:3, :3].T
    t = (plate_z_mm + scene.height_mm - T[2, 3]) / dirs[:, 2]
    return T[:2, 3] + t[:, None] * dirs[:, :2]


def _initial_scene(rays: PixelRays, obs: _Observation, polygon, height_mm: float):
    t_plate, p_plate = rays.plane_points(rays.plate_z_mm)
    t_top, p_top = rays.plane_points(rays.plate_z_mm + height_mm)
    sd_low, _ = signed_distance(p_plate.mean(axis=1), polygon)
    sd_top, _ = signed_distance(p_top.mean(axis=1), polygon)
    margin = 3.0
    plate = (sd_low < -margin) & (sd_top < -margin) & np.isfinite(obs.depth_mm)
    top = (sd_top > margin) & (sd_low > margin) & np.isfinite(obs.depth_mm)
    if plate.sum() < 5:
        raise RefinementError(f"only {int(plate.sum())} plate pixels around the outline")
    t_centre = t_plate.mean(axis=1)
    bias = float(np.median(obs.depth_mm[plate] - t_centre[plate]))
    cos = -rays.dirs[..., 2] / rays.norm
    g_plate = rays.amplitude_factor(t_plate, cos).mean(axis=1)
    g_top = rays.amplitude_factor(t_top, cos).mean(axis=1)
    rho_p = float(np.nanmedian(obs.amplitude[plate] / g_plate[plate]))
    rho_o = float(np.nanmedian(obs.amplitude[top] / g_top[top])) if top.sum() >= 3 else rho_p
    rho_p = rho_p if np.isfinite(rho_p) else 1.0
    rho_o = rho_o if np.isfinite(rho_o) else rho_p
    return SceneParameters(height_mm, bias, rho_p, rho_o)


def _removable(v: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """Vertices within two standard errors (at least REMOVE_MM) of their neighbours' chord."""
    prev, nxt = np.roll(v, 1, axis=0), np.roll(v, -1, axis=0)
    chord = nxt - prev
    length = np.maximum(np.linalg.norm(chord, axis=1), 1e-9)
    normal = np.c_[-chord[:, 1], chord[:, 0]] / length[:, None]
    off = np.abs(np.sum((v - prev) * normal, axis=1))
    sigma = np.sqrt(np.einsum("ni,nij,nj->n", normal, cov, normal))
    out = off < np.maximum(2.0 * sigma, REMOVE_MM)
    out &= ~np.roll(out, 1)  # never two neighbours at once
    return out


def _sharpened(v: np.ndarray, short_mm: float) -> np.ndarray:
    """Each edge shorter than `short_mm` between two longer ones (a corner the initial
    outline cut) replaced by the vertex where its neighbours' lines meet, when that lies
    within the edge's length of its midpoint."""
    out = [p for p in v]
    k = 0
    while k < len(out) and len(out) > 3:
        n = len(out)
        a, b, c, d = (out[(k + i) % n] for i in range(-1, 3))
        edge = float(np.linalg.norm(c - b))
        u, w = b - a, d - c
        cross = u[0] * w[1] - u[1] * w[0]
        longer = min(np.linalg.norm(u), np.linalg.norm(w)) > 1.5 * edge
        if edge < short_mm and longer and abs(cross) > 0.2 * np.linalg.norm(u) * np.linalg.norm(w):
            s = ((c - a)[0] * w[1] - (c - a)[1] * w[0]) / cross
            x = a + s * u
            if np.linalg.norm(x - 0.5 * (b + c)) < edge:
                out[k % n] = x
                del out[(k + 1) % n]
                continue
        k += 1
    return np.array(out)


def _unfolded(v: np.ndarray) -> np.ndarray | None:
    """The largest simple piece of a self-intersecting outline (its small loops cut off), as
    counter-clockwise vertices; None when none has three vertices."""
    fixed = shapely.make_valid(shapely.Polygon(v))
    pieces = [g for g in getattr(fixed, "geoms", [fixed]) if g.geom_type == "Polygon"]
    if not pieces:
        return None
    ring = np.asarray(max(pieces, key=lambda g: g.area).exterior.coords)[:-1]
    ring = _merge_close(ring)
    return _ccw(ring) if len(ring) >= 3 else None


def _fit_rounds(rays, obs, v, scene, side_mm: float, sub_mm: float, max_nfev: int):
    """Fit from `v` (wide to narrow ramps), drop the vertices the fit does not need, refit:
    (vertices, scene, last least-squares result, covariance, evaluations)."""
    evaluations = 0
    for round_ in range(2):
        problem = _Problem(rays, obs, v, side_mm)
        x = np.r_[np.zeros(len(v)), scene.height_mm, scene.bias_mm, scene.plate_reflectivity,
                  scene.object_reflectivity]  # fmt: skip
        for ramp in RAMPS if round_ == 0 else RAMPS[-1:]:
            res = problem.fit(x, ramp * sub_mm, max_nfev)
            x = res.x
        evaluations += problem.evaluations
        v, scene = problem.unpack(x)
        cov = vertex_covariance_mm2(res, problem.normals)
        drop = _removable(v, cov)
        if round_ == 1:
            break
        if len(v) - drop.sum() >= 3:
            v = v[~drop]
        v = _sharpened(v, CORNER_EDGE_PIXELS * side_mm)
    return v, scene, res, cov, evaluations


def refine_outline(
    capture: Capture,
    frame_indices: list[int],
    target_pixels: np.ndarray,
    initial_mm: np.ndarray,
    height_mm: float,
    *,
    pixel_side_mm: float,
    plate_z_mm: float = 0.0,
    max_nfev: int = 12,
) -> RefinedOutline:
    """Fit the outline (module docstring) from `initial_mm` (N, 2), base frame.

    Parameters
    ----------
    frame_indices : list of int
        The capture's frames to use.
    target_pixels : (H, W) bool ndarray
        Pixels any frame assigned to the target (the fit's band grows around them).
    pixel_side_mm : float
        Side of a pixel's footprint on the target.

    Raises
    ------
    RefinementError
        Too few pixels, no coverage contour, or a fitted outline that is not simple.
    """
    cam, T = capture.camera, capture.T_base_camera
    grid = np.argwhere(np.ones((cam.height_px, cam.width_px), dtype=bool))
    centre = PixelRays.of(cam, T, grid, plate_z_mm=plate_z_mm, subrays=1)
    _, p_low = centre.plane_points(plate_z_mm)
    _, p_top = centre.plane_points(plate_z_mm + height_mm)
    v0 = _ccw(_merge_close(np.asarray(initial_mm, dtype=np.float64)))
    band = BAND_PIXELS * pixel_side_mm
    sd_low = signed_distance(p_low[:, 0], v0)[0].reshape(cam.height_px, cam.width_px)
    sd_top = signed_distance(p_top[:, 0], v0)[0].reshape(cam.height_px, cam.width_px)
    grown = cv2.dilate(target_pixels.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    near = (np.minimum(np.abs(sd_low), np.abs(sd_top)) < band) | grown
    keep = near & ~((sd_low > band) & (sd_top > band))
    keep[[0, -1], :] = keep[:, [0, -1]] = False
    obs, depth_image = _observation(capture, frame_indices, keep)
    if np.isfinite(obs.depth_mm).sum() < 20:
        raise RefinementError(f"{int(np.isfinite(obs.depth_mm).sum())} pixels with a depth")
    rays = PixelRays.of(cam, T, obs.pixels, plate_z_mm=plate_z_mm)
    scene = _initial_scene(rays, obs, v0, height_mm)
    contour = _coverage_contour(capture, depth_image, scene, plate_z_mm)
    sub = pixel_side_mm / rays.dirs.shape[1] ** 0.5
    inserted = _ccw(_merge_close(_insert_from_contour(v0, contour)))
    evaluations, reason = 0, ""
    unfolded = _unfolded(inserted)
    reference = shapely.Polygon(v0 if unfolded is None else unfolded)
    starts = [inserted, None, v0]  # None: the folded fit, unfolded; v0: the initial outline
    v = inserted
    for start in starts:
        if start is None:
            start = _unfolded(v)
            if start is None:
                continue
        v, s, res, cov, n_eval = _fit_rounds(rays, obs, start, scene, pixel_side_mm, sub, max_nfev)
        evaluations += n_eval
        # a vertex beyond the band has no pixel to hold it (it runs off as a needle): one or
        # two of them are dropped; more make a failed fit
        kept = shapely.distance(shapely.points(v), reference.exterior) <= band
        if 1 <= (~kept).sum() <= 2 and kept.sum() >= 3:
            v, cov = v[kept], cov[kept]
        geometry = shapely.Polygon(v)
        if not geometry.is_valid or geometry.area <= 0:
            reason = "the fitted outline is not a simple polygon"
        elif (overlap := iou(geometry, reference)) < MIN_IOU_WITH_INITIAL:
            reason = (f"the fitted outline left the data's half-level outline (IoU "
                      f"{overlap:.2f} < {MIN_IOU_WITH_INITIAL})")  # fmt: skip
        elif not np.all(np.isfinite(cov)):
            reason = "the fit's covariance is not finite"
        else:
            break
    else:
        raise RefinementError(reason)
    dof = max(len(res.fun) - len(res.x), 1)
    return RefinedOutline(v, cov, s, float(2 * res.cost / dof), len(obs.pixels), evaluations,
                          float(np.median(obs.depth_sigma_mm)))  # fmt: skip
