//! The numerical core of the inverse problem (design.md "Fitting"): find the initial
//! state that produces a target gait.
//!
//! [`variational`]: the state equations augmented with the variational equations
//! S' = J(x) S, S = d x(t) / d x0, from any [`Dynamics`](crate::Dynamics) and its exact
//! Jacobian, integrated by the ordinary integrators.

pub mod variational;

pub use variational::{Flow, Variational, DEFAULT_METHOD};
