//! What an integration cost and where it ended.

use std::ops::AddAssign;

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

/// Adds the counters of another integration: the work of a run made of several
/// integrations (a simulation's phases, the chaos run's renormalisation intervals, the
/// points of a sweep) is the sum of theirs.
impl AddAssign<&Stats> for Stats {
    fn add_assign(&mut self, other: &Stats) {
        self.rhs_evaluations += other.rhs_evaluations;
        self.jacobian_evaluations += other.jacobian_evaluations;
        self.accepted_steps += other.accepted_steps;
        self.rejected_steps += other.rejected_steps;
        self.newton_iterations += other.newton_iterations;
        self.lu_decompositions += other.lu_decompositions;
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adding_stats_adds_every_counter() {
        let a = Stats {
            rhs_evaluations: 1,
            jacobian_evaluations: 2,
            accepted_steps: 3,
            rejected_steps: 4,
            newton_iterations: 5,
            lu_decompositions: 6,
        };
        let mut total = a;
        total += &Stats {
            rhs_evaluations: 10,
            jacobian_evaluations: 20,
            accepted_steps: 30,
            rejected_steps: 40,
            newton_iterations: 50,
            lu_decompositions: 60,
        };
        assert_eq!(
            total,
            Stats {
                rhs_evaluations: 11,
                jacobian_evaluations: 22,
                accepted_steps: 33,
                rejected_steps: 44,
                newton_iterations: 55,
                lu_decompositions: 66,
            }
        );
        total += &Stats::default();
        assert_eq!(total.lu_decompositions, 66);
    }
}
