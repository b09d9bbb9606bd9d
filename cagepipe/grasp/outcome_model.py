"""A fast geometric surrogate of the MuJoCo pick of the one-actuator hand.

For one outline and one pre-grasp (x_mm, y_mm, θ_rad, opening w_mm) it predicts:

- descent clear: every finger disc clears the outline at the pre-grasp (exact distance > 0,
  the check `physics.pick.run_pick` makes before simulating; a finger on the object is the
  LANDED failure);
- squeeze held: closing the hand moves the fingers along the formation's x axis (the fixed
  pair distance h stays on y). Relative to the object each finger disc travels along x, so
  its first contact with a static outline is exact whatever the object does in x; the
  object is predicted lifted and held when a finger on each side touches the outline and
  the hand has not closed below its minimum width by then (the object is wider than the
  closed hand, so the force limit squeezes it).

The model does not see the dynamics of the hold: an object gripped off its centre of mass
can pivot between two poles and slip, which the MuJoCo pick scores a failure. Measured
against the MuJoCo pick by benchmarks/outcome_model_agreement.py (no false drop); its false
"held" are mostly such slips, which the chance planner's MuJoCo check of its choice catches
(`grasp.physics_check`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely

from cagepipe.geometry.formation import Hand

SPACING_MM = 1.0
"""Arc-length spacing of the outline points the first contacts are found among."""


def _boundary(outline: shapely.Polygon) -> np.ndarray:
    return shapely.get_coordinates(shapely.segmentize(outline.exterior, SPACING_MM))[:-1]


def _first_contact(local: np.ndarray, y_f: float, x0: np.ndarray, side: float, r: float):
    """(C,) travel (mm) of the finger at (x0, y_f) moving towards the hand centre (side −1:
    from −x, +1: from +x) to its first touch of the outline; inf when it touches nothing.
    `local`: (C, M, 2) outline points in each pre-grasp's hand frame."""
    dy = local[..., 1] - y_f
    dx = np.sqrt(np.clip(r**2 - dy**2, 0.0, None))
    travel = np.where(np.abs(dy) < r, side * (x0[:, None] - local[..., 0]) - dx, np.inf)
    return np.where(travel >= -1e-9, travel, np.inf).min(axis=1)


def predict(
    outlines: Sequence[shapely.Polygon],
    hand: Hand,
    pregrasps: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(clear (C, K) bool, held (C, K) bool) of C pre-grasps on K outlines (module docstring).

    Parameters
    ----------
    outlines : sequence of K shapely.Polygon
        Table frame (mm).
    hand : Hand
        The one-actuator hand (not the square hand).
    pregrasps : (C, 4) float64 ndarray
        (x_mm, y_mm, θ_rad, opening_mm), table frame.
    """
    g = np.atleast_2d(np.asarray(pregrasps, dtype=np.float64))
    c, s = np.cos(g[:, 2]), np.sin(g[:, 2])
    r, half_h = hand.finger_radius_mm, hand.fixed_distance_mm / 2
    fingers = [(sx, sy) for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)]
    centres = np.stack(
        [
            np.c_[g[:, 0] + c * sx * g[:, 3] / 2 - s * sy * half_h,
                  g[:, 1] + s * sx * g[:, 3] / 2 + c * sy * half_h]
            for sx, sy in fingers
        ],
        axis=1,
    )  # fmt: skip
    pts = shapely.points(centres.reshape(-1, 2))
    clear = np.zeros((len(g), len(outlines)), bool)
    held = np.zeros_like(clear)
    for k, outline in enumerate(outlines):
        gap = shapely.distance(outline, pts).reshape(len(g), 4).min(axis=1) - r
        clear[:, k] = gap > 0
        rel = _boundary(outline)[None, :, :] - g[:, None, :2]
        local = np.stack(
            [c[:, None] * rel[..., 0] + s[:, None] * rel[..., 1],
             -s[:, None] * rel[..., 0] + c[:, None] * rel[..., 1]], axis=-1
        )  # fmt: skip
        travel = {
            side: np.minimum(
                *(_first_contact(local, sy * half_h, side * g[:, 3] / 2, side, r)
                  for sy in (-1.0, 1.0))
            )
            for side in (-1.0, 1.0)
        }  # fmt: skip
        closed = g[:, 3] - travel[-1.0] - travel[1.0]
        held[:, k] = clear[:, k] & np.isfinite(closed) & (closed >= hand.width_min_mm)
    return clear, held
