"""Robustness of grasping by caging, one error factor at a time, against a force-closure baseline.

The experiment, end to end for one object (`run_object`):

1. The object stands on the plate near (300, 0) mm at a random pose, one per capture; every
   condition (`conditions`: oracle, pose e mm, shape s×, combined) sees the same poses, seeds
   and unit error draws (paired comparisons).
2. What is planned on: the true polygon (oracle, pose), or the polygon perceived from a
   simulated SR4000 capture of `n_frames` frames at the condition's noise scale (shape,
   combined), with perception's own boundary error bound (`sensing.error_bound`).
3. Each method plans on it (`methods.plan_methods`). The caging plans are certified as the
   `plans` stage certifies them (`plan.plan_grasp(..., certify=Refinement())`: the pre-grasp
   is the proven cage with the largest certified margin): ``caging_optimal`` the one-actuator
   hand; ``caging_random``
   the same plan at a configuration drawn uniformly from the certainly-free boxes of its
   proven cage; ``caging_square`` the Fig. 1(d) square hand; ``antipodal`` a parallel-jaw
   antipodal grasp with the same pole fingers (`antipodal`); ``caging_robust`` the plan whose
   cage of the perceived polygon eroded by the error bound is proven by the certifier and
   whose pre-grasp clears the polygon dilated by it (`grasp.robust`; bound 0 on the true
   polygon); ``caging_wide`` the one-actuator hand descending over the optimal plan's
   configuration at the widest opening from which closing to the pre-grasp sweeps no finger
   across the perceived polygon (`wide.widest_opening`), relying on the squeeze to pull the
   object in.
4. The condition's error is added to the planned configuration and the executed grasp is
   scored on the TRUE object twice: geometric (`scoring.TrueCages.score`: the certifier on the
   true polygon; `antipodal.close_jaws`; not for caging_wide) and physics
   (`scoring.score_physics`). A refusal (no plan) is neither success nor unsafe failure; the
   summary reports acceptance separately.

Plans of one capture are shared by the conditions that plan on the same polygon (pose levels
reuse the oracle's plans, combined reuses the shape plans of its noise scale); the true
polygon's scorer (and the held cages it proved) is made once per capture and hand.
"""

from __future__ import annotations

import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from cagepipe.caging.certify import Refinement
from cagepipe.caging.cspace import Grid
from cagepipe.errors import CaptureError, InputFileError
from cagepipe.files import atomic_path
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.antipodal import close_jaws
from cagepipe.physics.pick import PhysicsSettings
from cagepipe.robustness import chance_method
from cagepipe.robustness.conditions import Condition, ExecutionDraw, conditions
from cagepipe.robustness.methods import PlannedGrasp, Seen, plan_methods
from cagepipe.robustness.objects import TargetObject, read_objects
from cagepipe.robustness.options import RobustnessOptions
from cagepipe.robustness.scoring import (
    ANTIPODAL_CRITERIA,
    CAGING_CRITERIA,
    CRITERIA,
    METHODS,
    TrueCages,
    score_physics,
    true_maps,
)
from cagepipe.sensing.outline_accuracy import boundary_error_mm, polygon_error
from cagepipe.sensing.perception import PerceivedPolygon, perceive
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.sensing.sr4000 import NoiseModel, simulate_capture

TABLE_XY_MM = (300.0, 0.0)


@dataclass(frozen=True, eq=False)
class TrialRecord:
    """What a failure log needs of one trial (the table row is in `rows`)."""

    capture_id: str
    method: str
    truth_table_mm: np.ndarray
    perceived_mm: np.ndarray | None
    planned_fingers_mm: np.ndarray | None
    executed_fingers_mm: np.ndarray | None
    finger_radius_mm: float
    reason: str


def capture_draw(
    obj: TargetObject, options: RobustnessOptions, capture: int
) -> tuple[np.ndarray, ExecutionDraw, int]:
    """(pose (x_mm, y_mm, θ_rad) on the plate, unit execution draw, capture seed) of capture
    number `capture` of `obj`: seeded by the experiment's seed, the object's id and the number."""
    draw = np.random.default_rng([options.seed, zlib.crc32(obj.id.encode()), capture])
    pose = np.array(
        [
            TABLE_XY_MM[0] + draw.uniform(-1, 1) * options.pose_jitter_mm,
            TABLE_XY_MM[1] + draw.uniform(-1, 1) * options.pose_jitter_mm,
            draw.uniform(0, 2 * np.pi),
        ]
    )
    unit = ExecutionDraw.draw(draw)
    return pose, unit, int(draw.integers(2**31))


def see(obj, pose, truth, condition: Condition, seed: int, options) -> Seen:
    """What the methods plan on in `condition`: the true polygon, or the polygon perceived from
    a simulated capture (seed `seed`) at its noise scale, with perception's figures."""
    if condition.noise is None:
        return Seen(truth, 0.0, "", {}, obj.height_mm)
    t0 = time.perf_counter()
    capture = simulate_capture(
        obj.polygon,
        pose,
        height_mm=obj.height_mm,
        seed=seed,
        n_frames=options.n_frames,
        noise=NoiseModel(scale=condition.noise),
        name=obj.id,
    )
    t1 = time.perf_counter()
    try:
        perception = PerceptionOptions(seed=seed, refine_outline=options.refine_outline)
        seen = perceive(capture, options=perception)
    except CaptureError as exc:  # a capture without usable frames: no target
        seen = PerceivedPolygon("no_target", str(exc), None, None, np.nan, None, None, ())
    figures = {
        "simulate_ms": (t1 - t0) * 1e3,
        "perceive_ms": (time.perf_counter() - t1) * 1e3,
        "perceived": seen.verdict == "target",
    }
    if seen.verdict != "target":
        return Seen(None, np.nan, seen.reason, figures)
    bound = seen.quality.get("error_bound_mm")
    bound = np.nan if bound is None else float(bound)
    figures |= polygon_error(seen.polygon, truth)
    figures |= {
        "boundary_error_mm": boundary_error_mm(seen.polygon, truth),
        "error_bound_mm": bound,
        "outline_method": seen.quality.get("outline_method"),
    }
    return Seen(seen.polygon, bound, "", figures, float(seen.height_mm))


def run_object(
    obj: TargetObject, options: RobustnessOptions, grid: Grid
) -> tuple[pd.DataFrame, list[TrialRecord]]:
    """Every trial of one object: a row per (capture, condition, level, method), and the logs
    of the accepted trials that failed."""
    hand, square = options.hand, options.square_hand
    settings = PhysicsSettings(object_height_mm=30.0)
    models = {
        "caging_square": settings.hand_model(square),
        "antipodal": settings.hand_model(options.jaw),
    }
    rows, failures = [], []
    base = zlib.crc32(obj.id.encode())
    for c in range(options.captures):
        pose, unit, capture_seed = capture_draw(obj, options, c)
        truth = obj.polygon.transformed(*pose)
        settings_c = PhysicsSettings(object_height_mm=obj.height_mm)
        cache: dict[float | None, tuple[Seen, dict[str, PlannedGrasp]]] = {}
        true_cages = {}
        for condition in conditions(options):
            if condition.noise not in cache:
                seen = see(obj, pose, truth, condition, capture_seed, options)
                rng = np.random.default_rng([options.seed, base, c, 1])
                controlled = condition.noise == options.combined_level
                cache[condition.noise] = (
                    seen, plan_methods(seen, options, grid, rng, controlled=controlled)
                )  # fmt: skip
                if condition.noise is None:
                    true_cages = _true_cages(truth, options, grid)
            seen, grasps = cache[condition.noise]
            error = condition.error(unit, options)
            for method in METHODS:
                grasp = grasps[method]
                if method == chance_method.METHOD and condition.name == "combined":
                    grasp = grasps.get(chance_method.CONTROLLED, grasp)
                h = square if method == "caging_square" else hand
                row, record = _trial(
                    method, grasp, truth, error, h, true_cages, options,
                    models.get(method, settings.hand_model(hand)), settings_c,
                )  # fmt: skip
                row.update(
                    seen.figures,
                    object=obj.id,
                    kind=obj.kind,
                    source=obj.source,
                    condition=condition.name,
                    level=condition.level,
                    capture=c,
                    seed=capture_seed,
                    method=method,
                    pose_x_mm=pose[0],
                    pose_y_mm=pose[1],
                    pose_theta_rad=pose[2],
                    error_x_mm=error[0],
                    error_y_mm=error[1],
                    error_theta_rad=error[2],
                    plan_ms=grasp.plan_ms,
                )
                rows.append(row)
                if record is not None:
                    perceived = None if seen.polygon is None else seen.polygon.vertices_mm
                    failures.append(
                        TrialRecord(
                            f"{obj.id}/{condition.name}{condition.level:g}/{c:03d}",
                            method,
                            truth.vertices_mm,
                            perceived,
                            *record,
                            h.finger_radius_mm,
                            row["reason"] or row["physics_reason"],
                        )
                    )
    return _table(rows), failures


def _true_cages(truth: Polygon, options, grid) -> dict:
    """The geometric scorer of the true polygon per caging hand."""
    kw = {"grid": grid, "width_step_mm": options.width_step_mm, "n_b": options.n_b}
    return {
        hand: TrueCages(true_maps(truth, hand, **kw), Refinement())
        for hand in (options.hand, options.square_hand)
    }


def _trial(method, grasp: PlannedGrasp, truth, error, hand, true_cages, options, model, settings):
    """(row, failure record or None) of one method's grasp executed with `error`."""
    row = dict.fromkeys(CRITERIA, None)
    row |= {
        "accepted": grasp.accepted,
        "geometric_success": None if method in ("caging_wide", chance_method.METHOD) else False,
        "physics_success": False,
        "physics_failure": None,
        "physics_reason": "",
        "reason": "" if grasp.accepted else grasp.reason,
        "margin_mm": grasp.margin_mm,
        "proof": grasp.proof,
        "opening_limit": grasp.opening_limit,
    }
    if grasp.chance is not None:
        observed = None
        if options.physics and not grasp.accepted:  # accepted: the trial's own pick
            observed = chance_method.observed_success(grasp.chance, truth, model, error, hand,
                                                      settings)  # fmt: skip
        row |= chance_method.columns(grasp.chance, observed)
    if not grasp.accepted:
        return row, None
    criteria = ANTIPODAL_CRITERIA if method == "antipodal" else CAGING_CRITERIA
    row |= {c: False for c in criteria} | {"planned": True}
    q_exec = grasp.q_mm_rad + error
    row |= {
        "width_mm": grasp.pregrasp_width_mm,
        "plan_x_mm": grasp.q_mm_rad[0],
        "plan_y_mm": grasp.q_mm_rad[1],
        "plan_theta_rad": grasp.q_mm_rad[2],
    }
    if method == "antipodal":
        executed = grasp.jaw.moved(*error)
        closing = close_jaws(truth, executed, options.jaw)
        row |= {
            "collision_free": closing.collision_free,
            "contacts": closing.contacts,
            "friction_cone": closing.in_friction_cone,
            "geometric_success": bool(closing.held),
        }
        if not closing.held:
            row["reason"] = (
                "a jaw finger collides with the true object at approach"
                if not closing.collision_free
                else "a jaw closes without touching the true object"
                if not closing.contacts
                else "contact outside the friction cone on the true object"
            )
        fingers = (grasp.jaw.fingers_mm(), executed.fingers_mm())
    else:
        formation = hand.formation(grasp.pregrasp_width_mm)
        fingers = (formation.fingers_at(grasp.q_mm_rad), formation.fingers_at(q_exec))
        if method not in ("caging_wide", chance_method.METHOD):
            score = true_cages[hand].score(grasp.width_index, q_exec)
            row |= {
                "collision_free": score.collision_free,
                "caged": score.caged,
                "squeeze_held": score.squeeze_held,
                "true_region_boxes": score.region_boxes,
                "true_clearance_mm": score.clearance_mm,
                "true_proof": score.proof,
                "true_squeeze": score.squeeze,
                "score_ms": score.score_ms,
                "geometric_success": score.collision_free and score.caged and score.squeeze_held,
                "reason": score.reason,
            }
    if options.physics:
        outcome = score_physics(
            truth, model, q_exec, grasp.pregrasp_width_mm, grasp.grasp_width_mm, settings
        )
        row |= {
            "physics_success": bool(outcome.lifted and outcome.held),
            "physics_failure": outcome.failure,
            "physics_reason": outcome.reason if outcome.failure else "",
            "moved_in_hand_mm": outcome.moved_in_hand_mm,
        }
        if grasp.chance is not None:
            row["observed_success"] = row["physics_success"]
    else:
        row["physics_success"] = None
    failed = row["geometric_success"] is False or row["physics_success"] is False
    return row, fingers if failed else None


_COLUMNS = (
    "object",
    "kind",
    "source",
    "condition",
    "level",
    "capture",
    "method",
    "accepted",
    "geometric_success",
    "physics_success",
    *CRITERIA,
    "reason",
    "physics_failure",
    "physics_reason",
    "margin_mm",
    "proof",
    "moved_in_hand_mm",
    "perceived",
    "error_bound_mm",
    "outline_method",
    "boundary_error_mm",
    "iou",
    "hausdorff_mm",
    "centroid_error_mm",
    "width_mm",
    "opening_limit",
    *chance_method.COLUMNS,
    "plan_x_mm",
    "plan_y_mm",
    "plan_theta_rad",
    "true_region_boxes",
    "true_clearance_mm",
    "true_proof",
    "true_squeeze",
    "pose_x_mm",
    "pose_y_mm",
    "pose_theta_rad",
    "error_x_mm",
    "error_y_mm",
    "error_theta_rad",
    "seed",
    "simulate_ms",
    "perceive_ms",
    "plan_ms",
    "score_ms",
)


def _table(rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame(rows).reindex(columns=list(_COLUMNS))
    for c in (*CRITERIA, "accepted", "geometric_success", "physics_success", "perceived",
              "observed_success"):  # fmt: skip
        df[c] = df[c].astype("boolean")
    return df


def write_trials(path: str | Path, trials: pd.DataFrame) -> None:
    """Write a trial table as parquet (atomically)."""
    with atomic_path(path) as tmp:
        trials.to_parquet(tmp, index=False)


def read_trials(paths: Sequence[str | Path]) -> pd.DataFrame:
    """Concatenate trial tables; a missing or foreign file is one InputFileError."""
    frames = []
    for p in paths:
        try:
            df = pd.read_parquet(p)
        except (OSError, ValueError) as exc:
            raise InputFileError(f"{p}: cannot read robustness trials ({exc})") from None
        missing = {"method", "condition", "level", "accepted", "physics_success"} - set(df.columns)
        if missing:
            raise InputFileError(f"{p}: not a robustness trial table (no {sorted(missing)})")
        frames.append(df)
    if not frames:
        raise InputFileError("no robustness trial tables given")
    return pd.concat(frames, ignore_index=True)


def run_object_file(
    objects_path: str | Path, object_id: str, options: RobustnessOptions, grid: Grid
) -> tuple[TargetObject, pd.DataFrame, list[TrialRecord]]:
    """`run_object` for the object `object_id` of an object list file."""
    objects = {o.id: o for o in read_objects(objects_path)}
    if object_id not in objects:
        raise InputFileError(
            f"{objects_path}: no object {object_id!r}; it holds {', '.join(objects)}"
        )
    obj = objects[object_id]
    trials, failures = run_object(obj, options, grid)
    return obj, trials, failures
