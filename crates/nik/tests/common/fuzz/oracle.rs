//! The FK oracle of `nik ik` (single answers and batch rows) and of
//! `robot show --urdf` round trips.

use super::*;

// --- The FK oracle of `nik ik` ------------------------------------------

/// The value of `flag` (`--flag V` or `--flag=V`) in `args`.
fn flag_value<'a>(args: &'a [String], flag: &str) -> Option<&'a str> {
    let eq = format!("{flag}=");
    for (i, a) in args.iter().enumerate() {
        if a == "--" {
            break;
        }
        if a == flag {
            return args.get(i + 1).map(String::as_str);
        }
        if let Some(v) = a.strip_prefix(&eq) {
            return Some(v);
        }
    }
    None
}

pub(crate) fn has_flag(args: &[String], flag: &str) -> bool {
    let eq = format!("{flag}=");
    args.iter()
        .take_while(|a| *a != "--")
        .any(|a| a == flag || a.starts_with(&eq))
}

fn numbers(text: &str) -> Option<Vec<f64>> {
    text.split(',')
        .map(|s| s.trim().parse::<f64>().ok())
        .collect()
}

/// `nik robot show ROBOT --urdf`: the URDF printed is the same arm (FK
/// at seeded joints within 1e-9 m and rad).
pub(crate) fn check_urdf_export(case: &Case, stdout: &str) -> Vec<(Finding, String)> {
    let mut findings = Vec::new();
    let Ok(original) = oracle_robot(&case.args[1..]) else {
        return findings;
    };
    let exported = match Robot::from_urdf_str(stdout, "the exported URDF", None, None) {
        Ok(r) => r,
        Err(e) => {
            findings.push((
                Finding::RoundTrip,
                format!("robot show --urdf printed a URDF that does not load: {e}"),
            ));
            return findings;
        }
    };
    if exported.dof() != original.dof() {
        findings.push((
            Finding::RoundTrip,
            format!(
                "robot show --urdf: {} joints exported for {}",
                exported.dof(),
                original.dof()
            ),
        ));
        return findings;
    }
    let mut rng = Rng(case.index as u64);
    for _ in 0..5 {
        let q: Vec<f64> = original
            .limits()
            .map(|(lo, hi)| rng.range(lo, hi))
            .collect();
        let (Ok(a), Ok(b)) = (original.fk_pose(&q), exported.fk_pose(&q)) else {
            continue;
        };
        let d = (0..3)
            .map(|k| (a.translation[k] - b.translation[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        let r = angle_between(&a.rotation, &b.rotation);
        if d > 1e-9 * (1.0 + a.translation.iter().map(|v| v.abs()).sum::<f64>()) || r > 1e-9 {
            findings.push((
                Finding::RoundTrip,
                format!("robot show --urdf: FK at {q:?} differs by {d:e} m, {r:e} rad"),
            ));
            break;
        }
    }
    findings
}

/// The robot of a command line `COMMAND ROBOT ...`, loaded here.
fn oracle_robot(args: &[String]) -> Result<Robot, String> {
    let name = args.get(1).ok_or("no robot")?;
    let base = flag_value(args, "--base");
    let tip = flag_value(args, "--tip");
    if name.to_lowercase().ends_with(".urdf") {
        Robot::from_urdf_file(Path::new(name), base, tip).map_err(|e| e.to_string())
    } else {
        Robot::load(name).map_err(|e| e.to_string())
    }
}

/// What `converged` promises for `kind`: the FK residuals (m, rad) an
/// answer it calls converged is within; `None` where the solver is a
/// direct one that makes no such promise (a network alone, in the single
/// form; the position network's fixed refinement steps).
/// What a `converged` answer promises: the tolerances the flags give, or
/// the registry's defaults for the solver and kind of target (the
/// registry is the definition under test; its defaults are checked
/// against the numbers in nik-infer's own tests).
fn promised(
    kind: SolverKind,
    pose: bool,
    single: bool,
    (tol_m, tol_rad): (Option<f64>, Option<f64>),
) -> Option<(f64, f64)> {
    let target = if pose {
        nik_infer::Target::Pose
    } else {
        nik_infer::Target::Position
    };
    let (default_m, default_rad) = kind.default_tolerances(target);
    let (tol_m, tol_rad) = (tol_m.unwrap_or(default_m), tol_rad.unwrap_or(default_rad));
    match kind {
        SolverKind::Net if single => None,
        SolverKind::NetRefine if single && !pose => None,
        SolverKind::Analytic => Some((1e-8, tol_rad)),
        _ => Some((tol_m, tol_rad)),
    }
}

fn within(value: f64, tol: f64) -> bool {
    value <= tol * (1.0 + 1e-6) + 1e-12
}

fn close(claimed: f64, measured: f64) -> bool {
    (claimed - measured).abs() <= 1e-9 + 1e-6 * measured.abs()
}

/// One answer checked against FK: (residual m, residual rad or None).
struct Checked {
    m: f64,
    rad: Option<f64>,
}

fn fk_check(
    robot: &Robot,
    q: &[f64],
    position: [f64; 3],
    orientation: Option<&Pose>,
    what: &str,
    findings: &mut Vec<(Finding, String)>,
) -> Option<Checked> {
    if q.len() != robot.dof() {
        findings.push((
            Finding::BadSummary,
            format!("{what}: {} joints for a {}-joint arm", q.len(), robot.dof()),
        ));
        return None;
    }
    if q.iter().any(|v| !v.is_finite()) {
        findings.push((Finding::NonFinite, format!("{what}: joints {q:?}")));
        return None;
    }
    if let Some((i, v)) = robot.limit_violation(q, 1e-9) {
        let (lo, hi) = robot.limit(i);
        findings.push((
            Finding::OutsideLimits,
            format!("{what}: joint {} = {v} outside [{lo}, {hi}]", i + 1),
        ));
    }
    let reached = match robot.fk_pose(q) {
        Ok(p) => p,
        Err(e) => {
            findings.push((Finding::BadSummary, format!("{what}: FK refused: {e}")));
            return None;
        }
    };
    checked_one();
    let d = (0..3)
        .map(|k| (reached.translation[k] - position[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    Some(Checked {
        m: d,
        rad: orientation.map(|o| angle_between(&o.rotation, &reached.rotation)),
    })
}

fn check_claims(
    c: &Checked,
    claimed_m: Option<f64>,
    claimed_rad: Option<f64>,
    converged: bool,
    promise: Option<(f64, f64)>,
    what: &str,
    findings: &mut Vec<(Finding, String)>,
) {
    match claimed_m {
        Some(r) if !close(r, c.m) => findings.push((
            Finding::WrongResidual,
            format!("{what}: residual_m {r:e} claimed, FK gives {:e}", c.m),
        )),
        None => findings.push((
            Finding::WrongResidual,
            format!("{what}: no residual_m (FK gives {:e})", c.m),
        )),
        _ => {}
    }
    if let Some(rad) = c.rad {
        match claimed_rad {
            Some(r) if !close(r, rad) => findings.push((
                Finding::WrongResidual,
                format!("{what}: residual_rad {r:e} claimed, FK gives {rad:e}"),
            )),
            None => findings.push((
                Finding::WrongResidual,
                format!("{what}: no residual_rad for a pose target (FK gives {rad:e})"),
            )),
            _ => {}
        }
    }
    if converged && let Some((tm, tr)) = promise {
        let bad_m = !within(c.m, tm);
        let bad_rad = c.rad.is_some_and(|r| !within(r, tr));
        if bad_m || bad_rad {
            findings.push((
                Finding::FalseConverged,
                format!(
                    "{what}: converged, but FK misses by {:e} m{} (tolerance {tm:e} m{})",
                    c.m,
                    c.rad.map(|r| format!(", {r:e} rad")).unwrap_or_default(),
                    if c.rad.is_some() {
                        format!(", {tr:e} rad")
                    } else {
                        String::new()
                    }
                ),
            ));
        }
    }
}

/// The FK oracle of a successful `nik ik`.
pub(crate) fn check_ik(case: &Case, stdout: &str, stderr: &str) -> Vec<(Finding, String)> {
    let args = &case.args;
    let mut findings = Vec::new();
    let robot = match oracle_robot(args) {
        Ok(r) => r,
        Err(e) => {
            findings.push((
                Finding::SilentAcceptance,
                format!("nik ik succeeded on a robot that does not load here: {e}"),
            ));
            return findings;
        }
    };
    let parse = |flag: &str| flag_value(args, flag).and_then(|v| v.trim().parse::<f64>().ok());
    let tol_m = parse("--tolerance");
    let tol_rad = parse("--orientation-tolerance");
    let deg = has_flag(args, "--deg");
    let model = has_flag(args, "--model");
    let refine = has_flag(args, "--refine");
    let named = flag_value(args, "--solver").and_then(|s| s.parse::<SolverKind>().ok());
    let kind_for = |pose: bool| match (named, model) {
        (Some(k), _) => k,
        (None, true) if refine => SolverKind::NetRefine,
        (None, true) => SolverKind::Net,
        (None, false) if pose => SolverKind::Dls,
        (None, false) => SolverKind::exact_for(&robot),
    };
    if let Some(targets) = flag_value(args, "--targets") {
        let out = flag_value(args, "--out").unwrap_or_default();
        check_batch(
            case,
            &robot,
            Path::new(targets),
            Path::new(out),
            &kind_for,
            (tol_m, tol_rad),
            stdout,
            &mut findings,
        );
        return findings;
    }
    let Some(target) = flag_value(args, "--target").and_then(numbers) else {
        return findings;
    };
    if target.len() != 3 {
        return findings;
    }
    let position = [target[0], target[1], target[2]];
    let orientation = flag_value(args, "--orientation")
        .and_then(numbers)
        .filter(|q| q.len() == 4)
        .and_then(|q| Pose::from_quaternion(position, [q[0], q[1], q[2], q[3]]).ok());
    if has_flag(args, "--orientation") && orientation.is_none() {
        findings.push((
            Finding::SilentAcceptance,
            format!(
                "exit 0 with --orientation {:?}, which is not a quaternion",
                flag_value(args, "--orientation")
            ),
        ));
        return findings;
    }
    let pose = orientation.is_some();
    let kind = kind_for(pose);
    if !case.json {
        return findings;
    }
    let Ok(v) = serde_json::from_str::<serde_json::Value>(stdout) else {
        return findings;
    };
    let to_rad = |vals: &[f64]| -> Vec<f64> {
        vals.iter()
            .enumerate()
            .map(|(i, &x)| {
                if deg && i < robot.dof() && robot.turns(i) {
                    x.to_radians()
                } else {
                    x
                }
            })
            .collect()
    };
    let as_vec = |v: &serde_json::Value| -> Option<Vec<f64>> {
        v.as_array()?
            .iter()
            .map(serde_json::Value::as_f64)
            .collect()
    };
    if let Some(sols) = v.get("solutions").and_then(|s| s.as_array()) {
        if pose {
            findings.push((
                Finding::SilentAcceptance,
                "--all --orientation listed position branches, ignoring the orientation".into(),
            ));
        }
        for (k, s) in sols.iter().enumerate() {
            let Some(q) = as_vec(s) else { continue };
            let what = format!("branch {}", k + 1);
            if let Some(c) = fk_check(&robot, &to_rad(&q), position, None, &what, &mut findings)
                && !within(c.m, 1e-8)
            {
                findings.push((
                    Finding::FalseConverged,
                    format!("{what}: FK misses the target by {:e} m", c.m),
                ));
            }
        }
        return findings;
    }
    let Some(q) = v.get("joints").and_then(as_vec) else {
        findings.push((
            Finding::BadSummary,
            format!("no joints in the answer: {stdout}"),
        ));
        return findings;
    };
    let what = format!("the answer of {kind}");
    let Some(c) = fk_check(
        &robot,
        &to_rad(&q),
        position,
        orientation.as_ref(),
        &what,
        &mut findings,
    ) else {
        return findings;
    };
    let claimed_m = v.get("residual_m").and_then(serde_json::Value::as_f64);
    let claimed_rad = v.get("residual_rad").and_then(serde_json::Value::as_f64);
    let promise = promised(kind, pose, true, (tol_m, tol_rad));
    check_claims(
        &c,
        claimed_m,
        claimed_rad,
        true,
        promise,
        &what,
        &mut findings,
    );
    // A direct network answer may miss, but not silently.
    if promise.is_none() {
        let far = c.m > 1e-3 || c.rad.is_some_and(|r| r > 0.5f64.to_radians());
        if far && !stderr.contains("WARN") {
            findings.push((
                Finding::SilentAcceptance,
                format!(
                    "{what} misses by {:.3} mm{} without a warning",
                    c.m * 1e3,
                    c.rad
                        .map(|r| format!(" and {:.3}°", r.to_degrees()))
                        .unwrap_or_default()
                ),
            ));
        }
    }
    findings
}

/// A targets file as the oracle reads it: position, orientation.
type OracleTarget = ([f64; 3], Option<[f64; 4]>);

fn read_oracle_targets(path: &Path) -> Option<Vec<OracleTarget>> {
    let text = std::fs::read_to_string(path).ok()?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()?
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let col = |n: &str| header.iter().position(|h| h == n);
    let (x, y, z) = (col("x")?, col("y")?, col("z")?);
    let quat = match (col("qx"), col("qy"), col("qz"), col("qw")) {
        (Some(a), Some(b), Some(c), Some(d)) => Some([a, b, c, d]),
        _ => None,
    };
    let mut out = Vec::new();
    for l in lines {
        let v: Vec<f64> = l
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .ok()?;
        let get = |i: usize| v.get(i).copied();
        let p = [get(x)?, get(y)?, get(z)?];
        let q = match quat {
            Some(c) => Some([get(c[0])?, get(c[1])?, get(c[2])?, get(c[3])?]),
            None => None,
        };
        out.push((p, q));
    }
    Some(out)
}

#[allow(clippy::too_many_arguments)]
fn check_batch(
    case: &Case,
    robot: &Robot,
    targets: &Path,
    out: &Path,
    kind_for: &dyn Fn(bool) -> SolverKind,
    (tol_m, tol_rad): (Option<f64>, Option<f64>),
    stdout: &str,
    findings: &mut Vec<(Finding, String)>,
) {
    let resolve = |p: &Path| {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            case.dir.join(p)
        }
    };
    let Some(targets) = read_oracle_targets(&resolve(targets)) else {
        return;
    };
    let pose = targets.iter().any(|t| t.1.is_some());
    let kind = kind_for(pose);
    let promise = promised(kind, pose, false, (tol_m, tol_rad));
    let Ok(text) = std::fs::read_to_string(resolve(out)) else {
        findings.push((
            Finding::BadSummary,
            format!("exit 0 but the answers {} do not read", out.display()),
        ));
        return;
    };
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let n = robot.dof();
    let want: Vec<String> = (1..=n)
        .map(|k| format!("q{k}"))
        .chain(["residual_m", "residual_rad", "converged", "us"].map(String::from))
        .collect();
    if header != want {
        findings.push((
            Finding::BadSummary,
            format!("answers header {header:?}, expected {want:?}"),
        ));
        return;
    }
    let rows: Vec<&str> = lines.collect();
    if rows.len() != targets.len() {
        findings.push((
            Finding::BadSummary,
            format!("{} answer rows for {} targets", rows.len(), targets.len()),
        ));
        return;
    }
    let mut converged_rows = 0;
    for (k, (row, (position, quat))) in rows.iter().zip(&targets).enumerate() {
        let what = format!("answers row {} ({kind})", k + 1);
        let cells: Vec<&str> = row.split(',').collect();
        if cells.len() != n + 4 {
            findings.push((Finding::BadSummary, format!("{what}: `{row}`")));
            continue;
        }
        let opt = |s: &str| -> Option<f64> { s.parse().ok() };
        let converged = match cells[n + 2] {
            "true" => true,
            "false" => false,
            other => {
                findings.push((
                    Finding::BadSummary,
                    format!("{what}: converged = `{other}`"),
                ));
                continue;
            }
        };
        if converged {
            converged_rows += 1;
        }
        let joints: Option<Vec<f64>> = cells[..n].iter().map(|s| opt(s)).collect();
        let Some(q) = joints else {
            if converged {
                findings.push((
                    Finding::FalseConverged,
                    format!("{what}: converged without joints: `{row}`"),
                ));
            }
            continue;
        };
        let orientation = quat.and_then(|q| Pose::from_quaternion(*position, q).ok());
        if let Some(c) = fk_check(robot, &q, *position, orientation.as_ref(), &what, findings) {
            check_claims(
                &c,
                opt(cells[n]),
                opt(cells[n + 1]),
                converged,
                promise,
                &what,
                findings,
            );
        }
    }
    // The summary counts the converged rows, no others.
    let (sn, solved, rate) = if case.json {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(stdout) else {
            return;
        };
        (
            v["n"].as_u64().map(|x| x as usize),
            v["solved"].as_u64().map(|x| x as usize),
            v["success_rate"].as_f64(),
        )
    } else {
        // "S of N targets solved (P %), ..."
        let w: Vec<&str> = stdout.split_whitespace().collect();
        (
            w.get(2).and_then(|s| s.parse().ok()),
            w.first().and_then(|s| s.parse().ok()),
            w.get(5)
                .and_then(|s| s.trim_start_matches('(').parse::<f64>().ok())
                .map(|p| p / 100.0),
        )
    };
    let rate_ok = rate.is_some_and(|r| {
        let want = converged_rows as f64 / rows.len().max(1) as f64;
        (r - want).abs() <= if case.json { 1e-12 } else { 5e-5 }
    });
    if sn != Some(rows.len()) || solved != Some(converged_rows) || !rate_ok {
        findings.push((
            Finding::BadSummary,
            format!(
                "summary n {sn:?}, solved {solved:?}, rate {rate:?} for {} rows of which {converged_rows} converged",
                rows.len()
            ),
        ));
    }
}

// --- The verdict oracle of `nik check` ------------------------------------

/// `nik check … --json`: a verdict that agrees with itself — colliding
/// exactly when the smallest distance is within the margin it states and
/// pairs are named, the closest pair given exactly when a distance is;
/// a batch: one verdict row per joints row, each as consistent.
pub(crate) fn check_verdict(case: &Case, stdout: &str) -> Vec<(Finding, String)> {
    let mut out = Vec::new();
    let bad = |what: String| (Finding::WrongVerdict, what);
    if let (Some(joints), Some(verdicts)) = (
        flag_value(&case.args, "--joints"),
        flag_value(&case.args, "--out"),
    ) {
        let rows_in = std::fs::read_to_string(joints)
            .map(|t| t.lines().filter(|l| !l.trim().is_empty()).count())
            .unwrap_or(0);
        let Ok(text) = std::fs::read_to_string(verdicts) else {
            return vec![bad(format!("exit 0 but {verdicts} does not read"))];
        };
        let rows: Vec<&str> = text.lines().collect();
        if rows.len() != rows_in || rows.first() != Some(&"in_collision,min_distance_m,pair") {
            out.push(bad(format!(
                "{} verdict lines for {rows_in} joints lines",
                rows.len()
            )));
        }
        let margin: f64 = flag_value(&case.args, "--collision-margin")
            .and_then(|m| m.parse().ok())
            .unwrap_or(0.005);
        for row in rows.iter().skip(1) {
            let cells: Vec<&str> = row.split(',').collect();
            let d: Option<f64> = cells.get(1).and_then(|c| c.parse().ok());
            let hit = cells.first() == Some(&"true");
            if cells.len() != 3 || hit != d.is_some_and(|d| d <= margin) {
                out.push(bad(format!("row `{row}` at margin {margin}")));
            }
        }
        return out;
    }
    if !case.json {
        return out;
    }
    let Ok(v) = serde_json::from_str::<serde_json::Value>(stdout.trim()) else {
        return vec![bad(format!("not one JSON object: {stdout}"))];
    };
    let hit = v["in_collision"].as_bool();
    let margin = v["margin_m"].as_f64();
    let d = v["min_distance_m"].as_f64();
    let colliding = v["colliding"].as_array().map(Vec::len);
    let (Some(hit), Some(margin), Some(n)) = (hit, margin, colliding) else {
        return vec![bad(format!("fields missing: {v}"))];
    };
    let within = d.is_some_and(|d| d <= margin);
    if hit != within || hit != (n > 0) || d.is_some() != v["closest_pair"].is_array() {
        out.push(bad(format!("inconsistent verdict {v}")));
    }
    out
}
