"""The plan file (`results/plans/{item}.json`): its one writer and its one reader.

Both check the ``plan`` contract (`cagepipe/schemas/plan.schema.yaml`); a planned plan carries
its pre-grasp and grasp width. Lengths in mm, angles in rad, configurations in the table frame.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Protocol

from cagepipe import schemas
from cagepipe.errors import FormationError, PlanError
from cagepipe.files import read_json, write_json
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.rigid import rigid_transform

PLAN_VERSION = 2
READABLE_PLAN_VERSIONS = (1, 2)  # version 1 lacks the certification fields
PLANNED = "planned"
REJECTED = "rejected"
VERDICTS = (PLANNED, REJECTED)
_TOL_MM = 1e-6


class PlanContent(Protocol):
    """Anything that renders as a plan file (`cagepipe.grasp.plan.Plan`)."""

    def to_json(self) -> dict: ...


def check_plan(obj: object, *, source: str) -> dict:
    """Validate a decoded plan against the schema; PlanError names `source` and the problem."""
    if isinstance(obj, dict) and obj.get("version") not in READABLE_PLAN_VERSIONS:
        raise PlanError(
            f"{source}: plan version {obj.get('version')!r} is not supported "
            f"(expected one of {', '.join(map(str, READABLE_PLAN_VERSIONS))})"
        )
    verdict = obj.get("verdict") if isinstance(obj, dict) else None
    if isinstance(obj, dict) and verdict not in VERDICTS:
        raise PlanError(
            f"{source}: not a valid plan at verdict: verdict must be 'planned' or 'rejected', "
            f"got {verdict!r}"
        )
    try:
        plan = schemas.check(obj, "plan", source=source, error=PlanError)
    except PlanError as exc:
        raise PlanError(f"{exc} (the {verdict} plan lacks a usable field)") from None
    where = _non_finite(plan, "")
    if where is not None:
        raise PlanError(f"{source}: not a valid plan at {where}: a number is NaN or infinite")
    if "frames" in plan:  # replay places the plan by it: a scaled frame would distort it
        rigid_transform(plan["frames"]["T_base_table"], frame=f"{source}: frames.T_base_table")
    if verdict == PLANNED:
        _check_against_hand(plan, source)
    return plan


def _check_against_hand(plan: dict, source: str) -> None:
    """The planned widths lie in the plan's hand's range and the grasp closes, never opens."""
    try:
        hand = Hand.from_json(plan["hand"], source=f"{source} hand")
    except FormationError as exc:
        raise PlanError(str(exc)) from None
    lo, hi = hand.width_min_mm, hand.width_max_mm
    open_w = plan["pregrasp"]["width_mm"]
    if not lo - _TOL_MM <= open_w <= hi + _TOL_MM:
        raise PlanError(
            f"{source}: pregrasp.width_mm = {open_w:g} is outside the hand's width range; "
            f"valid: {lo:g}..{hi:g} mm"
        )
    grasp_w = plan.get("grasp_width_mm")
    if grasp_w is not None and not lo - _TOL_MM <= grasp_w <= open_w + _TOL_MM:
        raise PlanError(
            f"{source}: grasp_width_mm = {grasp_w:g} must close from the pre-grasp; "
            f"valid: {lo:g}..{open_w:g} mm (hand minimum .. pre-grasp width)"
        )


def _non_finite(obj: object, where: str) -> str | None:
    """Path of the first NaN or infinite number in decoded JSON, else None."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return where or "(top level)"
    if isinstance(obj, dict):
        items = ((f"{where}.{k}" if where else str(k), v) for k, v in obj.items())
    elif isinstance(obj, list):
        items = ((f"{where}[{i}]", v) for i, v in enumerate(obj))
    else:
        return None
    for key, value in items:
        found = _non_finite(value, key)
        if found is not None:
            return found
    return None


def write_plan(path: str | Path, plan: PlanContent) -> dict:
    """Validate and write the plan file atomically; returns its content."""
    content = check_plan(plan.to_json(), source=f"plan for {path}")
    write_json(path, content)
    return content


def read_plan(path: str | Path) -> dict:
    """Read and validate a plan file."""
    return check_plan(read_json(path), source=str(path))
