"""The partition of one certification: levels coarsest..finest of boxes, their statuses in
blocks of 8 × 8 × 8 allocated where a coarser box is split, and the searches over it.

Over a box of level ℓ, finger k's centre stays within ρ_k = (c_ℓ/2)·√2 + 2|f_k|·sin(Δθ_ℓ/4)
of where the box centre puts it; with the lattice error added, a box is a wall, certainly
free or uncertain by the signed distance at the box centre's finger positions
(`field.box_status`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cagepipe.caging.certify import block_table, kernels
from cagepipe.caging.certify.field import Geometry, distance_field
from cagepipe.caging.certify.kernels import BLOCK, Frame, PartitionArrays
from cagepipe.caging.certify.levels import UNCERTAIN, WALL, Level
from cagepipe.caging.cspace import Grid

EXHAUSTED, REACHED_FAR, CAPPED = 0, 1, 2
_WINDOW_BOXES = 12_000_000  # boxes of all levels' windows of one certification together
_RECENT_LEAKS = 8  # leaks kept for a last exact path (`Partition.remember_leak`)


@dataclass(frozen=True, eq=False)
class Search:
    """A search's outcome (EXHAUSTED, REACHED_FAR, CAPPED), its boxes (N, 5: level, t, i, j,
    status), each box's parent row (N,) and the far box's row (-1 when none)."""

    outcome: int
    boxes: np.ndarray
    parent: np.ndarray
    far: int

    def chain(self) -> np.ndarray:
        """Indices of the boxes from the seed to the far box."""
        chain = []
        idx = self.far
        while idx >= 0:
            chain.append(idx)
            idx = int(self.parent[idx])
        return np.array(chain[::-1], dtype=np.int64)


class Partition:
    """The levels coarsest..finest of one certification and their box statuses.

    Boxes are stored in blocks of 8 × 8 × 8 (t, i, j) per level: status (-1 not yet
    classified), split flag, visit stamp. Every block of the coarsest level nearer than
    R_far to the centroid is allocated; a finer level's block is allocated when a box of the
    coarser level is split into it, up to _WINDOW_BOXES boxes in all."""

    def __init__(
        self, geom: Geometry, grid: Grid, coarsest: int, finest: int, delta_mm: float | None
    ) -> None:
        # levels 0..finest are tabulated; boxes start at `coarsest`
        self.geom = geom
        self.delta_mm = 0.0 if delta_mm is None else float(delta_mm)
        self.exact = np.zeros(finest + 1, dtype=bool)
        self.exact[finest] = delta_mm is not None  # the δ floor: ρ alone ≤ (c - 1)·δ/2
        # with δ, a finer uncertain box costs less (a quarter a level): a leak once split is
        # searched again first, down to the floor (any floor leak decides), not the next one
        depth = np.arange(finest + 1) - coarsest
        self.uncertain_cost = np.full(finest + 1, 1e4) if delta_mm is None else 1e8 / 4.0**depth
        self.levels = [Level.of(grid, m) for m in range(finest + 1)]
        self.coarsest = coarsest
        self.finest = finest
        self.rho = np.array([lv.margins_mm(geom.offsets) for lv in self.levels])
        self.cell = np.array([lv.cell_mm for lv in self.levels])
        self.dth = np.array([lv.dtheta_rad for lv in self.levels])
        self.nth = np.array([lv.ntheta for lv in self.levels], dtype=np.int64)
        self.field = distance_field(geom, float(self.rho[coarsest].max()))
        g = geom
        self.far_reach = g.object_radius_mm + g.reach_mm + g.finger_radius_mm
        lv = self.levels[coarsest]
        span = self.far_reach + 3 * lv.cell_mm
        lo = np.floor((g.centre - span + lv.extent_mm) / lv.cell_mm).astype(np.int64)
        hi = np.floor((g.centre + span + lv.extent_mm) / lv.cell_mm).astype(np.int64)
        n_blocks = -(-(hi - lo + 1) // BLOCK)
        # level m ≥ coarsest covers the coarsest range refined 2^(m - coarsest) times
        self.win = np.zeros((finest + 2, 6), dtype=np.int64)  # one spare, empty level
        offset = 0
        for m in range(coarsest, finest + 1):
            s = 2 ** (m - coarsest)
            nbt = -(-int(self.nth[m]) // BLOCK)
            self.win[m] = (lo[0] * s, n_blocks[0] * s, lo[1] * s, n_blocks[1] * s, nbt, offset)
            offset += int(nbt * n_blocks[0] * s * n_blocks[1] * s)
        first = self.win[coarsest]
        n0 = int(first[1] * first[3] * first[4])
        self.table = block_table.empty(max(n0, _WINDOW_BOXES // 512), offset)
        block_table.insert(*self.table, first[5] + np.arange(n0, dtype=np.int64), 0)
        self.deepest = coarsest
        self.blocks = n0
        self.status = np.full(n0 * 512, -1, dtype=np.int8)
        self.split = np.zeros(n0 * 512, dtype=np.int8)
        self.stamp = np.zeros(n0 * 512, dtype=np.int32)
        self.stamps = 0
        self.visit = np.zeros(n0 * 512, dtype=np.int32)  # the kept search's rows (sweep.Sweep)
        self.found: dict = {}  # box → configuration found in it by the exact escape search
        self.blocked_mm: float | None = None  # see Certificate.blocked_clearance_mm
        self.marginal_gap_mm: float | None = None  # see Certificate.marginal_gap_mm
        self.recent_leaks: list[Search] = []  # the last few leaks' chains (`remember_leak`)

    def remember_leak(self, leak: np.ndarray) -> None:
        """Keep a leak's chain of boxes (N, 5, from q's box to a far one) among the last
        `_RECENT_LEAKS`, for a last exact path when the rounds stop undecided."""
        n = len(leak)
        chain = Search(REACHED_FAR, leak.copy(), np.arange(n, dtype=np.int64) - 1, n - 1)
        self.recent_leaks = [*self.recent_leaks[1 - _RECENT_LEAKS :], chain]

    def _table_index(self, boxes: np.ndarray) -> np.ndarray:
        """Block index (`block_table`) of boxes (level, t, i, j) (-1 off the levels)."""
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
        index = index[block_table.absent(*self.table, index)]
        room = _WINDOW_BOXES // 512 - self.blocks
        index = index[: max(room, 0)]
        if not len(index):
            return
        block_table.insert(*self.table, index, self.blocks)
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
        return kernels.mark_split(self.arrays(), boxes)

    def exclude(self, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Take boxes (level, t, i, j) as walls until `restore`; returns their slots and
        statuses."""
        slots = kernels.slots(self.arrays(), np.asarray(boxes, dtype=np.int64))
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
        index, number = block_table.allocated(*self.table)
        for m in range(self.coarsest, self.finest + 1):
            w = self.win[m]
            lo, hi = np.searchsorted(index, [w[5], w[5] + w[1] * w[3] * w[4]])
            flat, part = index[lo:hi] - w[5], number[lo:hi]
            bt, rest = np.divmod(flat, w[1] * w[3])
            bi, bj = np.divmod(rest, w[3])
            u = np.arange(512)
            t = (bt[:, None] * 8 + u // 64).ravel()
            i = (w[0] + bi[:, None] * 8 + (u // 8) % 8).ravel()
            j = (w[2] + bj[:, None] * 8 + u % 8).ravel()
            slot = ((part.astype(np.int64) - 1)[:, None] * 512 + u).ravel()
            keep = self.status[slot] >= 0
            rows.append(np.column_stack([np.full(keep.sum(), m), t[keep], i[keep], j[keep],
                                         self.status[slot[keep]]]))  # fmt: skip
        out = np.concatenate(rows).astype(np.int64)
        return out[:, :4], out[:, 4]

    def arrays(self) -> PartitionArrays:
        """The partition as the kernels see it (its arrays as they are now)."""
        g, f = self.geom, self.field
        frame = Frame(
            f.frame,
            g.finger_radius_mm,
            self.delta_mm,
            self.levels[0].extent_mm,
            self.levels[0].theta0_rad,
            self.coarsest,
            self.finest,
            float(g.centre[0]),
            float(g.centre[1]),
            self.far_reach,
        )
        keys, blocks, dense = self.table
        return PartitionArrays(
            self.win, keys, blocks, dense, self.status, self.split, self.stamp, self.visit,
            f.segments, f.values, f.done, g.offsets, self.rho, self.exact, self.cell, self.dth,
            self.nth, self.uncertain_cost, frame,
        )  # fmt: skip

    def owner(self, q: np.ndarray) -> np.ndarray:
        """(level, t, i, j) of the partition box holding configuration q."""
        arrays = self.arrays()
        for m in range(self.coarsest, self.finest + 1):
            t, i, j = self.levels[m].box_of(q)
            _, final = kernels.final_of(arrays, m, t, i, j)
            if final:
                return np.array([m, t, i, j], dtype=np.int64)
        raise AssertionError("unreachable")

    def search(
        self, seeds: np.ndarray, *, connect26: bool, cap: int, weighted: bool = False
    ) -> Search:
        """A fresh best-first search from `seeds` (`kernels.search`)."""
        self.stamps += 1
        outcome, rows, parent, far = kernels.search(
            self.arrays(),
            np.asarray(seeds, dtype=np.int64).reshape(-1, 4),
            connect26,
            cap,
            np.int32(self.stamps),
            weighted,
        )
        return Search(int(outcome), rows, parent, int(far))

    def extents(self, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) low and high corners (x_mm, y_mm, θ_rad) of boxes (level, t, i, j, ...)."""
        lv, t, i, j = boxes[:, 0], boxes[:, 1], boxes[:, 2], boxes[:, 3]
        c, d = self.cell[lv], self.dth[lv]
        ext, th0 = self.levels[0].extent_mm, self.levels[0].theta0_rad
        lo = np.stack([-ext + i * c, -ext + j * c, th0 + t * d], axis=-1)
        return lo, lo + np.stack([c, c, d], axis=-1)
