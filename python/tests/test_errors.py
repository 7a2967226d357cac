"""Bad input raises a Python exception that names it; a Rust panic is an
exception too, never an abort."""

import os
import subprocess
import sys

import numpy as np
import pytest

import nik
from conftest import random_joints, urdf


@pytest.fixture(scope="module")
def sim():
    return nik.Robot("sim")


@pytest.fixture(scope="module")
def sim_model(sim, tmp_path_factory):
    data = nik.dataset(sim, grid=6, samples=2, seed=1)
    model = nik.train(sim, data, epochs=2)
    path = tmp_path_factory.mktemp("m") / "sim.nikm"
    model.save(path)
    return path


def raises(kind, pattern, f, *args, **kw):
    with pytest.raises(kind, match=pattern) as e:
        f(*args, **kw)
    return e.value


def test_shapes_and_dtypes_are_named(sim):
    raises(ValueError, r"positions must have shape \(N, 3\) or \(3,\) .*got \(5, 2\)", sim.ik, np.zeros((5, 2)))
    raises(ValueError, r"q must have shape \(N, 3\) or \(3,\) .*got \(2, 2, 3\)", sim.fk, np.zeros((2, 2, 3)))
    raises(ValueError, r"orientations must have shape \(N, 4\)", sim.ik, np.zeros((2, 3)), np.ones((2, 3)))
    raises(ValueError, r"current must have shape \(N, 3\)", sim.ik, np.zeros((2, 3)), None, np.zeros((2, 2)))
    raises(TypeError, r"positions must be an array of numbers", sim.ik, [["a", "b", "c"]])
    raises(ValueError, r"orientations has 3 rows but positions has 2", sim.ik, np.zeros((2, 3)),
           np.tile([0, 0, 0, 1.0], (3, 1)), solver="dls")


def test_nan_and_absurd_values_are_named(sim):
    p = np.zeros((4, 3))
    p[2, 1] = np.nan
    raises(ValueError, r"positions\[2, 1\] is NaN", sim.ik, p)
    raises(ValueError, r"q\[1\] is inf", sim.fk, [0, np.inf, 0])
    raises(ValueError, r"positions\[0, 2\] = 1e9 m is implausible", sim.ik, np.array([[0, 0, 1e9]]))
    raises(ValueError, r"orientations\[1\]: .*non-zero quaternion", sim.ik, np.zeros((2, 3)),
           np.array([[0, 0, 0, 1.0], [0, 0, 0, 0]]), solver="dls")
    raises(ValueError, r"current\[0\]: joint 2 = 10(\.0)? is outside its limits", sim.ik, np.zeros((1, 3)),
           None, np.array([[0, 10.0, 1.0]]))
    raises(ValueError, r"position tolerance -1(\.0)? is out of range", sim.ik, np.zeros(3), solver="dls",
           tolerance=-1.0)
    raises(ValueError, r"threads must be at least 1", sim.fk, np.zeros(3), threads=0)


def test_solver_choices_are_checked(sim, sim_model):
    e = raises(ValueError, r"unknown solver `fast`", sim.ik, np.zeros(3), solver="fast")
    for name in nik.solvers():
        assert name in str(e)
    raises(ValueError, r"solver .*cold.* needs a model", sim.ik, np.zeros(3), solver="cold")
    raises(ValueError, r"model is used by the solvers cold, net, net\+refine, cascade, not by dls", sim.ik,
           np.zeros(3), solver="dls", model=str(sim_model))
    raises(ValueError, r"needs a model with a cold-start table", sim.ik, np.zeros(3), solver="cold",
           model=str(sim_model))
    raises(ValueError, r"solves for tool positions only", sim.ik, np.zeros(3), [0, 0, 0, 1.0], solver="analytic")
    raises(ValueError, r"position network", sim.ik, np.zeros(3), [0, 0, 0, 1.0], solver="net", model=str(sim_model))


def test_a_model_of_another_arm_is_refused(sim_model):
    real = nik.Robot("real")
    e = raises(ValueError, r"allow_other_robot=True", real.ik, np.array([0.2, 0.0, 0.1]), solver="net",
               model=str(sim_model))
    assert str(sim_model) in str(e)
    # Asked for, it answers for `real` (judged on `real`).
    r = real.ik(np.array([0.2, 0.0, 0.1]), solver="net", model=str(sim_model), allow_other_robot=True)
    assert r.joints.shape == (3,)
    path, tip = urdf("panda")
    panda = nik.Robot.from_urdf(path, tip=tip)
    raises(ValueError, r"trained for robot `sim` with 3 joints, but robot `panda` has 7", panda.ik,
           np.zeros(3), solver="net", model=str(sim_model))


def test_files_raise_oserrors_naming_the_path(tmp_path):
    missing = tmp_path / "no-such.urdf"
    e = raises(FileNotFoundError, "no-such.urdf", nik.Robot.from_urdf, missing)
    assert e.filename == str(missing)
    raises(FileNotFoundError, "no-such.toml", nik.Robot, str(tmp_path / "no-such.toml"))
    raises(FileNotFoundError, "m.nikm", nik.Model.load, tmp_path / "m.nikm")
    raises(FileNotFoundError, "d.parquet", nik.Dataset.load, tmp_path / "d.parquet")
    corrupt = tmp_path / "corrupt.nikm"
    corrupt.write_bytes(b"\x10\x00\x00\x00\x00\x00\x00\x00{not json}")
    raises(ValueError, "corrupt.nikm", nik.Model.load, corrupt)
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/>")
    raises(ValueError, "bad.urdf", nik.Robot.from_urdf, bad)
    raises(ValueError, r"unknown robot \"simm\": not a preset \(sim, real\)", nik.Robot, "simm")
    raises(ValueError, r"base/tip .* URDF", nik.Robot, "sim", tip="x")
    path, _ = urdf("panda")
    raises(ValueError, r"panda_hand_tcp|leaf", nik.Robot.from_urdf, path)


def test_a_rust_panic_is_an_exception_not_an_abort():
    code = (
        "import nik._nik as n\n"
        "try:\n"
        "    n._panic_for_tests()\n"
        "except BaseException as e:\n"
        "    print(type(e).__name__, e)\n"
        "print('still running')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "PanicException a panic raised on purpose" in out.stdout, out.stdout
    assert "still running" in out.stdout
