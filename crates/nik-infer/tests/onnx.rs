//! ONNX export: decode the written protobuf with an independent minimal
//! decoder, check its structure, and evaluate the decoded graph (a tiny
//! f64 interpreter of its ops) against `Model::forward_reference`.
//!
//! With `NIK_ONNX_CHECK_DIR=<dir>` set, also writes `<name>.onnx` plus
//! `<name>.json` (inputs, engine outputs, reference outputs) for
//! `tests/onnx_check.py`, which runs them through onnxruntime.

mod common;

use std::collections::HashMap;

use nik_infer::{
    Activation, Network, ONNX_INPUT, ONNX_IR_VERSION, ONNX_OPSET, ONNX_OUTPUT, OutputMode,
    SplitMix64, Target, export_onnx, onnx_bytes,
};
use nik_kinematics::preset;

// ---- a minimal protobuf reader --------------------------------------------

#[derive(Debug, Clone, Copy)]
enum V<'a> {
    Varint(u64),
    Fixed32(u32),
    /// Unused by ONNX's fields that nik writes; skipped.
    Fixed64,
    Bytes(&'a [u8]),
}

fn varint(b: &[u8], at: &mut usize) -> u64 {
    let mut v = 0u64;
    let mut shift = 0;
    loop {
        let byte = b[*at];
        *at += 1;
        v |= ((byte & 0x7f) as u64) << shift;
        if byte < 0x80 {
            return v;
        }
        shift += 7;
        assert!(shift < 64, "varint too long");
    }
}

/// All fields of one message, in order.
fn fields(b: &[u8]) -> Vec<(u32, V<'_>)> {
    let mut at = 0;
    let mut out = vec![];
    while at < b.len() {
        let key = varint(b, &mut at);
        let (field, wire) = ((key >> 3) as u32, key & 7);
        let v = match wire {
            0 => V::Varint(varint(b, &mut at)),
            1 => {
                at += 8;
                V::Fixed64
            }
            2 => {
                let len = varint(b, &mut at) as usize;
                let v = &b[at..at + len];
                at += len;
                V::Bytes(v)
            }
            5 => {
                let v = u32::from_le_bytes(b[at..at + 4].try_into().unwrap());
                at += 4;
                V::Fixed32(v)
            }
            w => panic!("unexpected wire type {w}"),
        };
        out.push((field, v));
    }
    assert_eq!(at, b.len(), "message overran");
    out
}

fn all<'a>(f: &[(u32, V<'a>)], n: u32) -> Vec<V<'a>> {
    f.iter().filter(|(k, _)| *k == n).map(|(_, v)| *v).collect()
}
fn bytes<'a>(f: &[(u32, V<'a>)], n: u32) -> &'a [u8] {
    match all(f, n).as_slice() {
        [V::Bytes(b)] => b,
        other => panic!("field {n}: expected one bytes value, got {other:?}"),
    }
}
fn string(f: &[(u32, V<'_>)], n: u32) -> String {
    String::from_utf8(bytes(f, n).to_vec()).unwrap()
}
fn strings(f: &[(u32, V<'_>)], n: u32) -> Vec<String> {
    all(f, n)
        .into_iter()
        .map(|v| match v {
            V::Bytes(b) => String::from_utf8(b.to_vec()).unwrap(),
            o => panic!("{o:?}"),
        })
        .collect()
}
fn int(f: &[(u32, V<'_>)], n: u32) -> i64 {
    match all(f, n).as_slice() {
        [V::Varint(v)] => *v as i64,
        other => panic!("field {n}: expected one varint, got {other:?}"),
    }
}

// ---- the decoded graph ----------------------------------------------------

struct Tensor {
    dims: Vec<usize>,
    data: Vec<f64>,
}

struct Node {
    op: String,
    inputs: Vec<String>,
    outputs: Vec<String>,
    ints: HashMap<String, i64>,
    floats: HashMap<String, f32>,
}

struct Graph {
    ir_version: i64,
    opset: i64,
    nodes: Vec<Node>,
    init: HashMap<String, Tensor>,
    /// (name, [dims]) with the batch dimension as None.
    inputs: Vec<(String, Vec<Option<i64>>)>,
    outputs: Vec<(String, Vec<Option<i64>>)>,
    meta: HashMap<String, String>,
}

fn value_info(b: &[u8]) -> (String, Vec<Option<i64>>) {
    let f = fields(b);
    let ty = fields(bytes(&f, 2));
    let tensor = fields(bytes(&ty, 1));
    assert_eq!(int(&tensor, 1), 1, "elem_type FLOAT");
    let shape = fields(bytes(&tensor, 2));
    let dims = all(&shape, 1)
        .into_iter()
        .map(|d| match d {
            V::Bytes(d) => {
                let d = fields(d);
                if all(&d, 1).is_empty() {
                    assert!(!string(&d, 2).is_empty(), "dim_param");
                    None
                } else {
                    Some(int(&d, 1))
                }
            }
            o => panic!("{o:?}"),
        })
        .collect();
    (string(&f, 1), dims)
}

fn decode(b: &[u8]) -> Graph {
    let m = fields(b);
    let opset = fields(bytes(&m, 8));
    assert!(all(&opset, 1).is_empty() || string(&opset, 1).is_empty());
    let g = fields(bytes(&m, 7));
    let mut init = HashMap::new();
    for t in all(&g, 5) {
        let V::Bytes(t) = t else { panic!() };
        let t = fields(t);
        let dims: Vec<usize> = all(&t, 1)
            .into_iter()
            .map(|d| match d {
                V::Varint(v) => v as usize,
                o => panic!("{o:?}"),
            })
            .collect();
        let raw = bytes(&t, 9);
        let data: Vec<f64> = match int(&t, 2) {
            1 => raw
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64)
                .collect(),
            7 => raw
                .chunks_exact(8)
                .map(|c| i64::from_le_bytes(c.try_into().unwrap()) as f64)
                .collect(),
            other => panic!("data type {other}"),
        };
        assert_eq!(data.len(), dims.iter().product::<usize>());
        init.insert(string(&t, 8), Tensor { dims, data });
    }
    let nodes = all(&g, 1)
        .into_iter()
        .map(|n| {
            let V::Bytes(n) = n else { panic!() };
            let n = fields(n);
            let mut ints = HashMap::new();
            let mut floats = HashMap::new();
            for a in all(&n, 5) {
                let V::Bytes(a) = a else { panic!() };
                let a = fields(a);
                let name = string(&a, 1);
                match int(&a, 20) {
                    1 => {
                        let [V::Fixed32(bits)] = all(&a, 2)[..] else {
                            panic!()
                        };
                        floats.insert(name, f32::from_bits(bits));
                    }
                    2 => {
                        ints.insert(name, int(&a, 3));
                    }
                    t => panic!("attribute type {t}"),
                }
            }
            Node {
                op: string(&n, 4),
                inputs: strings(&n, 1),
                outputs: strings(&n, 2),
                ints,
                floats,
            }
        })
        .collect();
    let vi = |n: u32| {
        all(&g, n)
            .into_iter()
            .map(|v| match v {
                V::Bytes(b) => value_info(b),
                o => panic!("{o:?}"),
            })
            .collect()
    };
    let meta = all(&m, 14)
        .into_iter()
        .map(|e| {
            let V::Bytes(e) = e else { panic!() };
            let e = fields(e);
            (string(&e, 1), string(&e, 2))
        })
        .collect();
    Graph {
        ir_version: int(&m, 1),
        opset: int(&opset, 2),
        nodes,
        init,
        inputs: vi(11),
        outputs: vi(12),
        meta,
    }
}

/// Evaluates the graph on `rows` (each `3 + dof` values) in f64.
fn run(g: &Graph, rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    // name -> (rows, cols, row-major data)
    let mut vals: HashMap<String, (usize, usize, Vec<f64>)> = HashMap::new();
    let width = rows[0].len();
    vals.insert(g.inputs[0].0.clone(), (rows.len(), width, rows.concat()));
    for n in &g.nodes {
        let get = |name: &str| vals.get(name).cloned().unwrap_or_else(|| panic!("{name}"));
        let out = match n.op.as_str() {
            "Gemm" => {
                assert_eq!(n.ints.get("transB"), Some(&1));
                assert_eq!(n.ints.get("transA").copied().unwrap_or(0), 0);
                let alpha = n.floats.get("alpha").copied().unwrap_or(1.0) as f64;
                let beta = n.floats.get("beta").copied().unwrap_or(1.0) as f64;
                let (r, k, a) = get(&n.inputs[0]);
                let w = &g.init[&n.inputs[1]];
                let c = &g.init[&n.inputs[2]];
                let (m, kw) = (w.dims[0], w.dims[1]);
                assert_eq!(kw, k);
                assert_eq!(c.dims, [m]);
                let mut y = vec![0.0; r * m];
                for i in 0..r {
                    for o in 0..m {
                        let s: f64 = (0..k).map(|t| a[i * k + t] * w.data[o * k + t]).sum();
                        y[i * m + o] = alpha * s + beta * c.data[o];
                    }
                }
                (r, m, y)
            }
            "Relu" | "Tanh" | "Sigmoid" => {
                let (r, c, mut x) = get(&n.inputs[0]);
                for v in &mut x {
                    *v = match n.op.as_str() {
                        "Relu" => v.max(0.0),
                        "Tanh" => v.tanh(),
                        _ => 1.0 / (1.0 + (-*v).exp()),
                    };
                }
                (r, c, x)
            }
            "Mul" | "Add" => {
                let (r, c, a) = get(&n.inputs[0]);
                let (r2, c2, b) = get(&n.inputs[1]);
                assert_eq!((r, c), (r2, c2));
                let y = a
                    .iter()
                    .zip(&b)
                    .map(|(x, y)| if n.op == "Mul" { x * y } else { x + y })
                    .collect();
                (r, c, y)
            }
            "Slice" => {
                let (r, c, x) = get(&n.inputs[0]);
                let one = |name: &str| {
                    let t = &g.init[name];
                    assert_eq!(t.dims, [1]);
                    t.data[0] as usize
                };
                let (s, e, axis) = (one(&n.inputs[1]), one(&n.inputs[2]), one(&n.inputs[3]));
                assert_eq!(axis, 1);
                let y = (0..r)
                    .flat_map(|i| x[i * c + s..i * c + e].to_vec())
                    .collect();
                (r, e - s, y)
            }
            op => panic!("unexpected op {op}"),
        };
        vals.insert(n.outputs[0].clone(), out);
    }
    let (r, c, y) = &vals[&g.outputs[0].0];
    (0..*r).map(|i| y[i * c..(i + 1) * c].to_vec()).collect()
}

// ---- tests -------------------------------------------------------------------

fn queries(robot: &nik_kinematics::Robot, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|_| {
            // f32-exact inputs, so every runtime sees the same numbers.
            let x = common::random_input(robot, &mut rng, 1.0);
            x.iter().map(|&v| v as f32 as f64).collect()
        })
        .collect()
}

/// Pose network inputs (the encoding of `mode`, then the joints) for
/// random targets from joints 0.05 rad off, f32-exact.
fn pose_queries(
    robot: &nik_kinematics::Robot,
    mode: OutputMode,
    n: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|_| {
            let q: Vec<f64> = robot.limits().map(|(lo, hi)| rng.uniform(lo, hi)).collect();
            let current: Vec<f64> = q.iter().map(|v| v + rng.uniform(-0.05, 0.05)).collect();
            let target = robot.fk_pose(&q).unwrap();
            let reached = robot.fk_pose(&current).unwrap();
            let mut features = [0.0; nik_infer::SCALED_POSE_FEATURES];
            let width = nik_infer::encode_pose(&target, &reached, mode, &mut features);
            let mut x = features[..width].to_vec();
            x.extend(&current);
            x.iter().map(|&v| v as f32 as f64).collect()
        })
        .collect()
}

#[test]
fn the_exported_graph_computes_the_model() {
    let mut seed = 0;
    for robot in [preset("sim").unwrap(), common::five_joint()] {
        let dof = robot.dof();
        for act in Activation::ALL {
            for mode in Target::Position.output_modes().iter().copied() {
                seed += 1;
                let model = nik_infer::testing::random_model(&robot, &[32, 17], act, mode, seed);
                let g = decode(&onnx_bytes(&model).unwrap());
                assert_eq!((g.ir_version, g.opset), (ONNX_IR_VERSION, ONNX_OPSET));
                assert_eq!((g.ir_version, g.opset), (8, 17));
                assert_eq!(
                    g.inputs,
                    [(ONNX_INPUT.to_string(), vec![None, Some(3 + dof as i64)])]
                );
                assert_eq!(
                    g.outputs,
                    [(ONNX_OUTPUT.to_string(), vec![None, Some(dof as i64)])]
                );
                let ops: Vec<&str> = g.nodes.iter().map(|n| n.op.as_str()).collect();
                let act_ops: &[&str] = match act {
                    Activation::Relu => &["Relu"],
                    Activation::Tanh => &["Tanh"],
                    Activation::Sigmoid => &["Sigmoid"],
                    Activation::Swish => &["Sigmoid", "Mul"],
                };
                let mut want = vec![];
                for _ in 0..2 {
                    want.push("Gemm");
                    want.extend_from_slice(act_ops);
                }
                want.push("Gemm");
                if mode == OutputMode::Residual {
                    want.extend(["Slice", "Add"]);
                }
                assert_eq!(ops, want);
                let meta: serde_json::Value = serde_json::from_str(&g.meta["nik"]).unwrap();
                assert_eq!(meta["robot"]["name"], robot.name());

                let rows = queries(&robot, 25, seed);
                let got = run(&g, &rows);
                for (x, y) in rows.iter().zip(&got) {
                    let want = model.forward_reference(x);
                    for j in 0..dof {
                        assert!(
                            (y[j] - want[j]).abs() <= 1e-5,
                            "{act} {mode}: onnx {y:?} vs reference {want:?}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn export_writes_the_file_atomically_and_refuses_invalid_models() {
    let dir = tempfile::tempdir().unwrap();
    let robot = preset("real").unwrap();
    let model =
        nik_infer::testing::random_model(&robot, &[8], Activation::Relu, OutputMode::Absolute, 1);
    let p = dir.path().join("net.onnx");
    export_onnx(&model, &p).unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), onnx_bytes(&model).unwrap());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    let mut bad = model.clone();
    bad.meta.normalisation.input_std[0] = 0.0;
    let e = export_onnx(&bad, &dir.path().join("bad.onnx")).unwrap_err();
    assert!(e.to_string().contains("input_std[0]"), "{e}");
    assert!(!dir.path().join("bad.onnx").exists());
}

/// Writes `<name>.onnx` and `<name>.json` (inputs, engine and reference
/// outputs) for random models of two arms, every activation and output
/// mode, into `dir`; returns how many models.
fn write_check_files(dir: &std::path::Path) -> usize {
    std::fs::create_dir_all(dir).unwrap();
    let mut written = 0;
    let mut seed = 100;
    let six_axis = nik_kinematics::Robot::from_urdf_file(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/six-axis.urdf"),
        None,
        None,
    )
    .unwrap();
    let arms = [
        (preset("sim").unwrap(), Target::Position),
        (common::five_joint(), Target::Position),
        (six_axis, Target::Pose),
    ];
    for (robot, target) in arms {
        for act in Activation::ALL {
            for &mode in target.output_modes() {
                seed += 1;
                let model = nik_infer::testing::random_model_for(
                    &robot,
                    target,
                    &[128, 128, 64],
                    act,
                    mode,
                    seed,
                );
                let name = format!("{}_{target}_{act}_{mode}", robot.name());
                export_onnx(&model, &dir.join(format!("{name}.onnx"))).unwrap();
                let rows = match target {
                    Target::Position => queries(&robot, 64, seed),
                    Target::Pose => pose_queries(&robot, mode, 64, seed),
                };
                let net = Network::new(&model);
                let flat: Vec<f32> = rows.iter().flatten().map(|&v| v as f32).collect();
                let mut engine = vec![0.0f32; rows.len() * net.outputs()];
                net.forward_batch(&flat, &mut engine);
                let reference: Vec<Vec<f64>> =
                    rows.iter().map(|x| model.forward_reference(x)).collect();
                let doc = serde_json::json!({
                    "model": name,
                    "kernel": net.kernel().name(),
                    "inputs": rows,
                    "engine_outputs": engine.chunks(net.outputs()).collect::<Vec<_>>(),
                    "reference_outputs": reference,
                });
                std::fs::write(
                    dir.join(format!("{name}.json")),
                    serde_json::to_string(&doc).unwrap(),
                )
                .unwrap();
                written += 1;
            }
        }
    }
    written
}

/// `NIK_ONNX_CHECK_DIR=dir cargo test --release -p nik-infer --test onnx`
/// leaves the check files in `dir` for `onnx_check.py`; without it they
/// go to a temporary folder and are only counted.
#[test]
fn writes_onnx_runtime_check_files() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = std::env::var_os("NIK_ONNX_CHECK_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| tmp.path().to_path_buf());
    let n = write_check_files(&dir);
    let modes = Target::Position.output_modes().len() * 2 + Target::Pose.output_modes().len();
    assert_eq!(n, Activation::ALL.len() * modes);
    for ext in ["onnx", "json"] {
        let count = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .path()
                    .extension()
                    .is_some_and(|x| x == ext)
            })
            .count();
        assert!(count >= n, "{count} .{ext} files in {}", dir.display());
    }
}

/// onnxruntime runs every exported model and agrees with nik's engine and
/// its f64 reference within 1e-5 (`onnx_check.py`).
#[test]
#[ignore = "needs python3 with onnxruntime==1.32.0 and numpy: run scripts/test"]
fn onnxruntime_agrees_with_the_engine() {
    let dir = tempfile::tempdir().unwrap();
    let n = write_check_files(dir.path());
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/onnx_check.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(dir.path())
        .output()
        .expect("python3 runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
    assert!(out.status.success(), "onnx_check.py failed:\n{text}");
    assert!(text.contains(&format!("{n} passed, 0 failed")), "{text}");
}
