"""The partition's block table: block number of every allocated block of 8 × 8 × 8 boxes,
keyed by the block's index over all levels (a dense index, sparse in use).

Indices below the dense part's size (the coarse levels, where most lookups fall) are read
from a plain array, `dense`; the fine levels' index ranges are far too large to tabulate, so
their blocks go in an open-addressing hash table: `keys` holds the block indices (-1: empty
slot), `blocks` their block number + 1; its size is a power of two at least twice the most
blocks a certification may allocate, so that it never fills.
"""

from __future__ import annotations

import numba
import numpy as np

_MIX = -7046029254386353131  # 0x9E3779B97F4A7C15 (Fibonacci hashing) as an int64
DENSE_MAX = 1 << 22
"""Most block indices tabulated densely (16 MiB of int32, touched only where used)."""


def empty(most_blocks: int, n_index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(keys, blocks, dense) of an empty table for up to `most_blocks` blocks of the block
    indices 0 … n_index − 1."""
    size = 1 << max(10, int(2 * most_blocks - 1).bit_length())
    dense = np.zeros(min(int(n_index), DENSE_MAX), dtype=np.int32)
    return np.full(size, -1, dtype=np.int64), np.zeros(size, dtype=np.int32), dense


@numba.njit(cache=True, inline="always")
def _home(keys, key):
    return ((key * _MIX) >> 32) & (keys.shape[0] - 1)


@numba.njit(cache=True, inline="always")
def find(keys, blocks, dense, key):
    """Block number + 1 of block index `key`, 0 when it is not allocated."""
    if key < dense.shape[0]:
        return np.int64(dense[key])
    mask = keys.shape[0] - 1
    h = _home(keys, key)
    while keys[h] != -1:
        if keys[h] == key:
            return np.int64(blocks[h])
        h = (h + 1) & mask
    return np.int64(0)


@numba.njit(cache=True)
def absent(keys, blocks, dense, index):
    """(N,) bool: block indices `index` not allocated."""
    out = np.empty(index.shape[0], dtype=np.bool_)
    for n in range(index.shape[0]):
        out[n] = find(keys, blocks, dense, index[n]) == 0
    return out


@numba.njit(cache=True)
def insert(keys, blocks, dense, index, first):
    """Allocate the (absent) block indices `index` as blocks first + 1, first + 2, ..."""
    mask = keys.shape[0] - 1
    for n in range(index.shape[0]):
        if index[n] < dense.shape[0]:
            dense[index[n]] = first + 1 + n
            continue
        h = _home(keys, index[n])
        while keys[h] != -1:
            h = (h + 1) & mask
        keys[h] = index[n]
        blocks[h] = first + 1 + n


def allocated(
    keys: np.ndarray, blocks: np.ndarray, dense: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Every allocated block: (N,) indices in increasing order and their block numbers + 1."""
    near = np.flatnonzero(dense)
    used = keys >= 0
    order = np.argsort(keys[used], kind="stable")
    index = np.concatenate([near.astype(np.int64), keys[used][order]])
    return index, np.concatenate([dense[near], blocks[used][order]])
