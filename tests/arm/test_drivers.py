"""Driver backends: sim execution within 1 mm / 1°, limit violations, the ros2 MCAP read back."""

import dataclasses

import numpy as np
import pandas as pd
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Reader as Bag1Reader
from rosbags.typesys import Stores, get_typestore

from cagepipe.arm.drivers import limit_violations
from cagepipe.arm.drivers.ros1 import RECORD_TIME_NS, Ros1Driver
from cagepipe.arm.drivers.ros2 import (
    ARM_TOPIC,
    FINGER_CLOSED_RAD,
    FINGER_OPEN_RAD,
    HAND_JOINT_NAMES,
    HAND_TOPIC,
    Ros2Driver,
)
from cagepipe.arm.drivers.sim import SimDriver
from cagepipe.arm.joint_limits import ENCODER_COUNTS_PER_REV, JOINT_NAMES, UPPER_RAD, VELOCITY_RAD_S
from cagepipe.arm.katana import Katana, TopDownPose, pose_error
from cagepipe.arm.trajectory import GraspTask, grasp_trajectory
from cagepipe.errors import KinematicsError
from cagepipe.geometry.formation import Hand

ARM = Katana()
TASK = GraspTask(TopDownPose(260.0, -25.0, 5.0, 0.7), TopDownPose(200.0, -200.0, 5.0, 0.0),
                 58.0, 39.0)  # fmt: skip


@pytest.fixture(scope="module")
def trajectory():
    return grasp_trajectory(ARM, TASK)


def test_sim_reaches_the_pregrasp_within_1_mm_and_1_degree(trajectory, tmp_path):
    run = SimDriver().execute(trajectory, tmp_path)
    q = run.state_at(trajectory.phase("descend").end_s)
    mm, deg = pose_error(ARM.tool_pose(q), TASK.pregrasp, symmetry_order=2)
    assert mm < 1.0 and deg < 1.0
    assert run.limit_violations == []
    assert run.source == "simulated"


def test_sim_tracking_lags_while_moving_and_settles_at_rest(trajectory):
    run = SimDriver(tracking_gain_per_s=5.0).simulate(trajectory)
    cmd = trajectory.at(run.t_s)[0]
    assert np.max(np.abs(run.q_rad - cmd)) > 1e-3  # a slow controller visibly lags
    sharp = SimDriver().simulate(trajectory)
    assert np.max(np.abs(sharp.q_rad[-1] - trajectory.q_rad[-1])) < 2e-3


def test_sim_joint_states_are_encoder_counts(trajectory, tmp_path):
    run = SimDriver().execute(trajectory, tmp_path)
    table = pd.read_parquet(run.files["joint_states"])
    assert list(table.columns) == ["t_s", *JOINT_NAMES, "hand_width_mm"]
    assert np.allclose(np.diff(table["t_s"]), 0.01)
    for name, counts in zip(JOINT_NAMES, ENCODER_COUNTS_PER_REV, strict=True):
        steps = table[name].to_numpy() / (2 * np.pi / counts)
        np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
    assert table["hand_width_mm"].min() == pytest.approx(TASK.grasp_width_mm)


@pytest.mark.parametrize("k", range(5))
def test_sim_reports_every_commanded_limit_violation(trajectory, k):
    q, qd = trajectory.q_rad.copy(), trajectory.qd_rad_s.copy()
    q[len(q) // 2 :, k] = UPPER_RAD[k] + 0.02
    qd[10, k] = 1.5 * VELOCITY_RAD_S[k]
    bad = dataclasses.replace(trajectory, q_rad=q, qd_rad_s=qd)
    found = SimDriver().simulate(bad).limit_violations
    kinds = {(v["joint"], v["kind"], v["stream"]) for v in found}
    assert (JOINT_NAMES[k], "position", "command") in kinds
    assert (JOINT_NAMES[k], "velocity", "command") in kinds
    assert (JOINT_NAMES[k], "position", "executed") in kinds
    pos = next(v for v in found if v["kind"] == "position" and v["stream"] == "command")
    assert pos["excess"] == pytest.approx(0.02)
    assert pos["first_t_s"] == pytest.approx(trajectory.t_s[len(q) // 2])


def test_limit_violations_is_empty_for_a_motion_within_limits(trajectory):
    assert limit_violations(trajectory.t_s, trajectory.q_rad, trajectory.qd_rad_s,
                            stream="command") == []  # fmt: skip


def test_sim_rejects_an_unstable_controller():
    with pytest.raises(KinematicsError, match="tracking gain"):
        SimDriver(control_rate_hz=10.0, tracking_gain_per_s=50.0)


def test_ros2_mcap_reads_back_with_rosbags(trajectory, tmp_path):
    hand = Hand()
    run = Ros2Driver(hand=hand).execute(trajectory, tmp_path)
    path = tmp_path / "trajectory.mcap"
    assert run.files["trajectory"] == str(path)
    store = get_typestore(Stores.ROS2_HUMBLE)
    with AnyReader([path]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        assert topics == {ARM_TOPIC: "trajectory_msgs/msg/JointTrajectory",
                          HAND_TOPIC: "trajectory_msgs/msg/JointTrajectory"}  # fmt: skip
        messages = {c.topic: (c, raw) for c, _, raw in reader.messages()}
        arm = reader.deserialize(messages[ARM_TOPIC][1], "trajectory_msgs/msg/JointTrajectory")
        hand_msg = reader.deserialize(messages[HAND_TOPIC][1], messages[HAND_TOPIC][0].msgtype)
    # the embedded definition serialises exactly as the standard ROS 2 type
    std = store.deserialize_cdr(messages[ARM_TOPIC][1], "trajectory_msgs/msg/JointTrajectory")
    assert list(std.joint_names) == list(JOINT_NAMES)
    assert list(arm.joint_names) == list(JOINT_NAMES)
    assert len(arm.points) == len(trajectory.t_s)
    positions = np.array([p.positions for p in arm.points])
    np.testing.assert_allclose(positions, trajectory.q_rad)
    last = arm.points[-1].time_from_start
    assert last.sec + last.nanosec * 1e-9 == pytest.approx(trajectory.duration_s, abs=1e-9)
    assert list(hand_msg.joint_names) == list(HAND_JOINT_NAMES)
    finger = np.array([p.positions[0] for p in hand_msg.points])
    assert finger.max() <= FINGER_OPEN_RAD and finger.min() >= FINGER_CLOSED_RAD
    squeeze_end = int(np.argmin(np.abs(trajectory.t_s - trajectory.phase("squeeze").end_s)))
    expected = FINGER_CLOSED_RAD + (TASK.grasp_width_mm - hand.width_min_mm) / (
        hand.width_max_mm - hand.width_min_mm
    ) * (FINGER_OPEN_RAD - FINGER_CLOSED_RAD)
    assert finger[squeeze_end] == pytest.approx(expected)


def test_ros1_bag_holds_the_trajectory_katana_driver_expects(trajectory, tmp_path):
    """A ROS 1 bag of JointTrajectory on katana_arm_controller/command, as the sim runs it."""
    run = Ros1Driver(hand=Hand()).execute(trajectory, tmp_path)
    path = tmp_path / "trajectory.bag"
    assert run.files["trajectory"] == str(path)
    store = get_typestore(Stores.ROS1_NOETIC)
    _, expected_md5 = store.generate_msgdef("trajectory_msgs/msg/JointTrajectory")
    with Bag1Reader(path) as reader:
        topics = {c.topic: c for c in reader.connections}
        assert set(topics) == {"/katana_arm_controller/command", HAND_TOPIC}
        for connection in topics.values():
            assert connection.msgtype == "trajectory_msgs/msg/JointTrajectory"
            assert connection.digest == expected_md5  # what rosbag play advertises
            assert connection.ext.latching == 1
        raw = {c.topic: (stamp, data) for c, stamp, data in reader.messages()}
    stamp, data = raw["/katana_arm_controller/command"]
    assert stamp == RECORD_TIME_NS
    arm = store.deserialize_ros1(data, "trajectory_msgs/msg/JointTrajectory")
    assert list(arm.joint_names) == list(JOINT_NAMES)
    assert (arm.header.stamp.sec, arm.header.stamp.nanosec) == (0, 0)  # start on receipt
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in arm.points])
    np.testing.assert_allclose(t, trajectory.t_s, atol=1e-9)
    positions = np.array([p.positions for p in arm.points])
    np.testing.assert_allclose(positions, trajectory.q_rad)
    np.testing.assert_allclose(np.array([p.velocities for p in arm.points]), trajectory.qd_rad_s)
    # the sim driver, run on the same trajectory, executes these points to within 2 mrad
    sim = SimDriver().simulate(trajectory)
    executed = np.stack([np.interp(t, sim.t_s, q) for q in sim.q_rad.T], axis=-1)
    assert np.max(np.abs(executed - positions)) < 2e-3
    hand_msg = store.deserialize_ros1(raw[HAND_TOPIC][1], "trajectory_msgs/msg/JointTrajectory")
    assert list(hand_msg.joint_names) == list(HAND_JOINT_NAMES)
    assert len(hand_msg.points) == len(trajectory.t_s)
