"""The `.rrd` file of one stage and item, and the drawing helpers every stream shares.

One `.rrd` per stage and item (`results/rerun/{stage}/{item}.rrd`), application id `cagepipe`,
recording id = the item id, so the files of one item open together as one recording.
`RERUN=off` in the environment turns logging off (the functions then receive None and return).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from cagepipe.files import atomic_path, signals_deferred

APPLICATION_ID = "cagepipe"


def logging_enabled() -> bool:
    """False when the environment sets RERUN=off (or 0/false/no)."""
    return os.environ.get("RERUN", "on").strip().lower() not in {"off", "0", "false", "no"}


@contextlib.contextmanager
def recording(
    path: str | Path, item_id: str, blueprint: rrb.Blueprint | None = None
) -> Iterator[rr.RecordingStream | None]:
    """Open the `.rrd` of one stage and item; written atomically when the block ends.

    Yields None (and writes nothing) when logging is off.
    """
    if not logging_enabled():
        yield None
        return
    with atomic_path(path) as tmp:
        with signals_deferred():  # a signal inside the constructor leaves a half-built stream
            rec = rr.RecordingStream(APPLICATION_ID, recording_id=item_id)
            rec.save(tmp, default_blueprint=blueprint)
        try:
            yield rec
        finally:
            with signals_deferred():  # cut between flush and disconnect, rerun warns on stderr
                rec.flush()
                rec.disconnect()


def circle_strip(radius_mm: float, centre_mm=(0.0, 0.0), n: int = 96) -> np.ndarray:
    """Closed (n+1, 2) polyline of a circle, for drawing."""
    a = np.linspace(0.0, 2.0 * np.pi, n + 1)
    return np.c_[centre_mm[0] + radius_mm * np.cos(a), centre_mm[1] + radius_mm * np.sin(a)]


def closed(vertices: np.ndarray) -> np.ndarray:
    """The vertex loop with its first vertex repeated at the end."""
    v = np.asarray(vertices)
    return np.vstack([v, v[:1]])


def log_polygon(
    rec: rr.RecordingStream | None,
    entity: str,
    vertices_mm: np.ndarray,
    *,
    static: bool = False,
    color=(230, 160, 40),
) -> None:
    """A polygon outline (mm) as a closed 2-D line strip."""
    if rec is None:
        return
    rec.log(entity, rr.LineStrips2D([closed(vertices_mm)], colors=[color]), static=static)
