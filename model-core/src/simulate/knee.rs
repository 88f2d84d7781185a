//! The knee constraint theta2 <= theta1 (the paper, after Eq. 29) and what a run does
//! when the free double pendulum would violate it.
//!
//! # Mechanics of the knee stop (two segments, absolute angles)
//!
//! The knee flexion is g(q) = theta1 - theta2 (rad); a real knee keeps g >= 0. The stop
//! is a unilateral constraint g >= 0 with gradient B = dg/dq = (1, -1), so its reaction
//! is a generalised force B^T lambda = (lambda, -lambda): a pure moment pair at the knee
//! (N m), internal to the leg. lambda >= 0 is a push (it holds the knee from
//! hyperextending); a stop cannot pull.
//!
//! **Angular momentum about the hip.** For a planar chain in absolute angles the
//! angular momentum about the pivot is the sum of the generalised momenta,
//! H_hip = sum_i p_i = 1^T M(q) w (kg m^2/s). For the leg, from the kinematics: the
//! thigh contributes I1 w1; a shank point at r = L1 e1 + s e2 (e_i = (sin th_i,
//! -cos th_i), e_i' = (cos th_i, sin th_i)) moves with v = L1 w1 e1' + s w2 e2', and
//! r x v = L1^2 w1 + L1 s cos(th1 - th2) (w1 + w2) + s^2 w2, so the shank contributes
//! m2 L1^2 w1 + m2 L1 C2 cos(th1 - th2) (w1 + w2) + I2 w2. The sum is p1 + p2 with
//! p = M w and M the mass matrix of Eq. 28-29. (In general: rotating every segment by
//! the same angle is a symmetry about the pivot, and its conjugate momentum is sum p_i.)
//!
//! **The impact** ([`knee_impact`]). When the free motion reaches g = 0 with
//! g' = w1 - w2 < 0 the stop acts impulsively: M (w+ - w-) = B^T Lambda (the hip's
//! reaction impulse acts at the pivot and does no virtual work in these coordinates).
//! Perfectly inelastic: the knee stays straight, w+ = (W, W). Multiplying by 1^T
//! removes the impulse (1^T B^T = 0), so H_hip is conserved and
//! W = 1^T M w- / 1^T M 1. The kinetic energy lost is, by Carnot's theorem,
//! (1/2) (w- - w+)^T M (w- - w+) > 0 unless w1- = w2- (a grazing contact).
//!
//! **The locked leg** ([`LockedLeg`]). With theta1 = theta2 = theta the leg is one rigid
//! compound pendulum. The constrained Lagrangian (or d'Alembert: the free equations
//! projected on the admissible direction 1) gives
//! (sum_ij M_ij(theta, theta)) theta'' = f1 + f2 at q = (theta, theta), w = (W, W), and
//! the multiplier from M a = f + B^T lambda with a = (theta'', theta''):
//! lambda = (M11 + M12) theta'' - f1 = f2 - (M21 + M22) theta''. Equivalently
//! lambda = -B a_free / (B M^-1 B^T) with a_free the free accelerations: lambda > 0 exactly
//! when the free leg would start to hyperextend. The knee unlocks when lambda falls
//! through zero (holding it straight would need a pull), and the free two-segment motion
//! resumes from (theta, theta, W, W) with the knee starting to flex.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::model::dynamics::{Dynamics, OdeSystem};

/// What a run does about the knee constraint theta2 <= theta1 (knee flexion
/// theta1 - theta2 >= 0). The knee is the joint between segments 1 and 2, so `Stop`
/// needs at least two segments and `Lock` exactly two (a leg of thigh and shank).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KneePolicy {
    /// The free double pendulum, as the paper simulates it (docs/paper-notes.md item 6): the knee
    /// may hyperextend; the run reports for how long it did.
    #[default]
    Ignore,
    /// End the run at the first hyperextension: theta2 - theta1 crossing zero upwards
    /// from a flexed or straight knee (also at t = 0 if the knee starts straight and is
    /// about to hyperextend: the paper's Figure 4 and 5 initial states, theta1 = theta2
    /// and omega1 = omega2, are such states, since the slow mode has A2/A1 > 1).
    Stop,
    /// An inelastic knee stop: at the first contact the shank's velocity jumps to the
    /// thigh's with the angular momentum about the hip conserved, the leg swings as one
    /// rigid pendulum while the stop pushes (lambda > 0), and unlocks when the stop would
    /// have to pull. Two segments only. A run that starts straight-kneed and about to
    /// hyperextend (the paper's Figures 4 and 5) starts locked.
    Lock,
}

impl KneePolicy {
    /// All policies, in the order of the CLI's help.
    pub const ALL: [KneePolicy; 3] = [KneePolicy::Ignore, KneePolicy::Stop, KneePolicy::Lock];

    /// The CLI spelling: `ignore`, `stop` or `lock`.
    pub fn as_str(self) -> &'static str {
        match self {
            KneePolicy::Ignore => "ignore",
            KneePolicy::Stop => "stop",
            KneePolicy::Lock => "lock",
        }
    }
}

impl fmt::Display for KneePolicy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A knee policy name that is none of `ignore`, `stop`, `lock`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown knee policy `{given}`: expected one of ignore, stop, lock")]
pub struct ParseKneePolicyError {
    /// The text given.
    pub given: String,
}

impl FromStr for KneePolicy {
    type Err = ParseKneePolicyError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        KneePolicy::ALL
            .into_iter()
            .find(|p| p.as_str().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| ParseKneePolicyError {
                given: s.to_string(),
            })
    }
}

/// Angular momentum of a chain about its pivot (kg m^2/s) at angles `q` (rad) and
/// angular velocities `w` (rad/s): sum_i (M(q) w)_i, the sum of the generalised momenta
/// of the absolute angles (see the [module](self) notes for the derivation).
pub fn hip_angular_momentum<D: Dynamics + ?Sized>(model: &D, q: &[f64], w: &[f64]) -> f64 {
    let n = model.dof();
    let mut m = vec![0.0; n * n];
    model.mass_matrix(q, &mut m);
    (0..n)
        .map(|i| (0..n).map(|j| m[i * n + j] * w[j]).sum::<f64>())
        .sum()
}

/// The knee flexion theta1 - theta2 (rad) of a state x = (q, w), and its rate
/// omega1 - omega2 (rad/s).
pub(crate) fn flexion(x: &[f64], n: usize) -> (f64, f64) {
    (x[0] - x[1], x[n] - x[n + 1])
}

/// True if a state is hyperextended or about to become so: theta1 - theta2 < 0, or = 0
/// with omega1 - omega2 < 0, or both zero with the free flexion acceleration
/// theta1'' - theta2'' < 0. Needs two or more segments.
pub(crate) fn entering_hyperextension<D: Dynamics + ?Sized>(model: &D, x: &[f64]) -> bool {
    let n = model.dof();
    let (g, dg) = flexion(x, n);
    if g != 0.0 {
        return g < 0.0;
    }
    if dg != 0.0 {
        return dg < 0.0;
    }
    let mut acc = vec![0.0; n];
    model.accelerations(&x[..n], &x[n..], &mut acc);
    acc[0] - acc[1] < 0.0
}

/// The full state (theta1, theta2, omega1, omega2) = (theta, theta, W, W) of the locked
/// leg's state (theta in rad, W in rad/s): the one place that says how a locked state
/// embeds in the free one.
pub(crate) fn locked_full_state(theta: f64, omega: f64) -> [f64; 4] {
    [theta, theta, omega, omega]
}

/// The state of the locked leg at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LockedState {
    /// theta'' (rad/s^2) of the rigid leg.
    pub acceleration: f64,
    /// The knee stop's moment lambda (N m): > 0 pushes (holds the knee straight against
    /// hyperextension); the knee unlocks where it falls through 0.
    pub knee_moment: f64,
    /// The rigid leg's moment of inertia about the hip, sum_ij M_ij(theta, theta)
    /// (kg m^2).
    pub inertia: f64,
}

/// The two-segment leg with the knee locked straight, theta1 = theta2 = theta: a
/// one-degree-of-freedom [`OdeSystem`] with state (theta in rad, W = theta' in rad/s).
/// See the [module](self) notes for the equations.
pub struct LockedLeg<'a, D: ?Sized> {
    model: &'a D,
}

impl<D: ?Sized> Clone for LockedLeg<'_, D> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<D: ?Sized> Copy for LockedLeg<'_, D> {}

impl<D: ?Sized> fmt::Debug for LockedLeg<'_, D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("LockedLeg")
    }
}

impl<'a, D: Dynamics + ?Sized> LockedLeg<'a, D> {
    /// The locked leg of a two-segment `model`; `None` for any other number of segments.
    pub fn new(model: &'a D) -> Option<Self> {
        (model.dof() == 2).then_some(LockedLeg { model })
    }

    /// The underlying two-segment model.
    pub fn model(&self) -> &'a D {
        self.model
    }

    /// The full state (theta1, theta2, omega1, omega2) of the locked state (theta, W).
    pub fn full_state(theta: f64, omega: f64) -> [f64; 4] {
        locked_full_state(theta, omega)
    }

    /// Acceleration, knee moment and inertia at (theta in rad, W in rad/s).
    pub fn state(&self, theta: f64, omega: f64) -> LockedState {
        let q = [theta, theta];
        let w = [omega, omega];
        let mut m = [0.0; 4];
        let mut f = [0.0; 2];
        self.model.mass_matrix(&q, &mut m);
        self.model.forces(&q, &w, &mut f);
        let inertia = m[0] + m[1] + m[2] + m[3];
        let acceleration = (f[0] + f[1]) / inertia;
        let knee_moment = (m[0] + m[1]) * acceleration - f[0];
        LockedState {
            acceleration,
            knee_moment,
            inertia,
        }
    }

    /// The knee moment lambda (N m) at (theta, W); see [`LockedState::knee_moment`].
    pub fn knee_moment(&self, theta: f64, omega: f64) -> f64 {
        self.state(theta, omega).knee_moment
    }

    /// Energy H (J) of the locked leg at (theta, W): the model's energy at
    /// (theta, theta, W, W).
    pub fn energy(&self, theta: f64, omega: f64) -> f64 {
        self.model.energy(&[theta, theta], &[omega, omega])
    }
}

impl<D: Dynamics + ?Sized> OdeSystem for LockedLeg<'_, D> {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = self.state(x[0], x[1]).acceleration;
    }
}

/// The inelastic knee impact of a two-segment leg (see the [module](self) notes).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KneeImpact {
    /// The common angle theta of the locked leg after the impact (rad): the mean of
    /// theta1 and theta2 weighted by the column sums of M (the same weights as the
    /// velocity), which differ from each other only by the event tolerance.
    pub theta: f64,
    /// Angles (theta1, theta2) at the contact (rad), equal to within the event tolerance.
    pub theta_before: [f64; 2],
    /// Angular velocities (omega1, omega2) just before (rad/s).
    pub omega_before: [f64; 2],
    /// The common angular velocity W after (rad/s).
    pub omega_after: f64,
    /// Angular momentum about the hip before, 1^T M(q-) w- (kg m^2/s).
    pub angular_momentum_before: f64,
    /// Angular momentum about the hip after, 1^T M(q+) (W, W) (kg m^2/s).
    pub angular_momentum_after: f64,
    /// Energy H just before (J).
    pub energy_before: f64,
    /// Energy H just after (J).
    pub energy_after: f64,
}

impl KneeImpact {
    /// Energy lost in the impact (J), energy_before - energy_after (>= 0).
    pub fn energy_lost(&self) -> f64 {
        self.energy_before - self.energy_after
    }
}

/// The perfectly inelastic knee impact of a two-segment `model` in state
/// x = (theta1, theta2, omega1, omega2) at the contact: the post-impact locked state
/// with the angular momentum about the hip conserved. Panics if the model does not
/// have two segments (callers check [`LockedLeg::new`] first).
pub fn knee_impact<D: Dynamics + ?Sized>(model: &D, x: &[f64]) -> KneeImpact {
    assert_eq!(model.dof(), 2, "knee_impact needs a two-segment model");
    let (q, w) = (&x[..2], &x[2..4]);
    let mut m = [0.0; 4];
    model.mass_matrix(q, &mut m);
    // Column sums c_j = sum_i M_ij: H_hip = c . w.
    let (c1, c2) = (m[0] + m[2], m[1] + m[3]);
    let before = c1 * w[0] + c2 * w[1];
    let theta = (c1 * q[0] + c2 * q[1]) / (c1 + c2);
    let locked = [theta, theta];
    let mut mp = [0.0; 4];
    model.mass_matrix(&locked, &mut mp);
    let inertia = mp[0] + mp[1] + mp[2] + mp[3];
    let omega = before / inertia;
    KneeImpact {
        theta,
        theta_before: [q[0], q[1]],
        omega_before: [w[0], w[1]],
        omega_after: omega,
        angular_momentum_before: before,
        angular_momentum_after: inertia * omega,
        energy_before: model.energy(q, w),
        energy_after: model.energy(&locked, &[omega, omega]),
    }
}
