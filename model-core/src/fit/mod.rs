//! The numerical core of the inverse problem (design.md "Fitting"): find the initial
//! state that produces a target gait.
//!
//! Four small pieces, each usable alone:
//!
//! - [`variational`]: the state equations augmented with the variational equations
//!   S' = J(x) S, S = d x(t) / d x0, from any [`Dynamics`](crate::Dynamics) and its exact
//!   Jacobian, integrated by the ordinary integrators;
//! - [`events`]: event-time sensitivities by the implicit-function theorem, and
//!   [`gait_sensitivities`]: the gait numbers of the first N swings (by the same code as
//!   `limb gait`) with their gradients with respect to x0;
//! - [`qp`]: one trust-region Gauss-Newton step as a convex QP solved with Clarabel,
//!   within box bounds, linear rows (the knee) and a box trust region, with a mask of
//!   free unknowns, and Clarabel's failures as typed errors;
//! - [`solver`]: the trust-region loop over any [`Residuals`], with typed termination
//!   reasons, work counters and the constraints active where it stops.
//!
//! What the residuals are (relative errors of step length and cadence), the CLI, the
//! multi-start and the defaults of Table 2 are built on top of these.

pub mod events;
pub mod qp;
pub mod solver;
pub mod variational;

pub use events::{
    event_time_gradient, gait_sensitivities, state_gradient_at_event, EventSensitivity,
    GaitDefinitions, GaitSensitivities, NotTransversal, SensitivityError, SensitivitySettings,
    WithGradient,
};
pub use qp::{
    gauss_newton_step, project, ActiveBound, ActiveRow, ActiveSet, Constraints, LinearConstraint,
    QpError, QpStep, Side, TrustRegion,
};
pub use solver::{
    default_scale, residuals_fn, solve, FitError, FnResiduals, Iteration, Residuals, Solution,
    Stall, Termination, TrustRegionOptions,
};
pub use variational::{Flow, Variational, DEFAULT_METHOD};
