"""The plan file of `plan --chance`: the certified plan's content with the chance plan on top.

The verdict, reason and pre-grasp are the chance planner's (`grasp.chance`); an accepted plan
squeezes to the hand's minimum width (force-limited, as the outcome model assumes). The
certified plan's fields (proof, margins, regions, squeeze) stay as they are, and its own
verdict and reason are kept in the ``chance`` block as ``certified_verdict`` and
``certified_reason``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cagepipe.errors import PlanError
from cagepipe.files import read_json
from cagepipe.grasp.chance import ChancePlan
from cagepipe.grasp.plan import PLANNED, REJECTED, Plan
from cagepipe.sensing.outline_samples import TOP_VIEW_OUTLINE, sampler_for


@dataclass(frozen=True, eq=False)
class ChancePlanFile:
    """A certified plan and the chance plan made over it."""

    certified: Plan
    chance: ChancePlan

    def to_json(self) -> dict:
        """The plan file's content (the ``plan`` contract with its ``chance`` block)."""
        content = self.certified.to_json()
        block = self.chance.to_json() | {
            "certified_verdict": content["verdict"],
            "certified_reason": content["reason"],
        }
        content |= {
            "verdict": PLANNED if self.chance.accepted else REJECTED,
            "reason": self.chance.reason,
            "chance": block,
            "elapsed_ms": content["elapsed_ms"] | {"chance": round(self.chance.elapsed_ms, 3)},
        }
        if self.chance.accepted:
            content["pregrasp"] = block["pregrasp"]
            content["grasp_width_mm"] = self.certified.maps.hand.width_min_mm
            content["broke_at_width_mm"] = None
        return content


def error_model(polygon_path: str, bound_mm: float | None) -> dict:
    """The sampler's error model of a plan input (keywords of `grasp.chance.plan_chance`):
    `bound_mm` when given, else the perceived polygon file's per-vertex covariance
    (``vertex_covariance_mm2``) of an outline fit, or its quality block's ``error_bound_mm``;
    ``fused_sigma_mm`` is the pose spread, and the sampler's settings follow the outline's
    method (`sensing.outline_samples.sampler_for`: the top view's fitted model for a top-view
    outline). Raises PlanError when there is none."""
    obj = read_json(polygon_path)
    quality = obj.get("quality") or {}
    method = quality.get("outline_method")
    common = {"pose_sigma_mm": float(quality.get("fused_sigma_mm") or 0.0),
              "sampler": sampler_for(method)}  # fmt: skip
    if bound_mm is not None:
        return {"bound_mm": float(bound_mm)} | common
    if method != TOP_VIEW_OUTLINE and obj.get("vertex_covariance_mm2") is not None:
        return {"covariance_mm2": obj["vertex_covariance_mm2"]} | common
    if quality.get("error_bound_mm") is None:
        raise PlanError(
            f"{polygon_path}: no error_bound_mm in its quality block nor a "
            f"vertex_covariance_mm2 (a perceived polygon of two or more frames has a bound); "
            f"give the bound: --chance MM"
        )
    return {"bound_mm": float(quality["error_bound_mm"])} | common


def certified_pregrasps(plan: Plan | str) -> np.ndarray:
    """(P, 4) (x_mm, y_mm, θ_rad, width_mm) table frame of the plan's proven cages."""
    if isinstance(plan, str) or not plan.candidates:
        return np.empty((0, 4))
    cx, cy = plan.maps.centre_mm
    return np.array(
        [
            [c.configuration.x_mm + cx, c.configuration.y_mm + cy, c.configuration.theta_rad,
             float(plan.maps.widths_mm[c.width_index])]
            for c in plan.candidates
            if c.configuration is not None
        ]
    ).reshape(-1, 4)  # fmt: skip
