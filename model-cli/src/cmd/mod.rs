//! One module per subcommand; each parses nothing itself and does the work of one command.

pub mod asymmetry;
pub mod chaos;
pub mod check;
pub mod control;
pub mod convert;
pub mod dynamics;
pub mod elements;
pub mod equations;
pub mod fit;
pub mod gait;
pub mod inverse_dynamics;
pub mod inverse_dynamics_compare;
pub mod modes;
pub mod reproduce;
pub mod run;
pub mod simulate;
pub mod stops;
pub mod walk;
pub mod walk_sweep;
