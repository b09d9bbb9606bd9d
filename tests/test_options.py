"""Stage options: one source for each parameter (the config schema and the dataclasses agree),
sections validated once with errors naming the key, CLI flags overriding fields."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from cagepipe.arm.options import ReplayOptions
from cagepipe.caging.certify.options import CertifyOptions
from cagepipe.cli import build_parser
from cagepipe.cli.args import grid_options, plan_options
from cagepipe.errors import ConfigError
from cagepipe.geometry.formation import Hand
from cagepipe.grasp.options import PlanOptions
from cagepipe.options import GridOptions, config_defaults, from_section
from cagepipe.robustness import RobustnessOptions
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.shapes import ShapesOptions
from cagepipe.study.options import StudyOptions

REPO = Path(__file__).resolve().parents[1]
SCHEMA = yaml.safe_load((REPO / "workflow/schemas/config.schema.yaml").read_text())
CONFIG = yaml.safe_load((REPO / "workflow/config.yaml").read_text())
STAGES = {
    "capture": PerceptionOptions,
    "certify": CertifyOptions,
    "grid": GridOptions,
    "hand": Hand,
    "plan": PlanOptions,
    "replay": ReplayOptions,
    "robustness": RobustnessOptions,
    "shapes": ShapesOptions,
    "study": StudyOptions,
}


def schema_defaults(section: str) -> dict:
    props = SCHEMA["properties"][section]["properties"]
    out = {}
    inputs = getattr(STAGES[section], "WORKFLOW_KEYS", ())
    for key, spec in props.items():
        if key in inputs:
            continue
        if "properties" in spec:
            out[key] = {k: v["default"] for k, v in spec["properties"].items() if "default" in v}
        else:
            out[key] = spec["default"]
    return out


@pytest.mark.parametrize("section", sorted(STAGES))
def test_schema_defaults_are_the_dataclass_defaults(section):
    ours = config_defaults(STAGES[section])
    theirs = schema_defaults(section)
    assert set(theirs) <= set(ours), f"config keys without a field: {set(theirs) - set(ours)}"
    for key, value in theirs.items():
        if isinstance(value, dict):
            assert {k: ours[key][k] for k in value} == value, key
        else:
            assert ours[key] == value, key


@pytest.mark.parametrize("section", sorted(STAGES))
def test_the_shipped_config_section_builds_its_options(section):
    options = from_section(STAGES[section], CONFIG[section], name=section)
    inputs = getattr(STAGES[section], "WORKFLOW_KEYS", ())
    for key, value in CONFIG[section].items():
        if key in inputs:
            continue
        field = getattr(STAGES[section], "CONFIG_KEYS", {}).get(key, key)
        got = getattr(options, field)
        if isinstance(value, dict) and isinstance(got, dict):  # a flat mapping (replay.physics)
            assert {k: got[k] for k in value} == value
        elif isinstance(value, dict):
            nested = {k: getattr(got, k) for k in value}
            assert {k: list(v) if isinstance(v, tuple) else v for k, v in nested.items()} == value
        else:
            assert (list(got) if isinstance(got, tuple) else got) == value, key


@pytest.mark.parametrize(
    ("section", "values", "message"),
    [
        ("plan", {"width_step": 2.0}, r"plan\.width_step: unknown key; valid: .*width_step_mm"),
        ("plan", {"width_step_mm": 0}, r"plan\.width_step_mm = 0\.0 is out of range; valid: > 0"),
        ("hand", {"finger_radius_mm": float("nan")}, r"hand\.finger_radius_mm: .*finite"),
        ("hand", {"finger_radius_mm": -1}, r"hand: finger_radius_mm must be >= 0 mm, got -1"),
        ("hand", {"width_min_mm": 90}, r"hand: hand width range must satisfy 0 < min < max"),
        ("plan", {"square": "yes"}, r"plan\.square: expected true or false"),
        ("grid", {"n_b_boxes": 2.5}, r"grid\.n_b_boxes: expected an integer"),
        ("study", {"sweep": {"step_mm": -5}}, r"study\.sweep\.step_mm = -5\.0 is out of range"),
        ("study", {"widths_mm": [16, "wide"]}, r"study\.widths_mm\[1\]: expected a number"),
        ("grid", {"supersample": 2}, r"grid\.supersample = 2 .* odd integer"),
        ("robustness", {"frames": 0}, r"robustness\.frames = 0 is out of range"),
        ("robustness", {"demo_objects": ["sphere"]}, r"robustness\.demo_objects .*box"),
        ("hand", {"width_mm": 3}, r"hand\.width_mm: unknown key"),
        ("replay", {"grasp_height_mm": -50}, r"replay\.grasp_height_mm = -50\.0 is out of range"),
        ("replay", {"place": {"x_mm": 1}}, r"replay\.place: .*y_mm"),
        ("replay", {"control_rate_hz": 0}, r"replay\.control_rate_hz = 0\.0 is out of range"),
        ("shapes", {"random_shapes": 0}, r"shapes\.random_shapes = 0 .*; valid: 1\.\.1000000"),
        ("shapes", {"random_seeds": {"d": 4}}, r"shapes\.random_seeds\.d: unknown key"),
        ("shapes", {"mpeg7_border": "crop"}, r"shapes\.mpeg7_border = 'crop' .* pad, skip"),
    ],
)
def test_a_bad_value_is_one_error_naming_its_key(section, values, message):
    with pytest.raises(ConfigError, match=message):
        from_section(STAGES[section], values, name=section)


def test_cli_flags_override_the_section_they_are_handed():
    sections = {
        "hand": {"finger_radius_mm": 3.0, "width_max_mm": 70.0},
        "plan": {"width_step_mm": 4.0, "square": True},
        "grid": {"nx_boxes": 60},
    }
    argv = ["plan", "--polygon", "p.json", "--out", "o.json", "--options", json.dumps(sections)]
    args = build_parser(["plan"]).parse_args([*argv, "--width-step", "3", "--finger-radius", "2"])
    options, grid = plan_options(args), grid_options(args)
    assert options.width_step_mm == 3.0
    assert options.hand == Hand(width_max_mm=70.0, finger_radius_mm=2.0, square=True)
    assert grid.nx_boxes == 60 and grid.ny_boxes == GridOptions().ny_boxes
    args = build_parser(["plan"]).parse_args(argv[:5])
    assert plan_options(args) == PlanOptions() and grid_options(args) == GridOptions()


def test_the_plan_and_the_robustness_experiment_read_one_hand_section():
    from cagepipe.cli.robustness import robustness_options

    hand = {"fixed_distance_mm": 25.0, "width_min_mm": 12.0, "width_max_mm": 70.0}
    sections = json.dumps({"hand": hand, "plan": {}, "robustness": {"captures": 1}})
    plan = build_parser(["plan"]).parse_args(
        ["plan", "--polygon", "p", "--out", "o", "--options", sections]
    )
    run = ["robustness", "run", "--objects", "o.json", "--object", "box", "--out", "t.parquet"]
    robust = build_parser(["robustness"]).parse_args([*run, "--options", sections])
    assert plan_options(plan).hand == robustness_options(robust).hand == Hand(**hand)
    assert PlanOptions(hand=Hand(**hand), square=True).hand == Hand(**hand, square=True)
    twice = json.dumps({"hand": hand, "robustness": {"hand": hand}})
    with pytest.raises(
        ConfigError, match=r"robustness\.hand: unknown key; the hand is config section hand"
    ):
        robustness_options(build_parser(["robustness"]).parse_args([*run, "--options", twice]))


def test_shape_flags_override_the_shapes_section():
    from cagepipe.cli.shapes import shapes_options

    section = json.dumps({"shapes": {"random_shapes": 40, "random_seeds": {"b": 9}}})
    argv = ["shapes", "random", "--group", "b", "--out", "s.parquet", "--options", section]
    args = build_parser(["shapes"]).parse_args(argv)
    options = shapes_options(args)
    assert options.random_shapes == 40 and options.seed_of("b") == 9 and options.seed_of("a") == 1
    args = build_parser(["shapes"]).parse_args([*argv, "--n", "7", "--diameter", "60"])
    assert shapes_options(args).random_shapes == 7 and shapes_options(args).diameter_mm == 60.0
    mpeg7 = ["shapes", "mpeg7", "--dir", "d", "--out", "m.parquet"]
    assert shapes_options(build_parser(["shapes"]).parse_args(mpeg7)) == ShapesOptions()


def test_replay_flags_override_the_replay_section():
    from cagepipe.cli.replay import replay_options

    section = {"replay": {"grasp_height_mm": 8.0, "place": {"x_mm": 260, "y_mm": 5}}}
    argv = ["replay", "--plan", "p.json", "--driver", "sim", "--out", "d"]
    args = build_parser(["replay"]).parse_args([*argv, "--options", json.dumps(section)])
    options = replay_options(args)
    assert options.grasp_height_mm == 8.0 and options.settings().place == (260.0, 5.0, 0.0)
    args = build_parser(["replay"]).parse_args(
        [
            *argv,
            "--options",
            json.dumps(section),
            "--place",
            "240,0,0.5",
            "--physics",
            "friction=0.9",
        ]
    )
    options = replay_options(args)
    assert options.settings().place == (240.0, 0.0, 0.5)
    assert options.settings().physics.contact.friction == 0.9
    assert replay_options(build_parser(["replay"]).parse_args(argv)) == ReplayOptions()
