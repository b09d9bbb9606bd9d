"""`cagepipe cage`: the stable command line of the caging test."""

import json
import subprocess
import sys

import numpy as np
import pytest

_A = np.arange(8) * np.pi / 4 + np.pi / 8
OCTAGON = {"vertices": np.round(30 * np.c_[np.cos(_A), np.sin(_A)], 3).tolist()}  # 55 mm across


def run(*args, stdin=None):
    return subprocess.run(
        [sys.executable, "-m", "cagepipe", *args],
        capture_output=True,
        text=True,
        input=stdin,
        check=False,
    )


@pytest.fixture
def octagon_file(tmp_path):
    path = tmp_path / "octagon.json"
    path.write_text(json.dumps(OCTAGON))
    return path


def test_cage_prints_one_json_verdict(octagon_file):
    # both gaps (50 and 40 mm) narrower than the octagon, the diagonal (64 mm) wider
    out = run("cage", "--polygon", str(octagon_file), "--formation", "50,40")
    assert out.returncode == 0, out.stderr
    verdict = json.loads(out.stdout)
    assert verdict["caged"] is True
    assert verdict["largest_region"] == verdict["regions"][0] > 25
    assert verdict["grid"]["nx"] == 150 and verdict["grid"]["ntheta"] == 144
    assert verdict["elapsed_ms"]["total"] > 0
    # w = 64 mm: the octagon slides out between the fingers along x
    loose = json.loads(run("cage", "--polygon", str(octagon_file), "--formation", "64,30").stdout)
    assert loose["caged"] is False


def test_cage_options_reach_the_test(octagon_file):
    out = run(
        "cage",
        "--polygon",
        str(octagon_file),
        "--formation",
        "50,40",
        "--grid",
        "60,60,48",
        "--extent",
        "90",
        "--nb",
        "100000",
        "--finger-radius",
        "1",
        "--certified",
    )
    verdict = json.loads(out.stdout)
    assert verdict["grid"] == {"nx": 60, "ny": 60, "ntheta": 48, "extent_mm": 90.0, "cell_mm": 3.0}
    assert verdict["caged"] is False and verdict["n_b"] == 100000


@pytest.mark.parametrize(
    ("content", "extra", "message"),
    [
        (None, [], "cannot read"),
        ("{oops", [], "not valid JSON"),
        (json.dumps({"vertices": [[0, 0], [1, 1]]}), [], "at least 3 vertices"),
        (json.dumps({"vertices": [[0, 0], [1, 0], [None, 1]]}), [], "vertex 2 is not finite"),
        (json.dumps({"vertices": [[0, 0], [1, 0], [2, 0]]}), [], "zero area"),
        (json.dumps(OCTAGON), ["--formation", "0,30"], "--formation: 0,30 is out of range"),
        (json.dumps(OCTAGON), ["--formation", "64,-1"], "--formation: 64,-1 is out of range"),
        (json.dumps(OCTAGON), ["--extent", "40"], "grid too small"),
    ],
)
def test_bad_input_is_one_line_without_traceback(tmp_path, content, extra, message):
    path = tmp_path / "p.json"
    if content is not None:
        path.write_text(content)
    args = ["cage", "--polygon", str(path), "--formation", "50,40", *extra]
    if "--formation" in extra:
        args = ["cage", "--polygon", str(path), *extra]
    out = run(*args)
    assert out.returncode == 2
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in out.stderr


def test_batch_keeps_ids_and_reports_bad_lines(tmp_path):
    path = tmp_path / "set.jsonl"
    lines = [
        json.dumps({"id": "octagon", **OCTAGON}),
        json.dumps({"id": "flat", "vertices": [[0, 0], [1, 0], [2, 0]]}),
        "{broken",
        "",
        json.dumps({"id": 7, "vertices": [[-40, -5], [40, -5], [40, 5], [-40, 5]]}),
    ]
    path.write_text("\n".join(lines) + "\n")
    out = run("cage", "--polygons", str(path), "--formation", "50,40")
    *records, last = [json.loads(line) for line in out.stdout.splitlines()]
    assert last == {"summary": {"lines": 4, "ok": 2, "errors": 2}}  # marks the batch complete
    assert [r["id"] for r in records] == ["octagon", "flat", "line 3", 7]
    assert records[0]["caged"] is True
    assert "zero area" in records[1]["error"] and "not valid JSON" in records[2]["error"]
    assert records[3]["caged"] is False  # an 80 × 10 bar slips out
    assert out.returncode == 1  # some lines failed; the others went on
