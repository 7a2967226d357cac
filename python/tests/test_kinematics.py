"""nik.Robot: loading, joints, FK against Pinocchio, the Jacobian against
finite differences, import cost."""

import os
import subprocess
import sys

import numpy as np
import pytest

import nik
from conftest import ARMS, Pinocchio, angle_between, quat_to_mat, random_joints, urdf


def test_import_nik_does_not_import_numpy():
    code = "import sys, time; t = time.perf_counter(); import nik; " \
           "print('numpy' in sys.modules, (time.perf_counter() - t) * 1e3)"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    imported, ms = out.split()
    assert imported == "False", "import nik must not import numpy (it costs ~170 ms)"
    print(f"import nik: {float(ms):.1f} ms")


@pytest.mark.parametrize("name", sorted(ARMS))
def test_fk_equals_pinocchio(name):
    path, tip = urdf(name)
    arm = nik.Robot.from_urdf(path, tip=tip)
    oracle = Pinocchio(path, tip, arm.joint_names)
    q = random_joints(arm, 300, seed=11)
    p, o = arm.fk(q)
    assert p.shape == (300, 3) and o.shape == (300, 4)
    for k in range(len(q)):
        tp, tr = oracle.fk(q[k])
        np.testing.assert_allclose(p[k], tp, rtol=0, atol=1e-12)
        assert angle_between(quat_to_mat(o[k]), tr) < 1e-9
        assert o[k, 3] >= 0 and abs(np.linalg.norm(o[k]) - 1) < 1e-12


def test_fk_shapes_dtypes_and_layouts():
    arm = nik.Robot("sim")
    q = random_joints(arm, 64, seed=3)
    p, o = arm.fk(q)
    p1, o1 = arm.fk(q[5])
    assert p1.shape == (3,) and o1.shape == (4,)
    np.testing.assert_array_equal(p1, p[5])
    # Lists, float32 and strided views are converted once and give the
    # same answers as the float64 C-contiguous array.
    np.testing.assert_array_equal(arm.fk(q.tolist())[0], p)
    wide = np.zeros((64, 6))
    wide[:, ::2] = q
    np.testing.assert_array_equal(arm.fk(wide[:, ::2])[0], p)
    np.testing.assert_array_equal(arm.fk(np.asfortranarray(q))[0], p)
    f32 = q.astype(np.float32)
    np.testing.assert_array_equal(arm.fk(f32)[0], arm.fk(f32.astype(np.float64))[0])
    assert arm.fk(np.zeros((0, 3)))[0].shape == (0, 3)


def test_fk_threads_give_the_same_bits():
    path, tip = urdf("ur5")
    arm = nik.Robot.from_urdf(path, tip=tip)
    q = random_joints(arm, 50_000, seed=5)
    one = arm.fk(q, threads=1)
    two = arm.fk(q, threads=2)
    np.testing.assert_array_equal(one[0], two[0])
    np.testing.assert_array_equal(one[1], two[1])
    np.testing.assert_array_equal(arm.fk(q)[0], one[0])


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_jacobian_equals_finite_differences(name):
    path, tip = urdf(name)
    arm = nik.Robot.from_urdf(path, tip=tip)
    q = random_joints(arm, 5, seed=9)
    jac = arm.jacobian(q)
    assert jac.shape == (5, 6, arm.dof)
    np.testing.assert_array_equal(arm.jacobian(q[2]), jac[2])
    h = 1e-6
    for k in range(len(q)):
        _, o0 = arm.fk(q[k])
        r0 = quat_to_mat(o0)
        for i in range(arm.dof):
            dq = np.zeros(arm.dof)
            dq[i] = h
            pp, op = arm.fk(q[k] + dq)
            pm, om = arm.fk(q[k] - dq)
            np.testing.assert_allclose(jac[k, :3, i], (pp - pm) / (2 * h), atol=1e-7)
            # Angular column: the rotation vector of R(q + h) R(q)^T / h.
            d = quat_to_mat(op) @ r0.T
            w = np.array([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]]) / 2
            np.testing.assert_allclose(jac[k, 3:, i], w / h, atol=1e-5)


def test_robot_properties_and_round_trips(tmp_path):
    arm = nik.Robot("sim")
    assert arm.dof == 3 and arm.name == "sim"
    assert arm.limits.shape == (3, 2) and np.all(arm.limits[:, 0] <= arm.limits[:, 1])
    assert arm.home.shape == (3,)
    assert nik.presets() == ["sim", "real"]
    # TOML and URDF text load back as the same arm.
    toml = tmp_path / "sim.toml"
    toml.write_text(arm.to_toml())
    again = nik.Robot.from_toml(toml)
    q = random_joints(arm, 20, seed=1)
    np.testing.assert_allclose(again.fk(q)[0], arm.fk(q)[0], atol=1e-15)
    u = tmp_path / "sim.urdf"
    u.write_text(arm.to_urdf())
    chain = nik.Robot(str(u))
    np.testing.assert_allclose(chain.fk(q)[0], arm.fk(q)[0], atol=1e-12)
    assert chain.to_toml() is None
    path, tip = urdf("panda")
    assert nik.Robot(path, tip=tip).dof == 7
    assert "panda_joint1" in repr(nik.Robot(path, tip=tip))
