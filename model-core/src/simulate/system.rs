//! What a run integrates: the passive chain, or a chain with joint elements under an
//! input schedule, each as the free system and (two segments) the locked leg.
//!
//! A run with joint elements carries the work of each joint as extra state components,
//! W_j(t) = integral of tau_j phi_j' dt (J), with tau_j the joint's total torque (input,
//! damper and spring, [`Driven::joint_torques`]) and phi_j' its relative rate
//! ([`joint_rates`]). Integrated with the motion, the work is under the integrator's
//! error control and its dense output has the method's order, so the energy balance
//! H(t) - H(0) = sum_j W_j(t) holds to the integration tolerance at every step end and
//! sample. The passive run has no work components and integrates exactly the
//! [`FirstOrder`] view of the model, as it always has.
//!
//! # The locked leg with elements
//! With the knee locked straight (theta1 = theta2 = theta) the leg is one rigid body.
//! The free accelerations a = M^-1 (f + Q) under the inputs give the generalised forces
//! f + Q = M a, whatever the elements; projected on the admissible direction (1, 1):
//! (sum_ij M_ij) theta'' = (M a)_1 + (M a)_2, where Q_1 + Q_2 = tau_hip, so only the
//! hip's torque moves the rigid leg. The stop's moment is lambda = (M_11 + M_12)
//! theta'' minus (M a)_1 (see [`knee`](super::knee)): the knee's own torque (its input, and its
//! spring about a rest angle other than straight) presses the knee into the stop or
//! pulls it off, so it decides when the knee unlocks, but it does no work while locked
//! (phi_knee' = 0), and the knee damper exerts no torque.

use crate::model::driven::{joint_rates, Driven, DrivenFirstOrder, InputSchedule, MAX_INPUTS};
use crate::model::dynamics::{finite_difference_jacobian, Dynamics, FirstOrder, OdeSystem};

use super::joints::{self, Locks};
use super::knee::{self, LockedLeg};

/// The largest number of segments a run with joint elements takes (its scratch space
/// lives on the stack).
pub const MAX_JOINTS: usize = 16;

/// The model of a run, as the phases, the recorder and the knee stop see it.
pub(super) trait RunModel {
    /// The mechanics (energies, mass matrix, lengths).
    type Model: Dynamics + ?Sized;
    /// The mechanics.
    fn model(&self) -> &Self::Model;
    /// Work components appended to the state (q, w): 0 for a passive run, one per joint
    /// with elements.
    fn work_components(&self) -> usize;
    /// The names of the joints whose work is carried (`hip`, `knee`).
    fn joint_names(&self) -> Vec<String>;
    /// Torque inputs the model takes (0 for a passive run).
    fn input_count(&self) -> usize;
    /// x' of the free chain at time `t` (s), state (q, w, W).
    fn free_rhs(&self, t: f64, y: &[f64], dy: &mut [f64]);
    /// The Jacobian of [`RunModel::free_rhs`], row-major.
    fn free_jacobian(&self, t: f64, y: &[f64], jac: &mut [f64]);
    /// x' of the locked two-segment leg, state (theta, W = theta', work).
    fn locked_rhs(&self, t: f64, y: &[f64], dy: &mut [f64]);
    /// The knee stop's moment lambda (N m) of the locked leg at (theta, W).
    fn knee_moment(&self, t: f64, theta: f64, omega: f64) -> f64;
    /// The state x = (q, w) at t = 0 is hyperextended or about to be (see
    /// [`knee`](super::knee)); two or more segments.
    fn entering_hyperextension(&self, x: &[f64]) -> bool;
    /// Each carried joint's total torque (N m) at time `t` (s), state (q, w, ...).
    fn joint_torques(&self, t: f64, x: &[f64], tau: &mut [f64]);
    /// The generalised forces g = M a_free (N m) of the free chain at time `t` (s):
    /// the model's forces, and with elements the joints' torques too.
    fn generalised_forces(&self, t: f64, q: &[f64], w: &[f64], g: &mut [f64]);
    /// The free chain's accelerations (rad/s^2) at time `t` (s).
    fn free_accelerations(&self, t: f64, q: &[f64], w: &[f64], acc: &mut [f64]);
    /// The rates of the work components (W) at time `t` (s), full state x = (q, w, W);
    /// nothing for a passive run.
    fn work_rates(&self, t: f64, x: &[f64], dwork: &mut [f64]);
}

/// A passive chain: the free equations and the locked leg of [`knee`].
pub(super) struct Passive<'a, D: ?Sized>(pub(super) &'a D);

impl<D: Dynamics + ?Sized> RunModel for Passive<'_, D> {
    type Model = D;
    fn model(&self) -> &D {
        self.0
    }
    fn work_components(&self) -> usize {
        0
    }
    fn joint_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn input_count(&self) -> usize {
        0
    }
    fn free_rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        FirstOrder(self.0).rhs(t, y, dy)
    }
    fn free_jacobian(&self, t: f64, y: &[f64], jac: &mut [f64]) {
        FirstOrder(self.0).jacobian(t, y, jac)
    }
    fn locked_rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        match LockedLeg::new(self.0) {
            Some(leg) => leg.rhs(t, y, dy),
            None => dy.fill(f64::NAN),
        }
    }
    fn knee_moment(&self, _t: f64, theta: f64, omega: f64) -> f64 {
        LockedLeg::new(self.0).map_or(f64::NAN, |l| l.knee_moment(theta, omega))
    }
    fn entering_hyperextension(&self, x: &[f64]) -> bool {
        knee::entering_hyperextension(self.0, x)
    }
    fn joint_torques(&self, _t: f64, _x: &[f64], _tau: &mut [f64]) {}
    fn generalised_forces(&self, _t: f64, q: &[f64], w: &[f64], g: &mut [f64]) {
        self.0.forces(q, w, g)
    }
    fn free_accelerations(&self, _t: f64, q: &[f64], w: &[f64], acc: &mut [f64]) {
        self.0.accelerations(q, w, acc)
    }
    fn work_rates(&self, _t: f64, _x: &[f64], _dwork: &mut [f64]) {}
}

/// A chain with joint elements under the inputs u(t) of `schedule`, carrying each
/// joint's work.
pub(super) struct Elements<'a, D: ?Sized, U> {
    pub(super) model: &'a D,
    pub(super) schedule: &'a U,
}

impl<D: Driven + ?Sized, U: InputSchedule> Elements<'_, D, U> {
    /// u(t) into the first m entries of `u`; returns m.
    fn inputs(&self, t: f64, u: &mut [f64; MAX_INPUTS]) -> usize {
        let m = self.model.inputs();
        self.schedule.inputs_at(t, &mut u[..m]);
        m
    }

    /// The joint powers tau_j phi_j' (W) at time `t` and state x = (q, w).
    fn powers(&self, t: f64, x: &[f64], p: &mut [f64]) {
        let n = self.model.dof();
        let (q, w) = (&x[..n], &x[n..2 * n]);
        let mut u = [0.0; MAX_INPUTS];
        let m = self.inputs(t, &mut u);
        let mut tau = [0.0; MAX_JOINTS];
        let mut rates = [0.0; MAX_JOINTS];
        self.model.joint_torques(q, w, &u[..m], &mut tau[..n]);
        joint_rates(w, &mut rates[..n]);
        for j in 0..n {
            p[j] = tau[j] * rates[j];
        }
    }

    /// The locked leg at (theta, W): theta'' (rad/s^2) and the stop's moment (N m); see
    /// the module notes.
    fn locked_state(&self, t: f64, theta: f64, omega: f64) -> (f64, f64) {
        let (q, w) = ([theta, theta], [omega, omega]);
        let mut u = [0.0; MAX_INPUTS];
        let m = self.inputs(t, &mut u);
        let mut a = [0.0; 2];
        self.model.driven_accelerations(&q, &w, &u[..m], &mut a);
        let mut mm = [0.0; 4];
        self.model.mass_matrix(&q, &mut mm);
        // f + Q = M a, the generalised forces of the free leg at this state.
        let g1 = mm[0] * a[0] + mm[1] * a[1];
        let g2 = mm[2] * a[0] + mm[3] * a[1];
        let inertia = mm[0] + mm[1] + mm[2] + mm[3];
        let acceleration = (g1 + g2) / inertia;
        (acceleration, (mm[0] + mm[1]) * acceleration - g1)
    }
}

impl<D: Driven + ?Sized, U: InputSchedule> RunModel for Elements<'_, D, U> {
    type Model = D;
    fn model(&self) -> &D {
        self.model
    }
    fn work_components(&self) -> usize {
        self.model.dof()
    }
    fn joint_names(&self) -> Vec<String> {
        (0..self.model.dof())
            .map(|j| match self.model.joint_name(j) {
                Some(name) => name.to_string(),
                None => format!("joint{}", j + 1),
            })
            .collect()
    }
    fn input_count(&self) -> usize {
        self.model.inputs()
    }
    fn free_rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.model.dof();
        let motion = DrivenFirstOrder {
            model: self.model,
            schedule: self.schedule,
        };
        let (x, dx) = (&y[..2 * n], &mut dy[..]);
        let (dx, dwork) = dx.split_at_mut(2 * n);
        motion.rhs(t, x, dx);
        self.powers(t, x, dwork);
    }
    fn free_jacobian(&self, t: f64, y: &[f64], jac: &mut [f64]) {
        // The motion block is the model's exact Jacobian; the work rows (which do not
        // feed back into the motion) by central differences of the joint powers.
        let n = self.model.dof();
        let (dim, nx) = (3 * n, 2 * n);
        let motion = DrivenFirstOrder {
            model: self.model,
            schedule: self.schedule,
        };
        let mut block = vec![0.0; nx * nx];
        motion.jacobian(t, &y[..nx], &mut block);
        jac.fill(0.0);
        for i in 0..nx {
            jac[i * dim..i * dim + nx].copy_from_slice(&block[i * nx..(i + 1) * nx]);
        }
        let mut x = y[..nx].to_vec();
        let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
        for k in 0..nx {
            let h = 1e-6 * x[k].abs().max(1.0);
            let xk = x[k];
            x[k] = xk + h;
            self.powers(t, &x, &mut plus);
            x[k] = xk - h;
            self.powers(t, &x, &mut minus);
            x[k] = xk;
            for j in 0..n {
                jac[(nx + j) * dim + k] = (plus[j] - minus[j]) / (2.0 * h);
            }
        }
    }
    fn locked_rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (theta, omega) = (y[0], y[1]);
        dy[0] = omega;
        dy[1] = self.locked_state(t, theta, omega).0;
        // phi_hip' = W, phi_knee' = 0: the knee does no work while locked.
        let x = knee::locked_full_state(theta, omega);
        self.powers(t, &x, &mut dy[2..]);
    }
    fn knee_moment(&self, t: f64, theta: f64, omega: f64) -> f64 {
        self.locked_state(t, theta, omega).1
    }
    fn entering_hyperextension(&self, x: &[f64]) -> bool {
        let n = self.model.dof();
        let (g, dg) = knee::flexion(x, n);
        if g != 0.0 {
            return g < 0.0;
        }
        if dg != 0.0 {
            return dg < 0.0;
        }
        let mut u = [0.0; MAX_INPUTS];
        let m = self.inputs(0.0, &mut u);
        let mut acc = vec![0.0; n];
        self.model
            .driven_accelerations(&x[..n], &x[n..2 * n], &u[..m], &mut acc);
        acc[0] - acc[1] < 0.0
    }
    fn joint_torques(&self, t: f64, x: &[f64], tau: &mut [f64]) {
        let n = self.model.dof();
        let mut u = [0.0; MAX_INPUTS];
        let m = self.inputs(t, &mut u);
        self.model
            .joint_torques(&x[..n], &x[n..2 * n], &u[..m], &mut tau[..n]);
    }
    fn generalised_forces(&self, t: f64, q: &[f64], w: &[f64], g: &mut [f64]) {
        let n = self.model.dof();
        let mut a = [0.0; MAX_JOINTS];
        self.free_accelerations(t, q, w, &mut a[..n]);
        let mut mm = [0.0; MAX_JOINTS * MAX_JOINTS];
        self.model.mass_matrix(q, &mut mm[..n * n]);
        for i in 0..n {
            g[i] = (0..n).map(|j| mm[i * n + j] * a[j]).sum();
        }
    }
    fn free_accelerations(&self, t: f64, q: &[f64], w: &[f64], acc: &mut [f64]) {
        let mut u = [0.0; MAX_INPUTS];
        let m = self.inputs(t, &mut u);
        self.model.driven_accelerations(q, w, &u[..m], acc);
    }
    fn work_rates(&self, t: f64, x: &[f64], dwork: &mut [f64]) {
        self.powers(t, x, dwork)
    }
}

/// The free chain of a run as the integrators' [`OdeSystem`], state (q, w, W).
pub(super) struct Free<'a, R: ?Sized>(pub(super) &'a R);

impl<R: RunModel + ?Sized> OdeSystem for Free<'_, R> {
    fn dim(&self) -> usize {
        2 * self.0.model().dof() + self.0.work_components()
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.0.free_rhs(t, x, dx)
    }
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) {
        self.0.free_jacobian(t, x, jac)
    }
}

/// The locked leg of a run as an [`OdeSystem`], state (theta, W, work); its Jacobian by
/// central differences.
pub(super) struct Locked<'a, R: ?Sized>(pub(super) &'a R);

impl<R: RunModel + ?Sized> OdeSystem for Locked<'_, R> {
    fn dim(&self) -> usize {
        2 + self.0.work_components()
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.0.locked_rhs(t, x, dx)
    }
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) {
        finite_difference_jacobian(self, t, x, jac)
    }
}

/// The accelerations (rad/s^2) and, if asked, the constraint moments lambda (N m, 0 for
/// free joints) of the chain of a run at time `t` (s), full state `x` = (q, w, ...),
/// with the joints of `locks` held (see [`joints`](super::joints)).
pub(super) fn constrained_state<R: RunModel + ?Sized>(
    run: &R,
    t: f64,
    x: &[f64],
    locks: Locks,
    acc: &mut [f64],
    lambda: Option<&mut [f64]>,
) {
    let model = run.model();
    let n = model.dof();
    let (q, w) = (&x[..n], &x[n..2 * n]);
    let mut m = vec![0.0; n * n];
    let mut g = vec![0.0; n];
    model.mass_matrix(q, &mut m);
    run.generalised_forces(t, q, w, &mut g);
    joints::constrained_accelerations(&m, &g, locks, acc);
    if let Some(lambda) = lambda {
        joints::reactions(&m, &g, acc, locks, lambda);
    }
}

/// The holding moment mu_j (N m) of locked joint `j` of a run at time `t` (s), full
/// state `x`: > 0 while its stop pushes.
pub(super) fn holding_moment<R: RunModel + ?Sized>(
    run: &R,
    t: f64,
    x: &[f64],
    locks: Locks,
    j: usize,
) -> f64 {
    let n = run.model().dof();
    let (mut acc, mut lambda) = (vec![0.0; n], vec![0.0; n]);
    constrained_state(run, t, x, locks, &mut acc, Some(&mut lambda));
    joints::holding_moment(lambda[j], locks, j)
}

/// The chain of a run with the joints of `locks` held, in the full coordinates
/// (q, w, W) (see [`joints`](super::joints)); its Jacobian by central differences.
pub(super) struct Constrained<'a, R: ?Sized> {
    pub(super) run: &'a R,
    pub(super) locks: Locks,
}

impl<R: RunModel + ?Sized> OdeSystem for Constrained<'_, R> {
    fn dim(&self) -> usize {
        2 * self.run.model().dof() + self.run.work_components()
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let n = self.run.model().dof();
        dx[..n].copy_from_slice(&x[n..2 * n]);
        let (_, rest) = dx.split_at_mut(n);
        let (acc, dwork) = rest.split_at_mut(n);
        constrained_state(self.run, t, x, self.locks, acc, None);
        self.run.work_rates(t, &x[..2 * n], dwork);
    }
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) {
        finite_difference_jacobian(self, t, x, jac)
    }
}
