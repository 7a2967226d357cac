//! Triangle meshes: loading (STL, COLLADA, OBJ through the `mesh-loader`
//! crate), `package://` resolution, primitives and simplification, one
//! mechanism for the viewer and collision checking.

use std::path::{Path, PathBuf};

/// A mesh or a mesh file refused.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error(
        "mesh `{uri}`: package `{package}` not found (looked in --package-path, ROS_PACKAGE_PATH \
         and the folders above {}); give --package-path {package}=DIR",
        urdf.display()
    )]
    Package {
        uri: String,
        package: String,
        urdf: PathBuf,
    },
    /// The package was found but holds no such file.
    #[error(
        "mesh `{uri}`: no such file in package `{package}` (tried {})",
        list(tried)
    )]
    NotInPackage {
        uri: String,
        package: String,
        tried: Vec<PathBuf>,
    },
    #[error("mesh `{uri}`: {reason}")]
    Uri { uri: String, reason: String },
    #[error("cannot load mesh {}: {message}", file.display())]
    Load { file: PathBuf, message: String },
    #[error("mesh {}: {reason}", file.display())]
    Invalid { file: PathBuf, reason: String },
}

fn list(paths: &[PathBuf]) -> String {
    let v: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    v.join(", ")
}

/// Where `package://NAME/...` URIs are looked up, in order: the explicit
/// `NAME=DIR` pairs, then each folder of `ROS_PACKAGE_PATH` (a folder
/// `NAME` in it, or the folder itself when it is named `NAME`), then the
/// folders above the URDF file (one named `NAME`, or one holding a folder
/// `NAME`).
#[derive(Debug, Clone, Default)]
pub struct PackagePaths {
    pub explicit: Vec<(String, PathBuf)>,
    pub ros_package_path: Vec<PathBuf>,
}

impl PackagePaths {
    /// The explicit pairs and `ROS_PACKAGE_PATH` from the environment.
    pub fn new(explicit: Vec<(String, PathBuf)>) -> PackagePaths {
        let ros_package_path = std::env::var_os("ROS_PACKAGE_PATH")
            .map(|v| std::env::split_paths(&v).collect())
            .unwrap_or_default();
        PackagePaths {
            explicit,
            ros_package_path,
        }
    }

    /// The file a URDF's `filename` names: `package://NAME/REST`,
    /// `file:///ABS`, or a path relative to the URDF's folder.
    pub fn resolve(&self, uri: &str, urdf: &Path) -> Result<PathBuf, MeshError> {
        let urdf_dir = urdf.parent().unwrap_or(Path::new("."));
        if let Some(rest) = uri.strip_prefix("package://") {
            let (package, rel) = rest.split_once('/').ok_or_else(|| MeshError::Uri {
                uri: uri.into(),
                reason: "no path after the package name".into(),
            })?;
            let mut candidates: Vec<PathBuf> = Vec::new();
            for (name, dir) in &self.explicit {
                if name == package {
                    candidates.push(dir.clone());
                }
            }
            for dir in &self.ros_package_path {
                candidates.push(dir.join(package));
                if dir.file_name().is_some_and(|n| n == package) {
                    candidates.push(dir.clone());
                }
            }
            let abs = urdf_dir
                .canonicalize()
                .unwrap_or_else(|_| urdf_dir.to_path_buf());
            for dir in abs.ancestors() {
                if dir.file_name().is_some_and(|n| n == package) {
                    candidates.push(dir.to_path_buf());
                }
                candidates.push(dir.join(package));
            }
            if let Some(f) = candidates.iter().map(|d| d.join(rel)).find(|f| f.is_file()) {
                return Ok(f);
            }
            // A package folder that exists but lacks the file: name the
            // files tried, not a missing package.
            let mut tried: Vec<PathBuf> = Vec::new();
            for f in candidates
                .iter()
                .filter(|d| d.is_dir())
                .map(|d| d.join(rel))
            {
                if !tried.contains(&f) {
                    tried.push(f);
                }
            }
            if !tried.is_empty() {
                return Err(MeshError::NotInPackage {
                    uri: uri.into(),
                    package: package.into(),
                    tried,
                });
            }
            return Err(MeshError::Package {
                uri: uri.into(),
                package: package.into(),
                urdf: urdf.to_path_buf(),
            });
        }
        if let Some(abs) = uri.strip_prefix("file://") {
            return Ok(PathBuf::from(abs));
        }
        if uri.contains("://") {
            return Err(MeshError::Uri {
                uri: uri.into(),
                reason: "only package://, file:// and paths relative to the URDF are read".into(),
            });
        }
        Ok(urdf_dir.join(uri))
    }
}

/// Triangles over shared vertices, m.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// Most triangles one mesh file may hold (a larger one is refused rather
/// than simplified: it is not a robot link's visual).
pub const MAX_FILE_TRIANGLES: usize = 5_000_000;

impl TriMesh {
    /// Loads every mesh of an STL, COLLADA or OBJ file, merged, its
    /// vertices multiplied by `scale`. Empty, non-finite or out-of-range
    /// meshes are refused.
    pub fn load(file: &Path, scale: [f64; 3]) -> Result<TriMesh, MeshError> {
        let load_err = |message: String| MeshError::Load {
            file: file.to_path_buf(),
            message,
        };
        // Each mesh of the file on its own, offset here (mesh-loader
        // 0.1.13's merge_meshes leaves later meshes' faces pointing at the
        // first mesh's vertices).
        let scene = mesh_loader::Loader::default()
            .load(file)
            .map_err(|e| load_err(e.to_string()))?;
        let mut out = TriMesh::default();
        for m in &scene.meshes {
            let base = out.vertices.len() as u32;
            out.vertices.extend(m.vertices.iter().map(|v| {
                [
                    v[0] as f64 * scale[0],
                    v[1] as f64 * scale[1],
                    v[2] as f64 * scale[2],
                ]
            }));
            let n = m.vertices.len() as u32;
            for f in &m.faces {
                if f.iter().any(|&i| i >= n) {
                    return Err(MeshError::Invalid {
                        file: file.to_path_buf(),
                        reason: format!("a face names vertex {f:?} of {n}"),
                    });
                }
                out.triangles.push([f[0] + base, f[1] + base, f[2] + base]);
            }
        }
        if out.triangles.is_empty() {
            return Err(MeshError::Invalid {
                file: file.to_path_buf(),
                reason: "no triangles".into(),
            });
        }
        if out.triangles.len() > MAX_FILE_TRIANGLES {
            return Err(MeshError::Invalid {
                file: file.to_path_buf(),
                reason: format!(
                    "{} triangles, more than {MAX_FILE_TRIANGLES}",
                    out.triangles.len()
                ),
            });
        }
        if out
            .vertices
            .iter()
            .flatten()
            .any(|v| !v.is_finite() || v.abs() > nik_kinematics::MAX_POSITION_M)
        {
            return Err(MeshError::Invalid {
                file: file.to_path_buf(),
                reason: "a vertex is not finite or beyond 10 km".into(),
            });
        }
        Ok(out)
    }

    /// A box of full edge lengths `size`, centred on the origin.
    pub fn cuboid(size: [f64; 3]) -> TriMesh {
        let h = size.map(|v| v / 2.0);
        let mut vertices = Vec::new();
        for i in 0..8 {
            vertices.push([
                if i & 1 == 0 { -h[0] } else { h[0] },
                if i & 2 == 0 { -h[1] } else { h[1] },
                if i & 4 == 0 { -h[2] } else { h[2] },
            ]);
        }
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        TriMesh {
            vertices,
            triangles,
        }
    }

    /// A cylinder of `radius` and `length` along z, centred on the origin
    /// (24 sides).
    pub fn cylinder(radius: f64, length: f64) -> TriMesh {
        let n = 24u32;
        let mut vertices = vec![[0.0, 0.0, -length / 2.0], [0.0, 0.0, length / 2.0]];
        for i in 0..n {
            let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let (x, y) = (radius * a.cos(), radius * a.sin());
            vertices.push([x, y, -length / 2.0]);
            vertices.push([x, y, length / 2.0]);
        }
        let mut triangles = Vec::new();
        for i in 0..n {
            let (a0, a1) = (2 + 2 * i, 2 + 2 * i + 1);
            let (b0, b1) = (2 + 2 * ((i + 1) % n), 2 + 2 * ((i + 1) % n) + 1);
            triangles.extend([[a0, b0, b1], [a0, b1, a1], [0, b0, a0], [1, a1, b1]]);
        }
        TriMesh {
            vertices,
            triangles,
        }
    }

    /// A sphere of `radius` about the origin (12 × 8 facets).
    pub fn sphere(radius: f64) -> TriMesh {
        let (m, n) = (12u32, 8u32);
        let mut vertices = Vec::new();
        for j in 0..=n {
            let t = std::f64::consts::PI * j as f64 / n as f64;
            for i in 0..m {
                let a = 2.0 * std::f64::consts::PI * i as f64 / m as f64;
                vertices.push([
                    radius * t.sin() * a.cos(),
                    radius * t.sin() * a.sin(),
                    radius * t.cos(),
                ]);
            }
        }
        let mut triangles = Vec::new();
        for j in 0..n {
            for i in 0..m {
                let (a, b) = (j * m + i, j * m + (i + 1) % m);
                let (c, d) = (a + m, b + m);
                triangles.extend([[a, c, d], [a, d, b]]);
            }
        }
        let mut mesh = TriMesh {
            vertices,
            triangles,
        };
        mesh.drop_degenerate();
        mesh
    }

    /// Every vertex moved by `pose` (local -> parent).
    pub fn transformed(mut self, pose: &nik_kinematics::Pose) -> TriMesh {
        for v in &mut self.vertices {
            *v = pose.apply(*v);
        }
        self
    }

    /// Appends `other`'s triangles.
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }

    fn drop_degenerate(&mut self) {
        let v = &self.vertices;
        self.triangles.retain(|t| {
            t[0] != t[1]
                && t[1] != t[2]
                && t[0] != t[2]
                && v[t[0] as usize] != v[t[1] as usize]
                && v[t[1] as usize] != v[t[2] as usize]
                && v[t[0] as usize] != v[t[2] as usize]
        });
    }

    /// The triangles split at the midpoint of their longest edge until no
    /// edge is longer than `max_edge` (or the mesh holds `max_triangles`).
    fn subdivided(&self, max_edge: f64, max_triangles: usize) -> TriMesh {
        let d2 = |a: [f64; 3], b: [f64; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>();
        let mut out = TriMesh::default();
        let mut stack: Vec<[[f64; 3]; 3]> = self
            .triangles
            .iter()
            .map(|t| t.map(|i| self.vertices[i as usize]))
            .collect();
        let limit = max_edge * max_edge;
        while let Some(t) = stack.pop() {
            let e = [d2(t[0], t[1]), d2(t[1], t[2]), d2(t[2], t[0])];
            let (k, longest) = e
                .iter()
                .enumerate()
                .fold((0, 0.0), |m, (i, &v)| if v > m.1 { (i, v) } else { m });
            if longest > limit && out.triangles.len() + stack.len() < max_triangles {
                let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                let m = [0, 1, 2].map(|i| (a[i] + b[i]) / 2.0);
                stack.push([a, m, c]);
                stack.push([m, b, c]);
            } else {
                let base = out.vertices.len() as u32;
                out.vertices.extend_from_slice(&t);
                out.triangles.push([base, base + 1, base + 2]);
            }
        }
        out
    }

    /// At most `budget` triangles by vertex clustering: the vertices of each
    /// cell of a grid over the bounding box merge into their mean, and the
    /// triangles that collapse go; the grid is the finest that meets the
    /// budget (long edges are split first, so thin triangles do not
    /// collapse). A mesh within budget is returned as it is.
    pub fn simplified(&self, budget: usize) -> TriMesh {
        if self.triangles.len() <= budget {
            return self.clone();
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for i in 0..3 {
                lo[i] = lo[i].min(v[i]);
                hi[i] = hi[i].max(v[i]);
            }
        }
        let span = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max).max(1e-9);
        // CAD meshes are full of long thin triangles (a tube's wall: two
        // rings joined by triangles its whole length); clustering merges
        // the two close vertices of each and the wall vanishes. Split every
        // edge longer than the finest cell first.
        const FINEST: usize = 48;
        let fine = self.subdivided(span / FINEST as f64, 3_000_000);
        let cluster = |cells: usize| -> TriMesh {
            let size = span / cells as f64;
            let mut index = std::collections::HashMap::new();
            let mut sums: Vec<([f64; 3], f64)> = Vec::new();
            let remap: Vec<u32> = fine
                .vertices
                .iter()
                .map(|v| {
                    let key = [0, 1, 2].map(|i| ((v[i] - lo[i]) / size).floor() as i64);
                    let k = *index.entry(key).or_insert_with(|| {
                        sums.push(([0.0; 3], 0.0));
                        sums.len() as u32 - 1
                    });
                    let s = &mut sums[k as usize];
                    for (acc, x) in s.0.iter_mut().zip(v) {
                        *acc += x;
                    }
                    s.1 += 1.0;
                    k
                })
                .collect();
            let mut seen = std::collections::HashSet::new();
            let triangles = fine
                .triangles
                .iter()
                .map(|t| t.map(|i| remap[i as usize]))
                .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
                .filter(|t| {
                    let mut k = *t;
                    k.sort_unstable();
                    seen.insert(k)
                })
                .collect();
            TriMesh {
                vertices: sums.iter().map(|(s, n)| s.map(|v| v / n)).collect(),
                triangles,
            }
        };
        let (mut lo_cells, mut hi_cells) = (1usize, FINEST + 1);
        let mut best = cluster(lo_cells);
        while hi_cells - lo_cells > 1 {
            let mid = (lo_cells + hi_cells) / 2;
            let m = cluster(mid);
            if m.triangles.len() <= budget {
                lo_cells = mid;
                best = m;
            } else {
                hi_cells = mid;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simplification_meets_the_budget_and_keeps_the_extent() {
        let mut s = TriMesh::sphere(1.0);
        // A finer sphere: each triangle split through a mid point... many copies
        // offset slightly give a large mesh.
        for k in 1..40 {
            let mut c = TriMesh::sphere(1.0 - k as f64 * 0.001);
            c.vertices.iter_mut().for_each(|v| v[0] += 0.0);
            s.append(&c);
        }
        assert!(s.triangles.len() > 5000);
        let t = s.simplified(600);
        assert!(
            t.triangles.len() <= 600 && t.triangles.len() > 50,
            "{}",
            t.triangles.len()
        );
        let r = t
            .vertices
            .iter()
            .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
            .fold(0.0, f64::max);
        assert!((0.8..=1.0 + 1e-9).contains(&r), "{r}");
    }

    #[test]
    fn packages_resolve_from_flags_and_the_folders_above_the_urdf() {
        let dir = tempfile::tempdir().unwrap();
        let pkg = dir.path().join("share/my_robot");
        std::fs::create_dir_all(pkg.join("meshes")).unwrap();
        std::fs::create_dir_all(pkg.join("urdf")).unwrap();
        std::fs::write(pkg.join("meshes/a.stl"), "solid x\nendsolid x\n").unwrap();
        let urdf = pkg.join("urdf/r.urdf");
        let paths = PackagePaths::default();
        let f = paths
            .resolve("package://my_robot/meshes/a.stl", &urdf)
            .unwrap();
        assert!(f.is_file());
        let e = paths
            .resolve("package://other/meshes/a.stl", &urdf)
            .unwrap_err();
        assert!(e.to_string().contains("--package-path other=DIR"), "{e}");
        let explicit = PackagePaths {
            explicit: vec![("other".into(), pkg.clone())],
            ..PackagePaths::default()
        };
        assert!(
            explicit
                .resolve("package://other/meshes/a.stl", &urdf)
                .is_ok()
        );
        assert!(paths.resolve("http://x/y.stl", &urdf).is_err());
        assert_eq!(
            paths.resolve("../meshes/a.stl", &urdf).unwrap(),
            pkg.join("urdf/../meshes/a.stl")
        );
    }
}
