//! Damped least squares (Levenberg–Marquardt) IK for any chain, on the
//! position error (3 rows) or the full 6-D pose error (position and the
//! rotation vector of the orientation error, each weighted).
//!
//! One core ([`lm`]) serves both: [`Dls`] is the position solver of a
//! [`Robot`] (orientation weight 0; its numbers are those of nik's original
//! DLS bit for bit, tests/dh_golden.rs), [`PoseDls`] the pose solver of any
//! [`Kinematics`] (a URDF [`crate::Chain`] or a DH robot).
//!
//! [`lm`]: lm::lm
//! [`Robot`]: crate::Robot
//! [`Kinematics`]: crate::Kinematics

mod lm;
mod pose;
mod position;
mod step;

pub use pose::{PoseDls, PoseDlsConfig};
pub use position::{Dls, DlsConfig};
