"""Options of the formation study (config section ``study``): its two designs and sharding."""

from __future__ import annotations

from dataclasses import dataclass, field

from cagepipe.caging.certify.answers import METHODS
from cagepipe.options import require, require_distinct, require_seed
from cagepipe.study.formations import StudyFormation, study_formations, sweep_formations

DESIGNS = ("study", "sweep", "sweep_full")
"""The basic design grid (+ the Fig. 1(d) squares), the fine sweep of w and h on a seeded
sample of each set, and the same sweep on every shape of every set."""

SWEEP_DESIGNS = ("sweep", "sweep_full")
"""The designs whose formations are the fine sweep (and whose tables are the sweep's)."""


@dataclass(frozen=True)
class SweepOptions:
    """The fine sweep (``study.sweep``): w and h in min..max, `step_mm` apart, on a sample.

    Attributes
    ----------
    min_mm, max_mm, step_mm : float
        Smallest and largest w and h, and their step.
    shapes_per_set : int
        Seeded sample of each set the sweep runs on.
    seed : int
        Seed of that sample.
    shapes_per_shard : int
        Shapes per sweep job.
    full_shapes_per_shard : int
        Shapes per job of the full sweep (``sweep_full``: every shape of every set).
    """

    min_mm: float = 10.0
    max_mm: float = 80.0
    step_mm: float = 5.0
    shapes_per_set: int = 25
    seed: int = 0
    shapes_per_shard: int = 25
    full_shapes_per_shard: int = 100

    def __post_init__(self) -> None:
        s = "study.sweep"
        require(0 < self.min_mm <= self.max_mm, f"{s}.min_mm", self.min_mm, "0 < min_mm <= max_mm")
        require(self.step_mm > 0, f"{s}.step_mm", self.step_mm, "> 0 mm")
        require(self.shapes_per_set >= 1, f"{s}.shapes_per_set", self.shapes_per_set, ">= 1")
        require(self.shapes_per_shard >= 1, f"{s}.shapes_per_shard", self.shapes_per_shard, ">= 1")
        full = self.full_shapes_per_shard
        require(full >= 1, f"{s}.full_shapes_per_shard", full, ">= 1")
        require_seed(self.seed, f"{s}.seed")


@dataclass(frozen=True)
class DesignCertifyOptions:
    """Design-level certification (``study.certified_design``, target ``certified_design``).

    Attributes
    ----------
    shapes_per_set : int
        Seeded sample of shapes per set whose designs are certified.
    seed : int
        Seed of that sample.
    shapes_per_chunk : int
        Shapes of a set's sample per job.
    rows_h_mm : tuple of float
        One-actuator rows (h fixed, every width of the full sweep) certified beside the basic
        design (empty: the basic design only).
    retry_rounds : int
        Leak refinements of the second pass over a shape's undecided formations when none is a
        proven cage (0, or not above the certifier's default: no second pass).
    method : str
        The certifier (`caging.certify.answers.METHODS`): "slabs", the δ-complete θ-slab
        certifier (cage, escape or marginal), or "boxes".
    delta_mm : float
        The tolerance δ (mm): cages hold for fingers thinner by δ (slabs; boxes with δ too).
    """

    shapes_per_set: int = 100
    seed: int = 0
    shapes_per_chunk: int = 25
    rows_h_mm: tuple[float, ...] = (10.0, 20.0, 30.0, 40.0)
    retry_rounds: int = 64
    method: str = "slabs"
    delta_mm: float = 0.05

    def __post_init__(self) -> None:
        s = "study.certified_design"
        require(self.method in METHODS, f"{s}.method", self.method, f"one of {METHODS}")
        require(self.delta_mm >= 0.01, f"{s}.delta_mm", self.delta_mm, ">= 0.01 mm")
        require(self.shapes_per_set >= 1, f"{s}.shapes_per_set", self.shapes_per_set, ">= 1")
        chunk = self.shapes_per_chunk
        require(chunk >= 1, f"{s}.shapes_per_chunk", chunk, ">= 1")
        rows = self.rows_h_mm
        require(not rows or min(rows) > 0, f"{s}.rows_h_mm", rows, "lengths > 0 mm")
        require(self.retry_rounds >= 0, f"{s}.retry_rounds", self.retry_rounds, ">= 0")
        require_seed(self.seed, f"{s}.seed")
        require_distinct(rows, f"{s}.rows_h_mm")


@dataclass(frozen=True)
class StudyOptions:
    """The formation study (lengths mm).

    Attributes
    ----------
    finger_radius_mm : float
        Finger radius of every formation (0: thin poles, as in the paper).
    widths_mm, heights_mm : tuple of float
        The basic design grid: w along x (columns), h along y (rows).
    square_sides_mm : tuple of float
        Fig. 1(d) square formations tested beside the grid.
    shapes_per_shard : int
        Shapes per study job.
    failure_examples : int
        Failure examples per set in the figures and Rerun logs.
    certify_per_set : int
        Caged verdicts per set certified (target ``certified``), stratified by row h.
    certify_seed : int
        Seed of that sample.
    certify_per_chunk : int
        Verdicts of a set's sample per certification job.
    certify_retry_rounds : int
        Leak refinements of a second pass over the verdicts left undecided by the certifier's
        default budget (0, or not above the default: no second pass).
    certified_design : DesignCertifyOptions
    sweep : SweepOptions
    """

    finger_radius_mm: float = 0.0
    widths_mm: tuple[float, ...] = (16.0, 32.0, 48.0, 64.0, 80.0)
    heights_mm: tuple[float, ...] = (10.0, 20.0, 30.0, 40.0)
    square_sides_mm: tuple[float, ...] = (16.0, 32.0, 48.0, 64.0, 80.0)
    shapes_per_shard: int = 125
    failure_examples: int = 4
    certify_per_set: int = 500
    certify_seed: int = 0
    certify_per_chunk: int = 50
    certify_retry_rounds: int = 0
    certified_design: DesignCertifyOptions = field(default_factory=DesignCertifyOptions)
    sweep: SweepOptions = field(default_factory=SweepOptions)

    def __post_init__(self) -> None:
        s = "study"
        require(self.finger_radius_mm >= 0, f"{s}.finger_radius_mm", self.finger_radius_mm, ">= 0")
        for key in ("widths_mm", "heights_mm"):
            values = getattr(self, key)
            require(len(values) > 0 and min(values) > 0, f"{s}.{key}", values, "lengths > 0 mm")
        sides = self.square_sides_mm
        require(not sides or min(sides) > 0, f"{s}.square_sides_mm", sides, "lengths > 0 mm")
        require(self.shapes_per_shard >= 1, f"{s}.shapes_per_shard", self.shapes_per_shard, ">= 1")
        require(self.failure_examples >= 0, f"{s}.failure_examples", self.failure_examples, ">= 0")
        require(self.certify_per_set >= 1, f"{s}.certify_per_set", self.certify_per_set, ">= 1")
        chunk = self.certify_per_chunk
        require(chunk >= 1, f"{s}.certify_per_chunk", chunk, ">= 1")
        retry = self.certify_retry_rounds
        require(retry >= 0, f"{s}.certify_retry_rounds", retry, ">= 0")
        require_seed(self.certify_seed, f"{s}.certify_seed")
        for key in ("widths_mm", "heights_mm", "square_sides_mm"):
            require_distinct(getattr(self, key), f"{s}.{key}")

    def formations(self, design: str) -> list[StudyFormation]:
        """The formations of `design` ('study', 'sweep' or 'sweep_full')."""
        if design in SWEEP_DESIGNS:
            s = self.sweep
            return sweep_formations(s.min_mm, s.max_mm, s.step_mm)
        return study_formations(self.widths_mm, self.heights_mm, self.square_sides_mm)

    def sharding(self, design: str) -> tuple[int, int | None, int]:
        """(shapes per shard, seeded sample size or None, sample seed) of `design`."""
        if design == "sweep":
            return self.sweep.shapes_per_shard, self.sweep.shapes_per_set, self.sweep.seed
        if design == "sweep_full":
            return self.sweep.full_shapes_per_shard, None, 0
        return self.shapes_per_shard, None, 0
