//! Numerical integration of [`OdeSystem`](crate::OdeSystem)s, with dense output and
//! event location.
//!
//! Methods ([`Method`]): classic RK4; Dormand-Prince 5(4) and 8(5,3) with the error
//! control of Hairer, Norsett & Wanner (also runnable with a fixed step, for
//! convergence studies); the implicit symplectic Gauss-Legendre collocation methods of
//! order 4 and 6 for long conservative runs. All are generic over the system, keep no
//! global state and allocate their buffers once per integration.
//!
//! Results are observed, not stored: after each accepted step an [`Observer`] sees a
//! [`Step`] with the method's dense output, and may stop the integration (at the step
//! end or at a time inside it). On that interface sit [`Samples`] / [`Sampler`]
//! (a fixed-DT grid, collected or streamed) and [`EventDetector`] (zero crossings,
//! extrema and terminal events located to 1e-12 s).
//!
//! ```
//! use model_core::integrate::{integrate, Event, EventDetector, Method, Options};
//! use model_core::OdeSystem;
//!
//! /// x'' = -x as x = (position, velocity).
//! struct Oscillator;
//! impl OdeSystem for Oscillator {
//!     fn dim(&self) -> usize { 2 }
//!     fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) { dx[0] = x[1]; dx[1] = -x[0]; }
//! }
//!
//! // Stop at the first maximum of the position after it has fallen through zero.
//! let mut events = EventDetector::new(vec![Event::zero_of(0).falling(), Event::maximum_of(0).terminal()]);
//! let method = Method::Dop853 { rtol: 1e-10, atol: 1e-10 };
//! let out = integrate(&Oscillator, method, 0.0, &[1.0, 0.0], 10.0, &Options::default(), &mut events)?;
//! assert!((out.t - 2.0 * std::f64::consts::PI).abs() < 1e-8);
//! assert!((events.hits()[0].t - std::f64::consts::FRAC_PI_2).abs() < 1e-8);
//! # Ok::<(), model_core::integrate::IntegrationError>(())
//! ```

// `!(a > b)` is deliberate throughout: it is also true when a comparison involves NaN,
// which must take the failure branch. Index loops run over several parallel buffers.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

mod api;
mod controller;
mod dop853;
mod dopri5;
mod driver;
mod error;
mod events;
mod gauss;
mod observer;
mod options;
mod rk4;

mod sample;
mod scheme;
mod stats;
pub mod tableau;
pub mod variational;

pub use api::{integrate, integrate_sampled, Method, Trajectory};
pub use error::IntegrationError;
pub use events::{Direction, Event, EventDetector, EventHit};
pub use observer::{from_fn, Control, DenseOutput, FromFn, Observer, Step};
pub use options::Options;
pub use sample::{Sampler, Samples};
pub use stats::{Outcome, Stats, Termination};
