//! The arm's current joints, as the node knows them: the latest joint
//! state, matched to the robot's joints by name, and how old it is.

use std::time::Instant;

use nik_kinematics::Robot;

use crate::error::{JointStateError, Rejection};
use crate::msg::JointState;

/// Where the arm's current joints come from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    Nothing,
    AssumedHome,
    Received(Instant),
}

/// The latest joint state, reordered into the robot's joint order by
/// name (a joint-state message may list joints in any order, and more
/// joints than the robot has, e.g. a gripper).
#[derive(Debug, Clone)]
pub struct JointStateTracker {
    names: Vec<String>,
    positions: Vec<f64>,
    scratch: Vec<f64>,
    source: Source,
}

impl JointStateTracker {
    /// A tracker with no state yet, or the home pose with `assume_home`.
    pub fn new(robot: &Robot, assume_home: bool) -> JointStateTracker {
        JointStateTracker {
            names: robot.joint_names().to_vec(),
            positions: robot.home().to_vec(),
            scratch: vec![0.0; robot.dof()],
            source: if assume_home {
                Source::AssumedHome
            } else {
                Source::Nothing
            },
        }
    }

    /// Takes `msg` as the arm's state at `now`; a message that lacks one
    /// of the robot's joints or is malformed leaves the state unchanged.
    pub fn update(&mut self, msg: &JointState, now: Instant) -> Result<(), JointStateError> {
        if msg.name.len() != msg.position.len() {
            return Err(JointStateError::Mismatch {
                names: msg.name.len(),
                positions: msg.position.len(),
            });
        }
        for (slot, want) in self.scratch.iter_mut().zip(&self.names) {
            let i = msg
                .name
                .iter()
                .position(|n| n == want)
                .ok_or_else(|| JointStateError::MissingJoint(want.clone()))?;
            let value = msg.position[i];
            if !value.is_finite() {
                return Err(JointStateError::NonFinite {
                    joint: want.clone(),
                    value,
                });
            }
            *slot = value;
        }
        self.positions.copy_from_slice(&self.scratch);
        self.source = Source::Received(now);
        Ok(())
    }

    /// The joints to plan from at `now`, unless there are none yet or the
    /// last state is older than `timeout` s.
    pub fn current(&self, now: Instant, timeout: f64) -> Result<&[f64], Rejection> {
        match self.source {
            Source::Nothing => Err(Rejection::NoJointState),
            Source::AssumedHome => Ok(&self.positions),
            Source::Received(at) => {
                let age = now.saturating_duration_since(at).as_secs_f64();
                if age > timeout {
                    Err(Rejection::StaleJointState { age, timeout })
                } else {
                    Ok(&self.positions)
                }
            }
        }
    }

    /// Whether any joint state has arrived.
    pub fn has_received(&self) -> bool {
        matches!(self.source, Source::Received(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::Header;
    use nik_kinematics::preset;
    use std::time::Duration;

    fn sim() -> Robot {
        preset("sim").unwrap()
    }

    fn state(names: &[&str], positions: &[f64]) -> JointState {
        JointState {
            header: Header::default(),
            name: names.iter().map(|s| s.to_string()).collect(),
            position: positions.to_vec(),
            velocity: vec![],
            effort: vec![],
        }
    }

    #[test]
    fn joint_states_are_matched_by_name_not_position() {
        let robot = sim();
        let names = robot.joint_names().to_vec();
        let mut t = JointStateTracker::new(&robot, false);
        let now = Instant::now();
        assert_eq!(t.current(now, 1.0), Err(Rejection::NoJointState));
        // Reversed, with an extra gripper joint in the middle.
        let msg = state(
            &[&names[2], "gripper", &names[1], &names[0]],
            &[0.3, 9.0, 0.2, 0.1],
        );
        t.update(&msg, now).unwrap();
        assert_eq!(t.current(now, 1.0).unwrap(), &[0.1, 0.2, 0.3]);
        // A message without joint 2 is refused and changes nothing.
        let bad = state(&[&names[0], &names[2]], &[5.0, 5.0]);
        assert_eq!(
            t.update(&bad, now),
            Err(JointStateError::MissingJoint(names[1].clone()))
        );
        assert_eq!(t.current(now, 1.0).unwrap(), &[0.1, 0.2, 0.3]);
        let nan = state(&[&names[0], &names[1], &names[2]], &[0.0, f64::NAN, 0.0]);
        assert!(matches!(
            t.update(&nan, now),
            Err(JointStateError::NonFinite { .. })
        ));
    }

    #[test]
    fn stale_states_stop_output_and_fresh_ones_resume_it() {
        let robot = sim();
        let names: Vec<&str> = robot.joint_names().iter().map(|s| s.as_str()).collect();
        let mut t = JointStateTracker::new(&robot, false);
        let t0 = Instant::now();
        t.update(&state(&names, &[0.0, 0.1, 0.2]), t0).unwrap();
        let later = t0 + Duration::from_millis(700);
        assert!(matches!(
            t.current(later, 0.5),
            Err(Rejection::StaleJointState { .. })
        ));
        t.update(&state(&names, &[0.0, 0.1, 0.2]), later).unwrap();
        assert!(t.current(later, 0.5).is_ok());
    }

    #[test]
    fn assume_home_plans_from_home_before_any_state() {
        let robot = sim();
        let t = JointStateTracker::new(&robot, true);
        assert_eq!(t.current(Instant::now(), 0.5).unwrap(), robot.home());
        assert!(!t.has_received());
    }
}
