"""The numba kernels over a mixed-resolution partition: box lookup and classification, the
boxes touching a box, and the best-first search.

The entry kernels take the partition as one structured argument (`PartitionArrays`) and
hand its arrays one by one to the functions of their loops; the kept search of
`caging.certify.sweep` adds its own (`sweep_kernels.KeptSearch`).
"""

from __future__ import annotations

import heapq
from typing import NamedTuple

import numba
import numpy as np

from cagepipe.caging.certify import block_table
from cagepipe.caging.certify.field import LatticeFrame, box_status

BLOCK = 8  # boxes are stored in blocks of 8 × 8 × 8 (t, i, j)


class Frame(NamedTuple):
    """The scalars of a partition (`PartitionArrays.frame`).

    Attributes
    ----------
    lattice : field.LatticeFrame
    finger_radius_mm : float
    delta_mm : float
        Walls are boxes where fingers thinner by δ collide (0: the true fingers).
    extent_mm, theta0_rad : float
        Box (t, i, j) of level ℓ starts at (-L + i·c_ℓ, -L + j·c_ℓ, θ₀ + t·Δθ_ℓ).
    coarsest, finest : int
        Levels the partition's boxes range over.
    centre_x_mm, centre_y_mm : float
        The polygon's centroid.
    far_reach_mm : float
        R_obj + reach + r_f: beyond it (plus a box) every configuration is free.
    """

    lattice: LatticeFrame
    finger_radius_mm: float
    delta_mm: float
    extent_mm: float
    theta0_rad: float
    coarsest: int
    finest: int
    centre_x_mm: float
    centre_y_mm: float
    far_reach_mm: float


class PartitionArrays(NamedTuple):
    """The partition of one certification as the kernels see it (`partition.Partition`).

    The entry kernels unpack it and hand its arrays one by one to the functions they call
    in their loops (`slot`, `status_of`, `final`, `touching`): numba counts a reference at
    every use of an array held in a tuple, and that cost the searches a factor of four.
    The classification arrays go in the order (segments, values, done, offsets, rho, exact,
    cell, dth), after the box store's (win, keys, blocks, dense, status[, split]).

    Attributes
    ----------
    win : (L + 1, 6) int64 ndarray
        Per level: (i0, blocks along i, j0, blocks along j, blocks along θ, first block index).
    keys : (T,) int64 ndarray
    blocks : (T,) int32 ndarray
    dense : (D,) int32 ndarray
        Block number + 1 of every allocated block of every level (`block_table`).
    status, split : (S,) int8 ndarray
        Per stored box: WALL, UNCERTAIN, FREE or -1 (not yet classified); split flag.
    stamp : (S,) int32 ndarray
        Visit stamp of `search`.
    visit : (S,) int32 ndarray
        1 + the kept search's row of a box, -1 cut out for the round, 0 otherwise.
    segments, values, done : ndarray
        The distance field's arrays (`field.DistanceField`).
    offsets : (K, 2) float64 ndarray
        Finger offsets (mm).
    rho : (L, K) float64 ndarray
        Margin ρ_k of finger k over a box of level ℓ (mm).
    exact : (L,) bool ndarray
        Levels classified on exact distances (the δ floor), not on the lattice.
    cell, dth : (L,) float64 ndarray
        Box side c_ℓ (mm) and θ box Δθ_ℓ (rad) of level ℓ.
    nth : (L,) int64 ndarray
        θ boxes in a turn at level ℓ.
    uncertain_cost : (L,) float64 ndarray
        What an uncertain box of level ℓ adds to a weighted search's cost (far above any
        distance, so that paths through fewer or finer uncertain boxes come first).
    frame : Frame
    """

    win: np.ndarray
    keys: np.ndarray
    blocks: np.ndarray
    dense: np.ndarray
    status: np.ndarray
    split: np.ndarray
    stamp: np.ndarray
    visit: np.ndarray
    segments: np.ndarray
    values: np.ndarray
    done: np.ndarray
    offsets: np.ndarray
    rho: np.ndarray
    exact: np.ndarray
    cell: np.ndarray
    dth: np.ndarray
    nth: np.ndarray
    uncertain_cost: np.ndarray
    frame: Frame


@numba.njit(cache=True, inline="always")
def slot(win, keys, blocks, dense, lv, t, i, j):
    """Storage index of box (lv, t, i, j), -1 when its block is not allocated."""
    ii = i - win[lv, 0]
    jj = j - win[lv, 2]
    if ii < 0 or jj < 0:
        return np.int64(-1)
    bi, bj = ii >> 3, jj >> 3
    if bi >= win[lv, 1] or bj >= win[lv, 3]:
        return np.int64(-1)
    index = win[lv, 5] + ((t >> 3) * win[lv, 1] + bi) * win[lv, 3] + bj
    block = block_table.find(keys, blocks, dense, index)
    if block == 0:
        return np.int64(-1)
    return (np.int64(block) - 1) * 512 + ((t & 7) * 8 + (ii & 7)) * 8 + (jj & 7)


@numba.njit(cache=True)
def status_of(
    win, keys, blocks, dense, status, segments, values, done, offsets, rho, exact, cell, dth, g,
    level, t, i, j,
):  # fmt: skip
    """Status (WALL, UNCERTAIN, FREE) of box (t, i, j) of `level`, cached in its window."""
    s = slot(win, keys, blocks, dense, level, t, i, j)
    if s >= 0 and status[s] >= 0:
        return np.int64(status[s])
    x = -g.extent_mm + (i + 0.5) * cell[level]
    y = -g.extent_mm + (j + 0.5) * cell[level]
    th = g.theta0_rad + (t + 0.5) * dth[level]
    st = box_status(segments, values, done, g.lattice, offsets, g.finger_radius_mm, rho, level,
                    g.delta_mm, exact[level], x, y, th)  # fmt: skip
    st = np.int64(st)
    if s >= 0:
        status[s] = st
    return st


@numba.njit(cache=True)
def final(
    win, keys, blocks, dense, status, split, segments, values, done, offsets, rho, exact, cell, dth,
    g, lv, t, i, j,
):  # fmt: skip
    """Status of box (lv, t, i, j), and whether it is a box of the partition's last level
    along its line (not split further)."""
    s = slot(win, keys, blocks, dense, lv, t, i, j)
    if s >= 0 and status[s] >= 0:
        st = np.int64(status[s])
    else:
        st = status_of(win, keys, blocks, dense, status, segments, values, done, offsets, rho,
                       exact, cell, dth, g, lv, t, i, j)  # fmt: skip
    if st != 1 or lv >= g.finest:
        return st, True
    return st, s < 0 or split[s] == 0


def final_of(p: PartitionArrays, lv: int, t: int, i: int, j: int) -> tuple[int, bool]:
    """`final` of box (lv, t, i, j) for Python callers."""
    return final(p.win, p.keys, p.blocks, p.dense, p.status, p.split, p.segments, p.values, p.done,
                 p.offsets, p.rho, p.exact, p.cell, p.dth, p.frame, lv, t, i, j)  # fmt: skip


@numba.njit(cache=True, inline="always")
def known(win, keys, blocks, dense, status, split, finest, lv, t, i, j):
    """(status, final) of box (lv, t, i, j) when already classified, else (-1, False)."""
    s = slot(win, keys, blocks, dense, lv, t, i, j)
    if s < 0 or status[s] < 0:
        return np.int64(-1), False
    st = np.int64(status[s])
    return st, st != 1 or lv >= finest or split[s] == 0


@numba.njit(cache=True, inline="always")
def holder(
    win, keys, blocks, dense, status, split, segments, values, done, offsets, rho, exact, cell, dth,
    g, m, tn, inb, jn,
):  # fmt: skip
    """(level, t, i, j) of the partition box at or above level m that holds box
    (m, tn, inb, jn) (an ancestor when a coarser box is not split along its line)."""
    start = m
    for a in range(g.coarsest, m):
        s = m - a
        st, fin = known(win, keys, blocks, dense, status, split, g.finest,
                        a, tn >> s, inb >> s, jn >> s)  # fmt: skip
        if st < 0:
            st, fin = final(win, keys, blocks, dense, status, split, segments, values, done,
                            offsets, rho, exact, cell, dth, g, a, tn >> s, inb >> s,
                            jn >> s)  # fmt: skip
        if fin:
            start = a
            break
    s = m - start
    return np.int64(start), tn >> s, inb >> s, jn >> s


@numba.njit(cache=True)
def search(p, seeds, connect26, cap, mark, weighted):
    """Best-first (outermost first) search over the boxes of a mixed-resolution partition.

    The partition starts from the boxes of level `coarsest`; an uncertain box flagged in
    `split` (and whose level is below `finest`) is replaced by its 8 children, recursively.
    connect26: boxes whose closures meet, over non-wall boxes; else boxes sharing a face
    patch, over certainly-free ones. Seeds are (level, t, i, j) rows of partition boxes.
    A box is visited when its `stamp` equals `mark` (boxes off the coarsest window are far).
    `weighted`: boxes reached through fewer uncertain boxes first (then outermost first).
    Returns (outcome, boxes (level, t, i, j, status), parent index per box, far box or -1).
    """
    win, keys, blocks, dense, status, split = p.win, p.keys, p.blocks, p.dense, p.status, p.split
    stamp, segments, values, done, offsets = p.stamp, p.segments, p.values, p.done, p.offsets
    rho, exact, cell, dth, nth = p.rho, p.exact, p.cell, p.dth, p.nth
    ucost, g = p.uncertain_cost, p.frame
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
        s = slot(win, keys, blocks, dense, lv, t, i, j)
        if s >= 0 and stamp[s] == mark:
            continue
        st = status_of(win, keys, blocks, dense, status, segments, values, done, offsets, rho,
                       exact, cell, dth, g, lv, t, i, j)  # fmt: skip
        if st < need:
            continue
        if s >= 0:
            stamp[s] = mark
        rows.append((lv, t, i, j, st))
        parent.append(np.int64(-1))
        cost.append(ucost[lv] if (weighted and st == 1) else 0.0)
        x = -g.extent_mm + (i + 0.5) * cell[lv] - g.centre_x_mm
        y = -g.extent_mm + (j + 0.5) * cell[lv] - g.centre_y_mm
        heapq.heappush(heap, (cost[-1] - np.hypot(x, y), np.int64(len(rows) - 1)))
    while len(heap) > 0:
        key, idx = heapq.heappop(heap)
        m, t, i, j, _ = rows[idx]
        if cost[idx] - key >= g.far_reach_mm + cell[m]:
            return 1, _pack(rows), _pack_parent(parent), idx
        if len(rows) > cap:
            return 2, _pack(rows), _pack_parent(parent), np.int64(-1)
        for dt in range(-1, 2):
            for di in range(-1, 2):
                for dj in range(-1, 2):
                    nz = (dt != 0) + (di != 0) + (dj != 0)
                    if nz == 0 or (not connect26 and nz > 1):
                        continue
                    box = holder(win, keys, blocks, dense, status, split, segments, values, done,
                                 offsets, rho, exact, cell, dth, g, m, (t + dt) % nth[m], i + di,
                                 j + dj)  # fmt: skip
                    stack.append(box)
                    while len(stack) > 0:
                        lb, tb, ib, jb = stack.pop()
                        st, fin = known(win, keys, blocks, dense, status, split, g.finest,
                                        lb, tb, ib, jb)  # fmt: skip
                        if st < 0:
                            st, fin = final(win, keys, blocks, dense, status, split, segments,
                                            values, done, offsets, rho, exact, cell, dth, g, lb, tb,
                                            ib, jb)  # fmt: skip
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
                        s = slot(win, keys, blocks, dense, lb, tb, ib, jb)
                        if s >= 0:
                            if stamp[s] == mark:
                                continue
                            stamp[s] = mark
                        rows.append((lb, tb, ib, jb, st))
                        parent.append(np.int64(idx))
                        step = ucost[lb] if (weighted and st == 1) else 0.0
                        cost.append(cost[idx] + step)
                        x = -g.extent_mm + (ib + 0.5) * cell[lb] - g.centre_x_mm
                        y = -g.extent_mm + (jb + 0.5) * cell[lb] - g.centre_y_mm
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
def slots(p, boxes):
    """Storage index of each box (level, t, i, j), -1 when its block is not allocated."""
    win, keys, blocks, dense = p.win, p.keys, p.blocks, p.dense
    out = np.empty(boxes.shape[0], dtype=np.int64)
    for n in range(boxes.shape[0]):
        out[n] = slot(win, keys, blocks, dense, boxes[n, 0], boxes[n, 1], boxes[n, 2], boxes[n, 3])
    return out


@numba.njit(cache=True)
def mark_split(p, boxes):
    """Flag boxes (level, t, i, j) as split when they and their children lie in their
    levels' windows; returns how many were new."""
    win, keys, blocks, dense, split = p.win, p.keys, p.blocks, p.dense, p.split
    new = 0
    for n in range(boxes.shape[0]):
        lv, t, i, j = boxes[n, 0], boxes[n, 1], boxes[n, 2], boxes[n, 3]
        s = slot(win, keys, blocks, dense, lv, t, i, j)
        if s < 0 or slot(win, keys, blocks, dense, lv + 1, 2 * t, 2 * i, 2 * j) < 0:
            continue
        if slot(win, keys, blocks, dense, lv + 1, 2 * t + 1, 2 * i + 1, 2 * j + 1) < 0:
            continue
        if split[s] == 0:
            split[s] = 1
            new += 1
    return new
