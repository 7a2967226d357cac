//! The runner of one case: under a memory limit and a timeout, judged for
//! panics, aborts, hangs, messages, files left behind and non-finite output.

use super::oracle::{check_ik, check_urdf_export, check_verdict, has_flag};
use super::*;

/// Everything under `dir`: kind, size, content hash, link target.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, String> {
    fn walk(dir: &Path, out: &mut BTreeMap<PathBuf, String>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            let Ok(meta) = std::fs::symlink_metadata(&p) else {
                continue;
            };
            let ft = meta.file_type();
            let desc = if ft.is_symlink() {
                format!("link -> {}", std::fs::read_link(&p).unwrap().display())
            } else if ft.is_dir() {
                walk(&p, out);
                "dir".into()
            } else if ft.is_fifo() {
                "fifo".into()
            } else if ft.is_file() {
                let bytes = std::fs::read(&p).unwrap_or_default();
                let mut h: u64 = 0xcbf2_9ce4_8422_2325;
                for b in &bytes {
                    h = (h ^ *b as u64).wrapping_mul(0x100_0000_01b3);
                }
                format!("file {} {h:016x}", bytes.len())
            } else {
                "other".into()
            };
            out.insert(p, desc);
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, &mut out);
    out
}

/// Non-finite numbers in text: `NaN`, `inf`, `infinity` as words.
pub fn non_finite_words(text: &str) -> Option<String> {
    text.split(|c: char| {
        !(c.is_ascii_alphanumeric() || c == '_' || c == '.' || c == '-' || c == '+')
    })
    .map(|w| w.trim_matches(|c| c == '.' || c == '+' || c == '-'))
    .find(|w| {
        let l = w.to_ascii_lowercase();
        l == "nan" || l == "inf" || l == "infinity"
    })
    .map(str::to_string)
}

/// A JSON `null` or a non-finite string where a number belongs.
pub fn json_non_finite(v: &serde_json::Value, at: &str) -> Option<String> {
    // A model's training record holds its settings, and an unset optional
    // one (no EMA, the optimizer's default rate, no fresh rows) is null:
    // not a number that went non-finite (a non-finite setting is refused
    // before training).
    let unset_setting = at.starts_with("$.training.") && at.matches('.').count() == 2;
    match v {
        serde_json::Value::Null if unset_setting => None,
        serde_json::Value::Null => Some(format!("{at} is null")),
        serde_json::Value::String(s) if non_finite_words(s).is_some() && s.len() < 12 => {
            Some(format!("{at} is \"{s}\""))
        }
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| json_non_finite(x, &format!("{at}[{i}]"))),
        serde_json::Value::Object(o) => o
            .iter()
            .find_map(|(k, x)| json_non_finite(x, &format!("{at}.{k}"))),
        _ => None,
    }
}

/// Checks a file a successful command wrote.
fn check_written(path: &Path, command: &str) -> Option<String> {
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
    match ext.as_deref() {
        Some("csv") | Some("md") | Some("toml") | Some("svg") | Some("urdf") => {
            let text = std::fs::read_to_string(path).ok()?;
            if ext.as_deref() == Some("svg") {
                return None;
            }
            non_finite_words(&text).map(|w| format!("{} holds `{w}`", path.display()))
        }
        Some("json") => {
            let text = std::fs::read_to_string(path).ok()?;
            match serde_json::from_str::<serde_json::Value>(&text) {
                Ok(v) => json_non_finite(&v, "$").map(|w| format!("{}: {w}", path.display())),
                Err(e) => Some(format!("{} is not JSON: {e}", path.display())),
            }
        }
        // A dataset written by `nik dataset` reads back (a prediction
        // table has other columns).
        Some("parquet") if command == "dataset" => nik_data::read(path)
            .err()
            .map(|e| format!("{} does not read back: {e}", path.display())),
        Some("nikm") => nik_infer::Model::load(path)
            .err()
            .map(|e| format!("{} does not load: {e}", path.display())),
        _ => None,
    }
}

pub struct Outcome {
    pub findings: Vec<(Finding, String)>,
    pub ok: bool,
}

pub fn run_case(case: &Case) -> Outcome {
    let before = snapshot(&case.dir);
    let started = Instant::now();
    let mut child = Command::new("prlimit")
        // 8 GB of address space: a huge allocation fails in the process
        // (an abort, reported) instead of taking the machine's memory.
        .arg("--as=8000000000")
        .arg("--")
        .arg(nik_bin())
        .args(&case.args)
        .current_dir(&case.dir)
        .env("NIK_LOG", "warn")
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("prlimit (util-linux) runs nik");
    // Read both pipes on threads so a chatty child cannot block.
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut so, &mut v).ok();
        v
    });
    let t_err = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut se, &mut v).ok();
        v
    });
    let mut hung = false;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > TIMEOUT {
            hung = true;
            child.kill().ok();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stdout = String::from_utf8_lossy(&t_out.join().unwrap()).into_owned();
    let stderr = String::from_utf8_lossy(&t_err.join().unwrap()).into_owned();
    let mut findings = Vec::new();
    let short = |s: &str| s.chars().take(300).collect::<String>();
    if hung {
        findings.push((Finding::Hang, format!("still running after {TIMEOUT:?}")));
    } else if let Some(sig) = status.signal() {
        findings.push((
            Finding::Abort,
            format!("killed by signal {sig}: {}", short(&stderr)),
        ));
    }
    let panicked = stderr.contains("panicked");
    if panicked {
        // The panic's line and message, not the backtrace.
        let at = stderr.find("panicked").unwrap_or(0);
        let from = stderr[..at].rfind('\n').map_or(0, |i| i + 1);
        let what: String = stderr[from..]
            .lines()
            .take(2)
            .collect::<Vec<_>>()
            .join(" / ");
        findings.push((Finding::Panic, short(&what)));
    }
    let ok = status.success();
    let exited = !hung && status.signal().is_none();
    if !ok && exited && !panicked && (!stderr.contains("error") || stderr.trim().is_empty()) {
        findings.push((
            Finding::NoMessage,
            format!("exit {status}, stderr `{}`", short(&stderr)),
        ));
    }
    // A refusal names what it refuses: checked where the case's one
    // hostile choice says what its message must name.
    if !ok
        && exited
        && case.hostile == 1
        && case.marks.len() == 1
        && let Some(word) = &case.marks[0].names
        && !stderr.to_lowercase().contains(&word.to_lowercase())
    {
        findings.push((
            Finding::VagueMessage,
            format!(
                "refused {} without naming `{word}`: {}",
                case.marks[0].what,
                short(&stderr)
            ),
        ));
    }
    let after = snapshot(&case.dir);
    if !ok {
        let mut changes = Vec::new();
        for (p, d) in &after {
            match before.get(p) {
                None => changes.push(format!("new {} ({d})", p.display())),
                Some(b) if b != d => changes.push(format!("changed {} ({b} -> {d})", p.display())),
                _ => {}
            }
        }
        for p in before.keys().filter(|p| !after.contains_key(*p)) {
            changes.push(format!("removed {}", p.display()));
        }
        if !changes.is_empty() {
            findings.push((Finding::OutputLeft, changes.join("; ")));
        }
    } else {
        if case.json {
            let mut bad = None;
            let docs: Vec<&str> = if stdout.trim_start().starts_with('{')
                && stdout.lines().count() > 1
                && stdout.lines().all(|l| l.trim_start().starts_with('{'))
            {
                stdout.lines().collect()
            } else {
                vec![stdout.as_str()]
            };
            for d in docs {
                match serde_json::from_str::<serde_json::Value>(d) {
                    Ok(v) => {
                        if let Some(w) = json_non_finite(&v, "$") {
                            bad = Some(format!("stdout JSON: {w}"));
                        }
                    }
                    Err(e) => bad = Some(format!("stdout is not JSON ({e}): {}", short(&stdout))),
                }
            }
            if let Some(b) = bad {
                findings.push((Finding::NonFinite, b));
            }
        } else if let Some(w) = non_finite_words(&stdout) {
            findings.push((
                Finding::NonFinite,
                format!("stdout holds `{w}`: {}", short(&stdout)),
            ));
        }
        for (p, d) in &after {
            if d.starts_with("file")
                && before.get(p) != Some(d)
                && let Some(w) = check_written(p, &case.args[0])
            {
                findings.push((Finding::NonFinite, w));
            }
        }
        let absurd: Vec<&str> = case
            .marks
            .iter()
            .filter(|m| m.class == Absurd)
            .map(|m| m.what.as_str())
            .collect();
        let clamp: Vec<&str> = case
            .marks
            .iter()
            .filter(|m| m.class == Clamp)
            .map(|m| m.what.as_str())
            .collect();
        if !absurd.is_empty() {
            findings.push((
                Finding::SilentAcceptance,
                format!("exit 0 with {}", absurd.join(", ")),
            ));
        } else if !clamp.is_empty() && !stderr.contains("WARN") {
            findings.push((
                Finding::SilentAcceptance,
                format!("exit 0 without a warning for {}", clamp.join(", ")),
            ));
        }
        if case.args.len() > 2
            && case.args[0] == "robot"
            && case.args[1] == "show"
            && has_flag(&case.args, "--urdf")
        {
            findings.extend(check_urdf_export(case, &stdout));
        }
        if case.args.first().is_some_and(|a| a == "check") {
            findings.extend(check_verdict(case, &stdout));
        }
        if case.args.first().is_some_and(|a| a == "ik") {
            let checked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                check_ik(case, &stdout, &stderr)
            }));
            match checked {
                Ok(f) => findings.extend(f),
                Err(_) => findings.push((
                    Finding::BadSummary,
                    "the FK oracle panicked on this answer (see the test's stderr)".into(),
                )),
            }
        }
    }
    // A batch's rows share their fault: two of a kind, then a count.
    let mut kept: Vec<(Finding, String)> = Vec::new();
    let mut more: BTreeMap<Finding, usize> = BTreeMap::new();
    for (f, d) in findings {
        if kept.iter().filter(|(k, _)| *k == f).count() < 2 {
            kept.push((f, d));
        } else {
            *more.entry(f).or_default() += 1;
        }
    }
    for (f, n) in more {
        kept.push((f, format!("... and {n} more like these")));
    }
    let findings = kept;
    if std::env::var_os("NIK_FUZZ_VERBOSE").is_some() {
        eprintln!(
            "case {} exit {:?} {:.2}s: nik {}\n    {}",
            case.index,
            status.code(),
            started.elapsed().as_secs_f64(),
            case.args.join(" ").chars().take(400).collect::<String>(),
            stderr.lines().last().unwrap_or("")
        );
    }
    Outcome { findings, ok }
}
