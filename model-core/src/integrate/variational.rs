//! The variational equations: the flow of a chain together with its sensitivity to the
//! initial state.
//!
//! For x' = f(x) with x = (q, w) of dimension n = 2N (rad, rad/s), the sensitivity
//! matrix S(t) = d x(t) / d x0 (n x n; entries dimensionless, s or 1/s depending on the
//! pair of components) obeys S' = J(x(t)) S with S(0) = I, where J = df/dx is the exact
//! [`Dynamics::state_jacobian`] of the generated mechanics. [`Variational`] is the
//! augmented [`OdeSystem`] of dimension n + n^2 with state (x, S), S stored row-major
//! (`S[i * n + j] = d x_i / d x0_j`), so that any of the integrators (and their dense
//! output and event location) carry the sensitivities along with the state.
//!
//! **Error control.** The adaptive integrators measure the local error of the whole
//! augmented state, so S is in the error norm. That is deliberate: the sensitivities are
//! the product this system exists for (the Gauss-Newton Jacobian of the fit is built
//! from them), and with S excluded nothing would bound their error; the cost is a few
//! more steps where S grows (it does, roughly linearly in time, on the pendulum's
//! non-isochronous orbits). The norm is the RMS over all n + n^2 components, so the
//! state's own error weighs 1/(n + 1) of it: use tolerances a little tighter than for a
//! plain run ([`DEFAULT_METHOD`] is DOP853 at 1e-10).

use std::cell::RefCell;

use crate::integrate::{integrate, IntegrationError, Method, Observer, Options, Stats};
use crate::model::dynamics::{Dynamics, OdeSystem};

/// The integrator used for sensitivities unless the caller picks another: DOP853 with
/// rtol = atol = 1e-10 (atol in the units of each component: rad, rad/s, and those of S).
pub const DEFAULT_METHOD: Method = Method::Dop853 {
    rtol: 1e-10,
    atol: 1e-10,
};

/// The state equations of a [`Dynamics`] augmented with the variational equations
/// S' = J(x) S; an [`OdeSystem`] of dimension 2N + (2N)^2.
///
/// Holds one scratch buffer for J (so `rhs` does not allocate); not `Sync`: build one
/// per thread (construction is free).
pub struct Variational<D> {
    model: D,
    jac: RefCell<Vec<f64>>,
}

impl<D: Dynamics> Variational<D> {
    /// The variational system of `model` (pass `&model` to borrow it).
    pub fn new(model: D) -> Self {
        let n = 2 * model.dof();
        Variational {
            model,
            jac: RefCell::new(vec![0.0; n * n]),
        }
    }

    /// The underlying model.
    pub fn model(&self) -> &D {
        &self.model
    }

    /// Dimension n = 2N of the mechanical state x = (q, w).
    pub fn state_dim(&self) -> usize {
        2 * self.model.dof()
    }

    /// The augmented initial state (x0, I): S(0) = I.
    ///
    /// # Panics
    /// If `x0.len()` is not [`Variational::state_dim`] (a programming error).
    pub fn initial_state(&self, x0: &[f64]) -> Vec<f64> {
        let n = self.state_dim();
        assert_eq!(x0.len(), n, "initial state must have 2N components");
        let mut y = vec![0.0; n + n * n];
        y[..n].copy_from_slice(x0);
        for i in 0..n {
            y[n + i * n + i] = 1.0;
        }
        y
    }

    /// Splits an augmented state into x (length n) and S (n x n row-major).
    pub fn split<'y>(&self, y: &'y [f64]) -> (&'y [f64], &'y [f64]) {
        y.split_at(self.state_dim())
    }

    /// Integrates the state and its sensitivity from t = 0 to `t_end` (s) with `method`,
    /// showing each step to `observer` (`()` for none). A convenience over
    /// [`integrate`] for callers who want x(t_end) and S(t_end) only.
    pub fn flow<O: Observer>(
        &self,
        x0: &[f64],
        t_end: f64,
        method: Method,
        options: &Options,
        observer: O,
    ) -> Result<Flow, IntegrationError> {
        if x0.len() != self.state_dim() {
            return Err(IntegrationError::DimensionMismatch {
                expected: self.state_dim(),
                found: x0.len(),
            });
        }
        let y0 = self.initial_state(x0);
        let out = integrate(self, method, 0.0, &y0, t_end, options, observer)?;
        let (x, s) = self.split(&out.x);
        Ok(Flow {
            t: out.t,
            x: x.to_vec(),
            sensitivity: s.to_vec(),
            stats: out.stats,
        })
    }
}

/// Where [`Variational::flow`] ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Flow {
    /// Final time (s).
    pub t: f64,
    /// State x(t) = (q, w) (rad, rad/s).
    pub x: Vec<f64>,
    /// S(t) = d x(t) / d x0, n x n row-major.
    pub sensitivity: Vec<f64>,
    /// Work of the integration.
    pub stats: Stats,
}

impl<D: Dynamics> OdeSystem for Variational<D> {
    fn dim(&self) -> usize {
        let n = self.state_dim();
        n + n * n
    }

    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let dof = self.model.dof();
        let n = 2 * dof;
        let (x, s) = y.split_at(n);
        let (dx, ds) = dy.split_at_mut(n);
        let (q, w) = x.split_at(dof);
        dx[..dof].copy_from_slice(w);
        self.model.accelerations(q, w, &mut dx[dof..]);
        let mut jac = self.jac.borrow_mut();
        self.model.state_jacobian(q, w, &mut jac);
        // S' = J S, both n x n row-major.
        for i in 0..n {
            let row = &jac[i * n..(i + 1) * n];
            let out = &mut ds[i * n..(i + 1) * n];
            out.iter_mut().for_each(|v| *v = 0.0);
            for (k, &jik) in row.iter().enumerate() {
                if jik != 0.0 {
                    let sk = &s[k * n..(k + 1) * n];
                    for (o, &skj) in out.iter_mut().zip(sk) {
                        *o += jik * skj;
                    }
                }
            }
        }
    }
}
