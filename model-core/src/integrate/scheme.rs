//! The contract between a one-step method and the step loops in
//! [`driver`](super::driver): what a method must do per step, and nothing about loops,
//! error control or observers.

use std::cell::Cell;

use super::error::IntegrationError;
use super::observer::DenseOutput;
use super::options::{Options, Tolerance};
use super::stats::Stats;
use crate::model::dynamics::OdeSystem;

/// Controller defaults of an embedded method (see [`Options`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ControllerDefaults {
    /// Order q of the error estimate; the controller exponent is 1 / (q + 1).
    pub error_order: u32,
    /// Smallest step ratio.
    pub min_factor: f64,
    /// Largest step ratio.
    pub max_factor: f64,
    /// PI exponent of the previous error.
    pub beta: f64,
    /// Weight of `beta` subtracted from the exponent of the current error (Hairer's
    /// codes: 0.75 in DOPRI5, 0.2 in DOP853).
    pub beta_coupling: f64,
}

/// A one-step method, with buffers allocated once in [`Scheme::new`].
///
/// Per step the loop calls `attempt` (possibly several times if the error control
/// rejects), then `finish` once the step is accepted, then builds the `dense` view for
/// the observer, then `advance` before the next step.
pub(crate) trait Scheme {
    /// Classical order of the propagated solution.
    const ORDER: u32;
    /// Dense output borrowed from the scheme's buffers.
    type Dense<'a>: DenseOutput
    where
        Self: 'a;

    /// Allocates all buffers for dimension `dim`.
    fn new(dim: usize, options: &Options) -> Self;
    /// Prepares the first step from (t0, x0), e.g. evaluates f(t0, x0).
    fn start<S: OdeSystem + ?Sized>(&mut self, sys: &S, t0: f64, x0: &[f64]);
    /// f(t, x) at the current step start (valid after `start` and `advance`).
    fn f0(&self) -> &[f64];
    /// Takes a trial step of size `h` from (t, x0) and writes the result into `x1`.
    /// With `tol`, returns the scaled error norm (accept when <= 1); without, 0.
    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        x0: &[f64],
        x1: &mut [f64],
        tol: Option<&Tolerance>,
    ) -> Result<f64, IntegrationError>;
    /// Completes an accepted step: evaluates f(t + h, x1) where the method needs it
    /// and prepares the dense output.
    fn finish<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, h: f64, x0: &[f64], x1: &[f64]);
    /// The interpolant of the accepted step [t, t + h].
    fn dense<'a>(
        &'a self,
        sys: &'a dyn OdeSystem,
        t: f64,
        h: f64,
        x0: &'a [f64],
        x1: &'a [f64],
    ) -> Self::Dense<'a>;
    /// f(t + h, x1) of the accepted step, when the method has it (first same as last),
    /// valid between `finish` and `advance`; None otherwise.
    fn f_end(&self) -> Option<&[f64]> {
        None
    }
    /// Makes the end of the accepted step the start of the next.
    fn advance(&mut self);
    /// Adds method-specific counters (Newton iterations, LU factorisations).
    fn add_stats(&self, _stats: &mut Stats) {}
}

/// Embedded methods additionally provide an error estimate and controller defaults.
pub(crate) trait Embedded: Scheme {
    const CONTROLLER: ControllerDefaults;
}

/// Counts the calls to a system (interior mutability, so that observers holding only
/// `&dyn OdeSystem` are counted too).
pub(crate) struct Counted<'s, S: ?Sized> {
    inner: &'s S,
    rhs: Cell<u64>,
    jacobian: Cell<u64>,
}

impl<'s, S: OdeSystem + ?Sized> Counted<'s, S> {
    pub fn new(inner: &'s S) -> Self {
        Counted {
            inner,
            rhs: Cell::new(0),
            jacobian: Cell::new(0),
        }
    }
    pub fn rhs_count(&self) -> u64 {
        self.rhs.get()
    }
    pub fn jacobian_count(&self) -> u64 {
        self.jacobian.get()
    }
}

impl<S: OdeSystem + ?Sized> OdeSystem for Counted<'_, S> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    #[inline]
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.rhs.set(self.rhs.get() + 1);
        self.inner.rhs(t, x, dx)
    }
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) {
        self.jacobian.set(self.jacobian.get() + 1);
        self.inner.jacobian(t, x, jac)
    }
}

/// out = x0 + h * sum_j w_j k_j over a sparse list of (stage, weight), with the stages
/// stored contiguously (`k[j * n .. (j + 1) * n]`).
///
/// The state dimensions of the shipped chains (2, 4, 6, 8: one to four segments) run a
/// copy compiled for that dimension, with the sums in registers and one bounds check
/// per stage instead of one per stage and component; any other dimension runs the
/// general loop. Both add each component's terms in the order of `weights` from 0.0, so
/// they give the same result to the last bit.
#[inline]
pub(crate) fn combine(out: &mut [f64], x0: &[f64], h: f64, weights: &[(usize, f64)], k: &[f64]) {
    match x0.len() {
        2 => combine_fixed::<2>(out, x0, h, weights, k),
        4 => combine_fixed::<4>(out, x0, h, weights, k),
        6 => combine_fixed::<6>(out, x0, h, weights, k),
        8 => combine_fixed::<8>(out, x0, h, weights, k),
        _ => combine_any(out, x0, h, weights, k),
    }
}

#[inline(always)]
pub(crate) fn combine_fixed<const N: usize>(
    out: &mut [f64],
    x0: &[f64],
    h: f64,
    weights: &[(usize, f64)],
    k: &[f64],
) {
    advance_fixed::<N>(out, x0, h, &weighted_sum::<N>(weights, k));
}

/// sum_j w_j k_j over a sparse list of (stage, weight), for dimension N: each
/// component's terms in the order of `weights`, from 0.0.
#[inline(always)]
pub(crate) fn weighted_sum<const N: usize>(weights: &[(usize, f64)], k: &[f64]) -> [f64; N] {
    let (stages, _) = k.as_chunks::<N>();
    let mut sum = [0.0; N];
    for &(j, w) in weights {
        let kj = &stages[j];
        for i in 0..N {
            sum[i] += w * kj[i];
        }
    }
    sum
}

/// out = x0 + h sum, for dimension N ([`combine_fixed`] with the sum already made).
#[inline(always)]
pub(crate) fn advance_fixed<const N: usize>(out: &mut [f64], x0: &[f64], h: f64, sum: &[f64; N]) {
    let x0: &[f64; N] = x0.try_into().expect("x0 has N components");
    let out: &mut [f64; N] = (&mut out[..N]).try_into().expect("out has N components");
    for i in 0..N {
        out[i] = x0[i] + h * sum[i];
    }
}

/// out = x0 + h sum_j w_j k_j for any dimension ([`combine`]'s general case).
///
/// Stage by stage over all components, with `out` holding the sums: each component's
/// terms are still added in the order of `weights` from 0.0 (the same bits as a sum per
/// component), but the loop over the components vectorises, which a variational
/// system's 20 to 42 components use.
#[inline]
fn combine_any(out: &mut [f64], x0: &[f64], h: f64, weights: &[(usize, f64)], k: &[f64]) {
    let n = x0.len();
    let out = &mut out[..n];
    out.fill(0.0);
    for &(j, w) in weights {
        for (o, &kj) in out.iter_mut().zip(&k[j * n..(j + 1) * n]) {
            *o += w * kj;
        }
    }
    for (o, &x) in out.iter_mut().zip(x0) {
        *o = x + h * *o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every dimension, fixed-size copy or general loop, gives the plain sum per
    /// component (terms in the order of the weights, from 0.0) to the last bit.
    #[test]
    fn every_dimension_combines_identically() {
        let weights = [(0, 0.3), (2, -1.7), (1, 0.25), (3, 1.0 / 3.0)];
        for n in 1..=45 {
            let k: Vec<f64> = (0..4 * n).map(|i| (i as f64 * 0.37).sin() * 1e3).collect();
            let x0: Vec<f64> = (0..n).map(|i| 1.0 / (i as f64 + 1.7)).collect();
            let plain: Vec<f64> = (0..n)
                .map(|i| {
                    let mut s = 0.0;
                    for &(j, w) in &weights {
                        s += w * k[j * n + i];
                    }
                    x0[i] + 0.013 * s
                })
                .collect();
            let (mut fast, mut general) = (vec![f64::NAN; n], vec![f64::NAN; n]);
            combine(&mut fast, &x0, 0.013, &weights, &k);
            combine_any(&mut general, &x0, 0.013, &weights, &k);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&plain), "n = {n}");
            assert_eq!(bits(&general), bits(&plain), "n = {n}");
        }
    }
}
