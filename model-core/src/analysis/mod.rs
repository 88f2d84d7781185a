//! Analyses of a model or of measured gait: normal modes of the linearisation
//! ([`modes`]), Lyapunov exponents and Poincaré sections ([`chaos`]), and the left/right
//! phase measures of Section 7.2 ([`asymmetry`]), applied to measured gait or to a left
//! and a right model leg walking ([`bilateral`]).

pub mod asymmetry;
pub mod bilateral;
pub mod chaos;
pub mod inverse_dynamics;
mod measured;
pub mod modes;
