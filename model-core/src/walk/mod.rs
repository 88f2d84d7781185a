//! Passive walkers at run time: the symbolic walker of
//! [`model_symbolic::walker`] evaluated for parameter values, its stride map (one
//! step from just after a heel strike to just after the next) with the exact
//! sensitivity, and its period-one gaits (fixed points of the stride map) with their
//! stability.
//!
//! - [`section`]: the interfaces, [`Walking`] (the stride map on the post-strike
//!   section, which the gait search and the sweep run on) and [`StraightWalker`] (a
//!   straight-legged machine's equations, which give [`Walking`] by a blanket impl);
//! - [`runtime`]: [`RuntimeWalker`], the derived expressions with the parameter values
//!   substituted, translated to register machines (`model_symbolic::machine`); it
//!   implements [`Dynamics`](crate::Dynamics) so the variational equations of
//!   [`crate::integrate::variational`] run on it;
//! - [`builtin`]: the shipped walkers `simplest` (Garcia et al. 1998), `compass`
//!   (Goswami et al. 1998), `kneed` (Hsu Chen 2007) and `paper` (the paper's leg);
//! - [`generated`]: [`generated::CompassWalker`] and [`generated::KneedWalker`], the
//!   compass gait and Hsu Chen's kneed walker declared with `limb_model!` and derived
//!   at compile time;
//! - [`kneed`]: [`KneedEquations`], a walker with knees (thigh and shank, the knee
//!   lock as an impact inside the stride), and its stride map (the full saltation
//!   matrix at the knee lock), which generated and run-time kneed walkers share;
//! - [`kneed_runtime`]: [`KneedRuntimeWalker`], a kneed walker compiled to register
//!   machines;
//! - [`stride`](mod@stride): the stride map and its Jacobian (variational equations, saltation,
//!   the strike's Jacobian);
//! - [`sweep`](mod@sweep): the gait followed along the slope (bifurcation diagram, period
//!   doublings, Lyapunov exponent, the falling slope);
//! - [`fixed_point`]: Newton's method on the stride map from several starts, the
//!   eigenvalues of the linearised map, the gait numbers.
//!
//! ```
//! use model_core::walk::builtin::{simplest_with_foot_ratio, SIMPLEST_FOOT_MASS_RATIO};
//! use model_core::walk::{find_gaits, GaitSearch};
//!
//! // Garcia et al. (1998) on a 0.009 rad slope: two period-one gaits; the long one is
//! // stable, with the stance leg at 0.20031090049483 rad just after heel strike.
//! let walker = simplest_with_foot_ratio(0.009, SIMPLEST_FOOT_MASS_RATIO)?;
//! let gaits = find_gaits(&walker, &GaitSearch::default());
//! assert_eq!(gaits.len(), 2);
//! assert!((gaits[0].after_strike[0] - 0.20031090049483).abs() < 1e-7);
//! assert!(gaits[0].stable && !gaits[1].stable);
//! # Ok::<(), model_core::walk::runtime::RuntimeWalkerError>(())
//! ```

// Index loops run over several parallel arrays (state, Jacobian rows).
#![allow(clippy::needless_range_loop)]

pub mod builtin;
pub mod fixed_point;
pub mod generated;
pub mod kneed;
pub mod kneed_runtime;
pub mod runtime;
pub mod section;
pub mod stride;
pub mod sweep;

pub use builtin::{builtin_walker, BoxedWalker, BUILTIN_NAMES};
pub use fixed_point::{find_gaits, Gait, GaitSearch};
pub use kneed::{KneedConstants, KneedEquations, KneedStride};
pub use kneed_runtime::KneedRuntimeWalker;
pub use runtime::RuntimeWalker;
pub use section::{SectionStep, StraightWalker, Walking};
pub use stride::{stride, stride_with, Stride, StrideError};
pub use sweep::{sweep, SlopePoint, SweepError, SweepOptions, SweepReport};
