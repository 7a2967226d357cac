//! A model and the robot it belongs to.

use nik_kinematics::Robot;

use crate::model::{Model, ModelError};

impl Model {
    /// Checks that this model may answer for `robot`: the robot it was
    /// trained for must have the same kinematic geometry (joint count, DH
    /// parameters, signs, base rotation, tool; see
    /// [`Robot::geometry_difference`]). A network trained on one arm
    /// answers with joints for that arm, so a model is bound to its robot;
    /// callers that want to use it on another arm anyway must decide so
    /// explicitly (nik's CLI: `--allow-other-robot`) and should compute
    /// every residual on the requested robot ([`crate::NetSolver::for_robot`]).
    pub fn check_robot(&self, robot: &Robot) -> Result<(), ModelError> {
        match self.robot().geometry_difference(robot) {
            None => Ok(()),
            Some(difference) => Err(ModelError::OtherRobot {
                trained: self.robot().name().to_string(),
                robot: robot.name().to_string(),
                difference,
            }),
        }
    }
}
