"""Grasp-by-caging trajectory: phases, straight-line moves, squeeze, limits respected."""

import numpy as np
import pytest

from cagepipe.arm.joint_limits import LOWER_RAD, UPPER_RAD, VELOCITY_RAD_S
from cagepipe.arm.katana import Katana, TopDownPose, pose_error
from cagepipe.arm.trajectory import PHASES, GraspTask, MotionLimits, grasp_trajectory, trapezoid
from cagepipe.errors import KinematicsError

ARM = Katana()
TASK = GraspTask(
    pregrasp=TopDownPose(270.0, 30.0, 5.0, 2.5),
    goal=TopDownPose(200.0, -200.0, 5.0, 0.0),
    pregrasp_width_mm=62.0,
    grasp_width_mm=41.0,
)
LIMITS = MotionLimits()


@pytest.fixture(scope="module")
def trajectory():
    return grasp_trajectory(ARM, TASK, limits=LIMITS)


def in_phase(traj, name):
    p = traj.phase(name)
    return (traj.t_s >= p.start_s - 1e-12) & (traj.t_s <= p.end_s + 1e-12)


def test_phases_run_in_order_end_to_end(trajectory):
    names = [p.name for p in trajectory.phases]
    assert tuple(names) == PHASES
    assert trajectory.phases[0].start_s == 0.0
    for a, b in zip(trajectory.phases, trajectory.phases[1:], strict=False):
        assert b.start_s == pytest.approx(a.end_s)
        assert a.end_s > a.start_s
    assert trajectory.phases[-1].end_s == pytest.approx(trajectory.duration_s)
    assert np.all(np.diff(trajectory.t_s) > 0)


def test_tool_points_down_throughout(trajectory):
    tool = ARM.tool_pose(trajectory.q_rad)
    np.testing.assert_allclose(tool[:, :3, 2], np.tile([0, 0, -1.0], (len(tool), 1)), atol=1e-9)


def test_descend_and_lift_are_straight_vertical_lines(trajectory):
    tool = ARM.tool_pose(trajectory.q_rad)[:, :3, 3]
    for name, pose in (("descend", TASK.pregrasp), ("lift", TASK.pregrasp),
                       ("lower", TASK.goal), ("retreat", TASK.goal)):  # fmt: skip
        xy = tool[in_phase(trajectory, name), :2]
        np.testing.assert_allclose(xy, np.tile([pose.x_mm, pose.y_mm], (len(xy), 1)), atol=1e-6)
    z = tool[in_phase(trajectory, "descend"), 2]
    assert z[0] == pytest.approx(TASK.pregrasp.z_mm + TASK.approach_height_mm)
    assert z[-1] == pytest.approx(TASK.pregrasp.z_mm)
    assert np.all(np.diff(z) <= 1e-9)
    assert np.all(np.diff(tool[in_phase(trajectory, "lift"), 2]) >= -1e-9)


def test_pregrasp_and_goal_are_reached_exactly(trajectory):
    q_pre = trajectory.at(trajectory.phase("descend").end_s)[0]
    q_goal = trajectory.at(trajectory.phase("lower").end_s)[0]
    for q, pose in ((q_pre, TASK.pregrasp), (q_goal, TASK.goal)):
        mm, deg = pose_error(ARM.tool_pose(q), pose, symmetry_order=2)
        assert mm < 1e-6
        assert deg < 1e-4


def test_squeeze_closes_from_pregrasp_to_grasp_width_with_the_arm_still(trajectory):
    m = in_phase(trajectory, "squeeze")
    w = trajectory.width_mm[m]
    assert w[0] == pytest.approx(TASK.pregrasp_width_mm)
    assert w[-1] == pytest.approx(TASK.grasp_width_mm)
    assert np.all(np.diff(w) <= 1e-9)
    np.testing.assert_allclose(trajectory.q_rad[m], np.tile(trajectory.q_rad[m][0], (m.sum(), 1)))
    held = in_phase(trajectory, "carry")
    np.testing.assert_allclose(trajectory.width_mm[held], TASK.grasp_width_mm)
    assert trajectory.width_mm[-1] == pytest.approx(TASK.pregrasp_width_mm)


def test_positions_velocities_and_accelerations_stay_within_the_limits(trajectory):
    q, qd = trajectory.q_rad, trajectory.qd_rad_s
    assert np.all(q >= LOWER_RAD) and np.all(q <= UPPER_RAD)
    assert np.all(np.abs(qd) <= LIMITS.velocity_scale * VELOCITY_RAD_S + 1e-9)
    # the sampled velocity agrees with the positions, and changes no faster than allowed
    np.testing.assert_allclose(np.gradient(q, trajectory.t_s, axis=0), qd, atol=0.05)
    qdd = np.diff(qd, axis=0) / np.diff(trajectory.t_s)[:, None]
    assert np.max(np.abs(qdd)) <= 1.1 * LIMITS.acceleration_rad_s2
    assert np.all(qd[0] == 0) and np.all(qd[-1] == 0)


def test_slower_limits_give_a_longer_trajectory(trajectory):
    slow = grasp_trajectory(ARM, TASK, limits=MotionLimits(velocity_scale=0.2,
                                                          cartesian_speed_mm_s=10.0))  # fmt: skip
    assert slow.duration_s > trajectory.duration_s
    assert np.all(np.abs(slow.qd_rad_s) <= 0.2 * VELOCITY_RAD_S + 1e-9)


def test_unreachable_waypoints_raise_with_the_joint_or_distance():
    far = GraspTask(TopDownPose(330.0, 0.0, 5.0, 0.0), TASK.goal, 60.0, 40.0)
    with pytest.raises(KinematicsError, match=r"out of reach|above its upper|below its lower"):
        grasp_trajectory(ARM, far)
    near = GraspTask(TopDownPose(60.0, 0.0, 5.0, 0.0), TASK.goal, 60.0, 40.0)
    with pytest.raises(KinematicsError, match="katana_motor3_lift_joint"):
        grasp_trajectory(ARM, near)


def test_motion_limits_are_checked():
    with pytest.raises(KinematicsError, match="velocity scale"):
        MotionLimits(velocity_scale=1.5)
    with pytest.raises(KinematicsError, match="acceleration_rad_s2"):
        MotionLimits(acceleration_rad_s2=0.0)


@pytest.mark.parametrize("distance", [0.5, 10.0, 200.0])
def test_trapezoid_is_rest_to_rest_within_speed_and_acceleration(distance):
    t, s, ds = trapezoid(distance, 40.0, 100.0, 0.01)
    assert s[0] == 0 and s[-1] == pytest.approx(distance)
    assert ds[0] == 0 and ds[-1] == pytest.approx(0, abs=1e-9)
    assert np.all(ds <= 40.0 + 1e-9) and np.all(np.diff(s) >= 0)
    assert np.max(np.abs(np.diff(ds) / np.diff(t))) <= 100.0 + 1e-6
