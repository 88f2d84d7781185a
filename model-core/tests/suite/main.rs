//! model-core's integration tests, one module per subject, in one test binary: one
//! binary links and instantiates the library's generic integrators once, where one
//! binary per file did it 32 times (most of the suite's build on two cores).
//! `cargo test -p model-core --test suite chaos::` runs one subject's tests.

mod asymmetry;
mod bilateral;
mod biomod;
mod bsp;
mod butterworth;
mod chain_support;
mod chaos;
mod control_chain;
mod control_leg;
mod control_linear;
mod control_sweep;
mod differences_support;
mod elements_energy;
mod elements_leg;
mod elements_support;
mod elements_torque;
mod fit_chain;
mod fit_core;
mod fit_error_norm;
mod gait;
mod gait_fit;
mod integrators;
mod inverse_dynamics;
mod inverse_dynamics_trial;
mod joint_stops;
mod model_file;
mod model_file_fuzz;
mod modes;
mod population;
mod runtime_closed_form;
mod runtime_model;
mod simulate;
mod step_counts;
mod walk_compass;
mod walk_files;
mod walk_generated;
mod walk_generated_kneed;
mod walk_kneed;
mod walk_simplest;
mod walk_sweep;
