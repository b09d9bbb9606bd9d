"""The parallel-jaw gripper model: two round fingers closing along one line (the force-closure
baseline's hand, `cagepipe.grasp.antipodal`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cagepipe.errors import PlanError


@dataclass(frozen=True)
class ParallelJaw:
    """A two-finger parallel-jaw gripper.

    Attributes
    ----------
    finger_radius_mm : float
        Radius of each round finger (5 mm, as the caging hand's poles).
    width_min_mm, width_max_mm : float
        Finger-centre distance when closed and when fully open (10..80 mm, the caging hand's
        actuated range).
    friction : float
        Coulomb friction coefficient μ between finger and object (0.4 by default).
    approach_margin_mm : float
        Each finger comes down this far outside its contact along the closing line.
    """

    finger_radius_mm: float = 5.0
    width_min_mm: float = 10.0
    width_max_mm: float = 80.0
    friction: float = 0.4
    approach_margin_mm: float = 5.0

    def __post_init__(self) -> None:
        if not 0 <= self.width_min_mm < self.width_max_mm:
            raise PlanError(
                f"jaw width range must satisfy 0 <= min < max, got "
                f"{self.width_min_mm}..{self.width_max_mm} mm"
            )
        if self.finger_radius_mm < 0 or self.approach_margin_mm < 0:
            raise PlanError(
                f"jaw finger radius and approach margin must be >= 0 mm, got "
                f"{self.finger_radius_mm} and {self.approach_margin_mm}"
            )
        if not self.friction > 0:
            raise PlanError(f"friction coefficient μ must be > 0, got {self.friction}")

    @property
    def cone_half_angle_rad(self) -> float:
        """Friction cone half-angle atan(μ)."""
        return float(np.arctan(self.friction))
