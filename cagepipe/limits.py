"""The memory budget: a request whose estimated footprint exceeds it is refused up front.

Estimates are made where a request is validated (an options dataclass, a grid, a raster
window), before anything large is allocated, so that a grid, a sweep, a raster or a control
rate that would not fit is one clear error naming the figure, not a crash or a swap storm.
The budget is ``CAGEPIPE_MEMORY_MB`` (MiB) if set, else half the machine's physical memory.
"""

from __future__ import annotations

import os

from cagepipe.errors import ResourceLimitError

_MIB = 2**20


def memory_budget_bytes() -> int:
    """Bytes one verb may plan to allocate (``CAGEPIPE_MEMORY_MB``, else half of RAM)."""
    text = os.environ.get("CAGEPIPE_MEMORY_MB")
    if text:
        try:
            return int(float(text) * _MIB)
        except ValueError:
            raise ResourceLimitError(
                f"CAGEPIPE_MEMORY_MB = {text!r} is not a number of MiB"
            ) from None
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2
    except (ValueError, OSError):  # pragma: no cover - platforms without sysconf
        return 4096 * _MIB


def check_memory(what: str, n_bytes: float, *, fix: str) -> None:
    """ResourceLimitError unless `n_bytes` fits the budget.

    Parameters
    ----------
    what : str
        The input and the figure, e.g. ``"grid 10000 × 10000 × 10000 boxes"``.
    n_bytes : float
        Estimated peak allocation (bytes).
    fix : str
        What to change, e.g. ``"reduce --grid"``.
    """
    budget = memory_budget_bytes()
    if not n_bytes <= budget:  # also refuses NaN
        raise ResourceLimitError(
            f"{what} needs about {_human(n_bytes)}, more than the memory budget of "
            f"{_human(budget)} (CAGEPIPE_MEMORY_MB); {fix}"
        )


def _human(n_bytes: float) -> str:
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", _MIB)):
        if n_bytes >= size:
            return f"{n_bytes / size:.3g} {unit}"
    return f"{n_bytes / 1024:.3g} KiB"


GRID_BYTES_PER_BOX = 16
"""Peak bytes per C-space box of one caging test (obstacle bits, flood fill, int32 labels)."""

RASTER_BYTES_PER_CELL = 32
"""Peak bytes per meta-cell of an object's raster (cell centres and an exact distance field)."""


def check_grid_memory(nx: int, ny: int, ntheta: int, *, copies: int = 1) -> None:
    """Refuse a C-space grid (times `copies`, e.g. the widths of a hand map) over the budget."""
    boxes = float(nx) * float(ny) * float(ntheta)
    what = f"grid {nx} × {ny} × {ntheta} boxes"
    if copies > 1:
        what += f" at {copies} widths"
    check_memory(what, boxes * copies * GRID_BYTES_PER_BOX, fix="reduce --grid or the widths")


MAP_BYTES_PER_BOX = 2
"""Bytes per box and width a hand's C-space maps keep (cropped obstacle mask, writing it)."""

CAPTURE_BYTES_PER_BYTE = 2
"""Peak bytes per uncompressed byte of a capture, which is read whole (its decoded messages,
then its frames; measured 1.6 for 60 SR4000 frames)."""


def check_capture_memory(path: object, stored_bytes: int) -> None:
    """Refuse a capture whose uncompressed content (`stored_bytes`) would not fit the budget."""
    check_memory(
        f"{path}: capture of {stored_bytes / _MIB:.4g} MiB uncompressed",
        stored_bytes * CAPTURE_BYTES_PER_BYTE,
        fix="record fewer frames or split the capture",
    )
