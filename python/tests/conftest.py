"""Shared fixtures of nik's Python tests (run by scripts/test after it
installs the wheel into target/test-venv).

Oracles: Pinocchio (pip `pin`) for forward kinematics and for judging IK
answers, the `nik` command line (NIK_BIN, default target/release/nik) for
equality with the CLI. A missing oracle fails the test: nothing here
skips.
"""

import os
import sys

import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# example-robot-data's robots folder, found as the Rust tests' FK oracle finds it.
sys.path.insert(0, os.path.join(REPO, "crates", "nik-kinematics", "tests"))
from pinocchio_fk import robots_dir  # noqa: E402

# name -> (URDF under example-robot-data's robots/, tip link); the arms of
# scripts/peers/pose_ik_peers.py.
ARMS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "so100": ("so_arm_description/urdf/so100.urdf", "gripper"),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
}


def urdf(name):
    rel, tip = ARMS[name]
    return os.path.join(robots_dir(), rel), tip


@pytest.fixture(scope="session")
def nik_bin():
    path = os.environ.get("NIK_BIN", os.path.join(REPO, "target", "release", "nik"))
    if not os.access(path, os.X_OK):
        raise RuntimeError(f"no nik binary at {path}: build it (cargo build --release -p nik) or set NIK_BIN")
    return path


def random_joints(robot, n, seed):
    rng = np.random.default_rng(seed)
    lim = robot.limits
    return lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random((n, robot.dof))


class Pinocchio:
    """Pinocchio's FK of a URDF's tip link, with nik's chain joints mapped
    by name (the other joints stay at Pinocchio's neutral values)."""

    def __init__(self, path, tip, joint_names):
        import pinocchio as pin

        self.pin = pin
        self.model = pin.buildModelFromUrdf(path)
        self.data = self.model.createData()
        self.fid = self.model.getFrameId(tip, pin.FrameType.BODY)
        assert self.fid < self.model.nframes, f"no frame {tip}"
        self.joints = [self.model.joints[self.model.getJointId(n)] for n in joint_names]

    def fk(self, q):
        pin = self.pin
        x = pin.neutral(self.model)
        for j, v in zip(self.joints, q):
            if j.nq == 1:
                x[j.idx_q] = v
            else:  # continuous: (cos, sin)
                x[j.idx_q], x[j.idx_q + 1] = np.cos(v), np.sin(v)
        pin.forwardKinematics(self.model, self.data, x)
        pin.updateFramePlacements(self.model, self.data)
        m = self.data.oMf[self.fid]
        return np.array(m.translation), np.array(m.rotation)


def quat_to_mat(q):
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def angle_between(a, b):
    """The rotation angle of a^T b (atan2 form: accurate near 0, where
    arccos of the trace loses half the digits)."""
    r = a.T @ b
    s = 0.5 * np.linalg.norm([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    c = 0.5 * (np.trace(r) - 1)
    return float(np.arctan2(s, c))
