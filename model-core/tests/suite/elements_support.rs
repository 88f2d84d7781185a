//! Hand-written models with joint elements for the tests of runs with elements: a
//! passive chain given joints by M(q) q'' = f(q, w) + Q with Q_i = tau_i - tau_{i+1}
//! (docs/conventions.md "Joint elements"), solved directly, independent of the
//! `limb_model!` derivation, and a compound pendulum with closed forms.

use model_core::model::driven::{joint_rates, Driven, InputSchedule};
use model_core::model::dynamics::{Dynamics, Linearisation};

/// A compound pendulum: mass m (kg), centre of mass at C (m) from the pivot, inertia I
/// about the pivot (kg m^2), gravity g (m/s^2). V = -m g C cos q.
#[derive(Clone, Copy, Debug)]
pub struct Pendulum {
    pub m: f64,
    pub c: f64,
    pub i: f64,
    pub g: f64,
}

impl Pendulum {
    /// A shank-like pendulum: 3.5 kg, C = 0.25 m, I = 0.3 kg m^2, g = 9.81 m/s^2.
    pub fn shank() -> Self {
        Pendulum {
            m: 3.5,
            c: 0.25,
            i: 0.3,
            g: 9.81,
        }
    }

    /// m g C (N m): the gravity torque per sin q.
    pub fn mgc(&self) -> f64 {
        self.m * self.g * self.c
    }
}

impl Dynamics for Pendulum {
    fn dof(&self) -> usize {
        1
    }
    fn accelerations(&self, q: &[f64], _w: &[f64], acc: &mut [f64]) {
        acc[0] = -self.mgc() * q[0].sin() / self.i;
    }
    fn state_jacobian(&self, q: &[f64], _w: &[f64], jac: &mut [f64]) {
        jac.copy_from_slice(&[0.0, 1.0, -self.mgc() * q[0].cos() / self.i, 0.0]);
    }
    fn mass_matrix(&self, _q: &[f64], mass: &mut [f64]) {
        mass[0] = self.i;
    }
    fn forces(&self, q: &[f64], _w: &[f64], forces: &mut [f64]) {
        forces[0] = -self.mgc() * q[0].sin();
    }
    fn kinetic_energy(&self, _q: &[f64], w: &[f64]) -> f64 {
        0.5 * self.i * w[0] * w[0]
    }
    fn potential_energy(&self, q: &[f64]) -> f64 {
        -self.mgc() * q[0].cos()
    }
    fn segment_lengths(&self, lengths: &mut [f64]) {
        lengths[0] = 2.0 * self.c;
    }
    fn linearisation(&self) -> Linearisation {
        Linearisation {
            dof: 1,
            mass: vec![self.i],
            stiffness: vec![self.mgc()],
        }
    }
    fn gravity(&self) -> f64 {
        self.g
    }
}

/// One joint's elements: damping c (N m s/rad), stiffness k (N m/rad), rest r (rad).
#[derive(Clone, Copy, Debug, Default)]
pub struct Joint {
    pub c: f64,
    pub k: f64,
    pub r: f64,
}

/// A passive chain with a torque input, a damper and a spring at every joint.
pub struct WithJoints<D> {
    pub chain: D,
    pub joints: Vec<Joint>,
}

impl<D: Dynamics> WithJoints<D> {
    pub fn new(chain: D, joints: &[Joint]) -> Self {
        assert_eq!(joints.len(), chain.dof());
        WithJoints {
            chain,
            joints: joints.to_vec(),
        }
    }

    /// f + Q at (q, w) under inputs u.
    fn generalised_forces(&self, q: &[f64], w: &[f64], u: &[f64]) -> Vec<f64> {
        let n = self.chain.dof();
        let mut f = vec![0.0; n];
        self.chain.forces(q, w, &mut f);
        let mut tau = vec![0.0; n];
        self.joint_torques(q, w, u, &mut tau);
        for i in 0..n {
            f[i] += tau[i] - if i + 1 < n { tau[i + 1] } else { 0.0 };
        }
        f
    }
}

/// Solves the n x n system a x = b (row-major) with the core's LU factorisation
/// (partial pivoting), which the generated code does not use.
fn solve(mut a: Vec<f64>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    let mut pivots = vec![0; n];
    model_core::numeric::linalg::lu_factor(&mut a, n, &mut pivots).expect("a regular matrix");
    model_core::numeric::linalg::lu_solve(&a, n, &pivots, &mut b);
    b
}

/// Central-difference Jacobian of `f` (n outputs) at `x`.
fn fd(x: &[f64], n_out: usize, f: impl Fn(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let nx = x.len();
    let mut jac = vec![0.0; n_out * nx];
    let mut xp = x.to_vec();
    for k in 0..nx {
        let h = 1e-6 * x[k].abs().max(1.0);
        xp[k] = x[k] + h;
        let fp = f(&xp);
        xp[k] = x[k] - h;
        let fm = f(&xp);
        xp[k] = x[k];
        for i in 0..n_out {
            jac[i * nx + k] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    jac
}

impl<D: Dynamics> Dynamics for WithJoints<D> {
    fn dof(&self) -> usize {
        self.chain.dof()
    }
    fn accelerations(&self, q: &[f64], w: &[f64], acc: &mut [f64]) {
        self.driven_accelerations(q, w, &vec![0.0; self.dof()], acc)
    }
    fn state_jacobian(&self, q: &[f64], w: &[f64], jac: &mut [f64]) {
        let n = self.dof();
        let mut jac_u = vec![0.0; 2 * n * n];
        self.driven_jacobians(q, w, &vec![0.0; n], jac, &mut jac_u)
    }
    fn mass_matrix(&self, q: &[f64], mass: &mut [f64]) {
        self.chain.mass_matrix(q, mass)
    }
    fn forces(&self, q: &[f64], w: &[f64], forces: &mut [f64]) {
        forces.copy_from_slice(&self.generalised_forces(q, w, &vec![0.0; self.dof()]))
    }
    fn kinetic_energy(&self, q: &[f64], w: &[f64]) -> f64 {
        self.chain.kinetic_energy(q, w)
    }
    fn potential_energy(&self, q: &[f64]) -> f64 {
        self.chain.potential_energy(q)
    }
    fn segment_lengths(&self, lengths: &mut [f64]) {
        self.chain.segment_lengths(lengths)
    }
    fn linearisation(&self) -> Linearisation {
        self.chain.linearisation()
    }
    fn gravity(&self) -> f64 {
        self.chain.gravity()
    }
}

impl<D: Dynamics> Driven for WithJoints<D> {
    fn inputs(&self) -> usize {
        self.dof()
    }
    fn input_joint(&self, k: usize) -> usize {
        k
    }
    fn joint_name(&self, j: usize) -> Option<&str> {
        ["hip", "knee", "ankle"].get(j).copied()
    }
    fn driven_accelerations(&self, q: &[f64], w: &[f64], u: &[f64], acc: &mut [f64]) {
        let n = self.dof();
        let mut m = vec![0.0; n * n];
        self.chain.mass_matrix(q, &mut m);
        acc.copy_from_slice(&solve(m, self.generalised_forces(q, w, u)));
    }
    fn driven_jacobians(
        &self,
        q: &[f64],
        w: &[f64],
        u: &[f64],
        jac_x: &mut [f64],
        jac_u: &mut [f64],
    ) {
        let n = self.dof();
        let rhs = |x: &[f64], u: &[f64]| {
            let mut a = vec![0.0; n];
            self.driven_accelerations(&x[..n], &x[n..], u, &mut a);
            let mut dx = x[n..].to_vec();
            dx.extend(a);
            dx
        };
        let x: Vec<f64> = q.iter().chain(w).copied().collect();
        jac_x.copy_from_slice(&fd(&x, 2 * n, |x| rhs(x, u)));
        jac_u.copy_from_slice(&fd(u, 2 * n, |u| rhs(&x, u)));
    }
    fn joint_torques(&self, q: &[f64], w: &[f64], u: &[f64], tau: &mut [f64]) {
        let n = self.dof();
        let mut rates = vec![0.0; n];
        joint_rates(w, &mut rates);
        for j in 0..n {
            let phi = q[j] - if j == 0 { 0.0 } else { q[j - 1] };
            let e = self.joints[j];
            tau[j] = u[j] - e.c * rates[j] - e.k * (phi - e.r);
        }
    }
}

/// Inputs u_k(t) = amplitude_k sin(omega t) + offset_k (N m).
pub struct Sines {
    pub amplitude: Vec<f64>,
    pub offset: Vec<f64>,
    pub omega: f64,
}

impl InputSchedule for Sines {
    fn inputs_at(&self, t: f64, u: &mut [f64]) {
        for (k, uk) in u.iter_mut().enumerate() {
            *uk = self.amplitude[k] * (self.omega * t).sin() + self.offset[k];
        }
    }
}

/// Constant inputs (N m).
pub struct Constant(pub Vec<f64>);

impl InputSchedule for Constant {
    fn inputs_at(&self, _t: f64, u: &mut [f64]) {
        u.copy_from_slice(&self.0);
    }
}

/// The paper's leg for the Bulgarian population (Table 1, inertia `paper`).
pub fn bulgarian_chain() -> model_core::ChainParameters {
    use model_core::data::population::{InertiaConvention, PopulationTable};
    PopulationTable::embedded()
        .unwrap()
        .get("bulgarian")
        .unwrap()
        .chain_parameters(InertiaConvention::Paper)
}

/// Composite Simpson's rule over equally spaced samples `y` (odd count) with spacing h.
pub fn simpson(y: &[f64], h: f64) -> f64 {
    assert!(y.len() % 2 == 1 && y.len() >= 3);
    let n = y.len() - 1;
    let mut s = y[0] + y[n];
    for (k, v) in y.iter().enumerate().take(n).skip(1) {
        s += if k % 2 == 1 { 4.0 * v } else { 2.0 * v };
    }
    s * h / 3.0
}
