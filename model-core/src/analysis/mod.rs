//! Analyses of a model or of measured gait: normal modes of the linearisation
//! ([`modes`]), Lyapunov exponents and Poincaré sections ([`chaos`]), and the left/right
//! phase measures of Section 7.2 ([`asymmetry`]).

pub mod asymmetry;
pub mod chaos;
mod measured;
pub mod modes;
