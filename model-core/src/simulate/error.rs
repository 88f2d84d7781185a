//! Why a run could not start or finish.

use crate::integrate::IntegrationError;

use super::{KneePolicy, SinkError};

/// Why a simulation could not start or finish.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// The integrator refused the set-up or failed (a method parameter out of range, a
    /// non-finite state, too many steps, a failed Newton iteration, ...).
    #[error(transparent)]
    Integration(#[from] IntegrationError),
    /// The initial state does not have 2N components (theta_1..theta_N, omega_1..omega_N).
    #[error("the initial state has {found} components; a {dof}-segment model needs {} (theta1..theta{dof} in rad, then omega1..omega{dof} in rad/s)", 2 * dof)]
    StateLength {
        /// Number of segments N of the model.
        dof: usize,
        /// Length of the state given.
        found: usize,
    },
    /// A NaN or infinite initial value.
    #[error("initial state component {index} is not finite ({value})")]
    NonFiniteState {
        /// Index in (q, w).
        index: usize,
        /// The value.
        value: f64,
    },
    /// The end time is not a finite number > 0 s.
    #[error("the end time must be a finite time > 0 s, got {t_end} s")]
    InvalidEndTime {
        /// The value given (s).
        t_end: f64,
    },
    /// An option outside its range.
    #[error("invalid simulation option `{field}` = {}: {allowed}", crate::numeric::readable::Readable(*value))]
    InvalidOption {
        /// The field of [`SimulationOptions`](super::SimulationOptions).
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// Samples were to be streamed but no sampling interval was set.
    #[error("a sample sink was given but `sample_interval` is not set")]
    NoSampleInterval,
    /// The knee policy does not fit the model: `stop` needs at least two segments,
    /// `lock` exactly two.
    #[error("knee policy `{policy}` needs {needs}, the model has {dof} segment(s)")]
    KneePolicy {
        /// The policy asked for.
        policy: KneePolicy,
        /// What it needs, in words.
        needs: &'static str,
        /// Segments of the model.
        dof: usize,
    },
    /// Under `stop` or `lock` the initial state already violates the knee constraint
    /// theta2 <= theta1 (paper, after Eq. 29).
    #[error("the initial state is hyperextended (theta2 = {theta2} rad > theta1 = {theta1} rad), which knee policy `{policy}` forbids")]
    HyperextendedStart {
        /// Initial theta1 (rad).
        theta1: f64,
        /// Initial theta2 (rad).
        theta2: f64,
        /// The policy.
        policy: KneePolicy,
    },
    /// A chain with joint elements of more segments than a run takes.
    #[error("a run with joint elements takes at most {limit} segments, the model has {dof}")]
    TooManyJoints {
        /// Segments of the model.
        dof: usize,
        /// The limit.
        limit: usize,
    },
    /// A model with more torque inputs than a run takes.
    #[error("a run takes at most {limit} torque inputs, the model has {inputs}")]
    TooManyInputs {
        /// Inputs of the model.
        inputs: usize,
        /// The limit.
        limit: usize,
    },
    /// More knee locks and unlocks than [`SimulationOptions::max_knee_events`](super::SimulationOptions::max_knee_events) (a knee
    /// chattering at the stop).
    #[error("more than {limit} knee lock/unlock events (reached t = {t} s)")]
    TooManyKneeEvents {
        /// The limit.
        limit: usize,
        /// Time reached (s).
        t: f64,
    },
    /// A joint stop that names no joint of the model, a range that is empty or not a
    /// number, a joint given twice, or stops combined with a knee policy.
    #[error("joint stop on joint {joint}: {reason}")]
    InvalidStop {
        /// The joint (0-based, 0 the hip).
        joint: usize,
        /// What is wrong, in words.
        reason: String,
    },
    /// The initial state has a joint outside the range of its stop.
    #[error("the initial state has joint {joint} at {phi} rad, outside its range [{lower}, {upper}] rad")]
    OutsideRange {
        /// The joint (0-based, 0 the hip).
        joint: usize,
        /// Its relative angle (rad).
        phi: f64,
        /// Lower bound (rad).
        lower: f64,
        /// Upper bound (rad).
        upper: f64,
    },
    /// The energy H = K + V of the state became NaN or infinite: the integration
    /// diverged (typically a fixed step far too large for the motion), so the
    /// trajectory from there on means nothing and the run is stopped.
    #[error("the energy H = K + V is not finite (NaN or infinite) at t = {t} s: the integration diverged, so the run was stopped there")]
    NonFiniteEnergy {
        /// Time (s) of the first state whose energy is not finite.
        t: f64,
    },
    /// The sample sink failed (e.g. the output file could not be written); the run was
    /// stopped there.
    #[error("writing the sample at t = {t} s failed: {source}")]
    Sink {
        /// Time of the sample (s).
        t: f64,
        /// The sink's error.
        #[source]
        source: SinkError,
    },
}

impl SimulateError {
    /// Whether the run was refused for what it was given (an option, end time, initial
    /// state or knee policy out of range, checked before it starts) rather than failing
    /// on the way: a command-line front end reports the first as a usage error.
    pub fn is_input_error(&self) -> bool {
        match self {
            SimulateError::Integration(e) => matches!(e, IntegrationError::InvalidOption { .. }),
            SimulateError::StateLength { .. }
            | SimulateError::NonFiniteState { .. }
            | SimulateError::InvalidEndTime { .. }
            | SimulateError::InvalidOption { .. }
            | SimulateError::NoSampleInterval
            | SimulateError::KneePolicy { .. }
            | SimulateError::HyperextendedStart { .. }
            | SimulateError::TooManyJoints { .. }
            | SimulateError::TooManyInputs { .. }
            | SimulateError::InvalidStop { .. }
            | SimulateError::OutsideRange { .. } => true,
            SimulateError::TooManyKneeEvents { .. }
            | SimulateError::NonFiniteEnergy { .. }
            | SimulateError::Sink { .. } => false,
        }
    }
}
