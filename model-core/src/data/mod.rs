//! Data in and out of the model: quantities with units ([`units`]), the population table
//! of Table 1 and the paper's printed results ([`population`]), individuals from
//! body-segment tables ([`bsp`]), and motion-capture files ([`c3d`]).

pub mod bsp;
pub mod c3d;
pub mod population;
pub mod units;
