"""Robot.ik: answers judged by Pinocchio, equal to `nik ik --targets`,
the same on every thread count, with the GIL released."""

import csv
import subprocess
import threading
import time

import numpy as np
import pytest

import nik
from conftest import Pinocchio, angle_between, random_joints, urdf

COLD_TOL = (1e-5, 1e-4)


@pytest.fixture(scope="session")
def panda():
    path, tip = urdf("panda")
    return nik.Robot.from_urdf(path, tip=tip), path, tip


@pytest.fixture(scope="session")
def panda_model(panda, tmp_path_factory):
    """A small Panda pose network with a cold-start table, trained here
    (the table, not the network, is what `cold` starts from)."""
    arm, _, _ = panda
    data = nik.dataset(arm, random=2000, samples=2, pose=True, seed=3)
    model = nik.train(arm, data, epochs=2, cold_start=True, cold_start_rows=4096)
    path = tmp_path_factory.mktemp("model") / "panda.nikm"
    model.save(path)
    return nik.Model.load(path), path


def poses(arm, n, seed):
    q = random_joints(arm, n, seed)
    return arm.fk(q)


def test_pose_ik_answers_are_judged_true_by_pinocchio(panda, panda_model):
    arm, path, tip = panda
    model, _ = panda_model
    p, o = poses(arm, 300, seed=21)
    oracle = Pinocchio(path, tip, arm.joint_names)
    for solver, kw in [("global", {}), ("cold", {"model": model})]:
        r = arm.ik(p, o, solver=solver, tolerance=COLD_TOL[0], orientation_tolerance=COLD_TOL[1], **kw)
        assert r.joints.shape == (300, arm.dof) and r.converged.dtype == bool
        assert r.solver == solver and r.success_rate > 0.95, (solver, r.success_rate)
        lim = arm.limits
        for k in range(300):
            q = r.joints[k]
            assert np.all(q >= lim[:, 0] - 1e-9) and np.all(q <= lim[:, 1] + 1e-9)
            tp, tr = oracle.fk(q)
            err_m = np.linalg.norm(tp - p[k])
            from conftest import quat_to_mat

            err_rad = angle_between(tr, quat_to_mat(o[k]))
            # nik's residuals are Pinocchio's, and `converged` never lies.
            assert abs(err_m - r.residual_m[k]) < 1e-9
            assert abs(err_rad - r.residual_rad[k]) < 1e-7
            if r.converged[k]:
                assert err_m <= COLD_TOL[0] + 1e-12 and err_rad <= COLD_TOL[1] + 1e-9
        assert set(r.solver_stage) <= {"current", "restart", "table", "fallback", "warm"}


def test_position_ik_and_one_target():
    arm = nik.Robot("sim")
    p, _ = poses(arm, 100, seed=2)
    r = arm.ik(p)
    assert r.solver == "analytic" and r.converged.all() and r.residual_rad is None
    np.testing.assert_allclose(arm.fk(r.joints)[0], p, atol=1e-9)
    one = arm.ik(p[7])
    assert one.joints.shape == (3,) and one.converged is True
    np.testing.assert_array_equal(one.joints, r.joints[7])
    # Current joints: one row for all, or one per target.
    cur = random_joints(arm, 100, seed=4)
    d1 = arm.ik(p, current=cur, solver="dls")
    d2 = arm.ik(p[:1], current=cur[0], solver="dls")
    np.testing.assert_array_equal(d1.joints[0], d2.joints[0])


def write_targets(file, p, o=None, current=None):
    with open(file, "w", newline="") as f:
        w = csv.writer(f)
        head = ["x", "y", "z"] + (["qx", "qy", "qz", "qw"] if o is not None else [])
        if current is not None:
            head += [f"q{k + 1}_in" for k in range(current.shape[1])]
        w.writerow(head)
        for k in range(len(p)):
            row = list(p[k]) + (list(o[k]) if o is not None else [])
            row += list(current[k]) if current is not None else []
            w.writerow([repr(float(v)) for v in row])


def read_answers(file, dof):
    with open(file) as f:
        rows = list(csv.DictReader(f))
    joints = np.array([[float(r[f"q{k + 1}"]) for k in range(dof)] for r in rows])
    converged = np.array([r["converged"] == "true" for r in rows])
    return joints, converged


@pytest.mark.parametrize("case", ["sim-analytic", "ur5-global-pose", "panda-cold-pose", "sim-dls-current"])
def test_answers_equal_the_cli(case, nik_bin, tmp_path, panda, panda_model):
    if case == "sim-analytic":
        arm, robot_args, kw, pose = nik.Robot("sim"), ["sim"], {"solver": "analytic"}, False
    elif case == "sim-dls-current":
        arm, robot_args, kw, pose = nik.Robot("sim"), ["sim"], {"solver": "dls"}, False
    elif case == "ur5-global-pose":
        path, tip = urdf("ur5")
        arm, robot_args, kw, pose = nik.Robot.from_urdf(path, tip=tip), [path, "--tip", tip], {"solver": "global"}, True
    else:
        arm, path, tip = panda
        model, model_path = panda_model
        robot_args = [path, "--tip", tip, "--model", str(model_path)]
        kw, pose = {"solver": "cold", "model": model}, True
    p, o = poses(arm, 200, seed=31)
    current = random_joints(arm, 200, seed=32) if case == "sim-dls-current" else None
    targets, answers = tmp_path / "targets.csv", tmp_path / "answers.csv"
    write_targets(targets, p, o if pose else None, current)
    cli = [nik_bin, "ik", *robot_args, "--solver", kw["solver"], "--targets", str(targets), "--out", str(answers)]
    tol = []
    if pose:
        tol = ["--tolerance", "1e-5", "--orientation-tolerance", "1e-4"]
        kw.update(tolerance=1e-5, orientation_tolerance=1e-4)
    subprocess.run(cli + tol, check=True, capture_output=True)
    cli_joints, cli_converged = read_answers(answers, arm.dof)
    r = arm.ik(p, o if pose else None, current=current, **kw)
    np.testing.assert_array_equal(r.joints, cli_joints)
    np.testing.assert_array_equal(r.converged, cli_converged)


@pytest.mark.parametrize("solver", ["global", "cold"])
def test_threads_give_the_same_answers(solver, panda, panda_model):
    arm, _, _ = panda
    model, _ = panda_model
    p, o = poses(arm, 500, seed=41)
    kw = {"model": model} if solver == "cold" else {}
    one = arm.ik(p, o, solver=solver, threads=1, tolerance=1e-5, orientation_tolerance=1e-4, **kw)
    for threads in (2, 3, None):
        other = arm.ik(p, o, solver=solver, threads=threads, tolerance=1e-5, orientation_tolerance=1e-4, **kw)
        np.testing.assert_array_equal(other.joints, one.joints)
        np.testing.assert_array_equal(other.converged, one.converged)
        assert other.solver_stage == one.solver_stage


def ticks_during(call):
    """How often a Python thread counted while `call` ran, and the seconds
    it ran: a call that held the GIL throughout would let it count none."""
    ticks = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks[0] += 1

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.05)
    before = ticks[0]
    started = time.perf_counter()
    call()
    seconds = time.perf_counter() - started
    during = ticks[0] - before
    stop.set()
    t.join()
    return during, seconds


def test_the_gil_is_released_during_a_batch(panda):
    arm, _, _ = panda
    p, o = poses(arm, 4000, seed=51)
    during, seconds = ticks_during(lambda: arm.ik(p, o, solver="global", threads=1))
    assert seconds > 0.05, seconds
    # A thread that held the GIL for the whole call would let none run.
    assert during > 10_000, f"the counting thread advanced {during} times in {seconds:.2f} s"


def test_fk_releases_the_gil_too():
    path, tip = urdf("ur5")
    arm = nik.Robot.from_urdf(path, tip=tip)
    q = random_joints(arm, 2_000_000, seed=1)
    during, seconds = ticks_during(lambda: arm.fk(q, threads=1))
    assert during > 1_000, f"the counting thread advanced {during} times in {seconds:.2f} s"
