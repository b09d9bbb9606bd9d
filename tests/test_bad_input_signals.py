"""Signals inside compiled code: a SIGINT or SIGTERM that lands in a numba kernel, MuJoCo or
OpenCV ends the verb as one in Python does: one line, status 130 or 143, and an output folder
holding its old files or the complete new ones (a signal during the commit lands after it),
never a `.part`; or the run finished first, with a complete answer.

The stress test starts each verb that runs compiled code as a process (`python -m cagepipe`)
and signals it at a seeded random moment after cagepipe's own code began to run.
"""

from __future__ import annotations

import json
import random
import re
import signal
import sys
import time
import weakref
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from cagepipe.cli import Terminated, main
from cagepipe.cli import cage as cage_cli
from tests.bad_input import PLAN, SQUARE, listing, old_outputs, running, start
from tests.paths import REPO

RECORDING = REPO / "recordings" / "mpeg7_apple.mcap"


@pytest.mark.parametrize(
    ("signal_exc", "status", "line"),
    [
        (KeyboardInterrupt, 130, "cagepipe cage: interrupted (SIGINT)"),
        (Terminated, 143, "cagepipe cage: terminated (SIGTERM)"),
    ],
)
def test_a_signal_inside_a_compiled_kernel_ends_the_verb_as_in_python(
    signal_exc, status, line, tmp_path, capsys, monkeypatch
):
    """A kernel that returns with the signal handler's exception set raises SystemError from
    it (CPython's "returned a result with an exception set"): the signal's exit, one line."""

    def kernel(*_args, **_kwargs):
        raise SystemError("<built-in function> returned a result with an exception set") from (
            signal_exc()
        )

    monkeypatch.setattr(cage_cli, "cage_test", kernel)
    path = tmp_path / "batch.jsonl"
    path.write_text(json.dumps({"id": "a", **SQUARE}) + "\n")
    capsys.readouterr()
    code = main(["cage", "--polygons", str(path), "--formation", "60,50", "--grid", "40,40,16"])
    err = capsys.readouterr().err
    assert code == status
    assert err.strip().splitlines() == [line]


def _batch(path: Path, n: int) -> Path:
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    with open(path, "w") as f:
        for k in range(n):
            r = 15 + k % 10
            ring = [[r * np.cos(a), 0.7 * r * np.sin(a)] for a in angles]
            f.write(json.dumps({"id": k, "vertices": ring}) + "\n")
    return path


def _objects(folder: Path) -> Path:
    path = folder / "objects.json"
    argv = ["robustness", "objects", "--demo", "box", "--random-per-group", "0", "--mpeg7", "0",
            "--out", str(path)]  # fmt: skip
    assert main(argv) == 0
    return path


def _argv(verb: str, folder: Path, out: Path) -> list[str]:
    """A run of `verb` in its compiled code for a few seconds (numba, OpenCV, MuJoCo)."""
    if verb == "cage":  # numba: the caging test and the certifier, a long batch
        return ["cage", "--polygons", str(_batch(folder / "b.jsonl", 400)), "--formation",
                "60,50", "--grid", "100,100,72", "--certify"]  # fmt: skip
    if verb == "perceive":  # OpenCV: segmentation, contours, outline fit
        return ["perceive", "--capture", str(RECORDING), "--out", str(out / "p.json")]
    if verb == "replay":  # MuJoCo: squeeze, lift and hold
        return ["replay", "--plan", str(PLAN), "--driver", "mujoco", "--out", str(out)]
    small = json.dumps({"grid": {"ntheta_boxes": 36},
                        "robustness": {"chance_samples": 4, "chance_confirm": 8}})  # fmt: skip
    # numba, OpenCV (perception of its captures) and MuJoCo picks
    return ["robustness", "run", "--objects", str(_objects(folder)), "--object", "demo-box",
            "--captures", "1", "--noise-levels", "0", "--pose-errors", "0", "--frames", "2",
            "--grid-xy", "60", "--width-step", "10", "--options", small,
            "--out", str(out / "t.parquet")]  # fmt: skip


_LATEST_S = {"cage": 4.0, "perceive": 3.0, "replay": 5.0, "robustness": 9.0}
"""Latest moment a signal is sent, after cagepipe's code began (about each run's length)."""

_OUTPUTS = {"perceive": {"p.json"}, "replay": {"report.json", "physics_states.parquet"},
            "robustness": {"t.parquet"}, "cage": set()}  # fmt: skip
"""Files of the output folder a complete run of the verb writes."""


def _whole_new_outputs(out: Path, before: dict[str, bytes], verb: str) -> bool:
    """Whether `out` holds `before` with only the verb's outputs changed, each complete."""
    after = listing(out)
    changed = {name for name in after.keys() | before.keys() if after.get(name) != before.get(name)}
    if not changed <= _OUTPUTS[verb] or not changed <= after.keys():
        return False
    for name in changed:
        if name.endswith(".json"):
            json.loads(after[name])
        else:
            pq.read_table(out / name)
    return True


def _callback_raising(exc: BaseException) -> None:
    """Drop an object whose weakref callback raises `exc`: Python can only hand it to
    `sys.unraisablehook` (as when a signal lands in the import machinery's callback)."""

    class Thing:
        pass

    thing = Thing()
    ref = weakref.ref(thing, lambda _: (_ for _ in ()).throw(exc))
    del thing
    assert ref() is None


def test_a_signal_swallowed_by_a_callback_is_raised_again_without_a_traceback(capsys):
    """A SIGINT that lands in a weakref callback is printed as "Exception ignored in ...
    Traceback" and lost; the verb's hook raises its signal again instead."""
    from cagepipe.cli import _deliver_again

    hook = sys.unraisablehook
    # as in a verb (pytest-xdist's workers may ignore SIGINT)
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    previous = signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(Terminated()))
    try:
        sys.unraisablehook = sys.__unraisablehook__
        _callback_raising(KeyboardInterrupt())  # Python's own hook: printed, and lost
        assert "Traceback" in capsys.readouterr().err
        sys.unraisablehook = _deliver_again
        for exc in (KeyboardInterrupt(), Terminated()):
            with pytest.raises(type(exc)):
                _callback_raising(exc)
                time.sleep(1.0)  # the signal comes back 50 ms later
        _callback_raising(ValueError("in a finaliser"))  # other errors: the default hook
    finally:
        sys.unraisablehook = hook
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)
    err = capsys.readouterr().err
    assert "ValueError: in a finaliser" in err and "KeyboardInterrupt" not in err


@pytest.mark.parametrize(
    ("verb", "signum", "seed"),
    [
        ("cage", signal.SIGINT, 1),
        ("cage", signal.SIGTERM, 2),
        ("perceive", signal.SIGINT, 3),
        ("perceive", signal.SIGTERM, 4),
        ("replay", signal.SIGINT, 5),
        ("replay", signal.SIGTERM, 6),
        ("robustness", signal.SIGINT, 7),
        ("robustness", signal.SIGTERM, 8),
    ],
)
def test_a_signal_at_a_random_moment_of_a_compiled_run_ends_cleanly(verb, signum, seed, tmp_path):
    out = old_outputs(tmp_path / "out")
    proc = start(_argv(verb, tmp_path, out))
    before = listing(out)
    running(proc)
    time.sleep(random.Random(seed).uniform(0.0, _LATEST_S[verb]))  # imports, kernels, the run
    proc.send_signal(signum)
    stdout, err = proc.communicate(timeout=180)
    assert "Traceback" not in err, err
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".part")]
    if proc.returncode == 0:  # finished first: a complete answer
        assert _whole_new_outputs(out, before, verb), listing(out).keys()
        return
    word = "interrupted \\(SIGINT\\)" if signum == signal.SIGINT else "terminated \\(SIGTERM\\)"
    assert proc.returncode == 128 + signum, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and re.fullmatch(f"cagepipe( {verb})?: {word}", lines[0]), err
    assert listing(out) == before or _whole_new_outputs(out, before, verb)
    if verb == "cage":  # whole records, and no summary: an incomplete batch
        records = [json.loads(line) for line in stdout.splitlines()]
        assert all("caged" in r and "summary" not in r for r in records)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_the_cli_imports_is_one_line(signum, tmp_path):
    """Sent as soon as cagepipe's code runs, the signal lands while the CLI imports."""
    proc = start(["shapes", "random", "--group", "a", "--n", "3", "--out", f"{tmp_path}/s.parquet"])
    running(proc)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    word = "interrupted \\(SIGINT\\)" if signum == signal.SIGINT else "terminated \\(SIGTERM\\)"
    assert proc.returncode == 128 + signum, err
    assert re.fullmatch(f"cagepipe( shapes)?: {word}\n", err), err
    assert list(tmp_path.iterdir()) == []
