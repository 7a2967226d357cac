//! One damped step: the normal equations `(J J^T + mu I) y = e` over the
//! joints not frozen, solved by fixed-size Cholesky.

use crate::Vec3;

/// `dq = J^T (J J^T + mu I)^-1 e` over the joints not frozen, with the
/// rows of `J` (the first `m` of `jac`, `n` columns each) scaled by
/// `weights`; `e` is already weighted.
#[allow(clippy::too_many_arguments)]
pub(super) fn step(
    jac: &[f64],
    n: usize,
    m: usize,
    weights: &[f64; 6],
    frozen: &[bool],
    e: &[f64; 6],
    mu: f64,
    dq: &mut [f64],
) {
    if m == 6 {
        return step6(jac, n, weights, frozen, e, mu, dq);
    }
    let mut a = [[0.0; 6]; 6];
    for r in 0..m {
        for c in 0..m {
            let mut s = 0.0;
            for i in 0..n {
                if !frozen[i] {
                    s += (weights[r] * jac[r * n + i]) * (weights[c] * jac[c * n + i]);
                }
            }
            a[r][c] = s + if r == c { mu } else { 0.0 };
        }
    }
    let mut y = [0.0; 6];
    if m == 3 {
        let a3 = [
            [a[0][0], a[0][1], a[0][2]],
            [a[1][0], a[1][1], a[1][2]],
            [a[2][0], a[2][1], a[2][2]],
        ];
        let y3 = solve3_spd(a3, [e[0], e[1], e[2]]);
        y[..3].copy_from_slice(&y3);
    } else {
        solve_spd::<6>(&a, e, &mut y);
    }
    for i in 0..n {
        dq[i] = if frozen[i] {
            0.0
        } else {
            let mut s = (weights[0] * jac[i]) * y[0];
            for r in 1..m {
                s += (weights[r] * jac[r * n + i]) * y[r];
            }
            s
        };
    }
}

/// [`step`] for the 6 pose rows, the same numbers bit for bit, quicker:
/// `A = J_w J_w^T + mu I` accumulated joint by joint (one outer product
/// of a weighted column per joint, lower triangle only, in the order the
/// general loop sums), and [`solve6_spd`].
#[inline]
fn step6(
    jac: &[f64],
    n: usize,
    weights: &[f64; 6],
    frozen: &[bool],
    e: &[f64; 6],
    mu: f64,
    dq: &mut [f64],
) {
    let mut a = [[0.0; 6]; 6];
    for i in 0..n {
        if frozen[i] {
            continue;
        }
        let v: [f64; 6] = std::array::from_fn(|r| weights[r] * jac[r * n + i]);
        for r in 0..6 {
            for c in 0..=r {
                a[r][c] += v[r] * v[c];
            }
        }
    }
    for (r, row) in a.iter_mut().enumerate() {
        row[r] += mu;
    }
    let y = solve6_spd(&a, e);
    for i in 0..n {
        dq[i] = if frozen[i] {
            0.0
        } else {
            let mut s = (weights[0] * jac[i]) * y[0];
            for r in 1..6 {
                s += (weights[r] * jac[r * n + i]) * y[r];
            }
            s
        };
    }
}

/// Solves a symmetric positive-definite 6×6 system by Cholesky, reading
/// the lower triangle of `a`: fixed size, each pivot's reciprocal taken
/// once (6 divisions instead of 27).
#[allow(clippy::needless_range_loop)] // index-for-index as the textbook writes it
#[inline]
fn solve6_spd(a: &[[f64; 6]; 6], b: &[f64; 6]) -> [f64; 6] {
    let mut l = [[0.0; 6]; 6];
    let mut inv = [0.0; 6];
    for j in 0..6 {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        let ljj = d.max(f64::MIN_POSITIVE).sqrt();
        l[j][j] = ljj;
        inv[j] = 1.0 / ljj;
        for i in j + 1..6 {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv[j];
        }
    }
    let mut z = [0.0; 6];
    for i in 0..6 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * z[k];
        }
        z[i] = s * inv[i];
    }
    let mut x = [0.0; 6];
    for i in (0..6).rev() {
        let mut s = z[i];
        for k in i + 1..6 {
            s -= l[k][i] * x[k];
        }
        x[i] = s * inv[i];
    }
    x
}

/// Solves a symmetric positive-definite `M`×`M` system (M ≤ 6) by
/// Cholesky, reading the lower triangle of `a`.
#[allow(clippy::needless_range_loop)] // index-for-index as the textbook writes it
#[inline]
fn solve_spd<const M: usize>(a: &[[f64; 6]; 6], b: &[f64; 6], x: &mut [f64; 6]) {
    let m = M;
    let mut l = [[0.0; 6]; 6];
    for j in 0..m {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        l[j][j] = d.max(f64::MIN_POSITIVE).sqrt();
        for i in j + 1..m {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / l[j][j];
        }
    }
    let mut z = [0.0; 6];
    for i in 0..m {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * z[k];
        }
        z[i] = s / l[i][i];
    }
    for i in (0..m).rev() {
        let mut s = z[i];
        for k in i + 1..m {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
}

/// Solves a symmetric positive-definite 3×3 system by Cholesky.
fn solve3_spd(a: [[f64; 3]; 3], b: Vec3) -> Vec3 {
    let l00 = a[0][0].sqrt();
    let l10 = a[1][0] / l00;
    let l20 = a[2][0] / l00;
    let l11 = (a[1][1] - l10 * l10).max(f64::MIN_POSITIVE).sqrt();
    let l21 = (a[2][1] - l20 * l10) / l11;
    let l22 = (a[2][2] - l20 * l20 - l21 * l21)
        .max(f64::MIN_POSITIVE)
        .sqrt();
    let z0 = b[0] / l00;
    let z1 = (b[1] - l10 * z0) / l11;
    let z2 = (b[2] - l20 * z0 - l21 * z1) / l22;
    let x2 = z2 / l22;
    let x1 = (z1 - l21 * x2) / l11;
    let x0 = (z0 - l10 * x1 - l20 * x2) / l00;
    [x0, x1, x2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_known_system() {
        let a = [[4.0, 2.0, 0.6], [2.0, 5.0, 1.0], [0.6, 1.0, 3.0]];
        let x = [1.0, -2.0, 0.5];
        let b: Vec3 = std::array::from_fn(|r| (0..3).map(|c| a[r][c] * x[c]).sum());
        let got = solve3_spd(a, b);
        for i in 0..3 {
            assert!((got[i] - x[i]).abs() < 1e-14, "{got:?}");
        }
    }

    #[test]
    fn the_6x6_cholesky_agrees_with_the_general_one() {
        // A = B B^T + 0.1 I for a fixed B: symmetric positive definite.
        let bm: [[f64; 6]; 6] =
            std::array::from_fn(|r| std::array::from_fn(|c| ((r * 7 + c * 3) % 5) as f64 - 1.7));
        let a: [[f64; 6]; 6] = std::array::from_fn(|r| {
            std::array::from_fn(|c| {
                (0..6).map(|k| bm[r][k] * bm[c][k]).sum::<f64>() + if r == c { 0.1 } else { 0.0 }
            })
        });
        let x = [1.0, -2.0, 0.5, 3.0, -0.25, 0.75];
        let b: [f64; 6] = std::array::from_fn(|r| (0..6).map(|c| a[r][c] * x[c]).sum());
        let got = solve6_spd(&a, &b);
        let mut general = [0.0; 6];
        solve_spd::<6>(&a, &b, &mut general);
        for i in 0..6 {
            assert!((got[i] - x[i]).abs() < 1e-9, "{got:?}");
            assert!((got[i] - general[i]).abs() < 1e-11, "{got:?} {general:?}");
        }
    }
}
