"""Options of the shapes stage (config section ``shapes``): set sizes, seeds, the scale."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from cagepipe.options import require, require_seed
from cagepipe.shapes.mpeg7 import BORDER_RULES, MPEG7_FILES, MPEG7_SAMPLE, TOLERANCE_MM
from cagepipe.shapes.shape import DIAMETER_MM

MAX_SHAPES = 1_000_000
"""Largest Alg. 1 set a run makes (the study's sets hold 1000); beyond it, a typo."""


@dataclass(frozen=True)
class RandomSeeds:
    """Seed of each Alg. 1 group (``shapes.random_seeds``); the same seed, the same set."""

    a: int = 1
    b: int = 2
    c: int = 3

    def __post_init__(self) -> None:
        for group in ("a", "b", "c"):
            require_seed(getattr(self, group), f"shapes.random_seeds.{group}")


@dataclass(frozen=True)
class ShapesOptions:
    """How `cagepipe shapes random` and `cagepipe shapes mpeg7` make the sets (lengths in mm).

    Attributes
    ----------
    diameter_mm : float
        Background circle D every shape is scaled into.
    random_shapes : int
        Shapes per Alg. 1 group.
    random_seeds : RandomSeeds
        Seed of each group.
    mpeg7_shapes : int
        Class-stratified MPEG-7 sample size (ignored with `mpeg7_all`).
    mpeg7_all : bool
        Take every imported silhouette instead of a sample.
    mpeg7_seed : int
        Seed of the sample.
    mpeg7_tolerance_mm : float
        Outline simplification after scaling.
    mpeg7_border : {'pad', 'skip'}
        Silhouettes touching the image frame: import them (pad) or skip them.
    """

    WORKFLOW_KEYS = ("mpeg7_dir", "mpeg7_url", "mpeg7_sha256")

    diameter_mm: float = DIAMETER_MM
    random_shapes: int = 1000
    random_seeds: RandomSeeds = field(default_factory=RandomSeeds)
    mpeg7_shapes: int = MPEG7_SAMPLE
    mpeg7_all: bool = False
    mpeg7_seed: int = 0
    mpeg7_tolerance_mm: float = TOLERANCE_MM
    mpeg7_border: str = "pad"

    def __post_init__(self) -> None:
        d = self.diameter_mm
        require(math.isfinite(d) and d > 0, "shapes.diameter_mm", d, "finite > 0 mm")
        n = self.random_shapes
        require(1 <= n <= MAX_SHAPES, "shapes.random_shapes", n, f"1..{MAX_SHAPES}")
        n = self.mpeg7_shapes
        require(1 <= n <= MPEG7_FILES, "shapes.mpeg7_shapes", n, f"1..{MPEG7_FILES}")
        require_seed(self.mpeg7_seed, "shapes.mpeg7_seed")
        t = self.mpeg7_tolerance_mm
        require(math.isfinite(t) and t >= 0, "shapes.mpeg7_tolerance_mm", t, "finite >= 0 mm")
        require(
            self.mpeg7_border in BORDER_RULES,
            "shapes.mpeg7_border",
            self.mpeg7_border,
            ", ".join(BORDER_RULES),
        )

    def seed_of(self, group: str) -> int:
        """The configured seed of Alg. 1 group `group`."""
        return getattr(self.random_seeds, group)
