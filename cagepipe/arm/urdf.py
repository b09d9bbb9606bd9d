"""A kinematic chain read from a URDF file as data (the Katana's description for the viewer
and the physics; lengths converted to mm)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cagepipe.arm.joint_limits import JOINT_NAMES
from cagepipe.errors import InputFileError


@dataclass(frozen=True)
class UrdfJoint:
    """One joint of a URDF chain, lengths in mm.

    Attributes
    ----------
    name, parent, child : str
        Joint and link names.
    T_parent_joint : (4, 4) float64 ndarray
        The joint's origin in the parent link frame.
    axis : (3,) float64 ndarray
        Rotation axis in the joint frame (unused for fixed joints).
    revolute : bool
        True for revolute/continuous joints, False for fixed ones.
    """

    name: str
    parent: str
    child: str
    T_parent_joint: np.ndarray
    axis: np.ndarray
    revolute: bool


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = (f(v) for v in (roll, pitch, yaw) for f in (np.cos, np.sin))
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis / np.linalg.norm(axis)
    c, s, v = np.cos(angle), np.sin(angle), 1 - np.cos(angle)
    return np.array(
        [
            [x * x * v + c, x * y * v - z * s, x * z * v + y * s],
            [y * x * v + z * s, y * y * v + c, y * z * v - x * s],
            [z * x * v - y * s, z * y * v + x * s, z * z * v + c],
        ]
    )


@dataclass(frozen=True)
class UrdfArm:
    """A kinematic chain read from a URDF file as data (joints only; lengths in mm).

    Attributes
    ----------
    root : str
        The link no joint has as its child.
    joints : tuple of UrdfJoint
        In parent-before-child order.
    """

    root: str
    joints: tuple[UrdfJoint, ...]

    @classmethod
    def load(cls, path: str | Path) -> UrdfArm:
        """Read the joints of a URDF file; InputFileError if it is not a usable URDF."""
        try:
            tree = ET.parse(path)
        except (OSError, ET.ParseError) as exc:
            raise InputFileError(f"{path}: cannot read as URDF ({exc})") from None
        joints = {}
        for el in tree.getroot().iter("joint"):
            try:
                origin = el.find("origin")
                xyz = [
                    float(v)
                    for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()
                ]
                rpy = [
                    float(v)
                    for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()
                ]
                axis_el = el.find("axis")
                axis = [
                    float(v)
                    for v in (axis_el.get("xyz") if axis_el is not None else "1 0 0").split()
                ]
                t = np.eye(4)
                t[:3, :3] = _rpy_matrix(*rpy)
                t[:3, 3] = np.asarray(xyz) * 1000.0
                joint = UrdfJoint(
                    el.get("name"),
                    el.find("parent").get("link"),
                    el.find("child").get("link"),
                    t,
                    np.asarray(axis, dtype=np.float64),
                    el.get("type") in ("revolute", "continuous"),
                )
            except (AttributeError, TypeError, ValueError) as exc:
                bad = el.get("name")
                raise InputFileError(f"{path}: joint {bad!r} is malformed ({exc})") from None
            joints[joint.child] = joint
        children = set(joints)
        parents = {j.parent for j in joints.values()} - children
        if len(parents) != 1 or not set(JOINT_NAMES) <= {j.name for j in joints.values()}:
            raise InputFileError(f"{path}: not a single-rooted chain holding the Katana joints")
        root = parents.pop()
        ordered, frontier = [], [root]
        while frontier:
            link = frontier.pop()
            kids = [j for j in joints.values() if j.parent == link]
            ordered += kids
            frontier += [j.child for j in kids]
        return cls(root, tuple(ordered))

    def path_to(self, link: str) -> tuple[str, ...]:
        """Link names from the root down to `link`."""
        parent = {j.child: j.parent for j in self.joints}
        if link != self.root and link not in parent:
            raise InputFileError(f"URDF has no link {link!r}")
        path = [link]
        while path[-1] != self.root:
            path.append(parent[path[-1]])
        return tuple(reversed(path))

    def link_frames(self, q_rad) -> dict[str, np.ndarray]:
        """T_base_link (4, 4) mm for every link, with the Katana joints at q (5,), others 0."""
        values = dict(zip(JOINT_NAMES, np.asarray(q_rad, dtype=np.float64), strict=True))
        frames = {self.root: np.eye(4)}
        for j in self.joints:
            t = frames[j.parent] @ j.T_parent_joint
            if j.revolute:
                motion = np.eye(4)
                motion[:3, :3] = _axis_angle(j.axis, values.get(j.name, 0.0))
                t = t @ motion
            frames[j.child] = t
        return frames
