//! Layer 2, the mechanics: the Lagrangian of a planar chain and its equations of motion
//! (`chain`, re-exported here), the derived equations as named text (`equations`), and
//! the passive walkers with their impacts (`walker`, `kneed`). Built on the algebra only.

pub mod chain;
pub mod equations;
pub mod kneed;
pub mod walker;

pub use chain::*;
