//! Layer 4, formats: the rules a declaration obeys, shared by the macro and the model
//! file (`declaration`), a chain printed as `limb_model!` source (`macro_source`), the
//! pinned form of a model's equations and its diff (`pinned`), and a walker's printout
//! (`walker_print`). Built on the layers before it.

pub mod declaration;
pub mod macro_source;
pub mod pinned;
pub mod walker_print;
