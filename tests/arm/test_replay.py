"""`cagepipe replay`: plan files → report.json (+ driver files, Rerun log)."""

import json

import numpy as np
import pytest
from rerun.chunk import RrdReader

from cagepipe.arm.animation import animation
from cagepipe.arm.frames import to_base
from cagepipe.arm.replay import read_plan, replay
from cagepipe.arm.replay_settings import ReplaySettings
from cagepipe.arm.urdf import UrdfArm
from cagepipe.cli import main
from cagepipe.errors import PlanError
from cagepipe.geometry.formation import Hand
from tests.paths import REPO

ROOT = REPO
PLANS = ROOT / "tests/data/plans"
URDF = ROOT.parent / "shared/data/katana/katana_450_6m90a.urdf"
REQUIRED = {"driver", "reached", "pregrasp_error_mm", "pregrasp_error_deg", "limit_violations"}


def run(*argv):
    return main(["replay", *map(str, argv)])


@pytest.mark.parametrize("driver", ["sim", "ros2", "ros1", "mujoco"])
def test_cli_writes_the_report_and_the_driver_file(driver, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("RERUN", "off")
    assert run("--plan", PLANS / "capture_square.json", "--driver", driver, "--out", tmp_path) == 0
    report = json.loads((tmp_path / "report.json").read_text())
    assert set(report) >= REQUIRED
    assert report["driver"] == driver and report["verdict"] == "replayed"
    assert report["reached"] is True and report["limit_violations"] == []
    assert report["pregrasp_error_mm"] < 1.0 and report["pregrasp_error_deg"] < 1.0
    assert report["goal_error_mm"] < 1.0 and report["tracking_error_max_mm"] < 1.0
    if driver != "sim":  # a recording driver (and the kinematic arm) executes what it commands
        assert report["tracking_error_max_mm"] == pytest.approx(0.0, abs=1e-9)
    if driver == "mujoco":  # this fixture's pre-grasp puts a finger 1.8 mm into the square
        assert report["physics"]["failure"] == "finger landed on the object"
    else:
        own = {"sim": "joint_states.parquet", "ros2": "trajectory.mcap", "ros1": "trajectory.bag"}
        assert (tmp_path / own[driver]).is_file()
    assert json.loads(capsys.readouterr().out)["reached"] is True


def test_capture_plan_is_replayed_in_the_arm_base_frame(tmp_path):
    result = replay(PLANS / "capture_square.json", "sim", tmp_path)
    assert result.report["table_frame"] == "arm base"
    pre = result.report["pregrasp_base"]
    assert (pre["x_mm"], pre["y_mm"], pre["z_mm"]) == pytest.approx((281.5, 18.0, 5.0))


def test_shape_set_plan_is_placed_in_front_of_the_arm(tmp_path):
    settings = ReplaySettings(place=(240.0, 30.0, np.pi / 2))
    result = replay(PLANS / "shape_square.json", "sim", tmp_path, settings)
    assert result.report["table_frame"] == "placed"
    pre = result.report["pregrasp_base"]
    # plan pre-grasp (1.5, -2.0, 1.2 rad) turned by 90° and moved to (240, 30)
    assert (pre["x_mm"], pre["y_mm"]) == pytest.approx((242.0, 31.5))
    assert pre["theta_rad"] == pytest.approx(1.2 + np.pi / 2)
    assert result.report["reached"] is True


def capture_polygon(tmp_path, x_mm, y_mm, name="polygon.json"):
    path = tmp_path / name
    path.write_text(json.dumps({"pose": {"x_mm": x_mm, "y_mm": y_mm, "theta_rad": 0.0}}))
    return path


@pytest.mark.parametrize("plan", ["shape_square", "capture_square"])
def test_capture_pose_locates_plans_in_the_object_or_the_base_frame(plan, tmp_path):
    polygon = capture_polygon(tmp_path, 280.0, 20.0)
    result = replay(PLANS / f"{plan}.json", "sim", tmp_path / "out", capture_polygon=polygon)
    want = {"shape_square": "capture pose", "capture_square": "arm base"}[plan]
    assert result.report["table_frame"] == want
    pre = result.report["pregrasp_base"]
    # both fixtures hold the same pre-grasp relative to the object centred at (280, 20)
    assert (pre["x_mm"], pre["y_mm"]) == pytest.approx((281.5, 18.0))
    assert result.report["reached"] is True


def test_a_plan_of_another_capture_is_refused(tmp_path, capsys):
    polygon = capture_polygon(tmp_path, 150.0, 60.0)
    assert run("--plan", PLANS / "capture_square.json", "--polygon", polygon, "--driver", "sim",
               "--out", tmp_path / "out") == 2  # fmt: skip
    assert "neither at the capture's object pose" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
    no_pose = tmp_path / "no_pose.json"
    no_pose.write_text('{"verdict": "no target"}')
    assert run("--plan", PLANS / "capture_square.json", "--polygon", no_pose, "--driver", "sim",
               "--out", tmp_path / "out") == 2  # fmt: skip
    assert "no object pose" in capsys.readouterr().err


def test_plan_frames_give_the_table_frame(tmp_path):
    plan = read_plan(PLANS / "shape_square.json")
    T = np.eye(4)
    T[:3, 3] = (230.0, -40.0, 12.0)
    plan["frames"] = {"T_base_table": T.tolist()}
    path = tmp_path / "framed.json"
    path.write_text(json.dumps(plan))
    result = replay(path, "sim", tmp_path / "out")
    assert result.report["table_frame"] == "plan frames"
    assert result.report["pregrasp_base"]["z_mm"] == pytest.approx(17.0)
    assert result.report["reached"] is True


def test_a_tilted_plate_is_refused():
    T = np.eye(4)
    c, s = np.cos(0.2), np.sin(0.2)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    with pytest.raises(PlanError, match=r"tilted 11\.5°"):
        to_base(T, 0.0, 0.0, 0.0, 5.0)


def test_rejected_plan_replays_nothing_and_says_why(tmp_path, monkeypatch):
    monkeypatch.setenv("RERUN", "on")
    rrd = tmp_path / "r.rrd"
    assert run("--plan", PLANS / "rejected.json", "--driver", "ros2", "--out", tmp_path,
               "--rerun", rrd) == 0  # fmt: skip
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["verdict"] == "rejected" and report["reached"] is False
    assert "not caged at any width" in report["reason"]
    assert report["pregrasp_error_mm"] is None and report["limit_violations"] == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.rrd", "report.json"]
    assert "/replay/report" in {ch.entity_path for ch in RrdReader(rrd).stream()}


def test_unreachable_plan_is_reported_with_the_joint_or_distance(tmp_path, capsys):
    settings = ReplaySettings(place=(400.0, 0.0, 0.0))
    result = replay(PLANS / "shape_square.json", "sim", tmp_path, settings)
    assert result.report["verdict"] == "unreachable" and result.report["reached"] is False
    assert "mm beyond the arm's" in result.report["reason"]
    assert not (tmp_path / "joint_states.parquet").exists()


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{not json", "not valid JSON"),
        ('{"version": 7, "verdict": "planned"}', "plan version 7 is not supported"),
        ('{"version": 1, "verdict": "maybe"}', "verdict must be"),
        ('{"version": 1, "verdict": "planned", "pregrasp": {}}', "lacks a usable field"),
    ],
)
def test_bad_plan_is_one_error_line_and_no_report(content, message, tmp_path, capsys):
    plan = tmp_path / "bad.json"
    plan.write_text(content)
    assert run("--plan", plan, "--driver", "sim", "--out", tmp_path / "out") == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("cagepipe replay: error:") and message in err
    assert len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("with_urdf", [True, False])
def test_rerun_log_holds_the_arm_fingers_and_object(with_urdf, tmp_path, monkeypatch):
    if with_urdf and not URDF.is_file():
        pytest.skip(f"shared URDF {URDF} not present")
    monkeypatch.setenv("RERUN", "on")
    rrd = tmp_path / "r.rrd"
    extra = ["--urdf", URDF] if with_urdf else []
    assert run("--plan", PLANS / "capture_square.json", "--driver", "sim", "--out", tmp_path,
               "--rerun", rrd, *extra) == 0  # fmt: skip
    entities = {ch.entity_path for ch in RrdReader(rrd).stream()}
    assert {"/world/arm/skeleton", "/world/arm/hand/fingers", "/world/plate/object",
            "/world/plate/goal", "/world/arm/links/katana_motor5_wrist_roll_link",
            "/world/arm/links/cagepipe_hand_tool_frame", "/replay/report",
            "/joints/katana_motor1_pan_joint"} <= entities  # fmt: skip


def test_fingers_at_the_pregrasp_are_the_planned_formation(tmp_path):
    path = PLANS / "capture_square.json"
    result = replay(path, "sim", tmp_path)
    plan = read_plan(path)
    urdf = UrdfArm.load(URDF) if URDF.is_file() else None
    anim = animation(result, plan, urdf=urdf, rate_hz=50.0)
    k = int(np.argmin(np.abs(anim.t_s - result.trajectory.phase("descend").end_s)))
    pre = plan["pregrasp"]
    want = (
        Hand()
        .formation(pre["width_mm"])
        .fingers_at(np.array([pre["x_mm"], pre["y_mm"], pre["theta_rad"]]))
    )
    tips = anim.finger_poles_mm[k, :, 0]
    np.testing.assert_allclose(tips[:, :2], want, atol=0.5)
    np.testing.assert_allclose(tips[:, 2], 5.0, atol=0.5)
    # the object stays put until grasped, then rides with the hand to the goal
    np.testing.assert_allclose(anim.object_mm[0, :, :2], plan["polygon"]["vertices"], atol=1e-9)
    assert np.linalg.norm(anim.object_mm[-1, :, :2].mean(0) - anim.object_mm[0, :, :2].mean(0)) > 50


RECORDINGS = sorted((ROOT / "recordings").glob("*.mcap"))


@pytest.mark.parametrize("capture", RECORDINGS, ids=[p.stem for p in RECORDINGS])
def test_every_capture_plan_replays_in_sim_within_1_mm_and_1_degree(capture, tmp_path):
    polygon, plan = tmp_path / "polygon.json", tmp_path / "plan.json"
    assert main(["perceive", "--capture", str(capture), "--out", str(polygon)]) == 0
    assert main(["plan", "--polygon", str(polygon), "--out", str(plan)]) == 0
    report = replay(plan, "sim", tmp_path / "replay", capture_polygon=polygon).report
    if read_plan(plan)["verdict"] == "rejected":  # a rejected plan replays nothing, says why
        assert report["verdict"] == "rejected" and not report["reached"] and report["reason"]
        return
    assert report["reached"], report["reason"]
    assert report["pregrasp_error_mm"] <= 1.0 and report["pregrasp_error_deg"] <= 1.0
    assert report["limit_violations"] == []
