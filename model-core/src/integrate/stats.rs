//! What an integration cost and where it ended.

use serde::{Deserialize, Serialize};

/// Work counters of one integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stats {
    /// Calls of [`OdeSystem::rhs`](crate::OdeSystem::rhs), including those made for the
    /// initial step guess, for dense output and by observers through
    /// [`Step::rhs`](super::Step::rhs) (but not those made inside a finite-difference
    /// Jacobian).
    pub rhs_evaluations: u64,
    /// Calls of [`OdeSystem::jacobian`](crate::OdeSystem::jacobian).
    pub jacobian_evaluations: u64,
    /// Accepted steps.
    pub accepted_steps: u64,
    /// Steps rejected by the error control (always 0 for fixed-step methods).
    pub rejected_steps: u64,
    /// Newton iterations over all steps (implicit methods).
    pub newton_iterations: u64,
    /// LU factorisations of the Newton matrix (implicit methods).
    pub lu_decompositions: u64,
}

/// Why an integration returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Termination {
    /// It reached the requested end time.
    Completed,
    /// The observer stopped it (at a step end or a terminal event).
    Stopped,
}

/// Where an integration ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Final time (s): t_end, or where the observer stopped.
    pub t: f64,
    /// State at `t` (the dense-output state if stopped inside a step).
    pub x: Vec<f64>,
    /// Why it returned.
    pub termination: Termination,
    /// Work counters.
    pub stats: Stats,
    /// Step size (s) the method would have tried next: pass it as
    /// [`Options::initial_step`](super::Options::initial_step) to restart an adaptive
    /// method without a new step-size search.
    pub next_step: f64,
}
