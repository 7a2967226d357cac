#!/usr/bin/env python3
"""nik from Python, one sitting (issue 25; docs/BENCHMARKS.md, "nik from
Python"): the same batch from Python and from the Rust library, against a
Python loop over TRAC-IK (pytracik) and over ikpy, FK throughput against a
Pinocchio loop, the cost of `import nik`, and (--wheel-only) the wheel's build
on a fresh clone.

  target/bench-venv/bin/python scripts/bench-python.py [--n 10000] [--seed S]
      [--model panda.nikm] [--threads 2] [--out FILE]
  target/bench-venv/bin/python scripts/bench-python.py --wheel-only [--out FILE]

The venv: target/bench-venv with the peers of scripts/peers/pose_ik_peers.py
(pytracik 0.0.3, ikpy 4.2.1, pin 4.1.0, example-robot-data 6.0.0, numpy
2.4.6), maturin 1.16.0 and nik itself (`pip install --no-build-isolation
./python`). The Rust side is the example `batch_ik` (built here, release;
the build is not timed).

What is measured, all in one sitting on this machine:
- Panda, N poses (FK of uniform random joints: all reachable; a fresh seed
  per sitting, secrets.randbits(31), unless --seed), nik's `cold` at 1e-5 m
  / 1e-4 rad from the home joints, on --threads threads: `Robot.ik` from
  Python and `batch_ik` in Rust (the same call: build one solver per
  thread, solve the batch), each the best of 5 whole-batch wall times
  after one untimed call;
  both keep the indexed cold-start table from one call to the next.
  The model is --model, or one learned here (`nik.train(..., cold_start=
  True)`, the default 65,536-row table, seed 0; its time not counted).
- A Python loop over pytracik at the same tolerance (epsilon = 1e-5/sqrt 3
  per twist axis, as TRAC-IK's epsilon bounds each axis; 5 ms budget per
  pose, from the home joints) on the first 2,000 poses, and over ikpy
  (scipy's defaults: it has no tolerance knob) on the first 100; each
  answer judged by Pinocchio at 1e-5 m / 1e-4 rad. Throughput = poses/s.
- `Robot.fk` on 1,000,000 random configurations of UR5 (6 joints) on
  --threads threads (best of 5 after one untimed call), and a Python loop over Pinocchio's
  framesForwardKinematics on 20,000 of them.
- `import nik` in a fresh interpreter (median of 15).
- --wheel-only, a sitting of its own: `pip wheel ./python` on a fresh clone
  of HEAD with an empty cargo target folder (the first build a new user
  does), timed, written to docs/bench/python-wheel/<UTC start>.json.

Writes docs/bench/python/<UTC start>.json (or --out); scripts/bench-tables.py
turns the newest one (and the newest wheel sitting) into BENCHMARKS.md's
table.
"""

import argparse
import json
import math
import os
import secrets
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "scripts", "peers"))
import pose_ik_peers as peers  # noqa: E402

import nik  # noqa: E402

FORMAT = "nik-bench-python/1"
WHEEL_FORMAT = "nik-bench-python-wheel/1"
TOL = (1e-5, 1e-4)
BUDGET_S = 5e-3
TRACIK_N = 2000
IKPY_N = 100
FK_N = 1_000_000
PIN_FK_N = 20_000
REPS = 5
# Untimed calls before each timed series (best_of; batch_ik drops its first).
WARMUP = 1


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def best_of(f, reps=REPS):
    """The best of `reps` timed calls after WARMUP untimed ones (a VM's
    first touch of fresh memory is slow, and it is not what is measured)."""
    for _ in range(WARMUP):
        f()
    times = []
    out = None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), times, out


def judged(arm, p, quat, q):
    rot = peers.pin.Quaternion(quat[3], quat[0], quat[1], quat[2]).normalized().toRotationMatrix()
    err_m, err_rad = arm.errors(q, p, rot)
    return arm.inside(q) and err_m <= TOL[0] and err_rad <= TOL[1]


def import_ms():
    code = "import time; t = time.perf_counter(); import nik; print((time.perf_counter() - t) * 1e3)"
    runs = [float(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout)
            for _ in range(15)]
    return statistics.median(runs), runs


def wheel_build():
    """Seconds of `pip wheel ./python` on a fresh clone with an empty target."""
    with tempfile.TemporaryDirectory(prefix="nik-wheel-") as d:
        clone = os.path.join(d, "nik")
        subprocess.run(["git", "clone", "-q", REPO, clone], check=True)
        env = dict(os.environ, CARGO_TARGET_DIR=os.path.join(d, "target"))
        env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env["PATH"]
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                        "-w", os.path.join(d, "wheels"), "./python"], cwd=clone, env=env, check=True)
        seconds = time.perf_counter() - t0
        wheels = os.listdir(os.path.join(d, "wheels"))
        size = os.path.getsize(os.path.join(d, "wheels", wheels[0]))
    return {"seconds": seconds, "wheel": wheels[0], "bytes": size}


def write(result, out):
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out, "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")
    log(f"-> {out}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--seed", type=int)
    ap.add_argument("--model")
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--wheel-only", action="store_true")
    ap.add_argument("--out")
    args = ap.parse_args()
    started = datetime.now(timezone.utc).replace(microsecond=0)
    seed = args.seed if args.seed is not None else secrets.randbits(31)
    load_start = list(os.getloadavg())
    work = tempfile.mkdtemp(prefix="nik-bench-python-")
    if args.wheel_only:
        log("== pip wheel ./python on a fresh clone, empty target (minutes)")
        wheel = wheel_build()
        finished = datetime.now(timezone.utc).replace(microsecond=0)
        from importlib import metadata

        result = {
            "format": WHEEL_FORMAT,
            "sitting": {"started_utc": started.isoformat(), "finished_utc": finished.isoformat(),
                        "command": " ".join(["scripts/bench-python.py", *sys.argv[1:]]), **peers.git_state()},
            "machine": {**peers.machine(), "loadavg_start": load_start, "loadavg_end": list(os.getloadavg())},
            "versions": {"rustc": peers.try_sh(["rustc", "--version"]), "maturin": metadata.version("maturin"),
                         "python": peers.platform.python_version()},
            "wheel_build": wheel,
        }
        write(result, args.out or os.path.join(REPO, "docs", "bench", "python-wheel",
                                                started.strftime("%Y-%m-%dT%H-%M-%SZ") + ".json"))
        return

    log("== building the example batch_ik (release; not timed)")
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "nik", "--example", "batch_ik"], cwd=REPO, check=True)
    batch_ik = os.path.join(REPO, "target", "release", "examples", "batch_ik")

    panda = peers.Arm("panda")
    arm = nik.Robot.from_urdf(panda.urdf, tip=panda.tip)
    if args.model:
        model_path = args.model
        model = nik.Model.load(model_path)
        model_from = os.path.basename(model_path)
    else:
        log("== learning a Panda pose model with a cold-start table (not timed)")
        data = nik.dataset(arm, random=20_000, samples=2, pose=True, seed=0)
        model = nik.train(arm, data, epochs=5, cold_start=True)
        model_path = os.path.join(work, "panda.nikm")
        model.save(model_path)
        model_from = "learned by the sitting: nik.train(random=20000 pose rows, epochs=5, cold_start=True)"

    rng = np.random.default_rng(seed)
    q_true = arm.limits[:, 0] + (arm.limits[:, 1] - arm.limits[:, 0]) * rng.random((args.n, arm.dof))
    positions, quats = arm.fk(q_true)
    targets = os.path.join(work, "targets.csv")
    with open(targets, "w") as f:
        f.write("x,y,z,qx,qy,qz,qw\n")
        for p, o in zip(positions, quats):
            f.write(",".join(repr(float(v)) for v in (*p, *o)) + "\n")

    log(f"== Panda, {args.n} poses, cold on {args.threads} threads: Python")
    py_best, py_times, r = best_of(lambda: arm.ik(positions, quats, solver="cold", model=model,
                                                    tolerance=TOL[0], orientation_tolerance=TOL[1],
                                                    threads=args.threads))
    py_verified = sum(judged(panda, positions[k], quats[k], r.joints[k]) for k in range(args.n) if r.converged[k])
    log("== the same batch from Rust (batch_ik)")
    out = subprocess.run([batch_ik, panda.urdf, panda.tip, targets, "--solver", "cold", "--model", model_path,
                          "--threads", str(args.threads), "--reps", str(WARMUP + REPS), "--tolerance", str(TOL[0]),
                          "--orientation-tolerance", str(TOL[1])], check=True, capture_output=True, text=True)
    rust = json.loads(out.stdout.strip().splitlines()[-1])
    rust["seconds"] = rust["seconds"][WARMUP:]
    rust_best = min(rust["seconds"])

    home = list(arm.home)
    log(f"== a Python loop over pytracik ({TRACIK_N} poses)")
    tracik = peers.tracik_solver(panda, peers.tracik_epsilon(TOL), BUDGET_S)
    t0 = time.perf_counter()
    tracik_q = [tracik(positions[k], quats[k], None, home)[0] for k in range(TRACIK_N)]
    tracik_s = time.perf_counter() - t0
    tracik_ok = sum(judged(panda, positions[k], quats[k], tracik_q[k]) for k in range(TRACIK_N))
    log(f"== a Python loop over ikpy ({IKPY_N} poses)")
    ikpy = peers.ikpy_solver(panda, None)
    rots = [peers.pin.Quaternion(o[3], o[0], o[1], o[2]).normalized().toRotationMatrix() for o in quats[:IKPY_N]]
    t0 = time.perf_counter()
    ikpy_q = [ikpy(positions[k], quats[k], rots[k], home)[0] for k in range(IKPY_N)]
    ikpy_s = time.perf_counter() - t0
    ikpy_ok = sum(judged(panda, positions[k], quats[k], ikpy_q[k]) for k in range(IKPY_N))

    log(f"== FK: UR5, {FK_N} configurations")
    ur5 = peers.Arm("ur5")
    ur5_nik = nik.Robot.from_urdf(ur5.urdf, tip=ur5.tip)
    qf = ur5_nik.limits[:, 0] + (ur5_nik.limits[:, 1] - ur5_nik.limits[:, 0]) * rng.random((FK_N, 6))
    fk_best, fk_times, _ = best_of(lambda: ur5_nik.fk(qf, threads=args.threads))
    fk1_best, _, _ = best_of(lambda: ur5_nik.fk(qf, threads=1))
    t0 = time.perf_counter()
    for k in range(PIN_FK_N):
        peers.pin.framesForwardKinematics(ur5.model, ur5.data, ur5.full(qf[k]))
        ur5.data.oMf[ur5.fid].translation.copy()
    pin_s = time.perf_counter() - t0

    log("== import nik")
    imp_median, imp_runs = import_ms()
    finished = datetime.now(timezone.utc).replace(microsecond=0)
    git = peers.git_state()
    from importlib import metadata

    versions = peers.versions()
    versions["nik"] = nik.__version__
    versions["maturin"] = metadata.version("maturin")
    result = {
        "format": FORMAT,
        "sitting": {
            "started_utc": started.isoformat(),
            "finished_utc": finished.isoformat(),
            "seed": seed,
            "seed_from": "--seed" if args.seed is not None else "secrets.randbits(31)",
            "command": " ".join(["scripts/bench-python.py", *sys.argv[1:]]),
            "rerun": f"target/bench-venv/bin/python scripts/bench-python.py --seed {seed} --threads {args.threads}"
                     + (f" --model {args.model}" if args.model else ""),
            "threads": args.threads,
            "tolerance_m": TOL[0],
            "tolerance_rad": TOL[1],
            "budget_s": BUDGET_S,
            **git,
        },
        "machine": {**peers.machine(), "loadavg_start": load_start, "loadavg_end": list(os.getloadavg())},
        "versions": versions,
        "model": model_from,
        "timing": {"reps": REPS, "warmup": WARMUP},
        "cold": {
            "n": args.n,
            "python_seconds": py_times,
            "python_best_s": py_best,
            "python_solved": int(r.converged.sum()),
            "python_verified": int(py_verified),
            "rust_seconds": rust["seconds"],
            "rust_best_s": rust_best,
            "rust_solved": rust["solved"],
            "python_over_rust": py_best / rust_best,
        },
        "tracik_loop": {"n": TRACIK_N, "seconds": tracik_s, "verified": tracik_ok,
                        "epsilon": peers.tracik_epsilon(TOL)},
        "ikpy_loop": {"n": IKPY_N, "seconds": ikpy_s, "verified": ikpy_ok, "tolerance": "scipy's defaults"},
        "fk": {"arm": "ur5", "n": FK_N, "threads": args.threads, "best_s": fk_best, "seconds": fk_times,
               "one_thread_best_s": fk1_best, "pinocchio_loop_n": PIN_FK_N, "pinocchio_loop_s": pin_s},
        "import_ms": {"median": imp_median, "runs": imp_runs},
    }
    out = args.out or os.path.join(REPO, "docs", "bench", "python",
                                   started.strftime("%Y-%m-%dT%H-%M-%SZ") + ".json")
    write(result, out)
    c = result["cold"]
    log(f"cold: Python {c['python_best_s'] * 1e3:.0f} ms, Rust {c['rust_best_s'] * 1e3:.0f} ms "
        f"(x{c['python_over_rust']:.3f}); pytracik loop {TRACIK_N / tracik_s:.0f}/s, ikpy {IKPY_N / ikpy_s:.1f}/s; "
        f"fk {FK_N / fk_best / 1e6:.2f} M/s; import {imp_median:.1f} ms -> {out}")


if __name__ == "__main__":
    main()
