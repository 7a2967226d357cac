#!/usr/bin/env python3
"""A real ROS 2 client for nik's node: rclpy over Fast DDS (rmw_fastrtps_cpp).

Beside the Cyclone DDS peer (ros2_peer.py), this one is an actual ROS 2 node built from the
pip ROS wheels (ros-rclpy, ros-rmw-fastrtps-cpp, ros-{sensor,geometry,trajectory}-msgs),
so nik is checked against the client library and the default middleware of a ROS 2 robot.

    python3 rclpy_peer.py SCENARIO --nik PATH/nik --model M.nikm --workdir DIR

Scenarios:
  ik        `nik ros2 ik sim`; this peer is the arm: it publishes sensor_msgs/JointState at
            50 Hz, sends geometry_msgs/PointStamped targets and checks every
            trajectory_msgs/JointTrajectory that comes back (names, zero stamp, increasing
            times, limits, velocity cap, final velocity 0, FK within 1 mm of the target, one
            per target), then NaN and 10 m targets that must give nothing.
  mock-arm  `nik ros2 mock-arm sim`; this peer is the controller's client: it checks the
            joint states (names, home, finite, increasing stamps, still coming), sends trajectories
            (in order and with the joint names reversed) and waits until the states reach
            each end point, then a trajectory with an unknown joint that must not move it.
  loop      both nik processes; this peer sends targets and watches the mock arm's joint
            states until FK is within 1 mm of each target.
  description
            this peer is robot_state_publisher and the arm: it publishes std_msgs/String on
            /robot_description (reliable, transient local, before nik starts). A malformed
            URDF: `nik ros2 ik --robot-description` exits 1 naming the topic and the URDF
            problem. robots/six-axis.urdf: the node builds the arm from it, and 3
            geometry_msgs/PoseStamped targets (made with `nik fk`) each get one trajectory
            with the URDF's joint names whose end pose (`nik fk`) is the target; a zero
            quaternion gives nothing.

Exit status: 0 PASS, 1 a check failed, 2 setup error, 3 rclpy / the Fast DDS RMW cannot be
imported (the caller decides whether that may be skipped). The last line is PASS or FAIL.

THE NETWORK RULE: refuses to run unless `lo` is the only interface it can see (run it with
run_in_netns.sh, which makes the namespace); nik always gets --loopback-only.
"""

import argparse
import math
import os
import random
import signal
import subprocess
import sys
import time

sys.dont_write_bytecode = True

HERE = os.path.dirname(os.path.abspath(__file__))

# SPEC 1.1: the sim arm.
L1, L2 = 0.25, 0.20
LIMITS = [(-math.pi / 2, math.pi / 2), (0.0, math.pi), (math.radians(20), math.radians(170))]
HOME = [0.0, math.pi / 2, math.pi / 2]
NAMES = ["joint1", "joint2", "joint3"]


def fk(q):
    a = q[1]
    b = q[1] + math.pi - q[2]
    x = L1 * math.cos(a) + L2 * math.cos(b)
    r = L1 * math.sin(a) + L2 * math.sin(b)
    return (x, r * math.cos(q[0]), r * math.sin(q[0]))


def dist(p, t):
    return math.sqrt(sum((a - b) ** 2 for a, b in zip(p, t)))


class Fail(Exception):
    pass


def check(cond, what):
    if not cond:
        raise Fail(what)


def die_setup(msg):
    print(f"SETUP-ERROR {msg}")
    print(f"FAIL setup: {msg}")
    sys.exit(2)


def netns_guard():
    names = []
    with open("/proc/self/net/dev") as f:
        for line in f.readlines()[2:]:
            if ":" in line:
                names.append(line.split(":", 1)[0].strip())
    if sorted(names) != ["lo"]:
        die_setup(f"refusing to run: this process sees interfaces {sorted(names)}, not only lo")


def duration_s(d):
    return d.sec + d.nanosec * 1e-9


class Nik:
    """A nik process in its own process group, logging to a file."""

    def __init__(self, args, log_path):
        self.log_path = log_path
        env = dict(os.environ)
        env.setdefault("NIK_LOG", "info,rustdds=off,ros2_client=error")
        self.log = open(log_path, "w")
        self.proc = subprocess.Popen(
            args, stdout=self.log, stderr=subprocess.STDOUT, env=env, start_new_session=True
        )
        pidfile = os.environ.get("PEER_PIDFILE")
        if pidfile:
            with open(pidfile, "a") as f:
                f.write(f"{self.proc.pid}\n")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self.log.close()
        with open(self.log_path) as f:
            return self.proc.returncode, f.read()


def spin_until(node, cond, timeout, step=0.02):
    import rclpy

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        rclpy.spin_once(node, timeout_sec=step)
    return cond()


def random_joints(rng, near=None, spread=0.3, margin=0.15):
    q = []
    for i, (lo, hi) in enumerate(LIMITS):
        lo, hi = lo + margin, hi - margin
        if near is None:
            q.append(rng.uniform(lo, hi))
        else:
            q.append(min(hi, max(lo, near[i] + rng.uniform(-spread, spread))))
    return q


def check_trajectory(msg, target, vmax, label):
    check(list(msg.joint_names) == NAMES, f"{label}: joint names {list(msg.joint_names)}")
    st = msg.header.stamp
    check(st.sec == 0 and st.nanosec == 0, f"{label}: stamp {st.sec}.{st.nanosec}, not zero (start now)")
    pts = list(msg.points)
    check(len(pts) >= 1, f"{label}: no points")
    prev = 0.0
    for k, pt in enumerate(pts):
        t = duration_s(pt.time_from_start)
        check(t > prev, f"{label}: time_from_start of point {k} is {t}, not after {prev}")
        prev = t
        check(len(pt.positions) == 3, f"{label}: point {k} has {len(pt.positions)} positions")
        for i, v in enumerate(pt.positions):
            check(math.isfinite(v), f"{label}: point {k} joint {i} = {v}")
            lo, hi = LIMITS[i]
            check(lo - 1e-9 <= v <= hi + 1e-9, f"{label}: point {k} joint {i} = {v} outside [{lo}, {hi}]")
        if len(pt.velocities):
            check(len(pt.velocities) == 3, f"{label}: point {k} has {len(pt.velocities)} velocities")
            for v in pt.velocities:
                check(math.isfinite(v) and abs(v) <= vmax * (1 + 1e-6), f"{label}: velocity {v} above the cap {vmax}")
    last = pts[-1]
    if len(last.velocities):
        check(all(v == 0.0 for v in last.velocities), f"{label}: final velocities {list(last.velocities)}")
    err = dist(fk(list(last.positions)), target)
    check(err <= 1e-3, f"{label}: FK of the end point misses the target by {err * 1e3:.3f} mm")
    return list(last.positions), err


def summary_line(log, prefix):
    lines = [line for line in log.splitlines() if prefix in line]
    return lines[-1] if lines else ""


def scenario_ik(args, rclpy, node, msgs):
    PointStamped, JointState, JointTrajectory = msgs
    vmax = 2.0
    nik = Nik(
        [args.nik, "ros2", "ik", "sim", "--model", args.model, "--loopback-only",
         "--max-joint-velocity", str(vmax), "--refine", "3"],
        os.path.join(args.workdir, "ik.log"),
    )
    try:
        state = list(HOME)
        js_pub = node.create_publisher(JointState, "/joint_states", 10)
        target_pub = node.create_publisher(PointStamped, "/nik_ik/target", 10)
        got = []
        node.create_subscription(
            JointTrajectory, "/joint_trajectory_controller/joint_trajectory", got.append, 10
        )

        def publish_state():
            m = JointState()
            m.header.stamp = node.get_clock().now().to_msg()
            m.name = list(NAMES)
            m.position = [float(v) for v in state]
            js_pub.publish(m)

        node.create_timer(0.02, publish_state)
        ok = spin_until(
            node,
            lambda: target_pub.get_subscription_count() >= 1
            and js_pub.get_subscription_count() >= 1
            and node.count_publishers("/joint_trajectory_controller/joint_trajectory") >= 1,
            args.discovery_timeout,
        )
        check(ok, "nik's IK node was not discovered (target reader, joint-state reader, trajectory writer)")
        spin_until(node, lambda: False, 1.0)  # a few joint states reach the node

        rng = random.Random(args.seed)
        worst = 0.0
        for k in range(args.targets):
            q = random_joints(rng, near=state)
            target = fk(q)
            m = PointStamped()
            m.header.frame_id = ""
            m.point.x, m.point.y, m.point.z = target
            before = len(got)
            target_pub.publish(m)
            check(spin_until(node, lambda: len(got) > before, args.reply_timeout),
                  f"target {k} {target}: no trajectory within {args.reply_timeout} s")
            spin_until(node, lambda: False, 0.3)
            check(len(got) == before + 1, f"target {k}: {len(got) - before} trajectories for one target")
            end, err = check_trajectory(got[-1], target, vmax, f"target {k}")
            worst = max(worst, err)
            state = end  # the arm is there now
            spin_until(node, lambda: False, 0.8)  # past the node's 1 s log throttle
        for bad in [(math.nan, 0.2, 0.1), (10.0, 0.0, 0.0)]:
            m = PointStamped()
            m.point.x, m.point.y, m.point.z = bad
            before = len(got)
            target_pub.publish(m)
            spin_until(node, lambda: False, 1.5)
            check(len(got) == before, f"target {bad} gave a trajectory")
    finally:
        rc, log = nik.stop()
    line = summary_line(log, "nik ros2 ik:")
    print(f"nik: {line}")
    check(rc == 0, f"nik ros2 ik exited with {rc}:\n{log}")
    want = f"2 rejected, {args.targets} trajectories sent"
    check(want in line, f"nik's summary lacks `{want}`:\n{log}")
    return f"{args.targets} trajectories checked, worst FK error {worst * 1e3:.3f} mm"


def scenario_mock_arm(args, rclpy, node, msgs):
    from rclpy.qos import qos_profile_sensor_data
    from trajectory_msgs.msg import JointTrajectoryPoint

    _, JointState, JointTrajectory = msgs
    nik = Nik([args.nik, "ros2", "mock-arm", "sim", "--loopback-only"], os.path.join(args.workdir, "mock.log"))
    try:
        states = []
        node.create_subscription(JointState, "/joint_states", states.append, qos_profile_sensor_data)
        traj_pub = node.create_publisher(JointTrajectory, "/joint_trajectory_controller/joint_trajectory", 10)
        ok = spin_until(node, lambda: len(states) >= 5 and traj_pub.get_subscription_count() >= 1,
                        args.discovery_timeout)
        check(ok, f"mock arm not discovered ({len(states)} joint states, "
                  f"{traj_pub.get_subscription_count()} trajectory readers)")
        first = states[0]
        check(list(first.name) == NAMES, f"joint state names {list(first.name)}")
        check(all(abs(a - b) < 1e-9 for a, b in zip(first.position, HOME)), f"first state {list(first.position)} is not home")
        # The arm keeps publishing: 20 more states. The deadline only guards against a
        # hang; the rate is a figure (a loaded machine may well run the arm slower).
        t0, n0 = time.monotonic(), len(states)
        check(spin_until(node, lambda: len(states) >= n0 + 20, args.settle_timeout),
              f"joint states stopped: {len(states) - n0} in {args.settle_timeout} s")
        rate = (len(states) - n0) / (time.monotonic() - t0)

        def stamp(m):
            return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9

        def send(names, points):
            m = JointTrajectory()
            m.joint_names = names
            for t, q, v in points:
                p = JointTrajectoryPoint()
                p.positions = [float(x) for x in q]
                p.velocities = [float(x) for x in v]
                p.time_from_start.sec = int(t)
                p.time_from_start.nanosec = int(round((t - int(t)) * 1e9))
                m.points.append(p)
            traj_pub.publish(m)

        def reached(goal, tol=1e-6):
            s = states[-1]
            pos = dict(zip(s.name, s.position))
            return all(abs(pos[n] - g) <= tol for n, g in zip(NAMES, goal))

        rng = random.Random(args.seed)
        moves = 0
        for k in range(3):
            mid, goal = random_joints(rng), random_joints(rng)
            if k == 1:  # names in reverse order: positions follow the names
                order = list(reversed(range(3)))
                send([NAMES[i] for i in order],
                     [(0.6, [mid[i] for i in order], [0.0] * 3), (1.2, [goal[i] for i in order], [0.0] * 3)])
            else:
                send(list(NAMES), [(0.6, mid, [0.0] * 3), (1.2, goal, [0.0] * 3)])
            start = len(states)
            check(spin_until(node, lambda: reached(goal), args.settle_timeout),
                  f"move {k}: the arm did not reach {goal} (at {list(states[-1].position)})")
            moves += 1
            seen = states[start:]
            for s in seen:
                for i, v in enumerate(s.position):
                    lo, hi = LIMITS[i]
                    check(math.isfinite(v) and lo - 1e-9 <= v <= hi + 1e-9, f"move {k}: state {list(s.position)}")
            stamps = [stamp(s) for s in seen]
            check(all(b > a for a, b in zip(stamps, stamps[1:])), f"move {k}: joint-state stamps not increasing")
            # It moved through the middle point (within the spline's sampling).
            near_mid = min(max(abs(a - b) for a, b in zip(s.position, mid)) for s in seen)
            check(near_mid < 0.05, f"move {k}: never within 0.05 rad of the via point (closest {near_mid:.3f})")
        here = list(states[-1].position)
        send(["joint1", "joint2", "elbow"], [(0.5, [0.1, 1.0, 1.0], [0.0] * 3)])
        spin_until(node, lambda: False, 1.5)
        check(reached(here, 1e-9), "a trajectory naming an unknown joint moved the arm")
    finally:
        rc, log = nik.stop()
    line = summary_line(log, "nik ros2 mock-arm:")
    print(f"nik: {line}")
    check(rc == 0, f"nik ros2 mock-arm exited with {rc}:\n{log}")
    check(f"{moves} trajectories, 0 goals, 1 refused" in line, f"nik's summary: `{line}`:\n{log}")
    return f"{moves} moves followed at {rate:.0f} Hz, the bad trajectory refused"


def scenario_loop(args, rclpy, node, msgs):
    from rclpy.qos import qos_profile_sensor_data

    PointStamped, JointState, _ = msgs
    mock = Nik([args.nik, "ros2", "mock-arm", "sim", "--loopback-only"], os.path.join(args.workdir, "mock.log"))
    ik = Nik([args.nik, "ros2", "ik", "sim", "--model", args.model, "--loopback-only", "--max-joint-velocity", "2.0"],
             os.path.join(args.workdir, "ik.log"))
    try:
        states = []
        node.create_subscription(JointState, "/joint_states", states.append, qos_profile_sensor_data)
        target_pub = node.create_publisher(PointStamped, "/nik_ik/target", 10)
        ok = spin_until(node, lambda: states and target_pub.get_subscription_count() >= 1, args.discovery_timeout)
        check(ok, "mock arm or IK node not discovered")
        spin_until(node, lambda: False, 1.0)
        rng = random.Random(args.seed)
        worst = 0.0
        for k in range(args.targets):
            target = fk(random_joints(rng, near=list(states[-1].position)))
            m = PointStamped()
            m.point.x, m.point.y, m.point.z = target
            target_pub.publish(m)
            check(spin_until(node, lambda: dist(fk(list(states[-1].position)), target) <= 1e-3, args.settle_timeout),
                  f"target {k} {target}: the arm did not get within 1 mm "
                  f"(at {dist(fk(list(states[-1].position)), target) * 1e3:.2f} mm)")
            spin_until(node, lambda: False, 0.5)  # let it settle
            err = dist(fk(list(states[-1].position)), target)
            check(err <= 1e-3, f"target {k}: settled {err * 1e3:.2f} mm away")
            worst = max(worst, err)
    finally:
        rc_i, log_i = ik.stop()
        rc_m, log_m = mock.stop()
    print(f"nik: {summary_line(log_i, 'nik ros2 ik:')}")
    print(f"nik: {summary_line(log_m, 'nik ros2 mock-arm:')}")
    check(rc_i == 0 and rc_m == 0, f"nik exited with {rc_i} / {rc_m}:\n{log_i}\n{log_m}")
    return f"{args.targets} targets reached, worst {worst * 1e3:.3f} mm"


SIX_AXIS = os.path.normpath(os.path.join(HERE, "..", "..", "..", "..", "robots", "six-axis.urdf"))
SIX_NAMES = [f"joint_{i}" for i in range(1, 7)]


def nik_fk(args, urdf, q):
    """`nik fk URDF q... --json`: (position, quaternion xyzw); not DDS."""
    import json

    out = subprocess.run(
        [args.nik, "fk", urdf, "--json", "--"] + [repr(float(v)) for v in q],
        capture_output=True, text=True, timeout=30,
    )
    check(out.returncode == 0, f"nik fk {q}: {out.stderr}")
    v = json.loads(out.stdout)
    return v["position"], v["orientation"]


def quat_angle(a, b):
    return 2.0 * math.acos(min(1.0, abs(sum(x * y for x, y in zip(a, b)))))


def scenario_description(args, rclpy, node, msgs):
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    _, JointState, JointTrajectory = msgs
    # robot_state_publisher's QoS for /robot_description.
    latched = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    desc_pub = node.create_publisher(String, "/robot_description", latched)

    # 1. A malformed URDF, published before the node exists.
    desc_pub.publish(String(data='<robot name="broken"><link name="a">'))
    bad = Nik([args.nik, "ros2", "ik", "--robot-description", "--loopback-only"],
              os.path.join(args.workdir, "ik-bad.log"))
    deadline = time.monotonic() + 45.0
    while bad.proc.poll() is None and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    check(bad.proc.poll() is not None, "the node did not exit on a malformed robot description")
    rc, log = bad.stop()
    check(rc == 1, f"malformed description: exit {rc}, not 1:\n{log}")
    for want in ["the robot description on /robot_description is not a usable URDF",
                 "not well-formed XML"]:
        check(want in log, f"malformed description: no `{want}` in:\n{log}")
    check("panicked" not in log, f"malformed description: a panic:\n{log}")

    # 2. The six-axis arm: the peer is the arm and sends pose targets.
    with open(SIX_AXIS) as f:
        desc_pub.publish(String(data=f.read()))
    vmax = 2.0
    nik = Nik([args.nik, "ros2", "ik", "--robot-description", "--loopback-only",
               "--max-joint-velocity", str(vmax)], os.path.join(args.workdir, "ik.log"))
    try:
        state = [0.0] * 6
        js_pub = node.create_publisher(JointState, "/joint_states", 10)
        pose_pub = node.create_publisher(PoseStamped, "/nik_ik/target_pose", 10)
        got = []
        node.create_subscription(
            JointTrajectory, "/joint_trajectory_controller/joint_trajectory", got.append, 10
        )

        def publish_state():
            m = JointState()
            m.header.stamp = node.get_clock().now().to_msg()
            m.name = list(SIX_NAMES)
            m.position = [float(v) for v in state]
            js_pub.publish(m)

        node.create_timer(0.02, publish_state)
        ok = spin_until(
            node,
            lambda: pose_pub.get_subscription_count() >= 1
            and js_pub.get_subscription_count() >= 1
            and node.count_publishers("/joint_trajectory_controller/joint_trajectory") >= 1,
            args.discovery_timeout + 30.0,
        )
        check(ok, "the node built from the description was not discovered")
        spin_until(node, lambda: False, 1.0)

        def send(position, quaternion):
            m = PoseStamped()
            m.header.frame_id = "world"
            m.pose.position.x, m.pose.position.y, m.pose.position.z = position
            (m.pose.orientation.x, m.pose.orientation.y,
             m.pose.orientation.z, m.pose.orientation.w) = quaternion
            pose_pub.publish(m)

        rng = random.Random(args.seed)
        q = [0.2, 0.3, 0.4, 0.1, 0.5, 0.2]
        worst = (0.0, 0.0)
        for k in range(3):
            q = [v + rng.uniform(-0.15, 0.15) for v in q]
            position, quaternion = nik_fk(args, SIX_AXIS, q)
            before = len(got)
            send(position, quaternion)
            check(spin_until(node, lambda: len(got) > before, args.reply_timeout),
                  f"pose target {k}: no trajectory within {args.reply_timeout} s")
            spin_until(node, lambda: False, 0.3)
            check(len(got) == before + 1, f"pose target {k}: {len(got) - before} trajectories")
            msg = got[-1]
            check(list(msg.joint_names) == SIX_NAMES, f"pose target {k}: names {list(msg.joint_names)}")
            check(msg.header.stamp.sec == 0 and msg.header.stamp.nanosec == 0,
                  f"pose target {k}: stamp not zero")
            last = msg.points[-1]
            check(all(v == 0.0 for v in last.velocities), f"pose target {k}: final velocities")
            for pt in msg.points:
                check(all(abs(v) <= vmax * (1 + 1e-6) for v in pt.velocities),
                      f"pose target {k}: a velocity above {vmax}")
            end = list(last.positions)
            p2, q2 = nik_fk(args, SIX_AXIS, end)
            dp, dr = dist(p2, position), quat_angle(q2, quaternion)
            check(dp <= 1e-5 and dr <= 1e-4,
                  f"pose target {k}: the end pose misses by {dp:.2e} m and {dr:.2e} rad")
            worst = (max(worst[0], dp), max(worst[1], dr))
            state = end  # the arm is there now
            spin_until(node, lambda: False, 0.8)
        before = len(got)
        send(nik_fk(args, SIX_AXIS, q)[0], (0.0, 0.0, 0.0, 0.0))
        spin_until(node, lambda: False, 1.5)
        check(len(got) == before, "a zero quaternion gave a trajectory")
    finally:
        rc, log = nik.stop()
    line = summary_line(log, "nik ros2 ik:")
    print(f"nik: {line}")
    check(rc == 0, f"nik ros2 ik exited with {rc}:\n{log}")
    check("robot `six-axis`" in log, f"the node did not log the robot:\n{log}")
    for want in ["1 rejected, 3 trajectories sent", "; 4 pose targets"]:
        check(want in line, f"nik's summary lacks `{want}`:\n{log}")
    return (f"malformed description refused; 3 pose targets, worst {worst[0]:.1e} m, "
            f"{worst[1]:.1e} rad; zero quaternion refused")


SCENARIOS = {
    "ik": scenario_ik,
    "mock-arm": scenario_mock_arm,
    "loop": scenario_loop,
    "description": scenario_description,
}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", choices=sorted(SCENARIOS))
    ap.add_argument("--nik", required=True)
    ap.add_argument("--model", required=True)
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--targets", type=int, default=4)
    ap.add_argument("--discovery-timeout", type=float, default=20.0)
    ap.add_argument("--reply-timeout", type=float, default=5.0)
    ap.add_argument("--settle-timeout", type=float, default=15.0)
    ap.add_argument("--timeout", type=float, default=180.0)
    args = ap.parse_args()
    netns_guard()
    os.makedirs(args.workdir, exist_ok=True)
    os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    os.environ.setdefault("ROS_DOMAIN_ID", "0")
    try:
        import rclpy
        from geometry_msgs.msg import PointStamped
        from sensor_msgs.msg import JointState
        from trajectory_msgs.msg import JointTrajectory
    except ImportError as e:
        print(f"FAIL rclpy or a message package cannot be imported: {e} "
              "(pip install ros-rclpy ros-rmw-fastrtps-cpp ros-sensor-msgs ros-geometry-msgs ros-trajectory-msgs)")
        sys.exit(3)
    # Overall deadline: a hung DDS call must not hang the test.
    signal.signal(signal.SIGALRM, lambda *_: (_ for _ in ()).throw(Fail(f"overall timeout {args.timeout} s")))
    signal.alarm(int(args.timeout))
    rclpy.init()
    node = rclpy.create_node("nik_rclpy_peer")
    try:
        detail = SCENARIOS[args.scenario](args, rclpy, node, (PointStamped, JointState, JointTrajectory))
    except Fail as e:
        print(f"FAIL rclpy {args.scenario}: {e}")
        sys.exit(1)
    finally:
        signal.alarm(0)
        node.destroy_node()
        rclpy.shutdown()
    print(f"PASS rclpy {args.scenario} (rmw_fastrtps_cpp): {detail}")


if __name__ == "__main__":
    main()
