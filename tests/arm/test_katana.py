"""Katana model: FK against the shared katana_driver URDF, top-down IK, every limit caught."""

import numpy as np
import pytest

from cagepipe.arm.joint_limits import (
    JOINT_NAMES,
    LOWER_RAD,
    UPPER_RAD,
    VELOCITY_RAD_S,
    check_limits,
)
from cagepipe.arm.katana import LINK_NAMES, Katana, TopDownPose, pose_error
from cagepipe.arm.urdf import UrdfArm
from cagepipe.errors import InputFileError, KinematicsError
from tests.paths import KATANA_URDF

URDF = KATANA_URDF
needs_urdf = pytest.mark.skipif(not URDF.is_file(), reason=f"shared URDF {URDF} not present")
ARM = Katana(tool_length_mm=90.0)
MID_RAD = (LOWER_RAD + UPPER_RAD) / 2


def random_configurations(n, seed=0):
    return np.random.default_rng(seed).uniform(LOWER_RAD, UPPER_RAD, size=(n, 5))


def random_top_down_configurations(n, seed=1):
    """Configurations within the limits whose tool points straight down (link 4 vertical)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(LOWER_RAD, UPPER_RAD, size=(20 * n, 5))
    q[:, 3] = q[:, 1] + q[:, 2] + np.pi / 2
    q = q[(q[:, 3] >= LOWER_RAD[3]) & (q[:, 3] <= UPPER_RAD[3])]
    return q[:n]


@needs_urdf
def test_fk_matches_the_shared_urdf_within_0_1_mm():
    yourdfpy = pytest.importorskip("yourdfpy")
    urdf = yourdfpy.URDF.load(str(URDF), load_meshes=False, build_collision_scene_graph=False,
                              load_collision_meshes=False)  # fmt: skip
    assert tuple(urdf.actuated_joint_names[:5]) == JOINT_NAMES
    for q in random_configurations(100):
        urdf.update_cfg(np.r_[q, 0.0, 0.0])
        ours = ARM.frames(q)
        for k, link in enumerate(LINK_NAMES[:-1]):
            theirs = urdf.get_transform(link, "katana_base_link")
            assert np.linalg.norm(ours[k, :3, 3] - 1000 * theirs[:3, 3]) < 0.1, link
            np.testing.assert_allclose(ours[k, :3, :3], theirs[:3, :3], atol=1e-9)


@needs_urdf
def test_own_urdf_reader_gives_the_same_link_frames_as_the_model():
    arm = UrdfArm.load(URDF)
    assert arm.path_to("katana_motor5_wrist_roll_link") == LINK_NAMES[:-1]
    for q in random_configurations(20, seed=3):
        frames = arm.link_frames(q)
        ours = ARM.frames(q)
        for k, link in enumerate(LINK_NAMES[:-1]):
            np.testing.assert_allclose(frames[link], ours[k], atol=1e-9)


def test_urdf_reader_rejects_a_file_that_is_not_the_katana(tmp_path):
    bad = tmp_path / "other.urdf"
    bad.write_text('<robot name="x"><link name="a"/></robot>')
    with pytest.raises(InputFileError, match="Katana joints"):
        UrdfArm.load(bad)
    with pytest.raises(InputFileError, match="cannot read"):
        UrdfArm.load(tmp_path / "missing.urdf")


def test_tool_is_tool_length_past_the_flange_along_the_roll_axis():
    q = random_configurations(10, seed=4)
    for length in (0.0, 110.0, 150.5):
        frames = Katana(tool_length_mm=length).frames(q)
        flange, tool = frames[:, -2], frames[:, -1]
        np.testing.assert_allclose(tool[:, :3, 3] - flange[:, :3, 3], -length * flange[:, :3, 2],
                                   atol=1e-9)  # fmt: skip
    with pytest.raises(KinematicsError, match="tool length"):
        Katana(tool_length_mm=-1.0)


def test_top_down_tool_yaw_is_pan_plus_wrist_roll():
    for q in random_top_down_configurations(50):
        tool = ARM.tool_pose(q)
        np.testing.assert_allclose(tool[:3, 2], [0, 0, -1], atol=1e-9)
        yaw = np.arctan2(tool[1, 0], tool[0, 0])
        assert abs((yaw - q[0] - q[4] + np.pi) % (2 * np.pi) - np.pi) < 1e-9


@pytest.mark.parametrize("symmetry", [1, 2])
def test_ik_round_trip_at_random_reachable_top_down_poses(symmetry):
    qs = random_top_down_configurations(300, seed=10 + symmetry)
    assert len(qs) >= 100
    for q in qs:
        T = ARM.tool_pose(q)
        pose = TopDownPose(*T[:3, 3], np.arctan2(T[1, 0], T[0, 0]))
        solved = ARM.top_down_ik(pose, symmetry_order=symmetry)
        check_limits(solved)
        error_mm, error_deg = pose_error(ARM.tool_pose(solved), pose, symmetry_order=symmetry)
        assert error_mm < 1e-6
        assert error_deg < 1e-4


def test_ik_prefers_the_solution_nearest_the_reference():
    q = np.array([0.3, 0.9, -1.3, 0.9 - 1.3 + np.pi / 2, 0.2])
    T = ARM.tool_pose(q)
    pose = TopDownPose(*T[:3, 3], np.arctan2(T[1, 0], T[0, 0]))
    np.testing.assert_allclose(ARM.top_down_ik(pose, q_ref_rad=q), q, atol=1e-9)


@pytest.mark.parametrize("k", range(5))
@pytest.mark.parametrize("side", ["upper", "lower"])
def test_every_joint_position_limit_is_caught_with_its_excess(k, side):
    q = MID_RAD.copy()
    q[k] = UPPER_RAD[k] + 0.0123 if side == "upper" else LOWER_RAD[k] - 0.0123
    word = "above" if side == "upper" else "below"
    with pytest.raises(KinematicsError, match=rf"{JOINT_NAMES[k]} = .* 0\.0123 rad {word}"):
        check_limits(q)
    q[k] = UPPER_RAD[k] if side == "upper" else LOWER_RAD[k]
    check_limits(q)


@pytest.mark.parametrize("k", range(5))
def test_every_joint_velocity_limit_is_caught_with_its_excess(k):
    qd = np.zeros(5)
    qd[k] = -(VELOCITY_RAD_S[k] + 0.05)
    with pytest.raises(KinematicsError, match=rf"{JOINT_NAMES[k]} velocity .* by 0\.0500 rad/s"):
        check_limits(MID_RAD, qd)
    qd[k] = VELOCITY_RAD_S[k]
    check_limits(MID_RAD, qd)


def test_ik_names_the_joint_and_excess_when_only_limits_stop_it():
    # close to the base: the elbow would have to fold past its lower limit
    with pytest.raises(KinematicsError, match=r"katana_motor3_lift_joint = .* 0\.6759 rad below"):
        ARM.top_down_ik(TopDownPose(50.0, 0.0, 5.0, 0.0))
    # a yaw the wrist roll cannot reach from the forward pan, and the reversed pan is past π
    with pytest.raises(KinematicsError, match=r"katana_motor5_wrist_roll_joint = 3\.0416 rad is "
                       r"0\.1706 rad above"):  # fmt: skip
        ARM.top_down_ik(TopDownPose(250.0, 0.0, 5.0, np.pi - 0.1))
    # the same yaw is reachable as the 180° equivalent grasp of a symmetric formation
    q = ARM.top_down_ik(TopDownPose(250.0, 0.0, 5.0, np.pi - 0.1), symmetry_order=2)
    assert abs(q[4] + 0.1) < 1e-9


def test_ik_reports_how_far_out_of_reach():
    with pytest.raises(KinematicsError, match=r"out of reach: .* 73\.1 mm beyond"):
        ARM.top_down_ik(TopDownPose(400.0, 0.0, 5.0, 0.0))
    with pytest.raises(KinematicsError, match="finite"):
        ARM.top_down_ik(TopDownPose(np.nan, 0.0, 5.0, 0.0))
