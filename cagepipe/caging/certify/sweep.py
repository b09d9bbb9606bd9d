"""The weighted search of one certification, kept from round to round (`Sweep`)."""

from __future__ import annotations

import numpy as np

from cagepipe.caging.certify import sweep_kernels
from cagepipe.caging.certify.partition import EXHAUSTED, Partition, Search
from cagepipe.caging.certify.sweep_kernels import FULL, KeptSearch, heap_push, room


class Sweep:
    """The weighted search of one certification, kept from round to round: a round goes on
    from where the last one stopped and searches again only what the splits changed (the
    rows of split boxes and every row reached through them are dropped, and the kept rows
    that touch them are expanded again).

    Its rows are closed under adjacency when the search is exhausted (every kept row was
    expanded after its last change), so an exhausted search without a far box proves the
    cage of every box it holds: q's component and, after rows were dropped, possibly a few
    pieces cut off from it (caged as well)."""

    def __init__(self, part: Partition, q: np.ndarray, cap: int) -> None:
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

    def _kept(self) -> KeptSearch:
        return KeptSearch(self.rows, self.parent, self.cost, self.alive, self.waiting,
                          self.heap_key, self.heap_row, self.state)  # fmt: skip

    def _grow(self) -> None:
        def bigger(a: np.ndarray) -> np.ndarray:
            out = np.zeros((2 * len(a), *a.shape[1:]), dtype=a.dtype)
            out[: len(a)] = a
            return out

        most = int(room(self.part.coarsest, self.part.finest))
        if self.state[0] + most > len(self.rows):
            self.rows, self.parent, self.cost, self.alive, self.waiting = map(
                bigger, (self.rows, self.parent, self.cost, self.alive, self.waiting)
            )
        if self.state[1] + most > len(self.heap_key):
            self.heap_key, self.heap_row = bigger(self.heap_key), bigger(self.heap_row)

    def run(self) -> Search:
        """Search on until a far box (its chain in `Search.far`), exhaustion or the cap."""
        p = self.part
        seed = p.owner(self.q)[None, :]  # skipped while its row is kept
        while True:
            self._grow()
            outcome, far = sweep_kernels.sweep(p.arrays(), self._kept(), seed, self.cap)
            if outcome != FULL:
                break
        n = int(self.state[0])
        return Search(int(outcome), self.rows[:n], self.parent[:n], int(far))

    @property
    def empty(self) -> bool:
        """No row is kept."""
        return self.state[2] == 0

    def component(self) -> Search:
        """The exhausted search's boxes as a search result (kept rows only)."""
        keep = np.flatnonzero(self.alive[: self.state[0]])
        return Search(EXHAUSTED, self.rows[keep], np.full(len(keep), -1), -1)

    def _drop(self, cut: np.ndarray, *, splits: bool, any_status: bool = False) -> np.ndarray:
        while len(self.heap_key) < self.state[1] + self.state[0] + 1:
            self.heap_key = np.concatenate([self.heap_key, np.zeros_like(self.heap_key)])
            self.heap_row = np.concatenate([self.heap_row, np.zeros_like(self.heap_row)])
        cut = np.ascontiguousarray(cut, dtype=np.int64).reshape(-1, 4)
        return sweep_kernels.repair(self.part.arrays(), self._kept(), cut, any_status, splits)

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
            self.state[1] = heap_push(self.heap_key, self.heap_row, int(self.state[1]),
                                      float(key), int(row))  # fmt: skip

    def refresh(self) -> None:
        """After splits: put the cut boxes back (`put_back`) and drop the rows of split
        boxes (and what was reached through them)."""
        self.put_back()
        self._drop(np.zeros((0, 4), dtype=np.int64), splits=True)
