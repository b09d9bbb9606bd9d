"""Bad input, round two, as properties: per verb, values of each class (non-finite, negative,
zero, huge, not integral, empty, duplicated, non-rigid, conflicting) end in the one error line
(exit 2, output folder untouched) or in a correct answer; a signal inside a compiled kernel
ends as one in Python does.

In-process (`cagepipe.cli.main`) except the signal stress test, which starts a few seeded
processes.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from cagepipe.cli import cage as cage_cli
from cagepipe.cli import main
from cagepipe.errors import InputFileError
from cagepipe.geometry.rigid import QUATERNION_NORM_TOLERANCE, quaternion_rotation
from tests.bad_input import HYPOTHESIS, PLAN, SQUARE, old_outputs, refused

FEW = settings(HYPOTHESIS, max_examples=6)

NON_FINITE = st.sampled_from(["nan", "inf", "-inf"])
NEGATIVE = st.floats(max_value=-1e-6, min_value=-1e300).map(repr)
HUGE_INT = st.integers(min_value=2**32, max_value=10**400).map(str)
NOT_INTEGRAL = st.floats(0.1, 1e6).filter(lambda v: v != int(v)).map(repr)
ZERO = st.sampled_from(["0", "0.0", "-0"])


def huge(least: float) -> st.SearchStrategy[str]:
    """Numbers above `least` (an upper bound) up to 1e300."""
    return st.floats(least * 1.001 + 1, 1e300).map(repr)


@pytest.fixture()
def inputs(bad_inputs) -> Path:
    return bad_inputs


@pytest.fixture()
def out(tmp_path) -> Path:
    return old_outputs(tmp_path / "out")


# (verb, arguments, flag, values that must be refused): one numeric flag a verb, each class
_NUMBERS = {
    "cage-formation": (
        "cage --polygon {i}/square.json --formation 60,50 --grid 40,40,16",
        "--formation",
        st.one_of(NON_FINITE, NEGATIVE, st.just("0")).map(lambda v: f"{v},50"),
    ),
    "cage-finger-radius": (
        "cage --polygon {i}/square.json --formation 60,50",
        "--finger-radius",
        st.one_of(NON_FINITE, NEGATIVE, huge(1e6)),
    ),
    "capture-seed": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap",
        "--seed",
        st.one_of(HUGE_INT, st.integers(max_value=-1).map(str), NOT_INTEGRAL),
    ),
    "capture-camera-height": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap",
        "--camera-height",
        st.one_of(NON_FINITE, NEGATIVE, st.just("0")),
    ),
    "perceive-max-diameter": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json",
        "--max-diameter",
        st.one_of(NON_FINITE, NEGATIVE, ZERO),
    ),
    "perceive-seed": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json",
        "--options",
        HUGE_INT.map(lambda n: f'{{"capture":{{"seed":{n}}}}}'),
    ),
    "perceive-target": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json",
        "--target",
        st.one_of(st.integers(max_value=-1).map(str), NOT_INTEGRAL, NON_FINITE),
    ),
    "cspace-extent": (
        "cspace --polygon {i}/square.json --out {o}/m.npz",
        "--extent",
        st.one_of(NON_FINITE, NEGATIVE, st.just("0")),
    ),
    "cspace-grid": (
        "cspace --polygon {i}/square.json --out {o}/m.npz",
        "--grid",
        st.one_of(HUGE_INT, st.integers(max_value=3).map(str)).map(lambda n: f"{n},40,16"),
    ),
    "plan-nb": (
        "plan --polygon {i}/square.json --out {o}/p.json",
        "--nb",
        st.one_of(st.integers(max_value=-1).map(str), NOT_INTEGRAL),
    ),
    "plan-width-step": (
        "plan --polygon {i}/square.json --out {o}/p.json",
        "--width-step",
        st.one_of(NON_FINITE, NEGATIVE, ZERO),
    ),
    "plan-chance-samples": (
        "plan --polygon {i}/square.json --out {o}/p.json",
        "--options",
        st.integers(10_001, 10**30).map(lambda n: f'{{"plan":{{"chance_samples":{n}}}}}'),
    ),
    "replay-velocity-scale": (
        "replay --plan {plan} --driver sim --out {o}",
        "--velocity-scale",
        st.one_of(NON_FINITE, NEGATIVE, st.just("0"), st.floats(1.001, 1e300).map(repr)),
    ),
    "shapes-seed": (
        "shapes random --group a --n 3 --out {o}/s.parquet",
        "--seed",
        st.one_of(HUGE_INT, st.integers(max_value=-1).map(str)),
    ),
    "shapes-diameter": (
        "shapes random --group a --n 3 --out {o}/s.parquet",
        "--diameter",
        st.one_of(NON_FINITE, NEGATIVE, ZERO),
    ),
    "study-shard-size": (
        "study run --shapes {i}/set.parquet --formations {i}/formations.json --out {o}/s.parquet",
        "--shard-size",
        st.one_of(st.integers(max_value=0).map(str), HUGE_INT, NOT_INTEGRAL),
    ),
    "study-widths": (
        "study formations --out {o}/f.json",
        "--widths",
        st.one_of(NON_FINITE, NEGATIVE, ZERO).map(lambda v: f"16,{v}"),
    ),
    "robustness-captures": (
        "robustness run --objects {i}/objects_x.json --object o --out {o}/t.parquet",
        "--captures",
        st.one_of(st.integers(max_value=0).map(str), NOT_INTEGRAL, st.integers(1001).map(str)),
    ),
    "robustness-pose-jitter": (
        "robustness run --objects {i}/objects_x.json --object o --out {o}/t.parquet",
        "--pose-jitter",
        st.one_of(NON_FINITE, NEGATIVE),
    ),
    "robustness-n-boot": (
        "robustness summarise --trials {i}/set.parquet --out-dir {o}",
        "--n-boot",
        st.one_of(st.integers(max_value=99), st.integers(100_001)).map(str),
    ),
}


@FEW
@given(data=st.data())
@pytest.mark.parametrize("case", sorted(_NUMBERS))
def test_a_bad_number_is_one_error_naming_its_flag_or_field(case, data, inputs, out, capsys):
    args, flag, values = _NUMBERS[case]
    value = data.draw(values)
    argv = [*args.format(i=inputs, o=out, plan=PLAN).split(), f"{flag}={value}"]
    line = refused(argv, out, capsys)
    if flag == "--options":  # names the field of the section
        section, field = re.match(r'{"(\w+)":{"(\w+)"', value).groups()
        assert f"{section}.{field}" in line, line
        return
    field = _FIELDS.get(flag, flag.removeprefix("--").replace("-", "_"))
    assert flag in line or field in line, line


_FIELDS = {"--nb": "n_b_boxes", "--extent": "extent_mm", "--target": "target",
           "--grid": "grid", "--pose-jitter": "pose_jitter_mm"}  # fmt: skip
"""Flags whose options field is named otherwise (the error names the field)."""


@FEW
@given(
    w=st.floats(allow_nan=True, allow_infinity=True, width=32),
    radius=st.floats(-10, 1e12, allow_nan=False),
    extent=st.one_of(st.floats(1e-12, 1e12), st.just(float("inf"))),
)
@pytest.mark.filterwarnings("error")  # a cast that overflows is a meaningless verdict
def test_any_cage_numbers_end_in_a_verdict_or_one_error(w, radius, extent, out, capsys, tmp_path):
    polygon = tmp_path / "square.json"
    polygon.write_text(json.dumps(SQUARE))
    numbers = [f"--formation={w!r},50", f"--finger-radius={radius!r}", f"--extent={extent!r}"]
    argv = ["cage", "--polygon", str(polygon), *numbers, "--grid", "40,40,16"]
    capsys.readouterr()
    code = main(argv)
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    if code == 0:
        verdict = json.loads(captured.out)
        assert isinstance(verdict["caged"], bool) and verdict["largest_region"] >= 0
    else:
        assert code == 2 and len(captured.err.strip().splitlines()) == 1, captured.err


# (arguments, list flag, the field the error names): lists that must be non-empty and distinct
_LISTS = {
    "study-widths": ("study formations --out {o}/f.json", "--widths", r"study\.widths_mm"),
    "study-heights": ("study formations --out {o}/f.json", "--heights", r"study\.heights_mm"),
    "robustness-noise-levels": (
        "robustness run --objects {i}/objects_x.json --object o --out {o}/t.parquet",
        "--noise-levels",
        r"robustness\.noise_levels",
    ),
    "robustness-pose-errors": (
        "robustness run --objects {i}/objects_x.json --object o --out {o}/t.parquet",
        "--pose-errors",
        r"robustness\.pose_errors_mm",
    ),
}


@FEW
@given(
    values=st.lists(st.integers(1, 80), min_size=1, max_size=5).flatmap(
        lambda vs: st.permutations([*vs, vs[0]])
    )
)
@pytest.mark.parametrize("case", sorted(_LISTS))
def test_a_repeated_list_value_is_refused(case, values, inputs, out, capsys):
    args, flag, field = _LISTS[case]
    argv = [*args.format(i=inputs, o=out).split(), flag, ",".join(map(str, values))]
    refused(argv, out, capsys, f"{field} = .* repeats")


@FEW
@given(commas=st.integers(1, 4).map(lambda n: "," * n))
@pytest.mark.parametrize("case", [*sorted(_LISTS), "robustness-demo"])
def test_an_empty_list_is_refused(case, commas, inputs, out, capsys):
    if case == "robustness-demo":  # and no other objects: an empty object set
        argv = ["robustness", "objects", "--demo", commas, "--random-per-group", "0", "--mpeg7",
                "0", "--out", f"{out}/o.json"]  # fmt: skip
        refused(argv, out, capsys, "no objects")
        return
    args, flag, field = _LISTS[case]
    argv = [*args.format(i=inputs, o=out).split(), flag, commas]
    refused(argv, out, capsys, field)


@FEW
@given(n=st.integers(2, 4), copies=st.integers(2, 3))
def test_formation_and_object_files_with_a_repeated_id_are_refused(
    n, copies, inputs, out, capsys, tmp_path
):
    forms = json.loads((inputs / "formations.json").read_text())
    one = forms["formations"][0]
    listed = [{**one, "id": f"basic-w{k}-h30", "w_mm": k} for k in range(10, 10 + n)]
    forms["formations"] = listed + [listed[-1]] * (copies - 1)
    path = tmp_path / "forms.json"
    path.write_text(json.dumps(forms))
    argv = ["study", "run", "--shapes", str(inputs / "set.parquet"), "--formations", str(path),
            "--out", f"{out}/s.parquet"]  # fmt: skip
    refused(argv, out, capsys, "is repeated; valid: distinct ids")
    objects = json.loads((inputs / "objects_twice.json").read_text())
    objects["objects"] = objects["objects"][:1] * copies
    path.write_text(json.dumps(objects))
    argv = [
        "robustness",
        "run",
        "--objects",
        str(path),
        "--object",
        "o",
        "--out",
        f"{out}/t.parquet",
    ]
    refused(argv, out, capsys, "object id 'o' is repeated")


@FEW
@given(
    rotation=st.integers(0, 2**32 - 1).map(lambda s: Rotation.random(random_state=s).as_matrix()),
    scale=st.one_of(st.floats(0.01, 0.999), st.floats(1.001, 100.0)),
    axis=st.integers(0, 2),
)
def test_a_plan_whose_table_frame_is_not_rigid_is_refused_by_replay(
    rotation, scale, axis, out, capsys, tmp_path
):
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, axis] *= scale
    T[:3, 3] = (250.0, 0.0, 0.0)
    plan = json.loads(PLAN.read_text()) | {"frames": {"T_base_table": T.tolist()}}
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan))
    argv = ["replay", "--plan", str(path), "--driver", "sim", "--out", str(out)]
    refused(argv, out, capsys, r"frames\.T_base_table: the rotation is not orthonormal")


@settings(max_examples=25, deadline=None)
@given(
    q=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1),
    norm=st.one_of(
        st.floats(0.0, 1 - 2 * QUATERNION_NORM_TOLERANCE),
        st.floats(1 + 2 * QUATERNION_NORM_TOLERANCE, 1e6),
        st.floats(1 - QUATERNION_NORM_TOLERANCE / 2, 1 + QUATERNION_NORM_TOLERANCE / 2),
    ),
)
def test_a_quaternion_is_normalised_near_unit_norm_and_refused_otherwise(q, norm):
    scaled = np.asarray(q) / np.linalg.norm(q) * norm
    if abs(norm - 1) <= QUATERNION_NORM_TOLERANCE:
        R = quaternion_rotation(scaled, frame="camera")
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
    else:
        with pytest.raises(InputFileError, match=r"^camera: rotation quaternion .* has norm"):
            quaternion_rotation(scaled, frame="camera")


@FEW
@given(
    flag=st.sampled_from(
        [
            ("--finger-radius", st.floats(0, 20).map(repr)),
            ("--fixed-distance", st.floats(1, 60).map(repr)),
            ("--width-range", st.tuples(st.integers(5, 20), st.integers(40, 90))),
            ("--grid", st.integers(40, 60).map(lambda n: f"{n},{n},16")),
            ("--extent", st.floats(50, 200).map(repr)),
            ("--nb", st.integers(0, 100).map(str)),
        ]
    ).flatmap(lambda fv: st.tuples(st.just(fv[0]), fv[1]))
)
def test_a_flag_the_cspace_maps_carry_is_refused_with_both_values(flag, inputs, out, capsys):
    name, value = flag
    value = ",".join(map(str, value)) if isinstance(value, tuple) else value
    argv = ["plan", "--polygon", str(inputs / "square.json"), "--cspace", str(inputs / "maps.npz"),
            "--out", f"{out}/p.json", f"{name}={value}"]  # fmt: skip
    refused(argv, out, capsys, f"^cagepipe plan: error: {name} .*: redundant with --cspace .*"
            "whose maps were made with ")  # fmt: skip


@FEW
@given(topic=st.from_regex(r"/[a-z]{1,8}(/[a-z0-9_]{1,8}){0,2}", fullmatch=True))
def test_a_topic_the_capture_lacks_is_refused(topic, inputs, out, capsys):
    argv = ["perceive", "--capture", str(inputs / "capture.mcap"), "--topic", topic, "--out",
            f"{out}/p.json"]  # fmt: skip
    if topic in ("/swissranger/pointcloud2_raw",):
        return
    refused(argv, out, capsys, f"--topic {topic} is not in the capture; its topics: ")


@FEW
@given(
    q=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1),
    norm=st.one_of(st.just(0.0), st.floats(0.0, 0.99), st.floats(1.01, 1e6)),
)
def test_a_calibration_whose_rotation_is_no_unit_quaternion_is_refused_by_perceive(
    q, norm, inputs, out, capsys, tmp_path
):
    rotation = (np.asarray(q) / np.linalg.norm(q) * norm).tolist()
    calibration = {"parent_frame": "base_link", "child_frame": "swissranger",
                   "translation_m": [0.2, 0.0, 0.8], "rotation_xyzw": rotation}  # fmt: skip
    path = tmp_path / "calibration.yaml"
    path.write_text(json.dumps(calibration))  # JSON is YAML
    argv = ["perceive", "--capture", str(inputs / "capture.mcap"), "--calibration", str(path),
            "--out", f"{out}/p.json"]  # fmt: skip
    refused(argv, out, capsys, "rotation_xyzw of frame swissranger in base_link: .* has norm")


@FEW
@given(
    table=st.tuples(st.floats(150, 350), st.floats(-150, 150), st.floats(-np.pi, np.pi)),
    pose=st.tuples(st.floats(150, 350), st.floats(-150, 150), st.floats(-np.pi, np.pi)),
)
def test_a_placement_beside_a_plan_that_carries_its_table_frame_is_refused_by_replay(
    table, pose, out, capsys, tmp_path
):
    x, y, theta = table
    T = np.eye(4)
    T[:2, :2] = [[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]]
    T[:2, 3] = x, y
    plan = tmp_path / "plan.json"
    plan.write_text(
        json.dumps(json.loads(PLAN.read_text()) | {"frames": {"T_base_table": T.tolist()}})
    )
    placed = tmp_path / "pose.json"
    placed.write_text(
        json.dumps({"pose": dict(zip(("x_mm", "y_mm", "theta_rad"), pose, strict=True))})
    )
    argv = ["replay", "--plan", str(plan), "--polygon", str(placed), "--driver", "sim", "--out",
            str(out)]  # fmt: skip
    refused(argv, out, capsys, r"--polygon .*pose\.json: redundant with .*frames\.T_base_table")


def test_a_batch_line_over_the_limit_is_one_error_record_and_the_batch_goes_on(
    tmp_path, capsys, monkeypatch
):
    monkeypatch.setattr(cage_cli, "MAX_LINE_BYTES", 1000)
    long_line = json.dumps({"id": "long", "vertices": [[0.5, 0.25]] * 200})
    lines = [json.dumps({"id": "a", **SQUARE}), long_line, json.dumps({"id": "b", **SQUARE})]
    path = tmp_path / "batch.jsonl"
    path.write_text("\n".join(lines) + "\n")
    code = main(["cage", "--polygons", str(path), "--formation", "60,50", "--grid", "40,40,16"])
    records = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert code == 1
    assert [r.get("id") for r in records[:-1]] == ["a", "line 2", "b"]
    assert f"line of {len(long_line) + 1} bytes is longer than the limit" in records[1]["error"]
    assert records[-1] == {"summary": {"lines": 3, "ok": 2, "errors": 1}}
