#!/usr/bin/env python3
"""Independent DDS peer for nik's ROS 2 node (Eclipse Cyclone DDS, Python binding).

Runs one interop scenario against `nik ros2 ...`: starts the nik processes itself, talks to
them over DDS exactly as a ROS 2 node would (same DDS topic and type names, same CDR),
checks every message against independent oracles (the sim arm's closed-form FK from
SPEC 1.1, the star path from SPEC 4), stops the processes and prints one PASS/FAIL line.

    python3 ros2_peer.py SCENARIO --nik PATH/nik --model M.nikm --workdir DIR

Scenarios: selftest, fields, safety, qos, loop, action, action-cyclone, flood (see
SCENARIOS below and README.md). Exit status 0 only on success, 1 on a failed check, 2 on a
setup error (not in a network namespace, missing nik subcommand, overall timeout), 3 when
a Python module is missing (numpy, cyclonedds) -- a caller may skip on 3.

THE NETWORK RULE: every DDS participant must live in a private network namespace with
only loopback. This script refuses to run unless `lo` is the only interface it can see;
use run_in_netns.sh, which creates the namespace. It always points Cyclone at the
loopback-only config beside it (cyclone_lo.xml) and passes --loopback-only to nik.
"""

import argparse
import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # no __pycache__ in the source tree


# --------------------------------------------------------------------------------------
# Network-namespace guard. Runs before cyclonedds is imported, so no participant can
# exist before the check has passed.
# --------------------------------------------------------------------------------------


def visible_interfaces():
    """Interfaces of *this process's* network namespace (/proc/self/net/dev is per netns,
    unlike /sys/class/net, which shows the namespace that mounted sysfs)."""
    names = []
    with open("/proc/self/net/dev") as f:
        for line in f.readlines()[2:]:
            if ":" in line:
                names.append(line.split(":", 1)[0].strip())
    return sorted(names)


def ip_link_names():
    try:
        out = subprocess.run(["ip", "-o", "link"], capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if out.returncode != 0:
        return None
    names = []
    for line in out.stdout.splitlines():
        parts = line.split(":")
        if len(parts) >= 2:
            names.append(parts[1].strip().split("@")[0])
    return sorted(names)


def ensure_lo_up():
    """Bring lo up with SIOCSIFFLAGS (no dependency on iproute2)."""
    import fcntl
    import socket
    import struct

    SIOCGIFFLAGS, SIOCSIFFLAGS, IFF_UP = 0x8913, 0x8914, 0x1
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        ifr = struct.pack("16sH22x", b"lo", 0)
        flags = struct.unpack("16sH22x", fcntl.ioctl(s, SIOCGIFFLAGS, ifr))[1]
        if not flags & IFF_UP:
            fcntl.ioctl(s, SIOCSIFFLAGS, struct.pack("16sH22x", b"lo", flags | IFF_UP))
            flags = struct.unpack("16sH22x", fcntl.ioctl(s, SIOCGIFFLAGS, ifr))[1]
        return bool(flags & IFF_UP)
    finally:
        s.close()


def netns_guard():
    ifaces = visible_interfaces()
    if ifaces != ["lo"]:
        die_setup(
            f"refusing to run: this process sees network interfaces {ifaces}, not only 'lo'. "
            "Run me inside a fresh network namespace (run_in_netns.sh does that)."
        )
    via_ip = ip_link_names()
    if via_ip is not None and via_ip != ["lo"]:
        die_setup(f"refusing to run: `ip -o link` shows {via_ip}, not only 'lo'")
    try:
        up = ensure_lo_up()
    except OSError as e:
        die_setup(f"cannot bring lo up in the namespace: {e}")
    if not up:
        die_setup("lo is down in the namespace and could not be brought up")
    cfg = os.path.join(HERE, "cyclone_lo.xml")
    if not os.path.isfile(cfg):
        die_setup(f"missing Cyclone config {cfg}")
    # Always ours, whatever the caller set: loopback only, no multicast.
    os.environ["CYCLONEDDS_URI"] = "file://" + cfg


def set_pdeathsig(sig):
    """Linux: deliver `sig` to this process when its parent dies, so that nothing outlives
    the run even if the shell above is killed (PR_SET_PDEATHSIG = 1)."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(sig), 0, 0, 0)
    except (OSError, AttributeError):
        pass


def die_setup(msg):
    print(f"SETUP-ERROR {msg}", flush=True)
    sys.exit(2)


# --------------------------------------------------------------------------------------
# The sim arm (SPEC 1.1): the independent oracle.
# --------------------------------------------------------------------------------------

try:
    import numpy as np
except ImportError:
    print("SETUP-ERROR missing Python module numpy (pip install numpy cyclonedds==11.0.1)", flush=True)
    sys.exit(3)

L1, L2 = 0.25, 0.20
SIM_NAMES = ["joint1", "joint2", "joint3"]
SIM_LIMITS = np.radians([[-90.0, 90.0], [0.0, 180.0], [20.0, 170.0]])
SIM_HOME = np.array([0.0, math.pi / 2, math.pi / 2])
# SPEC 1.3 DH table of sim: (a, alpha, d, offset, sign) and the base rotation rows.
SIM_DH = [(0.0, math.pi / 2, 0.0, 0.0, 1), (0.25, 0.0, 0.0, math.pi / 2, 1), (0.20, 0.0, 0.0, math.pi, -1)]
SIM_BASE = np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], dtype=float)


def fk(q):
    """SPEC 1.1 closed form, q2_off = q3_off = 0."""
    q1, q2, q3 = float(q[0]), float(q[1]), float(q[2])
    a = q2
    b = q2 + math.pi - q3
    x = L1 * math.cos(a) + L2 * math.cos(b)
    r = L1 * math.sin(a) + L2 * math.sin(b)
    return np.array([x, r * math.cos(q1), r * math.sin(q1)])


def fk_dh(q):
    """SPEC 1.3 standard DH chain (T_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)) behind the base rotation."""
    T = np.eye(4)
    T[:3, :3] = SIM_BASE
    for qi, (a, alpha, d, off, sign) in zip(q, SIM_DH):
        th = sign * qi + off
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(alpha), math.sin(alpha)
        A = np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])
        T = T @ A
    return T[:3, 3].copy()


def ik_nearest(p, ref):
    """Closed-form IK of the sim arm (used only to choose states near a target), nearest to ref."""
    x, y, z = p
    sols = []
    for flip in (False, True):
        r = math.hypot(y, z) * (-1 if flip else 1)
        q1 = math.atan2(z, y) + (math.pi if flip else 0.0)
        q1 = math.atan2(math.sin(q1), math.cos(q1))
        d2 = x * x + r * r
        c = (L1 * L1 + L2 * L2 - d2) / (2 * L1 * L2)  # cos q3
        if abs(c) > 1:
            continue
        q3 = math.acos(c)
        phi = math.pi - q3
        # q2 lies in [0, pi]: take the angle mod 2 pi, not atan2's (-pi, pi].
        q2 = (math.atan2(r, x) - math.atan2(L2 * math.sin(phi), L1 + L2 * math.cos(phi))) % (2 * math.pi)
        q = np.array([q1, q2, q3])
        if within_limits(q, 0.0) and np.linalg.norm(fk(q) - p) < 1e-9:
            sols.append(q)
    if not sols:
        return None
    return min(sols, key=lambda q: np.linalg.norm(q - ref))


def within_limits(q, margin=0.0, tol=1e-9):
    q = np.asarray(q, dtype=float)
    return bool(np.all(q >= SIM_LIMITS[:, 0] + margin - tol) and np.all(q <= SIM_LIMITS[:, 1] - margin + tol))


def random_joints(rng, margin):
    lo, hi = SIM_LIMITS[:, 0] + margin, SIM_LIMITS[:, 1] - margin
    return lo + (hi - lo) * rng.random(3)


def star_path(n=400):
    """SPEC 4, sim star: c = (0.02, 0.26, 0.02), outer 0.10, inner 0.382*outer, plane (ex, ez),
    ten vertices at pi/2 + j pi/5, closed, sampled uniformly by arc length from vertex 0."""
    c = np.array([0.02, 0.26, 0.02])
    u, v = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    R, r = 0.10, 0.382 * 0.10
    verts = []
    for j in range(10):
        th = math.pi / 2 + j * math.pi / 5
        rad = R if j % 2 == 0 else r
        verts.append(c + rad * (math.cos(th) * u + math.sin(th) * v))
    verts.append(verts[0])
    verts = np.array(verts)
    seg = np.linalg.norm(np.diff(verts, axis=0), axis=1)
    cum = np.concatenate([[0], np.cumsum(seg)])
    total = cum[-1]
    pts = []
    for k in range(n):
        s = total * k / n
        i = min(np.searchsorted(cum, s, side="right") - 1, 9)
        t = (s - cum[i]) / seg[i]
        pts.append(verts[i] + t * (verts[i + 1] - verts[i]))
    return np.array(pts)


# --------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------


class Report:
    def __init__(self, scenario):
        self.scenario = scenario
        self.failures = []
        self.passes = 0
        self.figures = []

    def check(self, name, ok, detail=""):
        tag = "ok  " if ok else "FAIL"
        print(f"  [{tag}] {name}" + (f" -- {detail}" if detail else ""), flush=True)
        if ok:
            self.passes += 1
        else:
            self.failures.append(name)
        return ok

    def figure(self, text):
        print(f"  [fig ] {text}", flush=True)
        self.figures.append(text)

    def info(self, text):
        print(f"  [info] {text}", flush=True)


# --------------------------------------------------------------------------------------
# nik processes
# --------------------------------------------------------------------------------------

PROCS = []


class NikProc:
    def __init__(self, name, argv, workdir):
        self.name = name
        self.argv = argv
        self.log_path = os.path.join(workdir, f"{name}.log")
        self.log = open(self.log_path, "wb")
        print(f"  [run ] {name}: {' '.join(argv)}  (log {self.log_path})", flush=True)
        # Own session: a ^C at the terminal does not reach nik; we signal it ourselves.
        self.p = subprocess.Popen(
            argv,
            stdout=self.log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
            preexec_fn=lambda: set_pdeathsig(signal.SIGKILL),  # dies with the driver
        )
        self.t0 = time.monotonic()
        self.stopped_rc = None
        PROCS.append(self)
        # run_in_netns.sh kills these if the driver itself dies without stopping them.
        pidfile = os.environ.get("PEER_PIDFILE")
        if pidfile:
            with open(pidfile, "a") as f:
                f.write(f"{self.p.pid}\n")

    @property
    def pid(self):
        return self.p.pid

    def alive(self):
        return self.p.poll() is None

    def rss_kib(self):
        try:
            with open(f"/proc/{self.p.pid}/status") as f:
                for line in f:
                    if line.startswith("VmRSS:"):
                        return int(line.split()[1])
        except OSError:
            return None
        return None

    def wait(self, timeout):
        try:
            return self.p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self):
        """SIGINT, then SIGKILL (whole process group) after 3 s. Returns (rc, how)."""
        if self.stopped_rc is not None:
            return self.stopped_rc
        how = "exited by itself"
        if self.p.poll() is None:
            how = "SIGINT"
            try:
                os.kill(self.p.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
            if self.wait(3.0) is None:
                how = "SIGKILL after SIGINT was ignored for 3 s"
                try:
                    os.killpg(self.p.pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    pass
                self.wait(3.0)
        # Leftovers in its group (it should have none).
        try:
            os.killpg(self.p.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self.log.close()
        self.stopped_rc = (self.p.returncode, how)
        return self.stopped_rc

    def output(self):
        try:
            with open(self.log_path, "rb") as f:
                return f.read().decode("utf-8", "replace")
        except OSError:
            return ""

    def tail(self, n=15):
        return "\n".join("      | " + l for l in self.output().splitlines()[-n:])


def stop_all(rep=None):
    for pr in PROCS:
        if pr.stopped_rc is None:
            rc, how = pr.stop()
            msg = f"{pr.name} stopped: rc={rc} ({how})"
            if rep:
                rep.info(msg)
            else:
                print("  [info] " + msg, flush=True)


# --------------------------------------------------------------------------------------
# Cyclone side
# --------------------------------------------------------------------------------------


class Peer:
    def __init__(self):
        from cyclonedds.core import Policy, Qos
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.util import duration

        self.Policy, self.Qos, self.duration = Policy, Qos, duration
        self.dp = DomainParticipant(0)
        self.topics = {}
        self.recorders = []

    def qos(self, reliable, depth):
        P = self.Policy
        rel = P.Reliability.Reliable(max_blocking_time=self.duration(milliseconds=200)) if reliable else P.Reliability.BestEffort
        return self.Qos(rel, P.Durability.Volatile, P.History.KeepLast(depth))

    def topic(self, name, typ):
        from cyclonedds.topic import Topic

        key = (name, typ.__name__)
        if key not in self.topics:
            self.topics[key] = Topic(self.dp, name, typ)
        return self.topics[key]

    def writer(self, name, typ, reliable, depth=10):
        from cyclonedds.pub import DataWriter

        return DataWriter(self.dp, self.topic(name, typ), qos=self.qos(reliable, depth))

    def reader(self, name, typ, reliable, depth=1000):
        r = Recorder(self, name, typ, reliable, depth)
        self.recorders.append(r)
        return r

    def reader_tl(self, name, typ, depth=100):
        """Reliable transient-local reader (the action status topic's QoS)."""
        r = Recorder(self, name, typ, True, depth, transient_local=True)
        self.recorders.append(r)
        return r

    def close(self):
        for r in self.recorders:
            r.stop()


class Recorder:
    """A DataReader plus a thread that takes every sample as soon as it arrives and stores
    (monotonic receive time, sample). WaitSet.wait goes through ctypes, which releases the GIL."""

    def __init__(self, peer, name, typ, reliable, depth, transient_local=False):
        from cyclonedds.core import InstanceState, Policy, Qos, ReadCondition, SampleState, ViewState, WaitSet
        from cyclonedds.sub import DataReader

        self.typ = typ
        qos = peer.qos(reliable, depth)
        if transient_local:
            qos = Qos(Policy.Reliability.Reliable(max_blocking_time=peer.duration(milliseconds=200)), Policy.Durability.TransientLocal, Policy.History.KeepLast(depth))
        self.reader = DataReader(peer.dp, peer.topic(name, typ), qos=qos)
        self.cond = ReadCondition(self.reader, SampleState.NotRead | ViewState.Any | InstanceState.Any)
        self.ws = WaitSet(peer.dp)
        self.ws.attach(self.cond)
        self.samples = []
        self.lock = threading.Lock()
        self.cv = threading.Condition(self.lock)
        self.halt = threading.Event()
        self.wait_ns = peer.duration(milliseconds=50)
        self.th = threading.Thread(target=self._run, daemon=True)
        self.th.start()

    def _run(self):
        while not self.halt.is_set():
            self.ws.wait(self.wait_ns)
            while True:
                got = self.reader.take(N=256, condition=self.cond)
                if not got:
                    break
                now = time.monotonic()
                # Invalid samples (dispose/unregister when nik exits) carry no data.
                good = [s for s in got if isinstance(s, self.typ)]
                if good:
                    with self.cv:
                        self.samples.extend((now, s) for s in good)
                        self.cv.notify_all()

    def stop(self):
        self.halt.set()
        self.th.join(timeout=2)

    def count(self):
        with self.lock:
            return len(self.samples)

    def since(self, i):
        with self.lock:
            return list(self.samples[i:])

    def last(self):
        with self.lock:
            return self.samples[-1] if self.samples else None

    def wait_count(self, n, timeout):
        deadline = time.monotonic() + timeout
        with self.cv:
            while len(self.samples) < n:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self.cv.wait(left)
            return True

    def matched(self):
        return self.reader.get_matched_publications()

    def matched_qos(self):
        out = []
        for h in self.matched():
            ep = self.reader.get_matched_publication_data(h)
            if ep is not None:
                out.append(ep)
        return out


class JointStatePub:
    """Publishes a fixed (settable) joint state at `rate` Hz in a thread; can pause."""

    def __init__(self, writer, names, q, rate=50.0):
        from ros2_types import JointState

        self.JointState = JointState
        self.w = writer
        self.rate = rate
        self.lock = threading.Lock()
        self.names = list(names)
        self.q = list(q)
        self.nan = False
        self.paused = threading.Event()
        self.halt = threading.Event()
        self.sent = 0
        self.th = threading.Thread(target=self._run, daemon=True)
        self.th.start()

    def set(self, names, q):
        with self.lock:
            self.names, self.q = list(names), list(q)

    def _run(self):
        from ros2_types import Header, time_now

        period = 1.0 / self.rate
        nxt = time.monotonic()
        while not self.halt.is_set():
            if not self.paused.is_set():
                with self.lock:
                    names, q = list(self.names), list(self.q)
                msg = self.JointState(header=Header(stamp=time_now(time.time()), frame_id=""), name=names, position=[float(v) for v in q], velocity=[0.0] * len(q), effort=[])
                self.w.write(msg)
                self.sent += 1
            nxt += period
            time.sleep(max(0.0, nxt - time.monotonic()))

    def stop(self):
        self.halt.set()
        self.th.join(timeout=2)


def wait_until(pred, timeout, step=0.02):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(step)
    return pred()


def policy_names(qos):
    from cyclonedds.core import Policy

    rel = qos[Policy.Reliability]
    dur = qos[Policy.Durability]
    hist = qos[Policy.History]
    # Class names are qualified ("Reliability.Reliable"); keep the last part.
    def short(p):
        return type(p).__qualname__.split(".")[-1] if p is not None else "?"

    # History is not part of the discovery data (SEDP), so the remote's depth is unknown.
    _ = hist
    return (short(rel), short(dur), "history not on the wire")


# --------------------------------------------------------------------------------------
# Trajectory checks
# --------------------------------------------------------------------------------------

TOPIC_TARGET = "rt/nik_ik/target"
TOPIC_JS = "rt/joint_states"
TOPIC_TRAJ = "rt/joint_trajectory_controller/joint_trajectory"


def hermite_max_speed(msg, q_start):
    """Exact peak joint speed of the cubic Hermite spline through (0, q_start, v=0) and the
    trajectory's knots (linear segments where a point has no velocities). None if malformed."""
    from ros2_types import duration_to_s

    t0, p0, m0 = 0.0, np.asarray(q_start, dtype=float), np.zeros(3)
    peak = 0.0
    for p in msg.points:
        t1 = duration_to_s(p.time_from_start)
        p1 = np.array(p.positions, dtype=float)
        if len(p1) != 3 or not t1 > t0:
            return None
        h = t1 - t0
        if len(p.velocities) == 3:
            m1 = np.array(p.velocities, dtype=float)
            # v(s) = A s^2 + B s + C, s in [0, 1]
            d = (p0 - p1) / h
            A = 6 * d + 3 * m0 + 3 * m1
            B = -6 * d - 4 * m0 - 2 * m1
            C = m0
            cand = [np.abs(C), np.abs(A + B + C)]
            with np.errstate(divide="ignore", invalid="ignore"):
                s_star = np.where(A != 0, -B / (2 * A), -1.0)
            inside = (s_star > 0) & (s_star < 1)
            vs = A * s_star**2 + B * s_star + C
            cand.append(np.where(inside, np.abs(vs), 0.0))
            peak = max(peak, float(np.max(cand)))
        else:
            m1 = np.zeros(3)
            peak = max(peak, float(np.max(np.abs(p1 - p0)) / h))
        t0, p0, m0 = t1, p1, m1
    return peak


def check_trajectory(rep, label, msg, q_start, target, vmax, tol_fk=1e-3):
    """Every field of one JointTrajectory. Returns figures dict."""
    from ros2_types import duration_to_s

    probs = []
    fig = {}
    if list(msg.joint_names) != SIM_NAMES:
        probs.append(f"joint_names {list(msg.joint_names)} != {SIM_NAMES}")
    if msg.header.stamp.sec != 0 or msg.header.stamp.nanosec != 0:
        probs.append(f"header.stamp {msg.header.stamp.sec}.{msg.header.stamp.nanosec:09d} is not zero (contract: zero = start now)")
    n = len(msg.points)
    fig["points"] = n
    if n < 1:
        probs.append("no points")
        rep.check(f"{label}: trajectory fields", False, "; ".join(probs))
        return fig
    prev_t = 0.0
    prev_q = np.asarray(q_start, dtype=float)
    worst_rate = 0.0
    worst_excess = -1.0
    worst_v = 0.0
    for k, p in enumerate(msg.points):
        pos = np.array(p.positions, dtype=float)
        vel = np.array(p.velocities, dtype=float)
        t = duration_to_s(p.time_from_start)
        if p.time_from_start.nanosec >= 1_000_000_000:
            probs.append(f"point {k}: time_from_start.nanosec {p.time_from_start.nanosec} >= 1e9")
        if len(pos) != 3:
            probs.append(f"point {k}: {len(pos)} positions")
            continue
        if len(vel) != 3:
            probs.append(f"point {k}: {len(vel)} velocities (want 3)")
        if len(p.accelerations) not in (0, 3) or len(p.effort) not in (0, 3):
            probs.append(f"point {k}: accelerations/effort lengths {len(p.accelerations)}/{len(p.effort)} (want 0 or 3)")
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))):
            probs.append(f"point {k}: non-finite values")
            continue
        if not within_limits(pos):
            probs.append(f"point {k}: positions {np.round(pos, 6).tolist()} outside the limits")
        if not t > prev_t:
            probs.append(f"point {k}: time_from_start {t:.9f} s not > previous {prev_t:.9f} s")
        else:
            dt = t - prev_t
            rate = float(np.max(np.abs(pos - prev_q)) / dt)
            worst_rate = max(worst_rate, rate)
            # time_from_start is whole nanoseconds: a segment can be up to 1 ns shorter than
            # planned, so allow that much on top of the 1e-9 rad/s.
            worst_excess = max(worst_excess, rate - (vmax + 1e-9 + vmax * 1e-9 / dt))
        if len(vel) == 3:
            worst_v = max(worst_v, float(np.max(np.abs(vel))))
        prev_t, prev_q = t, pos
    spline = hermite_max_speed(msg, q_start)
    fig["spline_max_speed"] = spline
    # What a joint_trajectory_controller executes: cubic Hermite segments through the
    # knots (positions + velocities), starting from the current state at rest.
    if spline is not None and spline > vmax * (1 + 1e-6) + 1e-9:
        probs.append(f"the cubic-Hermite interpolation a joint_trajectory_controller runs peaks at {spline:.9f} rad/s > cap {vmax}")
    last = msg.points[-1]
    if len(last.velocities) == 3 and any(v != 0.0 for v in last.velocities):
        probs.append(f"final velocities {list(last.velocities)} not exactly 0")
    fig["duration_s"] = prev_t
    fig["max_rate"] = worst_rate
    fig["max_abs_vel"] = worst_v
    # Velocity cap, including the implicit segment from the current state (t = 0) to point 0:
    # this is also the check that the trajectory starts from the published joint state.
    if worst_excess > 0:
        probs.append(f"|dq|/dt up to {worst_rate:.12f} rad/s > cap {vmax} (+1e-9, +1 ns per segment), start state included")
    if worst_v > vmax + 1e-9:
        probs.append(f"|velocity| up to {worst_v:.12f} rad/s > cap {vmax} (+1e-9)")
    if len(last.positions) == 3:
        err = float(np.linalg.norm(fk(last.positions) - np.asarray(target)))
        fig["fk_err_mm"] = err * 1e3
        if not err <= tol_fk:
            probs.append(f"FK(final) is {err * 1e3:.3f} mm from the target (> {tol_fk * 1e3:.1f} mm)")
        p0 = np.array(msg.points[0].positions, dtype=float)
        t0 = duration_to_s(msg.points[0].time_from_start)
        fig["start_gap_rad"] = float(np.max(np.abs(p0 - np.asarray(q_start))))
        fig["t0_s"] = t0
    rep.check(
        f"{label}: trajectory fields",
        not probs,
        "; ".join(probs)
        if probs
        else f"{n} pts, {fig['duration_s']:.3f} s, FK err {fig.get('fk_err_mm', float('nan')) * 1e3:.3f} um, "
        f"max |dq|/dt {worst_rate:.4f}, max |v| {worst_v:.4f}, spline peak {fig.get('spline_max_speed') or float('nan'):.4f}, first point {fig.get('start_gap_rad', 0):.4f} rad from state at t={fig.get('t0_s', 0):.3f} s",
    )
    return fig


# --------------------------------------------------------------------------------------
# Common scenario plumbing
# --------------------------------------------------------------------------------------


class Ctx:
    def __init__(self, args, rep):
        self.args = args
        self.rep = rep
        self.peer = Peer()
        self.js_pubs = []

    def ik_argv(self, *extra, refine=True):
        a = [self.args.nik, "ros2", "ik", "sim", "--model", self.args.model, "--loopback-only"]
        if refine and self.args.refine is not None:
            a += ["--refine", str(self.args.refine)]
        return a + list(extra)

    def start(self, name, argv):
        return NikProc(name, argv, self.args.workdir)

    def js_pub(self, reliable, q, names=None, rate=50.0):
        w = self.peer.writer(TOPIC_JS, JS_T(), reliable, depth=10)
        pub = JointStatePub(w, names or SIM_NAMES, q, rate)
        self.js_pubs.append(pub)
        return w, pub

    def close(self):
        for p in self.js_pubs:
            p.stop()
        self.peer.close()


def JS_T():
    from ros2_types import JointState

    return JointState


def point_msg(p):
    from ros2_types import Header, Point, PointStamped, time_now

    return PointStamped(header=Header(stamp=time_now(time.time()), frame_id="world"), point=Point(x=float(p[0]), y=float(p[1]), z=float(p[2])))


def wait_matched(rep, label, fn, timeout, proc=None):
    ok = wait_until(lambda: len(fn()) > 0 or (proc is not None and not proc.alive()), timeout)
    ok = ok and len(fn()) > 0
    detail = ""
    if not ok and proc is not None:
        detail = f"nik alive={proc.alive()}; log tail:\n{proc.tail()}"
    return rep.check(label, ok, detail)


def send_and_wait(ctx, w, target, rec, timeout):
    """Write one target; return ((receive time, trajectory) or None, send time, count before)."""
    n0 = rec.count()
    t_send = time.monotonic()
    w.write(point_msg(target))
    if rec.wait_count(n0 + 1, timeout):
        return rec.since(n0)[0], t_send, n0
    return None, t_send, n0


def expect_silence(ctx, w, target, rec, label, window=2.0, reliable=True):
    """Write a target that must be ignored; nothing may arrive for `window` s.
    For a reliable writer, wait_for_acks proves nik's reader received it (else the check is vacuous)."""
    n0 = rec.count()
    w.write(point_msg(target))
    acked = None
    if reliable:
        acked = w.wait_for_acks(ctx.peer.duration(seconds=1))
    time.sleep(window)
    got = rec.count() - n0
    extra = "" if acked is None else f", acked by nik's reader: {acked}"
    ok = got == 0 and (acked is None or acked)
    ctx.rep.check(label, ok, f"{got} trajectories in {window:.1f} s{extra}")
    return ok


def node_start_common(ctx, proc, w_target, rec, w_js=None):
    rep = ctx.rep
    ok = wait_matched(rep, "nik's target reader matched our target writer", w_target.get_matched_subscriptions, ctx.args.discovery_timeout, proc)
    ok &= wait_matched(rep, "nik's trajectory writer matched our reader", rec.matched, ctx.args.discovery_timeout, proc)
    if w_js is not None:
        ok &= wait_matched(rep, "nik's joint-state reader matched our joint-state writer", w_js.get_matched_subscriptions, ctx.args.discovery_timeout, proc)
    return ok


# --------------------------------------------------------------------------------------
# Scenarios
# --------------------------------------------------------------------------------------


def sc_selftest(ctx):
    """No nik ros2 needed: checks the oracles and a Cyclone round trip of every type."""
    rep = ctx.rep
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(1000):
        q = random_joints(rng, 0.0)
        worst = max(worst, float(np.linalg.norm(fk(q) - fk_dh(q))))
    rep.check("closed-form FK == DH-chain FK (SPEC 1.1 vs 1.3) at 1000 random q", worst < 1e-12, f"max diff {worst:.2e} m")
    rep.check("FK(home) = (-0.2, 0.25, 0)", np.linalg.norm(fk(SIM_HOME) - [-0.2, 0.25, 0]) < 1e-12)
    worst = 0.0
    for _ in range(200):
        q = random_joints(rng, 0.05)
        s = ik_nearest(fk(q), q)
        worst = max(worst, float(np.linalg.norm(s - q)) if s is not None else 9.0)
    rep.check("closed-form IK recovers random q", worst < 1e-9, f"max joint diff {worst:.2e}")
    # The spline-speed oracle against brute-force sampling of the Hermite spline.
    from ros2_types import Duration, JointTrajectory, JointTrajectoryPoint

    qs = np.array([0.1, 1.2, 1.5])
    knots = [(0.4, qs + [0.2, -0.1, 0.3], [0.4, -0.3, 0.1]), (1.1, qs + [0.5, 0.1, 0.2], [0.2, 0.5, -0.6]), (1.7, qs + [0.6, 0.3, 0.0], [0.0, 0.0, 0.0])]
    tr = JointTrajectory(joint_names=SIM_NAMES, points=[JointTrajectoryPoint(positions=list(p), velocities=list(v), time_from_start=Duration(sec=0, nanosec=int(t * 1e9))) for t, p, v in knots])
    brute, prev = 0.0, (0.0, qs, np.zeros(3))
    for t, p, v in knots:
        t0, p0, m0 = prev
        h = t - t0
        for s_ in np.linspace(0, 1, 20001):
            d = (6 * s_**2 - 6 * s_) * (p0 - p) / h + (3 * s_**2 - 4 * s_ + 1) * m0 + (3 * s_**2 - 2 * s_) * np.asarray(v)
            brute = max(brute, float(np.max(np.abs(d))))
        prev = (t, p, np.asarray(v))
    exact = hermite_max_speed(tr, qs)
    rep.check("Hermite spline peak speed == brute-force sampling", abs(exact - brute) < 1e-6, f"exact {exact:.9f}, sampled {brute:.9f}")
    st = star_path()
    rep.check("star p0 = (0.02, 0.26, 0.12)", np.linalg.norm(st[0] - [0.02, 0.26, 0.12]) < 1e-15)
    if ctx.args.nik:
        cross_check_nik_cli(ctx)
    # Cyclone round trip of every type, in-process.
    from ros2_types import Duration, Header, JointState, JointTrajectory, JointTrajectoryPoint, Point, PointStamped, Time

    samples = [
        JointState(header=Header(stamp=Time(sec=5, nanosec=7), frame_id="base"), name=["joint3", "joint2", "joint1"], position=[1.5, -2.0, 0.25], velocity=[0.0, 1e-300, -0.0], effort=[]),
        PointStamped(header=Header(stamp=Time(sec=-1, nanosec=999_999_999), frame_id="world"), point=Point(x=0.1, y=float("inf"), z=float("nan"))),
        JointTrajectory(
            header=Header(frame_id=""),
            joint_names=SIM_NAMES,
            points=[JointTrajectoryPoint(positions=[0.1 * k, 1.0, 2.0], velocities=[0.0] * 3, accelerations=[], effort=[], time_from_start=Duration(sec=k, nanosec=123)) for k in range(1, 4)],
        ),
    ]
    for s in samples:
        name = "rt/peer_selftest_" + type(s).__name__
        rec = ctx.peer.reader(name, type(s), True)
        w = ctx.peer.writer(name, type(s), True)
        wait_until(lambda: len(w.get_matched_subscriptions()) > 0, 5)
        w.write(s)
        ok = rec.wait_count(1, 5)
        got = rec.since(0)[0][1] if ok else None
        same = got is not None and got.serialize() == s.serialize()
        rep.check(f"Cyclone loopback round trip of {type(s).__idl_typename__}", same, "" if same else f"got {got!r}")
        # ROS 2 RMWs and RustDDS speak plain CDR (XCDR1, little endian: encapsulation 00 01).
        rep.check(f"{type(s).__name__} is written as XCDR1 little endian", s.serialize()[:4] == b"\x00\x01\x00\x00", s.serialize()[:4].hex())
    # QoS rule the qos scenario relies on: a best-effort writer never matches a reliable reader.
    rec = ctx.peer.reader("rt/peer_selftest_qos", PointStamped, True)
    w_be = ctx.peer.writer("rt/peer_selftest_qos", PointStamped, False)
    w_rel = ctx.peer.writer("rt/peer_selftest_qos", PointStamped, True)
    wait_until(lambda: len(w_rel.get_matched_subscriptions()) > 0, 5)
    time.sleep(0.3)
    rep.check("Cyclone: best-effort writer does not match a reliable reader", len(w_be.get_matched_subscriptions()) == 0 and len(w_rel.get_matched_subscriptions()) == 1)


def cross_check_nik_cli(ctx):
    """`nik robot show sim` and `nik fk` (no DDS) agree with the hard-coded SPEC values."""
    rep = ctx.rep
    out = subprocess.run([ctx.args.nik, "robot", "show", "sim"], capture_output=True, text=True, timeout=30)
    rows = []
    for line in out.stdout.splitlines():
        m = re.match(r"^\s*(\d+)\s+(\S+)\s+(-?[\d.]+)\s+(-?[\d.]+)\s+(-?[\d.]+)\s+(-?[\d.]+)\s+(-?\d+)\s+(-?[\d.]+)\s+(-?[\d.]+)\s*$", line)
        if m:
            rows.append(m.groups())
    names = [r[1] for r in rows]
    rep.check("`nik robot show sim` joint names == joint1..3", names == SIM_NAMES, f"{names}")
    if len(rows) == 3:
        lim = np.radians([[float(r[7]), float(r[8])] for r in rows])
        dh = [(float(r[2]), float(r[3]), float(r[4]), float(r[5]), int(r[6])) for r in rows]
        ok_l = np.max(np.abs(lim - SIM_LIMITS)) < 1e-4
        ok_d = all(abs(a - b) < 1e-4 for x, y in zip(dh, SIM_DH) for a, b in zip(x, y))
        rep.check("`nik robot show sim` limits == SPEC 1.1", ok_l, f"{np.degrees(lim).round(2).tolist()}")
        rep.check("`nik robot show sim` DH table == SPEC 1.3", ok_d, f"{dh}")
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(5):
        q = random_joints(rng, 0.0)
        o = subprocess.run([ctx.args.nik, "fk", "sim", "--json"] + [repr(float(v)) for v in q], capture_output=True, text=True, timeout=30)
        try:
            p = np.array(json.loads(o.stdout)["position"], dtype=float)
        except (ValueError, KeyError, TypeError):
            worst = float("inf")
            break
        worst = max(worst, float(np.linalg.norm(p - fk(q))))
    rep.check("`nik fk sim` == peer's FK oracle", worst < 1e-9, f"max diff {worst:.2e} m")


def sc_fields(ctx):
    rep = ctx.rep
    from ros2_types import JointTrajectory, PointStamped

    cross_check_nik_cli(ctx)  # the joint names and limits checked below are nik's own
    q_state = np.array([0.2, 1.3, 1.8])
    # Reversed names on the wire: a node that maps by index would see q1 = 1.8 rad (outside
    # [-90, 90] deg) and q3 = 0.2 rad (below 20 deg), so an index-mapping bug cannot pass.
    rev_names = SIM_NAMES[::-1]
    rev_q = q_state[::-1]
    deltas = [(0.10, -0.10, 0.10), (-0.30, 0.20, -0.20), (0.05, 0.40, -0.50)]
    targets = [fk(q_state + np.array(d)) for d in deltas] + [fk(np.array([-0.9, 2.2, 0.9]))]
    assert all(within_limits(q_state + np.array(d), 0.05) for d in deltas)
    rec = ctx.peer.reader(TOPIC_TRAJ, JointTrajectory, True)
    w_t = ctx.peer.writer(TOPIC_TARGET, PointStamped, True)
    for case, reliable in (("reliable joint-state writer", True), ("best-effort joint-state writer", False)):
        rep.info(f"--- fields, {case}")
        proc = ctx.start(f"ik-fields-{'rel' if reliable else 'be'}", ctx.ik_argv())
        w_js, pub = ctx.js_pub(reliable, rev_q, rev_names)
        if node_start_common(ctx, proc, w_t, rec, w_js):
            time.sleep(0.5)  # a few joint states reach nik
            for i, tgt in enumerate(targets):
                got, t_send, n0 = send_and_wait(ctx, w_t, tgt, rec, ctx.args.reply_timeout)
                if not rep.check(f"[{case}] target {i} {np.round(tgt, 4).tolist()} answered", got is not None, "" if got else f"no trajectory within {ctx.args.reply_timeout} s"):
                    continue
                t_recv, msg = got
                rep.figure(f"[{case}] target {i}: reply after {(t_recv - t_send) * 1e3:.1f} ms")
                check_trajectory(rep, f"[{case}] target {i}", msg, q_state, tgt, ctx.args.vmax)
                time.sleep(0.3)
                extra = rec.count() - n0 - 1
                rep.check(f"[{case}] target {i}: exactly one trajectory", extra == 0, f"{extra} more arrived")
        pub.stop()
        rc, how = proc.stop()
        rep.info(f"{proc.name} stopped: rc={rc} ({how})")
        if not proc.alive() and rc not in (0, -2, 130) and how == "exited by itself":
            rep.check(f"[{case}] nik kept running", False, proc.tail())
        time.sleep(0.5)


def sc_safety(ctx):
    rep = ctx.rep
    from ros2_types import JointTrajectory, PointStamped

    rec = ctx.peer.reader(TOPIC_TRAJ, JointTrajectory, True)
    w_t = ctx.peer.writer(TOPIC_TARGET, PointStamped, True)
    q_state = np.array([0.0, 1.4, 1.6])
    reach = fk(q_state + np.array([0.1, 0.1, -0.1]))
    proc = ctx.start("ik-safety", ctx.ik_argv("--max-joint-velocity", "0.5", "--stale-timeout", "0.5"))
    if node_start_common(ctx, proc, w_t, rec):
        rep.info("--- (a) no joint state yet")
        expect_silence(ctx, w_t, reach, rec, "(a) target before any joint state: nothing published")
        expect_silence(ctx, w_t, fk(q_state + 0.2), rec, "(a) second target before any joint state: nothing published")
        w_js, pub = ctx.js_pub(True, q_state)
        wait_matched(rep, "nik's joint-state reader matched", w_js.get_matched_subscriptions, ctx.args.discovery_timeout, proc)
        n0 = rec.count()
        time.sleep(1.5)
        rep.check("(a) targets sent before the first joint state are not executed later", rec.count() == n0, f"{rec.count() - n0} trajectories after joint states began")
        rep.info("--- (b) bad targets, then a good one")
        expect_silence(ctx, w_t, (float("nan"), 0.3, 0.0), rec, "(b) NaN target: nothing published")
        expect_silence(ctx, w_t, (float("inf"), 0.3, 0.0), rec, "(b) +inf target: nothing published")
        expect_silence(ctx, w_t, (0.0, -float("inf"), 0.0), rec, "(b) -inf target: nothing published")
        expect_silence(ctx, w_t, (10.0, 0.0, 0.0), rec, "(b) unreachable target 10 m away: nothing published")
        expect_silence(ctx, w_t, (0.0, 0.0, 0.0), rec, "(b) unreachable target at the base (inside the inner workspace boundary, 92 mm): nothing published")
        got, t_send, _ = send_and_wait(ctx, w_t, reach, rec, ctx.args.reply_timeout)
        if rep.check("(b) a reachable target afterwards IS published (node alive)", got is not None):
            check_trajectory(rep, "(b) reachable", got[1], q_state, reach, 0.5)
        rep.info("--- (c) velocity cap 0.5 rad/s, far target")
        far_q = np.array([1.3, 0.6, 2.5])
        far = fk(far_q)
        got, t_send, _ = send_and_wait(ctx, w_t, far, rec, ctx.args.reply_timeout)
        if rep.check("(c) far target answered", got is not None):
            f = check_trajectory(rep, "(c) far target, cap 0.5", got[1], q_state, far, 0.5)
            q_end = np.array(got[1].points[-1].positions)
            need = float(np.max(np.abs(q_end - q_state))) / 0.5
            rep.check("(c) duration >= max|q_end - q_start| / cap", f.get("duration_s", 0) >= need - 1e-9, f"{f.get('duration_s', 0):.4f} s vs {need:.4f} s")
            rep.figure(f"(c) far target: {f.get('points')} points over {f.get('duration_s', 0):.3f} s, max |dq|/dt {f.get('max_rate', 0):.6f}, max |v| {f.get('max_abs_vel', 0):.6f}")
        rep.info("--- (d) stale joint state (timeout 0.5 s)")
        pub.paused.set()
        time.sleep(1.5)
        expect_silence(ctx, w_t, fk(q_state + np.array([-0.1, 0.1, 0.1])), rec, "(d) joint states stopped 1.5 s ago: nothing published")
        pub.paused.clear()
        time.sleep(0.5)
        tgt = fk(q_state + np.array([0.15, -0.1, 0.05]))
        got, _, _ = send_and_wait(ctx, w_t, tgt, rec, ctx.args.reply_timeout)
        if rep.check("(d) joint states resumed: a target is published again", got is not None):
            check_trajectory(rep, "(d) after resume", got[1], q_state, tgt, 0.5)
        rep.info("--- (e) extra: incomplete and NaN joint states count as no state")
        pub.set(SIM_NAMES[:2], q_state[:2])
        time.sleep(1.5)
        expect_silence(ctx, w_t, tgt, rec, "(e) joint states without joint3 for 1.5 s: nothing published")
        pub.set(SIM_NAMES, [q_state[0], float("nan"), q_state[2]])
        time.sleep(1.5)
        expect_silence(ctx, w_t, tgt, rec, "(e) joint states with a NaN position for 1.5 s: nothing published")
        pub.set(SIM_NAMES, q_state)
        time.sleep(0.5)
        got, _, _ = send_and_wait(ctx, w_t, tgt, rec, ctx.args.reply_timeout)
        rep.check("(e) good joint states again: published", got is not None)
        pub.stop()
    rc, how = proc.stop()
    rep.info(f"{proc.name} stopped: rc={rc} ({how})")
    # (c2) the flag really sets the cap: 0.25 rad/s.
    rep.info("--- (c2) --max-joint-velocity 0.25")
    proc = ctx.start("ik-safety-cap", ctx.ik_argv("--max-joint-velocity", "0.25"))
    w_js, pub = ctx.js_pub(False, q_state)
    if node_start_common(ctx, proc, w_t, rec, w_js):
        time.sleep(0.5)
        far = fk(np.array([1.3, 0.6, 2.5]))
        got, _, _ = send_and_wait(ctx, w_t, far, rec, ctx.args.reply_timeout)
        if rep.check("(c2) far target answered", got is not None):
            f = check_trajectory(rep, "(c2) far target, cap 0.25", got[1], q_state, far, 0.25)
            rep.figure(f"(c2) cap 0.25: duration {f.get('duration_s', 0):.3f} s, max |dq|/dt {f.get('max_rate', 0):.6f}")
    pub.stop()
    rc, how = proc.stop()
    rep.info(f"{proc.name} stopped: rc={rc} ({how})")


def sc_qos(ctx):
    rep = ctx.rep
    from ros2_types import JointTrajectory, PointStamped

    q_state = np.array([-0.3, 1.2, 1.7])
    rec_rel = ctx.peer.reader(TOPIC_TRAJ, JointTrajectory, True)
    rec_be = ctx.peer.reader(TOPIC_TRAJ, JointTrajectory, False)
    w_rel = ctx.peer.writer(TOPIC_TARGET, PointStamped, True)
    w_be = ctx.peer.writer(TOPIC_TARGET, PointStamped, False)
    proc = ctx.start("ik-qos", ctx.ik_argv())
    w_js, pub = ctx.js_pub(False, q_state)
    if node_start_common(ctx, proc, w_rel, rec_rel, w_js):
        wait_matched(rep, "nik's reliable trajectory writer matched our BEST-EFFORT reader", rec_be.matched, ctx.args.discovery_timeout, proc)
        time.sleep(1.0)
        for ep in rec_rel.matched_qos():
            rel, dur, hist = policy_names(ep.qos)
            rep.check("nik's trajectory writer QoS: Reliable, Volatile", rel == "Reliable" and dur == "Volatile", f"type {ep.type_name}, {rel}, {dur}, {hist}, XTypes type info: {'yes' if ep.type_id else 'none'}")
        for ep in [w_rel.get_matched_subscription_data(h) for h in w_rel.get_matched_subscriptions()]:
            rel, dur, hist = policy_names(ep.qos)
            rep.check("nik's target reader QoS: Reliable", rel == "Reliable", f"type {ep.type_name}, {rel}, {dur}, {hist}")
        for ep in [w_js.get_matched_subscription_data(h) for h in w_js.get_matched_subscriptions()]:
            rel, dur, hist = policy_names(ep.qos)
            rep.check("nik's joint-state reader QoS: BestEffort (so both writer kinds match)", rel == "BestEffort", f"type {ep.type_name}, {rel}, {dur}, {hist}")
        rep.check("our best-effort target writer matched nothing (nik's target reader is reliable)", len(w_be.get_matched_subscriptions()) == 0, f"matched {len(w_be.get_matched_subscriptions())}")
        tgt = fk(q_state + np.array([0.1, 0.1, -0.1]))
        for i in range(3):
            expect_silence(ctx, w_be, tgt + i * 1e-3, rec_rel, f"target {i} from the best-effort writer: nothing published", window=1.0 if i < 2 else 2.0, reliable=False)
        n_be = rec_be.count()
        got, _, _ = send_and_wait(ctx, w_rel, tgt, rec_rel, ctx.args.reply_timeout)
        if rep.check("target from the reliable writer: published (reliable reader)", got is not None):
            check_trajectory(rep, "reliable reader", got[1], q_state, tgt, ctx.args.vmax)
            ok = rec_be.wait_count(n_be + 1, 2.0)
            same = ok and rec_be.since(n_be)[0][1].serialize() == got[1].serialize()
            rep.check("the same trajectory reached our best-effort reader", same)
        # Joint states from a reliable writer are accepted too (best-effort one above).
        pub.stop()
        w_js2, pub2 = ctx.js_pub(True, q_state + np.array([0.05, 0.0, 0.0]))
        wait_matched(rep, "nik's joint-state reader matched our RELIABLE joint-state writer", w_js2.get_matched_subscriptions, ctx.args.discovery_timeout, proc)
        time.sleep(0.6)  # older best-effort state is now > stale timeout
        tgt2 = fk(q_state + np.array([0.15, 0.1, -0.1]))
        got, _, _ = send_and_wait(ctx, w_rel, tgt2, rec_rel, ctx.args.reply_timeout)
        if rep.check("joint states from a reliable writer accepted", got is not None):
            check_trajectory(rep, "reliable joint states", got[1], q_state + np.array([0.05, 0.0, 0.0]), tgt2, ctx.args.vmax)
        pub2.stop()
    rc, how = proc.stop()
    rep.info(f"{proc.name} stopped: rc={rc} ({how})")


class ArmWatch:
    """Joint states of the mock arm, by name."""

    def __init__(self, rec):
        self.rec = rec

    @staticmethod
    def q_of(msg):
        d = dict(zip(msg.name, msg.position))
        if not all(n in d for n in SIM_NAMES):
            return None
        return np.array([d[n] for n in SIM_NAMES])

    @staticmethod
    def v_of(msg):
        d = dict(zip(msg.name, msg.velocity)) if len(msg.velocity) == len(msg.name) else {}
        return np.array([d.get(n, 0.0) for n in SIM_NAMES])

    def current(self):
        last = self.rec.last()
        return None if last is None else self.q_of(last[1])

    def settle(self, target, timeout, tol=1e-3, still_n=5):
        """Wait until the last `still_n` states are still and FK is within tol. Returns (ok, err, t)."""
        t0 = time.monotonic()
        deadline = t0 + timeout
        err = float("nan")
        while time.monotonic() < deadline:
            time.sleep(0.02)
            with self.rec.lock:
                tail = self.rec.samples[-still_n:]
            if len(tail) < still_n:
                continue
            qs = [self.q_of(m) for _, m in tail]
            if any(q is None for q in qs):
                continue
            qs = np.array(qs)
            err = float(np.linalg.norm(fk(qs[-1]) - target))
            still = np.max(np.ptp(qs, axis=0)) < 1e-7 and np.max(np.abs(self.v_of(tail[-1][1]))) < 1e-6
            if still and err <= tol:
                return True, err, time.monotonic() - t0
        return False, err, time.monotonic() - t0


def start_mock_arm(ctx, rec_js):
    rep = ctx.rep
    arm = ctx.start("mock-arm", [ctx.args.nik, "ros2", "mock-arm", "sim", "--loopback-only"])
    ok = wait_until(lambda: rec_js.count() > 5 or not arm.alive(), ctx.args.discovery_timeout)
    ok = ok and rec_js.count() > 5
    if not rep.check("mock arm publishes /joint_states", ok, "" if ok else arm.tail()):
        return arm, False
    msg = rec_js.last()[1]
    q = ArmWatch.q_of(msg)
    rep.check("mock arm joint names cover joint1..3", q is not None, f"{list(msg.name)}")
    if q is not None:
        rep.check("mock arm starts at home (0, 90, 90) deg", np.max(np.abs(q - SIM_HOME)) < 1e-6, f"{np.round(q, 6).tolist()}")
    t = [s[0] for s in rec_js.since(max(0, rec_js.count() - 50))]
    if len(t) > 10:
        rep.figure(f"mock arm joint-state rate {(len(t) - 1) / (t[-1] - t[0]):.1f} Hz")
    return arm, q is not None


def sc_loop(ctx):
    rep = ctx.rep
    from ros2_types import JointState, JointTrajectory, PointStamped

    rec_js = ctx.peer.reader(TOPIC_JS, JointState, False)
    rec_tr = ctx.peer.reader(TOPIC_TRAJ, JointTrajectory, False)
    w_t = ctx.peer.writer(TOPIC_TARGET, PointStamped, True)
    arm, ok = start_mock_arm(ctx, rec_js)
    if not ok:
        return
    extra = ["--max-joint-velocity", str(ctx.args.loop_vmax)] if ctx.args.loop_vmax else []
    ik = ctx.start("ik-loop", ctx.ik_argv(refine=False) + ["--refine", "3"] + extra)
    if not node_start_common(ctx, ik, w_t, rec_tr):
        return
    time.sleep(1.0)
    rng = np.random.default_rng(ctx.args.seed)
    watch = ArmWatch(rec_js)
    errs = []
    for i in range(ctx.args.loop_targets):
        qt = random_joints(rng, math.radians(10))
        tgt = fk(qt)
        q0 = watch.current()
        n_tr = rec_tr.count()
        w_t.write(point_msg(tgt))
        ok, err, dt = watch.settle(tgt, ctx.args.settle_timeout)
        errs.append(err)
        ntraj = rec_tr.count() - n_tr
        rep.check(f"target {i} {np.round(tgt, 4).tolist()}: arm still within 1 mm", ok, f"final error {err * 1e3:.4f} mm after {dt:.2f} s, {ntraj} trajectory(ies), start {np.round(q0, 3).tolist()}")
    rep.figure("loop per-target final error [mm]: " + ", ".join(f"{e * 1e3:.4f}" for e in errs))
    rep.figure(f"loop max final error {max(errs) * 1e3:.4f} mm")


def sc_action(ctx):
    rep = ctx.rep
    from ros2_types import JointState, PointStamped

    rec_js = ctx.peer.reader(TOPIC_JS, JointState, False)
    arm, ok = start_mock_arm(ctx, rec_js)
    if not ok:
        return
    star = star_path()
    n0 = rec_js.count()
    draw = ctx.start("draw-star-action", [ctx.args.nik, "ros2", "draw", "sim", "--model", ctx.args.model, "--path", "star", "--duration", "4", "--via", "action", "--loopback-only"])
    rc = draw.wait(4 + ctx.args.discovery_timeout + 30)
    if rc is None:
        rep.check("draw finished", False, "still running after the deadline; killed\n" + draw.tail())
        draw.stop()
        return
    out = draw.output()
    rep.check("draw exit code 0", rc == 0, f"rc={rc}" + ("" if rc == 0 else "\n" + draw.tail()))
    m = re.search(r"^.*result\s*:.*$", out, re.IGNORECASE | re.MULTILINE)
    rline = m.group(0).strip() if m else ""
    rep.check("draw output has the action result code", bool(re.search(r"SUCCE|\(0\)", rline, re.IGNORECASE)), f"line: {rline!r}")
    time.sleep(0.3)
    qs = [ArmWatch.q_of(m) for _, m in rec_js.since(n0)]
    qs = np.array([q for q in qs if q is not None])
    if not rep.check("joint states recorded during the draw", len(qs) > 50, f"{len(qs)} states"):
        return
    travel = float(np.sum(np.max(np.abs(np.diff(qs, axis=0)), axis=1)))
    pts = np.array([fk(q) for q in qs])
    rep.check("the arm moved", travel > 0.5, f"joint travel (sum of max |dq|) {travel:.3f} rad")
    # Coverage: each star point is passed within 5 mm by some recorded arm position.
    d = np.min(np.linalg.norm(star[:, None, :] - pts[None, :, :], axis=2), axis=1)
    cover = float(np.mean(d <= 5e-3))
    rep.check("arm traced the star: >= 90 % of its 400 points passed within 5 mm", cover >= 0.90, f"coverage {cover * 100:.1f} %, median miss {np.median(d) * 1e3:.2f} mm, max miss {np.max(d) * 1e3:.2f} mm")
    end_err = min(np.linalg.norm(pts[-1] - star[-1]), np.linalg.norm(pts[-1] - star[0]))
    rep.check("final arm position near the star's end (p399 or p0) within 5 mm", end_err <= 5e-3, f"{end_err * 1e3:.3f} mm")
    rep.figure(f"draw star via action: rc {rc}, {len(qs)} joint states, coverage {cover * 100:.1f} %, end error {end_err * 1e3:.3f} mm")
    # One target through `nik ros2 ik --via action`.
    w_t = ctx.peer.writer(TOPIC_TARGET, PointStamped, True)
    ik = ctx.start("ik-action", ctx.ik_argv(refine=False) + ["--refine", "3", "--via", "action"])
    ok = wait_matched(rep, "nik ik (--via action) target reader matched", w_t.get_matched_subscriptions, ctx.args.discovery_timeout, ik)
    if ok:
        time.sleep(1.0)
        tgt = fk(np.array([0.4, 1.0, 1.2]))
        w_t.write(point_msg(tgt))
        ok, err, dt = ArmWatch(rec_js).settle(tgt, ctx.args.settle_timeout)
        rep.check("ik --via action: arm still within 1 mm of the target", ok, f"final error {err * 1e3:.4f} mm after {dt:.2f} s")
        rep.figure(f"ik via action: final error {err * 1e3:.4f} mm after {dt:.2f} s")


class CycloneFjtClient:
    """A FollowJointTrajectory action client speaking rmw_cyclonedds's service format."""

    def __init__(self, ctx, action):
        import ros2_types as T

        self.T = T
        names = T.action_topics(action)
        p = ctx.peer
        self.goal_w = p.writer(names["goal_req"], T.FjtSendGoalRequest, True)
        self.result_w = p.writer(names["result_req"], T.FjtGetResultRequest, True)
        self.goal_r = p.reader(names["goal_rep"], T.FjtSendGoalResponse, True)
        self.result_r = p.reader(names["result_rep"], T.FjtGetResultResponse, True)
        self.feedback_r = p.reader(names["feedback"], T.FjtFeedbackMessage, True)
        self.status_r = p.reader_tl(names["status"], T.GoalStatusArray)
        # Any 64-bit id: rmw_cyclonedds uses the request writer's instance handle.
        self.guid = int.from_bytes(os.urandom(8), "little") >> 1
        self.seq = 0

    def matched(self):
        return all(len(x) > 0 for x in (self.goal_w.get_matched_subscriptions(), self.result_w.get_matched_subscriptions(), self.goal_r.matched(), self.result_r.matched()))

    def _call(self, writer, rec, req, timeout):
        self.seq += 1
        req.guid, req.seq = self.guid, self.seq
        n0 = rec.count()
        writer.write(req)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for _, rep in rec.since(n0):
                if rep.guid == self.guid and rep.seq == self.seq:
                    return rep
            time.sleep(0.01)
        return None

    def send_goal(self, traj, timeout=5.0):
        T = self.T
        gid = T.UUID(uuid=list(os.urandom(16)))
        rep = self._call(self.goal_w, self.goal_r, T.FjtSendGoalRequest(goal_id=gid, goal=T.FollowJointTrajectoryGoal(trajectory=traj)), timeout)
        return gid, rep

    def get_result(self, gid, timeout):
        return self._call(self.result_w, self.result_r, self.T.FjtGetResultRequest(goal_id=gid), timeout)


class CycloneFjtServer:
    """A FollowJointTrajectory action server in rmw_cyclonedds's service format: accepts
    every goal, reports SUCCEEDED / SUCCESSFUL after the trajectory's duration."""

    def __init__(self, ctx, action):
        import ros2_types as T
        from cyclonedds.core import Policy, Qos
        from cyclonedds.pub import DataWriter

        self.T = T
        names = T.action_topics(action)
        p = ctx.peer
        self.goal_r = p.reader(names["goal_req"], T.FjtSendGoalRequest, True)
        self.result_r = p.reader(names["result_req"], T.FjtGetResultRequest, True)
        self.goal_w = p.writer(names["goal_rep"], T.FjtSendGoalResponse, True)
        self.result_w = p.writer(names["result_rep"], T.FjtGetResultResponse, True)
        # rcl_action's status QoS: reliable, transient local, keep last 1.
        st_qos = Qos(Policy.Reliability.Reliable(max_blocking_time=p.duration(milliseconds=200)), Policy.Durability.TransientLocal, Policy.History.KeepLast(1))
        self.status_w = DataWriter(p.dp, p.topic(names["status"], T.GoalStatusArray), qos=st_qos)
        self.goals = {}  # uuid bytes -> (accept time, trajectory)
        self.results_sent = []
        self.halt = threading.Event()
        self.th = threading.Thread(target=self._run, daemon=True)
        self.th.start()

    def _run(self):
        T = self.T
        seen_g = seen_r = 0
        pending = []
        while not self.halt.is_set():
            time.sleep(0.005)
            for _, req in self.goal_r.since(seen_g):
                seen_g += 1
                key = bytes(req.goal_id.uuid)
                now = time.time()
                self.goals[key] = (time.monotonic(), req.goal.trajectory)
                self.goal_w.write(T.FjtSendGoalResponse(guid=req.guid, seq=req.seq, accepted=True, stamp=time_msg(now)))
                self._status(key, T.STATUS_EXECUTING)
            for _, req in self.result_r.since(seen_r):
                seen_r += 1
                pending.append(req)
            for req in list(pending):
                key = bytes(req.goal_id.uuid)
                if key not in self.goals:
                    self.result_w.write(T.FjtGetResultResponse(guid=req.guid, seq=req.seq, status=T.STATUS_UNKNOWN))
                    pending.remove(req)
                    continue
                t_acc, traj = self.goals[key]
                dur = duration_s_of(traj)
                if time.monotonic() - t_acc >= min(dur, 3.0):
                    self._status(key, T.STATUS_SUCCEEDED)
                    self.result_w.write(T.FjtGetResultResponse(guid=req.guid, seq=req.seq, status=T.STATUS_SUCCEEDED, result=T.FollowJointTrajectoryResult(error_code=0, error_string="")))
                    self.results_sent.append(key)
                    pending.remove(req)

    def _status(self, key, code):
        T = self.T
        self.status_w.write(T.GoalStatusArray(status_list=[T.GoalStatus(goal_info=T.GoalInfo(goal_id=T.UUID(uuid=list(key)), stamp=time_msg(time.time())), status=code)]))

    def stop(self):
        self.halt.set()
        self.th.join(timeout=2)


def time_msg(t):
    from ros2_types import time_now

    return time_now(t)


def duration_s_of(traj):
    from ros2_types import duration_to_s

    return duration_to_s(traj.points[-1].time_from_start) if traj.points else 0.0


ACTION = "/joint_trajectory_controller/follow_joint_trajectory"


def sc_action_cyclone(ctx):
    """The action in rmw_cyclonedds's wire format, both ways: a Cyclone client drives nik's
    mock arm, and nik's IK node (--via action) drives a Cyclone server."""
    rep = ctx.rep
    from ros2_types import Duration, Header, JointState, JointTrajectory, JointTrajectoryPoint, PointStamped

    import ros2_types as T

    rep.info("--- (a) Cyclone FollowJointTrajectory client -> nik ros2 mock-arm --service-mapping cyclone")
    rec_js = ctx.peer.reader(TOPIC_JS, JointState, False)
    client = CycloneFjtClient(ctx, ACTION)
    arm = ctx.start("mock-arm-cyclone", [ctx.args.nik, "ros2", "mock-arm", "sim", "--service-mapping", "cyclone", "--loopback-only"])
    ok = wait_until(lambda: client.matched() and rec_js.count() > 5 or not arm.alive(), ctx.args.discovery_timeout)
    if rep.check("mock arm's goal/result services matched our client; joint states flowing", ok and client.matched(), "" if ok else arm.tail()):
        q_goal = np.array([0.3, 1.2, 1.9])
        # Reversed joint order: the server must map by name, as a joint_trajectory_controller does.
        pts = []
        for k, tt in ((1, 1.0), (2, 2.0)):
            q = SIM_HOME + (q_goal - SIM_HOME) * (k / 2)
            v = [0.0] * 3 if k == 2 else list(((q_goal - SIM_HOME) / 2.0)[::-1])
            pts.append(JointTrajectoryPoint(positions=list(q[::-1]), velocities=v, time_from_start=Duration(sec=int(tt), nanosec=0)))
        traj = JointTrajectory(header=Header(), joint_names=SIM_NAMES[::-1], points=pts)
        n_fb = client.feedback_r.count()
        t0 = time.monotonic()
        gid, g = client.send_goal(traj)
        if rep.check("goal (reversed joint names) answered and accepted", g is not None and g.accepted, "no reply" if g is None else f"accepted={g.accepted}"):
            res = client.get_result(gid, 15.0)
            took = time.monotonic() - t0
            rep.check("result: status SUCCEEDED (4), error_code SUCCESSFUL (0)", res is not None and res.status == T.STATUS_SUCCEEDED and res.result.error_code == 0, "no result" if res is None else f"status {res.status}, error_code {res.result.error_code}, {res.result.error_string!r}, after {took:.2f} s")
            time.sleep(0.3)
            q = ArmWatch(rec_js).current()
            err = float(np.max(np.abs(q - q_goal))) if q is not None else float("inf")
            rep.check("arm ends at the goal's last point (mapped by name)", err < 1e-6, f"max joint error {err:.2e} rad, arm {np.round(q, 6).tolist() if q is not None else None}")
            fbs = [m for _, m in client.feedback_r.since(n_fb) if bytes(m.goal_id.uuid) == bytes(gid.uuid)]
            fb_ok = bool(fbs) and all(len(m.feedback.joint_names) == 3 and len(m.feedback.actual.positions) == 3 for m in fbs)
            rep.check("feedback messages for our goal (3 joints, actual positions)", fb_ok, f"{len(fbs)} feedback messages")
            sts = [st.status for _, m in client.status_r.since(0) for st in m.status_list if bytes(st.goal_info.goal_id.uuid) == bytes(gid.uuid)]
            rep.check("status topic reports our goal, ending SUCCEEDED", bool(sts) and sts[-1] == T.STATUS_SUCCEEDED, f"statuses seen {sorted(set(sts))}")
            rep.figure(f"cyclone client -> mock arm: result after {took:.2f} s (trajectory 2.0 s), final joint error {err:.1e} rad, {len(fbs)} feedback msgs")
        bad = JointTrajectory(joint_names=["jointX", "joint2", "joint3"], points=[JointTrajectoryPoint(positions=[0.0, 1.5, 1.5], velocities=[0.0] * 3, time_from_start=Duration(sec=1))])
        gid, g = client.send_goal(bad)
        if g is not None and g.accepted:
            res = client.get_result(gid, 10.0)
            rep.check("goal with an unknown joint: rejected or INVALID_JOINTS (-2)", res is not None and res.result.error_code == -2, "no result" if res is None else f"accepted, then status {res.status}, error_code {res.result.error_code}")
        else:
            rep.check("goal with an unknown joint: rejected or INVALID_JOINTS (-2)", g is not None, "no reply" if g is None else "rejected")
    rc, how = arm.stop()
    rep.info(f"{arm.name} stopped: rc={rc} ({how})")

    rep.info("--- (b) nik ros2 ik --via action --service-mapping cyclone -> Cyclone FollowJointTrajectory server")
    server = CycloneFjtServer(ctx, ACTION)
    w_t = ctx.peer.writer(TOPIC_TARGET, PointStamped, True)
    q_state = np.array([0.1, 1.5, 1.6])
    ik = ctx.start("ik-action-cyclone", ctx.ik_argv("--via", "action", "--service-mapping", "cyclone"))
    w_js, pub = ctx.js_pub(False, q_state)
    ok = wait_matched(rep, "nik's target reader matched", w_t.get_matched_subscriptions, ctx.args.discovery_timeout, ik)
    ok = ok and wait_matched(rep, "nik's goal and result clients matched our server", lambda: [1] if server.goal_w.get_matched_subscriptions() and server.goal_r.matched() and server.result_w.get_matched_subscriptions() and server.result_r.matched() else [], ctx.args.discovery_timeout, ik)
    if ok:
        time.sleep(1.0)
        tgt = fk(q_state + np.array([0.2, -0.15, 0.1]))
        w_t.write(point_msg(tgt))
        got = wait_until(lambda: len(server.goals) > 0, ctx.args.reply_timeout)
        if rep.check("nik sent a goal to our server", got):
            _, traj = list(server.goals.values())[0]
            check_trajectory(rep, "goal trajectory", traj, q_state, tgt, ctx.args.vmax)
            asked = wait_until(lambda: len(server.results_sent) > 0, 10.0)
            rep.check("nik asked for the result (get_result) and got SUCCESSFUL", asked)
    pub.stop()
    server.stop()
    rc, how = ik.stop()
    rep.info(f"{ik.name} stopped: rc={rc} ({how})")
    out = ik.output()
    m = re.search(r"^.*(SUCCE|result).*$", out, re.IGNORECASE | re.MULTILINE)
    rep.info(f"nik ik log line about the result: {m.group(0).strip() if m else '(none)'}")


def sc_flood(ctx):
    """A flood of position targets, judged without a clock: every target accounted for,
    answers in the order sent and always about a sent target, the last target answered,
    memory flat. How fast nik answers is a benchmark (docs/BENCHMARKS.md), reported here
    as figures only: on a loaded 2-core machine no latency or rate bound is a fair test."""
    rep = ctx.rep
    from ros2_types import JointTrajectory, PointStamped

    c, rad = np.array([0.0, 0.30, 0.0]), 0.03
    q_state = ik_nearest(c, SIM_HOME)
    rec = ctx.peer.reader(TOPIC_TRAJ, JointTrajectory, True, depth=100000)
    w_t = ctx.peer.writer(TOPIC_TARGET, PointStamped, True, depth=1000)
    proc = ctx.start("ik-flood", ctx.ik_argv())
    w_js, pub = ctx.js_pub(False, q_state)
    if not node_start_common(ctx, proc, w_t, rec, w_js):
        return
    time.sleep(1.0)
    # Warm-up target (first solve may page in the model); not part of the flood's count.
    got, _, _ = send_and_wait(ctx, w_t, c + [rad, 0, 0], rec, ctx.args.reply_timeout)
    if not rep.check("warm-up target answered", got is not None):
        return
    time.sleep(0.5)
    rate, dur = ctx.args.flood_rate, ctx.args.flood_seconds
    # A fixed number of targets, paced at `rate` where the peer can (late: it catches up,
    # never skips), so the counts below do not depend on the machine's load.
    total = int(round(rate * dur))
    # A helix: PER_TURN targets a turn of a 3 cm circle, DY higher each turn, so every
    # target is at least ~0.19 mm from every other and an answer names its target.
    PER_TURN, DY = 1000, 2e-4
    spacing = min(2 * math.pi * rad / PER_TURN, DY)

    def target(k):
        th_ang = 2 * math.pi * (k % PER_TURN) / PER_TURN
        return c + np.array([rad * math.cos(th_ang), DY * (k // PER_TURN), rad * math.sin(th_ang)])

    def index_of(p):
        """The flood target nearest `p` (by inverting the helix), and its distance."""
        turn = int(round((p[1] - c[1]) / DY))
        pos = int(round(math.atan2(p[2] - c[2], p[0] - c[0]) / (2 * math.pi) * PER_TURN)) % PER_TURN
        k0 = turn * PER_TURN + pos
        cands = [k for k in range(k0 - 2, k0 + 3) if 0 <= k < total]
        if not cands:
            return None, float("inf")
        ds = [float(np.linalg.norm(target(k) - p)) for k in cands]
        i = int(np.argmin(ds))
        return cands[i], ds[i]

    sent_t = []
    rss = []
    n0 = rec.count()
    halt = threading.Event()
    t_start = time.monotonic()

    def sampler():
        k = 0
        while not halt.is_set():
            t_next = t_start + 0.5 * k
            time.sleep(max(0.0, t_next - time.monotonic()))
            if halt.is_set():
                break
            rss.append((time.monotonic() - t_start, proc.rss_kib()))
            k += 1

    th = threading.Thread(target=sampler, daemon=True)
    th.start()
    period = 1.0 / rate
    for k in range(total):
        now = time.monotonic()
        t_due = t_start + k * period
        if now < t_due:
            time.sleep(t_due - now)
        sent_t.append(time.monotonic())
        w_t.write(point_msg(target(k)))
    t_flood_end = time.monotonic()

    def last_answered():
        m = rec.last()
        return m is not None and m[1].points and index_of(fk(m[1].points[-1].positions))[0] == total - 1

    # A deadline against a hang only (not a latency bound): a node that answers only the
    # latest target answers the last one at its next wake-up.
    answered_last = wait_until(last_answered, 60.0)
    time.sleep(0.5)  # anything after the last answer would be a late, stale one
    halt.set()
    th.join(timeout=2)
    got = rec.since(n0)
    sent_t = np.array(sent_t)
    idx, lat, miss, worst = [], [], 0, 0.0
    for t_r, msg in got:
        if not msg.points or len(msg.points[-1].positions) != 3:
            miss += 1
            continue
        j, d = index_of(fk(msg.points[-1].positions))
        # Half the spacing: nearer one target than any other.
        if j is None or d > spacing / 2:
            miss += 1
            continue
        worst = max(worst, d)
        idx.append(j)
        lat.append(t_r - sent_t[j])
    pub.stop()
    rc, how = proc.stop()
    rep.info(f"{proc.name} stopped: rc={rc} ({how})")
    summary = re.search(r"nik ros2 ik: (\d+) targets, (\d+) superseded, (\d+) rejected, (\d+) trajectories sent", proc.output())
    rep.check("every trajectory names a sent target (FK of its final point nearer it than half the spacing)", miss == 0, f"{miss} of {len(got)} unmatched; worst match {worst * 1e6:.2f} um, spacing {spacing * 1e3:.3f} mm")
    backwards = [(a, b) for a, b in zip(idx, idx[1:]) if b <= a]
    rep.check("answers in the order the targets were sent, none twice (only the latest target is solved)", not backwards, f"{len(backwards)} steps back or repeats, first {backwards[:3]}")
    rep.check("the last target sent is answered, and last", answered_last and bool(idx) and idx[-1] == total - 1, f"answered {answered_last}, last answer names target {idx[-1] if idx else None} of 0..{total - 1}")
    # The node keeps answering through the flood: an answer about targets of every tenth of
    # it (counted in targets, not seconds).
    tenths = sorted({j * 10 // total for j in idx})
    rep.check("answers about targets of every tenth of the flood", tenths == list(range(10)), f"tenths answered {tenths}")
    if rep.check("nik printed its summary", summary is not None, "" if summary else proc.tail()):
        targets, superseded, rejected, sent = (int(g) for g in summary.groups())
        # The warm-up target is one more target and one more trajectory.
        rep.check("nik received no more targets than were sent", targets <= total + 1, f"{targets} received, {total} + 1 sent")
        rep.check("every target nik received was answered, superseded or refused", targets == superseded + rejected + sent, f"{targets} = {superseded} + {rejected} + {sent}?")
        # A refusal is the safety rule at work only when the joint states went stale: the
        # peer's 50 Hz publisher stalls on a loaded machine, so how many is not judged, but
        # what for is (the warnings are throttled per kind, so any other kind shows).
        why = [l.split("target not sent: ", 1)[1] for l in proc.output().splitlines() if "target not sent: " in l]
        other = [w for w in why if not re.match(r"the last joint state is [0-9.]+ s old", w)]
        rep.check("targets refused only for stale joint states", not other and (rejected == 0) == (not why), f"{rejected} refused; reasons {sorted(set(re.sub(r'[0-9.]+', 'N', w) for w in why))}")
        rep.check("every trajectory nik sent arrived (reliable)", sent == len(got) + 1, f"{sent} sent, {len(got)} + 1 received")
    r1 = [(t, v) for t, v in rss if v is not None and t >= 1.0 - 1e-3 and t <= t_flood_end - t_start + 1e-3]
    growth = (r1[-1][1] - r1[0][1]) / 1024.0 if len(r1) >= 2 else None
    # RustDDS's reliable writer keeps recent samples for a few seconds and the allocator
    # grows in steps, so the working set rises during the first seconds and then
    # levels off (measured: +5.6 MiB by 4.5 s, +7.5 MiB by 40 s, then flat to 60 s).
    limit = 5.0 if dur < 10 else 10.0
    rep.check(f"RSS growth from the first sample after 1 s to the flood's end < {limit:g} MiB", growth is not None and growth < limit, f"{growth:.2f} MiB" if growth is not None else "no RSS samples")
    if dur >= 10:
        # Steady state: the second half of a long flood must not grow (a warm-up working
        # set that plateaus is fine, a leak is not).
        half = [v for t, v in r1 if t >= r1[-1][0] / 2]
        g2 = (half[-1] - half[0]) / 1024.0 if len(half) >= 2 else None
        rep.check("RSS growth over the flood's second half (steady state) < 1 MiB", g2 is not None and g2 < 1.0, f"{g2:.2f} MiB" if g2 is not None else "no RSS samples")
    lat = np.array(lat)
    med, p99, mx = (np.median(lat) * 1e3, np.percentile(lat, 99) * 1e3, np.max(lat) * 1e3) if len(lat) else (float("nan"),) * 3
    rep.figure(f"flood: {total} targets sent in {t_flood_end - t_start:.2f} s ({total / (t_flood_end - t_start):.0f}/s), {len(got)} trajectories received, answers about {len(set(idx))} targets")
    rep.figure(f"flood latency (not judged): median {med:.2f} ms, p99 {p99:.2f} ms, max {mx:.2f} ms")
    rep.figure("flood nik RSS [t s: KiB]: " + ", ".join(f"{t:.1f}: {v}" for t, v in rss))
    m = re.search(r"^.*receive-to-send.*$", proc.output(), re.MULTILINE)
    if m:
        rep.figure("nik's own summary: " + m.group(0).strip())


SCENARIOS = {
    "selftest": (sc_selftest, "oracles + Cyclone round trips; needs no nik ros2"),
    "fields": (sc_fields, "every field of every JointTrajectory; reversed joint-state names; reliable and best-effort joint-state writers"),
    "safety": (sc_safety, "no state / NaN / inf / unreachable / stale -> nothing; velocity cap"),
    "qos": (sc_qos, "best-effort reader receives; best-effort target writer must not match"),
    "loop": (sc_loop, "mock arm + ik --refine 3, 10 random targets reached within 1 mm"),
    "action": (sc_action, "draw star via FollowJointTrajectory, then ik --via action"),
    "flood": (sc_flood, "1 kHz targets (a fixed count): accounting, order, last answered, RSS; latency reported"),
    "action-cyclone": (sc_action_cyclone, "FollowJointTrajectory in rmw_cyclonedds's wire format, Cyclone client -> mock arm and nik client -> Cyclone server"),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", choices=sorted(SCENARIOS))
    ap.add_argument("--nik", help="path to the nik binary")
    ap.add_argument("--model", help="model file (.nikm) for the sim arm")
    ap.add_argument("--workdir", required=True, help="folder for nik's logs")
    ap.add_argument("--refine", type=int, default=3, help="--refine passed to every `nik ros2 ik` (default 3; -1 = do not pass)")
    ap.add_argument("--vmax", type=float, default=0.5, help="nik's default --max-joint-velocity, checked where the flag is not given")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random targets (loop)")
    ap.add_argument("--discovery-timeout", type=float, default=20.0, help="s to wait for nik to start and match")
    ap.add_argument("--reply-timeout", type=float, default=5.0, help="s to wait for the trajectory of a good target")
    ap.add_argument("--settle-timeout", type=float, default=20.0, help="s for the mock arm to reach one target")
    ap.add_argument("--loop-targets", type=int, default=10, help="targets in the loop scenario")
    ap.add_argument("--loop-vmax", type=float, default=None, help="--max-joint-velocity for the loop's IK node (default: nik's own, 0.5; larger runs faster)")
    ap.add_argument("--flood-rate", type=float, default=1000.0)
    ap.add_argument("--flood-seconds", type=float, default=5.0)
    ap.add_argument("--timeout", type=float, default=300.0, help="overall deadline in s")
    args = ap.parse_args()
    if args.refine is not None and args.refine < 0:
        args.refine = None

    set_pdeathsig(signal.SIGTERM)  # the SIGTERM handler below stops nik, then exits
    netns_guard()
    try:
        import cyclonedds  # importing creates no participant

        _ = cyclonedds
    except ImportError:
        print("SETUP-ERROR missing Python module cyclonedds (pip install cyclonedds==11.0.1)", flush=True)
        sys.exit(3)
    os.makedirs(args.workdir, exist_ok=True)
    args.workdir = os.path.abspath(args.workdir)
    sys.path.insert(0, HERE)

    if args.scenario != "selftest":
        if not args.nik or not os.access(args.nik, os.X_OK):
            die_setup(f"--nik {args.nik!r} is not an executable")
        if not args.model or not os.path.isfile(args.model):
            die_setup(f"--model {args.model!r} is not a file")
        h = subprocess.run([args.nik, "ros2", "--help"], capture_output=True, text=True, timeout=30)
        if h.returncode != 0:
            die_setup(f"`{args.nik} ros2 --help` failed (rc {h.returncode}): {h.stderr.strip()[:300]}")

    rep = Report(args.scenario)

    def on_signal(signum, _frame):
        print(f"FAIL {args.scenario}: {'overall timeout' if signum == signal.SIGALRM else 'interrupted by signal ' + str(signum)}", flush=True)
        stop_all()
        sys.stdout.flush()
        os._exit(2)

    signal.signal(signal.SIGALRM, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    signal.alarm(int(args.timeout))

    print(f"== scenario {args.scenario}: {SCENARIOS[args.scenario][1]}", flush=True)
    t0 = time.monotonic()
    ctx = Ctx(args, rep)
    try:
        SCENARIOS[args.scenario][0](ctx)
    except Exception as e:  # a crash in the driver is a failure, never a hang
        import traceback

        traceback.print_exc()
        rep.check("driver ran to the end", False, f"{type(e).__name__}: {e}")
    finally:
        stop_all(rep)
        ctx.close()
    signal.alarm(0)
    if rep.failures:
        for pr in PROCS:
            print(f"  --- {pr.name} log tail ({pr.log_path}):\n{pr.tail(20)}", flush=True)
    el = time.monotonic() - t0
    if rep.passes == 0 and not rep.failures:
        rep.failures.append("no checks ran")
    verdict = "PASS" if not rep.failures else "FAIL"
    summary = f"{verdict} {args.scenario}: {rep.passes} checks passed, {len(rep.failures)} failed in {el:.1f} s"
    if rep.failures:
        summary += " -- failed: " + "; ".join(rep.failures[:6])
    if rep.figures:
        summary += " | " + " | ".join(rep.figures[-3:])
    print(summary, flush=True)
    sys.stdout.flush()
    # Skip interpreter teardown of DDS entities (threads already stopped): exit promptly.
    os._exit(0 if verdict == "PASS" else 1)


if __name__ == "__main__":
    main()
