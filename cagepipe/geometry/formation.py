"""Finger formations: rigid sets of pole fingers, the basic design's grid, the one-actuator hand.

Lengths in millimetres, angles in radians. A configuration q = (x, y, θ) puts finger k at
(x, y) + R(θ)·f_k, where f_k is the finger's offset in the formation frame.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from cagepipe.errors import FormationError

_SYMMETRY_TOL_MM = 1e-9


@dataclass(frozen=True, eq=False)
class Formation:
    """A rigid formation of circular fingers.

    Attributes
    ----------
    offsets_mm : (K, 2) float64 ndarray
        Finger centres in the formation frame, K >= 1.
    finger_radius_mm : float
        Radius r_f >= 0 of every finger (0: point fingers / thin poles).
    """

    offsets_mm: np.ndarray
    finger_radius_mm: float = 0.0

    def __post_init__(self) -> None:
        f = np.asarray(self.offsets_mm, dtype=np.float64)
        if f.ndim != 2 or f.shape[1] != 2 or len(f) < 1:
            raise FormationError(f"finger offsets must be a (K, 2) list, got shape {f.shape}")
        if not np.all(np.isfinite(f)):
            raise FormationError("finger offsets must be finite")
        r = float(self.finger_radius_mm)
        if not np.isfinite(r) or r < 0:
            raise FormationError(f"finger radius must be >= 0 mm, got {self.finger_radius_mm}")
        f.setflags(write=False)
        object.__setattr__(self, "offsets_mm", f)
        object.__setattr__(self, "finger_radius_mm", r)

    @property
    def reach_mm(self) -> float:
        """Largest distance from the formation centre to a finger centre."""
        return float(np.max(np.hypot(*self.offsets_mm.T)))

    @property
    def span_mm(self) -> float:
        """Largest distance between two finger centres (0 for one finger)."""
        f = self.offsets_mm
        return float(np.max(np.linalg.norm(f[:, None, :] - f[None, :, :], axis=-1)))

    def fingers_at(self, q: np.ndarray) -> np.ndarray:
        """Finger centres for configurations q (…, 3) = (x_mm, y_mm, θ_rad); returns (…, K, 2)."""
        q = np.asarray(q, dtype=np.float64)
        c, s = np.cos(q[..., 2]), np.sin(q[..., 2])
        fx, fy = self.offsets_mm[:, 0], self.offsets_mm[:, 1]
        x = q[..., 0, None] + c[..., None] * fx - s[..., None] * fy
        y = q[..., 1, None] + s[..., None] * fx + c[..., None] * fy
        return np.stack([x, y], axis=-1)

    def rotation_order(self) -> int:
        """Largest m in (4, 2, 1) such that rotating the finger set by 2π/m maps it to itself."""
        for m in (4, 2):
            a = 2 * np.pi / m
            rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
            turned = self.offsets_mm @ rot.T
            d = np.linalg.norm(turned[:, None, :] - self.offsets_mm[None, :, :], axis=-1)
            if np.all(d.min(axis=1) < _SYMMETRY_TOL_MM) and np.all(
                d.min(axis=0) < _SYMMETRY_TOL_MM
            ):
                return m
        return 1

    def describe(self) -> dict:
        """JSON-ready description."""
        return {"offsets_mm": self.offsets_mm.tolist(), "finger_radius_mm": self.finger_radius_mm}


def rectangle(width_mm: float, height_mm: float, finger_radius_mm: float = 0.0) -> Formation:
    """The basic design (Fig. 2): four fingers at (±w/2, ±h/2); w along x, h along y."""
    w, h = float(width_mm), float(height_mm)
    if not (np.isfinite(w) and w > 0):
        raise FormationError(f"formation width w must be > 0 mm, got {width_mm}")
    if not (np.isfinite(h) and h > 0):
        raise FormationError(f"formation height h must be > 0 mm, got {height_mm}")
    offsets = np.array([[w / 2, h / 2], [-w / 2, h / 2], [-w / 2, -h / 2], [w / 2, -h / 2]])
    return Formation(offsets, finger_radius_mm)


def basic_design_grid(
    widths_mm: tuple[float, ...] = (16, 32, 48, 64, 80),
    heights_mm: tuple[float, ...] = (10, 20, 30, 40),
) -> list[tuple[float, float]]:
    """The basic design's 4 × 5 (h rows × w columns) formations, as (w, h) pairs, row-major."""
    return [(float(w), float(h)) for h in heights_mm for w in widths_mm]


@dataclass(frozen=True)
class Hand:
    """The one-actuator hand of section V: h fixed along y, w actuated along x.

    Attributes
    ----------
    fixed_distance_mm : float
        Inter-finger distance h along y (30 mm: 3/8 of the 80 mm background circle).
    width_min_mm, width_max_mm : float
        Actuated inter-finger distance w along x, closed to open (10..80 mm).
    finger_radius_mm : float
        Pole radius (5 mm by default: an assumption, the paper does not give it).
    square : bool
        If true, the Fig. 1(d) hand instead: w = h, both driven by the one actuator.
    """

    fixed_distance_mm: float = 30.0
    width_min_mm: float = 10.0
    width_max_mm: float = 80.0
    finger_radius_mm: float = 5.0
    square: bool = False

    def __post_init__(self) -> None:
        if not 0 < self.width_min_mm < self.width_max_mm:
            raise FormationError(
                f"hand width range must satisfy 0 < min < max, got "
                f"{self.width_min_mm}..{self.width_max_mm} mm"
            )
        if self.fixed_distance_mm <= 0:
            raise FormationError(f"fixed distance must be > 0 mm, got {self.fixed_distance_mm}")
        if not self.finger_radius_mm >= 0:
            raise FormationError(f"finger_radius_mm must be >= 0 mm, got {self.finger_radius_mm}")

    def formation(self, width_mm: float) -> Formation:
        """The formation at open width w (mm)."""
        h = width_mm if self.square else self.fixed_distance_mm
        return rectangle(width_mm, h, self.finger_radius_mm)

    def widths(self, step_mm: float) -> np.ndarray:
        """Open widths from max down to min, `step_mm` apart (both ends included)."""
        n = int(np.floor((self.width_max_mm - self.width_min_mm) / step_mm + 1e-9))
        w = self.width_max_mm - step_mm * np.arange(n + 1)
        if w[-1] > self.width_min_mm + 1e-9:
            w = np.append(w, self.width_min_mm)
        return w

    def to_json(self) -> dict:
        """JSON-ready hand parameters (a plan's and a C-space map's ``hand``), lengths in mm."""
        return {
            "fixed_distance_mm": self.fixed_distance_mm,
            "finger_radius_mm": self.finger_radius_mm,
            "width_min_mm": self.width_min_mm,
            "width_max_mm": self.width_max_mm,
            "square": self.square,
        }

    @classmethod
    def from_json(cls, obj: object, *, source: str = "hand") -> Hand:
        """The hand of `to_json`'s dict; a missing field takes the default, an unknown one is an
        error naming `source` and the valid keys."""
        known = [f.name for f in fields(cls)]
        if not isinstance(obj, dict):
            raise FormationError(f"{source}: a hand is a JSON object, got {type(obj).__name__}")
        unknown = sorted(set(obj) - set(known))
        if unknown:
            raise FormationError(
                f"{source}: unknown hand key(s) {', '.join(unknown)}; valid: {', '.join(known)}"
            )
        try:
            values = {k: bool(v) if k == "square" else float(v) for k, v in obj.items()}
        except (TypeError, ValueError) as exc:
            raise FormationError(f"{source}: hand values must be numbers ({exc})") from None
        return cls(**values)
