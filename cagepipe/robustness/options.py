"""Settings of the robustness experiment (config section ``robustness``), validated once."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import ClassVar

from cagepipe.caging.cspace import Grid
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.parallel_jaw import ParallelJaw
from cagepipe.grasp.chance import CHANCE_SAMPLES_MAX, CHECKED_CANDIDATES, ChanceOptions
from cagepipe.options import N_B_BOXES, require, require_distinct, require_seed
from cagepipe.shapes.demo import DEMO_OUTLINES
from cagepipe.shapes.mpeg7 import MPEG7_FILES
from cagepipe.stats import N_BOOT_MAX

CAPTURES_MAX = 1000
"""Most captures (object poses) per object: each is every condition × method, planned and
picked (minutes of CPU); more is a typo that would run for days."""

FRAMES_MAX = 1000
"""Most frames per simulated capture (the SR4000 at 20 Hz for 50 s; 0.7 MiB a frame)."""

OBJECTS_PER_KIND_MAX = 1000
"""Most random shapes per group in the object mix (each object is one robustness job)."""


@dataclass(frozen=True)
class RobustnessOptions:
    """Settings of the experiment (lengths mm, angles as named).

    Attributes
    ----------
    captures : int
        Captures (object poses) per object; every condition sees the same ones.
    noise_levels : tuple of float
        SR4000 noise scales of the *shape* condition (1 = the sensor as specified).
    pose_errors_mm : tuple of float
        Levels e of the *pose* condition: the executed configuration is off by a rigid error
        drawn uniformly in a disc of radius e mm and ±e degrees (true shape, no perception).
    combined_level : float
        SR4000 noise scale of the *combined* condition (with the control error).
    control_xy_mm, control_theta_deg : float
        Bounds of the uniform control error of the *combined* condition.
    pose_jitter_mm : float
        The object's centre is drawn uniformly within ±this of (300, 0) mm; θ uniformly.
    n_frames : int
        Frames per capture (fused by perception; >= 2 gives perception's error bound).
    refine_outline : bool
        Perceive with the model-based outline refinement (`sensing.outline_fit`; config
        robustness.refine_outline). It models the same simulator that makes the captures.
    width_step_mm : float
        Step between the caging hand's open widths.
    hand : Hand
        The one-actuator hand (config section ``hand``; the square hand and the jaws copy its
        range and finger radius).
    friction : float
        μ of the antipodal baseline.
    approach_margin_mm : float
        Jaw clearance beyond the contacts at approach.
    antipodal_theta_step_deg, antipodal_offset_step_mm : float
        Closing-line search of the antipodal planner.
    n_b : int
        Caging threshold (boxes); from the ``grid`` section.
    seed : int
        Seed of poses, control errors and captures.
    demo_objects : tuple of str
        Section V demo objects in the mix.
    random_per_group, random_seed : int
        Random shapes per group a, b, c and their generator seed.
    mpeg7_shapes, mpeg7_seed : int
        MPEG-7 shapes (one per class) and the seed of their pick.
    grid_boxes_xy : int
        C-space boxes along x and y (the plate around a perceived object is wider).
    grid_extent_mm : float
        C-space x and y range [-L, L].
    ntheta_boxes : int
        C-space boxes along θ; from the ``grid`` section.
    max_failure_logs : int
        Failed trials logged to Rerun per object.
    physics : bool
        Score every trial by a MuJoCo pick too (`physics.pick.run_pick`, default settings).
    n_boot : int
        Bootstrap resamples of the object-clustered intervals.
    min_success, chance_samples, chance_confirm : float, int, int
        caging_chance's acceptance level and sample counts (`grasp.chance.ChanceOptions`).
    chance_physics_candidates, chance_physics_samples, chance_physics_alpha : int, int, float
        caging_chance's MuJoCo check of its choice (`grasp.physics_check`; 0 candidates: off)
        and the level at which its slips refuse the plan.
    """

    CONFIG_KEYS: ClassVar[dict[str, str]] = {
        "control_error_mm": "control_xy_mm",
        "control_error_deg": "control_theta_deg",
        "frames": "n_frames",
    }

    captures: int = 1
    noise_levels: tuple[float, ...] = (0.0, 1.0, 2.0)
    pose_errors_mm: tuple[float, ...] = (0.0, 2.0, 4.0, 7.0)
    combined_level: float = 1.0
    control_xy_mm: float = 2.0
    control_theta_deg: float = 2.0
    pose_jitter_mm: float = 10.0
    n_frames: int = 20
    refine_outline: bool = False
    width_step_mm: float = 2.0
    hand: Hand = field(default_factory=Hand)
    friction: float = 0.4
    approach_margin_mm: float = 5.0
    antipodal_theta_step_deg: float = 5.0
    antipodal_offset_step_mm: float = 2.0
    n_b: int = N_B_BOXES
    seed: int = 0
    demo_objects: tuple[str, ...] = tuple(DEMO_OUTLINES)
    random_per_group: int = 2
    random_seed: int = 8
    mpeg7_shapes: int = 4
    mpeg7_seed: int = 8
    grid_boxes_xy: int = 196
    grid_extent_mm: float = 130.0
    ntheta_boxes: int = 144
    max_failure_logs: int = 60
    physics: bool = True
    n_boot: int = 2000
    min_success: float = ChanceOptions.min_success
    chance_samples: int = ChanceOptions.samples
    chance_confirm: int = ChanceOptions.confirm_samples
    chance_physics_candidates: int = CHECKED_CANDIDATES
    chance_physics_samples: int = ChanceOptions.physics_samples
    chance_physics_alpha: float = ChanceOptions.physics_alpha

    def __post_init__(self) -> None:
        r = "robustness"
        for key in ("chance_samples", "chance_confirm"):
            n = getattr(self, key)
            require(1 <= n <= CHANCE_SAMPLES_MAX, f"{r}.{key}", n, f"1..{CHANCE_SAMPLES_MAX}")
        self.chance  # noqa: B018  (ChanceOptions checks min_success)
        require(1 <= self.captures <= CAPTURES_MAX, f"{r}.captures", self.captures,
                f"1..{CAPTURES_MAX}")  # fmt: skip
        require(
            len(self.noise_levels) > 0 and min(self.noise_levels) >= 0,
            f"{r}.noise_levels",
            self.noise_levels,
            "a non-empty list of scales >= 0",
        )
        require(
            len(self.pose_errors_mm) > 0 and min(self.pose_errors_mm) >= 0,
            f"{r}.pose_errors_mm",
            self.pose_errors_mm,
            "a non-empty list of errors >= 0 mm",
        )
        require_distinct(self.noise_levels, f"{r}.noise_levels")
        require_distinct(self.pose_errors_mm, f"{r}.pose_errors_mm")
        require_distinct(self.demo_objects, f"{r}.demo_objects")
        require(self.combined_level >= 0, f"{r}.combined_level", self.combined_level, ">= 0")
        require(100 <= self.n_boot <= N_BOOT_MAX, f"{r}.n_boot", self.n_boot, f"100..{N_BOOT_MAX}")
        for key in ("control_xy_mm", "control_theta_deg", "pose_jitter_mm", "approach_margin_mm"):
            require(getattr(self, key) >= 0, f"{r}.{key}", getattr(self, key), ">= 0")
        require(1 <= self.n_frames <= FRAMES_MAX, f"{r}.frames", self.n_frames, f"1..{FRAMES_MAX}")
        for key in ("width_step_mm", "antipodal_theta_step_deg", "antipodal_offset_step_mm"):
            require(getattr(self, key) > 0, f"{r}.{key}", getattr(self, key), "> 0")
        require(self.friction >= 0, f"{r}.friction", self.friction, ">= 0")
        require(self.n_b >= 0, "grid.n_b_boxes", self.n_b, ">= 0")
        unknown = sorted(set(self.demo_objects) - set(DEMO_OUTLINES))
        require(not unknown, f"{r}.demo_objects", unknown, ", ".join(DEMO_OUTLINES))
        for key, most in (
            ("random_per_group", OBJECTS_PER_KIND_MAX),
            ("mpeg7_shapes", MPEG7_FILES),
        ):
            n = getattr(self, key)
            require(0 <= n <= most, f"{r}.{key}", n, f"0..{most}")
        require(self.max_failure_logs >= 0, f"{r}.max_failure_logs", self.max_failure_logs, ">= 0")
        for key in ("seed", "random_seed", "mpeg7_seed"):
            require_seed(getattr(self, key), f"{r}.{key}")
        require(self.grid_boxes_xy >= 4, f"{r}.grid_boxes_xy", self.grid_boxes_xy, ">= 4")
        require(self.grid_extent_mm > 0, f"{r}.grid_extent_mm", self.grid_extent_mm, "> 0 mm")
        require(self.ntheta_boxes >= 4, "grid.ntheta_boxes", self.ntheta_boxes, ">= 4")

    @property
    def grid(self) -> Grid:
        """The C-space grid of the trials: grid_boxes_xy² × ntheta_boxes over ±grid_extent_mm."""
        n = self.grid_boxes_xy
        return Grid(n, n, self.ntheta_boxes, self.grid_extent_mm)

    @property
    def square_hand(self) -> Hand:
        """The Fig. 1(d) hand with the same range and fingers."""
        h = self.hand
        return Hand(h.fixed_distance_mm, h.width_min_mm, h.width_max_mm, h.finger_radius_mm, True)

    @property
    def chance(self) -> ChanceOptions:
        """caging_chance's planner options (the experiment's seed; execution exact)."""
        return ChanceOptions(self.min_success, self.chance_samples, self.chance_confirm,
                             seed=self.seed, physics_candidates=self.chance_physics_candidates,
                             physics_samples=self.chance_physics_samples,
                             physics_alpha=self.chance_physics_alpha)  # fmt: skip

    @property
    def chance_controlled(self) -> ChanceOptions:
        """caging_chance's planner options in the *combined* condition: its samples carry the
        condition's control error (the arm's known accuracy)."""
        return replace(self.chance, control_xy_mm=self.control_xy_mm,
                       control_theta_deg=self.control_theta_deg)  # fmt: skip

    @property
    def jaw(self) -> ParallelJaw:
        """The antipodal baseline's gripper: the hand's range and fingers."""
        h = self.hand
        return ParallelJaw(
            h.finger_radius_mm,
            h.width_min_mm,
            h.width_max_mm,
            self.friction,
            self.approach_margin_mm,
        )


def options_json(options: RobustnessOptions) -> dict:
    """JSON-ready options (for logs)."""
    d = asdict(options)
    d["hand"] = asdict(options.hand)
    return d
