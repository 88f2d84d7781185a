//! The entry points: pick a [`Method`], call [`integrate`] with an observer, or
//! [`integrate_sampled`] for a trajectory on a fixed time grid.

use serde::{Deserialize, Serialize};

use super::dop853::Dop853;
use super::dopri5::Dopri5;
use super::driver::{run_adaptive, run_fixed};
use super::error::IntegrationError;
use super::gauss::{Gauss2, Gauss3};
use super::observer::Observer;
use super::options::{validate_step, Options, Tolerance};
use super::rk4::Rk4;
use super::sample::Samples;
use super::stats::Outcome;
use crate::model::dynamics::OdeSystem;

/// A numerical method and its step or tolerances. Steps in s; `rtol` is
/// dimensionless, `atol` in the state's units (rad and rad/s for a chain).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Method {
    /// Classic fourth-order Runge-Kutta, fixed step.
    Rk4 {
        /// Step (s), adjusted down so that equal steps end exactly at t_end.
        step: f64,
    },
    /// Dormand-Prince 5(4) with error control and 4th-order dense output: the
    /// general-purpose choice at moderate accuracy (rtol 1e-3 .. 1e-8).
    Dopri5 {
        /// Relative tolerance, in [2.2e-15, 1].
        rtol: f64,
        /// Absolute tolerance, > 0.
        atol: f64,
    },
    /// Dormand-Prince 8(5,3) with error control and 7th-order dense output: the choice
    /// for tight tolerances (rtol 1e-7 .. 1e-13), e.g. energy checks and chaos.
    Dop853 {
        /// Relative tolerance, in [2.2e-15, 1].
        rtol: f64,
        /// Absolute tolerance, > 0.
        atol: f64,
    },
    /// DOPRI5's 5th-order formula with a fixed step and no error control (for
    /// convergence studies and comparisons).
    Dopri5Fixed {
        /// Step (s), adjusted down so that equal steps end exactly at t_end.
        step: f64,
    },
    /// DOP853's 8th-order formula with a fixed step and no error control.
    Dop853Fixed {
        /// Step (s), adjusted down so that equal steps end exactly at t_end.
        step: f64,
    },
    /// 2-stage Gauss-Legendre collocation, order 4, implicit and symplectic, fixed
    /// step: bounded energy error over very long runs.
    Gauss2 {
        /// Step (s), adjusted down so that equal steps end exactly at t_end.
        step: f64,
    },
    /// 3-stage Gauss-Legendre collocation, order 6, implicit and symplectic, fixed step.
    Gauss3 {
        /// Step (s), adjusted down so that equal steps end exactly at t_end.
        step: f64,
    },
}

impl Method {
    /// Classical order of the propagated solution.
    pub fn order(&self) -> u32 {
        match self {
            Method::Rk4 { .. } | Method::Gauss2 { .. } => 4,
            Method::Dopri5 { .. } | Method::Dopri5Fixed { .. } => 5,
            Method::Gauss3 { .. } => 6,
            Method::Dop853 { .. } | Method::Dop853Fixed { .. } => 8,
        }
    }

    /// Short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Rk4 { .. } => "RK4",
            Method::Dopri5 { .. } => "DOPRI5",
            Method::Dop853 { .. } => "DOP853",
            Method::Dopri5Fixed { .. } => "DOPRI5 (fixed step)",
            Method::Dop853Fixed { .. } => "DOP853 (fixed step)",
            Method::Gauss2 { .. } => "Gauss-Legendre 2-stage",
            Method::Gauss3 { .. } => "Gauss-Legendre 3-stage",
        }
    }

    /// True for methods with error control.
    pub fn is_adaptive(&self) -> bool {
        matches!(self, Method::Dopri5 { .. } | Method::Dop853 { .. })
    }
}

/// Integrates x' = f(t, x) from (t0, x0) to t_end (s, t_end > t0) with `method`,
/// showing every accepted step to `observer` (pass `()` for none, `&mut obs` to read
/// it afterwards, a pair `(events, samples)` for both).
///
/// Returns where it ended (t_end, or where the observer stopped it, with the state
/// there) and the work done. Buffers are allocated once, before the first step.
pub fn integrate<S, O>(
    system: &S,
    method: Method,
    t0: f64,
    x0: &[f64],
    t_end: f64,
    options: &Options,
    mut observer: O,
) -> Result<Outcome, IntegrationError>
where
    S: OdeSystem + ?Sized,
    O: Observer,
{
    let obs = &mut observer;
    match method {
        Method::Rk4 { step } => {
            validate_step(step)?;
            run_fixed::<Rk4, _, _>(system, t0, x0, t_end, step, options, obs)
        }
        Method::Dopri5Fixed { step } => {
            validate_step(step)?;
            run_fixed::<Dopri5, _, _>(system, t0, x0, t_end, step, options, obs)
        }
        Method::Dop853Fixed { step } => {
            validate_step(step)?;
            run_fixed::<Dop853, _, _>(system, t0, x0, t_end, step, options, obs)
        }
        Method::Gauss2 { step } => {
            validate_step(step)?;
            run_fixed::<Gauss2, _, _>(system, t0, x0, t_end, step, options, obs)
        }
        Method::Gauss3 { step } => {
            validate_step(step)?;
            run_fixed::<Gauss3, _, _>(system, t0, x0, t_end, step, options, obs)
        }
        Method::Dopri5 { rtol, atol } => {
            let tol = Tolerance::new(rtol, atol)?;
            run_adaptive::<Dopri5, _, _>(system, t0, x0, t_end, tol, options, obs)
        }
        Method::Dop853 { rtol, atol } => {
            let tol = Tolerance::new(rtol, atol)?;
            run_adaptive::<Dop853, _, _>(system, t0, x0, t_end, tol, options, obs)
        }
    }
}

/// A trajectory sampled on a fixed grid, and how the integration ended.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Samples at t0, t0 + dt, ... up to the end (t_end is included when it is on the
    /// grid).
    pub samples: Samples,
    /// End point and statistics.
    pub outcome: Outcome,
}

/// Integrates and samples the dense output every `dt` seconds from t0 (the trajectory
/// is kept in memory: for long runs stream with [`Sampler`](super::Sampler) instead).
#[allow(clippy::too_many_arguments)]
pub fn integrate_sampled<S: OdeSystem + ?Sized>(
    system: &S,
    method: Method,
    t0: f64,
    x0: &[f64],
    t_end: f64,
    dt: f64,
    options: &Options,
) -> Result<Trajectory, IntegrationError> {
    let mut samples = Samples::every(dt)?;
    let outcome = integrate(system, method, t0, x0, t_end, options, &mut samples)?;
    Ok(Trajectory { samples, outcome })
}
