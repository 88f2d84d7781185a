//! The CLI's tests, one module per command, in one test binary (one link instead of
//! 13). Each runs the `limb` binary Cargo built for them; `common` has the helpers.
//! `cargo test -p model-cli --test cli cli_chaos::` runs one command's tests.

mod common;

mod cli_animate;
mod cli_asymmetry;
mod cli_chaos;
mod cli_check;
mod cli_control;
mod cli_convert;
mod cli_elements;
mod cli_findings;
mod cli_fit;
mod cli_fit_chain;
mod cli_inverse_dynamics;
mod cli_limits;
mod cli_model_file;
mod cli_modes;
mod cli_outputs;
mod cli_reproduce;
mod cli_simulate;
mod cli_stops;
mod cli_walk;
mod cli_walk_kneed;
mod cli_walker_files;
