//! The scene a view plays: the robot, the target path, one track per
//! solver (the arm's points at every step, from nik's FK), the world.

use nik_kinematics::{IkError, JointKind, Robot, Vec3};
use serde::Serialize;

use nik_scene::{Object, World};

/// Seconds a path plays in at speed 1 when its steps carry no times.
pub const PLAY_SECONDS: f64 = 10.0;

/// Why a scene was not built.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("a view needs at least one track (a solver's or a recording's)")]
    NoTracks,
    #[error("track `{solver}` has no steps")]
    EmptyTrack { solver: String },
    #[error("track `{solver}`: {what} has {got} entries, but the track has {want} steps")]
    Length {
        solver: String,
        what: &'static str,
        got: usize,
        want: usize,
    },
    #[error("track `{solver}`, step {step}: {source}")]
    Kinematics {
        solver: String,
        step: usize,
        source: IkError,
    },
    #[error("track `{solver}`, step {step}: a non-finite value")]
    NonFinite { solver: String, step: usize },
}

/// What a view shows of one solver (or one recording) along the path.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Track {
    /// The solver's name (`net+refine`, `cascade`, `recording`...).
    pub solver: String,
    /// The joints at each step.
    pub joints: Vec<Vec<f64>>,
    /// The position error at each step, m; empty where there is no target
    /// (a recording).
    pub errors_m: Vec<f64>,
    /// The orientation error at each step, rad; empty for position targets.
    pub orientation_errors_rad: Vec<f64>,
    /// The stage that answered each step; empty for a one-stage solver.
    pub stages: Vec<Option<String>>,
    /// Seconds of each step (a recording's); empty: the steps are evenly
    /// spaced and the whole path plays in [`PLAY_SECONDS`].
    pub times_s: Vec<f64>,
}

#[derive(Debug, Clone, Serialize)]
struct JointInfo {
    name: String,
    kind: &'static str,
    min: f64,
    max: f64,
}

#[derive(Debug, Clone, Serialize)]
struct RobotInfo {
    name: String,
    dof: usize,
    joints: Vec<JointInfo>,
}

#[derive(Debug, Clone, Serialize)]
struct TrackData {
    solver: String,
    steps: usize,
    /// Per step, `dof + 2` points (base, each joint's origin, the tool),
    /// x, y, z each, flat; m rounded to 1 µm.
    points: Vec<f64>,
    /// Per step, `dof` values flat, rounded to 1e-6.
    joints: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    err_m: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    ori_rad: Vec<f64>,
    /// Per step, an index into `stage_names` or -1 (no stage).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    stage: Vec<i32>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    stage_names: Vec<String>,
    /// Seconds of each step (rounded to 1 µs).
    t: Vec<f64>,
    /// With visuals: per step, each chain frame's pose (x, y, z in m to
    /// 1 µm, then the quaternion qx, qy, qz, qw to 1e-6), `dof * 7` flat.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    frames: Vec<f64>,
}

#[derive(Debug, Clone, Serialize)]
struct VisualData {
    /// -1: the base frame; i: the frame after chain joint i.
    frame: i32,
    colour: [f64; 3],
    /// In the frame, flat x, y, z (m, to 10 µm).
    vertices: Vec<f64>,
    /// Flat vertex indices, three a triangle.
    triangles: Vec<u32>,
}

#[derive(Debug, Clone, Serialize)]
struct Bounds {
    center: Vec3,
    radius: f64,
}

#[derive(Debug, Clone, Serialize)]
struct ObjectData {
    #[serde(flatten)]
    object: Object,
    position: Vec3,
    /// Rows: object frame -> base frame.
    rotation: [[f64; 3]; 3],
    /// A mesh object's triangles in its frame: flat x, y, z (m, to 10 µm)
    /// and flat vertex indices.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    vertices: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    triangles: Vec<u32>,
}

/// A view's data: what the HTML page embeds as JSON.
#[derive(Debug, Clone, Serialize)]
pub struct Scene {
    version: u32,
    title: String,
    robot: RobotInfo,
    /// The target path, flat x, y, z (may be empty: a recording alone). A
    /// track with errors has one step per target point.
    target: Vec<f64>,
    tracks: Vec<TrackData>,
    world: Vec<ObjectData>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    visuals: Vec<VisualData>,
    bounds: Bounds,
}

/// `v` rounded to a multiple of `step` (a power of ten, e.g. 1e-6).
fn round_to(v: f64, inv_step: f64) -> f64 {
    (v * inv_step).round() / inv_step
}

/// `v` to 4 significant digits (errors span many decades).
fn round_sig(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.3e}").parse().unwrap_or(v)
}

fn flat(points: impl IntoIterator<Item = Vec3>) -> Vec<f64> {
    points
        .into_iter()
        .flat_map(|p| p.map(|v| round_to(v, 1e6)))
        .collect()
}

impl Scene {
    /// The scene of `robot` following `tracks` along `target` (the path's
    /// points, or empty), among `world`'s obstacles. Every step's arm is
    /// `robot.joint_positions` of its joints.
    pub fn new(
        robot: &Robot,
        title: &str,
        target: &[Vec3],
        tracks: &[Track],
        world: Option<&World>,
    ) -> Result<Scene, SceneError> {
        if tracks.is_empty() {
            return Err(SceneError::NoTracks);
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut grow = |p: &Vec3| {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        };
        target.iter().for_each(&mut grow);
        let mut data = Vec::with_capacity(tracks.len());
        for track in tracks {
            let d = track_data(robot, track, &mut grow)?;
            data.push(d);
        }
        let center = [0, 1, 2].map(|i| round_to((lo[i] + hi[i]) / 2.0, 1e6));
        let radius = (0..3)
            .map(|i| (hi[i] - lo[i]) / 2.0)
            .map(|h| h * h)
            .sum::<f64>()
            .sqrt()
            .max(1e-3);
        let joints = (0..robot.dof())
            .map(|i| {
                let (min, max) = robot.limit(i);
                JointInfo {
                    name: robot.joint_names()[i].clone(),
                    kind: match robot.joint_kind(i) {
                        JointKind::Revolute => "revolute",
                        JointKind::Continuous => "continuous",
                        JointKind::Prismatic => "prismatic",
                    },
                    min,
                    max,
                }
            })
            .collect();
        let world = world
            .map(|w| {
                w.objects
                    .iter()
                    .map(|o| {
                        let (vertices, triangles) = match &o.shape {
                            crate::Shape::Mesh { mesh, .. } => (
                                mesh.vertices
                                    .iter()
                                    .flat_map(|p| p.map(|x| round_to(x, 1e5)))
                                    .collect(),
                                mesh.triangles.iter().flatten().copied().collect(),
                            ),
                            _ => (Vec::new(), Vec::new()),
                        };
                        ObjectData {
                            object: o.clone(),
                            position: o.pose.translation,
                            rotation: o.pose.rotation,
                            vertices,
                            triangles,
                        }
                    })
                    .collect()
            })
            .unwrap_or_default();
        Ok(Scene {
            version: 1,
            title: title.to_string(),
            robot: RobotInfo {
                name: robot.name().to_string(),
                dof: robot.dof(),
                joints,
            },
            target: flat(target.iter().copied()),
            tracks: data,
            world,
            visuals: Vec::new(),
            bounds: Bounds {
                center,
                radius: round_to(radius, 1e6),
            },
        })
    }

    /// The scene as JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a scene of finite numbers serialises")
    }

    /// Number of tracks.
    pub fn tracks(&self) -> usize {
        self.tracks.len()
    }

    /// Adds a URDF chain's visual geometry ([`crate::urdf_visuals`]) and,
    /// for every step of every track (the `tracks` the scene was made
    /// from, in order), the pose of each chain frame. Nothing for a robot
    /// that is not a chain or for no visuals.
    pub fn add_visuals(
        &mut self,
        robot: &Robot,
        visuals: &[crate::FrameVisual],
        tracks: &[Track],
    ) -> Result<(), SceneError> {
        let Some(chain) = robot.chain() else {
            return Ok(());
        };
        if visuals.is_empty() {
            return Ok(());
        }
        for (data, track) in self.tracks.iter_mut().zip(tracks) {
            let mut frames = Vec::with_capacity(track.joints.len() * robot.dof() * 7);
            for (step, q) in track.joints.iter().enumerate() {
                let poses = chain
                    .link_frames(q)
                    .map_err(|source| SceneError::Kinematics {
                        solver: track.solver.clone(),
                        step,
                        source,
                    })?;
                for pose in poses {
                    frames.extend(pose.translation.map(|v| round_to(v, 1e6)));
                    frames.extend(pose.quaternion().map(|v| round_to(v, 1e6)));
                }
            }
            data.frames = frames;
        }
        self.visuals = visuals
            .iter()
            .map(|v| VisualData {
                frame: v.frame,
                colour: v.colour.map(|c| round_to(c, 1e3)),
                vertices: v
                    .mesh
                    .vertices
                    .iter()
                    .flat_map(|p| p.map(|x| round_to(x, 1e5)))
                    .collect(),
                triangles: v.mesh.triangles.iter().flatten().copied().collect(),
            })
            .collect();
        Ok(())
    }
}

fn track_data(
    robot: &Robot,
    track: &Track,
    grow: &mut impl FnMut(&Vec3),
) -> Result<TrackData, SceneError> {
    let steps = track.joints.len();
    let solver = track.solver.clone();
    if steps == 0 {
        return Err(SceneError::EmptyTrack { solver });
    }
    let check_len = |what: &'static str, got: usize, optional: bool| {
        if (optional && got == 0) || got == steps {
            Ok(())
        } else {
            Err(SceneError::Length {
                solver: track.solver.clone(),
                what,
                got,
                want: steps,
            })
        }
    };
    check_len("errors_m", track.errors_m.len(), true)?;
    check_len(
        "orientation_errors_rad",
        track.orientation_errors_rad.len(),
        true,
    )?;
    check_len("stages", track.stages.len(), true)?;
    check_len("times_s", track.times_s.len(), true)?;
    let mut points = Vec::with_capacity(steps * (robot.dof() + 2) * 3);
    let mut joints = Vec::with_capacity(steps * robot.dof());
    for (step, q) in track.joints.iter().enumerate() {
        let arm = robot
            .joint_positions(q)
            .map_err(|source| SceneError::Kinematics {
                solver: solver.clone(),
                step,
                source,
            })?;
        if arm.iter().flatten().any(|v| !v.is_finite()) {
            return Err(SceneError::NonFinite { solver, step });
        }
        arm.iter().for_each(&mut *grow);
        points.extend(flat(arm));
        joints.extend(q.iter().map(|v| round_to(*v, 1e6)));
    }
    let mut stage_names: Vec<String> = Vec::new();
    let stage = track
        .stages
        .iter()
        .map(|s| match s {
            None => -1,
            Some(name) => match stage_names.iter().position(|n| n == name) {
                Some(i) => i as i32,
                None => {
                    stage_names.push(name.clone());
                    stage_names.len() as i32 - 1
                }
            },
        })
        .collect();
    let t = if track.times_s.is_empty() {
        let dt = PLAY_SECONDS / steps.max(2).saturating_sub(1) as f64;
        (0..steps).map(|k| round_to(k as f64 * dt, 1e6)).collect()
    } else {
        track.times_s.iter().map(|t| round_to(*t, 1e6)).collect()
    };
    Ok(TrackData {
        solver,
        steps,
        points,
        joints,
        err_m: track.errors_m.iter().map(|v| round_sig(*v)).collect(),
        ori_rad: track
            .orientation_errors_rad
            .iter()
            .map(|v| round_sig(*v))
            .collect(),
        stage,
        stage_names,
        t,
        frames: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scene_holds_nik_fk_at_every_step() {
        let robot = nik_kinematics::preset("sim").unwrap();
        let joints: Vec<Vec<f64>> = (0..50)
            .map(|k| {
                let s = k as f64 / 50.0;
                vec![-0.5 + s, 1.0 - 0.3 * s, 1.0 + 0.2 * s]
            })
            .collect();
        let track = Track {
            solver: "dls".into(),
            joints: joints.clone(),
            stages: (0..50)
                .map(|k| (k % 2 == 0).then(|| "primary".to_string()))
                .collect(),
            ..Track::default()
        };
        let scene = Scene::new(&robot, "t", &[], &[track], None).unwrap();
        let json: serde_json::Value = serde_json::from_str(&scene.to_json()).unwrap();
        let t = &json["tracks"][0];
        let points: Vec<f64> = serde_json::from_value(t["points"].clone()).unwrap();
        let per = robot.dof() + 2;
        for (k, q) in joints.iter().enumerate() {
            let tool = robot.fk(q).unwrap();
            let at = (k * per + per - 1) * 3;
            for i in 0..3 {
                assert!((points[at + i] - tool[i]).abs() <= 5e-7, "step {k}");
            }
        }
        assert_eq!(t["stage_names"], serde_json::json!(["primary"]));
        assert_eq!(t["stage"][0], 0);
        assert_eq!(t["stage"][1], -1);
        assert_eq!(t["t"][49], PLAY_SECONDS);
    }

    #[test]
    fn mismatched_tracks_are_refused() {
        let robot = nik_kinematics::preset("sim").unwrap();
        let track = Track {
            solver: "net".into(),
            joints: vec![vec![0.0, 1.0, 1.0]; 3],
            errors_m: vec![0.0; 2],
            ..Track::default()
        };
        let e = Scene::new(&robot, "t", &[], &[track], None).unwrap_err();
        assert!(e.to_string().contains("errors_m has 2 entries"), "{e}");
        let bad = Track {
            solver: "net".into(),
            joints: vec![vec![0.0, 1.0]],
            ..Track::default()
        };
        assert!(Scene::new(&robot, "t", &[], &[bad], None).is_err());
        assert!(matches!(
            Scene::new(&robot, "t", &[], &[], None),
            Err(SceneError::NoTracks)
        ));
    }
}
