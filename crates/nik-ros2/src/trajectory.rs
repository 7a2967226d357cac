//! Joint trajectories: building them from solved joints under a velocity
//! cap, the safety gate every outgoing trajectory passes, and the cubic
//! Hermite interpolation a joint_trajectory_controller applies (the mock
//! arm uses it to follow what it receives).
//!
//! All times are seconds from the trajectory's start; the controller's
//! current state is the implicit knot at `t = 0`.

use nik_kinematics::Robot;

use crate::error::TrajectoryError;
use crate::msg::{Duration, Header, JointTrajectory, JointTrajectoryPoint};

/// How fast trajectories may move the arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionLimits {
    /// Largest speed of any joint anywhere along the interpolated
    /// trajectory, rad/s (or m/s for prismatic joints).
    pub max_joint_velocity: f64,
    /// Shortest move, s: tiny corrections still take this long.
    pub min_duration: f64,
}

impl Default for MotionLimits {
    fn default() -> Self {
        MotionLimits {
            max_joint_velocity: 0.5,
            min_duration: 0.1,
        }
    }
}

impl MotionLimits {
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        if !(self.max_joint_velocity.is_finite() && self.max_joint_velocity > 0.0) {
            return Err(TrajectoryError::BadLimit {
                name: "max joint velocity",
                value: self.max_joint_velocity,
            });
        }
        if !(self.min_duration.is_finite() && self.min_duration > 0.0) {
            return Err(TrajectoryError::BadLimit {
                name: "min duration",
                value: self.min_duration,
            });
        }
        Ok(())
    }
}

/// One knot: positions and velocities at a time.
#[derive(Debug, Clone, PartialEq)]
pub struct Knot {
    pub time: f64,
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
}

/// Samples of a min-jerk move per point-to-point trajectory.
pub const MOVE_SAMPLES: usize = 10;
/// Peak of the min-jerk speed profile over its mean (15/8).
const MIN_JERK_PEAK: f64 = 1.875;
/// The peak speed of a cubic Hermite segment is at most this times the
/// largest of its chord speed and end speeds, so keeping those under
/// `cap / HERMITE_PEAK` keeps the spline under the cap.
const HERMITE_PEAK: f64 = 1.5;

/// A smooth move from `from` (at rest) to `to` (at rest): min-jerk
/// timing sampled at [`MOVE_SAMPLES`] knots, as long as the velocity cap
/// needs and at least `min_duration`.
pub fn point_to_point(from: &[f64], to: &[f64], limits: &MotionLimits) -> Vec<Knot> {
    let largest = from
        .iter()
        .zip(to)
        .map(|(a, b)| (b - a).abs())
        .fold(0.0, f64::max);
    let duration = (MIN_JERK_PEAK * largest / limits.max_joint_velocity).max(limits.min_duration);
    let mut knots: Vec<Knot> = (1..=MOVE_SAMPLES)
        .map(|k| {
            let tau = k as f64 / MOVE_SAMPLES as f64;
            let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
            let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration;
            Knot {
                time: tau * duration,
                positions: from.iter().zip(to).map(|(a, b)| a + (b - a) * s).collect(),
                velocities: from.iter().zip(to).map(|(a, b)| (b - a) * ds).collect(),
            }
        })
        .collect();
    // Exact end: no rounding residue in the final position or speed.
    let last = knots.last_mut().expect("MOVE_SAMPLES > 0");
    last.positions.copy_from_slice(to);
    last.velocities.iter_mut().for_each(|v| *v = 0.0);
    stretch_to_cap(from, &mut knots, limits.max_joint_velocity);
    knots
}

/// Through `waypoints` (joint vectors) after an approach from `from`:
/// a point-to-point approach to the first waypoint, then one knot per
/// waypoint `nominal_dt` apart, a segment taking longer where the cap
/// needs it. Knot speeds are central differences (zero at the first and
/// last waypoint), so the controller's spline passes through every
/// waypoint smoothly.
pub fn through_waypoints(
    from: &[f64],
    waypoints: &[Vec<f64>],
    nominal_dt: f64,
    limits: &MotionLimits,
) -> Vec<Knot> {
    let Some(first) = waypoints.first() else {
        return Vec::new();
    };
    let mut knots = point_to_point(from, first, limits);
    let chord_cap = limits.max_joint_velocity / HERMITE_PEAK;
    let mut t = knots.last().map_or(0.0, |k| k.time);
    let mut times = vec![t];
    for pair in waypoints.windows(2) {
        let largest = pair[0]
            .iter()
            .zip(&pair[1])
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f64::max);
        t += nominal_dt.max(largest / chord_cap);
        times.push(t);
    }
    let n = waypoints.len();
    for k in 1..n {
        let velocities = if k + 1 == n {
            vec![0.0; first.len()]
        } else {
            let dt = times[k + 1] - times[k - 1];
            waypoints[k + 1]
                .iter()
                .zip(&waypoints[k - 1])
                .map(|(b, a)| (b - a) / dt)
                .collect()
        };
        knots.push(Knot {
            time: times[k],
            positions: waypoints[k].clone(),
            velocities,
        });
    }
    stretch_to_cap(from, &mut knots, limits.max_joint_velocity);
    knots
}

/// Slows the whole trajectory uniformly (times × r, speeds ÷ r) until
/// its interpolated peak speed is within `cap`: the arm follows the same
/// path, only slower. Never truncates a move.
pub fn stretch_to_cap(start: &[f64], knots: &mut [Knot], cap: f64) {
    let peak = peak_speed(start, knots);
    if peak > cap {
        // A hair over the ratio so rounding never leaves it at cap + ε.
        let r = peak / cap * (1.0 + 1e-9);
        for k in knots.iter_mut() {
            k.time *= r;
            k.velocities.iter_mut().for_each(|v| *v /= r);
        }
    }
}

/// The largest joint speed anywhere on the cubic Hermite interpolation
/// of `knots`, starting at rest at `start` at `t = 0`.
pub fn peak_speed(start: &[f64], knots: &[Knot]) -> f64 {
    let rest = vec![0.0; start.len()];
    let mut prev = (0.0, start, rest.as_slice());
    let mut peak = 0.0f64;
    for k in knots {
        let h = k.time - prev.0;
        for j in 0..start.len() {
            let s = (k.positions[j] - prev.1[j]) / h;
            peak = peak.max(hermite_peak_speed(s, prev.2[j], k.velocities[j]));
        }
        prev = (k.time, &k.positions, &k.velocities);
    }
    peak
}

/// Peak |v| on [0, 1] of a cubic Hermite segment with chord speed `s`
/// and end speeds `m0`, `m1`: v(τ) = aτ² + bτ + c.
fn hermite_peak_speed(s: f64, m0: f64, m1: f64) -> f64 {
    let a = -6.0 * s + 3.0 * m0 + 3.0 * m1;
    let b = 6.0 * s - 4.0 * m0 - 2.0 * m1;
    let mut peak = m0.abs().max(m1.abs());
    if a != 0.0 {
        let tau = -b / (2.0 * a);
        if tau > 0.0 && tau < 1.0 {
            peak = peak.max((a * tau * tau + b * tau + m0).abs());
        }
    }
    peak
}

/// The message for `knots` of `robot`: its joint names, zero stamp
/// (start on receipt), accelerations and efforts left empty.
pub fn to_message(robot: &Robot, knots: &[Knot]) -> JointTrajectory {
    JointTrajectory {
        header: Header::default(),
        joint_names: robot.joint_names().to_vec(),
        points: knots
            .iter()
            .map(|k| JointTrajectoryPoint {
                positions: k.positions.clone(),
                velocities: k.velocities.clone(),
                accelerations: Vec::new(),
                effort: Vec::new(),
                time_from_start: Duration::from_secs_f64(k.time),
            })
            .collect(),
    }
}

/// The safety gate: what nik sends must name exactly the robot's joints,
/// have at least one point, strictly increasing times after zero, every
/// position finite and inside the limits, every speed finite and within
/// `cap` (with a relative slack of 1e-6 for the nanosecond rounding of
/// times), and end at rest.
pub fn check_outgoing(
    robot: &Robot,
    message: &JointTrajectory,
    cap: f64,
) -> Result<(), TrajectoryError> {
    let n = robot.dof();
    if message.joint_names != robot.joint_names() {
        return Err(TrajectoryError::JointNames {
            got: message.joint_names.clone(),
            want: robot.joint_names().to_vec(),
        });
    }
    let last = message.points.last().ok_or(TrajectoryError::Empty)?;
    let mut prev_t = 0.0;
    for (index, p) in message.points.iter().enumerate() {
        let t = p.time_from_start.as_secs_f64();
        if t <= prev_t {
            return Err(TrajectoryError::TimeNotIncreasing { index, time: t });
        }
        prev_t = t;
        if p.positions.len() != n || p.velocities.len() != n {
            return Err(TrajectoryError::PointSize {
                index,
                positions: p.positions.len(),
                velocities: p.velocities.len(),
                joints: n,
            });
        }
        if let Some((joint, value)) = robot.limit_violation(&p.positions, 0.0) {
            return Err(TrajectoryError::OutsideLimits {
                index,
                joint: robot.joint_names()[joint].clone(),
                value,
            });
        }
        if let Some(v) = p
            .velocities
            .iter()
            .find(|v| !v.is_finite() || v.abs() > cap * (1.0 + 1e-6))
        {
            return Err(TrajectoryError::TooFast {
                index,
                speed: *v,
                cap,
            });
        }
    }
    if last.velocities.iter().any(|&v| v != 0.0) {
        return Err(TrajectoryError::NotAtRest);
    }
    Ok(())
}

/// Where a controller following `knots` from `start` (at rest, `t = 0`)
/// has the joints at time `t`: cubic Hermite between knots that carry
/// speeds, linear where a knot has none, holding the last knot after the
/// end. Writes positions and speeds.
pub fn sample(start: &[f64], knots: &[Knot], t: f64, q: &mut [f64], v: &mut [f64]) {
    let n = start.len();
    let Some(last) = knots.last() else {
        q.copy_from_slice(start);
        v.iter_mut().for_each(|x| *x = 0.0);
        return;
    };
    if t >= last.time {
        q.copy_from_slice(&last.positions);
        v.iter_mut().for_each(|x| *x = 0.0);
        return;
    }
    let i = knots.partition_point(|k| k.time <= t);
    let (t0, p0, m0): (f64, &[f64], Option<&[f64]>) = if i == 0 {
        (0.0, start, None)
    } else {
        let k = &knots[i - 1];
        (k.time, &k.positions, Some(&k.velocities))
    };
    let k1 = &knots[i];
    let h = k1.time - t0;
    let tau = ((t - t0) / h).clamp(0.0, 1.0);
    let linear = k1.velocities.len() != n || m0.is_some_and(|m| m.len() != n);
    for j in 0..n {
        let (a, b) = (p0[j], k1.positions[j]);
        if linear {
            q[j] = a + (b - a) * tau;
            v[j] = (b - a) / h;
            continue;
        }
        let ma = m0.map_or(0.0, |m| m[j]) * h;
        let mb = k1.velocities[j] * h;
        let (t2, t3) = (tau * tau, tau * tau * tau);
        q[j] = (2.0 * t3 - 3.0 * t2 + 1.0) * a
            + (t3 - 2.0 * t2 + tau) * ma
            + (-2.0 * t3 + 3.0 * t2) * b
            + (t3 - t2) * mb;
        v[j] = ((6.0 * t2 - 6.0 * tau) * a
            + (3.0 * t2 - 4.0 * tau + 1.0) * ma
            + (-6.0 * t2 + 6.0 * tau) * b
            + (3.0 * t2 - 2.0 * tau) * mb)
            / h;
    }
}

/// Knots from a received message, reordered from its joint order into
/// `robot`'s (the controller matches joints by name).
pub fn knots_from_message(
    robot: &Robot,
    message: &JointTrajectory,
) -> Result<Vec<Knot>, TrajectoryError> {
    let n = robot.dof();
    let mut order = Vec::with_capacity(n);
    for name in robot.joint_names() {
        match message.joint_names.iter().position(|m| m == name) {
            Some(i) => order.push(i),
            None => {
                return Err(TrajectoryError::JointNames {
                    got: message.joint_names.clone(),
                    want: robot.joint_names().to_vec(),
                });
            }
        }
    }
    if message.joint_names.len() != n {
        return Err(TrajectoryError::JointNames {
            got: message.joint_names.clone(),
            want: robot.joint_names().to_vec(),
        });
    }
    if message.points.is_empty() {
        return Err(TrajectoryError::Empty);
    }
    let mut prev_t = 0.0;
    let mut knots = Vec::with_capacity(message.points.len());
    for (index, p) in message.points.iter().enumerate() {
        let time = p.time_from_start.as_secs_f64();
        // The first knot may sit at t = 0 (it replaces the current state).
        if time < prev_t || (index > 0 && time == prev_t) {
            return Err(TrajectoryError::TimeNotIncreasing { index, time });
        }
        prev_t = time;
        let has_v = !p.velocities.is_empty();
        if p.positions.len() != n || (has_v && p.velocities.len() != n) {
            return Err(TrajectoryError::PointSize {
                index,
                positions: p.positions.len(),
                velocities: p.velocities.len(),
                joints: n,
            });
        }
        let positions: Vec<f64> = order.iter().map(|&i| p.positions[i]).collect();
        if let Some((joint, value)) = robot.limit_violation(&positions, 1e-9) {
            return Err(TrajectoryError::OutsideLimits {
                index,
                joint: robot.joint_names()[joint].clone(),
                value,
            });
        }
        let velocities = if has_v {
            order.iter().map(|&i| p.velocities[i]).collect()
        } else {
            Vec::new()
        };
        if positions.iter().chain(&velocities).any(|v| !v.is_finite()) {
            return Err(TrajectoryError::NonFinite { index });
        }
        knots.push(Knot {
            time,
            positions,
            velocities,
        });
    }
    // A knot at exactly t = 0 replaces the start state: shift it in by a
    // nanosecond so segments keep positive length.
    if let Some(k) = knots.first_mut()
        && k.time == 0.0
    {
        k.time = 1e-9;
    }
    Ok(knots)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nik_kinematics::preset;

    fn sim() -> Robot {
        preset("sim").unwrap()
    }

    /// Finite-difference speed of the sampled spline: an oracle for both
    /// `sample`'s velocity output and `peak_speed`.
    fn sampled_peak(start: &[f64], knots: &[Knot]) -> f64 {
        let end = knots.last().unwrap().time;
        let n = start.len();
        let (mut qa, mut qb, mut v) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let steps = 20_000;
        let dt = end / steps as f64;
        let mut peak = 0.0f64;
        for i in 0..steps {
            sample(start, knots, i as f64 * dt, &mut qa, &mut v);
            sample(start, knots, (i + 1) as f64 * dt, &mut qb, &mut v);
            for j in 0..n {
                peak = peak.max((qb[j] - qa[j]).abs() / dt);
            }
        }
        peak
    }

    #[test]
    fn point_to_point_respects_the_cap_everywhere_and_ends_at_rest() {
        let limits = MotionLimits {
            max_joint_velocity: 0.5,
            min_duration: 0.1,
        };
        let from = [0.0, 0.2, -0.3];
        let to = [1.0, -0.4, 0.5];
        let knots = point_to_point(&from, &to, &limits);
        assert_eq!(knots.len(), MOVE_SAMPLES);
        let last = knots.last().unwrap();
        assert_eq!(last.positions, to);
        assert!(last.velocities.iter().all(|&v| v == 0.0));
        let fd = sampled_peak(&from, &knots);
        assert!(fd <= 0.5 * (1.0 + 1e-6), "finite-difference peak {fd}");
        // Not needlessly slow: within 10% of the cap.
        assert!(fd > 0.45, "peak {fd} far under the cap");
        assert!((peak_speed(&from, &knots) - fd).abs() < 1e-3);
    }

    #[test]
    fn tiny_moves_take_the_minimum_duration() {
        let limits = MotionLimits::default();
        let knots = point_to_point(&[0.0; 3], &[1e-6, 0.0, 0.0], &limits);
        assert!((knots.last().unwrap().time - limits.min_duration).abs() < 1e-12);
    }

    #[test]
    fn stretching_keeps_the_path_and_slows_it() {
        let from = [0.0, 0.0, 0.0];
        let mut knots = vec![
            Knot {
                time: 0.1,
                positions: vec![0.5, 0.0, 0.0],
                velocities: vec![2.0, 0.0, 0.0],
            },
            Knot {
                time: 0.2,
                positions: vec![1.0, 0.0, 0.0],
                velocities: vec![0.0; 3],
            },
        ];
        let before: Vec<_> = knots.iter().map(|k| k.positions.clone()).collect();
        stretch_to_cap(&from, &mut knots, 0.5);
        let after: Vec<_> = knots.iter().map(|k| k.positions.clone()).collect();
        assert_eq!(before, after);
        assert!(sampled_peak(&from, &knots) <= 0.5 * (1.0 + 1e-6));
    }

    #[test]
    fn waypoints_pass_through_every_point_under_the_cap() {
        let limits = MotionLimits {
            max_joint_velocity: 0.8,
            min_duration: 0.1,
        };
        let from = [0.0, 0.0, 0.0];
        let waypoints: Vec<Vec<f64>> = (0..50)
            .map(|k| {
                let a = k as f64 / 49.0 * std::f64::consts::TAU;
                vec![
                    0.3 + 0.2 * a.cos(),
                    0.1 * a.sin(),
                    -0.2 + 0.3 * (2.0 * a).sin(),
                ]
            })
            .collect();
        let knots = through_waypoints(&from, &waypoints, 0.02, &limits);
        assert_eq!(knots.len(), MOVE_SAMPLES + waypoints.len() - 1);
        for (k, w) in knots[MOVE_SAMPLES - 1..].iter().zip(&waypoints) {
            assert_eq!(&k.positions, w);
        }
        assert!(sampled_peak(&from, &knots) <= 0.8 * (1.0 + 1e-6));
        let (mut q, mut v) = ([0.0; 3], [0.0; 3]);
        for k in &knots {
            sample(&from, &knots, k.time - 1e-12, &mut q, &mut v);
            for (a, b) in q.iter().zip(&k.positions) {
                assert!((a - b).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn sample_speeds_match_finite_differences() {
        let from = [0.1, 0.2, 0.3];
        let knots = point_to_point(&from, &[0.5, -0.2, 0.1], &MotionLimits::default());
        let (mut qa, mut qb, mut v, mut w) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        let end = knots.last().unwrap().time;
        for i in 1..100 {
            let t = end * i as f64 / 100.0;
            let h = 1e-7;
            sample(&from, &knots, t - h, &mut qa, &mut w);
            sample(&from, &knots, t + h, &mut qb, &mut w);
            sample(&from, &knots, t, &mut [0.0; 3], &mut v);
            for j in 0..3 {
                let fd = (qb[j] - qa[j]) / (2.0 * h);
                assert!((fd - v[j]).abs() < 1e-5, "t={t} j={j}: {fd} vs {}", v[j]);
            }
        }
        // Holds the end after the last knot.
        sample(&from, &knots, end + 5.0, &mut qa, &mut v);
        assert_eq!(qa, [0.5, -0.2, 0.1]);
        assert_eq!(v, [0.0; 3]);
    }

    #[test]
    fn the_gate_accepts_what_nik_builds_and_refuses_unsafe_messages() {
        let robot = sim();
        let limits = MotionLimits::default();
        let knots = point_to_point(robot.home(), &[0.3, 1.0, 1.2], &limits);
        let good = to_message(&robot, &knots);
        check_outgoing(&robot, &good, limits.max_joint_velocity).unwrap();

        let mut m = good.clone();
        m.points[3].positions[1] = robot.limit(1).1 + 0.01;
        assert!(matches!(
            check_outgoing(&robot, &m, 0.5),
            Err(TrajectoryError::OutsideLimits { index: 3, .. })
        ));
        let mut m = good.clone();
        m.points[2].velocities[0] = 0.6;
        assert!(matches!(
            check_outgoing(&robot, &m, 0.5),
            Err(TrajectoryError::TooFast { index: 2, .. })
        ));
        let mut m = good.clone();
        m.points[4].time_from_start = m.points[3].time_from_start;
        assert!(matches!(
            check_outgoing(&robot, &m, 0.5),
            Err(TrajectoryError::TimeNotIncreasing { index: 4, .. })
        ));
        let mut m = good.clone();
        m.points.last_mut().unwrap().velocities[2] = 1e-3;
        assert!(matches!(
            check_outgoing(&robot, &m, 0.5),
            Err(TrajectoryError::NotAtRest)
        ));
        let mut m = good.clone();
        m.joint_names.swap(0, 1);
        assert!(matches!(
            check_outgoing(&robot, &m, 0.5),
            Err(TrajectoryError::JointNames { .. })
        ));
        let mut m = good;
        m.points.clear();
        assert!(matches!(
            check_outgoing(&robot, &m, 0.5),
            Err(TrajectoryError::Empty)
        ));
    }

    #[test]
    fn received_messages_are_reordered_by_joint_name() {
        let robot = sim();
        let knots = point_to_point(robot.home(), &[0.3, 1.0, 1.2], &MotionLimits::default());
        let mut m = to_message(&robot, &knots);
        // Reverse the joint order in the message.
        m.joint_names.reverse();
        for p in &mut m.points {
            p.positions.reverse();
            p.velocities.reverse();
        }
        let back = knots_from_message(&robot, &m).unwrap();
        for (a, b) in back.iter().zip(&knots) {
            assert_eq!(a.positions, b.positions);
            assert_eq!(a.velocities, b.velocities);
        }
        m.joint_names[0] = "elbow".into();
        assert!(knots_from_message(&robot, &m).is_err());
    }
}
