//! Typed failures of an integration.
//!
//! Every variant names where (the time `t`, in s) or what (the option field and its
//! allowed range) went wrong, so that a caller can report it or react to it (for
//! example, retry a Gauss-Legendre run with a smaller step after [`NewtonFailed`]).
//!
//! [`NewtonFailed`]: IntegrationError::NewtonFailed

use thiserror::Error;

/// Why an integration could not start or could not finish.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum IntegrationError {
    /// An option (or a method parameter such as a step or a tolerance) is outside its
    /// allowed range. `value` is the offending value (integers are given as `f64`).
    #[error("invalid option `{field}` = {}: allowed range is {allowed}", crate::numeric::readable::Readable(*value))]
    InvalidOption {
        /// Name of the field, as spelled in [`Options`](super::Options) or
        /// [`Method`](super::Method).
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// The time interval is empty, reversed or not finite (only forward integration,
    /// t_end > t0, is supported).
    #[error("invalid time interval: need finite t0 < t_end, got t0 = {t0} s, t_end = {t_end} s")]
    InvalidInterval {
        /// Start time (s).
        t0: f64,
        /// Requested end time (s).
        t_end: f64,
    },
    /// The initial state's length is not the system's dimension.
    #[error("initial state has {found} components, the system has dimension {expected}")]
    DimensionMismatch {
        /// [`OdeSystem::dim`](crate::OdeSystem::dim).
        expected: usize,
        /// Length of the given state.
        found: usize,
    },
    /// The state or its derivative became NaN or infinite (or was so initially).
    #[error("the state or its derivative is not finite (NaN or infinite) at t = {t} s")]
    NonFiniteState {
        /// Time (s) of the last step start at which the state was still usable, or of
        /// the initial point.
        t: f64,
    },
    /// The adaptive step size became too small to advance time in floating point
    /// (a singularity, or a tolerance that cannot be met).
    #[error("step size underflow at t = {t} s: h = {h:e} s no longer advances time")]
    StepSizeUnderflow {
        /// Time reached (s).
        t: f64,
        /// The step size (s) that was rejected as too small.
        h: f64,
    },
    /// More steps (accepted plus rejected) than [`Options::max_steps`](super::Options::max_steps)
    /// were needed; for a fixed-step method this is detected before starting.
    #[error("more than {max_steps} steps needed (reached t = {t} s)")]
    TooManySteps {
        /// Time reached (s) when the limit was hit.
        t: f64,
        /// The limit.
        max_steps: usize,
    },
    /// The Newton iteration for the implicit (Gauss-Legendre) stage equations did not
    /// converge; a smaller step usually cures it.
    #[error(
        "Newton iteration for the implicit stages failed at t = {t} s with step h = {h} s: \
         {iterations} iterations, last scaled correction {correction:e} (tolerance {tolerance:e})"
    )]
    NewtonFailed {
        /// Start time (s) of the failed step.
        t: f64,
        /// Step size (s).
        h: f64,
        /// Iterations done.
        iterations: usize,
        /// Scaled size of the last Newton correction (dimensionless).
        correction: f64,
        /// Requested tolerance (dimensionless).
        tolerance: f64,
    },
    /// The Newton matrix I - h (A x J) of an implicit method is singular.
    #[error("singular Newton matrix at t = {t} s with step h = {h} s")]
    SingularNewtonMatrix {
        /// Start time (s) of the failed step.
        t: f64,
        /// Step size (s).
        h: f64,
    },
}
