"""Options of the plan stage (config sections ``hand`` and ``plan``): the hand, the width step,
the rule."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from cagepipe.geometry.formation import Hand
from cagepipe.grasp.chance import CHECKED_CANDIDATES, ChanceOptions
from cagepipe.options import require


@dataclass(frozen=True)
class PlanOptions:
    """How `cagepipe cspace` and `cagepipe plan` map and plan (lengths in mm).

    Attributes
    ----------
    hand : Hand
        The hand planned with: config section ``hand``, made the square hand when `square`.
    square : bool
        Plan with the Fig. 1(d) square version of the hand (w = h, one actuator); it decides
        ``hand.square``.
    width_step_mm : float
        Step of the open widths planned over and closed through in the squeeze.
    certified : bool
        Plan on the certified C-obstacle rule (sound cages, far fewer of them).
    certify : bool
        Plan only proven cages: certify each candidate region on refined local grids
        (`caging.certify`) and take the largest certified margin (`grasp.certified`).
    min_success, chance_samples, chance_confirm : float, int, int
        `plan --chance`: acceptance level and sample counts (`grasp.chance.ChanceOptions`).
    chance_control_mm, chance_control_deg, chance_physics_candidates, chance_physics_samples,
    chance_physics_alpha
        Its samples' control error and its MuJoCo check (`grasp.chance.ChanceOptions`).
    """

    hand: Hand = field(default_factory=Hand)
    square: bool = False
    width_step_mm: float = 2.0
    certified: bool = False
    certify: bool = True
    min_success: float = ChanceOptions.min_success
    chance_samples: int = ChanceOptions.samples
    chance_confirm: int = ChanceOptions.confirm_samples
    chance_control_mm: float = 0.0
    chance_control_deg: float = 0.0
    chance_physics_candidates: int = CHECKED_CANDIDATES
    chance_physics_samples: int = ChanceOptions.physics_samples
    chance_physics_alpha: float = ChanceOptions.physics_alpha

    def __post_init__(self) -> None:
        require(self.width_step_mm > 0, "plan.width_step_mm", self.width_step_mm, "> 0 mm")
        require(isinstance(self.hand, Hand), "hand", self.hand, "a Hand")
        if self.hand.square != self.square:
            object.__setattr__(self, "hand", replace(self.hand, square=self.square))
        self.chance  # noqa: B018  (ChanceOptions checks min_success and the sample counts)

    @property
    def chance(self) -> ChanceOptions:
        """The chance planner's options of `plan --chance`."""
        return ChanceOptions(self.min_success, self.chance_samples, self.chance_confirm,
                             control_xy_mm=self.chance_control_mm,
                             control_theta_deg=self.chance_control_deg,
                             physics_candidates=self.chance_physics_candidates,
                             physics_samples=self.chance_physics_samples,
                             physics_alpha=self.chance_physics_alpha)  # fmt: skip
