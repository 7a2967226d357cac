//! The Levenberg–Marquardt core shared by [`Dls`](super::Dls) and
//! [`PoseDls`](super::PoseDls) (both run on a [`PoseDlsConfig`]): limit
//! kicks and iteration.

use super::pose::PoseDlsConfig;
use super::step::step;
use crate::chain::MAX_JOINTS;
use crate::error::IkError;
use crate::kinematics::Kinematics;
use crate::solver::PoseSolveInfo;
use crate::transform::{Mat3, Pose, orientation_error};
use crate::{Vec3, distance};

const MU_MIN: f64 = 1e-12;
const MU_MAX: f64 = 1e3;

/// The error for a setting of `solver`'s config that cannot work.
pub(super) fn bad_config(solver: &str, field: &'static str, value: f64, message: &str) -> IkError {
    IkError::Config {
        solver: solver.into(),
        field,
        value,
        message: message.into(),
    }
}

/// The checks both configs make last, on the settings of the run itself:
/// `max_iterations` ≥ 1, `damping` finite and ≥ 0 (`damping_message` is
/// the complaint, which names the unit where there is one), `max_step`
/// finite and > 0.
pub(super) fn check_run(
    solver: &str,
    max_iterations: usize,
    damping: f64,
    damping_message: &str,
    max_step: f64,
) -> Result<(), IkError> {
    if max_iterations == 0 {
        return Err(bad_config(
            solver,
            "max_iterations",
            0.0,
            "at least one iteration is needed",
        ));
    }
    if !(damping.is_finite() && damping >= 0.0) {
        return Err(bad_config(solver, "damping", damping, damping_message));
    }
    if !(max_step.is_finite() && max_step > 0.0) {
        return Err(bad_config(
            solver,
            "max_step",
            max_step,
            "must be a finite number > 0 (rad)",
        ));
    }
    Ok(())
}

/// How far a stalled run moves a joint that sits on a limit inward, rad
/// (or m; at most half the joint's range). A joint stopped on its limit
/// where the arm folds or stretches (a UR elbow at ±pi) has a Jacobian
/// column that no longer sees the way back, so the run stalls there; a
/// step off the limit restores it.
pub const LIMIT_KICK_RAD: f64 = 0.05;

/// The Levenberg–Marquardt core from `start`; writes the best iterate.
///
/// With no target orientation, or an orientation weight of 0, it works on
/// the 3 position rows alone, the merit is the position error and only
/// the position tolerance decides convergence (`residual_rad` then
/// reports the orientation error when a target orientation was given, 0
/// otherwise). Otherwise the 6 rows `[w_p (p* - p); w_r log(R* R^T)]`
/// and the merit `sqrt(w_p² |e_p|² + w_r² |e_r|²)`; convergence needs
/// both tolerances. Every iterate is clamped into the limits; joints at a
/// limit that a step would push further out are frozen for that step.
pub(crate) fn lm<K: Kinematics + ?Sized>(
    kin: &K,
    target: Vec3,
    orientation: Option<&Mat3>,
    cfg: &PoseDlsConfig,
    start: &[f64],
    out: &mut [f64],
) -> PoseSolveInfo {
    let n = kin.dof();
    let full = orientation.is_some() && cfg.orientation_weight > 0.0;
    let m = if full { 6 } else { 3 };
    let (wp, wr) = (cfg.position_weight, cfg.orientation_weight);
    let weights = [wp, wp, wp, wr, wr, wr];
    let rot_error = |pose: &Pose| -> Vec3 {
        match orientation {
            Some(r) => orientation_error(r, &pose.rotation),
            None => [0.0; 3],
        }
    };
    let norm3 = |v: Vec3| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let merit = |pos: f64, rot: f64| {
        if full {
            ((wp * pos) * (wp * pos) + (wr * rot) * (wr * rot)).sqrt()
        } else {
            pos
        }
    };
    let mut q = [0.0; MAX_JOINTS];
    q[..n].copy_from_slice(start);
    kin.clamp(&mut q[..n]);
    let mut jac = [0.0; 6 * MAX_JOINTS];
    let mut jac_trial = [0.0; 6 * MAX_JOINTS];
    let mut pose = kin
        .fk_pose_jacobian(&q[..n], &mut jac[..6 * n])
        .expect("sizes checked");
    let mut pos_err = distance(pose.translation, target);
    let mut er = rot_error(&pose);
    let mut rot_err = norm3(er);
    let mut err = merit(pos_err, rot_err);
    let unconverged = |pos: f64, rot: f64| {
        pos > cfg.position_tolerance || (full && rot > cfg.orientation_tolerance)
    };
    let mut mu = cfg.damping;
    let mut trial = [0.0; MAX_JOINTS];
    let mut dq = [0.0; MAX_JOINTS];
    let mut iterations = 0;
    let mut kicks = 0;
    // The best iterate before a kick: (joints, merit, position, rotation).
    let mut saved = ([0.0; MAX_JOINTS], f64::INFINITY, 0.0, 0.0);
    while unconverged(pos_err, rot_err) && iterations < cfg.max_iterations {
        if mu >= MU_MAX {
            // Stalled. Joints on a limit step inward, once per kick.
            if kicks == cfg.limit_kicks {
                break;
            }
            kicks += 1;
            if err < saved.1 {
                saved = (q, err, pos_err, rot_err);
            }
            let mut moved = false;
            for (i, qi) in q[..n].iter_mut().enumerate() {
                let (lo, hi) = kin.limits(i);
                let d = LIMIT_KICK_RAD.min(0.5 * (hi - lo));
                if *qi <= lo {
                    *qi = lo + d;
                    moved |= d > 0.0;
                } else if *qi >= hi {
                    *qi = hi - d;
                    moved |= d > 0.0;
                }
            }
            if !moved {
                break;
            }
            pose = kin
                .fk_pose_jacobian(&q[..n], &mut jac[..6 * n])
                .expect("sizes checked");
            pos_err = distance(pose.translation, target);
            er = rot_error(&pose);
            rot_err = norm3(er);
            err = merit(pos_err, rot_err);
            mu = cfg.damping;
        }
        iterations += 1;
        let p = pose.translation;
        let mut e = [0.0; 6];
        for r in 0..3 {
            e[r] = wp * (target[r] - p[r]);
            e[3 + r] = wr * er[r];
        }
        // Joints at a limit that the unconstrained step would push
        // further out are frozen (their Jacobian column dropped).
        let mut frozen = [false; MAX_JOINTS];
        for _pass in 0..2 {
            step(&jac[..m * n], n, m, &weights, &frozen, &e, mu, &mut dq[..n]);
            let mut changed = false;
            for i in 0..n {
                let (lo, hi) = kin.limits(i);
                let at_min = q[i] <= lo && dq[i] < 0.0;
                let at_max = q[i] >= hi && dq[i] > 0.0;
                if !frozen[i] && (at_min || at_max) {
                    frozen[i] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let norm = dq[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
        let scale = if norm > cfg.max_step {
            cfg.max_step / norm
        } else {
            1.0
        };
        for i in 0..n {
            trial[i] = q[i] + scale * dq[i];
        }
        kin.clamp(&mut trial[..n]);
        // Pose runs take the trial's Jacobian with its pose (most trials
        // are accepted, and then it is the next step's); position runs
        // keep the order of nik's original DLS.
        let pose_trial = if full {
            kin.fk_pose_jacobian(&trial[..n], &mut jac_trial[..6 * n])
        } else {
            kin.fk_pose(&trial[..n])
        }
        .expect("sizes checked");
        let pos_trial = distance(pose_trial.translation, target);
        let er_trial = rot_error(&pose_trial);
        let rot_trial = norm3(er_trial);
        let err_trial = merit(pos_trial, rot_trial);
        if err_trial < err {
            q[..n].copy_from_slice(&trial[..n]);
            if full {
                jac[..6 * n].copy_from_slice(&jac_trial[..6 * n]);
                pose = pose_trial;
            } else {
                pose = kin
                    .fk_pose_jacobian(&q[..n], &mut jac[..6 * n])
                    .expect("sizes checked");
            }
            (pos_err, er, rot_err, err) = (pos_trial, er_trial, rot_trial, err_trial);
            mu = (mu / 3.0).max(MU_MIN);
        } else {
            mu *= 4.0;
        }
    }
    if saved.1 < err {
        (q, err, pos_err, rot_err) = saved;
    }
    let _ = err;
    out.copy_from_slice(&q[..n]);
    PoseSolveInfo {
        residual_m: pos_err,
        residual_rad: rot_err,
        iterations,
        converged: pos_err <= cfg.position_tolerance
            && (!full || rot_err <= cfg.orientation_tolerance),
    }
}
