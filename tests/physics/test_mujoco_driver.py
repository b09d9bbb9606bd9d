"""`cagepipe replay --driver mujoco`: the plan executed in physics, the outcome in the report."""

import json

import numpy as np
import pandas as pd
import pytest
from rerun.chunk import RrdReader

from cagepipe.arm.drivers.mujoco import pregrasp_in_table
from cagepipe.arm.frames import table_frame
from cagepipe.arm.katana import Katana
from cagepipe.arm.replay import grasp_task, read_plan, replay
from cagepipe.arm.replay_settings import ReplaySettings
from cagepipe.arm.trajectory import grasp_trajectory
from cagepipe.cli import main
from cagepipe.errors import PhysicsError
from cagepipe.geometry.polygon import Polygon
from cagepipe.physics.outcome import LANDED
from cagepipe.physics.pick import PhysicsSettings
from cagepipe.sensing.capture_reader import read_capture

PLAN = "tests/data/plans/shape_square.json"  # a 40 mm square, planned with the 8:3 hand


def test_a_replayed_caging_plan_is_lifted_and_held(tmp_path):
    result = replay(PLAN, "mujoco", tmp_path)
    physics = json.loads((tmp_path / "report.json").read_text())["physics"]
    assert physics["lifted"] and physics["held"], physics["reason"]
    assert physics["failure"] is None
    assert physics["hand"]["fingers"] == 4 and physics["object"]["outline"] == "perceived"
    assert physics["object"]["mass_kg"] == pytest.approx(40 * 40 * 30 * 700e-9)
    assert physics["hand_rise_mm"] == pytest.approx(ReplaySettings().lift_height_mm)
    states = pd.read_parquet(result.report["files"]["physics_states"])
    assert states["object_z_mm"].max() - states["object_z_mm"].min() > 30.0  # it went up


def test_the_hand_comes_down_where_the_plan_puts_the_formation():
    plan, settings = read_plan(PLAN), ReplaySettings()
    T, _ = table_frame(plan, settings)
    trajectory = grasp_trajectory(Katana(), grasp_task(plan, settings, T))
    x, y, theta, width = pregrasp_in_table(Katana(), trajectory, T)
    pre = plan["pregrasp"]
    assert (x, y, width) == pytest.approx((pre["x_mm"], pre["y_mm"], pre["width_mm"]), abs=1e-6)
    turn = (theta - pre["theta_rad"]) % np.pi  # the 8:3 hand is the same after a half turn
    assert min(turn, np.pi - turn) < 1e-6


def test_a_larger_true_object_makes_a_finger_land_on_it(tmp_path):
    big = Polygon(np.array([[-34.0, -34.0], [34.0, -34.0], [34.0, 34.0], [-34.0, 34.0]]))
    report = replay(PLAN, "mujoco", tmp_path, object_polygon=big).report
    assert report["physics"]["failure"] == LANDED
    assert report["physics"]["object"]["outline"] == "true"
    assert "physics_states" not in report["files"]  # decided without simulating


def test_physics_settings_come_from_flat_config_keys():
    s = PhysicsSettings.from_mapping({"friction": "0.8", "condim": 6, "hold_s": 0.5})
    assert (s.contact.friction, s.contact.condim, s.hold_s) == (0.8, 6, 0.5)
    with pytest.raises(PhysicsError, match="unknown physics setting 'grip'; valid: "):
        PhysicsSettings.from_mapping({"grip": 1})


def test_cli_replays_with_the_mujoco_driver(tmp_path, capsys):
    out, rrd = tmp_path / "out", tmp_path / "r.rrd"
    code = main(["replay", "--plan", PLAN, "--driver", "mujoco", "--out", str(out),
                 "--physics", "friction=0.6,force_limit_n=15", "--rerun", str(rrd)])  # fmt: skip
    assert code == 0
    summary = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert summary["physics"] == {"lifted": True, "held": True, "failure": None}
    report = json.loads((out / "report.json").read_text())
    assert report["physics"]["contact"]["friction"] == 0.6
    assert report["physics"]["hand"]["force_limit_n"] == 15.0
    chunks = [c for c in RrdReader(rrd).stream() if "/world/physics" in str(c.entity_path)]
    timed = {str(c.entity_path) for c in chunks if "sim_time" in c.timeline_names}
    assert not any("replay_time" in c.timeline_names for c in chunks)
    assert {"/world/physics/object", "/world/physics/fingers", "/world/physics/contacts"} <= timed
    assert "/world/physics/object/pieces" in {str(c.entity_path) for c in chunks if c.is_static}


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--driver", "sim", "--object", PLAN], "--object is for the mujoco driver"),
        (["--driver", "mujoco", "--physics", "timestep_s=0.004"], "at least twice the timestep"),
        (["--driver", "mujoco", "--physics", "grip=1"], "unknown physics setting 'grip'"),
    ],
)
def test_cli_physics_errors_are_one_line_and_write_nothing(extra, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["replay", "--plan", PLAN, "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not out.exists()


def test_cli_simulates_a_simulated_captures_true_object(tmp_path, capsys):
    capture = "recordings/triangle.mcap"
    polygon, plan = tmp_path / "polygon.json", tmp_path / "plan.json"
    assert main(["perceive", "--capture", capture, "--out", str(polygon)]) == 0
    assert main(["plan", "--polygon", str(polygon), "--out", str(plan)]) == 0
    out = tmp_path / "out"
    assert main(["replay", "--plan", str(plan), "--polygon", str(polygon), "--driver", "mujoco",
                 "--truth", capture, "--out", str(out)]) == 0  # fmt: skip
    physics = json.loads((out / "report.json").read_text())["physics"]
    truth = read_capture(capture).truth
    assert physics["object"]["outline"] == "true"
    assert physics["object"]["height_mm"] == truth.height_mm
    true_mass = Polygon(truth.polygon_table_mm).area_mm2 * truth.height_mm * 700e-9
    assert physics["object"]["mass_kg"] == pytest.approx(true_mass)
