//! The variational equations: the flow of a chain together with tangent vectors that
//! follow it, for the fit's sensitivities and for the Lyapunov exponents.
//!
//! For x' = f(x) with x = (q, w) of dimension n = 2N (rad, rad/s), a tangent vector v
//! (a small change of the state, carried along by the flow) obeys v' = J(x(t)) v, where
//! J = df/dx is the exact [`Dynamics::state_jacobian`] of the generated mechanics.
//! [`Variational`] integrates x together with k tangent vectors, the columns of an
//! n x k matrix V obeying V' = J(x(t)) V: an augmented [`OdeSystem`] of dimension
//! n (1 + k) with state (x, V), so that any of the integrators (and their dense output
//! and event location) carry the tangents along with the state. V is stored in one of
//! two [`TangentLayout`]s: row-major (`V[i * k + j]` = component i of tangent vector j,
//! [`TangentLayout::Columns`]) or vector after vector (`V[j * n + i]`,
//! [`TangentLayout::Vectors`]). The arithmetic of V' = J V is the same in both; the
//! order of the components in the augmented state is not, and the adaptive integrators'
//! error norm sums over them in that order, so the two layouts take (slightly)
//! different steps: each use keeps the layout its results were established with. Its
//! two uses:
//!
//! - **the sensitivity matrix** S(t) = d x(t) / d x0 (n x n; entries dimensionless, s
//!   or 1/s depending on the pair of components), with k = n and V(0) = I
//!   ([`Variational::new`], [`Variational::initial_state`], [`Variational::flow`]), in
//!   the `Columns` layout: then V(t) = S(t), row-major, `S[i * n + j] = d x_i / d x0_j`.
//!   The gait numbers' gradients and the Gauss-Newton Jacobian of the fit are built
//!   from it;
//! - **the Lyapunov exponents** ([`analysis::chaos`](crate::analysis::chaos)), with
//!   k = 1 (the maximal exponent) or k = n (the spectrum) tangent vectors started from
//!   any V(0) ([`Variational::with_tangent_vectors`], [`Variational::augmented_state`])
//!   in the `Vectors` layout, and re-orthonormalised between integrations by
//!   [`gram_schmidt`](crate::numeric::linalg::gram_schmidt) with the layout's
//!   [`strides`](TangentLayout::strides). (For k = 1 the two layouts coincide.)
//!
//! **Error control.** By default the adaptive integrators measure the local error of
//! the whole augmented state, so V is in the error norm: the norm is the RMS over all
//! n (1 + k) components, the state's own error weighs 1/(1 + k) of it, and the steps
//! shrink where V grows (roughly linearly in time on the pendulum's non-isochronous
//! orbits, exponentially on chaotic ones). The Lyapunov exponents keep that: their
//! tangents' growth is the product. With [`Options::error_components`] = n the norm is
//! the state's alone (as Hairer's codes allow with componentwise tolerances): since x'
//! does not depend on V, x then takes exactly the steps of a plain run at the same
//! tolerance, bit for bit, and V rides along on them. The fit's sensitivities do that
//! ([`SensitivitySettings::error_on_state_only`](crate::gait::sensitivity::SensitivitySettings::error_on_state_only)),
//! about a fifth fewer steps on the leg; their error stays far below what Gauss-Newton
//! needs because V obeys the linearisation of the same equations on the same steps
//! (checked against finite differences to 1e-6 in `model-core/tests/suite/fit_error_norm.rs`).
//! [`DEFAULT_METHOD`] is DOP853 at 1e-10 for both uses, tighter than a plain run's
//! default.

use std::cell::RefCell;

use crate::integrate::{integrate, IntegrationError, Method, Observer, Options, Stats};
use crate::model::dynamics::{Dynamics, OdeSystem};

/// The integrator of the variational equations unless the caller picks another, for
/// the fit's sensitivities and the Lyapunov exponents alike: DOP853 with rtol = atol =
/// 1e-10 (atol in the units of each component: rad, rad/s, and those of the tangents).
/// An eighth-order method because the tangents are wanted to many digits over long
/// runs (1000 s for an exponent), at a tolerance two orders below a plain run's (with
/// the tangents in the norm the state's error is only part of it; see the module
/// documentation).
pub const DEFAULT_METHOD: Method = Method::Dop853 {
    rtol: 1e-10,
    atol: 1e-10,
};

/// Where the k tangent vectors sit in the augmented state (x, V), after x's n
/// components. Both hold the same numbers; the order decides how the adaptive
/// integrators' error norm sums them, hence the step sequence (see the module
/// documentation). For k = 1 both are the vector itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TangentLayout {
    /// The columns of a row-major n x k block: component i of tangent vector j at
    /// `V[i * k + j]`. For k = n from the identity, V is S = d x / d x0 as the fit
    /// reads it.
    Columns,
    /// The vectors one after another: component i of tangent vector j at
    /// `V[j * n + i]`. The layout the Lyapunov exponents were established with.
    Vectors,
}

impl TangentLayout {
    /// (component stride, vector stride) of n components of k vectors in this layout:
    /// component m of vector j is at `m * component_stride + j * vector_stride`.
    pub fn strides(self, n: usize, k: usize) -> (usize, usize) {
        match self {
            TangentLayout::Columns => (k, 1),
            TangentLayout::Vectors => (1, n),
        }
    }
}

/// The state equations of a [`Dynamics`] augmented with k tangent vectors obeying the
/// variational equations V' = J(x) V; an [`OdeSystem`] of dimension 2N (1 + k), the
/// tangents stored in a [`TangentLayout`].
///
/// Holds one scratch buffer for J (so `rhs` does not allocate); not `Sync`: build one
/// per thread (construction is free).
pub struct Variational<D> {
    model: D,
    tangents: usize,
    layout: TangentLayout,
    jac: RefCell<Vec<f64>>,
}

impl<D: Dynamics> Variational<D> {
    /// The system for the full sensitivity matrix S = d x / d x0: k = n = 2N tangent
    /// vectors in the [`TangentLayout::Columns`] layout (pass `&model` to borrow the
    /// model).
    pub fn new(model: D) -> Self {
        let n = 2 * model.dof();
        Self::with_tangents(model, n)
    }

    /// The system with `tangents` (k) tangent vectors as the columns of a row-major
    /// n x k block ([`TangentLayout::Columns`]).
    pub fn with_tangents(model: D, tangents: usize) -> Self {
        Self::with_layout(model, tangents, TangentLayout::Columns)
    }

    /// The system with `tangents` (k) tangent vectors stored one after another
    /// ([`TangentLayout::Vectors`]), as the Lyapunov exponents use them.
    pub fn with_tangent_vectors(model: D, tangents: usize) -> Self {
        Self::with_layout(model, tangents, TangentLayout::Vectors)
    }

    /// The system with `tangents` (k) tangent vectors in `layout`.
    pub fn with_layout(model: D, tangents: usize, layout: TangentLayout) -> Self {
        let n = 2 * model.dof();
        Variational {
            model,
            tangents,
            layout,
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

    /// Number k of tangent vectors.
    pub fn tangents(&self) -> usize {
        self.tangents
    }

    /// How the tangent vectors are stored after x.
    pub fn layout(&self) -> TangentLayout {
        self.layout
    }

    /// (component stride, vector stride) of the tangent block (V, after x): component m
    /// of tangent vector j is at `V[m * component_stride + j * vector_stride]`.
    pub fn tangent_strides(&self) -> (usize, usize) {
        self.layout.strides(self.state_dim(), self.tangents)
    }

    /// The augmented initial state (x0, V0) with V0 = the first k columns of the
    /// identity (tangent vector j = unit vector e_j); for k = n, S(0) = I.
    ///
    /// # Panics
    /// If `x0.len()` is not [`Variational::state_dim`] (a programming error).
    pub fn initial_state(&self, x0: &[f64]) -> Vec<f64> {
        let (n, k) = (self.state_dim(), self.tangents);
        assert_eq!(x0.len(), n, "initial state must have 2N components");
        let (component_stride, vector_stride) = self.tangent_strides();
        let mut y = vec![0.0; n + n * k];
        y[..n].copy_from_slice(x0);
        for j in 0..k.min(n) {
            y[n + j * component_stride + j * vector_stride] = 1.0;
        }
        y
    }

    /// The augmented state (x0, V0) for given initial tangents `v0`, n k numbers in this
    /// system's [`layout`](Variational::layout) (`Columns`: `v0[i * k + j]`, `Vectors`:
    /// `v0[j * n + i]` is component i of tangent vector j; for k = 1 simply the vector).
    ///
    /// # Panics
    /// If `x0` does not have n components or `v0` n k (a programming error).
    pub fn augmented_state(&self, x0: &[f64], v0: &[f64]) -> Vec<f64> {
        let (n, k) = (self.state_dim(), self.tangents);
        assert_eq!(x0.len(), n, "initial state must have 2N components");
        assert_eq!(v0.len(), n * k, "initial tangents must be 2N x k");
        let mut y = Vec::with_capacity(n + n * k);
        y.extend_from_slice(x0);
        y.extend_from_slice(v0);
        y
    }

    /// Splits an augmented state into x (length n) and V (n k, in this system's layout).
    pub fn split<'y>(&self, y: &'y [f64]) -> (&'y [f64], &'y [f64]) {
        y.split_at(self.state_dim())
    }

    /// Integrates the state and its tangents from (x0, V0 = first k columns of I) at
    /// t = 0 to `t_end` (s) with `method`, showing each step to `observer` (`()` for
    /// none). A convenience over [`integrate`] for callers who want x(t_end) and
    /// S(t_end) only (S in this system's layout: row-major for [`Variational::new`]).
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
    /// S(t) = d x(t) / d x0 in the system's [`TangentLayout`] (n x n row-major for
    /// [`Variational::new`]).
    pub sensitivity: Vec<f64>,
    /// Work of the integration.
    pub stats: Stats,
}

impl<D: Dynamics> OdeSystem for Variational<D> {
    fn dim(&self) -> usize {
        self.state_dim() * (1 + self.tangents)
    }

    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let dof = self.model.dof();
        let (n, k) = (2 * dof, self.tangents);
        let (x, v) = y.split_at(n);
        let (dx, dv) = dy.split_at_mut(n);
        let (q, w) = x.split_at(dof);
        dx[..dof].copy_from_slice(w);
        self.model.accelerations(q, w, &mut dx[dof..]);
        let mut jac = self.jac.borrow_mut();
        self.model.state_jacobian(q, w, &mut jac);
        // The shapes in use get their own copies of the product, in which k is a
        // constant as n (from the model's dof) is: the loops then unroll, which is most
        // of the cost of these equations beyond the model's own right-hand side. One
        // vector is a plain matrix-vector product (row times vector, no branches), the
        // same in both layouts.
        match (self.layout, k) {
            (_, 1) => multiply_vector(&jac, v, dv, n),
            (TangentLayout::Columns, _) if k == n => multiply_columns(&jac, v, dv, n, n),
            (TangentLayout::Columns, _) => multiply_columns(&jac, v, dv, n, k),
            (TangentLayout::Vectors, _) => multiply_vectors(&jac, v, dv, n),
        }
    }
}

/// dv = J v for J n x n row-major and one vector v of length n: each component a
/// sequential sum over m of J[i][m] v[m].
#[inline(always)]
fn multiply_vector(jac: &[f64], v: &[f64], dv: &mut [f64], n: usize) {
    // Slicing to n (a constant once the model is inlined) lets the loops unroll.
    let (v, dv) = (&v[..n], &mut dv[..n]);
    for (i, out) in dv.iter_mut().enumerate() {
        let row = &jac[i * n..(i + 1) * n];
        *out = row.iter().zip(v).map(|(a, b)| a * b).sum();
    }
}

/// dv = J V for J n x n and V n x k, all row-major ([`TangentLayout::Columns`]), row by
/// row; J's zeros (half of its top rows: d q' / d q = 0) are skipped.
#[inline(always)]
fn multiply_columns(jac: &[f64], v: &[f64], dv: &mut [f64], n: usize, k: usize) {
    for i in 0..n {
        let row = &jac[i * n..(i + 1) * n];
        let out = &mut dv[i * k..(i + 1) * k];
        out.iter_mut().for_each(|o| *o = 0.0);
        for (m, &jim) in row.iter().enumerate() {
            if jim != 0.0 {
                let vm = &v[m * k..(m + 1) * k];
                for (o, &vmj) in out.iter_mut().zip(vm) {
                    *o += jim * vmj;
                }
            }
        }
    }
}

/// dv_j = J v_j for J n x n row-major and the k vectors v_j stored one after another
/// ([`TangentLayout::Vectors`]): a matrix-vector product per vector, each component a
/// sequential sum over m (the arithmetic of the Lyapunov code before the two systems
/// were merged, which the pinned spectrum in `model-core/tests/suite/chaos.rs` guards).
#[inline(always)]
fn multiply_vectors(jac: &[f64], v: &[f64], dv: &mut [f64], n: usize) {
    for (vj, dvj) in v.chunks_exact(n).zip(dv.chunks_exact_mut(n)) {
        multiply_vector(jac, vj, dvj, n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::leg::{PaperLeg, PaperLegParams};

    /// The point-mass double pendulum: two 1 kg masses on 1 m rods, g = 9.81 m/s^2.
    fn pendulum() -> PaperLeg {
        PaperLeg::new(PaperLegParams {
            g: 9.81,
            L1: 1.0,
            m1: 1.0,
            C1: 1.0,
            I1: 1.0,
            L2: 1.0,
            m2: 1.0,
            C2: 1.0,
            I2: 1.0,
        })
    }

    #[test]
    fn tangents_are_the_columns_of_a_row_major_block() {
        let sys = Variational::with_tangents(pendulum(), 2);
        assert_eq!((sys.state_dim(), sys.tangents(), sys.dim()), (4, 2, 12));
        let x0 = [0.1, -0.2, 0.3, -0.4];
        let y0 = sys.initial_state(&x0);
        // V0 = the first two columns of I, row-major 4 x 2.
        assert_eq!(y0[4..], [1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0], "{y0:?}");
        let v0 = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let y = sys.augmented_state(&x0, &v0);
        assert_eq!(sys.split(&y), (&x0[..], &v0[..]));
    }

    #[test]
    fn tangent_vectors_can_be_stored_one_after_another() {
        let sys = Variational::with_tangent_vectors(pendulum(), 2);
        assert_eq!(sys.layout(), TangentLayout::Vectors);
        assert_eq!((sys.state_dim(), sys.tangents(), sys.dim()), (4, 2, 12));
        assert_eq!(sys.tangent_strides(), (1, 4));
        assert_eq!(
            Variational::new(pendulum()).layout(),
            TangentLayout::Columns
        );
        assert_eq!(Variational::new(pendulum()).tangent_strides(), (4, 1));
        let x0 = [0.1, -0.2, 0.3, -0.4];
        let y0 = sys.initial_state(&x0);
        // V0 = e_0 then e_1, each a block of four.
        assert_eq!(y0[4..], [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0], "{y0:?}");
    }

    /// The two layouts hold the same numbers and compute the same V' = J V, exactly
    /// (the same products summed in the same order over m), only stored transposed.
    #[test]
    fn both_layouts_have_the_same_right_hand_side() {
        let model = pendulum();
        let x = [1.2, -0.4, 0.7, -2.5];
        // Four tangent vectors, one after another.
        let vectors: Vec<f64> = (0..16).map(|i| ((i * 7 % 11) as f64 - 5.0) / 3.0).collect();
        let columns: Vec<f64> = (0..16).map(|i| vectors[(i % 4) * 4 + i / 4]).collect();
        for k in [1, 2, 4] {
            let by_vectors = Variational::with_tangent_vectors(&model, k);
            let by_columns = Variational::with_tangents(&model, k);
            let v: Vec<f64> = vectors[..4 * k].to_vec();
            let c: Vec<f64> = (0..4 * k).map(|i| v[(i % k) * 4 + i / k]).collect();
            if k == 4 {
                assert_eq!(c, columns);
            }
            let (mut dy_v, mut dy_c) = (vec![0.0; 4 + 4 * k], vec![0.0; 4 + 4 * k]);
            by_vectors.rhs(0.0, &by_vectors.augmented_state(&x, &v), &mut dy_v);
            by_columns.rhs(0.0, &by_columns.augmented_state(&x, &c), &mut dy_c);
            assert_eq!(dy_v[..4], dy_c[..4]);
            for j in 0..k {
                for i in 0..4 {
                    assert_eq!(
                        dy_v[4 + j * 4 + i],
                        dy_c[4 + i * k + j],
                        "k {k}: V'[{i}, {j}]"
                    );
                }
            }
        }
    }

    /// Linearity: k tangent vectors started from V0 end at S(t) V0, S from the full
    /// system (two different integrations, so to the tolerance only).
    #[test]
    fn tangent_vectors_follow_the_sensitivity_matrix() {
        let model = pendulum();
        let x0 = [1.2, 0.4, 0.0, -0.5];
        let t_end = 2.0;
        let method = Method::Dop853 {
            rtol: 1e-12,
            atol: 1e-12,
        };
        let options = Options::default();
        let full = Variational::new(&model)
            .flow(&x0, t_end, method, &options, ())
            .expect("full flow");
        let s = &full.sensitivity;
        let v0 = [0.5, -1.0, 0.25, 2.0, 0.0, 1.0, -0.5, 0.0]; // 4 x 2 row-major
        let sys = Variational::with_tangents(&model, 2);
        let out = integrate(
            &sys,
            method,
            0.0,
            &sys.augmented_state(&x0, &v0),
            t_end,
            &options,
            (),
        )
        .expect("tangent flow");
        let (x, v) = sys.split(&out.x);
        let scale = s.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for i in 0..4 {
            assert!((x[i] - full.x[i]).abs() < 1e-9, "x[{i}]");
            for j in 0..2 {
                let expected: f64 = (0..4).map(|m| s[i * 4 + m] * v0[m * 2 + j]).sum();
                assert!(
                    (v[i * 2 + j] - expected).abs() < 1e-8 * scale,
                    "V[{i}, {j}] = {} vs (S V0) = {expected}",
                    v[i * 2 + j]
                );
            }
        }
    }
}
