//! The physical bounds nik puts on robots and queries, and the field
//! checks robot files use. A leaf module (no robot, no chain), so that
//! every other module may use it.

use crate::Vec3;

/// Largest |a|, |d| of a joint and largest tool offset a robot file may
/// give, m. Far beyond any arm (the largest industrial arms reach ~4 m),
/// small enough that every FK result stays finite and precise.
pub const MAX_LENGTH_M: f64 = 100.0;

/// Largest |min|, |max|, |offset|, |alpha| and |home| of a joint, rad
/// (4π: two full turns either way, more than any revolute joint has).
pub const MAX_ANGLE_RAD: f64 = 4.0 * std::f64::consts::PI;

/// Largest coordinate of any point nik reads from a file (dataset rows,
/// path points), m: more than the summed reach of any robot nik accepts
/// (16 joints × 200 m + the tool ≈ 3,400 m).
pub const MAX_POSITION_M: f64 = 10_000.0;

/// How far current joints may lie outside the limits and still be taken
/// (then clamped in), rad: encoder noise and rounding, not a real pose.
pub const LIMIT_SLACK_RAD: f64 = 1e-6;

/// `|v|` without overflow for finite components up to `f64::MAX`.
pub(crate) fn norm(v: Vec3) -> f64 {
    let m = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    let s = v.map(|x| x / m);
    m * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt()
}

/// Checks a length field of a robot file: finite and within
/// [`MAX_LENGTH_M`]; the message for `field` otherwise.
pub(crate) fn check_length(v: f64) -> Result<(), String> {
    if !v.is_finite() {
        Err(format!("{v} is not a finite number"))
    } else if v.abs() > MAX_LENGTH_M {
        Err(format!(
            "{v} m is not a plausible length: |value| must be at most {MAX_LENGTH_M} m"
        ))
    } else {
        Ok(())
    }
}

/// Checks an angle field of a robot file: finite and within [`MAX_ANGLE_RAD`].
pub(crate) fn check_angle(v: f64) -> Result<(), String> {
    if !v.is_finite() {
        Err(format!("{v} is not a finite number"))
    } else if v.abs() > MAX_ANGLE_RAD {
        Err(format!(
            "{v} rad is not a plausible angle: |value| must be at most 4π ({MAX_ANGLE_RAD:.4}) rad"
        ))
    } else {
        Ok(())
    }
}
