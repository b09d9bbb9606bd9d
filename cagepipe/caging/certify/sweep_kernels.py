"""The numba kernels of the kept search (`caging.certify.sweep`): go on with it, repair it
after boxes were cut out or split, and the boxes touching a box. The search's arrays are one
structured argument (`KeptSearch`), beside the partition's (`kernels.PartitionArrays`)."""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from cagepipe.caging.certify.kernels import final, holder, known, slot, status_of

FULL = 3  # `sweep` ran out of room in its arrays: grow them and call it again


class KeptSearch(NamedTuple):
    """The weighted best-first search kept from round to round (N rows, H heap entries).

    Attributes
    ----------
    rows : (N, 5) int64 ndarray
        (level, t, i, j, status) of every box reached.
    parent : (N,) int64 ndarray
        The row a box was reached from, -1 for a seed.
    cost : (N,) float64 ndarray
        `uncertain_cost` of each uncertain box on the way from the seed.
    alive, waiting : (N,) bool ndarray
        Row kept; row met a box cut out for the round (expanded again when it is put back).
    heap_key : (H,) float64 ndarray
    heap_row : (H,) int64 ndarray
        Binary heap of (cost − distance from the centroid, row).
    state : (3,) int64 ndarray
        Rows used, heap entries used, alive rows.
    """

    rows: np.ndarray
    parent: np.ndarray
    cost: np.ndarray
    alive: np.ndarray
    waiting: np.ndarray
    heap_key: np.ndarray
    heap_row: np.ndarray
    state: np.ndarray


@numba.njit(cache=True)
def room(coarsest, finest):
    """Most partition boxes that can touch one box (its faces, edges and corners split down
    to the finest level): the rows and heap entries one expansion may add."""
    d = finest - coarsest
    return 6 * 4**d + 12 * 2**d + 8


@numba.njit(cache=True)
def touching(
    win,
    keys,
    blocks,
    dense,
    status,
    split,
    segments,
    values,
    done,
    offsets,
    rho,
    exact,
    cell,
    dth,
    nth,
    g,
    m,
    t,
    i,
    j,
    out,
    stack,
):
    """Write to `out` (rows level, t, i, j, status) the partition boxes whose closures meet
    box (m, t, i, j) (26 directions; a neighbour may be coarser or finer), in the order
    `search` visits them; returns how many (at most `room`). `stack`: (`room`, 4) scratch.
    The partition's arrays come one by one (`PartitionArrays`), its scalars as `g`."""
    count = 0
    for dt in range(-1, 2):
        for di in range(-1, 2):
            for dj in range(-1, 2):
                if dt == 0 and di == 0 and dj == 0:
                    continue
                start, ts, is_, js = holder(win, keys, blocks, dense, status, split, segments,
                                            values, done, offsets, rho, exact, cell, dth, g, m,
                                            (t + dt) % nth[m], i + di, j + dj)  # fmt: skip
                stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3] = start, ts, is_, js
                depth = 1
                while depth > 0:
                    depth -= 1
                    lb, tb = stack[depth, 0], stack[depth, 1]
                    ib, jb = stack[depth, 2], stack[depth, 3]
                    st, fin = known(win, keys, blocks, dense, status, split, g.finest,
                                    lb, tb, ib, jb)  # fmt: skip
                    if st < 0:
                        st, fin = final(win, keys, blocks, dense, status, split, segments, values,
                                        done, offsets, rho, exact, cell, dth, g, lb, tb, ib,
                                        jb)  # fmt: skip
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
def heap_push(keys, rows, size, key, row):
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


@numba.njit(cache=True)
def sweep(p, k, seeds, cap):
    """Go on with the weighted best-first search of non-wall boxes (26-connected) kept in
    k.rows/parent/cost/alive[:k.state[0]] and its heap[:k.state[1]] (`kernels.search`'s
    order: fewest uncertain boxes, then outermost first); k.state[2] counts the alive rows.
    A row that meets a box cut out for the round (visit -1) is flagged `waiting`.
    Returns (outcome, far row or -1); FULL when the arrays lack room (nothing lost)."""
    win, keys, blocks, dense, status, split = p.win, p.keys, p.blocks, p.dense, p.status, p.split
    visit, segments, values, done, offsets = p.visit, p.segments, p.values, p.done, p.offsets
    rho, exact, cell, dth, nth = p.rho, p.exact, p.cell, p.dth, p.nth
    ucost, g = p.uncertain_cost, p.frame
    rows, parent, cost, alive, waiting = k.rows, k.parent, k.cost, k.alive, k.waiting
    heap_key, heap_row = k.heap_key, k.heap_row
    n, hn, count = k.state[0], k.state[1], k.state[2]
    for s in range(seeds.shape[0]):
        lv, t, i, j = seeds[s, 0], seeds[s, 1], seeds[s, 2], seeds[s, 3]
        sl = slot(win, keys, blocks, dense, lv, t, i, j)
        if (sl >= 0 and visit[sl] != 0) or n + 1 > rows.shape[0]:
            continue
        st = status_of(win, keys, blocks, dense, status, segments, values, done, offsets, rho,
                       exact, cell, dth, g, lv, t, i, j)  # fmt: skip
        if st < 1:
            continue
        rows[n, 0], rows[n, 1], rows[n, 2], rows[n, 3], rows[n, 4] = lv, t, i, j, st
        parent[n], alive[n], waiting[n] = -1, True, False
        cost[n] = ucost[lv] if st == 1 else 0.0
        if sl >= 0:
            visit[sl] = n + 1
        x = -g.extent_mm + (i + 0.5) * cell[lv] - g.centre_x_mm
        y = -g.extent_mm + (j + 0.5) * cell[lv] - g.centre_y_mm
        hn = heap_push(heap_key, heap_row, hn, cost[n] - np.hypot(x, y), np.int64(n))
        n += 1
        count += 1
    most = room(g.coarsest, g.finest)
    found = np.empty((most, 5), dtype=np.int64)
    stack = np.empty((most, 4), dtype=np.int64)
    outcome, far = 0, np.int64(-1)
    while hn > 0:
        if n + most > rows.shape[0] or hn + most > heap_key.shape[0]:
            outcome = FULL
            break
        key, idx, hn = _heap_pop(heap_key, heap_row, hn)
        if not alive[idx]:
            continue
        m, t, i, j = rows[idx, 0], rows[idx, 1], rows[idx, 2], rows[idx, 3]
        if cost[idx] - key >= g.far_reach_mm + cell[m]:
            outcome, far = 1, idx
            break
        if count > cap:
            hn = heap_push(heap_key, heap_row, hn, key, idx)
            outcome = 2
            break
        n_touch = touching(win, keys, blocks, dense, status, split, segments, values, done, offsets,
                           rho, exact, cell, dth, nth, g, m, t, i, j, found, stack)  # fmt: skip
        for f in range(n_touch):
            lb, tb, ib, jb, st = found[f, 0], found[f, 1], found[f, 2], found[f, 3], found[f, 4]
            if st < 1:
                continue
            sl = slot(win, keys, blocks, dense, lb, tb, ib, jb)
            if sl >= 0:
                if visit[sl] == -1:
                    waiting[idx] = True
                if visit[sl] != 0:
                    continue
                visit[sl] = n + 1
            rows[n, 0], rows[n, 1], rows[n, 2], rows[n, 3], rows[n, 4] = lb, tb, ib, jb, st
            parent[n], alive[n], waiting[n] = idx, True, False
            cost[n] = cost[idx] + (ucost[lb] if st == 1 else 0.0)
            x = -g.extent_mm + (ib + 0.5) * cell[lb] - g.centre_x_mm
            y = -g.extent_mm + (jb + 0.5) * cell[lb] - g.centre_y_mm
            hn = heap_push(heap_key, heap_row, hn, cost[n] - np.hypot(x, y), np.int64(n))
            n += 1
            count += 1
    k.state[0], k.state[1], k.state[2] = n, hn, count
    return outcome, far


@numba.njit(cache=True)
def repair(p, k, cut, any_status, splits):
    """Drop from the kept search the rows of the uncertain boxes in `cut` (of any status
    with `any_status`; then cut out for the round: visit -1), with `splits` also those of
    boxes split since (no longer partition boxes), and every row reached through a dropped
    one; the kept rows that touch a dropped box are pushed on the heap again (expanded
    again, they find what replaced it). Returns the slots cut out."""
    win, keys, blocks, dense, status, split = p.win, p.keys, p.blocks, p.dense, p.status, p.split
    visit, segments, values, done, offsets = p.visit, p.segments, p.values, p.done, p.offsets
    rho, exact, cell, dth, nth = p.rho, p.exact, p.cell, p.dth, p.nth
    g = p.frame
    rows, parent, cost, alive = k.rows, k.parent, k.cost, k.alive
    n, hn = k.state[0], k.state[1]
    dropped = np.zeros(n, dtype=np.bool_)
    blocked = [np.int64(0) for _ in range(0)]
    first = n
    for c in range(cut.shape[0]):
        sl = slot(win, keys, blocks, dense, cut[c, 0], cut[c, 1], cut[c, 2], cut[c, 3])
        if sl < 0 or visit[sl] == -1:
            continue
        if not any_status and (status[sl] == 0 or status[sl] == 2):
            continue
        if visit[sl] > 0:
            dropped[visit[sl] - 1] = True
            first = min(first, visit[sl] - 1)
        visit[sl] = -1
        blocked.append(sl)
    if splits:
        for r in range(n):
            if not alive[r] or rows[r, 4] != 1 or rows[r, 0] >= g.finest:
                continue
            sl = slot(win, keys, blocks, dense, rows[r, 0], rows[r, 1], rows[r, 2], rows[r, 3])
            if sl >= 0 and split[sl] != 0:
                dropped[r] = True
                first = min(first, r)
    for r in range(first, n):
        if alive[r] and not dropped[r] and parent[r] >= 0 and dropped[parent[r]]:
            dropped[r] = True
    for r in range(first, n):
        if not dropped[r]:
            continue
        alive[r] = False
        k.state[2] -= 1
        sl = slot(win, keys, blocks, dense, rows[r, 0], rows[r, 1], rows[r, 2], rows[r, 3])
        if sl >= 0 and visit[sl] == r + 1:
            visit[sl] = 0
    queued = np.zeros(n, dtype=np.bool_)
    most = room(g.coarsest, g.finest)
    found = np.empty((most, 5), dtype=np.int64)
    stack = np.empty((most, 4), dtype=np.int64)
    for d in range(first, n):
        if not dropped[d]:
            continue
        n_touch = touching(win, keys, blocks, dense, status, split, segments, values, done, offsets,
                           rho, exact, cell, dth, nth, g, rows[d, 0], rows[d, 1], rows[d, 2],
                           rows[d, 3], found, stack)  # fmt: skip
        for f in range(n_touch):
            lb, tb, ib, jb = found[f, 0], found[f, 1], found[f, 2], found[f, 3]
            sl = slot(win, keys, blocks, dense, lb, tb, ib, jb)
            if sl < 0 or visit[sl] <= 0:
                continue
            r = visit[sl] - 1
            if not alive[r] or queued[r] or hn >= k.heap_key.shape[0]:
                continue
            queued[r] = True
            x = -g.extent_mm + (ib + 0.5) * cell[lb] - g.centre_x_mm
            y = -g.extent_mm + (jb + 0.5) * cell[lb] - g.centre_y_mm
            hn = heap_push(k.heap_key, k.heap_row, hn, cost[r] - np.hypot(x, y), np.int64(r))
    k.state[1] = hn
    out = np.empty(len(blocked), dtype=np.int64)
    for b in range(len(blocked)):
        out[b] = blocked[b]
    return out
