//! Joint stops on any joint of a planar chain: each joint's range [lo, hi] on its
//! relative angle, what a run does when the free motion would leave it (`stop` ends the
//! run, `lock` merges the joint's two segments into one rigid body through a plastic
//! impact), and the mechanics of a chain with several joints locked at once.
//!
//! # Coordinates
//! The chain has absolute angles q = (theta_1..theta_N) from the downward vertical. Joint
//! j (0-based, j = 0 the hip at the pivot) joins segment j-1 to segment j; its relative
//! angle is phi_j = theta_j - theta_{j-1} (phi_0 = theta_1, the ground being at 0), so
//! phi_j = G_j q with the row G_j = e_j - e_{j-1}. A stop keeps lo_j <= phi_j <= hi_j
//! (rad; either bound may be infinite). The knee of the paper's leg is joint 1, and its
//! "no hyperextension" (theta2 <= theta1, after the paper's Eq. 29) is hi_1 = 0.
//!
//! # A set L of locked joints
//! Each locked joint holds phi_j at one of its bounds b_j: G q = b over the rows j in L,
//! a set of linear, holonomic constraints. Their reaction is the generalised force
//! G^T lambda (lambda_j in N m: a moment pair at joint j, internal to the chain). The
//! admissible velocities G w = 0 are w = S p, where S is the indicator matrix of the
//! *rigid groups*: segments joined by locked joints move as one body (a group that
//! holds segment 1 through a locked hip is fixed and has no column). So, by d'Alembert's
//! principle (the equations of motion M(q) a = g + G^T lambda, g the generalised forces,
//! projected on the admissible directions, S^T G^T = 0):
//!
//! (S^T M S) p' = S^T g,   a = S p',
//!
//! the motion of the merged rigid chain with one degree of freedom per group. The
//! multipliers follow from G^T lambda = M a - g: row i of G^T lambda is
//! lambda_i - lambda_{i+1} (a missing joint counting as 0), so summing from the distal
//! end, lambda_j = sum_{i >= j} (M a - g)_i: the moment joint j must transmit to the
//! chain distal to it.
//!
//! **The holding moment.** At an upper bound the stop must push phi_j down
//! (lambda_j < 0); at a lower bound up. The holding moment mu_j = -lambda_j at hi_j,
//! +lambda_j at lo_j (N m) is > 0 while the stop pushes; a stop cannot pull, so the
//! joint unlocks when mu_j falls through zero. A joint with lo_j = hi_j is a weld: it
//! never unlocks. After an impact, joints whose mu_j <= 0 unlock at once, the most
//! negative first, each release recomputing the others' moments.
//!
//! # The plastic impact
//! When the free phi_k reaches a bound of a `lock` joint, the joint locks: L' = L + {k}.
//! The impulse acts only along the constraint gradients,
//!
//! M(q) (w+ - w-) = G'^T Lambda,   G' w+ = 0,
//!
//! so w+ = S' p+ with (S'^T M S') p+ = S'^T M w- (multiply by S'^T, S'^T G'^T = 0):
//! the momenta S'^T M w that the constraints leave free are conserved. For a group of
//! segments a..b, (S^T M w) is the sum of the generalised momenta p_a..p_b of the
//! absolute angles; summed from the distal end they are the angular momenta of each
//! distal subchain about its proximal free joint (the conjugate momenta of rotating that
//! subchain rigidly). For the two-segment knee this is the conservation of the angular
//! momentum about the hip of [`knee`](super::knee). The kinetic energy lost is, by
//! Carnot's theorem, (1/2) (w- - w+)^T M (w- - w+) >= 0. Before the velocities jump,
//! the angles are projected onto G' q = b' in the metric of M (the smallest correction
//! in kinetic-energy norm: dq = M^-1 G'^T (G' M^-1 G'^T)^-1 (b' - G' q)), which moves
//! them by no more than the event's location error.
//!
//! A run integrates the locked chain in the full coordinates (q, w) with these
//! accelerations: G a = 0 holds exactly (the segments of a group get the same
//! acceleration), and Runge-Kutta methods keep linear invariants, so G w = 0 and G q = b
//! hold to rounding through the phase.

use std::fmt;
use std::str::FromStr;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::model::dynamics::Dynamics;

/// What a run does when the free motion would take a joint out of its range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopAction {
    /// End the run where the joint leaves its range (also at t = 0 if it starts at a
    /// bound and about to leave).
    Stop,
    /// A plastic stop: the joint locks at the bound, its two segments swing as one
    /// rigid body while the stop pushes, and it unlocks when the stop would have to pull.
    Lock,
}

impl StopAction {
    /// The CLI spelling: `stop` or `lock`.
    pub fn as_str(self) -> &'static str {
        match self {
            StopAction::Stop => "stop",
            StopAction::Lock => "lock",
        }
    }
}

impl fmt::Display for StopAction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A stop action name that is neither `stop` nor `lock`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown joint stop `{given}`: expected stop or lock")]
pub struct ParseStopActionError {
    /// The text given.
    pub given: String,
}

impl FromStr for StopAction {
    type Err = ParseStopActionError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "stop" => Ok(StopAction::Stop),
            "lock" => Ok(StopAction::Lock),
            _ => Err(ParseStopActionError {
                given: s.to_string(),
            }),
        }
    }
}

/// A stop on one joint: its range on the relative angle and what to do at a bound.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointStop {
    /// The joint, 0-based: 0 the hip (phi_0 = theta_1), j >= 1 between segments j and
    /// j + 1 counted from 1 (phi_j = theta_{j+1} - theta_j in the 1-based names).
    pub joint: usize,
    /// Lower bound lo of phi_j (rad), may be -inf.
    pub lower_rad: f64,
    /// Upper bound hi of phi_j (rad), may be +inf; lo <= hi.
    pub upper_rad: f64,
    /// Stop or lock at a bound.
    pub action: StopAction,
}

impl JointStop {
    /// The knee's "no hyperextension" of the paper (theta2 <= theta1, after Eq. 29):
    /// joint 1 with the range [-inf, 0].
    pub fn knee(action: StopAction) -> Self {
        JointStop {
            joint: 1,
            lower_rad: f64::NEG_INFINITY,
            upper_rad: 0.0,
            action,
        }
    }

    /// The bound at the upper (`true`) or lower end (rad).
    pub fn bound(&self, upper: bool) -> f64 {
        if upper {
            self.upper_rad
        } else {
            self.lower_rad
        }
    }

    /// A weld: lo = hi, locked for good once at its bound.
    pub fn is_weld(&self) -> bool {
        self.lower_rad == self.upper_rad
    }
}

/// The relative angle phi_j (rad) of joint `j` in angles `q` (rad): theta_j -
/// theta_{j-1}, or theta_0 for the hip.
pub fn relative_angle(q: &[f64], j: usize) -> f64 {
    if j == 0 {
        q[0]
    } else {
        q[j] - q[j - 1]
    }
}

/// Which joints are locked, and at which bound: bit j of `locked` (and of `upper` for
/// the upper bound). Joints are at most 32.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Locks {
    pub(crate) locked: u32,
    pub(crate) upper: u32,
}

impl Locks {
    /// Whether joint `j` is locked.
    pub(crate) fn has(self, j: usize) -> bool {
        self.locked >> j & 1 == 1
    }

    /// Whether locked joint `j` is at its upper bound.
    pub(crate) fn at_upper(self, j: usize) -> bool {
        self.upper >> j & 1 == 1
    }

    /// The same set with joint `j` locked at its upper (`true`) or lower bound.
    pub(crate) fn with(self, j: usize, upper: bool) -> Self {
        Locks {
            locked: self.locked | 1 << j,
            upper: if upper {
                self.upper | 1 << j
            } else {
                self.upper & !(1 << j)
            },
        }
    }

    /// The same set with joint `j` free.
    pub(crate) fn without(self, j: usize) -> Self {
        Locks {
            locked: self.locked & !(1 << j),
            upper: self.upper & !(1 << j),
        }
    }

    /// No joint locked.
    pub(crate) fn is_empty(self) -> bool {
        self.locked == 0
    }

    /// The locked joints of an `n`-segment chain, proximal first.
    pub(crate) fn joints(self, n: usize) -> Vec<usize> {
        (0..n).filter(|&j| self.has(j)).collect()
    }
}

/// The rigid groups of an `n`-segment chain under `locks`: the group of each segment,
/// `None` for segments fixed to the ground through a locked hip.
pub(crate) fn groups(n: usize, locks: Locks) -> (Vec<Option<usize>>, usize) {
    let mut of = Vec::with_capacity(n);
    let mut count = 0;
    for i in 0..n {
        let g = if locks.has(i) {
            if i == 0 {
                None
            } else {
                of[i - 1]
            }
        } else {
            count += 1;
            Some(count - 1)
        };
        of.push(g);
    }
    (of, count)
}

/// S^T M S (row-major, `count` x `count`) of the mass matrix `m` (n x n, row-major).
fn reduced_mass(m: &[f64], of: &[Option<usize>], count: usize) -> DMatrix<f64> {
    let n = of.len();
    let mut r = DMatrix::zeros(count, count);
    for i in 0..n {
        let Some(a) = of[i] else { continue };
        for j in 0..n {
            if let Some(b) = of[j] {
                r[(a, b)] += m[i * n + j];
            }
        }
    }
    r
}

/// S^T v: the sum of v over each group.
fn reduce(v: &[f64], of: &[Option<usize>], count: usize) -> DVector<f64> {
    let mut r = DVector::zeros(count);
    for (i, g) in of.iter().enumerate() {
        if let Some(a) = g {
            r[*a] += v[i];
        }
    }
    r
}

/// S p into `out`: each segment takes its group's value, fixed segments 0.
fn expand(p: &DVector<f64>, of: &[Option<usize>], out: &mut [f64]) {
    for (o, g) in out.iter_mut().zip(of) {
        *o = g.map_or(0.0, |a| p[a]);
    }
}

/// Solves the symmetric positive definite system `a` x = `b`; NaN if `a` is singular
/// (a chain of massless groups).
fn spd_solve(a: DMatrix<f64>, b: DVector<f64>) -> DVector<f64> {
    let k = b.len();
    match a.cholesky() {
        Some(c) => c.solve(&b),
        None => DVector::from_element(k, f64::NAN),
    }
}

/// The accelerations `acc` (rad/s^2) of the chain with the joints of `locks` held, from
/// its mass matrix `m` (n x n, row-major) and generalised forces `g` (N m): a = S p',
/// (S^T M S) p' = S^T g (see the [module](self) notes).
pub(crate) fn constrained_accelerations(m: &[f64], g: &[f64], locks: Locks, acc: &mut [f64]) {
    let n = g.len();
    let (of, count) = groups(n, locks);
    let p = spd_solve(reduced_mass(m, &of, count), reduce(g, &of, count));
    expand(&p, &of, acc);
}

/// The constraint moments lambda_j (N m) of the locked joints, 0 for the others, from
/// the mass matrix `m`, the generalised forces `g` and the accelerations `acc` of the
/// locked chain: lambda_j = sum_{i >= j} (M a - g)_i.
pub(crate) fn reactions(m: &[f64], g: &[f64], acc: &[f64], locks: Locks, lambda: &mut [f64]) {
    let n = g.len();
    let mut tail = 0.0;
    for i in (0..n).rev() {
        let ma: f64 = (0..n).map(|j| m[i * n + j] * acc[j]).sum();
        tail += ma - g[i];
        lambda[i] = if locks.has(i) { tail } else { 0.0 };
    }
}

/// The holding moment mu_j (N m) of locked joint `j` from its constraint moment
/// `lambda_j`: > 0 while the stop pushes (see the [module](self) notes).
pub(crate) fn holding_moment(lambda_j: f64, locks: Locks, j: usize) -> f64 {
    if locks.at_upper(j) {
        -lambda_j
    } else {
        lambda_j
    }
}

/// The momenta S^T M(q) w (kg m^2/s) that the joints of `locks` leave free, one per
/// rigid group that is not fixed, proximal first.
pub fn free_momenta<D: Dynamics + ?Sized>(
    model: &D,
    q: &[f64],
    w: &[f64],
    locked: &[usize],
) -> Vec<f64> {
    let n = model.dof();
    let locks = locked
        .iter()
        .fold(Locks::default(), |l, &j| l.with(j, false));
    let mut m = vec![0.0; n * n];
    model.mass_matrix(q, &mut m);
    let mw: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| m[i * n + j] * w[j]).sum())
        .collect();
    let (of, count) = groups(n, locks);
    reduce(&mw, &of, count).iter().copied().collect()
}

/// The state of a chain across one plastic impact (see the [module](self) notes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointImpact {
    /// Angles q- at the contact (rad).
    pub theta_before_rad: Vec<f64>,
    /// Angles q+ after the projection onto the locked bounds (rad); they differ from
    /// q- by the event's location error.
    pub theta_after_rad: Vec<f64>,
    /// Angular velocities w- just before (rad/s).
    pub omega_before_rad_s: Vec<f64>,
    /// Angular velocities w+ just after (rad/s): equal within each rigid group.
    pub omega_after_rad_s: Vec<f64>,
    /// The free momenta S^T M(q+) w- before the impact (kg m^2/s), one per rigid group
    /// after it.
    pub free_momenta_before: Vec<f64>,
    /// The same momenta after, S^T M(q+) w+ (kg m^2/s): equal to those before.
    pub free_momenta_after: Vec<f64>,
    /// Energy H(q-, w-) just before (J).
    pub energy_before_j: f64,
    /// Energy H(q+, w+) just after (J).
    pub energy_after_j: f64,
}

impl JointImpact {
    /// Energy lost in the impact (J), >= 0 up to rounding.
    pub fn energy_lost_j(&self) -> f64 {
        self.energy_before_j - self.energy_after_j
    }
}

/// The plastic impact of `model` in state x = (q, w) into the lock set `locks`, whose
/// joints go to the bounds `bounds[j]` (rad; read for the locked joints only).
pub(crate) fn plastic_impact<D: Dynamics + ?Sized>(
    model: &D,
    x: &[f64],
    locks: Locks,
    bounds: &[f64],
) -> JointImpact {
    let n = model.dof();
    let (q, w) = (&x[..n], &x[n..2 * n]);
    let locked = locks.joints(n);
    let mut m = vec![0.0; n * n];
    model.mass_matrix(q, &mut m);
    let mm = DMatrix::from_row_slice(n, n, &m);
    // Projection of q onto G q = b in the metric of M.
    let k = locked.len();
    let mut gmat = DMatrix::zeros(k, n);
    let mut residual = DVector::zeros(k);
    for (r, &j) in locked.iter().enumerate() {
        gmat[(r, j)] = 1.0;
        if j > 0 {
            gmat[(r, j - 1)] = -1.0;
        }
        residual[r] = bounds[j] - relative_angle(q, j);
    }
    let mut q_after = q.to_vec();
    if let Some(chol) = mm.clone().cholesky() {
        let x = chol.solve(&gmat.transpose());
        let nu = spd_solve(&gmat * &x, residual);
        let dq = x * nu;
        for (qa, d) in q_after.iter_mut().zip(dq.iter()) {
            *qa += d;
        }
    }
    // The velocity jump: (S^T M S) p = S^T M w-, w+ = S p, at q+.
    model.mass_matrix(&q_after, &mut m);
    let mw: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| m[i * n + j] * w[j]).sum())
        .collect();
    let (of, count) = groups(n, locks);
    let before = reduce(&mw, &of, count);
    let p = spd_solve(reduced_mass(&m, &of, count), before.clone());
    let mut w_after = vec![0.0; n];
    expand(&p, &of, &mut w_after);
    let mw_after: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| m[i * n + j] * w_after[j]).sum())
        .collect();
    let after = reduce(&mw_after, &of, count);
    JointImpact {
        theta_before_rad: q.to_vec(),
        energy_before_j: model.energy(q, w),
        energy_after_j: model.energy(&q_after, &w_after),
        theta_after_rad: q_after,
        omega_before_rad_s: w.to_vec(),
        omega_after_rad_s: w_after,
        free_momenta_before: before.iter().copied().collect(),
        free_momenta_after: after.iter().copied().collect(),
    }
}

/// A joint locking at a bound of its stop: the plastic impact there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointLockEvent {
    /// Time (s).
    pub t_s: f64,
    /// The joint (0-based, 0 the hip).
    pub joint: usize,
    /// At its upper (`true`) or lower bound.
    pub upper: bool,
    /// The bound (rad).
    pub bound_rad: f64,
    /// The joints locked just after the impact, proximal first (before any that unlock
    /// at once, see [`JointUnlockEvent::immediate`]).
    pub locked_after: Vec<usize>,
    /// The impact.
    pub impact: JointImpact,
}

/// A locked joint unlocking: its holding moment fell through zero.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointUnlockEvent {
    /// Time (s).
    pub t_s: f64,
    /// The joint (0-based, 0 the hip).
    pub joint: usize,
    /// The holding moment mu there (N m): within the event tolerance of 0, or the
    /// non-positive value just after an impact that does not hold.
    pub holding_moment_n_m: f64,
    /// The state (q, w) there (rad, rad/s).
    pub state: Vec<f64>,
    /// True when it unlocked at the instant of an impact.
    pub immediate: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_merge_across_locked_joints_and_a_locked_hip_fixes_the_first() {
        let l = Locks::default().with(2, true);
        assert_eq!(groups(4, l), (vec![Some(0), Some(1), Some(1), Some(2)], 3));
        let l = l.with(0, false);
        assert_eq!(groups(4, l), (vec![None, Some(0), Some(0), Some(1)], 2));
        assert!(l.at_upper(2) && !l.at_upper(0));
        assert_eq!(l.without(2).joints(4), vec![0]);
    }

    #[test]
    fn reactions_telescope_to_the_generalised_force_residual() {
        // M a - g = G^T lambda for lambda on joints 1 and 2 of three segments.
        let lambda = [0.0, 2.0, -3.0];
        let r = [-2.0, 2.0 + 3.0, -3.0];
        let m = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let g = [0.0; 3];
        let mut out = [0.0; 3];
        let locks = Locks::default().with(1, true).with(2, false);
        reactions(&m, &g, &r, locks, &mut out);
        assert_eq!(out, lambda);
    }
}
