"""Options of certification where a verdict drives a robot (config section ``certify``)."""

from __future__ import annotations

from dataclasses import dataclass

from cagepipe.caging.certify.answers import Refinement
from cagepipe.options import require


@dataclass(frozen=True)
class CertifyOptions:
    """How plans and `cagepipe cage --certify` certify a cage.

    Attributes
    ----------
    delta_mm : float or None
        Tolerance δ (mm): a cage holds with every finger thinner by δ, an escape is an exact
        path, and what is neither is marginal (`Refinement.delta_mm`); about a finger's
        manufacturing tolerance, e.g. 0.05. None: no tolerance (cage, escape or undecided at
        the default floor), the default while δ = 0.05 mm costs minutes on some recordings.
    """

    delta_mm: float | None = None

    def __post_init__(self) -> None:
        if self.delta_mm is not None:
            require(self.delta_mm >= 0.01, "certify.delta_mm", self.delta_mm, ">= 0.01 mm")

    @property
    def refinement(self) -> Refinement:
        """The certifier's schedule for this tolerance."""
        return Refinement(delta_mm=self.delta_mm)
