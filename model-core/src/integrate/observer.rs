//! What a caller sees of an integration: each accepted step with its dense output.
//!
//! The integrators do not store the trajectory. After every accepted step they hand an
//! [`Observer`] a [`Step`]: the two end points and a continuous interpolant valid over
//! the step. From that one view a caller can sample at a fixed DT
//! ([`Sampler`](super::Sampler), [`Samples`](super::Samples)), stream with bounded
//! memory, or locate events ([`EventDetector`](super::EventDetector)); and by returning
//! a [`Control`] it can stop the integration, at the step end or at any instant inside
//! the step (a terminal event).

use super::error::IntegrationError;
use crate::model::dynamics::OdeSystem;

/// The observer's answer after seeing a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// Go on integrating.
    Continue,
    /// Stop at the end of this step.
    Stop,
    /// Stop at time `t` (s) inside this step (t0 < t <= t1); the integration returns
    /// the dense-output state there. A `t` outside the step is clamped into it.
    StopAt(f64),
}

impl Control {
    /// The earlier of two requests: `Continue` < `StopAt(t)` < `Stop`, and the smaller
    /// time of two `StopAt`.
    pub fn earliest(self, other: Control) -> Control {
        match (self, other) {
            (Control::Continue, c) | (c, Control::Continue) => c,
            (Control::StopAt(a), Control::StopAt(b)) => Control::StopAt(a.min(b)),
            (Control::StopAt(a), Control::Stop) | (Control::Stop, Control::StopAt(a)) => {
                Control::StopAt(a)
            }
            (Control::Stop, Control::Stop) => Control::Stop,
        }
    }

    /// True unless `Continue`.
    pub fn is_stop(self) -> bool {
        !matches!(self, Control::Continue)
    }
}

/// A continuous approximation of the solution over one step (the method's dense output,
/// or "continuous extension"), accurate to about the method's local error.
pub trait DenseOutput {
    /// Writes the interpolated state at time `t` (s) into `out` (length = dimension).
    /// Meant for t in the step; outside it the polynomial is extrapolated.
    fn state_at(&self, t: f64, out: &mut [f64]);

    /// Component `i` of the interpolated state at `t` (s), the same value as
    /// `state_at`'s: for root finding on one component, where the rest of the state
    /// is not needed. `scratch` (length = dimension) is free for the default, which
    /// interpolates the whole state into it.
    fn component_at(&self, t: f64, i: usize, scratch: &mut [f64]) -> f64 {
        self.state_at(t, scratch);
        scratch[i]
    }

    /// Components `i` minus `j` of the interpolated state at `t` (s), as from
    /// `state_at`; the default interpolates the whole state once into `scratch`.
    fn difference_at(&self, t: f64, i: usize, j: usize, scratch: &mut [f64]) -> f64 {
        self.state_at(t, scratch);
        scratch[i] - scratch[j]
    }
}

/// One accepted step from `t0` to `t1` (s), as shown to an [`Observer`].
///
/// The step borrows the integrator's buffers, so it lives only during the observer
/// call; copy what must outlive it.
#[derive(Clone, Copy)]
pub struct Step<'a> {
    /// Start time (s).
    pub t0: f64,
    /// End time (s).
    pub t1: f64,
    /// State at `t0`.
    pub x0: &'a [f64],
    /// State at `t1`.
    pub x1: &'a [f64],
    dense: &'a dyn DenseOutput,
    system: &'a dyn OdeSystem,
    rate_end: Option<&'a [f64]>,
}

impl<'a> Step<'a> {
    /// Assembles a step view (used by the integrators, and by observers that forward a
    /// truncated step).
    pub fn new(
        t0: f64,
        t1: f64,
        x0: &'a [f64],
        x1: &'a [f64],
        dense: &'a dyn DenseOutput,
        system: &'a dyn OdeSystem,
    ) -> Self {
        Step {
            t0,
            t1,
            x0,
            x1,
            dense,
            system,
            rate_end: None,
        }
    }

    /// The same step, with f(t1, x1) known (a method's first-same-as-last stage), so
    /// that observers needing the rate at the step's end need not evaluate it again.
    pub fn with_rate_at_end(mut self, rate: &'a [f64]) -> Self {
        self.rate_end = Some(rate);
        self
    }

    /// f(t1, x1), when the integrator supplied it (see [`Step::with_rate_at_end`]).
    pub fn rate_at_end(&self) -> Option<&'a [f64]> {
        self.rate_end
    }

    /// Step size t1 - t0 (s).
    pub fn h(&self) -> f64 {
        self.t1 - self.t0
    }

    /// Dimension of the state.
    pub fn dim(&self) -> usize {
        self.x0.len()
    }

    /// Dense-output state at `t` (s), t0 <= t <= t1, written into `out`. The ends
    /// return exactly `x0` and `x1`.
    pub fn state_at(&self, t: f64, out: &mut [f64]) {
        if t == self.t1 {
            out.copy_from_slice(self.x1);
        } else if t == self.t0 {
            out.copy_from_slice(self.x0);
        } else {
            self.dense.state_at(t, out);
        }
    }

    /// Component `i` of [`Step::state_at`]`(t)`, computing only that component where
    /// the interpolant allows; `scratch` has the state's length.
    pub fn component_at(&self, t: f64, i: usize, scratch: &mut [f64]) -> f64 {
        if t == self.t1 {
            self.x1[i]
        } else if t == self.t0 {
            self.x0[i]
        } else {
            self.dense.component_at(t, i, scratch)
        }
    }

    /// Components `i` minus `j` of [`Step::state_at`]`(t)` (see [`Step::component_at`]).
    pub fn difference_at(&self, t: f64, i: usize, j: usize, scratch: &mut [f64]) -> f64 {
        if t == self.t1 {
            self.x1[i] - self.x1[j]
        } else if t == self.t0 {
            self.x0[i] - self.x0[j]
        } else {
            self.dense.difference_at(t, i, j, scratch)
        }
    }

    /// Evaluates the system's right-hand side f(t, x) (counted in the statistics), e.g.
    /// to get rates at an interpolated state.
    pub fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.system.rhs(t, x, dx)
    }

    /// The interpolant, e.g. to keep using it for a sub-interval.
    pub fn dense(&self) -> &'a dyn DenseOutput {
        self.dense
    }

    /// The system being integrated.
    pub fn system(&self) -> &'a dyn OdeSystem {
        self.system
    }

    /// The same step cut at `t1` (s), with `x1` the state there (taken from the
    /// interpolant by the caller).
    pub fn truncated(&self, t1: f64, x1: &'a [f64]) -> Step<'a> {
        Step { t1, x1, ..*self }
    }
}

/// Sees every accepted step, in order, and may stop the integration.
///
/// Implemented for `()` (observe nothing), for `&mut O` (keep ownership and read the
/// observer afterwards), for closures wrapped by [`from_fn`], and for pairs `(A, B)`:
/// `A` sees each step first; if it asks to stop at `t` inside the step, `B` sees the
/// step cut at `t`, so that (events, sampler) samples nothing past a terminal event.
pub trait Observer {
    /// Called once before the first step with the initial point (t0 in s); may reject
    /// the set-up (e.g. an event naming a component the state does not have) and may
    /// size buffers so that `observe` does not allocate.
    fn start(&mut self, _t0: f64, _x0: &[f64]) -> Result<(), IntegrationError> {
        Ok(())
    }

    /// Called once per accepted step.
    fn observe(&mut self, step: &Step<'_>) -> Control;
}

impl Observer for () {
    fn observe(&mut self, _step: &Step<'_>) -> Control {
        Control::Continue
    }
}

/// An observer made from a closure; see [`from_fn`].
#[derive(Clone, Copy, Debug)]
pub struct FromFn<F>(pub F);

/// Wraps a closure `FnMut(&Step) -> Control` as an [`Observer`].
pub fn from_fn<F: FnMut(&Step<'_>) -> Control>(f: F) -> FromFn<F> {
    FromFn(f)
}

impl<F: FnMut(&Step<'_>) -> Control> Observer for FromFn<F> {
    fn observe(&mut self, step: &Step<'_>) -> Control {
        (self.0)(step)
    }
}

impl<O: Observer + ?Sized> Observer for &mut O {
    fn start(&mut self, t0: f64, x0: &[f64]) -> Result<(), IntegrationError> {
        (**self).start(t0, x0)
    }
    fn observe(&mut self, step: &Step<'_>) -> Control {
        (**self).observe(step)
    }
}

/// Pair of observers; see [`Observer`]. Cutting a step (which ends the integration)
/// allocates the one state vector of the cut end.
impl<A: Observer, B: Observer> Observer for (A, B) {
    fn start(&mut self, t0: f64, x0: &[f64]) -> Result<(), IntegrationError> {
        self.0.start(t0, x0)?;
        self.1.start(t0, x0)
    }
    fn observe(&mut self, step: &Step<'_>) -> Control {
        let first = self.0.observe(step);
        match first {
            Control::StopAt(t) if t < step.t1 => {
                let t = t.max(step.t0);
                let mut x = vec![0.0; step.dim()];
                step.state_at(t, &mut x);
                let cut = step.truncated(t, &x);
                first.earliest(self.1.observe(&cut))
            }
            _ => first.earliest(self.1.observe(step)),
        }
    }
}

/// Three observers, in order, with the same rule as the pair.
impl<A: Observer, B: Observer, C: Observer> Observer for (A, B, C) {
    fn start(&mut self, t0: f64, x0: &[f64]) -> Result<(), IntegrationError> {
        self.0.start(t0, x0)?;
        self.1.start(t0, x0)?;
        self.2.start(t0, x0)
    }
    fn observe(&mut self, step: &Step<'_>) -> Control {
        let (a, b, c) = self;
        (a, (b, c)).observe(step)
    }
}
