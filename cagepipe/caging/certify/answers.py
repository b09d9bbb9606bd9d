"""The certifier's answers and schedule: proofs, Refinement, Region, Certificate."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cagepipe.caging.certify.levels import Level
from cagepipe.caging.cspace import Grid
from cagepipe.caging.escape import EscapePath
from cagepipe.errors import CagepipeError

if TYPE_CHECKING:
    from cagepipe.caging.certify.partition import Partition

CAGE = "cage"
ESCAPE = "escape"
MARGINAL = "marginal"
UNDECIDED = "undecided"

# c of a δ-complete certification: a marginal answer proves an escape for fingers thinner by
# at most c·δ. The floor is the first level whose finger margins are ρ ≤ (c - 1)·δ/2, on exact
# distances. A floor box that is no wall for fingers thinner by δ has a centre gap above
# -δ - ρ, so every configuration in it has a gap above -δ - 2ρ ≥ -c·δ. A leak through floor
# boxes is then an escape for fingers thinner by c·δ. The search ends at the floor with a
# cage, an exact escape or that proof, and c = 2 keeps the floor at ρ ≤ δ/2.
MARGINAL_FACTOR = 2.0

METHODS = ("boxes", "slabs")
"""The certifier's methods (`Refinement.method`)."""

SLAB_DELTA_MM = 0.05
"""The slab method's tolerance when `Refinement.delta_mm` is None (mm)."""


class CertifyError(CagepipeError, ValueError):
    """A certification request is invalid (bad schedule, colliding start configuration)."""


@dataclass(frozen=True)
class Refinement:
    """Schedule of the certifier's grids.

    Attributes
    ----------
    start_level : int
        First level ℓ (box size c₀/2^ℓ, Δθ₀/2^ℓ of the coarse grid); 0 is the coarse grid.
    floor_cell_mm, floor_dtheta_deg : float
        No level finer than both floors is used (the floor is reported when undecided).
    max_boxes : int
        Boxes a single search may visit before the answer counts as undecided.
    leak_reach : int
        Boxes around a leak's path that are split with it (larger: fewer, costlier rounds).
    max_rounds : int
        Leak refinement rounds (search, split along the leaks, search again) before the
        answer counts as undecided at the level reached; from the fifth round on, a round
        splits up to 2^(round - 5) leaks (at most 64).
    escape_chains : int
        Chains of boxes tried for an exact escape once the leak runs through finest-level
        boxes (a chain's boxes where no free configuration is found are left out of the
        next one's search).
    polish_levels, polish_boxes : int
        A proven cage's component is then refined up to `polish_levels` more times while
        it has fewer than `polish_boxes` boxes (more certainly-free volume, larger margins).
    delta_mm : float or None
        Tolerance δ of a δ-complete certification (mm, ≥ 0.01): a cage is proven for every
        finger thinner by δ (walls are boxes where those fingers collide), and the floor
        follows from δ (`MARGINAL_FACTOR`; the two floors above are not used). A leak through
        floor boxes with no exact escape is then MARGINAL. None: no tolerance; the answer is
        UNDECIDED when the floors are reached. Either way the box budgets and `max_rounds`
        may still stop a search early: UNDECIDED (with δ, MARGINAL when an exact path for
        fingers thinner by c·δ runs through one of the last leaks).
    method : str
        "boxes": this schedule's grids (`rounds.certify`); "slabs": the θ-slab decision
        (`slabs.certify_slabs`, to `delta_mm`, `SLAB_DELTA_MM` when None): cage, escape or
        marginal, never undecided, without the proven region (no margins).
    """

    start_level: int = 0
    floor_cell_mm: float = 0.1
    floor_dtheta_deg: float = 0.25
    max_boxes: int = 2_000_000
    polish_levels: int = 2
    polish_boxes: int = 200_000
    leak_reach: int = 3
    max_rounds: int = 16
    escape_chains: int = 64
    delta_mm: float | None = None
    method: str = "boxes"

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise CertifyError(f"certify method must be one of {METHODS}, got {self.method!r}")
        if int(self.start_level) != self.start_level or self.start_level < 0:
            raise CertifyError(f"start_level must be an integer >= 0, got {self.start_level}")
        for name in ("floor_cell_mm", "floor_dtheta_deg"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise CertifyError(f"{name} must be > 0, got {value}")
        if self.max_boxes < 1000:
            raise CertifyError(f"max_boxes must be >= 1000, got {self.max_boxes}")
        if self.delta_mm is not None and not (np.isfinite(self.delta_mm) and self.delta_mm >= 0.01):
            raise CertifyError(f"delta_mm must be >= 0.01 mm (or None), got {self.delta_mm}")
        for name in ("max_rounds", "escape_chains"):
            value = getattr(self, name)
            if int(value) != value or value < 1:
                raise CertifyError(f"{name} must be an integer >= 1, got {value}")

    def levels(self, grid: Grid, offsets_mm: np.ndarray) -> list[int]:
        """Levels ℓ from start_level down to the floor: with δ, the first level whose finger
        margins (fingers at `offsets_mm`, (K, 2)) are ρ ≤ (MARGINAL_FACTOR - 1)·δ/2; else
        the last one not finer than both floors."""
        last = self.start_level
        if self.delta_mm is not None:
            most = (MARGINAL_FACTOR - 1) * self.delta_mm / 2
            while Level.of(grid, last).margins_mm(offsets_mm).max() > most:
                last += 1
            return list(range(self.start_level, last + 1))
        while (
            grid.cell_mm / 2 ** (last + 1) >= self.floor_cell_mm
            and np.degrees(grid.dtheta_rad) / 2 ** (last + 1) >= self.floor_dtheta_deg
        ):
            last += 1
        return list(range(self.start_level, last + 1))


@dataclass(frozen=True, eq=False)
class Region:
    """The proven cage's component: non-wall boxes of a mixed-resolution partition whose
    closures meet (26-connected), none far.

    Attributes
    ----------
    partition : Partition
        The levels and cached statuses the boxes come from.
    boxes : (B, 4) int64 ndarray
        (level, t, i, j) of every box of the component.
    free : (B,) bool ndarray
        Certainly-free boxes among them.
    """

    partition: Partition
    boxes: np.ndarray
    free: np.ndarray

    def classified_boxes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every box classified while proving the cage (any level, in the component or not).

        Returns
        -------
        lo, hi : (N, 3) float64 ndarray
            Box corners (x_mm, y_mm, θ_rad).
        status : (N,) int64 ndarray
            WALL, UNCERTAIN or FREE.
        """
        rows, status = self.partition.classified()
        lo, hi = self.partition.extents(rows)
        return lo, hi, status

    @property
    def volume_mm2_rad(self) -> float:
        """Certified free volume: the certainly-free boxes' c²·Δθ summed."""
        lv = self.boxes[self.free, 0]
        part = self.partition
        return float(np.sum(part.cell[lv] ** 2 * part.dth[lv]))


@dataclass(frozen=True, eq=False)
class Certificate:
    """The certifier's answer for one candidate configuration.

    Attributes
    ----------
    proof : str
        CAGE, ESCAPE, MARGINAL (with δ) or UNDECIDED.
    level : Level
        Level where it was decided (the floor level when undecided).
    region : Region or None
        The enclosed component (CAGE only; with δ, enclosed for fingers thinner by δ).
    escape : EscapePath or None
        The confirmed escape (ESCAPE only).
    elapsed_ms : float
    blocked_clearance_mm : float or None
        UNDECIDED only, when every way out at the floor crosses boxes in which the exact
        escape search found no free configuration: the largest clearance it found in them
        (mm, ≤ 0). Near 0, the cage (if it is one) is closed by an overlap about that small,
        beyond any practical floor.
    delta_mm : float or None
        The tolerance δ certified to (`Refinement.delta_mm`).
    marginal_gap_mm : float or None
        MARGINAL only: a lower bound (mm, in (-MARGINAL_FACTOR·δ, 0)) on the true fingers'
        gap along an escape through the leak's floor boxes; fingers thinner by its magnitude
        escape, so the cage, if it is one, is closed by an overlap below it. When the rounds
        ran out first: the narrowest true-finger gap met along an exact path of fingers
        thinner by c·δ (in (-c·δ, 0]; the path is proven for those fingers).
    """

    proof: str
    level: Level
    region: Region | None
    escape: EscapePath | None
    elapsed_ms: float
    blocked_clearance_mm: float | None = None
    delta_mm: float | None = None
    marginal_gap_mm: float | None = None

    @property
    def region_volume_mm2_rad(self) -> float:
        """Certified region volume (0 unless CAGE)."""
        return 0.0 if self.region is None else self.region.volume_mm2_rad

    def to_json(self) -> dict:
        """The fields `cagepipe cage --certify` adds to a verdict."""
        out = {
            "proof": self.proof,
            "certified_resolution_mm": self.level.cell_mm,
            "certified_resolution_deg": float(np.degrees(self.level.dtheta_rad)),
            "certified_region_volume_mm2_rad": self.region_volume_mm2_rad,
            "certify_ms": round(self.elapsed_ms, 3),
        }
        return {**out, **answer_fields(self.delta_mm, self.marginal_gap_mm, self.escape)}


def answer_fields(
    delta_mm: float | None, marginal_gap_mm: float | None, escape: EscapePath | None
) -> dict:
    """The tolerance, a marginal answer's gap and an escape's narrowest gap (and where) as
    `cage --certify` names them, those that are set."""
    out = {}
    if delta_mm is not None:
        out["certify_delta_mm"] = delta_mm
    if marginal_gap_mm is not None:
        out["marginal_gap_mm"] = marginal_gap_mm
    if escape is not None:
        out["escape_gap_mm"] = escape.narrowest_gap_mm
        out["escape_gap_at"] = [float(v) for v in escape.narrowest_at]
    return out
