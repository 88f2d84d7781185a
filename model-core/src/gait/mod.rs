//! Gait: the numbers of Section 6 and 7.2 read off a motion, their sensitivities and
//! the inverse problem.
//!
//! - the gait numbers themselves (turning points, swings, half period, cadence, step
//!   length, speed) are re-exported here from `numbers`;
//! - [`sensitivity`]: the gait numbers of the first N swings with their gradients with
//!   respect to the initial state (variational equations and the implicit-function
//!   theorem at the events);
//! - [`fit`]: the inverse problem, an initial state for a target step length and
//!   cadence.

pub mod fit;
mod numbers;
pub mod sensitivity;
pub mod stride_target;

pub use numbers::*;
