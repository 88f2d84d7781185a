//! General numerics with no notion of a leg or of time integration: dense linear
//! algebra, root finding, cubic Hermite interpolation, the zero-lag Butterworth filter
//! of gait analysis ([`butterworth`]), and the trust-region
//! Gauss-Newton solver with its Clarabel QP.
//!
//! Depends only on [`model`](crate::model) (for the system traits).

pub mod butterworth;
pub mod hermite;
pub mod linalg;
pub mod qp;
pub mod readable;
pub mod root;
pub mod trust_region;
