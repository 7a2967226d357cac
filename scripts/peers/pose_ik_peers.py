"""Pose IK: nik against TRAC-IK, ikpy and Pinocchio CLIK, judged by one FK
oracle (Pinocchio), on fresh random reachable poses (issues 13, 14, 21).

Peers and the versions this was written for (a venv outside the repo, or
target/bench-venv):

  python3 -m venv target/bench-venv
  target/bench-venv/bin/pip install pytracik==0.0.3 ikpy==4.2.1 pin==4.1.0 \
      example-robot-data==6.0.0 numpy==2.4.6          # (scipy 1.17.1 came with ikpy)

Usage (scripts/bench-pose-ik.sh builds nik's examples and runs `sitting`):

  pose_ik_peers.py sitting [--out FILE] [--n N] [--slow-n M] [--seeds A,B,C | --nseeds K]
                           [--arms a,b] [--models DIR] [--budget-ms MS] [--work DIR]
                           [--bin DIR] [--command TEXT]
  pose_ik_peers.py poses ARM OUT.csv N SEED        # draw the poses (Pinocchio FK) -> CSV nik reads too
  pose_ik_peers.py solve ARM POSES.csv ANSWERS.csv [--slow-n M] [--budget-ms MS]
                                                   # every peer, cold and warm -> answers CSV
  pose_ik_peers.py judge ARM POSES.csv ANSWERS.csv... [--budget-ms MS]
                                                   # Pinocchio's verdict, one JSON line per run
  pose_ik_peers.py urdf ARM                        # prints the URDF path and the tip link
  pose_ik_peers.py arms                            # the arms, one a line

A sitting: for every arm and every seed, draw N poses; nik's examples
(pose_csv: global and pose-dls; pose_model_csv: cold on every arm, from
MODELS/ARM.nikm's table where the arm has a model, else from the table
`nik train --cold-start` grows, grown once per arm and sitting; with a
model also net+refine and net) and the peers solve them, each pinned to core 0
(`taskset -c 0`), each writing every answer (joints, wall time alone, the
solver's own success flag) to an answers CSV; then this script judges
every answer of every solver the same way with Pinocchio's FK and writes
ONE results file (JSON: per arm / seed / solver / mode, and pooled over
the seeds per arm), with the machine, commit, command and versions.

Seeds: --seeds, else $SEEDS (comma-separated), else --nseeds (default 3)
fresh ones from `secrets.randbits(31)`. Seed 1 is the tuning seed (its
1000 poses tuned nik's cold start) and is refused. To rerun a sitting
exactly, pass its recorded seeds (the results file's `rerun`).

Arms (example-robot-data 6.0.0; the chain runs from the URDF's root link
to the tip; joints off it stay at Pinocchio's neutral value):
panda (panda_hand_tcp, 7 joints), ur5, ur10, ur3 (tool0, 6), so100
(gripper, 5), xarm7 (link_eef, 7), z1 (gripperStator: the gripper's fixed
body, before its finger joint; 6), kinova (Jaco j2s6s200,
j2s6s200_end_effector, 6; three of its joints are continuous).

The poses CSV has one row per pose: x,y,z,qx,qy,qz,qw (the tip pose of the
answer, Pinocchio FK), warm_<joint>... (the answer plus uniform +-0.1 rad
per joint, clipped to the limits), cold_<joint>... (a uniform random start
inside the limits), answer_<joint>... (the joints that made the pose,
drawn uniformly inside the limits). Every draw comes from numpy's
default_rng(SEED). The limits drawn in are the URDF's (a continuous
joint's as the URDF lists them, else +-pi).

Solvers, single-threaded, each solve timed alone (nik: Instant around the
Rust call; peers: time.perf_counter_ns around the Python call, its call
overhead included):

- TRAC-IK (pytracik, Speed, timeout = the budget): joint limits set from
  the URDF (pytracik reads them back wrongly). Its epsilon bounds each of
  the six twist axes (|dx|, |dy|, |dz|, and the rotation vector's three)
  separately; pytracik has one epsilon for all six, so it is asked
  epsilon = min(tol_m, tol_rad) / sqrt(3): a per-axis bound whose norm is
  the judge's position tolerance (its rotation is then held to a tighter
  bound than judged at cold). Cold 1e-5 m / 1e-4 rad, warm 1e-9 / 1e-9,
  and warm at the cold tolerances too ("trac-ik@1e-5").
- ikpy (scipy least_squares, orientation "all", on a URDF trimmed to the
  chain; finite-difference Jacobian): its `tol` sets scipy's ftol and xtol,
  relative changes of the cost and of the joints between steps, not a pose
  error; no value of it means the judge's tolerances. Cold at scipy's
  defaults (ftol = xtol = gtol = 1e-8), warm with tol 1e-12 (asked far
  below what finite differences reach). The first --slow-n poses of each
  seed only (it is slow).
- Pinocchio CLIK: the damped-least-squares loop of Pinocchio's
  inverse-kinematics example (log6 error, -Jlog6 * J, damping 1e-12,
  step 0.1, at most 1000 iterations), on the chain's columns of the whole
  model's frame Jacobian, each iterate clipped to the limits; it stops on
  the judge's own norms (position error and rotation angle within the
  run's tolerances). The first --slow-n poses of each seed only.

The judge, the same for every solver, nik included: Pinocchio's FK of
the answer; solved = position error <= tol_m, rotation angle <= tol_rad,
joints inside the URDF limits with 1e-9 slack (a continuous joint has
none). A solve longer than the budget (default 5 ms) counts as a miss in
`solved` ("within budget"); `solved_any_time` ignores time. Where a
solver reports its own success (nik's `converged`, TRAC-IK's return code,
CLIK's stop), `claimed_disagree` counts the answers where that flag and
the judge differ; for nik it must be 0 (a sitting with any nik
disagreement still writes its results, then exits 1).
"""

import argparse
import csv
import datetime
import json
import math
import os
import platform
import secrets
import shlex
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

# name -> (URDF under example-robot-data's robots/, tip link)
ARMS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "tool0"),
    "ur3": ("ur_description/urdf/ur3_robot.urdf", "tool0"),
    "so100": ("so_arm_description/urdf/so100.urdf", "gripper"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link_eef"),
    "z1": ("z1_description/urdf/z1.urdf", "gripperStator"),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
}
TUNING_SEED = 1
# The cold-start table's rows where an arm has no model (nik-train's
# DEFAULT_COLD_START_ROWS, what `nik train --cold-start` grows).
COLD_TABLE_ROWS = 65536
COLD_TOL = (1e-5, 1e-4)
WARM_TOL = (1e-9, 1e-9)
NET_TOL = (1e-3, math.radians(0.5))
FINE_TOL = 1e-6  # warm 1e-9 runs also count answers within 1e-6 m / 1e-6 rad
LIMIT_SLACK = 1e-9
CLIK_ITERATIONS = 1000
FORMAT = "nik-bench-pose-ik/1"
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def tolerance(solver, mode):
    """The tolerances (m, rad) a run is judged at."""
    if solver == "nik-net":
        return NET_TOL
    if solver == "trac-ik@1e-5":
        return COLD_TOL
    return COLD_TOL if mode == "cold" else WARM_TOL


def tracik_epsilon(tol):
    return min(tol) / math.sqrt(3.0)


def robots_dir():
    for p in sys.path:
        d = os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots")
        if os.path.isdir(d):
            return d
    sys.exit("example-robot-data is not installed")


class Arm:
    def __init__(self, name):
        if name not in ARMS:
            sys.exit(f"unknown arm {name!r}; arms: {', '.join(ARMS)}")
        rel, tip = ARMS[name]
        self.name = name
        self.rel = rel
        self.urdf = os.path.join(robots_dir(), rel)
        self.tip = tip
        root = ET.parse(self.urdf).getroot()
        joints = {j.attrib["name"]: j for j in root.findall("joint")}
        by_child = {j.find("child").attrib["link"]: j for j in joints.values()}
        # The path from the root link to the tip, base first.
        path, link = [], tip
        while link in by_child:
            j = by_child[link]
            path.append(j)
            link = j.find("parent").attrib["link"]
        path.reverse()
        self.base = link
        self.path = path
        for j in path:
            if j.attrib["type"] not in ("fixed", "revolute", "continuous", "prismatic"):
                sys.exit(f"{name}: joint {j.attrib['name']} is {j.attrib['type']}")
        moving = [j for j in path if j.attrib["type"] != "fixed"]
        self.joint_names = [j.attrib["name"] for j in moving]
        self.continuous = np.array([j.attrib["type"] == "continuous" for j in moving])
        lo, hi = [], []
        for j in moving:
            lim = j.find("limit")
            if lim is not None and "lower" in lim.attrib and "upper" in lim.attrib:
                lo.append(float(lim.attrib["lower"]))
                hi.append(float(lim.attrib["upper"]))
            elif j.attrib["type"] == "continuous":
                lo.append(-math.pi)
                hi.append(math.pi)
            else:
                sys.exit(f"{name}: joint {j.attrib['name']} has no limits")
        # Where poses and starts are drawn, and the peers' bounds.
        self.lo, self.hi = np.array(lo), np.array(hi)
        # The judge's: a continuous joint has no limits.
        self.judge_lo = np.where(self.continuous, -np.inf, self.lo)
        self.judge_hi = np.where(self.continuous, np.inf, self.hi)
        self.n = len(self.joint_names)
        # The whole model (joints off the chain stay neutral). A revolute or
        # prismatic joint has one q; a continuous one two (cos, sin); each
        # has one velocity, so integrating a velocity is adding it to the
        # angle kept here.
        self.model = pin.buildModelFromUrdf(self.urdf)
        self.data = self.model.createData()
        self.fid = self.model.getFrameId(tip, pin.FrameType.BODY)
        assert self.fid < self.model.nframes, f"{name}: no frame {tip}"
        ids = [self.model.getJointId(n) for n in self.joint_names]
        for i, c in zip(ids, self.continuous):
            assert self.model.joints[i].nq == (2 if c else 1), (name, i)
            assert self.model.joints[i].nv == 1, (name, i)
        self.iq = [self.model.joints[i].idx_q for i in ids]
        self.iv = [self.model.joints[i].idx_v for i in ids]
        self.q0 = pin.neutral(self.model)
        self.trimmed_root = root

    def trimmed_urdf(self):
        """A URDF holding the chain alone (ikpy follows the first child)."""
        root = self.trimmed_root
        keep_links = {self.base} | {j.find("child").attrib["link"] for j in self.path}
        keep_joints = {j.attrib["name"] for j in self.path}
        for e in list(root):
            if e.tag == "link" and e.attrib["name"] not in keep_links:
                root.remove(e)
            elif e.tag == "joint" and e.attrib["name"] not in keep_joints:
                root.remove(e)
            elif e.tag not in ("link", "joint"):
                root.remove(e)
        path = os.path.join(tempfile.mkdtemp(prefix="nik-peers-"), f"{self.name}.urdf")
        ET.ElementTree(root).write(path)
        return path

    def full(self, q):
        f = self.q0.copy()
        for k, (i, c) in enumerate(zip(self.iq, self.continuous)):
            if c:
                f[i], f[i + 1] = math.cos(q[k]), math.sin(q[k])
            else:
                f[i] = q[k]
        return f

    def fk(self, q):
        pin.framesForwardKinematics(self.model, self.data, self.full(q))
        m = self.data.oMf[self.fid]
        return m.translation.copy(), m.rotation.copy()

    def errors(self, q, p_t, r_t):
        """Position error (m) and rotation angle (rad) of joints q."""
        p, r = self.fk(q)
        rel = r_t.T @ r
        s = 0.5 * np.linalg.norm([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
        c = 0.5 * (np.trace(rel) - 1.0)
        return float(np.linalg.norm(p - p_t)), float(np.arctan2(s, c))

    def inside(self, q):
        q = np.asarray(q)
        return bool(
            np.all(np.isfinite(q))
            and np.all(q >= self.judge_lo - LIMIT_SLACK)
            and np.all(q <= self.judge_hi + LIMIT_SLACK)
        )


# ---------------------------------------------------------------- poses


def draw_poses(arm, out, n, seed):
    rng = np.random.default_rng(seed)
    names = arm.joint_names
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            ["x", "y", "z", "qx", "qy", "qz", "qw"]
            + [f"warm_{j}" for j in names]
            + [f"cold_{j}" for j in names]
            + [f"answer_{j}" for j in names]
        )
        for _ in range(n):
            q = rng.uniform(arm.lo, arm.hi)
            warm = np.clip(q + rng.uniform(-0.1, 0.1, arm.n), arm.lo, arm.hi)
            cold = rng.uniform(arm.lo, arm.hi)
            p, r = arm.fk(q)
            quat = pin.Quaternion(r).coeffs()  # x, y, z, w
            w.writerow([repr(float(v)) for v in [*p, *quat, *warm, *cold, *q]])


def read_poses(arm, path):
    out = []
    with open(path) as f:
        for r in csv.DictReader(f):
            p = np.array([float(r[k]) for k in "xyz"])
            quat = [float(r[k]) for k in ("qx", "qy", "qz", "qw")]
            rot = pin.Quaternion(quat[3], quat[0], quat[1], quat[2]).normalized().toRotationMatrix()
            warm = np.array([float(r[f"warm_{j}"]) for j in arm.joint_names])
            cold = np.array([float(r[f"cold_{j}"]) for j in arm.joint_names])
            out.append((p, quat, rot, warm, cold))
    return out


# ---------------------------------------------------------------- peers


def tracik_solver(arm, eps, budget_s):
    import pytracik

    with open(arm.urdf) as f:
        text = f.read()
    s = pytracik.TRAC_IK(arm.base, arm.tip, text, budget_s, eps, pytracik.SolveType.Speed)
    assert pytracik.get_num_joints(s) == arm.n
    # pytracik's read-back of the limits is wrong: set them from the URDF.
    pytracik.set_joint_limits(s, list(arm.lo), list(arm.hi))

    def solve(p, quat, rot, seed):
        r = pytracik.ik(s, seed, p[0], p[1], p[2], quat[0], quat[1], quat[2], quat[3])
        if r[0] >= 0:
            return np.asarray(r[1:]), True, None
        return np.asarray(seed), False, None

    return solve


def ikpy_solver(arm, tol):
    import warnings

    import ikpy.chain

    warnings.filterwarnings("ignore")
    mask = [False] + [j.attrib["type"] != "fixed" for j in arm.path]
    chain = ikpy.chain.Chain.from_urdf_file(arm.trimmed_urdf(), base_elements=[arm.base], active_links_mask=mask)
    assert len(chain.links) == len(mask), (len(chain.links), len(mask))
    active = [i for i, m in enumerate(mask) if m]
    kwargs = {} if tol is None else {"tol": tol}

    def solve(p, quat, rot, seed):
        frame = np.eye(4)
        frame[:3, :3] = rot
        frame[:3, 3] = p
        init = np.zeros(len(mask))
        init[active] = seed
        q = chain.inverse_kinematics_frame(frame, initial_position=init, orientation_mode="all", **kwargs)
        return np.asarray(q)[active], None, None

    return solve


def clik_solver(arm, tol_m, tol_rad, it_max=CLIK_ITERATIONS, dt=1e-1, damp=1e-12):
    model, data, fid, iv = arm.model, arm.data, arm.fid, arm.iv
    eye6 = np.eye(6)

    def solve(p, quat, rot, seed):
        des = pin.SE3(rot, p)
        q = np.array(seed, dtype=float)
        for it in range(it_max):
            qf = arm.full(q)
            pin.framesForwardKinematics(model, data, qf)
            cur = data.oMf[fid]
            imd = cur.actInv(des)
            err = pin.log(imd).vector
            if np.linalg.norm(cur.translation - p) <= tol_m and np.linalg.norm(err[3:]) <= tol_rad:
                return q, True, it
            jac = pin.computeFrameJacobian(model, data, qf, fid)[:, iv]
            jac = -pin.Jlog6(imd.inverse()) @ jac
            v = -jac.T @ np.linalg.solve(jac @ jac.T + damp * eye6, err)
            q = np.clip(q + v * dt, arm.lo, arm.hi)
        return q, False, it_max

    return solve


def peer_runs(arm, budget_s, slow_n):
    """(solver, mode, make_solver, how many poses) of every peer run."""
    eps_cold, eps_warm = tracik_epsilon(COLD_TOL), tracik_epsilon(WARM_TOL)
    return [
        ("trac-ik", "cold", lambda: tracik_solver(arm, eps_cold, budget_s), None),
        ("trac-ik", "warm", lambda: tracik_solver(arm, eps_warm, budget_s), None),
        ("trac-ik@1e-5", "warm", lambda: tracik_solver(arm, eps_cold, budget_s), None),
        ("pinocchio-clik", "cold", lambda: clik_solver(arm, *COLD_TOL), slow_n),
        ("pinocchio-clik", "warm", lambda: clik_solver(arm, *WARM_TOL), slow_n),
        ("ikpy", "cold", lambda: ikpy_solver(arm, None), slow_n),
        ("ikpy", "warm", lambda: ikpy_solver(arm, 1e-12), slow_n),
    ]


def asked(solver, mode, budget_us):
    """What a solver was asked, in words (the results file keeps it)."""
    tol = tolerance(solver, mode)
    if solver.startswith("trac-ik"):
        return f"epsilon {tracik_epsilon(tol):.4g} per twist axis (= {min(tol):g}/sqrt(3)), timeout {budget_us:g} us, Speed"
    if solver == "ikpy":
        return "scipy defaults (ftol = xtol = gtol = 1e-8, relative)" if mode == "cold" else "tol 1e-12 (scipy ftol, xtol: relative)"
    if solver == "pinocchio-clik":
        return f"stops at {tol[0]:g} m / {tol[1]:g} rad (the judge's norms), <= {CLIK_ITERATIONS} iterations"
    if solver == "nik-net":
        return "the network alone (nik ik --solver net), judged at 1 mm / 0.5 deg"
    if solver == "nik-net+refine":
        return f"network, 8 refinement steps, PoseDls fallback, tolerances {tol[0]:g} m / {tol[1]:g} rad"
    return f"tolerances {tol[0]:g} m / {tol[1]:g} rad"


def write_answers_header(f, arm, meta):
    f.write("# " + json.dumps(meta) + "\n")
    f.write(",".join(["solver", "mode", "pose", "time_us", "claimed", "iterations"] + [f"q_{j}" for j in arm.joint_names]) + "\n")


def solve_peers(arm, poses_path, answers_path, slow_n, budget_us):
    poses = read_poses(arm, poses_path)
    meta = {"program": "pose_ik_peers.py solve", "budget_us": budget_us, "slow_n": slow_n}
    with open(answers_path, "w") as f:
        write_answers_header(f, arm, meta)
        for solver, mode, make, limit in peer_runs(arm, budget_us * 1e-6, slow_n):
            solve = make()
            for i, (p, quat, rot, warm, cold) in enumerate(poses[:limit]):
                start = warm if mode == "warm" else cold
                t0 = time.perf_counter_ns()
                q, claimed, iterations = solve(p, quat, rot, start)
                us = (time.perf_counter_ns() - t0) / 1e3
                cl = "" if claimed is None else str(int(claimed))
                it = "" if iterations is None else str(iterations)
                f.write(f"{solver},{mode},{i},{us:.3f},{cl},{it}," + ",".join(repr(float(v)) for v in q) + "\n")
            f.flush()


# ---------------------------------------------------------------- judge


def read_answers(arm, path):
    """(meta lines, rows) of an answers CSV."""
    metas, rows = [], []
    with open(path) as f:
        lines = [l for l in f if l.strip()]
    body = []
    for l in lines:
        if l.startswith("#"):
            metas.append(json.loads(l[1:]))
        else:
            body.append(l)
    reader = csv.DictReader(body)
    cols = [f"q_{j}" for j in arm.joint_names]
    missing = [c for c in cols if c not in reader.fieldnames]
    if missing:
        sys.exit(f"{path}: no column {missing[0]} (the chain's joints: {arm.joint_names})")
    for r in reader:
        rows.append(
            {
                "solver": r["solver"],
                "mode": r["mode"],
                "pose": int(r["pose"]),
                "time_us": float(r["time_us"]),
                "claimed": None if r["claimed"] == "" else bool(int(r["claimed"])),
                "iterations": None if r["iterations"] == "" else int(r["iterations"]),
                "q": np.array([float(r[c]) for c in cols]),
            }
        )
    return metas, rows


def verdicts(arm, poses, rows):
    """Per answer: the judge's numbers (one Pinocchio FK each)."""
    out = []
    for r in rows:
        p, _, rot, _, _ = poses[r["pose"]]
        em, er = arm.errors(r["q"], p, rot)
        out.append(dict(r, err_m=em, err_rad=er, inside=arm.inside(r["q"])))
    return out


def pct(sorted_times, p):
    n = len(sorted_times)
    return sorted_times[min(n * p // 100, n - 1)]


def summarize(judged, solver, mode, budget_us):
    """One run's (or pooled runs') aggregate of judged answers."""
    tol = tolerance(solver, mode)
    n = len(judged)
    ok = [j["inside"] and j["err_m"] <= tol[0] and j["err_rad"] <= tol[1] for j in judged]
    fast = [j["time_us"] <= budget_us for j in judged]
    times = sorted(j["time_us"] for j in judged)
    claims = [(j["claimed"], o) for j, o in zip(judged, ok) if j["claimed"] is not None]
    res = {
        "solver": solver,
        "mode": mode,
        "n": n,
        "tol_m": tol[0],
        "tol_rad": tol[1],
        "budget_us": budget_us,
        "solved_in_budget": sum(o and f for o, f in zip(ok, fast)),
        "solved_any_time": sum(ok),
        "over_budget": n - sum(fast),
        "median_us": round(pct(times, 50), 3),
        "p99_us": round(pct(times, 99), 3),
        "max_us": round(times[-1], 3),
        "claimed_n": len(claims),
        "claimed_disagree": sum(c != o for c, o in claims),
    }
    if solver.startswith("trac-ik"):
        res["epsilon"] = tracik_epsilon(tol)
    its = [j["iterations"] for j in judged if j["iterations"] is not None]
    if its:
        res["mean_iterations"] = round(sum(its) / len(its), 2)
    if tol == WARM_TOL:
        res["solved_in_budget_1e-6"] = sum(
            j["inside"] and j["err_m"] <= FINE_TOL and j["err_rad"] <= FINE_TOL and f for j, f in zip(judged, fast)
        )
    if solver == "nik-net":
        mm = [j["err_m"] * 1e3 for j in judged]
        deg = [math.degrees(j["err_rad"]) for j in judged]
        res.update(
            mean_mm=round(sum(mm) / n, 5),
            max_mm=round(max(mm), 5),
            mean_deg=round(sum(deg) / n, 5),
            max_deg=round(max(deg), 5),
        )
    return res


def judge_files(arm, poses_path, answer_paths, budget_us):
    """{(solver, mode): judged answers}, and the answer files' meta lines."""
    poses = read_poses(arm, poses_path)
    groups, metas = {}, []
    for path in answer_paths:
        m, rows = read_answers(arm, path)
        metas += m
        for j in verdicts(arm, poses, rows):
            groups.setdefault((j["solver"], j["mode"]), []).append(j)
    for meta in metas:
        for key, mode in (("cold_tol", "cold"), ("warm_tol", "warm")):
            if key in meta and tuple(meta[key]) != tolerance("nik", mode):
                sys.exit(f"{poses_path}: a nik example ran {mode} at {meta[key]}, the judge expects {tolerance('nik', mode)}")
    return groups, metas


# ---------------------------------------------------------------- sitting


def try_sh(cmd, strip=True):
    try:
        out = subprocess.run(cmd, check=True, text=True, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, cwd=REPO).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return out.strip() if strip else out


def machine():
    cpu, flags = None, set()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                key = key.strip()
                if key == "model name" and cpu is None:
                    cpu = value.strip()
                elif key == "flags" and not flags:
                    flags = set(value.split())
    except OSError:
        pass
    return {
        "cpu_model": cpu or platform.processor() or "unknown",
        "cpus": os.cpu_count(),
        "avx512f": "avx512f" in flags,
        "avx2": "avx2" in flags,
        "fma": "fma" in flags,
        "os": platform.platform(),
    }


def versions():
    from importlib import metadata

    out = {"python": platform.python_version(), "rustc": try_sh(["rustc", "--version"])}
    for dist in ("pytracik", "ikpy", "pin", "example-robot-data", "numpy", "scipy"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


def git_state():
    commit = try_sh(["git", "rev-parse", "HEAD"])
    status = try_sh(["git", "status", "--porcelain", "--untracked-files=no"], strip=False)
    dirty = None if status is None else [l[3:] for l in status.splitlines() if l.strip()]
    return {
        "git_commit": commit,
        "git_dirty": None if dirty is None else bool(dirty),
        "git_dirty_files": None if dirty is None else dirty[:40],
    }


def pick_seeds(args):
    text = args.seeds or os.environ.get("SEEDS", "")
    if text.strip():
        seeds = [int(s) for s in text.replace(" ", "").split(",") if s]
    else:
        seeds = []
        while len(seeds) < args.nseeds:
            s = secrets.randbits(31)
            if s != TUNING_SEED and s not in seeds:
                seeds.append(s)
    if TUNING_SEED in seeds:
        sys.exit(f"seed {TUNING_SEED} is the tuning seed (its poses tuned nik's cold start): not a benchmark seed")
    if len(set(seeds)) != len(seeds) or not seeds:
        sys.exit(f"seeds must be distinct and at least one: {seeds}")
    return seeds


def sitting(args):
    started = datetime.datetime.now(datetime.timezone.utc)
    load_start = os.getloadavg()
    stamp = started.strftime("%Y-%m-%dT%H-%M-%SZ")
    arms = [a for a in (args.arms or os.environ.get("ARMS", "") or ",".join(ARMS)).split(",") if a]
    seeds = pick_seeds(args)
    models = args.models if args.models is not None else os.environ.get("MODELS", "")
    out = args.out or os.path.join(REPO, "docs", "bench", "pose-ik", f"{stamp}.json")
    work = args.work or os.path.join(REPO, "target", "bench-pose-ik", stamp)
    os.makedirs(work, exist_ok=True)
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    bindir = args.bin or os.path.join(REPO, "target", "release", "examples")
    pose_csv = os.path.join(bindir, "pose_csv")
    pose_model_csv = os.path.join(bindir, "pose_model_csv")
    pin_cmd = ["taskset", "-c", "0"]
    me = [sys.executable, os.path.abspath(__file__)]
    budget_us = args.budget_ms * 1e3
    print(f"sitting {stamp}: arms {','.join(arms)}, seeds {','.join(map(str, seeds))}, "
          f"{args.n} poses per seed ({args.slow_n} for CLIK and ikpy), budget {args.budget_ms:g} ms; work {work}",
          file=sys.stderr, flush=True)

    runs, pooled, arm_info, no_model, disagree, kernels_used = [], [], {}, [], [], set()
    for name in arms:
        arm = Arm(name)
        model = os.path.join(models, f"{name}.nikm") if models else None
        has_model = bool(model and os.path.isfile(model))
        if not has_model:
            no_model.append(name)
        arm_info[name] = {
            "urdf": arm.rel,
            "tip": arm.tip,
            "base": arm.base,
            "joints": arm.n,
            "continuous_joints": [j for j, c in zip(arm.joint_names, arm.continuous) if c],
            "model": os.path.basename(model) if has_model else None,
        }
        by_arm = {}
        # nik's learned cold start on every arm: the model's table, or, for
        # an arm without a model, a table grown once for the whole sitting
        # (pose_model_csv --grow: the table `nik train --cold-start` learns
        # with the default seed).
        t0 = time.time()
        poses = {seed: os.path.join(work, f"{name}-{seed}.csv") for seed in seeds}
        files = {seed: [os.path.join(work, f"{name}-{seed}-{w}.answers.csv") for w in ("nik", "nik-model", "peers")]
                 for seed in seeds}
        for seed in seeds:
            draw_poses(arm, poses[seed], args.n, seed)
        if has_model:
            source = [model]
        else:
            # Grown on every core (not timed), then loaded by the pinned run.
            table = os.path.join(work, f"{name}-cold-table.f64")
            grown = subprocess.run([pose_model_csv, arm.urdf, arm.tip, "--grow", str(COLD_TABLE_ROWS), table],
                                   check=True, stdout=subprocess.PIPE, text=True).stdout
            arm_info[name]["grown_cold_table"] = json.loads(grown.strip().splitlines()[-1])
            source = ["--table", table]
        pairs = [p for seed in seeds for p in (poses[seed], files[seed][1])]
        subprocess.run(pin_cmd + [pose_model_csv, arm.urdf, arm.tip] + source + pairs, check=True)
        print(f"  {name}: nik's learned solvers in {time.time() - t0:.1f} s", file=sys.stderr, flush=True)
        for seed in seeds:
            t0 = time.time()
            subprocess.run(pin_cmd + [pose_csv, arm.urdf, arm.tip, poses[seed], files[seed][0]], check=True)
            subprocess.run(
                pin_cmd + me + ["solve", name, poses[seed], files[seed][2], "--slow-n", str(args.slow_n),
                                "--budget-ms", str(args.budget_ms)],
                check=True,
            )
            groups, metas = judge_files(arm, poses[seed], files[seed], budget_us)
            extra = {}
            for m in metas:
                if m.get("program") == "pose_model_csv":
                    extra = {k: m[k] for k in ("table_rows", "table_share", "table_source", "refine", "kernel") if k in m}
                    if not str(m.get("kernel", "none")).startswith("none"):
                        kernels_used.add(m["kernel"])
            for (solver, mode), judged in groups.items():
                r = {"arm": name, "seed": seed, **summarize(judged, solver, mode, budget_us)}
                if solver == "nik-cold" and "table_share" in extra:
                    r["table_share"] = extra["table_share"]
                    r["table_rows"] = extra["table_rows"]
                    r["table_source"] = extra.get("table_source")
                if solver.startswith("nik-net") and "kernel" in extra:
                    r["kernel"] = extra["kernel"]
                runs.append(r)
                by_arm.setdefault((solver, mode), []).append((r, judged))
                if solver.startswith("nik-") and r["claimed_disagree"]:
                    disagree.append(f"{name} seed {seed} {solver} {mode}: {r['claimed_disagree']}")
            print(f"  {name} seed {seed}: {time.time() - t0:.1f} s", file=sys.stderr, flush=True)
        for (solver, mode), parts in by_arm.items():
            judged = [j for _, js in parts for j in js]
            p = {"arm": name, **summarize(judged, solver, mode, budget_us)}
            rates = [r["solved_in_budget"] / r["n"] for r, _ in parts]
            p["seeds"] = len(parts)
            p["seed_rate_min"] = round(min(rates), 6)
            p["seed_rate_max"] = round(max(rates), 6)
            if solver == "nik-cold" and all("table_share" in r for r, _ in parts):
                p["table_share"] = round(sum(r["table_share"] * r["n"] for r, _ in parts) / p["n"], 6)
                p["table_rows"] = parts[0][0]["table_rows"]
                p["table_source"] = parts[0][0].get("table_source")
            if solver.startswith("nik-net") and parts[0][0].get("kernel"):
                p["kernel"] = parts[0][0]["kernel"]
            pooled.append(p)

    finished = datetime.datetime.now(datetime.timezone.utc)
    # The command as typed: the variables that steer a sitting, the script
    # (bench-pose-ik.sh passes itself as --script, its folder as --bin) and
    # the arguments given to it.
    given, skip = [], False
    for a in sys.argv[2:]:
        if skip:
            skip = False
        elif a in ("--script", "--bin") and not given:
            skip = True
        else:
            given.append(a)
    env = {k: os.environ[k] for k in ("MODELS", "SEEDS", "ARMS", "NIK_KERNEL", "PEERS_PY") if os.environ.get(k)}
    script = args.script or shlex.join([sys.executable, os.path.relpath(__file__, REPO), "sitting"])
    command = " ".join([f"{k}={shlex.quote(v)}" for k, v in env.items()] + [script] + [shlex.quote(a) for a in given])
    rerun_env = f"MODELS={shlex.quote(models)} " if models else ""
    rerun = (f"{rerun_env}scripts/bench-pose-ik.sh --n {args.n} --slow-n {args.slow_n} "
             f"--budget-ms {args.budget_ms:g} --arms {','.join(arms)} --seeds {','.join(map(str, seeds))}")
    result = {
        "format": FORMAT,
        "sitting": {
            "started_utc": started.isoformat(timespec="seconds"),
            "finished_utc": finished.isoformat(timespec="seconds"),
            "command": command,
            "env": env,
            "rerun": rerun,
            **git_state(),
            "seeds": seeds,
            "tuning_seed": TUNING_SEED,
            "seeds_from": "given" if (args.seeds or os.environ.get("SEEDS", "").strip()) else "secrets.randbits(31)",
            "n_per_seed": args.n,
            "slow_n_per_seed": args.slow_n,
            "slow_solvers": ["pinocchio-clik", "ikpy"],
            "budget_us": budget_us,
            "pinned": "taskset -c 0",
            "judge": f"Pinocchio {pin.__version__} FK: position error <= tol_m, rotation angle <= tol_rad, "
                     f"joints inside the URDF limits (slack {LIMIT_SLACK:g}; continuous joints unbounded); "
                     f"a solve over budget_us is a miss in 'solved', not in 'solved_any_time'",
            "tolerances": {"cold": list(COLD_TOL), "warm": list(WARM_TOL), "nik-net": list(NET_TOL),
                           "trac-ik@1e-5": list(COLD_TOL), "fine": FINE_TOL},
            "models_dir": models or None,
            "arms_without_model": no_model,
        },
        "machine": {
            **machine(),
            "loadavg_start": [round(x, 2) for x in load_start],
            "loadavg_end": [round(x, 2) for x in os.getloadavg()],
            "nik_kernels": {
                "pose_csv": "f64 scalar",
                "pose_model_csv": ", ".join(sorted(k for k in kernels_used if k)) or "not run (no pose network)",
            },
            "nik_kernel_env": os.environ.get("NIK_KERNEL"),
        },
        "versions": versions(),
        "arms": arm_info,
        "skipped_arms": {},
        "asked": {f"{r['solver']} {r['mode']}": asked(r["solver"], r["mode"], budget_us) for r in pooled},
        "pooled": pooled,
        "runs": runs,
    }
    # One JSON object per line in the lists: small, and diffs read well.
    text = json.dumps({k: v for k, v in result.items() if k not in ("pooled", "runs")}, indent=1)[:-2]
    for key in ("pooled", "runs"):
        text += f',\n "{key}": [\n' + ",\n".join("  " + json.dumps(r, separators=(",", ":")) for r in result[key]) + "\n ]"
    text += "\n}\n"
    json.loads(text)
    with open(out, "w") as f:
        f.write(text)
    print(f"wrote {out} ({len(text) // 1024} KiB), {finished - started} after the start", file=sys.stderr)
    if disagree:
        print("nik's converged flag disagrees with Pinocchio's verdict:\n  " + "\n  ".join(disagree), file=sys.stderr)
        sys.exit(1)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    cmd, rest = sys.argv[1], sys.argv[2:]
    if cmd == "arms":
        print("\n".join(ARMS))
    elif cmd == "urdf":
        arm = Arm(rest[0])
        print(arm.urdf, arm.tip)
    elif cmd == "poses":
        arm = Arm(rest[0])
        draw_poses(arm, rest[1], int(rest[2]), int(rest[3]))
    elif cmd == "solve":
        ap = argparse.ArgumentParser(prog="pose_ik_peers.py solve")
        ap.add_argument("arm")
        ap.add_argument("poses")
        ap.add_argument("answers")
        ap.add_argument("--slow-n", type=int, default=100)
        ap.add_argument("--budget-ms", type=float, default=5.0)
        a = ap.parse_args(rest)
        solve_peers(Arm(a.arm), a.poses, a.answers, a.slow_n, a.budget_ms * 1e3)
    elif cmd == "judge":
        ap = argparse.ArgumentParser(prog="pose_ik_peers.py judge")
        ap.add_argument("arm")
        ap.add_argument("poses")
        ap.add_argument("answers", nargs="+")
        ap.add_argument("--budget-ms", type=float, default=5.0)
        a = ap.parse_args(rest)
        arm = Arm(a.arm)
        groups, _ = judge_files(arm, a.poses, a.answers, a.budget_ms * 1e3)
        for (solver, mode), judged in groups.items():
            print(json.dumps({"arm": arm.name, **summarize(judged, solver, mode, a.budget_ms * 1e3)}))
    elif cmd == "sitting":
        ap = argparse.ArgumentParser(prog="pose_ik_peers.py sitting")
        ap.add_argument("--out", help="results file (default docs/bench/pose-ik/<UTC start>.json)")
        ap.add_argument("--n", type=int, default=500, help="poses per seed and arm")
        ap.add_argument("--slow-n", type=int, default=100, help="of which CLIK and ikpy solve the first M")
        ap.add_argument("--seeds", help="comma-separated seeds (else $SEEDS, else fresh ones)")
        ap.add_argument("--nseeds", type=int, default=3, help="how many fresh seeds")
        ap.add_argument("--arms", help=f"comma-separated (else $ARMS, else all: {','.join(ARMS)})")
        ap.add_argument("--models", help="folder of ARM.nikm (else $MODELS)")
        ap.add_argument("--budget-ms", type=float, default=5.0)
        ap.add_argument("--work", help="folder for the poses and answers (default target/bench-pose-ik/<stamp>)")
        ap.add_argument("--bin", help="folder of nik's examples pose_csv, pose_model_csv")
        ap.add_argument("--script", help="the script that runs this, as typed (recorded in the command)")
        sitting(ap.parse_args(rest))
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
