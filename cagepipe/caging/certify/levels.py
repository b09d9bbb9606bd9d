"""The boxes of one refinement level and the statuses a box can have."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cagepipe.caging.cspace import Grid

WALL, UNCERTAIN, FREE = 0, 1, 2
"""Box statuses: every configuration collides, undecided at this level, none collides."""


@dataclass(frozen=True, eq=False)
class Level:
    """The boxes of one refinement level.

    Attributes
    ----------
    level : int
    cell_mm : float
        Box side c_ℓ (mm).
    dtheta_rad : float
        θ box Δθ_ℓ (rad).
    ntheta : int
        θ boxes in a turn.
    extent_mm : float
        Grid half-width L (box i starts at -L + i·c_ℓ).
    theta0_rad : float
        Start of θ box 0 (-Δθ₀/2).
    """

    level: int
    cell_mm: float
    dtheta_rad: float
    ntheta: int
    extent_mm: float
    theta0_rad: float

    @classmethod
    def of(cls, grid: Grid, level: int) -> Level:
        """Level ℓ of `grid`."""
        n = 2**level
        return cls(
            level,
            grid.cell_mm / n,
            grid.dtheta_rad / n,
            grid.ntheta * n,
            grid.extent_mm,
            -grid.dtheta_rad / 2,
        )

    def margins_mm(self, offsets_mm: np.ndarray) -> np.ndarray:
        """(K,) ρ_k = (c_ℓ/2)·√2 + 2|f_k|·sin(Δθ_ℓ/4): how far finger k (offset f_k, (K, 2))
        moves over a box from where the box centre puts it (mm)."""
        radius = np.hypot(*np.asarray(offsets_mm).T)
        return self.cell_mm / np.sqrt(2) + 2 * radius * np.sin(self.dtheta_rad / 4)

    @property
    def box_volume_mm2_rad(self) -> float:
        """c_ℓ²·Δθ_ℓ."""
        return self.cell_mm**2 * self.dtheta_rad

    def box_of(self, q: np.ndarray) -> tuple[int, int, int]:
        """(t, i, j) of the box holding configuration q = (x_mm, y_mm, θ_rad)."""
        i = int(np.floor((q[0] + self.extent_mm) / self.cell_mm))
        j = int(np.floor((q[1] + self.extent_mm) / self.cell_mm))
        t = int(np.floor((q[2] - self.theta0_rad) / self.dtheta_rad)) % self.ntheta
        return t, i, j

    def centres(self, t: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """(N, 3) centre configurations of boxes (t, i, j)."""
        return np.stack(
            [
                -self.extent_mm + (np.asarray(i) + 0.5) * self.cell_mm,
                -self.extent_mm + (np.asarray(j) + 0.5) * self.cell_mm,
                self.theta0_rad + (np.asarray(t) + 0.5) * self.dtheta_rad,
            ],
            axis=-1,
        )
