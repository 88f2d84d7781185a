//! Joints and the torques acting at them: the interface of a chain with joint elements.
//!
//! Joint j of an N-segment chain acts between segment j - 1 and segment j, with joint 0
//! (the hip of a leg) between the fixed pelvis and segment 1, so an N-segment chain has
//! N joints. Each joint acts on its relative angle phi_j = theta_j - theta_{j-1}
//! (theta_{-1} = 0, the pelvis), so for a leg phi_0 = theta1 (the hip) and
//! phi_1 = theta2 - theta1 (the knee; the knee's flexion is -phi_1).
//!
//! A joint may carry a torque input u (a control, N m), a linear viscous damper
//! (c, N m s/rad) and a linear spring about a rest angle (k, N m/rad; r, rad). Its total
//! torque is tau_j = u_j - c_j phi_j' - k_j (phi_j - r_j), and by virtual work
//! (delta W = sum_j tau_j delta phi_j) the generalised forces are
//! Q_i = tau_i - tau_{i+1} (tau_N = 0): for a leg Q1 = tau_h - tau_k and Q2 = tau_k.
//! They are the source terms on the right-hand side of the paper's Eq. 28-29
//! (Section 8): M(q) q'' = f(q, w) + Q.

use crate::model::dynamics::{Dynamics, OdeSystem};

/// A chain with joint elements and torque inputs, as the `limb_model!` macro derives it
/// for every model (with no inputs and no elements where none are declared).
///
/// [`Dynamics::accelerations`] of such a model is the motion with every input at zero
/// (dampers and springs acting); the methods here add the inputs u, one per declared
/// torque input in declaration order, in N m.
pub trait Driven: Dynamics {
    /// Number m of torque inputs.
    fn inputs(&self) -> usize;
    /// The joint (0 = the hip) that input `k` drives.
    fn input_joint(&self, k: usize) -> usize;
    /// The declared name of joint `j`, if it was named (`hip`, `knee`), borrowed from
    /// the model: a model built at run time owns its names, so no name is leaked to
    /// give it the `'static` lifetime.
    fn joint_name(&self, j: usize) -> Option<&str>;
    /// Explicit accelerations q'' (rad/s^2) at (q, w) under the inputs `u` (N m, length
    /// [`Driven::inputs`]).
    fn driven_accelerations(&self, q: &[f64], w: &[f64], u: &[f64], acc: &mut [f64]);
    /// The Jacobians of the first-order system x' = (w, q''(q, w, u)): with respect to
    /// the state, `jac_x` (2N x 2N, row-major), and to the inputs, `jac_u` (2N x m,
    /// row-major; its first N rows are zero).
    fn driven_jacobians(
        &self,
        q: &[f64],
        w: &[f64],
        u: &[f64],
        jac_x: &mut [f64],
        jac_u: &mut [f64],
    );
    /// Each joint's total torque tau_j (N m, N entries): its input plus its damper and
    /// spring torques.
    fn joint_torques(&self, q: &[f64], w: &[f64], u: &[f64], tau: &mut [f64]);

    /// The index of the joint named `name`.
    fn joint_index(&self, name: &str) -> Option<usize> {
        (0..self.dof()).find(|&j| self.joint_name(j) == Some(name))
    }
    /// The input that drives joint `j`, if it has one.
    fn input_at_joint(&self, j: usize) -> Option<usize> {
        (0..self.inputs()).find(|&k| self.input_joint(k) == j)
    }
}

/// Relative joint velocities phi_j' = w_j - w_{j-1} (rad/s), the rates at which the
/// joint torques do work: the power at joint j is tau_j phi_j' (W).
pub fn joint_rates(w: &[f64], rates: &mut [f64]) {
    for j in 0..w.len() {
        rates[j] = w[j] - if j == 0 { 0.0 } else { w[j - 1] };
    }
}

/// The inputs as functions of time: writes u(t) (N m) for a [`Driven`] model.
pub trait InputSchedule {
    /// Writes the inputs at time `t` (s) into `u`.
    fn inputs_at(&self, t: f64, u: &mut [f64]);
}

/// No inputs, or every input at zero.
#[derive(Clone, Copy, Debug, Default)]
pub struct ZeroInputs;

impl InputSchedule for ZeroInputs {
    fn inputs_at(&self, _t: f64, u: &mut [f64]) {
        u.fill(0.0);
    }
}

/// The largest number of inputs [`DrivenFirstOrder`] evaluates without allocating.
pub const MAX_INPUTS: usize = 8;

/// Adapts a [`Driven`] model and its input schedule to the integrators' [`OdeSystem`],
/// with state x = (q, w), the inputs evaluated at each stage's time.
#[derive(Clone, Copy, Debug)]
pub struct DrivenFirstOrder<'a, D: ?Sized, U> {
    /// The model.
    pub model: &'a D,
    /// u(t).
    pub schedule: &'a U,
}

impl<D: Driven + ?Sized, U: InputSchedule> OdeSystem for DrivenFirstOrder<'_, D, U> {
    fn dim(&self) -> usize {
        2 * self.model.dof()
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let n = self.model.dof();
        let m = self.model.inputs();
        assert!(m <= MAX_INPUTS, "at most {MAX_INPUTS} inputs");
        let mut u = [0.0; MAX_INPUTS];
        self.schedule.inputs_at(t, &mut u[..m]);
        let (q, w) = x.split_at(n);
        let (dq, dw) = dx.split_at_mut(n);
        dq.copy_from_slice(w);
        self.model.driven_accelerations(q, w, &u[..m], dw);
    }
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) {
        let n = self.model.dof();
        let m = self.model.inputs();
        let mut u = [0.0; MAX_INPUTS];
        self.schedule.inputs_at(t, &mut u[..m]);
        // The input columns are not needed here; a stack buffer holds them for chains
        // of up to 16 segments, a heap one beyond.
        let mut stack = [0.0; 2 * 16 * MAX_INPUTS];
        let mut heap = Vec::new();
        let jac_u: &mut [f64] = if 2 * n * m <= stack.len() {
            &mut stack[..2 * n * m]
        } else {
            heap.resize(2 * n * m, 0.0);
            &mut heap
        };
        let (q, w) = x.split_at(n);
        self.model.driven_jacobians(q, w, &u[..m], jac, jac_u);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_rates_are_relative_to_the_joint_above() {
        let mut rates = [0.0; 3];
        joint_rates(&[1.0, 3.0, 2.5], &mut rates);
        assert_eq!(rates, [1.0, 2.0, -0.5]);
    }
}
