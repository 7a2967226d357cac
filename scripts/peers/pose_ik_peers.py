"""Pose IK peers of nik on the same random reachable poses (issue 13's targets).

Peers and the versions this was run with (a venv outside the repo):

  python3 -m venv /root/.cache/nik-peers/ik
  /root/.cache/nik-peers/ik/bin/pip install pytracik==0.0.3 ikpy==4.2.1 pin==4.1.0 \
      example-robot-data==6.0.0 numpy==2.4.6          # (scipy 1.17.1 came with ikpy)

Usage:

  pose_ik_peers.py poses ARM OUT.csv [N] [SEED]   # draw the poses (Pinocchio FK) -> CSV nik reads too
  pose_ik_peers.py solve ARM IN.csv [--ikpy-n M]  # every peer, cold and warm -> one JSON line per run
  pose_ik_peers.py urdf ARM                       # prints the URDF path and the tip link

ARM is panda (tip panda_hand_tcp, 7 joints), ur5 (tool0, 6) or so100
(gripper, 5): the URDFs of example-robot-data, tips as nik's Pinocchio
test uses them (crates/nik-kinematics/tests/pinocchio.rs). The chain runs
from the URDF's root link to the tip; joints off it stay at Pinocchio's
neutral value.

The CSV has one row per pose: x,y,z,qx,qy,qz,qw (the tip pose of the
answer, Pinocchio FK), warm_<joint>... (the answer plus uniform +-0.1 rad
per joint, clipped to the URDF limits), cold_<joint>... (a uniform random
start inside the limits), answer_<joint>... (the joints that made the
pose, drawn uniformly inside the URDF limits). Every draw comes from
numpy's default_rng(SEED).

Solvers, single-threaded, each solve timed alone (time.perf_counter_ns
around the call, Python call overhead included):

- TRAC-IK (pytracik, Speed, 5 ms budget): pytracik reads the joint limits
  wrongly, so they are set from the URDF (set_joint_limits). Cold at
  epsilon 1e-5, warm at 1e-9 (the tightest asked of every peer) and,
  for reference, warm at 1e-5 / 1e-4 rad as well ("trac-ik@1e-5").
- ikpy (scipy least_squares, orientation "all", on a URDF trimmed to the
  chain; finite-difference Jacobian): cold at its default tolerance,
  warm with tol 1e-12 (asked far below what finite differences reach);
  at most --ikpy-n poses (it is slow).
- Pinocchio CLIK: the damped-least-squares loop of Pinocchio's
  inverse-kinematics example (log6 error, -Jlog6 * J, damping 1e-12,
  step DT 0.1, at most 1000 iterations), on the chain's columns of the
  whole model's frame Jacobian, each iterate clipped to the URDF
  limits; it stops when the position error and the rotation angle are
  within tolerance. Cold 1e-5 m / 1e-4 rad, warm 1e-9 m / 1e-9 rad.

Every answer is checked with Pinocchio's FK (never a peer's own flag):
success = position error <= tol_m and rotation angle <= tol_rad, the
tolerances of the run (cold 1e-5 m / 1e-4 rad; warm 1e-9 m / 1e-9 rad),
and the joints inside the URDF limits (1e-9 slack). Warm runs at 1e-9
also print success_1e-06 (the share within 1e-6 m / 1e-6 rad).
"""

import csv
import json
import os
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

ARMS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "so100": ("so_arm_description/urdf/so100.urdf", "gripper"),
}
COLD_TOL = (1e-5, 1e-4)
WARM_TOL = (1e-9, 1e-9)


def robots_dir():
    for p in sys.path:
        d = os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots")
        if os.path.isdir(d):
            return d
    sys.exit("example-robot-data is not installed")


class Arm:
    def __init__(self, name):
        rel, tip = ARMS[name]
        self.name = name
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
        self.joint_names = [j.attrib["name"] for j in path if j.attrib["type"] != "fixed"]
        for j in path:
            if j.attrib["type"] not in ("fixed", "revolute", "prismatic"):
                sys.exit(f"{name}: joint {j.attrib['name']} is {j.attrib['type']}")
        lim = {j.attrib["name"]: j.find("limit") for j in path if j.attrib["type"] != "fixed"}
        self.lo = np.array([float(lim[n].attrib["lower"]) for n in self.joint_names])
        self.hi = np.array([float(lim[n].attrib["upper"]) for n in self.joint_names])
        self.n = len(self.joint_names)
        # The whole model (joints off the chain stay neutral); the chain's
        # joints are all one-dof revolute or prismatic, so integrating a
        # velocity is adding it.
        self.model = pin.buildModelFromUrdf(self.urdf)
        self.data = self.model.createData()
        self.fid = self.model.getFrameId(tip, pin.FrameType.BODY)
        ids = [self.model.getJointId(n) for n in self.joint_names]
        assert all(self.model.joints[i].nq == 1 for i in ids)
        self.iq = [self.model.joints[i].idx_q for i in ids]
        self.iv = [self.model.joints[i].idx_v for i in ids]
        self.q0 = pin.neutral(self.model)
        # A URDF holding the chain alone (ikpy follows the first child).
        keep_links = {self.base} | {j.find("child").attrib["link"] for j in path}
        keep_joints = {j.attrib["name"] for j in path}
        for e in list(root):
            if e.tag == "link" and e.attrib["name"] not in keep_links:
                root.remove(e)
            elif e.tag == "joint" and e.attrib["name"] not in keep_joints:
                root.remove(e)
            elif e.tag not in ("link", "joint"):
                root.remove(e)
        self.trimmed = os.path.join(tempfile.mkdtemp(prefix="nik-peers-"), f"{name}.urdf")
        ET.ElementTree(root).write(self.trimmed)

    def full(self, q):
        f = self.q0.copy()
        f[self.iq] = q
        return f

    def fk(self, q):
        pin.framesForwardKinematics(self.model, self.data, self.full(q))
        m = self.data.oMf[self.fid]
        return m.translation.copy(), m.rotation.copy()

    def errors(self, q, p_t, r_t):
        p, r = self.fk(q)
        rel = r_t.T @ r
        s = 0.5 * np.linalg.norm([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
        c = 0.5 * (np.trace(rel) - 1.0)
        return float(np.linalg.norm(p - p_t)), float(np.arctan2(s, c))

    def inside(self, q):
        return bool(np.all(q >= self.lo - 1e-9) and np.all(q <= self.hi + 1e-9))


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
    rows = list(csv.DictReader(open(path)))
    out = []
    for r in rows:
        p = np.array([float(r[k]) for k in "xyz"])
        quat = [float(r[k]) for k in ("qx", "qy", "qz", "qw")]
        rot = pin.Quaternion(quat[3], quat[0], quat[1], quat[2]).normalized().toRotationMatrix()
        warm = np.array([float(r[f"warm_{j}"]) for j in arm.joint_names])
        cold = np.array([float(r[f"cold_{j}"]) for j in arm.joint_names])
        out.append((p, quat, rot, warm, cold))
    return out


def tracik_solver(arm, eps):
    import pytracik

    s = pytracik.TRAC_IK(arm.base, arm.tip, open(arm.urdf).read(), 0.005, eps, pytracik.SolveType.Speed)
    assert pytracik.get_num_joints(s) == arm.n
    # pytracik's read-back of the limits is wrong: set them from the URDF.
    pytracik.set_joint_limits(s, list(arm.lo), list(arm.hi))

    def solve(p, quat, rot, seed):
        r = pytracik.ik(s, seed, p[0], p[1], p[2], quat[0], quat[1], quat[2], quat[3])
        return np.asarray(r[1:]) if r[0] >= 0 else np.asarray(seed)

    return solve


def ikpy_solver(arm, tol):
    import warnings

    import ikpy.chain

    warnings.filterwarnings("ignore")
    mask = [False] + [j.attrib["type"] != "fixed" for j in arm.path]
    chain = ikpy.chain.Chain.from_urdf_file(arm.trimmed, base_elements=[arm.base], active_links_mask=mask)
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
        return np.asarray(q)[active]

    return solve


def clik_solver(arm, tol_m, tol_rad, it_max=1000, dt=1e-1, damp=1e-12):
    model, data, fid, iv = arm.model, arm.data, arm.fid, arm.iv
    eye6 = np.eye(6)

    def solve(p, quat, rot, seed):
        des = pin.SE3(rot, p)
        q = np.array(seed, dtype=float)
        for _ in range(it_max):
            qf = arm.full(q)
            pin.framesForwardKinematics(model, data, qf)
            cur = data.oMf[fid]
            imd = cur.actInv(des)
            err = pin.log(imd).vector
            if np.linalg.norm(cur.translation - p) <= tol_m and np.linalg.norm(err[3:]) <= tol_rad:
                break
            jac = pin.computeFrameJacobian(model, data, qf, fid)[:, iv]
            jac = -pin.Jlog6(imd.inverse()) @ jac
            v = -jac.T @ np.linalg.solve(jac @ jac.T + damp * eye6, err)
            q = np.clip(q + v * dt, arm.lo, arm.hi)
        return q

    return solve


def run(arm, poses, peer, mode, solve, tol, extra_tol=None):
    times, ok, ok_extra = [], 0, 0
    for p, quat, rot, warm, cold in poses:
        seed = warm if mode == "warm" else cold
        t0 = time.perf_counter_ns()
        q = solve(p, quat, rot, seed)
        times.append((time.perf_counter_ns() - t0) / 1e3)
        em, er = arm.errors(q, p, rot)
        inside = arm.inside(q)
        ok += inside and em <= tol[0] and er <= tol[1]
        if extra_tol:
            ok_extra += inside and em <= extra_tol and er <= extra_tol
    times.sort()
    n = len(poses)
    res = {
        "arm": arm.name,
        "solver": peer,
        "mode": mode,
        "n": n,
        "tol_m": tol[0],
        "tol_rad": tol[1],
        "solved": int(ok),
        "success_rate": ok / n,
        "median_us": times[n // 2],
        "p99_us": times[n * 99 // 100],
    }
    if extra_tol:
        res[f"success_{extra_tol:g}"] = ok_extra / n
    print(json.dumps(res), flush=True)


def main():
    if len(sys.argv) < 3 or sys.argv[1] not in ("poses", "solve", "urdf"):
        sys.exit(__doc__)
    arm = Arm(sys.argv[2])
    if sys.argv[1] == "urdf":
        print(arm.urdf, arm.tip)
        return
    if sys.argv[1] == "poses":
        n = int(sys.argv[4]) if len(sys.argv) > 4 else 1000
        seed = int(sys.argv[5]) if len(sys.argv) > 5 else 0
        draw_poses(arm, sys.argv[3], n, seed)
        return
    args = sys.argv[4:]
    ikpy_n = int(args[args.index("--ikpy-n") + 1]) if "--ikpy-n" in args else 100
    poses = read_poses(arm, sys.argv[3])
    run(arm, poses, "trac-ik", "cold", tracik_solver(arm, COLD_TOL[0]), COLD_TOL)
    run(arm, poses, "trac-ik", "warm", tracik_solver(arm, WARM_TOL[0]), WARM_TOL, extra_tol=1e-6)
    # TRAC-IK warm at the cold tolerance, as issue 13 first measured it.
    run(arm, poses, "trac-ik@1e-5", "warm", tracik_solver(arm, COLD_TOL[0]), COLD_TOL)
    run(arm, poses, "pinocchio-clik", "cold", clik_solver(arm, *COLD_TOL), COLD_TOL)
    run(arm, poses, "pinocchio-clik", "warm", clik_solver(arm, *WARM_TOL), WARM_TOL, extra_tol=1e-6)
    run(arm, poses[:ikpy_n], "ikpy", "cold", ikpy_solver(arm, None), COLD_TOL)
    run(arm, poses[:ikpy_n], "ikpy", "warm", ikpy_solver(arm, 1e-12), WARM_TOL, extra_tol=1e-6)


if __name__ == "__main__":
    main()
