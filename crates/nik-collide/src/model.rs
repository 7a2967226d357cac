//! The collision model: the arm's convex parts on its chain frames, the
//! link pairs to test, the world's obstacles, and the checks.

use std::collections::HashSet;
use std::path::Path;

use nik_kinematics::{Chain, Pose};
use nik_scene::{Element, Geometry, PackagePaths, Shape as WorldShape, World};
use parry3d_f64::math::{Pose as PPose, Real, Rot3, Vector};
use parry3d_f64::query::{self, ClosestPoints};
use parry3d_f64::shape::{Ball, ConvexPolyhedron, Cuboid, Cylinder, SharedShape};

use crate::srdf::{DisabledPair, read_srdf};
use crate::{CollideError, DEFAULT_MARGIN_M, MAX_MARGIN_M};

/// One convex shape of the arm, fixed on a chain frame.
#[derive(Clone)]
struct Part {
    /// Index into `CollisionModel::links`.
    link: usize,
    /// -1: the base; i: the frame after chain joint i.
    frame: i32,
    /// Shape frame -> chain frame (parry's cylinders run along y, URDF's
    /// along z: the turn is folded in here).
    local: PPose,
    shape: SharedShape,
    /// A bounding sphere in the chain frame, for the broad phase.
    centre: Vector,
    radius: Real,
}

/// One obstacle of the world, in the base frame.
#[derive(Clone)]
struct Obstacle {
    name: String,
    pose: PPose,
    shape: SharedShape,
    centre: Vector,
    radius: Real,
}

/// Two bodies by name: (link, link) in name order, or (link, obstacle).
pub type Pair = (String, String);

/// What [`CollisionModel::check`] found at one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// Some pair is closer than the margin (or touches or overlaps).
    pub in_collision: bool,
    /// The smallest signed distance over all checked pairs, m (negative:
    /// the penetration depth); infinite when nothing is checked.
    pub min_distance_m: f64,
    /// The pair that has it (link, link or obstacle).
    pub closest_pair: Option<(String, String)>,
    /// Every pair closer than the margin, each once, nearest bounding
    /// spheres first.
    pub colliding: Vec<(String, String)>,
}

/// A later solver's question: is this configuration collision-free?
/// (`Fn(&[f64]) -> bool` closures and [`CollisionModel`] both answer.)
pub trait FreeCheck: Send + Sync {
    fn is_free(&self, q: &[f64]) -> bool;
}

impl<F: Fn(&[f64]) -> bool + Send + Sync> FreeCheck for F {
    fn is_free(&self, q: &[f64]) -> bool {
        self(q)
    }
}

impl FreeCheck for CollisionModel {
    fn is_free(&self, q: &[f64]) -> bool {
        CollisionModel::is_free(self, q)
    }
}

/// A URDF chain's collision model (see the crate documentation).
#[derive(Clone)]
pub struct CollisionModel {
    chain: Chain,
    /// Names of the links with collision geometry.
    links: Vec<String>,
    /// Every link the URDF names (for SRDF checks).
    urdf_links: Vec<String>,
    parts: Vec<Part>,
    /// Part index pairs of the self-collision check.
    self_pairs: Vec<(u32, u32)>,
    obstacles: Vec<Obstacle>,
    margin: f64,
}

impl std::fmt::Debug for CollisionModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CollisionModel")
            .field("links", &self.links)
            .field("parts", &self.parts.len())
            .field("self_pairs", &self.self_pairs.len())
            .field("obstacles", &self.obstacles.len())
            .field("margin", &self.margin)
            .finish()
    }
}

fn to_parry(p: &Pose) -> PPose {
    let r = &p.rotation;
    let m = parry3d_f64::math::Mat3::from_cols(
        Vector::new(r[0][0], r[1][0], r[2][0]),
        Vector::new(r[0][1], r[1][1], r[2][1]),
        Vector::new(r[0][2], r[1][2], r[2][2]),
    );
    let t = p.translation;
    PPose::from_parts(
        Vector::new(t[0], t[1], t[2]),
        Rot3::from_mat3(&m).normalize(),
    )
}

/// A bounding sphere of `shape` in its own frame: the centre of its
/// local box and the farthest point of the shape from it.
fn bounding_sphere(shape: &SharedShape) -> (Vector, Real) {
    let s = shape.compute_local_bounding_sphere();
    (s.center, s.radius)
}

/// The parry shape of a URDF or world primitive, with the pose fix that
/// turns parry's y-axis cylinder onto z.
fn primitive(geometry: &Geometry) -> Option<(SharedShape, PPose)> {
    Some(match geometry {
        Geometry::Box { size } => (
            SharedShape::new(Cuboid::new(Vector::new(
                size[0] / 2.0,
                size[1] / 2.0,
                size[2] / 2.0,
            ))),
            PPose::identity(),
        ),
        Geometry::Sphere { radius } => (SharedShape::new(Ball::new(*radius)), PPose::identity()),
        Geometry::Cylinder { radius, length } => (
            SharedShape::new(Cylinder::new(length / 2.0, *radius)),
            PPose::from_rotation(Rot3::from_rotation_x(std::f64::consts::FRAC_PI_2)),
        ),
        Geometry::Mesh { .. } => return None,
    })
}

/// The convex hull of a mesh's vertices; None when they span no volume.
pub(crate) fn hull(vertices: &[[f64; 3]]) -> Option<ConvexPolyhedron> {
    let points: Vec<Vector> = vertices
        .iter()
        .map(|v| Vector::new(v[0], v[1], v[2]))
        .collect();
    ConvexPolyhedron::from_convex_hull(&points)
}

impl CollisionModel {
    /// The collision model of `chain` from the `<collision>` elements of
    /// `urdf` (the file it was read from), meshes looked up through
    /// `packages`, with the default margin and every self pair but
    /// adjacent links ([`CollisionModel::adjacent_pairs`]) and links fixed
    /// to each other.
    pub fn from_urdf(
        chain: &Chain,
        urdf: &Path,
        packages: &PackagePaths,
    ) -> Result<CollisionModel, CollideError> {
        let g = nik_scene::urdf_geometry(chain, urdf, Element::Collision, packages)?;
        let mut links: Vec<String> = Vec::new();
        let mut parts = Vec::new();
        for e in &g.elements {
            let (shape, fix) = match primitive(&e.geometry) {
                Some(p) => p,
                None => {
                    let Geometry::Mesh { mesh, file, .. } = &e.geometry else {
                        unreachable!("primitive() covers the rest")
                    };
                    let h = hull(&mesh.vertices).ok_or_else(|| CollideError::FlatMesh {
                        link: e.link.clone(),
                        file: file.clone(),
                    })?;
                    (SharedShape::new(h), PPose::identity())
                }
            };
            let link = match links.iter().position(|l| *l == e.link) {
                Some(i) => i,
                None => {
                    links.push(e.link.clone());
                    links.len() - 1
                }
            };
            let local = to_parry(&e.pose) * fix;
            let (c, radius) = bounding_sphere(&shape);
            parts.push(Part {
                link,
                frame: e.frame,
                centre: local.transform_point(c),
                local,
                shape,
                radius,
            });
        }
        let frame_of = |link: &str| g.links.iter().find(|l| l.0 == link).map(|l| l.1);
        let adjacent = adjacent_pairs(&g.joints);
        let mut self_pairs = Vec::new();
        for i in 0..parts.len() {
            for j in i + 1..parts.len() {
                let (a, b) = (&links[parts[i].link], &links[parts[j].link]);
                // Parts on one frame never move relative to each other.
                let same_frame = frame_of(a) == frame_of(b);
                if a != b && !same_frame && !adjacent.contains(&ordered(a, b)) {
                    self_pairs.push((i as u32, j as u32));
                }
            }
        }
        Ok(CollisionModel {
            chain: chain.clone(),
            links,
            urdf_links: g.all_links,
            parts,
            self_pairs,
            obstacles: Vec::new(),
            margin: DEFAULT_MARGIN_M,
        })
    }

    /// Leaves out the self pairs an SRDF file's `<disable_collisions>`
    /// names; returns them.
    pub fn disable_srdf(&mut self, srdf: &Path) -> Result<Vec<DisabledPair>, CollideError> {
        let pairs = read_srdf(srdf, &self.urdf_links)?;
        self.disable(&pairs);
        Ok(pairs)
    }

    /// Leaves out the self pairs `pairs` names.
    pub fn disable(&mut self, pairs: &[DisabledPair]) {
        let off: HashSet<(&str, &str)> =
            pairs.iter().map(|p| ordered(&p.link1, &p.link2)).collect();
        let (links, parts) = (&self.links, &self.parts);
        self.self_pairs.retain(|&(i, j)| {
            let a = &links[parts[i as usize].link];
            let b = &links[parts[j as usize].link];
            !off.contains(&ordered(a, b))
        });
    }

    /// Adds the world's obstacles (meshes as their convex hulls).
    pub fn with_world(mut self, world: &World) -> Result<CollisionModel, CollideError> {
        for o in &world.objects {
            let geometry = match &o.shape {
                WorldShape::Box { size } => Geometry::Box { size: *size },
                WorldShape::Sphere { radius } => Geometry::Sphere { radius: *radius },
                WorldShape::Cylinder { radius, length } => Geometry::Cylinder {
                    radius: *radius,
                    length: *length,
                },
                WorldShape::Mesh { .. } => Geometry::Mesh {
                    uri: String::new(),
                    file: Default::default(),
                    scale: [1.0; 3],
                    mesh: Default::default(),
                },
            };
            let (shape, fix) = match (primitive(&geometry), &o.shape) {
                (Some(p), _) => p,
                (None, WorldShape::Mesh { mesh, file, .. }) => {
                    let h = hull(&mesh.vertices).ok_or_else(|| CollideError::FlatObstacle {
                        object: o.name.clone(),
                        file: file.clone(),
                    })?;
                    (SharedShape::new(h), PPose::identity())
                }
                (None, _) => unreachable!("only meshes have no primitive"),
            };
            let pose = to_parry(&o.pose) * fix;
            let (c, radius) = bounding_sphere(&shape);
            self.obstacles.push(Obstacle {
                name: o.name.clone(),
                centre: pose.transform_point(c),
                pose,
                shape,
                radius,
            });
        }
        Ok(self)
    }

    /// Sets the safety margin, m: a pair closer than this collides.
    pub fn with_margin(mut self, margin_m: f64) -> Result<CollisionModel, CollideError> {
        if !margin_m.is_finite() || !(0.0..=MAX_MARGIN_M).contains(&margin_m) {
            return Err(CollideError::Margin { value: margin_m });
        }
        self.margin = margin_m;
        Ok(self)
    }

    pub fn margin(&self) -> f64 {
        self.margin
    }

    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The links that have collision geometry.
    pub fn links(&self) -> &[String] {
        &self.links
    }

    /// The self-collision link pairs checked, each once (names ordered).
    pub fn self_link_pairs(&self) -> Vec<(String, String)> {
        let mut seen: Vec<(String, String)> = Vec::new();
        for &(i, j) in &self.self_pairs {
            let (a, b) = ordered(
                &self.links[self.parts[i as usize].link],
                &self.links[self.parts[j as usize].link],
            );
            if !seen.iter().any(|p| p.0 == a && p.1 == b) {
                seen.push((a.to_string(), b.to_string()));
            }
        }
        seen
    }

    /// The obstacles' names.
    pub fn obstacles(&self) -> Vec<&str> {
        self.obstacles.iter().map(|o| o.name.as_str()).collect()
    }

    fn check_joints(&self, q: &[f64]) -> Result<(), CollideError> {
        if q.len() != self.chain.dof() {
            return Err(CollideError::JointCount {
                expected: self.chain.dof(),
                got: q.len(),
            });
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(CollideError::Joint {
                index: i + 1,
                value: q[i],
            });
        }
        Ok(())
    }

    /// Every part's pose in the base frame at `q` (checked), written
    /// into `out`.
    fn place(&self, q: &[f64], out: &mut Vec<(PPose, Vector)>) {
        let frames = self.chain.link_frames(q).expect("joint count checked");
        let frames: Vec<PPose> = frames.iter().map(to_parry).collect();
        out.clear();
        out.extend(self.parts.iter().map(|p| {
            let f = if p.frame < 0 {
                PPose::identity()
            } else {
                frames[p.frame as usize]
            };
            (f * p.local, f.transform_point(p.centre))
        }));
    }

    /// The full verdict at joints `q` (rad, m): every self pair and every
    /// part against every obstacle. Pairs are measured nearest bounding
    /// spheres first; those whose spheres are farther apart than both
    /// the margin and the closest pair so far are not measured exactly
    /// (they cannot change the verdict).
    pub fn check(&self, q: &[f64]) -> Result<Verdict, CollideError> {
        self.check_joints(q)?;
        let mut placed = Vec::with_capacity(self.parts.len());
        self.place(q, &mut placed);
        let mut best = (f64::INFINITY, None::<(usize, PairOther)>);
        let mut colliding: Vec<(String, String)> = Vec::new();
        let mut note = |d: f64, a: usize, b: PairOther, best: &mut (f64, Option<_>)| {
            if d < best.0 {
                *best = (d, Some((a, b)));
            }
            if d <= self.margin {
                let pair = self.names(a, b);
                if !colliding.contains(&pair) {
                    colliding.push(pair);
                }
            }
        };
        // Every pair's bounding-sphere lower bound, nearest first: once a
        // bound exceeds both the margin and the closest distance so far,
        // no later pair can change the verdict.
        let mut todo: Vec<(f64, usize, PairOther)> =
            Vec::with_capacity(self.self_pairs.len() + self.parts.len() * self.obstacles.len());
        for &(i, j) in &self.self_pairs {
            let (i, j) = (i as usize, j as usize);
            let r = self.parts[i].radius + self.parts[j].radius;
            todo.push((
                (placed[i].1 - placed[j].1).length() - r,
                i,
                PairOther::Part(j),
            ));
        }
        for (i, p) in self.parts.iter().enumerate() {
            for (k, o) in self.obstacles.iter().enumerate() {
                let lb = (placed[i].1 - o.centre).length() - p.radius - o.radius;
                todo.push((lb, i, PairOther::Obstacle(k)));
            }
        }
        todo.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
        for &(lb, i, other) in &todo {
            if lb > self.margin && lb > best.0 {
                break;
            }
            let (pose, shape) = match other {
                PairOther::Part(j) => (&placed[j].0, &self.parts[j].shape),
                PairOther::Obstacle(k) => (&self.obstacles[k].pose, &self.obstacles[k].shape),
            };
            // Only a distance within the margin or below the closest so
            // far matters: GJK may stop as soon as it proves more.
            let cap = self.margin.max(best.0.min(MAX_CAP_M));
            let (p1, s1) = (&placed[i].0, &self.parts[i].shape);
            let d = match query::closest_points(p1, s1.as_ref(), pose, shape.as_ref(), cap) {
                Ok(ClosestPoints::Disjoint) => continue,
                Ok(ClosestPoints::WithinMargin(a, b)) => (b - a).length(),
                _ => signed_distance(p1, s1, pose, shape),
            };
            note(d, i, other, &mut best);
        }
        Ok(Verdict {
            in_collision: !colliding.is_empty(),
            min_distance_m: best.0,
            closest_pair: best.1.map(|(a, b)| self.names(a, b)),
            colliding,
        })
    }

    /// The signed distance of every checked pair at `q`, m (a link pair:
    /// the smallest over their parts): the self pairs in
    /// [`CollisionModel::self_link_pairs`] order, then each link with
    /// geometry against each obstacle (links in [`CollisionModel::links`]
    /// order, obstacle by obstacle). No broad phase: every pair measured.
    pub fn distances(&self, q: &[f64]) -> Result<Vec<(Pair, f64)>, CollideError> {
        self.check_joints(q)?;
        let mut placed = Vec::with_capacity(self.parts.len());
        self.place(q, &mut placed);
        let mut out: Vec<(Pair, f64)> = Vec::new();
        let mut add = |pair: (String, String), d: f64| match out.iter_mut().find(|p| p.0 == pair) {
            Some(p) => p.1 = p.1.min(d),
            None => out.push((pair, d)),
        };
        for &(i, j) in &self.self_pairs {
            let (i, j) = (i as usize, j as usize);
            let d = signed_distance(
                &placed[i].0,
                &self.parts[i].shape,
                &placed[j].0,
                &self.parts[j].shape,
            );
            add(self.names(i, PairOther::Part(j)), d);
        }
        for (k, o) in self.obstacles.iter().enumerate() {
            for link in 0..self.links.len() {
                for (i, p) in self
                    .parts
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| p.link == link)
                {
                    let d = signed_distance(&placed[i].0, &p.shape, &o.pose, &o.shape);
                    add(self.names(i, PairOther::Obstacle(k)), d);
                }
            }
        }
        Ok(out)
    }

    /// Whether `q` is collision-free (no pair within the margin): the
    /// fast path for IK, bounding spheres first and the first colliding
    /// pair ends it. A wrong-length or non-finite `q` is not free.
    pub fn is_free(&self, q: &[f64]) -> bool {
        if self.check_joints(q).is_err() {
            return false;
        }
        let mut placed = Vec::with_capacity(self.parts.len());
        self.place(q, &mut placed);
        let near = |a: &(PPose, Vector), sa: &SharedShape, b: &PPose, sb: &SharedShape| {
            if self.margin == 0.0 {
                query::intersection_test(&a.0, sa.as_ref(), b, sb.as_ref())
                    .map_or(true, |r| r.intersecting)
            } else {
                // Unsupported never happens for nik's convex shapes;
                // counted as a collision, the safe side.
                !matches!(
                    query::closest_points(&a.0, sa.as_ref(), b, sb.as_ref(), self.margin),
                    Ok(ClosestPoints::Disjoint)
                )
            }
        };
        for &(i, j) in &self.self_pairs {
            let (i, j) = (i as usize, j as usize);
            let (pi, pj) = (&self.parts[i], &self.parts[j]);
            if (placed[i].1 - placed[j].1).length() - pi.radius - pj.radius > self.margin {
                continue;
            }
            if near(&placed[i], &pi.shape, &placed[j].0, &pj.shape) {
                return false;
            }
        }
        for (i, p) in self.parts.iter().enumerate() {
            for o in &self.obstacles {
                if (placed[i].1 - o.centre).length() - p.radius - o.radius > self.margin {
                    continue;
                }
                if near(&placed[i], &p.shape, &o.pose, &o.shape) {
                    return false;
                }
            }
        }
        true
    }

    fn names(&self, a: usize, b: PairOther) -> (String, String) {
        let la = self.links[self.parts[a].link].clone();
        match b {
            PairOther::Part(j) => {
                let (x, y) = ordered(&la, &self.links[self.parts[j].link]);
                (x.to_string(), y.to_string())
            }
            PairOther::Obstacle(k) => (la, self.obstacles[k].name.clone()),
        }
    }
}

/// The farthest GJK is asked to look when nothing has been measured yet,
/// m (beyond any arm's reach; parry wants a finite bound).
const MAX_CAP_M: f64 = 1e3;

#[derive(Clone, Copy)]
enum PairOther {
    Part(usize),
    Obstacle(usize),
}

fn ordered<'a>(a: &'a str, b: &'a str) -> (&'a str, &'a str) {
    if a <= b { (a, b) } else { (b, a) }
}

/// The signed distance of two convex shapes, m: the gap, or minus the
/// penetration depth when they overlap. Unsupported (never for nik's
/// shapes) reads as touching.
fn signed_distance(p1: &PPose, s1: &SharedShape, p2: &PPose, s2: &SharedShape) -> f64 {
    let d = query::distance(p1, s1.as_ref(), p2, s2.as_ref()).map_or(0.0, |d| d.distance);
    if d > 0.0 {
        return d;
    }
    query::contact(p1, s1.as_ref(), p2, s2.as_ref(), 0.0)
        .ok()
        .flatten()
        .map_or(0.0, |c| c.dist.min(0.0))
}

/// The link pairs a self-collision check leaves out as adjacent, the way
/// MoveIt's setup assistant finds them: links joined by fixed joints are
/// one rigid body, and two bodies joined by one moving joint are
/// adjacent; every link pair within a body or across adjacent bodies.
/// Names ordered.
pub fn adjacent_pairs(joints: &[nik_scene::TreeJoint]) -> HashSet<(&str, &str)> {
    let mut names: Vec<&str> = Vec::new();
    for j in joints {
        for n in [j.parent.as_str(), j.child.as_str()] {
            if !names.contains(&n) {
                names.push(n);
            }
        }
    }
    let id = |n: &str| names.iter().position(|m| *m == n).expect("named above");
    let edges: Vec<(usize, usize, bool)> = joints
        .iter()
        .map(|j| (id(&j.parent), id(&j.child), j.fixed))
        .collect();
    // Union-find over fixed joints.
    let mut root: Vec<usize> = (0..names.len()).collect();
    fn find(root: &mut [usize], mut i: usize) -> usize {
        while root[i] != i {
            root[i] = root[root[i]];
            i = root[i];
        }
        i
    }
    for &(a, b, fixed) in &edges {
        if fixed {
            let (ra, rb) = (find(&mut root, a), find(&mut root, b));
            root[ra] = rb;
        }
    }
    let body: Vec<usize> = (0..names.len()).map(|i| find(&mut root, i)).collect();
    let mut touching: HashSet<(usize, usize)> = HashSet::new();
    for &(a, b, fixed) in &edges {
        if !fixed {
            touching.insert((body[a], body[b]));
            touching.insert((body[b], body[a]));
        }
    }
    let mut out = HashSet::new();
    for i in 0..names.len() {
        for j in i + 1..names.len() {
            if body[i] == body[j] || touching.contains(&(body[i], body[j])) {
                out.insert(ordered(names[i], names[j]));
            }
        }
    }
    out
}
