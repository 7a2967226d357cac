//! The case builder: a generator's building blocks (hostile values drawn from
//! pools, corrupted copies of fixture files, output paths).

use super::*;

pub struct Builder<'a> {
    pub rng: &'a mut Rng,
    pub fix: &'a Fixtures,
    pub dir: PathBuf,
    pub args: Vec<String>,
    pub marks: Vec<Mark>,
    /// Hostile choices left for this case (so most cases have one, and
    /// one refusal does not hide what else would be wrong).
    pub budget: usize,
    pub hostile_used: usize,
    pub json: bool,
    pub label: Option<String>,
}

impl<'a> Builder<'a> {
    pub fn new(index: usize, rng: &'a mut Rng, fix: &'a Fixtures, root: &Path) -> Builder<'a> {
        let dir = root.join(format!("case-{index:04}"));
        std::fs::create_dir_all(&dir).unwrap();
        let mut b = Builder {
            rng,
            fix,
            dir,
            args: Vec::new(),
            marks: Vec::new(),
            budget: 0,
            hostile_used: 0,
            json: false,
            label: None,
        };
        // 15 % of the cases sane, 70 % with one hostile choice, 15 % with up to four.
        b.budget = match b.rng.below(100) {
            0..=14 => 0,
            15..=84 => 1,
            _ => 4,
        };
        b
    }

    /// A pinned case `label` (its folder `known-LABEL`): no random
    /// choices of its own; `hostile` says how many hostile values it has.
    pub fn pinned(
        label: &str,
        hostile: usize,
        rng: &'a mut Rng,
        fix: &'a Fixtures,
        root: &Path,
    ) -> Builder<'a> {
        let dir = root.join(format!("known-{label}"));
        std::fs::create_dir_all(&dir).unwrap();
        Builder {
            rng,
            fix,
            dir,
            args: Vec::new(),
            marks: Vec::new(),
            budget: 0,
            hostile_used: hostile,
            json: false,
            label: Some(label.to_string()),
        }
    }

    pub fn finish(self, index: usize) -> Case {
        Case {
            index,
            label: self.label,
            dir: self.dir,
            args: self.args,
            marks: self.marks,
            hostile: self.hostile_used,
            json: self.json,
        }
    }

    /// Whether to make a hostile choice now (`percent` when any is left).
    pub fn hostile(&mut self, percent: u64) -> bool {
        if self.budget > 0 && self.rng.chance(percent) {
            self.budget -= 1;
            self.hostile_used += 1;
            true
        } else {
            false
        }
    }
    pub fn arg(&mut self, a: impl Into<String>) {
        self.args.push(a.into());
    }
    pub fn mark(&mut self, class: Class, what: impl Into<String>) {
        if class != Fine {
            self.marks.push(Mark {
                class,
                what: what.into(),
                names: None,
            });
        }
    }
    /// An absurd choice whose refusal must name `word`.
    pub fn mark_naming(&mut self, what: impl Into<String>, word: impl Into<String>) {
        self.marks.push(Mark {
            class: Absurd,
            what: what.into(),
            names: Some(word.into()),
        });
    }
    /// A value from `pool` (mostly a sane one) for `what`.
    pub fn value(&mut self, pool: Pool, what: &str) -> String {
        let (v, c) = if self.hostile(35) {
            *self.rng.pick(pool)
        } else {
            pool[0]
        };
        self.mark(c, format!("{what} {v}"));
        v.to_string()
    }
    pub fn opt(&mut self, percent: u64, flag: &str, pool: Pool) {
        if self.rng.chance(percent) {
            let v = self.value(pool, flag);
            self.arg(flag);
            self.arg(v);
        }
    }
    pub fn list(&mut self, n: usize, pool: Pool, what: &str) -> String {
        (0..n)
            .map(|_| self.value(pool, what))
            .collect::<Vec<_>>()
            .join(",")
    }
    /// A corrupted copy of fixture `name` in the case folder.
    pub fn corrupt(&mut self, name: &str) -> String {
        let b = std::fs::read(self.fix.root.join(name)).unwrap();
        let ext = Path::new(name)
            .extension()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        self.corrupt_bytes(b, &ext)
    }
    /// `bytes` corrupted, in the case folder: bytes flipped, cut short or
    /// a number replaced by a hostile one. Its outcome is not fixed (the
    /// damage may be harmless), so it is marked Fine.
    pub fn corrupt_bytes(&mut self, mut b: Vec<u8>, ext: &str) -> String {
        for _ in 0..1 + self.rng.below(3) {
            match self.rng.below(4) {
                0 if !b.is_empty() => {
                    let i = self.rng.below(b.len());
                    b[i] ^= 1 << self.rng.below(8);
                }
                1 => {
                    let n = self.rng.below(b.len() + 1);
                    b.truncate(n);
                }
                _ => {
                    // Replace the k-th ASCII number with a hostile one.
                    let text = String::from_utf8_lossy(&b).into_owned();
                    let starts: Vec<usize> = text
                        .char_indices()
                        .filter(|&(i, c)| {
                            c.is_ascii_digit()
                                && (i == 0 || !text.as_bytes()[i - 1].is_ascii_alphanumeric())
                        })
                        .map(|(i, _)| i)
                        .collect();
                    if !starts.is_empty() && text.len() == b.len() {
                        let s = starts[self.rng.below(starts.len())];
                        let e = s + text[s..]
                            .find(|c: char| !(c.is_ascii_digit() || ".eE-+".contains(c)))
                            .unwrap_or(text.len() - s);
                        let with = self
                            .rng
                            .pick(&["1e308", "nan", "-inf", "-0", "1e999", "-1"]);
                        b.splice(s..e, with.bytes());
                    }
                }
            }
        }
        let out = self.dir.join(format!("corrupt-{}.{ext}", self.args.len()));
        std::fs::write(&out, b).unwrap();
        out.display().to_string()
    }
    /// A file of the case's own.
    pub fn write(&mut self, name: &str, bytes: impl AsRef<[u8]>) -> String {
        let p = self.dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.display().to_string()
    }
    /// An output path of extension `ext`: mostly a fresh file, else
    /// something that must not be replaced. `inputs` are this command's
    /// input files (one may come back as the output, copied into the case
    /// folder first so the fixture stays intact).
    pub fn out(&mut self, ext: &str, inputs: &mut [&mut String]) -> String {
        let fresh = self.dir.join(format!("out.{ext}"));
        let k = if self.hostile(40) {
            7 + self.rng.below(7)
        } else {
            0
        };
        match k {
            0..=6 => fresh.display().to_string(),
            // An existing output folder is fine.
            7 if ext == "d" => {
                let d = self.dir.join("dir.d");
                std::fs::create_dir(&d).unwrap();
                d.display().to_string()
            }
            7 => {
                self.mark(Absurd, "--out: a directory");
                let d = self.dir.join(format!("dir.{ext}"));
                std::fs::create_dir(&d).unwrap();
                std::fs::write(d.join("keep.txt"), "keep").unwrap();
                d.display().to_string()
            }
            8 => {
                self.mark(Absurd, "--out: a FIFO");
                let f = self.dir.join(format!("fifo.{ext}"));
                crate::common::mkfifo(&f);
                f.display().to_string()
            }
            9 => {
                // A symlink to a file of the user's: following it is a
                // choice nik documents, so not marked; a failure must
                // leave both the link and its target as they were.
                let target = self.dir.join(format!("target.{ext}"));
                std::fs::write(&target, "the user's file\n").unwrap();
                let link = self.dir.join(format!("link.{ext}"));
                std::os::unix::fs::symlink(&target, &link).unwrap();
                link.display().to_string()
            }
            10 => {
                // A device node of the case's own (like /dev/full: every
                // write fails), never the machine's.
                self.mark(Absurd, "--out: a device node (full)");
                let f = self.dir.join(format!("full.{ext}"));
                let ok = Command::new("mknod")
                    .arg(&f)
                    .args(["c", "1", "7"])
                    .stderr(Stdio::null())
                    .status()
                    .is_ok_and(|s| s.success());
                if !ok {
                    // No right to make device nodes here: a FIFO instead.
                    crate::common::mkfifo(&f);
                }
                f.display().to_string()
            }
            // Output folders are created when missing.
            11 if ext == "d" => self.dir.join("no/such/out.d").display().to_string(),
            11 => {
                self.mark(Absurd, "--out: in a missing folder");
                self.dir
                    .join("no/such")
                    .join(format!("out.{ext}"))
                    .display()
                    .to_string()
            }
            12 if !inputs.is_empty() => {
                self.mark(Absurd, "--out: one of the inputs");
                let i = self.rng.below(inputs.len());
                let src = PathBuf::from(inputs[i].as_str());
                if src.is_file() {
                    let copy = self.dir.join(format!(
                        "input-{}",
                        src.file_name().unwrap().to_string_lossy()
                    ));
                    std::fs::copy(&src, &copy).unwrap();
                    *inputs[i] = copy.display().to_string();
                }
                inputs[i].clone()
            }
            // Only datasets and predictions pick their format by the
            // extension; a model, ONNX, path or answers file may have any
            // name.
            _ if !["parquet", "csv"].contains(&ext)
                || self.args.first().is_some_and(|a| a == "path")
                || self.args.first().is_some_and(|a| a == "ik") =>
            {
                self.dir.join("out.xlsx").display().to_string()
            }
            _ => {
                self.mark(Absurd, "--out: a wrong extension");
                self.dir.join("out.xlsx").display().to_string()
            }
        }
    }
}
