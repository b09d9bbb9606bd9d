"""One physics pick: the landing check, the scene, the simulation and its outcome.

Parameters and where they come from (all in `PhysicsSettings`, config `replay.physics`):
- object height 30 mm and density 700 kg/m³: assumptions (a wooden block of the size the
  paper's hand grasps; the paper gives neither);
- friction μ = 0.5: an assumption for wood or plastic on rubber-coated aluminium poles, above
  the antipodal baseline's conservative planning value 0.4;
- force limit 20 N on the width coordinate (per side): an assumption; the rated force of the
  paper's SCHUNK RH707 could not be found;
- finger length 40 mm: an assumption (the poles' length is not given), long enough to cover a
  30 mm object from 5 mm above the plate.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from cagepipe.errors import PhysicsError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.parallel_jaw import ParallelJaw
from cagepipe.geometry.polygon import Polygon
from cagepipe.physics.hand_path import HandPath
from cagepipe.physics.outcome import (
    OutcomeCriteria,
    PhysicsOutcome,
    evaluate,
    finger_clearance_mm,
    landed,
)
from cagepipe.physics.scene import ContactSettings, HandModel, ObjectModel, Scene, build_scene
from cagepipe.physics.simulate import Simulation, simulate

HOLD_S_MAX = 60.0
"""Longest rest at the top of the lift (s): slip shows within seconds; an hour would be 1.8
million MuJoCo steps."""


@dataclass(frozen=True)
class PhysicsSettings:
    """Everything a physics pick needs besides the object, the hand and the path.

    Attributes
    ----------
    contact : ContactSettings
    criteria : OutcomeCriteria
    object_height_mm, density_kg_m3 : float
        Extrusion height and density of the object (mass = area × height × density).
    force_limit_n : float
        The hand actuator's force limit on the width coordinate.
    finger_length_mm : float
    overtravel_mm : float
        The squeeze is commanded this much past the grasp width (force-limited closing).
    hold_s : float
        Rest at the top of the lift over which slip is measured.
    sample_hz : float
        Rate of the recorded states (and of the Rerun log).
    """

    contact: ContactSettings = field(default_factory=ContactSettings)
    criteria: OutcomeCriteria = field(default_factory=OutcomeCriteria)
    object_height_mm: float = 30.0
    density_kg_m3: float = 700.0
    force_limit_n: float = 20.0
    finger_length_mm: float = 40.0
    overtravel_mm: float = 10.0
    hold_s: float = 1.0
    sample_hz: float = 100.0

    def __post_init__(self) -> None:
        if not (self.hold_s > 0 and self.sample_hz > 0 and self.overtravel_mm >= 0):
            raise PhysicsError(
                f"hold must be > 0 s, sample rate > 0 Hz and overtravel >= 0 mm, got "
                f"{self.hold_s} s, {self.sample_hz} Hz, {self.overtravel_mm} mm"
            )
        if not self.hold_s <= HOLD_S_MAX:
            raise PhysicsError(
                f"hold_s = {self.hold_s:g} is out of range; valid: > 0 and <= {HOLD_S_MAX:g} s"
            )

    @classmethod
    def from_mapping(cls, values: dict) -> PhysicsSettings:
        """Settings from flat key → value pairs (config `replay.physics`, CLI `--physics`): the
        fields of PhysicsSettings, ContactSettings and OutcomeCriteria by name."""
        groups = {
            "contact": {f.name: f.type for f in fields(ContactSettings)},
            "criteria": {f.name: f.type for f in fields(OutcomeCriteria)},
            "": {f.name: f.type for f in fields(cls) if f.name not in ("contact", "criteria")},
        }
        parts: dict[str, dict] = {g: {} for g in groups}
        for key, value in values.items():
            group = next((g for g, names in groups.items() if key in names), None)
            if group is None:
                valid = sorted(n for names in groups.values() for n in names)
                raise PhysicsError(f"unknown physics setting {key!r}; valid: {', '.join(valid)}")
            kind = groups[group][key]
            try:
                typed = (
                    str(value) if kind == "str" else int(value) if kind == "int" else float(value)
                )
            except ValueError:
                raise PhysicsError(
                    f"physics setting {key} must be a {kind}, got {value!r}"
                ) from None
            parts[group][key] = typed
        return cls(
            contact=ContactSettings(**parts["contact"]),
            criteria=OutcomeCriteria(**parts["criteria"]),
            **parts[""],
        )

    def hand_model(self, hand: Hand | ParallelJaw) -> HandModel:
        """The planner's hand (or the antipodal jaw) with this force limit and finger length."""
        build = HandModel.from_jaw if isinstance(hand, ParallelJaw) else HandModel.from_hand
        return build(hand, finger_length_mm=self.finger_length_mm, force_limit_n=self.force_limit_n)

    def object_model(self, polygon: Polygon) -> ObjectModel:
        """The object of outline `polygon` (table frame) with these height and density."""
        return ObjectModel(polygon, self.object_height_mm, self.density_kg_m3)


@dataclass(frozen=True, eq=False)
class PickResult:
    """A physics pick: its outcome, and the scene and simulation (None when not simulated)."""

    outcome: PhysicsOutcome
    scene: Scene | None = None
    simulation: Simulation | None = None


def run_pick(
    polygon: Polygon,
    hand: HandModel,
    path: HandPath,
    pregrasp: tuple[float, float, float, float],
    settings: PhysicsSettings | None = None,
    *,
    T_base_table: np.ndarray | None = None,
) -> PickResult:
    """Check the landing, then simulate the pick of `polygon` along `path`.

    Parameters
    ----------
    polygon : Polygon
        The object's outline in the table frame.
    hand : HandModel
    path : HandPath
        The hand's motion in the arm base frame.
    pregrasp : (x_mm, y_mm, theta_rad, width_mm)
        Where the fingers come down, table frame: a finger on the object fails the pick as
        "finger landed on the object" without simulating it.
    settings : PhysicsSettings
    T_base_table : (4, 4) ndarray
        The table frame in the arm base frame (identity by default).
    """
    settings = settings or PhysicsSettings()
    gap = finger_clearance_mm(polygon, hand, *pregrasp)
    if gap < 0:
        return PickResult(landed(gap))
    scene = build_scene(
        settings.object_model(polygon), hand, settings.contact, T_base_table=T_base_table
    )
    sim = simulate(scene, path, overtravel_mm=settings.overtravel_mm, sample_hz=settings.sample_hz)
    return PickResult(evaluate(sim, path, gap, settings.criteria), scene, sim)
