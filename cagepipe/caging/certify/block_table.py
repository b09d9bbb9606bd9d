"""The partition's block table: block number of every allocated block of 8 × 8 × 8 boxes,
keyed by the block's index over all levels (a dense index, sparse in use: the fine levels'
index ranges are far too large to tabulate), in an open-addressing hash table.

`keys` holds the block indices (-1: empty slot), `blocks` their block number + 1; the size
is a power of two at least twice the most blocks a certification may allocate, so that no
table ever fills.
"""

from __future__ import annotations

import numba
import numpy as np

_MIX = -7046029254386353131  # 0x9E3779B97F4A7C15 (Fibonacci hashing) as an int64


def empty(most_blocks: int) -> tuple[np.ndarray, np.ndarray]:
    """(keys, blocks) of an empty table for up to `most_blocks` blocks."""
    size = 1 << max(10, int(2 * most_blocks - 1).bit_length())
    return np.full(size, -1, dtype=np.int64), np.zeros(size, dtype=np.int32)


@numba.njit(cache=True, inline="always")
def _home(keys, key):
    return ((key * _MIX) >> 32) & (keys.shape[0] - 1)


@numba.njit(cache=True, inline="always")
def find(keys, blocks, key):
    """Block number + 1 of block index `key`, 0 when it is not allocated."""
    mask = keys.shape[0] - 1
    h = _home(keys, key)
    while keys[h] != -1:
        if keys[h] == key:
            return np.int64(blocks[h])
        h = (h + 1) & mask
    return np.int64(0)


@numba.njit(cache=True)
def absent(keys, blocks, index):
    """(N,) bool: block indices `index` not allocated."""
    out = np.empty(index.shape[0], dtype=np.bool_)
    for n in range(index.shape[0]):
        out[n] = find(keys, blocks, index[n]) == 0
    return out


@numba.njit(cache=True)
def insert(keys, blocks, index, first):
    """Allocate the (absent) block indices `index` as blocks first + 1, first + 2, ..."""
    mask = keys.shape[0] - 1
    for n in range(index.shape[0]):
        h = _home(keys, index[n])
        while keys[h] != -1:
            h = (h + 1) & mask
        keys[h] = index[n]
        blocks[h] = first + 1 + n


def allocated(keys: np.ndarray, blocks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every allocated block: (N,) indices in increasing order and their block numbers + 1."""
    used = keys >= 0
    order = np.argsort(keys[used], kind="stable")
    return keys[used][order], blocks[used][order]
