"""Grasp plans by caging: the largest caging region over the hand's widths, the optimal
caging configuration in it, and a verified squeeze (paper, section V, steps 3–4).

1. Caging test of the object at every open width of the hand (`cspace_maps.map_hand`).
2. The region with the most boxes over all widths; when it has <= n_b boxes the object is
   rejected as not safely cageable.
3. Its box farthest from the region's surface (`clearance.optimal_configuration`) is the
   pre-grasp configuration; its clearance is reported in mm. It must be collision-free for the
   exact polygon and walled in under the certified rule (`HandMaps.certainly_enclosed`), so
   that the cage is one of the continuous problem; otherwise the next-largest width's region
   is tried.
4. The hand closes from that width (`squeeze.squeeze`); a cage that breaks, or a region that
   outlives the closed hand, rejects the plan.

Plan files (`results/plans/{item}.json`) follow the ``plan`` contract (`cagepipe.grasp.plan_file`),
checked on write and on read. Configurations in the file are in the table frame.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cagepipe.caging.clearance import CagingConfiguration, optimal_configuration
from cagepipe.caging.cspace import Grid
from cagepipe.errors import PlanError
from cagepipe.files import read_json
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon, polygon_from_json
from cagepipe.grasp import certified as certified_selection
from cagepipe.grasp.maps import HandMaps, map_hand
from cagepipe.grasp.plan_file import (
    PLAN_VERSION,
    PLANNED,
    REJECTED,
    check_plan,
    read_plan,
    write_plan,
)
from cagepipe.grasp.squeeze import BROKEN, HELD, UNPROVEN, Squeeze, certified_squeeze, squeeze
from cagepipe.options import N_B_BOXES
from cagepipe.sensing.polygon_file import check_polygon_file, is_perceived_polygon


@dataclass(frozen=True, eq=False)
class Plan:
    """A grasp plan and how it was reached.

    Attributes
    ----------
    verdict : str
        PLANNED or REJECTED.
    reason : str
        One sentence with the numbers behind the verdict.
    maps : HandMaps
        The caging tests over the widths (object, hand, grid).
    chosen : int or None
        Width index of the largest caging region (None when there is none).
    configuration : CagingConfiguration or None
        Pre-grasp configuration in the grid frame.
    squeeze : Squeeze or None
    elapsed_ms : dict[str, float]
    """

    verdict: str
    reason: str
    maps: HandMaps
    chosen: int | None
    configuration: CagingConfiguration | None
    squeeze: Squeeze | None
    elapsed_ms: dict[str, float]
    candidates: list | None = None  # certified candidates (grasp.certified), None if not asked
    certified_pick: object = None  # the chosen grasp.certified.Candidate

    @property
    def pregrasp_width_mm(self) -> float | None:
        """Open width of the pre-grasp (mm)."""
        return None if self.chosen is None else float(self.maps.widths_mm[self.chosen])

    def pregrasp_mm_rad(self) -> tuple[float, float, float] | None:
        """Pre-grasp (x_mm, y_mm, θ_rad) in the table frame."""
        if self.configuration is None:
            return None
        cx, cy = self.maps.centre_mm
        q = self.configuration
        return (q.x_mm + float(cx), q.y_mm + float(cy), q.theta_rad)

    def fingers_mm(self, width_mm: float | None = None) -> np.ndarray:
        """(K, 2) finger centres, table frame, at the pre-grasp pose with open width w (mm).

        Default w: the pre-grasp width.
        """
        width = self.pregrasp_width_mm if width_mm is None else width_mm
        return self.maps.hand.formation(width).fingers_at(np.array(self.pregrasp_mm_rad()))

    def pregrasp_slice(self) -> tuple[np.ndarray, int, tuple[int, int]]:
        """(labels (n_x, n_y) int32 at the pre-grasp width and θ, chosen region id, box (i, j))."""
        t, i, j = self.configuration.box
        return self.maps.width_map(self.chosen).labels()[t], 1, (i, j)

    def to_json(self) -> dict:
        """The plan file's content (the ``plan`` contract, `cagepipe/schemas`)."""
        maps, q, sq = self.maps, self.configuration, self.squeeze
        grid = {**maps.grid.describe(), "centre_mm": [float(v) for v in maps.centre_mm]}
        pregrasp = None
        if q is not None:
            x, y, theta = self.pregrasp_mm_rad()
            pregrasp = {
                "x_mm": x,
                "y_mm": y,
                "theta_rad": theta,
                "width_mm": self.pregrasp_width_mm,
            }
        squeeze_curve = None
        if sq is not None:
            box = maps.grid.cell_mm**2 * maps.grid.dtheta_rad
            squeeze_curve = {
                "outcome": sq.outcome,
                "end_width_mm": sq.end_width_mm,
                "widths_mm": sq.widths_mm.tolist(),
                "region_boxes": sq.region_boxes.tolist(),
                "region_volume_mm2_rad": sq.volume_mm2_rad(box).tolist(),
            }
        held = sq is not None and sq.outcome == HELD
        broken = sq is not None and sq.outcome == BROKEN
        return {
            "version": PLAN_VERSION,
            "verdict": self.verdict,
            "reason": self.reason,
            "polygon": maps.polygon.to_json(),
            "hand": maps.hand.to_json(),
            "grid": grid,
            "n_b": maps.n_b,
            "certified": maps.certified,
            "pregrasp": pregrasp,
            "clearance_mm": None if q is None else q.clearance_mm,
            "clearance_grid_mm": None if q is None else q.grid_clearance_mm,
            "clearance_exact_mm": None if q is None else q.exact_clearance_mm,
            "grasp_width_mm": sq.end_width_mm if held else None,
            "broke_at_width_mm": sq.end_width_mm if broken else None,
            "components": {
                "widths_mm": maps.widths_mm.tolist(),
                "largest_boxes": maps.largest().tolist(),
                "pregrasp_regions": (
                    [] if self.chosen is None else maps.regions[self.chosen].tolist()
                ),
            },
            "squeeze": squeeze_curve,
            **certified_selection.plan_fields(self.candidates, self.certified_pick),
            "elapsed_ms": {k: round(v, 3) for k, v in self.elapsed_ms.items()},
        }


def check_maps(
    maps: HandMaps,
    polygon: Polygon,
    hand: Hand,
    grid: Grid,
    *,
    n_b: int,
    certified: bool,
    width_step_mm: float,
) -> None:
    """Raise PlanError when `maps` were not made for this polygon, hand, grid and options."""
    wanted = {
        "polygon": polygon.vertices_mm.shape == maps.polygon.vertices_mm.shape
        and np.allclose(polygon.vertices_mm, maps.polygon.vertices_mm, atol=1e-9),
        "hand": hand == maps.hand,
        "grid": grid == maps.grid,
        "n_b": n_b == maps.n_b,
        "certified": certified == maps.certified,
        "widths": np.array_equal(hand.widths(width_step_mm), maps.widths_mm),
    }
    bad = [name for name, ok in wanted.items() if not ok]
    if bad:
        raise PlanError(
            f"{maps.source}: made for another {', '.join(bad)} than this plan asks for "
            f"(rebuild them with `cagepipe cspace` and the same options)"
        )


def plan_grasp(
    polygon: Polygon,
    hand: Hand,
    *,
    grid: Grid,
    width_step_mm: float = 2.0,
    n_b: int = N_B_BOXES,
    certified: bool = False,
    maps: HandMaps | None = None,
    supersample: int = 3,
    certify: certified_selection.Refinement | None = None,
    fine_squeeze: bool = True,
) -> Plan:
    """Plan a grasp by caging of `polygon` (table frame) with `hand`.

    `maps` may carry the caging tests from `cspace_maps.map_hand` or `read_cspace` (checked
    against the other arguments); otherwise they are computed here (meta-object lattice
    refined `supersample` times). With `certify`, the pre-grasp is the proven cage
    (caging.certify, on that refinement schedule) with the largest certified margin over
    the candidate regions (grasp.certified) instead of the coarse certified check, and
    with `fine_squeeze` the squeeze is followed on the certifier's fine maps
    (`squeeze.certified_squeeze`): the proven cages are tried by decreasing margin until one
    is held; otherwise it is followed on the coarse maps.
    """
    t0 = time.perf_counter()
    if maps is None:
        maps = map_hand(
            polygon,
            hand,
            grid=grid,
            width_step_mm=width_step_mm,
            n_b=n_b,
            certified=certified,
            supersample=supersample,
        )
    else:
        check_maps(
            maps, polygon, hand, grid, n_b=n_b, certified=certified, width_step_mm=width_step_mm
        )
    t1 = time.perf_counter()
    largest = maps.largest()
    k = int(np.argmax(largest))
    w = float(maps.widths_mm[k])
    span = f"{maps.widths_mm.min():g}–{maps.widths_mm.max():g} mm"
    if largest[k] <= n_b:
        reason = (
            f"not safely cageable: the largest caging region over widths {span} has "
            f"{largest[k]} boxes (at w = {w:g} mm), not more than n_b = {n_b}"
        )
        elapsed = {"map": (t1 - t0) * 1e3, "total": (t1 - t0) * 1e3}
        return Plan(REJECTED, reason, maps, None, None, None, elapsed)
    candidates, pick, region = None, None, 1
    if certify is not None:
        candidates = certified_selection.certified_candidates(maps, refinement=certify)
        pick = certified_selection.best_candidate(candidates)
        k, q, passed_over = (
            (None, None, []) if pick is None else (pick.width_index, pick.configuration, [])
        )
        region = 1 if pick is None else pick.region
    else:
        k, q, passed_over = _certified_choice(maps, grid, n_b=n_b)
    t2 = time.perf_counter()
    if q is None and certify is not None:
        reason = certified_selection.rejection(maps, candidates)
        elapsed = {"map": (t1 - t0) * 1e3, "certify": (t2 - t1) * 1e3, "total": (t2 - t0) * 1e3}
        return Plan(REJECTED, reason, maps, None, None, None, elapsed, candidates, None)
    if q is None:
        reason = (
            f"no sound cage: none of the {len(passed_over)} widths with a region of more than "
            f"n_b = {n_b} boxes keeps its optimal configuration walled in under the certified "
            f"rule (their regions close only through passages narrower than a grid box)"
        )
        elapsed = {"map": (t1 - t0) * 1e3, "clearance": (t2 - t1) * 1e3, "total": (t2 - t0) * 1e3}
        return Plan(REJECTED, reason, maps, None, None, None, elapsed)
    if pick is not None and fine_squeeze:
        pick, sq = _held_cage(maps, candidates, certify)
        k, q = pick.width_index, pick.configuration
    else:
        sq = squeeze(maps, k, maps.width_map(k).component(region))
    w = float(maps.widths_mm[k])
    t3 = time.perf_counter()
    elapsed = {
        "map": (t1 - t0) * 1e3,
        "clearance": (t2 - t1) * 1e3,
        "squeeze": (t3 - t2) * 1e3,
        "total": (t3 - t0) * 1e3,
    }
    caged = f"caged at w = {w:g} mm by a region of {largest[k]} boxes"
    if passed_over:
        caged += (
            f" (wider-region widths {', '.join(f'{v:g}' for v in passed_over)} mm failed the "
            f"certified check)"
        )
    if sq.outcome == UNPROVEN:
        verdict, reason = (
            REJECTED,
            (
                f"{caged}, but the cage is not proven during the squeeze at "
                f"w = {sq.end_width_mm:g} mm on the fine maps (proven down to "
                f"w = {sq.widths_mm[-1]:g} mm)"
            ),
        )
    elif sq.outcome == BROKEN:
        verdict, reason = (
            REJECTED,
            (
                f"{caged}, but the cage breaks during the squeeze at w = {sq.end_width_mm:g} mm "
                f"(still caged at w = {sq.widths_mm[-1]:g} mm)"
            ),
        )
    elif sq.outcome == HELD:
        verdict, reason = (
            PLANNED,
            (
                f"{caged} (clearance {q.clearance_mm:.2f} mm); the region vanishes and the object "
                f"is held at w = {sq.end_width_mm:g} mm"
            ),
        )
    else:
        verdict, reason = (
            REJECTED,
            (
                f"{caged}, but never held: the region still has {sq.region_boxes[-1]} boxes at "
                f"the closed width {sq.end_width_mm:g} mm"
            ),
        )
    if pick is not None:
        m = pick.margins
        reason += (
            f"; cage proven at {pick.certificate.level.cell_mm:.3g} mm / "
            f"{np.degrees(pick.certificate.level.dtheta_rad):.3g}°, certified margins "
            f"{m.translation_mm:.2f} mm and {m.rotation_deg:.1f}°"
        )
    return Plan(verdict, reason, maps, k, q, sq, elapsed, candidates, pick)


def _held_cage(maps: HandMaps, candidates: list, refinement) -> tuple:
    """The proven cage with the largest certified margin whose squeeze, followed on the fine
    maps, holds the object, and its squeeze; when none holds, the best cage and its squeeze."""
    cages = sorted(
        (c for c in candidates if c.configuration is not None), key=lambda c: -c.score_mm
    )
    first = None
    for c in cages:
        sq = certified_squeeze(maps, c.width_index, c.certificate.region, refinement=refinement)
        if sq.outcome == HELD:
            return c, sq
        first = first or (c, sq)
    return first


def _certified_choice(
    maps: HandMaps, grid: Grid, *, n_b: int
) -> tuple[int | None, CagingConfiguration | None, list[float]]:
    """The width whose largest region is biggest among those whose optimal configuration is
    collision-free for the exact polygon and walled in under the certified rule.

    Returns (width index, configuration, widths passed over on the way, mm); the index and
    configuration are None when no width passes.
    """
    largest = maps.largest()
    passed_over: list[float] = []
    for k in np.argsort(-largest, kind="stable"):
        if largest[k] <= n_b:
            break
        component = maps.width_map(int(k)).component(1)
        q = optimal_configuration(component, grid, maps.formation(int(k)), maps.local_polygon)
        if q.exact_clearance_mm > 0 and maps.certainly_enclosed(int(k), q.box):
            return int(k), q, passed_over
        passed_over.append(float(maps.widths_mm[k]))
    return None, None, passed_over


def read_object(path: str | Path) -> Polygon:
    """The object polygon of a plan input, table frame (mm).

    Either `{"vertices": [[x, y], ...]}` in the table frame, or a perceived polygon file
    (`cagepipe perceive`, schema polygon.schema.yaml), whose `vertices_base_mm` are used.
    """
    obj = read_json(path)
    if is_perceived_polygon(obj):
        if obj["verdict"] != "target" or "vertices_base_mm" not in obj:
            reason = obj.get("reason", "no polygon")
            raise PlanError(f"{path}: the capture has no target ({reason})")
        check_polygon_file(obj, source=str(path))
        return polygon_from_json({"vertices": obj["vertices_base_mm"]}, source=str(path))
    return polygon_from_json(obj, source=str(path))


__all__ = [
    "PLANNED",
    "PLAN_VERSION",
    "REJECTED",
    "Plan",
    "check_plan",
    "plan_grasp",
    "read_object",
    "read_plan",
    "write_plan",
]
