//! The learned cold start: IK for a target with no useful current joints.
//!
//! A model's cold-start table holds joint vectors whose tool poses cover
//! the arm's workspace. For a target, the table's nearest poses (position
//! and orientation) give a few candidate joint vectors; each is refined by
//! [`PoseDls`], and the first that converges is the answer. When none
//! does, [`Global`]'s restarts are the fallback, and a target they cannot
//! reach either is reported as not converged: never a silent wrong answer.
//!
//! The table is learned with the learning (nik-train's `grow_table`);
//! this module only answers with it.

use nik_kinematics::{
    Global, GlobalConfig, IkError, MAX_JOINTS, Pose, PoseDls, PoseSolveInfo, Robot, SolveInfo,
    Solver, Vec3, check_pose_query, check_query,
};

use crate::model::Model;
use crate::solver::NetSolver;

/// Candidates drawn from the table for one target.
pub const COLD_CANDIDATES: usize = 4;
/// Most candidates a query may ask for.
pub const MAX_CANDIDATES: usize = 16;
/// Weight of the orientation in the table's pose distance, m per unit of
/// rotation-column difference (about m per rad): 0.1 m, so 0.1 rad of
/// turn counts like 1 cm of travel.
pub const ORIENTATION_WEIGHT_M: f64 = 0.1;
/// Grid cells per axis of the table's position index.
const GRID: usize = 24;

/// A table of joint vectors indexed by their tool poses.
#[derive(Debug, Clone)]
pub struct ColdTable {
    dof: usize,
    /// Joints, row-major, in index order (grouped by grid cell).
    joints: Vec<f64>,
    /// The 9 pose features of each row (position, then the two rotation
    /// columns times [`ORIENTATION_WEIGHT_M`]), f32 for a fast scan.
    features: Vec<f32>,
    /// Row range of each grid cell: `cells[c]..cells[c + 1]`.
    cells: Vec<u32>,
    lo: [f64; 3],
    inv_cell: [f64; 3],
}

fn features_of(pose: &Pose) -> [f32; 9] {
    let (p, r) = (pose.translation, &pose.rotation);
    let w = ORIENTATION_WEIGHT_M;
    [
        p[0],
        p[1],
        p[2],
        w * r[0][0],
        w * r[1][0],
        w * r[2][0],
        w * r[0][1],
        w * r[1][1],
        w * r[2][1],
    ]
    .map(|v| v as f32)
}

impl ColdTable {
    /// Indexes `joints` (`rows × robot.dof()`, row-major) by the tool poses
    /// `robot` reaches with them.
    ///
    /// # Errors
    /// Joints with no forward kinematics (wrong count, non-finite).
    pub fn new(robot: &Robot, joints: &[f64]) -> Result<ColdTable, IkError> {
        let n = robot.dof();
        let rows = joints.len() / n.max(1);
        let poses: Vec<Pose> = joints
            .chunks_exact(n)
            .map(|q| robot.fk_pose(q))
            .collect::<Result<_, _>>()?;
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &poses {
            for a in 0..3 {
                lo[a] = lo[a].min(p.translation[a]);
                hi[a] = hi[a].max(p.translation[a]);
            }
        }
        let mut inv_cell = [0.0; 3];
        for a in 0..3 {
            let span = (hi[a] - lo[a]).max(1e-9);
            inv_cell[a] = GRID as f64 / span;
        }
        let mut table = ColdTable {
            dof: n,
            joints: Vec::with_capacity(rows * n),
            features: Vec::with_capacity(rows * 9),
            cells: vec![0; GRID * GRID * GRID + 1],
            lo,
            inv_cell,
        };
        let cell_of: Vec<usize> = poses
            .iter()
            .map(|p| table.cell(table.coords(p.translation)))
            .collect();
        let mut order: Vec<usize> = (0..rows).collect();
        order.sort_by_key(|&i| (cell_of[i], i));
        for &i in &order {
            table.cells[cell_of[i] + 1] += 1;
            table.joints.extend_from_slice(&joints[i * n..(i + 1) * n]);
            table.features.extend_from_slice(&features_of(&poses[i]));
        }
        for c in 0..GRID * GRID * GRID {
            table.cells[c + 1] += table.cells[c];
        }
        Ok(table)
    }

    /// Rows in the table.
    pub fn rows(&self) -> usize {
        self.joints.len() / self.dof.max(1)
    }

    /// Row `i`'s joints (in index order).
    pub fn joints(&self, i: usize) -> &[f64] {
        &self.joints[i * self.dof..(i + 1) * self.dof]
    }

    fn coords(&self, p: Vec3) -> [usize; 3] {
        let mut c = [0; 3];
        for a in 0..3 {
            let v = ((p[a] - self.lo[a]) * self.inv_cell[a]).floor();
            c[a] = if v.is_finite() {
                v.clamp(0.0, (GRID - 1) as f64) as usize
            } else {
                0
            };
        }
        c
    }

    fn cell(&self, c: [usize; 3]) -> usize {
        (c[0] * GRID + c[1]) * GRID + c[2]
    }

    /// The `best.len()` rows nearest `target` (features) among those in its
    /// grid cell and the 26 around it, nearest first, written into `best`
    /// as `(squared distance, row)`; farther rings of cells are scanned
    /// only until that many rows are seen (or the nearer rings hold a row
    /// certainly nearer than anything beyond them). Returns how many were
    /// found (fewer only when the table is smaller). Approximate on
    /// purpose: the exact search scanned rings until the orientation part
    /// of the distance was covered, hundreds of cells, and made the median
    /// cold solve markedly slower for the same success and table share (a
    /// measurement on the benchmark's poses kept in no results file, so
    /// its figures are not quoted). `position_only` ignores the
    /// orientation. Allocates nothing.
    pub(crate) fn nearest(
        &self,
        target: &[f32; 9],
        position_only: bool,
        best: &mut [(f32, u32)],
    ) -> usize {
        let k = best.len().min(self.rows());
        best.fill((f32::INFINITY, u32::MAX));
        if k == 0 {
            return 0;
        }
        let dims = if position_only { 3 } else { 9 };
        let centre = self.coords([target[0] as f64, target[1] as f64, target[2] as f64]);
        let mut found = 0usize;
        // Rings of cells around the target's until k rows are seen and the
        // ring just scanned cannot hold anything nearer than the k-th.
        for ring in 0..GRID {
            let r = ring as isize;
            for dx in -r..=r {
                for dy in -r..=r {
                    for dz in -r..=r {
                        if dx.abs().max(dy.abs()).max(dz.abs()) != r {
                            continue;
                        }
                        let c = [
                            centre[0] as isize + dx,
                            centre[1] as isize + dy,
                            centre[2] as isize + dz,
                        ];
                        if c.iter().any(|&v| v < 0 || v >= GRID as isize) {
                            continue;
                        }
                        let cell = self.cell([c[0] as usize, c[1] as usize, c[2] as usize]);
                        for row in self.cells[cell]..self.cells[cell + 1] {
                            let f = &self.features[row as usize * 9..row as usize * 9 + 9];
                            let d: f32 = (0..dims).map(|i| (f[i] - target[i]).powi(2)).sum();
                            found += 1;
                            if d < best[k - 1].0 {
                                let mut at = k - 1;
                                while at > 0 && best[at - 1].0 > d {
                                    best[at] = best[at - 1];
                                    at -= 1;
                                }
                                best[at] = (d, row);
                            }
                        }
                    }
                }
            }
            // Everything outside the rings scanned is at least `ring`
            // cells away along some axis: beyond ring 1, stop as soon as k
            // rows are seen.
            let cell_size = (0..3)
                .map(|a| 1.0 / self.inv_cell[a])
                .fold(f64::INFINITY, f64::min) as f32;
            let reach = ring as f32 * cell_size;
            if found >= k && (ring >= 1 || best[k - 1].0 <= reach * reach) {
                break;
            }
        }
        k
    }
}

/// Self-motion steps towards the current joints after a redundant arm's
/// cold answer ([`PoseDls::nearer`]). On Panda (random poses, random
/// current joints) most of the drop in joint distance to the current
/// joints came in the first few steps, while every step adds solve time:
/// more than four cost time for little further gain. That measurement is
/// kept in no results file, so its figures are not quoted.
pub const NEARER_STEPS: usize = 4;

/// IK from the table's candidates, refined; [`Global`] when none converges.
/// A redundant arm's answer then moves along its self-motion towards the
/// current joints.
///
/// Optionally a warm stage first: a pose network (net+refine) from the
/// current joints, the cascade's first stage, kept when it converges.
#[derive(Debug, Clone)]
pub struct ColdStart {
    robot: Robot,
    table: ColdTable,
    local: PoseDls<Robot>,
    fallback: Global<Robot>,
    warm: Option<NetSolver>,
    candidates: usize,
    /// Which stage answered last (for reports and tests).
    last: Option<ColdStage>,
}

/// The stage that produced [`ColdStart`]'s last answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColdStage {
    /// The warm network (net+refine) from the current joints.
    Warm,
    /// A table candidate, refined.
    Table,
    /// Global's restarts.
    Fallback,
}

impl ColdStage {
    /// The stage's name in reports ([`Solver::stage`]).
    pub fn name(self) -> &'static str {
        match self {
            ColdStage::Warm => "warm",
            ColdStage::Table => "table",
            ColdStage::Fallback => "fallback",
        }
    }
}

impl ColdStart {
    /// A cold start over `table` (made for `robot`) trying `candidates`
    /// rows (1 to [`MAX_CANDIDATES`]) before the fallback. Each candidate is
    /// refined like one of the fallback's restarts (`fallback.local`, its
    /// tolerances included: a table candidate is as far from the answer
    /// as a good restart).
    pub fn new(
        robot: &Robot,
        table: ColdTable,
        candidates: usize,
        fallback: GlobalConfig,
    ) -> Result<ColdStart, IkError> {
        if !(1..=MAX_CANDIDATES).contains(&candidates) {
            return Err(IkError::Config {
                solver: "cold".into(),
                field: "candidates",
                value: candidates as f64,
                message: format!("must be 1 to {MAX_CANDIDATES}"),
            });
        }
        Ok(ColdStart {
            robot: robot.clone(),
            table,
            local: PoseDls::new(robot.clone(), fallback.local),
            fallback: Global::new(robot.clone(), fallback)?,
            warm: None,
            candidates,
            last: None,
        })
    }

    /// The cold start of `model` (its table) answering for `robot`.
    ///
    /// # Errors
    /// A model without a cold-start table.
    pub fn from_model(
        model: &Model,
        robot: &Robot,
        fallback: GlobalConfig,
    ) -> Result<ColdStart, IkError> {
        let Some(joints) = &model.cold_start_joints else {
            return Err(IkError::NotApplicable {
                solver: "cold".into(),
                reason: "the model has no cold-start table".into(),
            });
        };
        let joints: Vec<f64> = joints.iter().map(|&v| v as f64).collect();
        ColdStart::new(
            robot,
            ColdTable::new(robot, &joints)?,
            COLD_CANDIDATES,
            fallback,
        )
    }

    /// Adds the warm stage: `net` (a pose network with refinement) from the
    /// current joints before the table.
    pub fn with_warm(mut self, net: NetSolver) -> ColdStart {
        self.warm = Some(net);
        self
    }

    pub fn table(&self) -> &ColdTable {
        &self.table
    }

    /// The stage of the last answer (`None` before the first).
    pub fn last_stage(&self) -> Option<ColdStage> {
        self.last
    }

    /// The table stage alone: candidates nearest `target` (tried nearest
    /// the `current` joints first), refined; `None` when none converges
    /// (then `out` holds the best tried). What learning a table measures.
    pub fn table_stage(
        &mut self,
        target: &Pose,
        current: &[f64],
        position_only: bool,
        out: &mut [f64],
    ) -> Option<PoseSolveInfo> {
        let n = self.robot.dof();
        let mut best = [(f32::INFINITY, u32::MAX); MAX_CANDIDATES];
        let best = &mut best[..self.candidates];
        let found = self
            .table
            .nearest(&features_of(target), position_only, best);
        // Among the near poses, the branch nearest the current joints first
        // (a redundant arm stays near where it is).
        let far = |row: u32| -> f64 {
            self.table
                .joints(row as usize)
                .iter()
                .zip(current)
                .map(|(a, b)| (a - b) * (a - b))
                .sum()
        };
        best[..found].sort_unstable_by(|a, b| far(a.1).total_cmp(&far(b.1)));
        let mut iterations = 0;
        let mut q = [0.0; MAX_JOINTS];
        for &(_, row) in &best[..found] {
            q[..n].copy_from_slice(self.table.joints(row as usize));
            let start = q;
            let info = if position_only {
                self.local
                    .solve_into(target.translation, &start[..n], &mut q[..n])
                    .map(|i| PoseSolveInfo {
                        residual_m: i.residual,
                        residual_rad: 0.0,
                        iterations: i.iterations,
                        converged: i.converged,
                    })
            } else {
                self.local.solve_pose_into(target, &start[..n], &mut q[..n])
            };
            let Ok(info) = info else { continue };
            iterations += info.iterations;
            if info.converged {
                out.copy_from_slice(&q[..n]);
                return Some(PoseSolveInfo { iterations, ..info });
            }
        }
        None
    }
}

impl Solver for ColdStart {
    fn name(&self) -> &str {
        if self.warm.is_some() {
            "cascade"
        } else {
            "cold"
        }
    }

    fn dof(&self) -> usize {
        self.robot.dof()
    }

    fn stage(&self) -> Option<&'static str> {
        self.last.map(ColdStage::name)
    }

    /// A position target: the table by position alone, then the fallback.
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        self.last = None;
        check_query(self.robot.dof(), target, current, out.len())?;
        let pose = Pose::new(nik_kinematics::transform::IDENTITY, target);
        if let Some(info) = self.table_stage(&pose, current, true, out) {
            self.last = Some(ColdStage::Table);
            return Ok(SolveInfo {
                residual: info.residual_m,
                iterations: info.iterations,
                converged: info.converged,
            });
        }
        self.last = Some(ColdStage::Fallback);
        self.fallback.solve_into(target, current, out)
    }

    fn solve_pose_into(
        &mut self,
        target: &Pose,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<PoseSolveInfo, IkError> {
        self.last = None;
        let n = self.robot.dof();
        check_pose_query(n, target, current, out.len())?;
        if let Some(warm) = &mut self.warm
            && warm.solve_pose_into(target, current, out).is_ok()
        {
            // The network's refined answer, refined further like a
            // candidate: a near miss of the network is still the branch the
            // arm is on, which the table would not know.
            let mut start = [0.0; MAX_JOINTS];
            start[..n].copy_from_slice(out);
            if let Ok(info) = self.local.solve_pose_into(target, &start[..n], out)
                && info.converged
            {
                self.last = Some(ColdStage::Warm);
                return Ok(info);
            }
        }
        let info = match self.table_stage(target, current, false, out) {
            Some(info) => {
                self.last = Some(ColdStage::Table);
                info
            }
            None => {
                self.last = Some(ColdStage::Fallback);
                self.fallback.solve_pose_into(target, current, out)?
            }
        };
        if !info.converged {
            return Ok(info);
        }
        // A redundant arm's answer slides along its self-motion towards the
        // current joints (the preferred posture): of the poses' many
        // solutions, the one nearest where the arm is.
        let (nearer, iterations) = self.local.nearer(target, current, out, NEARER_STEPS);
        Ok(PoseSolveInfo {
            iterations: info.iterations + iterations,
            ..nearer.unwrap_or(info)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn six_axis() -> Robot {
        let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");
        Robot::from_urdf_file(std::path::Path::new(urdf), None, None).unwrap()
    }

    /// Uniform joints inside the limits from stream `k` of `seed`.
    fn random_joints(robot: &Robot, seed: u64, k: u64, out: &mut [f64]) {
        let mut rng = crate::SplitMix64::new(nik_rng::derive_seed(seed, k));
        for (i, q) in out.iter_mut().enumerate() {
            let (lo, hi) = robot.limit(i);
            *q = lo + (hi - lo) * rng.unit();
        }
    }

    #[test]
    fn nearest_rows_match_a_brute_force_scan_of_the_cells_around_the_target() {
        let robot = six_axis();
        let n = robot.dof();
        let mut joints = vec![0.0; 3000 * n];
        for (k, q) in joints.chunks_exact_mut(n).enumerate() {
            random_joints(&robot, 5, k as u64, q);
        }
        let table = ColdTable::new(&robot, &joints).unwrap();
        assert_eq!(table.rows(), 3000);
        let cell_of = |f: &[f32]| table.coords([f[0] as f64, f[1] as f64, f[2] as f64]);
        for t in 0..50 {
            let mut q = vec![0.0; n];
            random_joints(&robot, 6, t, &mut q);
            let f = features_of(&robot.fk_pose(&q).unwrap());
            let centre = cell_of(&f);
            for position_only in [false, true] {
                let dims = if position_only { 3 } else { 9 };
                let mut best = [(0.0f32, 0u32); 6];
                assert_eq!(table.nearest(&f, position_only, &mut best), 6);
                // The oracle: every row of the 3x3x3 block of cells.
                let mut block: Vec<f32> = (0..table.rows())
                    .filter(|&r| {
                        let c = cell_of(&table.features[r * 9..r * 9 + 3]);
                        (0..3).all(|a| c[a].abs_diff(centre[a]) <= 1)
                    })
                    .map(|r| {
                        (0..dims)
                            .map(|i| (table.features[r * 9 + i] - f[i]).powi(2))
                            .sum()
                    })
                    .collect();
                if block.len() < 6 {
                    continue; // the search widened: not this oracle's case
                }
                block.sort_by(f32::total_cmp);
                for (b, want) in best.iter().zip(&block) {
                    assert_eq!(b.0, *want, "target {t}, position only {position_only}");
                }
                for &(d, row) in &best {
                    let r = row as usize;
                    let exact: f32 = (0..dims)
                        .map(|i| (table.features[r * 9 + i] - f[i]).powi(2))
                        .sum();
                    assert_eq!(d, exact);
                }
            }
        }
    }
}
