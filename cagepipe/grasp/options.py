"""Options of the plan stage (config section ``plan``): the hand, the width step, the rule."""

from __future__ import annotations

from dataclasses import dataclass

from cagepipe.geometry.formation import Hand
from cagepipe.grasp.chance import ChanceOptions
from cagepipe.options import require


@dataclass(frozen=True)
class PlanOptions:
    """How `cagepipe cspace` and `cagepipe plan` map and plan (lengths in mm).

    Attributes
    ----------
    fixed_distance_mm : float
        Fixed inter-finger distance h along y (3/8 of the 80 mm circle).
    width_min_mm, width_max_mm : float
        Actuated inter-finger distance w along x, closed and open.
    finger_radius_mm : float
        Pole finger radius r_f (an assumption; the paper does not give it).
    square : bool
        Plan with the Fig. 1(d) square hand (w = h, one actuator) instead.
    width_step_mm : float
        Step of the open widths planned over and closed through in the squeeze.
    certified : bool
        Plan on the certified C-obstacle rule (sound cages, far fewer of them).
    certify : bool
        Plan only proven cages: certify each candidate region on refined local grids
        (`caging.certify`) and take the largest certified margin (`grasp.certified`).
    min_success, chance_samples, chance_confirm : float, int, int
        `plan --chance`: acceptance level and sample counts (`grasp.chance.ChanceOptions`).
    """

    fixed_distance_mm: float = 30.0
    width_min_mm: float = 10.0
    width_max_mm: float = 80.0
    finger_radius_mm: float = 5.0
    square: bool = False
    width_step_mm: float = 2.0
    certified: bool = False
    certify: bool = True
    min_success: float = 0.9
    chance_samples: int = 32
    chance_confirm: int = 96

    def __post_init__(self) -> None:
        require(self.width_step_mm > 0, "plan.width_step_mm", self.width_step_mm, "> 0 mm")
        require(
            self.finger_radius_mm >= 0, "plan.finger_radius_mm", self.finger_radius_mm, ">= 0 mm"
        )
        self.hand  # noqa: B018  (the hand checks its own widths and fixed distance)
        self.chance  # noqa: B018  (ChanceOptions checks min_success and the sample counts)

    @property
    def chance(self) -> ChanceOptions:
        """The chance planner's options of `plan --chance`."""
        return ChanceOptions(self.min_success, self.chance_samples, self.chance_confirm)

    @property
    def hand(self) -> Hand:
        """The one-actuator hand (or the square hand) of these options."""
        return Hand(
            self.fixed_distance_mm,
            self.width_min_mm,
            self.width_max_mm,
            self.finger_radius_mm,
            self.square,
        )
