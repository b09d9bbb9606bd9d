"""Outputs commit together: a verb leaves its old outputs or its new ones, whole, never a mix."""

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from cagepipe.errors import OutputError
from cagepipe.files import (
    atomic_path,
    output_set,
    read_json,
    signals_deferred,
    write_json,
    write_text,
)

PLAN = Path(__file__).parent / "data" / "plans" / "shape_square.json"


def _listing(folder: Path) -> dict[str, bytes]:
    """File name -> content; a Rerun log (which embeds wall-clock times) -> whether it is whole."""
    return {
        p.name: _rrd_whole(p) if p.suffix == ".rrd" else p.read_bytes()
        for p in sorted(folder.iterdir())
    }


def _rrd_whole(path: Path) -> bytes:
    return " ".join(sorted({ch.entity_path for ch in RrdReader(path).stream()})).encode()


def test_output_set_commits_all_files_only_when_the_block_succeeds(tmp_path):
    write_text(tmp_path / "a.txt", "old a")
    write_text(tmp_path / "b.txt", "old b")
    with pytest.raises(RuntimeError), output_set():
        write_text(tmp_path / "a.txt", "new a")
        raise RuntimeError("stage failed between its two outputs")
    assert _listing(tmp_path) == {"a.txt": b"old a", "b.txt": b"old b"}
    with output_set():
        write_text(tmp_path / "a.txt", "new a")
        assert (tmp_path / "a.txt").read_text() == "old a"  # not renamed before the set ends
        write_text(tmp_path / "b.txt", "new b")
    assert _listing(tmp_path) == {"a.txt": b"new a", "b.txt": b"new b"}


def test_an_owned_folder_loses_files_the_new_run_did_not_write(tmp_path):
    write_text(tmp_path / "report.json", "{}")
    write_text(tmp_path / "joint_states.parquet", "old")
    with output_set() as outputs:
        outputs.own_folder(tmp_path)
        write_text(tmp_path / "report.json", '{"new": true}')
        write_text(tmp_path / "trajectory.mcap", "new")
    assert sorted(_listing(tmp_path)) == ["report.json", "trajectory.mcap"]


def test_a_failed_atomic_write_leaves_no_partial_file(tmp_path):
    with pytest.raises(ZeroDivisionError), atomic_path(tmp_path / "x.bin") as tmp:
        tmp.write_bytes(b"half")
        1 / 0  # noqa: B018
    assert list(tmp_path.iterdir()) == []


def test_write_json_refuses_non_finite_numbers(tmp_path):
    with pytest.raises(OutputError, match="non-finite"):
        write_json(tmp_path / "r.json", {"theta_rad": float("nan")})
    assert list(tmp_path.iterdir()) == []


def test_read_json_names_an_undecodable_file(tmp_path):
    path = tmp_path / "garbage.bin"
    path.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(Exception, match=r"garbage\.bin: not UTF-8"):
        read_json(path)


def test_a_signal_inside_signals_deferred_lands_when_the_block_ends():
    steps = []

    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            with signals_deferred():
                os.kill(os.getpid(), signal.SIGTERM)
                steps.append("finished the block")
            steps.append("ran past the block")
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert steps == ["finished the block"]


def _replay(out: Path, *extra: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "cagepipe", "replay", "--plan", str(PLAN), "--driver", "sim"]
    cmd += ["--out", str(out), "--rerun", str(out / "replay.rrd"), *extra]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_sigterm_at_a_random_point_leaves_old_or_new_outputs_whole(tmp_path):
    out = tmp_path / "replay"
    runs_s = []  # whole runs' durations: the signal is sent within the shortest

    def whole_run(lift: str) -> None:
        start = time.monotonic()
        assert _replay(out, "--lift-height", lift).wait() == 0
        runs_s.append(time.monotonic() - start)

    whole_run("30")
    old = _listing(out)
    whole_run("60")
    new = _listing(out)
    assert json.loads(new["report.json"]) != json.loads(old["report.json"])
    rng = random.Random(7)
    seen = set()
    for trial in range(4):
        whole_run("30")  # back to the old outputs
        proc = _replay(out, "--lift-height", "60")
        time.sleep(rng.uniform(0.3, 0.9) * min(runs_s))
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate()
        after = _listing(out)
        assert after in (old, new), f"trial {trial}: a mix of old and new outputs"
        assert not [p for p in os.listdir(out) if p.endswith(".part")]
        if proc.returncode == -signal.SIGTERM:
            pass  # before the handler is set, or after main() returned: whole either way
        elif proc.returncode == 128 + signal.SIGTERM:
            assert err.strip() == "cagepipe replay: terminated (SIGTERM)"
            assert after == old
        else:
            assert proc.returncode == 0, err
        seen.add(proc.returncode)
    assert 128 + signal.SIGTERM in seen  # the signal did land mid-run at least once


def test_a_simulating_verb_spawns_no_child_that_could_outlive_it():
    # MuJoCo's GLFW probe runs a Python child; killed mid-run, the verb left it to print a
    # BrokenPipeError traceback into the verb's stderr after the one terminated line
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    code = "import cagepipe.physics.simulate, mujoco; print(hasattr(mujoco, 'GLContext'))"
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"
