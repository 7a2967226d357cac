//! Chain-wide constants, depended on by the robot model and the FK paths.

/// The longest chain nik handles; per-query scratch lives on the stack.
pub const MAX_JOINTS: usize = 16;
