//! The ways to break a generated arm's URDF (structure or text), each
//! marked as what must be refused.

use super::arms::{Arm, Joint};
use super::*;

/// One way to break the arm's file (the structure, or the text: then
/// returned). Marks what must be refused.
pub(crate) fn break_urdf(
    b: &mut Builder,
    arm: &mut Arm,
    chain: &[usize],
    ends: &mut Vec<String>,
) -> Option<Vec<u8>> {
    let u = &mut arm.urdf;
    let pick = chain[b.rng.below(chain.len())];
    let jname = u.joints[pick].name.clone();
    let stiff: Vec<usize> = chain
        .iter()
        .copied()
        .filter(|&j| u.joints[j].kind != "continuous")
        .collect();
    match b.rng.below(22) {
        // Numbers of a moving joint.
        0 => {
            let (v, c) = *b.rng.pick(&[
                ("nan 0 0", Absurd),
                ("0 inf 0", Absurd),
                ("1e308 0 0", Absurd),
                ("0 0 -1e308", Absurd),
                ("1e400 0 0", Absurd),
                ("0.1 0.2", Absurd),
                ("0.1 abc 0", Absurd),
                ("1e3 0 0", Absurd),
                ("-0 1e-320 0", Fine),
                ("300 0 0", Fine),
            ]);
            u.joints[pick].xyz = v.into();
            if c == Absurd {
                b.mark_naming(format!("origin xyz=\"{v}\" of {jname}"), &jname);
            }
        }
        1 => {
            let (v, c) = *b.rng.pick(&[
                ("0 0 1e308", Absurd),
                ("1e20 0 0", Absurd),
                ("nan 0 0", Absurd),
                ("0 -inf 0", Absurd),
                ("0 0", Absurd),
                ("0 0 100", Fine),
                ("7 -7 3", Fine),
            ]);
            u.joints[pick].rpy = v.into();
            if c == Absurd {
                b.mark_naming(format!("origin rpy=\"{v}\" of {jname}"), &jname);
            }
        }
        2 => {
            let (v, c, word) = *b.rng.pick(&[
                ("0 0 0", Absurd, ""),
                ("1e308 0 0", Absurd, "1e308"),
                ("1e200 1e200 0", Absurd, "1e200"),
                ("nan 0 0", Absurd, ""),
                ("1e-300 0 0", Fine, ""),
                ("1 0", Absurd, ""),
                ("x y z", Absurd, ""),
                ("1e-5 0 0", Fine, ""),
                ("1 1 1", Fine, ""),
            ]);
            u.joints[pick].axis = Some(v.into());
            if c == Absurd {
                let word = if word.is_empty() {
                    jname.as_str()
                } else {
                    word
                };
                b.mark_naming(format!("axis xyz=\"{v}\" of {jname}"), word);
            }
        }
        3 if !stiff.is_empty() => {
            let j = stiff[b.rng.below(stiff.len())];
            let jn = u.joints[j].name.clone();
            let prismatic = u.joints[j].kind == "prismatic";
            let (lo, hi, c) = *b.rng.pick(&[
                ("1", "-1", Absurd),
                ("nan", "1", Absurd),
                ("-1", "1e308", Absurd),
                (if prismatic { "-1000" } else { "-20" }, "0", Absurd),
                ("0.5", "0.5", Fine),
            ]);
            u.joints[j].limit = Some((Some(lo.into()), Some(hi.into())));
            if c == Absurd {
                b.mark_naming(format!("limit lower=\"{lo}\" upper=\"{hi}\" of {jn}"), &jn);
            }
        }
        4 if !stiff.is_empty() => {
            let j = stiff[b.rng.below(stiff.len())];
            let jn = u.joints[j].name.clone();
            if b.rng.chance(50) {
                u.joints[j].limit = None;
                b.mark_naming(format!("no <limit> on {jn}"), &jn);
            } else {
                // No lower/upper: URDF's defaults (0, 0).
                u.joints[j].limit = Some((None, None));
            }
        }
        5 => {
            let t = *b.rng.pick(&["planar", "floating", "ball", ""]);
            u.joints[pick].kind = t.into();
            b.mark_naming(format!("a {t:?} joint {jname} on the chain"), &jname);
        }
        6 => {
            u.joints[pick].mimic = Some(u.joints[chain[0]].name.clone());
            b.mark_naming(format!("a mimic joint {jname} on the chain"), &jname);
        }
        7 => {
            // A joint naming a link the file does not define.
            let j = b.rng.below(u.joints.len());
            if b.rng.chance(50) {
                u.joints[j].child = "ghost_link".into();
            } else {
                u.joints[j].parent = "ghost_link".into();
            }
            b.mark_naming("a joint naming a missing link", "ghost_link");
        }
        8 => {
            // A chain link's <link> element missing.
            let l = u.joints[pick].child.clone();
            u.links.retain(|x| *x != l);
            b.mark_naming(format!("link {l} used but not defined"), &l);
        }
        9 | 10 => {
            // A joint cycle of two links below nothing, or a self loop; the
            // base inside it (the walk from there never ends) or not.
            let self_loop = b.rng.chance(40);
            u.links.extend(["loop_a".to_string(), "loop_b".to_string()]);
            let edge = |name: &str, p: &str, c: &str| Joint {
                name: name.into(),
                kind: "revolute".into(),
                parent: p.into(),
                child: c.into(),
                xyz: "0 0 0.1".into(),
                rpy: "0 0 0".into(),
                axis: Some("0 0 1".into()),
                limit: Some((Some("-1".into()), Some("1".into()))),
                mimic: None,
                inner: String::new(),
            };
            if self_loop {
                u.joints.push(edge("spin", "loop_a", "loop_a"));
                u.joints.push(edge("tail", "loop_a", "loop_b"));
            } else {
                u.joints.push(edge("there", "loop_a", "loop_b"));
                u.joints.push(edge("back", "loop_b", "loop_a"));
            }
            match b.rng.below(3) {
                0 => {
                    ends.retain(|_| false);
                    ends.extend(["--base".into(), "loop_a".into()]);
                }
                1 => {
                    ends.retain(|_| false);
                    ends.extend(["--tip".into(), "loop_b".into()]);
                }
                _ => {}
            }
            b.mark(
                Absurd,
                if self_loop {
                    "a joint whose parent is its child"
                } else {
                    "joints that form a cycle"
                },
            );
        }
        11 => {
            // Deeply nested unknown elements (a stack-depth test): what
            // nik does with them is its choice, but it must not crash.
            let depth = *b.rng.pick(&[20_000usize, 100_000]);
            let mut junk = String::with_capacity(depth * 8);
            for _ in 0..depth {
                junk.push_str("<n>");
            }
            for _ in 0..depth {
                junk.push_str("</n>");
            }
            junk.push('\n');
            if b.rng.chance(50) {
                u.junk = junk;
            } else {
                u.joints[pick].inner = junk;
            }
        }
        12 => {
            // An entity bomb.
            u.prolog = "<?xml version=\"1.0\"?>\n<!DOCTYPE robot [\n <!ENTITY a \"aaaaaaaaaa\">\n <!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;\">\n <!ENTITY c \"&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;\">\n <!ENTITY d \"&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;\">\n <!ENTITY e \"&d;&d;&d;&d;&d;&d;&d;&d;&d;&d;\">\n <!ENTITY f \"&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;\">\n <!ENTITY g \"&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;\">\n <!ENTITY h \"&g;&g;&g;&g;&g;&g;&g;&g;&g;&g;\">\n]>\n".into();
            let text = u.render().replacen("name=\"fuzz-arm\"", "name=\"&h;\"", 1);
            return Some(text.into_bytes());
        }
        13 => {
            // Too many moving joints.
            let extra = 17 + b.rng.below(24);
            let mut at = arm.tip.clone();
            for k in 0..extra {
                let child = format!("extra{k}");
                u.links.push(child.clone());
                u.joints.push(Joint {
                    name: format!("extra_joint_{k}"),
                    kind: "revolute".into(),
                    parent: at.clone(),
                    child: child.clone(),
                    xyz: "0 0 0.05".into(),
                    rpy: "0 0 0".into(),
                    axis: Some("0 1 0".into()),
                    limit: Some((Some("-1".into()), Some("1".into()))),
                    mimic: None,
                    inner: String::new(),
                });
                at = child;
            }
            if let Some(i) = ends.iter().position(|e| e == "--tip") {
                ends[i + 1] = at.clone();
            }
            b.mark_naming(format!("{} moving joints", chain.len() + extra), "16");
        }
        14 => {
            // A 64 KiB name (the chain joint's or a link's).
            let long = "n".repeat(65_536 + b.rng.below(100));
            if b.rng.chance(70) {
                u.joints[pick].name = long;
            } else {
                u.name = long;
            }
        }
        15 => {
            // Malformed text.
            let text = u.render();
            let (t, what) = match b.rng.below(6) {
                0 => {
                    let mut cut = b.rng.below(text.len().saturating_sub(12).max(1));
                    while !text.is_char_boundary(cut) {
                        cut -= 1;
                    }
                    (text[..cut].to_string(), "a truncated file")
                }
                1 => (
                    text.replacen("<link name=\"world\"/>", "<link name=\"world\">", 1),
                    "an unclosed element",
                ),
                2 => (
                    text.replacen("name=\"fuzz-arm\"", "name=\"&bogus;\"", 1),
                    "an undefined entity",
                ),
                3 => (String::new(), "an empty file"),
                4 => (
                    text.replacen("<robot", "<robo", 1)
                        .replacen("</robot>", "</robo>", 1),
                    "a root element other than <robot>",
                ),
                _ => (
                    text.replacen("<link", "<link\u{1} ", 1),
                    "a control character",
                ),
            };
            b.mark(Absurd, what);
            return Some(t.into_bytes());
        }
        16 => {
            // Not UTF-8.
            let mut bytes = u.render().into_bytes();
            let at = bytes.len() / 2;
            bytes.splice(at..at, [0xff, 0xfe, 0xc0]);
            b.mark(Absurd, "a URDF that is not UTF-8");
            return Some(bytes);
        }
        17 => {
            // Duplicates and two roots.
            match b.rng.below(3) {
                0 => {
                    let l = u.links[b.rng.below(u.links.len())].clone();
                    u.links.push(l.clone());
                    b.mark_naming(format!("link {l} defined twice"), &l);
                }
                1 => {
                    let j = u.joints[pick].clone();
                    let mut dup = u.joints[chain[0]].clone();
                    dup.name = j.name.clone();
                    if chain[0] != pick {
                        u.joints[chain[0]] = dup;
                        b.mark_naming(format!("joint {} defined twice", j.name), &j.name);
                    }
                }
                _ => {
                    u.links.push("second_root".into());
                    b.mark_naming("two root links", "second_root");
                }
            }
        }
        18 => {
            // --base / --tip that cannot be.
            ends.retain(|_| false);
            let (flags, what, word): (Vec<&str>, &str, &str) = match b.rng.below(4) {
                0 => (
                    vec!["--base", "nowhere"],
                    "--base naming no link",
                    "nowhere",
                ),
                1 => (vec!["--tip", "nowhere"], "--tip naming no link", "nowhere"),
                2 => (vec!["--tip", "world"], "--tip at the base", "world"),
                _ => (
                    vec!["--base", "LAST", "--tip", "world"],
                    "--tip above --base",
                    "world",
                ),
            };
            for f in flags {
                ends.push(if f == "LAST" {
                    arm.tip.clone()
                } else {
                    f.into()
                });
            }
            b.mark_naming(what, word);
        }
        19 => {
            // A byte-level corruption (may be harmless).
            let text = u.render();
            let p = b.corrupt_bytes(text.into_bytes(), "urdf");
            return Some(std::fs::read(&p).unwrap());
        }
        20 => {
            // Mimic, planar and floating joints off the chain are fine.
            u.links.push("aside".into());
            u.joints.push(Joint {
                name: "aside_joint".into(),
                kind: b.rng.pick(&["floating", "planar", "revolute"]).to_string(),
                parent: "world".into(),
                child: "aside".into(),
                xyz: "0 0 0".into(),
                rpy: "0 0 0".into(),
                axis: None,
                limit: Some((Some("-1".into()), Some("1".into()))),
                mimic: Some(u.joints[chain[0]].name.clone()),
                inner: String::new(),
            });
            if !ends.iter().any(|e| e == "--tip") && arm.branches.is_empty() {
                ends.extend(["--tip".into(), arm.tip.clone()]);
            }
        }
        _ => {
            // A huge file: 100,000 links and fixed joints off the chain.
            let mut text = u.render();
            let close = text.rfind("</robot>").unwrap_or(text.len());
            let mut extra = String::with_capacity(100_000 * 120);
            for k in 0..100_000 {
                let _ = writeln!(
                    extra,
                    "<link name=\"x{k}\"/><joint name=\"xj{k}\" type=\"fixed\"><parent link=\"{}\"/><child link=\"x{k}\"/></joint>",
                    if k == 0 {
                        "world".to_string()
                    } else {
                        format!("x{}", k - 1)
                    }
                );
            }
            text.insert_str(close, &extra);
            if !ends.iter().any(|e| e == "--tip") && arm.branches.is_empty() {
                ends.extend(["--tip".into(), arm.tip.clone()]);
            }
            return Some(text.into_bytes());
        }
    }
    None
}
