"""Bad input, every verb: one line `cagepipe <verb>: error: <input>: <problem>`, exit 2, and the
output folder holds exactly what it held before. Interruptions leave old or new outputs, whole.

Cases run in-process (`cagepipe.cli.main`); only the signal tests start a process.
"""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import time
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cagepipe.cli import main
from tests.bad_input import HEXAGON, HYPOTHESIS, PLAN, SQUARE, listing, old_outputs, refused, start
from tests.bad_input_cases import CASES


@pytest.fixture()
def inputs(bad_inputs) -> Path:
    return bad_inputs


@pytest.fixture()
def out(tmp_path) -> Path:
    return old_outputs(tmp_path / "out")


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_error_line_and_leaves_the_outputs(case, inputs, out, capsys):
    args, match = CASES[case]
    argv = args.format(i=inputs, o=out, plan=PLAN).split()
    assert argv[0] == case.split("-")[0]
    refused(argv, out, capsys, match)


@HYPOTHESIS
@given(data=st.binary(min_size=1, max_size=64).filter(lambda b: not _is_json_object(b)))
@pytest.mark.parametrize(
    "args",
    [
        "cage --polygon {f} --formation 60,50",
        "plan --polygon {f} --out {o}/p.json",
        "replay --plan {f} --driver sim --out {o}",
        "study run --shapes {f} --formations {f} --out {o}/s.parquet",
        "robustness run --objects {f} --object o --out {o}/t.parquet",
        "capture simulate --polygon {f} --out {o}/c.mcap",
    ],
    ids=lambda a: a.split()[0],
)
def test_random_bytes_as_an_input_file_are_one_error(args, data, out, tmp_path, capsys):
    path = tmp_path / "random.json"
    path.write_bytes(data)
    refused(args.format(f=path, o=out).split(), out, capsys)


def _is_json_object(data: bytes) -> bool:
    try:
        return isinstance(json.loads(data), dict)
    except (UnicodeDecodeError, ValueError, RecursionError):
        return False


_bad_coordinate = st.one_of(
    st.sampled_from([float("nan"), float("inf"), True, None, "1", [1]]),
    st.integers(min_value=10**309, max_value=10**400),
)


@HYPOTHESIS
@given(
    vertices=st.one_of(
        # fewer than 3 distinct vertices
        st.lists(st.tuples(st.integers(-50, 50), st.integers(-50, 50)), max_size=2).map(
            lambda v: [list(p) for p in v] * 2
        ),
        # collinear: zero area
        st.tuples(st.integers(1, 20), st.integers(3, 8)).map(
            lambda kn: [[k * kn[0], 2 * k * kn[0]] for k in range(kn[1])]
        ),
        # one bad coordinate in a good hexagon
        st.tuples(_bad_coordinate, st.integers(0, 11)).map(
            lambda bi: [
                [bi[0] if 2 * k + c == bi[1] else round(v, 6) for c, v in enumerate(p)]
                for k, p in enumerate(HEXAGON)
            ]
        ),
    )
)
def test_polygons_without_three_distinct_finite_vertices_and_area_are_refused(
    vertices, out, tmp_path, capsys
):
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"vertices": vertices}, allow_nan=True))
    refused(["cage", "--polygon", str(path), "--formation", "60,50"], out, capsys, "p.json")


_BAD_OPTIONS = {
    "cage": ("cage --polygon {i}/square.json --formation 60,50", "--extent", "> 0"),
    "plan": ("plan --polygon {i}/square.json --out {o}/p.json", "--width-step", "> 0"),
    "replay": ("replay --plan {plan} --driver sim --out {o}", "--tool-length", "> 0"),
    "capture": ("capture simulate --polygon {i}/square.json --out {o}/c.mcap", "--rate", "> 0"),
    "perceive": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json",
        "--simplify-tolerance",
        ">= 0",
    ),
    "shapes": ("shapes random --group b --n 3 --seed 1 --out {o}/s.parquet", "--diameter", "> 0"),
}


@HYPOTHESIS
@given(
    value=st.one_of(
        st.sampled_from(["nan", "inf", "-inf", "-1e300", "-0.5"]),
        st.floats(max_value=-1e-6, allow_nan=False, allow_infinity=False).map(repr),
    )
)
@pytest.mark.parametrize("verb", sorted(_BAD_OPTIONS))
def test_a_non_finite_or_negative_option_is_refused(verb, value, inputs, out, capsys):
    args, flag, _ = _BAD_OPTIONS[verb]
    argv = [*args.format(i=inputs, o=out, plan=PLAN).split(), f"{flag}={value}"]
    refused(argv, out, capsys)


def test_a_batch_ends_with_a_summary_and_a_non_utf8_line_is_one_error_record(
    inputs, tmp_path, capsys
):
    path = tmp_path / "batch.jsonl"
    lines = [json.dumps({"id": "sq", **SQUARE}).encode(), b"\xff\xfe not text", b"[1, 2]"]
    path.write_bytes(b"\n".join(lines) + b"\n")
    code = main(["cage", "--polygons", str(path), "--formation", "60,50", "--grid", "60,60,24"])
    records = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert code == 1
    assert [r.get("id") for r in records[:-1]] == ["sq", "line 2", "line 3"]
    assert "not UTF-8" in records[1]["error"]
    assert records[-1] == {"summary": {"lines": 3, "ok": 1, "errors": 2}}


def test_a_replay_into_an_old_folder_leaves_no_old_output_beside_the_new(out, capsys):
    (out / "joint_states.parquet").write_text("old sim output")
    (out / "notes.txt").write_text("the user's own file")
    assert main(["replay", "--plan", str(PLAN), "--driver", "ros2", "--out", str(out)]) == 0
    names = set(os.listdir(out))
    assert "joint_states.parquet" not in names  # the ros2 driver does not write it
    assert {"report.json", "trajectory.mcap", "notes.txt"} <= names
    assert json.loads((out / "report.json").read_text())["driver"] == "ros2"


# --- interruption ------------------------------------------------------------------------


def _shapes_argv(out: Path, seed: int) -> list[str]:
    return ["shapes", "random", "--group", "a", "--n", "1500", "--seed", str(seed),
            "--out", str(out / "set.parquet")]  # fmt: skip


@pytest.fixture(scope="module")
def shape_runs(tmp_path_factory) -> tuple[Path, Path, float]:
    """Folders holding the outputs of seed 1 (old) and seed 2 (new), and a run's wall time."""
    root = tmp_path_factory.mktemp("runs")
    assert start(_shapes_argv(root / "old", 1)).wait(timeout=120) == 0
    started = time.monotonic()
    assert start(_shapes_argv(root / "new", 2)).wait(timeout=120) == 0
    return root / "old", root / "new", time.monotonic() - started


@pytest.mark.parametrize("attempt", range(3))
def test_sigterm_during_a_two_file_write_leaves_old_or_new_outputs_whole(
    attempt, shape_runs, tmp_path
):
    old, new, duration = shape_runs
    out = tmp_path / "out"
    shutil.copytree(old, out)
    proc = start(_shapes_argv(out, 2))
    time.sleep(random.Random(attempt).uniform(0.3, 1.1) * duration)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == -signal.SIGTERM:  # before Python ran a line of cagepipe: no output
        assert err == ""
    else:
        assert proc.returncode in (0, 128 + signal.SIGTERM), err
        assert "Traceback" not in err
    if proc.returncode == 128 + signal.SIGTERM:
        assert len(err.strip().splitlines()) == 1 and "terminated (SIGTERM)" in err, err
    assert listing(out) in (listing(old), listing(new))  # no .part, no mix


def test_sigint_ends_a_verb_with_one_line_and_status_130(tmp_path):
    proc = start(_shapes_argv(tmp_path, 3))
    time.sleep(1.0)  # inside the run (imports take longer than this under load, also fine)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode in (0, 130), err
    assert "Traceback" not in err
    if proc.returncode:
        assert err.strip().splitlines() == ["cagepipe shapes: interrupted (SIGINT)"]
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".part")]
