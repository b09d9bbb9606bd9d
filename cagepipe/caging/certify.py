"""Multi-resolution cage certification: proven cage, proven escape, or undecided at a floor.

The coarse caging test decides at box centres (plain rule: false cages through sub-box
passages) or with whole-box margins on one coarse grid (certified rule: true cages rejected).
The certifier decides one candidate configuration q0 of the formation (collision-free, in
the polygon's frame) on grids refined from the coarse one by halving the box size c and the
θ box Δθ, level by level, until the answer is proven or the floor is reached.

Boxes of level ℓ nest in the coarse grid's boxes: box (t, i, j) spans
x ∈ -L + [i, i+1]·c_ℓ, y ∈ -L + [j, j+1]·c_ℓ, θ ∈ -Δθ₀/2 + [t, t+1]·Δθ_ℓ (θ periodic).
Over a box, finger k's centre stays within ρ_k = (c_ℓ/2)·√2 + 2|f_k|·sin(Δθ_ℓ/4) of where
the box centre puts it. With g(p) = signed distance of p to the exact polygon minus r_f
(1-Lipschitz, negative where the finger disc at p overlaps the object):

- a box is a *wall* when g ≤ -ρ_k for some finger k (every configuration in it collides);
- a box is *certainly free* when g ≥ ρ_k for every finger (every configuration in it is free);
- otherwise it is *uncertain*.

Signed distances come from a 0.05 mm lattice filled with exact distances (segment distances
and crossing parity, float64) on first use and shared by the certifications of a polygon; its
error h/√2 is added to ρ. A box whose centre is farther than R_far = R_obj + reach + r_f + c_ℓ
from the polygon's centroid is *far*: every configuration in it, and on the ray outwards from
it, is free, so reaching a far box means reaching infinity.

At each level the certifier searches from q0's box, first through the fewest uncertain boxes,
then outermost first:

1. the 26-connected component of non-wall boxes (a continuous path can cross a box edge or
   corner). If it is exhausted without a far box, every collision-free path from q0 stays in
   it: **cage** proven; its certainly-free boxes give the certified region volume.
2. Otherwise the chain of boxes that reached the far box is turned into an exact path
   (`caging.escape.exact_chain`): a free configuration is sought in each uncertain box by
   maximising the exact clearance, and consecutive ones are joined by segments checked
   densely on the exact polygon (each step moves every finger by at most half the current
   clearance, so the continuous path is free):
   **escape** proven, with the narrowest gap and where it is. Once the leak runs through
   finest-level boxes, a box where no free configuration is found is left out (taken as a
   wall for the escape search only, never for the cage proof) and another chain is sought,
   up to `Refinement.escape_chains` chains: passages narrower than the boxes' margins ρ are
   proven this way.
3. Otherwise the uncertain boxes along the leak are split (next level) and the search runs
   again; when the leak runs through floor boxes only and no exact path is found, or after
   `Refinement.max_rounds` rounds, the answer is **undecided**, with the level reached.
   The first rounds search the whole component again; later ones go on with the search kept
   from the round before (only what the splits changed is searched again) and split several
   leaks each (1, 2, 4, ... up to 64), so that leaks closing only at the floor, one after
   another, are decided within the rounds (`_Sweep`).

Box statuses are kept in dense blocks of 8 × 8 × 8 boxes per level, allocated where a coarser
box is split (`_Partition`).
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass

import numba
import numpy as np
import shapely

from cagepipe.caging.cspace import Grid
from cagepipe.caging.escape import (
    EscapePath,
    clearance,
    exact_chain,
    free_configuration,
    signed_distance,
)
from cagepipe.caging.regions import CageResult
from cagepipe.errors import CagepipeError
from cagepipe.geometry.formation import Formation
from cagepipe.geometry.polygon import Polygon

CAGE = "cage"
ESCAPE = "escape"
UNDECIDED = "undecided"

WALL, UNCERTAIN, FREE = 0, 1, 2

_EPS_MM = 1e-9
_EXHAUSTED, _REACHED_FAR, _CAPPED = 0, 1, 2
_FRESH_ROUNDS = 4  # rounds that search the whole component again (cheaper while it is small)
_LEAKS_PER_ROUND = 64  # at most, leaks split together in a later round (1, 2, 4, ...)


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

    def __post_init__(self) -> None:
        if int(self.start_level) != self.start_level or self.start_level < 0:
            raise CertifyError(f"start_level must be an integer >= 0, got {self.start_level}")
        for name in ("floor_cell_mm", "floor_dtheta_deg"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise CertifyError(f"{name} must be > 0, got {value}")
        if self.max_boxes < 1000:
            raise CertifyError(f"max_boxes must be >= 1000, got {self.max_boxes}")
        for name in ("max_rounds", "escape_chains"):
            value = getattr(self, name)
            if int(value) != value or value < 1:
                raise CertifyError(f"{name} must be an integer >= 1, got {value}")

    def levels(self, grid: Grid) -> list[int]:
        """Levels ℓ from start_level down to the last one not finer than both floors."""
        last = self.start_level
        while (
            grid.cell_mm / 2 ** (last + 1) >= self.floor_cell_mm
            and np.degrees(grid.dtheta_rad) / 2 ** (last + 1) >= self.floor_dtheta_deg
        ):
            last += 1
        return list(range(self.start_level, last + 1))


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


@dataclass(frozen=True, eq=False)
class Region:
    """The proven cage's component: non-wall boxes of a mixed-resolution partition whose
    closures meet (26-connected), none far.

    Attributes
    ----------
    partition : _Partition
        The levels and cached statuses the boxes come from.
    boxes : (B, 4) int64 ndarray
        (level, t, i, j) of every box of the component.
    free : (B,) bool ndarray
        Certainly-free boxes among them.
    """

    partition: _Partition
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
        CAGE, ESCAPE or UNDECIDED.
    level : Level
        Level where it was decided (the floor level when undecided).
    region : Region or None
        The enclosed component (CAGE only).
    escape : EscapePath or None
        The confirmed escape (ESCAPE only).
    elapsed_ms : float
    blocked_clearance_mm : float or None
        UNDECIDED only, when every way out at the floor crosses boxes in which the exact
        escape search found no free configuration: the largest clearance it found in them
        (mm, ≤ 0). Near 0, the cage (if it is one) is closed by an overlap about that small,
        beyond any practical floor.
    """

    proof: str
    level: Level
    region: Region | None
    escape: EscapePath | None
    elapsed_ms: float
    blocked_clearance_mm: float | None = None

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
        if self.escape is not None:
            out["escape_gap_mm"] = self.escape.narrowest_gap_mm
            out["escape_gap_at"] = [float(v) for v in self.escape.narrowest_at]
        return out


@dataclass(frozen=True, eq=False)
class _Geometry:
    """Everything the kernels need about the polygon and the formation."""

    segments: np.ndarray  # (M, 4) x1, y1, x2, y2 of every ring edge
    offsets: np.ndarray  # (K, 2) finger offsets (mm)
    finger_radius_mm: float
    centre: np.ndarray  # (2,) polygon centroid
    object_radius_mm: float  # farthest vertex from the centroid
    reach_mm: float


def _geometry(polygon: Polygon, formation: Formation) -> _Geometry:
    rings = []
    for part in shapely.get_parts(polygon.geometry):
        rings.append(np.asarray(part.exterior.coords))
        rings.extend(np.asarray(r.coords) for r in part.interiors)
    segments = np.concatenate([np.hstack([r[:-1, :2], r[1:, :2]]) for r in rings])
    centre = np.array(polygon.geometry.centroid.coords[0], dtype=np.float64)
    radius = float(np.max(np.hypot(*(polygon.vertices_mm - centre).T)))
    return _Geometry(
        np.ascontiguousarray(segments, dtype=np.float64),
        np.ascontiguousarray(formation.offsets_mm, dtype=np.float64),
        formation.finger_radius_mm,
        centre,
        radius,
        formation.reach_mm,
    )


@numba.njit(cache=True)
def _field_value(field, px, py):
    """Signed distance at the lattice node nearest p (within h/√2 of the exact one), the
    node's tile computed exactly on first use; +inf off the lattice (far from the object)."""
    segments, lattice, done, meta = field
    h, tile = meta[2], np.int64(meta[3])
    u = np.int64(np.floor((px - meta[0]) / h + 0.5))
    v = np.int64(np.floor((py - meta[1]) / h + 0.5))
    if u < 0 or v < 0 or u >= lattice.shape[0] or v >= lattice.shape[1]:
        return np.inf
    a, b = u // tile, v // tile
    if not done[a, b]:
        for uu in range(a * tile, min((a + 1) * tile, lattice.shape[0])):
            for vv in range(b * tile, min((b + 1) * tile, lattice.shape[1])):
                lattice[uu, vv] = signed_distance(segments, meta[0] + uu * h, meta[1] + vv * h)
        done[a, b] = True
    return lattice[u, v]


@numba.njit(cache=True)
def _box_status(field, offsets, r_f, rho, x, y, th):
    """WALL, UNCERTAIN or FREE for the box of centre (x, y, θ) and finger margins rho."""
    c, s = np.cos(th), np.sin(th)
    err = field[3][4]  # lattice error bound h/√2
    status = 2
    for k in range(offsets.shape[0]):
        fx, fy = offsets[k, 0], offsets[k, 1]
        g = _field_value(field, x + c * fx - s * fy, y + s * fx + c * fy) - r_f
        if g <= -rho[k] - err - 1e-9:
            return 0
        if g < rho[k] + err + 1e-9:
            status = 1
    return status


_BLOCK = 8  # boxes are stored in blocks of 8 × 8 × 8 (t, i, j)


@numba.njit(cache=True, inline="always")
def _slot(win, table, lv, t, i, j):
    """Storage index of box (lv, t, i, j), -1 when its block is not allocated.

    win rows: (i0, blocks along i, j0, blocks along j, blocks along θ, offset in table);
    table: block number of every block of every level, -1 when not allocated."""
    ii = i - win[lv, 0]
    jj = j - win[lv, 2]
    if ii < 0 or jj < 0:
        return np.int64(-1)
    bi, bj = ii >> 3, jj >> 3
    if bi >= win[lv, 1] or bj >= win[lv, 3]:
        return np.int64(-1)
    block = table[win[lv, 5] + ((t >> 3) * win[lv, 1] + bi) * win[lv, 3] + bj]
    if block == 0:
        return np.int64(-1)
    return (np.int64(block) - 1) * 512 + ((t & 7) * 8 + (ii & 7)) * 8 + (jj & 7)


@numba.njit(cache=True)
def _status(field, offsets, r_f, rho, cell, dth, extent, th0, win, table, status, level, t, i, j):
    """Status (WALL, UNCERTAIN, FREE) of box (t, i, j) of `level`, cached in its window."""
    slot = _slot(win, table, level, t, i, j)
    if slot >= 0 and status[slot] >= 0:
        return np.int64(status[slot])
    x = -extent + (i + 0.5) * cell[level]
    y = -extent + (j + 0.5) * cell[level]
    th = th0 + (t + 0.5) * dth[level]
    st = np.int64(_box_status(field, offsets, r_f, rho[level], x, y, th))
    if slot >= 0:
        status[slot] = st
    return st


@numba.njit(cache=True)
def _final(
    field, offsets, r_f, rho, cell, dth, extent, th0, win, table, status, split, finest, lv, t, i, j
):
    """Status of box (lv, t, i, j), and whether it is a box of the partition's last level
    along its line (not split further)."""
    slot = _slot(win, table, lv, t, i, j)
    if slot >= 0 and status[slot] >= 0:
        st = np.int64(status[slot])
    else:
        st = _status(
            field, offsets, r_f, rho, cell, dth, extent, th0, win, table, status, lv, t, i, j
        )
    if st != 1 or lv >= finest:
        return st, True
    return st, slot < 0 or split[slot] == 0


@numba.njit(cache=True, inline="always")
def _known(win, table, status, split, finest, lv, t, i, j):
    """(status, final) of box (lv, t, i, j) when already classified, else (-1, False)."""
    slot = _slot(win, table, lv, t, i, j)
    if slot < 0 or status[slot] < 0:
        return np.int64(-1), False
    st = np.int64(status[slot])
    return st, st != 1 or lv >= finest or split[slot] == 0


@numba.njit(cache=True)
def _search(
    field,
    offsets,
    r_f,
    rho,
    cell,
    dth,
    nth,
    extent,
    th0,
    coarsest,
    finest,
    centre_x,
    centre_y,
    far_reach,
    seeds,
    connect26,
    cap,
    win,
    table,
    status,
    split,
    stamp,
    mark,
    weighted,
):
    """Best-first (outermost first) search over the boxes of a mixed-resolution partition.

    The partition starts from the boxes of level `coarsest`; an uncertain box flagged in
    `split` (and whose level is below `finest`) is replaced by its 8 children, recursively.
    connect26: boxes whose closures meet, over non-wall boxes; else boxes sharing a face
    patch, over certainly-free ones. Seeds are (level, t, i, j) rows of partition boxes.
    A box is visited when its `stamp` equals `mark` (boxes off the coarsest window are far).
    `weighted`: boxes reached through fewer uncertain boxes first (then outermost first).
    Returns (outcome, boxes (level, t, i, j, status), parent index per box, far box or -1).
    """
    need = 1 if connect26 else 2
    rows = [(np.int64(0), np.int64(0), np.int64(0), np.int64(0), np.int64(0))]
    parent = [np.int64(0)]
    cost = [0.0]
    heap = [(0.0, np.int64(0))]
    stack = [(np.int64(0), np.int64(0), np.int64(0), np.int64(0))]
    rows.pop()
    parent.pop()
    cost.pop()
    heap.pop()
    stack.pop()
    for n in range(seeds.shape[0]):
        lv, t, i, j = seeds[n, 0], seeds[n, 1], seeds[n, 2], seeds[n, 3]
        slot = _slot(win, table, lv, t, i, j)
        if slot >= 0 and stamp[slot] == mark:
            continue
        st = _status(
            field, offsets, r_f, rho, cell, dth, extent, th0, win, table, status, lv, t, i, j
        )
        if st < need:
            continue
        if slot >= 0:
            stamp[slot] = mark
        rows.append((lv, t, i, j, st))
        parent.append(np.int64(-1))
        cost.append(1e4 if (weighted and st == 1) else 0.0)
        x = -extent + (i + 0.5) * cell[lv] - centre_x
        y = -extent + (j + 0.5) * cell[lv] - centre_y
        heapq.heappush(heap, (cost[-1] - np.hypot(x, y), np.int64(len(rows) - 1)))
    while len(heap) > 0:
        key, idx = heapq.heappop(heap)
        m, t, i, j, _ = rows[idx]
        if cost[idx] - key >= far_reach + cell[m]:
            return 1, _pack(rows), _pack_parent(parent), idx
        if len(rows) > cap:
            return 2, _pack(rows), _pack_parent(parent), np.int64(-1)
        for dt in range(-1, 2):
            for di in range(-1, 2):
                for dj in range(-1, 2):
                    nz = (dt != 0) + (di != 0) + (dj != 0)
                    if nz == 0 or (not connect26 and nz > 1):
                        continue
                    tn = (t + dt) % nth[m]
                    inb = i + di
                    jn = j + dj
                    # the partition box that holds the neighbour may be an ancestor of it
                    start = m
                    for a in range(coarsest, m):
                        s = m - a
                        st, fin = _known(
                            win, table, status, split, finest, a, tn >> s, inb >> s, jn >> s
                        )
                        if st < 0:
                            st, fin = _final(
                                field, offsets, r_f, rho, cell, dth, extent, th0,
                                win, table, status, split, finest, a, tn >> s, inb >> s, jn >> s,
                            )  # fmt: skip
                        if fin:
                            start = a
                            break
                    s = m - start
                    stack.append((np.int64(start), tn >> s, inb >> s, jn >> s))
                    while len(stack) > 0:
                        lb, tb, ib, jb = stack.pop()
                        st, fin = _known(win, table, status, split, finest, lb, tb, ib, jb)
                        if st < 0:
                            st, fin = _final(
                                field, offsets, r_f, rho, cell, dth, extent, th0,
                                win, table, status, split, finest, lb, tb, ib, jb,
                            )  # fmt: skip
                        if not fin:
                            # split: its children that touch the current box
                            for ca in range(2):
                                if (dt == 1 and ca == 1) or (dt == -1 and ca == 0):
                                    continue
                                for cb in range(2):
                                    if (di == 1 and cb == 1) or (di == -1 and cb == 0):
                                        continue
                                    for cc in range(2):
                                        if (dj == 1 and cc == 1) or (dj == -1 and cc == 0):
                                            continue
                                        stack.append(
                                            (lb + 1, 2 * tb + ca, 2 * ib + cb, 2 * jb + cc)
                                        )
                            continue
                        if st < need:
                            continue
                        slot = _slot(win, table, lb, tb, ib, jb)
                        if slot >= 0:
                            if stamp[slot] == mark:
                                continue
                            stamp[slot] = mark
                        rows.append((lb, tb, ib, jb, st))
                        parent.append(np.int64(idx))
                        cost.append(cost[idx] + (1e4 if (weighted and st == 1) else 0.0))
                        x = -extent + (ib + 0.5) * cell[lb] - centre_x
                        y = -extent + (jb + 0.5) * cell[lb] - centre_y
                        heapq.heappush(heap, (cost[-1] - np.hypot(x, y), np.int64(len(rows) - 1)))
    return 0, _pack(rows), _pack_parent(parent), np.int64(-1)


@numba.njit(cache=True)
def _pack(rows):
    """(N, 5) int64 array of the search's rows (level, t, i, j, status)."""
    out = np.empty((len(rows), 5), dtype=np.int64)
    for n in range(len(rows)):
        r = rows[n]
        out[n, 0], out[n, 1], out[n, 2], out[n, 3], out[n, 4] = r[0], r[1], r[2], r[3], r[4]
    return out


@numba.njit(cache=True)
def _pack_parent(parent):
    """(N,) int64 array of the search's parent indices."""
    out = np.empty(len(parent), dtype=np.int64)
    for n in range(len(parent)):
        out[n] = parent[n]
    return out


@numba.njit(cache=True)
def _slots(win, table, boxes):
    """Storage index of each box (level, t, i, j), -1 when its block is not allocated."""
    out = np.empty(boxes.shape[0], dtype=np.int64)
    for n in range(boxes.shape[0]):
        out[n] = _slot(win, table, boxes[n, 0], boxes[n, 1], boxes[n, 2], boxes[n, 3])
    return out


@numba.njit(cache=True)
def _mark(win, table, split, boxes):
    """Flag boxes (level, t, i, j) as split when they and their children lie in their
    levels' windows; returns how many were new."""
    new = 0
    for n in range(boxes.shape[0]):
        lv, t, i, j = boxes[n, 0], boxes[n, 1], boxes[n, 2], boxes[n, 3]
        slot = _slot(win, table, lv, t, i, j)
        if slot < 0 or _slot(win, table, lv + 1, 2 * t, 2 * i, 2 * j) < 0:
            continue
        if _slot(win, table, lv + 1, 2 * t + 1, 2 * i + 1, 2 * j + 1) < 0:
            continue
        if split[slot] == 0:
            split[slot] = 1
            new += 1
    return new


@numba.njit(cache=True)
def _touching(
    field, offsets, r_f, rho, cell, dth, nth, extent, th0, coarsest, finest,
    win, table, status, split, m, t, i, j, out, stack,
):  # fmt: skip
    """Write to `out` (rows level, t, i, j, status) the partition boxes whose closures meet
    box (m, t, i, j) (26 directions; a neighbour may be coarser or finer), in the order
    `_search` visits them; returns how many (at most `_room`). `stack`: (`_room`, 4)
    scratch."""
    count = 0
    for dt in range(-1, 2):
        for di in range(-1, 2):
            for dj in range(-1, 2):
                if dt == 0 and di == 0 and dj == 0:
                    continue
                tn = (t + dt) % nth[m]
                inb = i + di
                jn = j + dj
                start = m
                for a in range(coarsest, m):
                    s = m - a
                    st, fin = _known(win, table, status, split, finest, a, tn >> s, inb >> s,
                                     jn >> s)  # fmt: skip
                    if st < 0:
                        st, fin = _final(
                            field, offsets, r_f, rho, cell, dth, extent, th0,
                            win, table, status, split, finest, a, tn >> s, inb >> s, jn >> s,
                        )  # fmt: skip
                    if fin:
                        start = a
                        break
                s = m - start
                stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3] = (
                    start,
                    tn >> s,
                    inb >> s,
                    jn >> s,
                )
                depth = 1
                while depth > 0:
                    depth -= 1
                    lb, tb, ib, jb = (
                        stack[depth, 0],
                        stack[depth, 1],
                        stack[depth, 2],
                        stack[depth, 3],
                    )
                    st, fin = _known(win, table, status, split, finest, lb, tb, ib, jb)
                    if st < 0:
                        st, fin = _final(
                            field, offsets, r_f, rho, cell, dth, extent, th0,
                            win, table, status, split, finest, lb, tb, ib, jb,
                        )  # fmt: skip
                    if fin:
                        out[count, 0], out[count, 1], out[count, 2] = lb, tb, ib
                        out[count, 3], out[count, 4] = jb, st
                        count += 1
                        continue
                    for ca in range(2):
                        if (dt == 1 and ca == 1) or (dt == -1 and ca == 0):
                            continue
                        for cb in range(2):
                            if (di == 1 and cb == 1) or (di == -1 and cb == 0):
                                continue
                            for cc in range(2):
                                if (dj == 1 and cc == 1) or (dj == -1 and cc == 0):
                                    continue
                                stack[depth, 0], stack[depth, 1] = lb + 1, 2 * tb + ca
                                stack[depth, 2], stack[depth, 3] = 2 * ib + cb, 2 * jb + cc
                                depth += 1
    return count


@numba.njit(cache=True, inline="always")
def _before(k1, i1, k2, i2):
    """heapq's order of entries (key, row)."""
    return k1 < k2 or (k1 == k2 and i1 < i2)


@numba.njit(cache=True)
def _heap_push(keys, rows, size, key, row):
    """Push (key, row) on the binary heap keys/rows[:size]; returns the new size."""
    pos = size
    while pos > 0:
        up = (pos - 1) >> 1
        if not _before(key, row, keys[up], rows[up]):
            break
        keys[pos], rows[pos] = keys[up], rows[up]
        pos = up
    keys[pos], rows[pos] = key, row
    return size + 1


@numba.njit(cache=True)
def _heap_pop(keys, rows, size):
    """Pop the least entry of the heap keys/rows[:size]; returns (key, row, new size)."""
    key, row = keys[0], rows[0]
    size -= 1
    last_key, last_row = keys[size], rows[size]
    pos = 0
    while True:
        child = 2 * pos + 1
        if child >= size:
            break
        if child + 1 < size and _before(keys[child + 1], rows[child + 1], keys[child], rows[child]):
            child += 1
        if not _before(keys[child], rows[child], last_key, last_row):
            break
        keys[pos], rows[pos] = keys[child], rows[child]
        pos = child
    if size > 0:
        keys[pos], rows[pos] = last_key, last_row
    return key, row, size


_FULL = 3  # `_sweep` ran out of room in its arrays: grow them and call it again


@numba.njit(cache=True)
def _room(coarsest, finest):
    """Most partition boxes that can touch one box (its faces, edges and corners split down
    to the finest level): the rows and heap entries one expansion may add."""
    d = finest - coarsest
    return 6 * 4**d + 12 * 2**d + 8


@numba.njit(cache=True)
def _sweep(
    field, offsets, r_f, rho, cell, dth, nth, extent, th0, coarsest, finest,
    centre_x, centre_y, far_reach, seeds, cap, win, table, status, split, visit,
    rows, parent, cost, alive, waiting, heap_key, heap_row, state,
):  # fmt: skip
    """Go on with the weighted best-first search of non-wall boxes (26-connected) kept in
    rows/parent/cost/alive[:state[0]] and its heap[:state[1]] (`_search`'s order: fewest
    uncertain boxes, then outermost first); state[2] counts the alive rows. `visit[slot]` is
    1 + the alive row of a box, -1 for a box cut out for the round, 0 otherwise; a row that
    meets a cut box is flagged `waiting` (expanded again when the cut boxes are put back).
    Returns (outcome, far row or -1); _FULL when the arrays lack room (nothing lost)."""
    n, hn, count = state[0], state[1], state[2]
    for s in range(seeds.shape[0]):
        lv, t, i, j = seeds[s, 0], seeds[s, 1], seeds[s, 2], seeds[s, 3]
        slot = _slot(win, table, lv, t, i, j)
        if (slot >= 0 and visit[slot] != 0) or n + 1 > rows.shape[0]:
            continue
        st = _status(field, offsets, r_f, rho, cell, dth, extent, th0, win, table, status,
                     lv, t, i, j)  # fmt: skip
        if st < 1:
            continue
        rows[n, 0], rows[n, 1], rows[n, 2], rows[n, 3], rows[n, 4] = lv, t, i, j, st
        parent[n], cost[n], alive[n], waiting[n] = -1, 1e4 if st == 1 else 0.0, True, False
        if slot >= 0:
            visit[slot] = n + 1
        x = -extent + (i + 0.5) * cell[lv] - centre_x
        y = -extent + (j + 0.5) * cell[lv] - centre_y
        hn = _heap_push(heap_key, heap_row, hn, cost[n] - np.hypot(x, y), np.int64(n))
        n += 1
        count += 1
    room = _room(coarsest, finest)
    found = np.empty((room, 5), dtype=np.int64)
    stack = np.empty((room, 4), dtype=np.int64)
    outcome, far = 0, np.int64(-1)
    while hn > 0:
        if n + room > rows.shape[0] or hn + room > heap_key.shape[0]:
            outcome = _FULL
            break
        key, idx, hn = _heap_pop(heap_key, heap_row, hn)
        if not alive[idx]:
            continue
        m, t, i, j = rows[idx, 0], rows[idx, 1], rows[idx, 2], rows[idx, 3]
        if cost[idx] - key >= far_reach + cell[m]:
            outcome, far = 1, idx
            break
        if count > cap:
            hn = _heap_push(heap_key, heap_row, hn, key, idx)
            outcome = 2
            break
        touching = _touching(field, offsets, r_f, rho, cell, dth, nth, extent, th0,
                             coarsest, finest, win, table, status, split, m, t, i, j, found,
                             stack)  # fmt: skip
        for f in range(touching):
            lb, tb, ib, jb, st = found[f, 0], found[f, 1], found[f, 2], found[f, 3], found[f, 4]
            if st < 1:
                continue
            slot = _slot(win, table, lb, tb, ib, jb)
            if slot >= 0:
                if visit[slot] == -1:
                    waiting[idx] = True
                if visit[slot] != 0:
                    continue
                visit[slot] = n + 1
            rows[n, 0], rows[n, 1], rows[n, 2], rows[n, 3], rows[n, 4] = lb, tb, ib, jb, st
            parent[n], alive[n], waiting[n] = idx, True, False
            cost[n] = cost[idx] + (1e4 if st == 1 else 0.0)
            x = -extent + (ib + 0.5) * cell[lb] - centre_x
            y = -extent + (jb + 0.5) * cell[lb] - centre_y
            hn = _heap_push(heap_key, heap_row, hn, cost[n] - np.hypot(x, y), np.int64(n))
            n += 1
            count += 1
    state[0], state[1], state[2] = n, hn, count
    return outcome, far


@numba.njit(cache=True)
def _repair(
    field, offsets, r_f, rho, cell, dth, nth, extent, th0, coarsest, finest,
    centre_x, centre_y, win, table, status, split, visit, rows, parent, cost, alive,
    heap_key, heap_row, state, cut, any_status, splits,
):  # fmt: skip
    """Drop from the kept search the rows of the uncertain boxes in `cut` (of any status
    with `any_status`; then cut out for the round: visit -1), with `splits` also those of
    boxes split since (no longer partition boxes), and every row reached through a dropped
    one; the kept rows that touch a dropped box are pushed on the heap again (expanded
    again, they find what replaced it). Returns the slots cut out."""
    n, hn = state[0], state[1]
    dropped = np.zeros(n, dtype=np.bool_)
    blocked = [np.int64(0) for _ in range(0)]
    first = n
    for c in range(cut.shape[0]):
        slot = _slot(win, table, cut[c, 0], cut[c, 1], cut[c, 2], cut[c, 3])
        if slot < 0 or visit[slot] == -1:
            continue
        if not any_status and (status[slot] == 0 or status[slot] == 2):
            continue
        if visit[slot] > 0:
            dropped[visit[slot] - 1] = True
            first = min(first, visit[slot] - 1)
        visit[slot] = -1
        blocked.append(slot)
    if splits:
        for r in range(n):
            if not alive[r] or rows[r, 4] != 1 or rows[r, 0] >= finest:
                continue
            slot = _slot(win, table, rows[r, 0], rows[r, 1], rows[r, 2], rows[r, 3])
            if slot >= 0 and split[slot] != 0:
                dropped[r] = True
                first = min(first, r)
    for r in range(first, n):
        if alive[r] and not dropped[r] and parent[r] >= 0 and dropped[parent[r]]:
            dropped[r] = True
    for r in range(first, n):
        if not dropped[r]:
            continue
        alive[r] = False
        state[2] -= 1
        slot = _slot(win, table, rows[r, 0], rows[r, 1], rows[r, 2], rows[r, 3])
        if slot >= 0 and visit[slot] == r + 1:
            visit[slot] = 0
    queued = np.zeros(n, dtype=np.bool_)
    room = _room(coarsest, finest)
    found = np.empty((room, 5), dtype=np.int64)
    stack = np.empty((room, 4), dtype=np.int64)
    for d in range(first, n):
        if not dropped[d]:
            continue
        touching = _touching(field, offsets, r_f, rho, cell, dth, nth, extent, th0, coarsest,
                             finest, win, table, status, split, rows[d, 0], rows[d, 1],
                             rows[d, 2], rows[d, 3], found, stack)  # fmt: skip
        for f in range(touching):
            lb, tb, ib, jb = found[f, 0], found[f, 1], found[f, 2], found[f, 3]
            slot = _slot(win, table, lb, tb, ib, jb)
            if slot < 0 or visit[slot] <= 0:
                continue
            r = visit[slot] - 1
            if not alive[r] or queued[r] or hn >= heap_key.shape[0]:
                continue
            queued[r] = True
            x = -extent + (ib + 0.5) * cell[lb] - centre_x
            y = -extent + (jb + 0.5) * cell[lb] - centre_y
            hn = _heap_push(heap_key, heap_row, hn, cost[r] - np.hypot(x, y), np.int64(r))
    state[1] = hn
    out = np.empty(len(blocked), dtype=np.int64)
    for b in range(len(blocked)):
        out[b] = blocked[b]
    return out


def _rho(geom: _Geometry, level: Level) -> np.ndarray:
    radius = np.hypot(*geom.offsets.T)
    return level.cell_mm / np.sqrt(2) + 2 * radius * np.sin(level.dtheta_rad / 4)


@dataclass(frozen=True, eq=False)
class _Search:
    outcome: int
    boxes: np.ndarray  # (N, 5): level, t, i, j, status
    parent: np.ndarray  # (N,)
    far: int


_LATTICE_MM = 0.05
_TILE = 32
_LATTICES: dict = {}  # (segments, pad) → lattice, the last few polygons
_WINDOW_BOXES = 12_000_000  # boxes of all levels' windows of one certification together


def _lattice(geom: _Geometry, rho_max_mm: float) -> tuple:
    """Lazily filled signed-distance lattice (spacing h) around the polygon, padded so that a
    finger centre off it is farther than r_f + rho_max from the object (then certainly free).

    The lattice is shared by the certifications of the same polygon (pad rounded up to
    whole mm, so the widths of a hand share one)."""
    h = _LATTICE_MM
    pad = float(np.ceil(geom.finger_radius_mm + rho_max_mm + 2 * h))
    key = (geom.segments.tobytes(), pad)
    if key in _LATTICES:
        return _LATTICES[key]
    lo = geom.segments[:, :2].min(axis=0) - pad
    hi = geom.segments[:, :2].max(axis=0) + pad
    n = np.ceil((hi - lo) / h).astype(int) + 1
    tiles = -(-n // _TILE)
    lattice = np.full(tuple(n), np.nan)
    done = np.zeros(tuple(tiles), dtype=bool)
    meta = np.array([lo[0], lo[1], h, _TILE, h / np.sqrt(2)])
    while len(_LATTICES) >= 2:
        _LATTICES.pop(next(iter(_LATTICES)))
    _LATTICES[key] = (geom.segments, lattice, done, meta)
    return _LATTICES[key]


class _Partition:
    """The levels coarsest..finest of one certification and their box statuses.

    Boxes are stored in blocks of 8 × 8 × 8 (t, i, j) per level: status (-1 not yet
    classified), split flag, visit stamp. Every block of the coarsest level nearer than
    R_far to the centroid is allocated; a finer level's block is allocated when a box of the
    coarser level is split into it, up to _WINDOW_BOXES boxes in all."""

    def __init__(self, geom: _Geometry, grid: Grid, coarsest: int, finest: int) -> None:
        # levels 0..finest are tabulated; boxes start at `coarsest`
        self.geom = geom
        self.levels = [Level.of(grid, m) for m in range(finest + 1)]
        self.coarsest = coarsest
        self.finest = finest
        self.rho = np.array([_rho(geom, lv) for lv in self.levels])
        self.cell = np.array([lv.cell_mm for lv in self.levels])
        self.dth = np.array([lv.dtheta_rad for lv in self.levels])
        self.nth = np.array([lv.ntheta for lv in self.levels], dtype=np.int64)
        self.field = _lattice(geom, float(self.rho[coarsest].max()))
        g = geom
        self.far_reach = g.object_radius_mm + g.reach_mm + g.finger_radius_mm
        lv = self.levels[coarsest]
        span = self.far_reach + 3 * lv.cell_mm
        lo = np.floor((g.centre - span + lv.extent_mm) / lv.cell_mm).astype(np.int64)
        hi = np.floor((g.centre + span + lv.extent_mm) / lv.cell_mm).astype(np.int64)
        n_blocks = -(-(hi - lo + 1) // _BLOCK)
        # level m ≥ coarsest covers the coarsest range refined 2^(m - coarsest) times
        self.win = np.zeros((finest + 2, 6), dtype=np.int64)  # one spare, empty level
        offset = 0
        for m in range(coarsest, finest + 1):
            s = 2 ** (m - coarsest)
            nbt = -(-int(self.nth[m]) // _BLOCK)
            self.win[m] = (lo[0] * s, n_blocks[0] * s, lo[1] * s, n_blocks[1] * s, nbt, offset)
            offset += int(nbt * n_blocks[0] * s * n_blocks[1] * s)
        self.table = np.zeros(offset, dtype=np.int32)  # block number + 1, 0: none
        first = self.win[coarsest]
        n0 = int(first[1] * first[3] * first[4])
        self.table[first[5] : first[5] + n0] = np.arange(1, n0 + 1, dtype=np.int32)
        self.deepest = coarsest
        self.blocks = n0
        self.status = np.full(n0 * 512, -1, dtype=np.int8)
        self.split = np.zeros(n0 * 512, dtype=np.int8)
        self.stamp = np.zeros(n0 * 512, dtype=np.int32)
        self.stamps = 0
        self.visit = np.zeros(n0 * 512, dtype=np.int32)  # the kept search's rows (_Sweep)
        self.found: dict = {}  # box → configuration found in it by the exact escape search
        self.blocked_mm: float | None = None  # see Certificate.blocked_clearance_mm

    def _table_index(self, boxes: np.ndarray) -> np.ndarray:
        """Index into `table` of the blocks of boxes (level, t, i, j) (-1 off the levels)."""
        w = self.win[boxes[:, 0]]
        bi = (boxes[:, 2] - w[:, 0]) >> 3
        bj = (boxes[:, 3] - w[:, 2]) >> 3
        bt = boxes[:, 1] >> 3
        inside = (bi >= 0) & (bj >= 0) & (bi < w[:, 1]) & (bj < w[:, 3])
        index = w[:, 5] + (bt * w[:, 1] + bi) * w[:, 3] + bj
        return np.where(inside, index, -1)

    def _allocate(self, boxes: np.ndarray) -> None:
        """Allocate the blocks of boxes (level, t, i, j), within the budget."""
        index = self._table_index(boxes)
        index = np.unique(index[index >= 0])
        index = index[self.table[index] == 0]
        room = _WINDOW_BOXES // 512 - self.blocks
        index = index[: max(room, 0)]
        if not len(index):
            return
        self.table[index] = np.arange(self.blocks + 1, self.blocks + len(index) + 1, dtype=np.int32)
        self.blocks += len(index)
        offsets = self.win[self.coarsest : self.finest + 1, 5]  # where each level's blocks start
        level = self.coarsest + int(np.searchsorted(offsets, index[-1], "right")) - 1
        self.deepest = max(self.deepest, level)
        if self.blocks * 512 > len(self.status):
            size = max(2 * len(self.status), self.blocks * 512)
            self.status = np.concatenate(
                [self.status, np.full(size - len(self.status), -1, np.int8)]
            )
            self.split = np.concatenate([self.split, np.zeros(size - len(self.split), np.int8)])
            self.stamp = np.concatenate([self.stamp, np.zeros(size - len(self.stamp), np.int32)])
            self.visit = np.concatenate([self.visit, np.zeros(size - len(self.visit), np.int32)])

    def around(self, boxes: np.ndarray, *, reach: int) -> np.ndarray:
        """(N, 4) the uncertain boxes (level, t, i, j, status) above the finest level and the
        same-level boxes up to `reach` boxes around each (what `mark` splits)."""
        boxes = boxes[(boxes[:, 4] == UNCERTAIN) & (boxes[:, 0] < self.finest)]
        boxes = np.unique(boxes, axis=0)  # leaks found in one round share boxes
        if reach and len(boxes):
            r = range(-reach, reach + 1)
            d = np.array([(0, a, b, c, 0) for a in r for b in r for c in r])
            boxes = (boxes[:, None, :] + d[None]).reshape(-1, 5)
            boxes[:, 1] %= self.nth[boxes[:, 0]]
        return boxes[:, :4].astype(np.int64)

    def mark(self, boxes: np.ndarray, *, reach: int) -> int:
        """Split the uncertain boxes (level, t, i, j, status) above the finest level, and the
        same-level boxes up to `reach` boxes around each; returns how many were new."""
        boxes = self.around(boxes, reach=reach)
        if not len(boxes):
            return 0
        # one row per block is enough to allocate it
        blocks = boxes >> np.array([0, 3, 3, 3])
        _, first = np.unique(blocks @ np.array([1 << 60, 1 << 40, 1 << 20, 1]), return_index=True)
        children = boxes * np.array([1, 2, 2, 2]) + np.array([1, 0, 0, 0])
        blocks = children >> np.array([0, 3, 3, 3])
        _, child = np.unique(blocks @ np.array([1 << 60, 1 << 40, 1 << 20, 1]), return_index=True)
        self._allocate(np.concatenate([boxes[first], children[child]]))
        return _mark(self.win, self.table, self.split, boxes)

    def exclude(self, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Take boxes (level, t, i, j) as walls until `restore`; returns their slots and
        statuses."""
        slots = _slots(self.win, self.table, np.asarray(boxes, dtype=np.int64))
        slots = slots[slots >= 0]
        old = self.status[slots].copy()
        self.status[slots] = WALL
        return slots, old

    def restore(self, slots: np.ndarray, old: np.ndarray) -> None:
        """Undo `exclude`."""
        self.status[slots] = old

    @property
    def resolution(self) -> Level:
        """The finest level of the partition so far."""
        return self.levels[self.deepest]

    def classified(self) -> tuple[np.ndarray, np.ndarray]:
        """Every box classified so far: (N, 4) (level, t, i, j) and (N,) status."""
        rows = []
        for m in range(self.coarsest, self.finest + 1):
            w = self.win[m]
            part = self.table[w[5] : w[5] + w[1] * w[3] * w[4]]
            (flat,) = np.nonzero(part > 0)
            bt, rest = np.divmod(flat, w[1] * w[3])
            bi, bj = np.divmod(rest, w[3])
            u = np.arange(512)
            t = (bt[:, None] * 8 + u // 64).ravel()
            i = (w[0] + bi[:, None] * 8 + (u // 8) % 8).ravel()
            j = (w[2] + bj[:, None] * 8 + u % 8).ravel()
            slot = ((part[flat].astype(np.int64) - 1)[:, None] * 512 + u).ravel()
            keep = self.status[slot] >= 0
            rows.append(np.column_stack([np.full(keep.sum(), m), t[keep], i[keep], j[keep],
                                         self.status[slot[keep]]]))  # fmt: skip
        out = np.concatenate(rows).astype(np.int64)
        return out[:, :4], out[:, 4]

    def _args(self) -> tuple:
        g = self.geom
        return (
            self.field,
            g.offsets,
            g.finger_radius_mm,
            self.rho,
            self.cell,
            self.dth,
            self.levels[0].extent_mm,
            self.levels[0].theta0_rad,
            self.win,
            self.table,
            self.status,
        )

    def owner(self, q: np.ndarray) -> np.ndarray:
        """(level, t, i, j) of the partition box holding configuration q."""
        for m in range(self.coarsest, self.finest + 1):
            t, i, j = self.levels[m].box_of(q)
            _, final = _final(*self._args(), self.split, self.finest, m, t, i, j)
            if final:
                return np.array([m, t, i, j], dtype=np.int64)
        raise AssertionError("unreachable")

    def search(
        self, seeds: np.ndarray, *, connect26: bool, cap: int, weighted: bool = False
    ) -> _Search:
        g = self.geom
        self.stamps += 1
        outcome, rows, parent, far = _search(
            self.field,
            g.offsets,
            g.finger_radius_mm,
            self.rho,
            self.cell,
            self.dth,
            self.nth,
            self.levels[0].extent_mm,
            self.levels[0].theta0_rad,
            self.coarsest,
            self.finest,
            float(g.centre[0]),
            float(g.centre[1]),
            self.far_reach,
            np.asarray(seeds, dtype=np.int64).reshape(-1, 4),
            connect26,
            cap,
            self.win,
            self.table,
            self.status,
            self.split,
            self.stamp,
            np.int32(self.stamps),
            weighted,
        )
        return _Search(int(outcome), rows, parent, int(far))

    def extents(self, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) low and high corners (x_mm, y_mm, θ_rad) of boxes (level, t, i, j, ...)."""
        lv, t, i, j = boxes[:, 0], boxes[:, 1], boxes[:, 2], boxes[:, 3]
        c, d = self.cell[lv], self.dth[lv]
        ext, th0 = self.levels[0].extent_mm, self.levels[0].theta0_rad
        lo = np.stack([-ext + i * c, -ext + j * c, th0 + t * d], axis=-1)
        return lo, lo + np.stack([c, c, d], axis=-1)


class _Sweep:
    """The weighted search of one certification, kept from round to round: a round goes on
    from where the last one stopped and searches again only what the splits changed (the
    rows of split boxes and every row reached through them are dropped, and the kept rows
    that touch them are expanded again).

    Its rows are closed under adjacency when the search is exhausted (every kept row was
    expanded after its last change), so an exhausted search without a far box proves the
    cage of every box it holds: q's component and, after rows were dropped, possibly a few
    pieces cut off from it (caged as well)."""

    def __init__(self, part: _Partition, q: np.ndarray, cap: int) -> None:
        self.part, self.q, self.cap = part, q, cap
        size = 1 << 10
        self.rows = np.zeros((size, 5), dtype=np.int64)
        self.parent = np.zeros(size, dtype=np.int64)
        self.cost = np.zeros(size)
        self.alive = np.zeros(size, dtype=bool)
        self.waiting = np.zeros(size, dtype=bool)
        self.heap_key = np.zeros(size)
        self.heap_row = np.zeros(size, dtype=np.int64)
        self.state = np.zeros(3, dtype=np.int64)  # rows, heap entries, alive rows
        self.blocked: list[np.ndarray] = []  # slots cut out this round

    def _args(self) -> tuple:
        p, g = self.part, self.part.geom
        return (p.field, g.offsets, g.finger_radius_mm, p.rho, p.cell, p.dth, p.nth,
                p.levels[0].extent_mm, p.levels[0].theta0_rad, p.coarsest, p.finest,
                float(g.centre[0]), float(g.centre[1]))  # fmt: skip

    def _grow(self) -> None:
        def bigger(a: np.ndarray) -> np.ndarray:
            out = np.zeros((2 * len(a), *a.shape[1:]), dtype=a.dtype)
            out[: len(a)] = a
            return out

        room = int(_room(self.part.coarsest, self.part.finest))
        if self.state[0] + room > len(self.rows):
            self.rows, self.parent, self.cost, self.alive, self.waiting = map(
                bigger, (self.rows, self.parent, self.cost, self.alive, self.waiting)
            )
        if self.state[1] + room > len(self.heap_key):
            self.heap_key, self.heap_row = bigger(self.heap_key), bigger(self.heap_row)

    def run(self) -> _Search:
        """Search on until a far box (its chain in `_Search.far`), exhaustion or the cap."""
        p = self.part
        seed = p.owner(self.q)[None, :]  # skipped while its row is kept
        while True:
            self._grow()
            outcome, far = _sweep(
                *self._args(), p.far_reach, seed, self.cap, p.win, p.table, p.status, p.split,
                p.visit, self.rows, self.parent, self.cost, self.alive, self.waiting,
                self.heap_key, self.heap_row, self.state,
            )  # fmt: skip
            if outcome != _FULL:
                break
        n = int(self.state[0])
        return _Search(int(outcome), self.rows[:n], self.parent[:n], int(far))

    @property
    def empty(self) -> bool:
        """No row is kept."""
        return self.state[2] == 0

    def component(self) -> _Search:
        """The exhausted search's boxes as a search result (kept rows only)."""
        keep = np.flatnonzero(self.alive[: self.state[0]])
        return _Search(_EXHAUSTED, self.rows[keep], np.full(len(keep), -1), -1)

    def _drop(self, cut: np.ndarray, *, splits: bool, any_status: bool = False) -> np.ndarray:
        p = self.part
        while len(self.heap_key) < self.state[1] + self.state[0] + 1:
            self.heap_key = np.concatenate([self.heap_key, np.zeros_like(self.heap_key)])
            self.heap_row = np.concatenate([self.heap_row, np.zeros_like(self.heap_row)])
        return _repair(
            *self._args(), p.win, p.table, p.status, p.split, p.visit, self.rows, self.parent,
            self.cost, self.alive, self.heap_key, self.heap_row, self.state,
            np.ascontiguousarray(cut, dtype=np.int64).reshape(-1, 4), any_status, splits,
        )  # fmt: skip

    def cut(self, boxes: np.ndarray, *, any_status: bool = False) -> None:
        """Take the uncertain boxes among `boxes` (level, t, i, j; all of them with
        `any_status`) out of the search until `refresh` (their rows and the rows reached
        through them dropped), so that it finds the next leak elsewhere."""
        self.blocked.append(self._drop(boxes, splits=False, any_status=any_status))

    def put_back(self) -> None:
        """Put the cut boxes back and expand again the rows that met them."""
        p, n = self.part, int(self.state[0])
        if self.blocked:
            slots = np.concatenate(self.blocked)
            p.visit[slots[p.visit[slots] == -1]] = 0
        self.blocked = []
        again = np.flatnonzero(self.waiting[:n] & self.alive[:n])
        self.waiting[:n] = False
        lo, hi = p.extents(self.rows[again])
        keys = self.cost[again] - np.hypot(*(0.5 * (lo[:, :2] + hi[:, :2]) - p.geom.centre).T)
        for key, row in zip(keys, again, strict=True):  # few: the rows that met a cut box
            while self.state[1] >= len(self.heap_key):
                self.heap_key = np.concatenate([self.heap_key, np.zeros_like(self.heap_key)])
                self.heap_row = np.concatenate([self.heap_row, np.zeros_like(self.heap_row)])
            self.state[1] = _heap_push(self.heap_key, self.heap_row, int(self.state[1]),
                                       float(key), int(row))  # fmt: skip

    def refresh(self) -> None:
        """After splits: put the cut boxes back (`put_back`) and drop the rows of split
        boxes (and what was reached through them)."""
        self.put_back()
        self._drop(np.zeros((0, 4), dtype=np.int64), splits=True)


def _path_to(part: _Partition, search: _Search, start: np.ndarray) -> tuple:
    """Polyline from `start` through the boxes to the far box: each step goes through the
    meeting patch of two consecutive (closed) boxes, θ unwrapped. Returns the points, per
    point the box it may move in (lo, hi: (P, 3)) while staying on the boxes' chain, whether
    that box lies in a certainly-free box (then every point of it is free), and the row of
    `search.boxes` a point stands for (-1 for the start and the patches)."""
    chain = _chain(search)
    rows = search.boxes[chain]
    lo, hi = part.extents(rows)
    free = rows[:, 4] == FREE
    boxes = [(start, start, False, -1)]
    previous = None
    for a in range(len(lo)):
        low, high = lo[a].copy(), hi[a].copy()
        ref = start[2] if previous is None else 0.5 * (previous[0][2] + previous[1][2])
        shift = 2 * np.pi * np.round((ref - 0.5 * (low[2] + high[2])) / (2 * np.pi))
        low[2] += shift
        high[2] += shift
        if previous is not None:
            patch = (np.maximum(low, previous[0]), np.minimum(high, previous[1]))
            boxes.append((*patch, free[a] or free[a - 1], -1))
        boxes.append((low, high, free[a], int(chain[a])))
        previous = (low, high)
    blo = np.array([b[0] for b in boxes])
    bhi = np.array([b[1] for b in boxes])
    owner = np.array([b[3] for b in boxes], dtype=np.int64)
    return 0.5 * (blo + bhi), blo, bhi, np.array([b[2] for b in boxes]), owner


def _exact_escape(
    part: _Partition,
    q: np.ndarray,
    search: _Search,
    *,
    attempts: int,
    cap: int,
    current: bool = False,
    sweep: _Sweep | None = None,
    blocked: bool = True,
) -> EscapePath | None:
    """An exact escape through the chain of `search` (`escape.exact_chain`); the boxes where
    it fails are left out (taken as walls for this search only) and the non-wall search is
    run again for another chain, up to `attempts` chains. `current`: `search` is the
    weighted search from q on the partition as it is, fresh or kept (else it is run again
    when attempts > 1). With `sweep` (whose last search `search` is) the boxes are cut out
    of the kept search and it goes on, instead of a fresh search each chain (the sweep is
    of no use for the cage proof afterwards). `blocked`: an exhausted search means every way
    out crosses boxes left out (`Certificate.blocked_clearance_mm`); else (other boxes were
    cut out of the sweep) those are put back first."""
    g = part.geom
    saved, left_out = [], []
    best = -np.inf
    if attempts > 1 and not current:  # chains through the fewest uncertain boxes
        search = part.search(part.owner(q)[None, :], connect26=True, cap=cap, weighted=True)
    try:
        for attempt in range(attempts):
            points, lo, hi, free, owner = _path_to(part, search, q)
            keys = [None if o < 0 else tuple(search.boxes[o, :4]) for o in owner]
            escape, failed = exact_chain(
                g.segments, g.offsets, g.finger_radius_mm, g.reach_mm, points, lo, hi, free,
                owner, keys=keys, found=part.found if attempts > 1 else None,
                every_box=attempts > 1,
            )  # fmt: skip
            if escape is not None:
                return escape
            if attempt + 1 == attempts or not len(failed):
                return None
            # a box left out for a segment that could not be joined did hold a free one
            found = [part.found.get(tuple(search.boxes[o, :4]), (None, np.inf)) for o in failed]
            best = max(best, *(g for _, g in found))
            if sweep is None:
                saved.append(part.exclude(search.boxes[failed, :4]))
                search = part.search(part.owner(q)[None, :], connect26=True, cap=cap,
                                     weighted=True)  # fmt: skip
            else:
                left_out.append(search.boxes[failed, :4])
                sweep.cut(left_out[-1], any_status=True)
                search = sweep.run()
                if search.outcome == _EXHAUSTED and not blocked:
                    # the leaks cut out before may hold a way out: only the boxes left out stay
                    sweep.put_back()
                    sweep.cut(np.concatenate(left_out), any_status=True)
                    blocked = True
                    search = sweep.run()
            if search.outcome == _EXHAUSTED:
                # every way out crosses a box left out: none holds a free configuration found
                part.blocked_mm = float(best) if blocked and best <= 0 else None
                return None
            if search.outcome != _REACHED_FAR:
                return None
        return None
    finally:
        for slots, old in reversed(saved):
            part.restore(slots, old)


def exact_clearance(polygon: Polygon, formation: Formation, q: np.ndarray) -> np.ndarray:
    """min over fingers of (exact distance to the polygon − r_f) at each q (..., 3), mm;
    negative where q collides."""
    geom = _geometry(polygon, formation)
    q = np.asarray(q, dtype=np.float64)
    flat = np.ascontiguousarray(q.reshape(-1, 3))
    out = _clearances(geom.segments, geom.offsets, geom.finger_radius_mm, flat)
    return out.reshape(q.shape[:-1])


def free_in_box(
    polygon: Polygon, formation: Formation, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, float]:
    """The configuration of box [lo, hi] (x_mm, y_mm, θ_rad) with the largest exact
    clearance found (`escape.free_configuration`), and that clearance (mm; ≤ 0: none free
    was found)."""
    g = _geometry(polygon, formation)
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    q, gap = free_configuration(
        g.segments, g.offsets, g.finger_radius_mm, g.reach_mm, 0.5 * (lo + hi), lo, hi, 300, True
    )
    return q, float(gap)


def certify(
    polygon: Polygon,
    formation: Formation,
    q: tuple[float, float, float] | np.ndarray,
    *,
    grid: Grid | None = None,
    refinement: Refinement | None = None,
) -> Certificate:
    """Prove that configuration q = (x_mm, y_mm, θ_rad) of `formation` cages `polygon`, or
    that it escapes, refining `grid` (default the paper's) level by level.

    Parameters
    ----------
    polygon : Polygon
        The object, in the frame of q (mm).
    formation : Formation
    q : (3,) float
        A collision-free configuration (CertifyError otherwise).
    grid : Grid, optional
        The coarse grid whose boxes the levels subdivide (Grid() by default).
    refinement : Refinement, optional

    Returns
    -------
    Certificate
        A cage proven with no certainly-free box yet is refined further, while levels remain,
        so that its certified volume and margins are positive where they can be.
    """
    t0 = time.perf_counter()
    grid = Grid() if grid is None else grid
    refinement = Refinement() if refinement is None else refinement
    geom = _geometry(polygon, formation)
    q = np.asarray(q, dtype=np.float64)
    if q.shape != (3,) or not np.all(np.isfinite(q)):
        raise CertifyError(f"configuration must be 3 finite numbers (x_mm, y_mm, θ_rad), got {q}")
    gap = clearance(geom.segments, geom.offsets, geom.finger_radius_mm, *q)
    if gap <= 0:
        raise CertifyError(
            f"configuration {q.tolist()} collides with the polygon (clearance {gap:.4f} mm); "
            f"only a collision-free configuration can be certified"
        )
    levels = refinement.levels(grid)
    part = _Partition(geom, grid, levels[0], levels[-1])
    proof, region, escape = _decide(part, q, refinement)
    elapsed = (time.perf_counter() - t0) * 1e3
    blocked = part.blocked_mm if proof == UNDECIDED else None
    return Certificate(proof, part.resolution, region, escape, elapsed, blocked)


def _decide(part: _Partition, q: np.ndarray, refinement: Refinement):
    """Refine the partition along the leaks of the non-wall component until q is proven
    caged or escaping, or the leak runs through finest-level boxes only.

    The first `_FRESH_ROUNDS` rounds search the whole component again and split one leak
    (`_fresh_round`); the later ones go on with a search kept from round to round and split
    several leaks each (`_kept_round`)."""
    sweep = None
    for n_round in range(refinement.max_rounds):
        if n_round < _FRESH_ROUNDS:
            answer = _fresh_round(part, q, refinement)
        else:
            sweep = _Sweep(part, q, refinement.max_boxes) if sweep is None else sweep
            answer = _kept_round(part, q, sweep, n_round - _FRESH_ROUNDS, refinement)
        if answer is not None:
            return answer
    return UNDECIDED, None, None


def _fresh_round(part: _Partition, q: np.ndarray, refinement: Refinement) -> tuple | None:
    """Search the non-wall component from q; a cage when it is exhausted, else the leak's
    exact escape or its split (None: go on)."""
    cap = refinement.max_boxes
    walls = part.search(part.owner(q)[None, :], connect26=True, cap=cap, weighted=True)
    if walls.outcome == _EXHAUSTED and len(walls.boxes):
        return CAGE, _polish(part, q, walls, refinement), None
    if walls.outcome != _REACHED_FAR:
        return UNDECIDED, None, None
    leak = walls.boxes[_chain(walls)]
    coarse = np.any((leak[:, 4] == UNCERTAIN) & (leak[:, 0] < part.finest))
    attempts = 1 if coarse else refinement.escape_chains
    escape = _exact_escape(part, q, walls, attempts=attempts, cap=cap, current=True)
    if escape is not None:
        return ESCAPE, None, escape
    if part.mark(leak, reach=refinement.leak_reach) == 0:
        if coarse:  # the window budget is spent: the last chance is an exact path
            escape = _exact_escape(part, q, walls, attempts=refinement.escape_chains, cap=cap)
            if escape is not None:
                return ESCAPE, None, escape
        return UNDECIDED, None, None
    return None


def _kept_round(
    part: _Partition, q: np.ndarray, sweep: _Sweep, k: int, refinement: Refinement
) -> tuple | None:
    """Go on with the kept search (`_Sweep`): each leak found is cut out (the uncertain
    boxes around its last splittable box taken out of the search) and the search goes on
    for another, up to 2^k leaks (at most `_LEAKS_PER_ROUND`); then they are all split and
    the search is refreshed. The first leak is tried for an exact escape. A cage when the
    search is exhausted without a leak (None: go on)."""
    cap = refinement.max_boxes
    leaks: list[np.ndarray] = []
    most = min(2**k, _LEAKS_PER_ROUND)
    while len(leaks) < most:
        walls = sweep.run()
        if walls.outcome != _REACHED_FAR:
            break
        leak = walls.boxes[_chain(walls)]
        splittable = leak[(leak[:, 4] == UNCERTAIN) & (leak[:, 0] < part.finest)]
        if not len(splittable):  # through floor boxes only: an exact escape or nothing
            # the kept search finds the next chains (with leaks cut out before this one, they
            # are put back once it is exhausted: then every way out crosses boxes left out)
            escape = _exact_escape(part, q, walls, attempts=refinement.escape_chains, cap=cap,
                                   current=True, sweep=sweep, blocked=not leaks)  # fmt: skip
            return (UNDECIDED, None, None) if escape is None else (ESCAPE, None, escape)
        if not leaks:
            escape = _exact_escape(part, q, walls, attempts=1, cap=cap, current=True)
            if escape is not None:
                return ESCAPE, None, escape
        leaks.append(leak)
        if len(leaks) < most:  # the way out: the uncertain boxes around its last box
            sweep.cut(part.around(splittable[-1:], reach=refinement.leak_reach))
    if walls.outcome == _CAPPED:
        return UNDECIDED, None, None
    if not leaks:
        if sweep.empty:
            return UNDECIDED, None, None
        return CAGE, _polish(part, q, sweep.component(), refinement), None
    if part.mark(np.concatenate(leaks), reach=refinement.leak_reach) == 0:
        # the window budget is spent: the last chance is an exact path
        escape = _exact_escape(part, q, walls, attempts=refinement.escape_chains, cap=cap)
        return (UNDECIDED, None, None) if escape is None else (ESCAPE, None, escape)
    sweep.refresh()
    return None


def _chain(search: _Search) -> np.ndarray:
    """Indices of the boxes from the seed to the far box found by `search`."""
    chain = []
    idx = search.far
    while idx >= 0:
        chain.append(idx)
        idx = int(search.parent[idx])
    return np.array(chain[::-1], dtype=np.int64)


def _polish(part: _Partition, q: np.ndarray, walls: _Search, refinement: Refinement) -> Region:
    """Refine a proven cage's component (it stays enclosed: its refinement only drops boxes)
    so that its certainly-free boxes, volume and margins grow, within the box budget."""
    best = walls
    for _ in range(refinement.polish_levels):
        if len(best.boxes) * 8 > refinement.polish_boxes:
            break
        if part.mark(best.boxes, reach=0) == 0:
            break
        again = part.search(part.owner(q)[None, :], connect26=True, cap=refinement.max_boxes)
        if again.outcome != _EXHAUSTED or not len(again.boxes):
            break
        best = again
    boxes = best.boxes
    return Region(part, boxes[:, :4], boxes[:, 4] == FREE)


@dataclass(frozen=True)
class Margins:
    """How far the object may move from a configuration before a finger may touch it or the
    cage may break, on the certified fine map: every configuration passed lies in a
    certainly-free box of the proven component.

    Attributes
    ----------
    translation_mm : float
        Any object translation up to this length (mm).
    rotation_deg : float
        Any object rotation about the hand centre up to this angle (deg).
    """

    translation_mm: float
    rotation_deg: float


def margins(region: Region, q: np.ndarray) -> Margins:
    """Certified margins at configuration q = (x_mm, y_mm, θ_rad) of `region`.

    Translating the object by v moves the formation by -v in the object's frame (θ fixed);
    rotating it about the hand centre by φ changes θ by -φ (position fixed). The margins are
    the distances from q to the complement of the certainly-free boxes along those motions.
    """
    lo, hi = region.partition.extents(region.boxes[region.free])
    return _margins(lo, hi, np.asarray(q, dtype=np.float64))


def _margins(lo: np.ndarray, hi: np.ndarray, q: np.ndarray) -> Margins:
    """Margins at q given the certainly-free boxes' corners (N, 3) (left unchanged)."""
    # θ intervals moved by whole turns to the one nearest q
    shift = 2 * np.pi * np.round((q[2] - 0.5 * (lo[:, 2] + hi[:, 2])) / (2 * np.pi))
    lo = np.column_stack([lo[:, :2], lo[:, 2] + shift])
    hi = np.column_stack([hi[:, :2], hi[:, 2] + shift])
    return Margins(_translation_margin(lo, hi, q), float(np.degrees(_rotation_margin(lo, hi, q))))


def _translation_margin(lo: np.ndarray, hi: np.ndarray, q: np.ndarray) -> float:
    """Distance from (x, y) to the complement of the free rectangles of slice θ = q[2]."""
    in_slice = (lo[:, 2] <= q[2]) & (q[2] <= hi[:, 2])
    rlo, rhi = lo[in_slice, :2], hi[in_slice, :2]
    if not len(rlo):
        return 0.0
    cell = float(np.min(rhi[:, 0] - rlo[:, 0]))
    x0, y0 = rlo.min(axis=0) - cell
    x1, y1 = rhi.max(axis=0) + cell
    n = np.ceil(np.array([x1 - x0, y1 - y0]) / cell).astype(int)
    a = np.round((rlo - [x0, y0]) / cell).astype(np.int64)
    b = np.round((rhi - [x0, y0]) / cell).astype(np.int64)
    u, v = np.nonzero(~_paint(n[0], n[1], a, b))
    cx0, cy0 = x0 + u * cell, y0 + v * cell
    dx = np.maximum(np.maximum(cx0 - q[0], q[0] - (cx0 + cell)), 0.0)
    dy = np.maximum(np.maximum(cy0 - q[1], q[1] - (cy0 + cell)), 0.0)
    return float(np.min(np.hypot(dx, dy)))


@numba.njit(cache=True)
def _paint(nx, ny, lo, hi):
    """(nx, ny) bool mask of the cells [lo, hi) (index rectangles, (R, 2) each) painted."""
    painted = np.zeros((nx, ny), dtype=np.bool_)
    for r in range(lo.shape[0]):
        painted[lo[r, 0] : hi[r, 0], lo[r, 1] : hi[r, 1]] = True
    return painted


def _rotation_margin(lo: np.ndarray, hi: np.ndarray, q: np.ndarray) -> float:
    """Angle (rad) from θ = q[2] to the ends of the free θ intervals over (x, y) = q[:2]."""
    column = np.all((lo[:, :2] <= q[:2]) & (q[:2] <= hi[:, :2]), axis=1)
    intervals = sorted(zip(lo[column, 2], hi[column, 2], strict=True))
    if not intervals:
        return 0.0
    # join overlapping intervals, then also with their copies a turn away
    merged: list[list[float]] = []
    for a, b in intervals + [(a + 2 * np.pi, b + 2 * np.pi) for a, b in intervals]:
        if merged and a <= merged[-1][1] + 1e-12:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    for a, b in merged:
        for turn in (0.0, 2 * np.pi):
            if a <= q[2] + turn <= b:
                if b - a >= 2 * np.pi:
                    return np.pi
                return float(min(q[2] + turn - a, b - q[2] - turn))
    return 0.0


def best_configuration(region: Region, *, candidates: int = 24) -> tuple[np.ndarray, Margins]:
    """The configuration of `region` with the largest certified margin.

    Among the centres of the certainly-free boxes, the `candidates` with the largest exact
    clearance are scored by min(translation, reach·rotation) (mm) and the best is returned.
    """
    part = region.partition
    boxes = region.boxes[region.free]
    if not len(boxes):
        raise CertifyError("the region has no certainly-free box to choose a configuration in")
    lo, hi = part.extents(boxes)
    centres = 0.5 * (lo + hi)
    centres[:, 2] %= 2 * np.pi
    g = part.geom
    clearance = _clearances(g.segments, g.offsets, g.finger_radius_mm, centres)
    order = np.argsort(-clearance, kind="stable")[:candidates]
    best, best_score = None, -np.inf
    for k in order:
        m = _margins(lo, hi, centres[k])
        score = min(m.translation_mm, g.reach_mm * np.radians(m.rotation_deg))
        if score > best_score:
            best, best_score = (centres[k], m), score
    return best


@numba.njit(cache=True)
def _clearances(segments, offsets, r_f, q):
    out = np.empty(q.shape[0])
    for n in range(q.shape[0]):
        out[n] = clearance(segments, offsets, r_f, q[n, 0], q[n, 1], q[n, 2])
    return out


def certify_verdict(
    polygon: Polygon,
    formation: Formation,
    result: CageResult,
    *,
    refinement: Refinement | None = None,
) -> dict:
    """The fields `cagepipe cage --certify` adds to a caging verdict: the largest region of
    `result`, seeded at its optimal configuration, certified (Certificate.to_json); "proof"
    is null when the coarse test found no region with a collision-free configuration."""
    from cagepipe.caging.clearance import optimal_configuration

    empty = {
        "proof": None,
        "certified_resolution_mm": None,
        "certified_resolution_deg": None,
        "certified_region_volume_mm2_rad": 0.0,
    }
    if not len(result.regions):
        return empty
    flat, region = result.region_boxes()
    seed = optimal_configuration(flat[region == 1], result.grid, formation, polygon)
    if seed.exact_clearance_mm <= 0:
        return empty
    q = np.array([seed.x_mm, seed.y_mm, seed.theta_rad])
    return certify(polygon, formation, q, grid=result.grid, refinement=refinement).to_json()
