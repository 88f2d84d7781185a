//! Data in and out of the model: quantities with units ([`units`]), the population table
//! of Table 1 and the paper's printed results ([`population`]), individuals from
//! body-segment tables ([`bsp`]), motion-capture files ([`c3d`]), joint torques over
//! time ([`torque`]), limb models declared in TOML files ([`model_file`]) and walkers declared in them
//! ([`walker_file`]), and chains in biorbd's and OpenSim's formats ([`biomod`], [`osim`])
//! through their numbers ([`model_numbers`]); and the paper's Bulgarian leg ready built
//! ([`paper_legs`]).

pub mod biomod;
pub mod bsp;
pub mod c3d;
pub mod force_plate;
pub mod gait_csv;
mod keyword;
pub mod model_file;
pub mod model_numbers;
pub mod osim;
pub mod paper_legs;
pub mod population;
pub mod torque;
pub mod units;
pub mod walker_file;
