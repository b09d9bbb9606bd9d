"""Grasping by caging: close the hand from the pre-grasp width while tracking the caging region.

Paper, section V, step 4 (Fig. 17). From the pre-grasp width the hand closes through the
mapped widths (widest first). At each width the regions are rebuilt with the caging test and
the tracked region becomes every caging region that overlaps the previous one. The cage
breaks when a box of the previous region is in the escape component at the new width: the
object could leave. The object is held at the first width where the previous region's boxes
are all C-obstacle (the region vanished). If the region survives the fully closed hand, the
object stays caged but is never held.

`certified_squeeze` follows the squeeze on the certifier's fine maps instead
(`caging.certify`): at each width the configurations of the previous width's proven
component that are collision-free at the new width (exact clearance at its boxes' centres,
or a clearance climb in its most promising boxes) seed certifications; the cage must be
proven for every part of the component that survives (an escape breaks it, an undecided
answer leaves it UNPROVEN), and the object is held at the first width where none survives.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from cagepipe.caging import certify as cert
from cagepipe.caging.regions import ESCAPE
from cagepipe.grasp.maps import HandMaps

HELD = "held"
BROKEN = "broken"
NOT_HELD = "not held"
UNPROVEN = "unproven"

_SEEDS_CLIMBED = 16  # boxes of a component searched for a free configuration when no centre is
_MAX_PARTS = 32  # certified components followed at one width


@dataclass(frozen=True)
class Squeeze:
    """The region tracked while the hand closes.

    Attributes
    ----------
    widths_mm : (S,) float64 ndarray
        Widths where the region was tracked, from the pre-grasp width down (a BROKEN squeeze
        stops before the width where the cage broke).
    region_boxes : (S,) int64 ndarray
        Boxes of the tracked region at each width (0 at the width where it vanished); on the
        fine maps, boxes of the proven components (mixed sizes).
    outcome : str
        HELD, BROKEN, NOT_HELD, or UNPROVEN (fine maps: the cage could not be proven).
    end_width_mm : float
        Width where the region vanished (HELD), where the cage broke (BROKEN) or could not
        be proven (UNPROVEN), or the closed width (NOT_HELD).
    volumes_mm2_rad : (S,) float64 ndarray or None
        Fine maps: the proven components' certainly-free volume at each width.
    certified_ms : float
        Time spent certifying (fine maps; 0 on the coarse maps).
    """

    widths_mm: np.ndarray
    region_boxes: np.ndarray
    outcome: str
    end_width_mm: float
    volumes_mm2_rad: np.ndarray | None = None
    certified_ms: float = 0.0

    @property
    def certified(self) -> bool:
        """Followed on the certifier's fine maps."""
        return self.volumes_mm2_rad is not None

    def volume_mm2_rad(self, box_volume_mm2_rad: float) -> np.ndarray:
        """(S,) region volume at each width, given one coarse box's volume c²·Δθ (the
        certified volume on the fine maps)."""
        if self.volumes_mm2_rad is not None:
            return self.volumes_mm2_rad
        return self.region_boxes * box_volume_mm2_rad


def squeeze(maps: HandMaps, start: int, component: np.ndarray) -> Squeeze:
    """Close the hand from width index `start`, tracking `component` (flat box indices)."""
    widths = [float(maps.widths_mm[start])]
    sizes = [len(component)]
    tracked = np.asarray(component)
    for k in range(start + 1, len(maps.widths_mm)):
        width_map = maps.width_map(k)
        labels = width_map.labels_at(tracked)
        width = float(maps.widths_mm[k])
        if np.any(labels == ESCAPE):
            return Squeeze(np.array(widths), np.array(sizes), BROKEN, width)
        overlapping = np.unique(labels[labels > 0])
        tracked = width_map.region_index[np.isin(width_map.region_label, overlapping)]
        widths.append(width)
        sizes.append(len(tracked))
        if len(tracked) == 0:
            return Squeeze(np.array(widths), np.array(sizes), HELD, width)
    return Squeeze(np.array(widths), np.array(sizes), NOT_HELD, widths[-1])


def certified_squeeze(
    maps: HandMaps,
    start: int,
    region: cert.Region,
    *,
    refinement: cert.Refinement | None = None,
) -> Squeeze:
    """Close the hand from width index `start` on the certifier's fine maps, following the
    proven cage `region` (the pre-grasp's component at that width).

    At each narrower width, every part of the previous components that is collision-free
    there is certified (up to 32 components; more parts count as UNPROVEN): an escape breaks
    the cage (BROKEN), an undecided answer stops the squeeze (UNPROVEN); when no part is
    free the object is HELD. A squeeze width's certification is not polished.
    """
    refinement = cert.Refinement() if refinement is None else refinement
    refinement = dataclasses.replace(refinement, polish_levels=0)
    t0 = time.perf_counter()
    polygon = maps.local_polygon
    parts = [region]
    widths = [float(maps.widths_mm[start])]
    sizes = [len(region.boxes)]
    volumes = [region.volume_mm2_rad]

    def done(outcome: str, width: float) -> Squeeze:
        elapsed = (time.perf_counter() - t0) * 1e3
        return Squeeze(
            np.array(widths), np.array(sizes), outcome, width, np.array(volumes), elapsed
        )

    for k in range(start + 1, len(maps.widths_mm)):
        width = float(maps.widths_mm[k])
        formation = maps.formation(k)
        seeds = np.concatenate([_free_seeds(polygon, formation, p) for p in parts])
        if not len(seeds):
            widths.append(width)
            sizes.append(0)
            volumes.append(0.0)
            return done(HELD, width)
        seeds = seeds[np.argsort(-seeds[:, 3], kind="stable"), :3]
        followed: list[cert.Region] = []
        while len(seeds):
            if len(followed) == _MAX_PARTS:
                return done(UNPROVEN, width)
            answer = cert.certify(polygon, formation, seeds[0], grid=maps.grid,
                                  refinement=refinement)  # fmt: skip
            if answer.proof == cert.ESCAPE:
                return done(BROKEN, width)
            if answer.proof != cert.CAGE:
                return done(UNPROVEN, width)
            followed.append(answer.region)
            seeds = seeds[~_inside(answer.region, seeds)]
        parts = followed
        widths.append(width)
        sizes.append(sum(len(p.boxes) for p in parts))
        volumes.append(sum(p.volume_mm2_rad for p in parts))
    return done(NOT_HELD, widths[-1])


def _free_seeds(polygon, formation, region: cert.Region) -> np.ndarray:
    """(N, 4) configurations (x_mm, y_mm, θ_rad) of `region`'s boxes collision-free for
    `formation`, with their exact clearance: the boxes' centres, or failing that a clearance
    climb in the boxes whose centres are least in collision."""
    lo, hi = region.partition.extents(region.boxes)
    centres = 0.5 * (lo + hi)
    gap = cert.workspace_gap_mm(polygon, formation, centres)
    free = gap > 0
    if free.any():
        return np.column_stack([centres[free], gap[free]])
    found = []
    for n in np.argsort(-gap, kind="stable")[:_SEEDS_CLIMBED]:
        q, g = cert.free_in_box(polygon, formation, lo[n], hi[n])
        if g > 0:
            found.append([*q, g])
    return np.array(found, dtype=np.float64).reshape(-1, 4)


def _inside(region: cert.Region, q: np.ndarray) -> np.ndarray:
    """Whether configurations q (N, 3) lie in a box of `region` (a proven component)."""
    part = region.partition
    keys = _keys(region.boxes[:, 0], region.boxes[:, 1], region.boxes[:, 2], region.boxes[:, 3])
    out = np.zeros(len(q), dtype=bool)
    for m in range(part.coarsest, part.finest + 1):
        lv = part.levels[m]
        i = np.floor((q[:, 0] + lv.extent_mm) / lv.cell_mm).astype(np.int64)
        j = np.floor((q[:, 1] + lv.extent_mm) / lv.cell_mm).astype(np.int64)
        t = np.floor((q[:, 2] - lv.theta0_rad) / lv.dtheta_rad).astype(np.int64) % lv.ntheta
        out |= np.isin(_keys(np.full(len(q), m), t, i, j), keys)
    return out


def _keys(level, t, i, j) -> np.ndarray:
    """One int64 per box (level, t, i, j) (indices below 2^20)."""
    return (np.asarray(level, np.int64) << 60) | (t << 40) | (i << 20) | j
