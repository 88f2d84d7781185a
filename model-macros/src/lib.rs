//! `limb_model!`: declare a planar limb, get its mechanics derived at compile time.
//!
//! A thin shim, in the way sqlx splits `sqlx-macros` from `sqlx-macros-core`: parsing,
//! validation and code generation live in the normal library `model-macros-core`, where
//! they have unit tests. See the `model-core` crate documentation for the declaration
//! syntax.
//!
//! ```ignore
//! limb_model! {
//!     /// The paper's swing leg: thigh from the hip, shank from the knee.
//!     pub Leg {
//!         gravity: g;
//!         segment thigh { length: l1, mass: m1, com: c1, inertia: i1 }
//!         segment shank { length: l2, mass: m2, com: c2, inertia: i2 }
//!     }
//! }
//! ```

use proc_macro::TokenStream;

/// Derives a planar chain's mechanics at compile time and generates a model type that
/// implements `model_core::Dynamics`, with a parameter struct `<Name>Params`.
///
/// Items: `gravity: VALUE;` once, and one or more
/// `segment NAME { length: VALUE, mass: VALUE, com: VALUE, inertia: VALUE }` from the pivot
/// outwards. A VALUE is a parameter name (a field of the parameter struct) or a number
/// in SI units (m, kg, kg m^2, m/s^2) folded into the code. `com` is the distance of the
/// centre of mass from the segment's proximal joint; `inertia` is the moment about the
/// proximal joint, or write `inertia_cm` for the moment about the centre of mass.
#[proc_macro]
pub fn limb_model(input: TokenStream) -> TokenStream {
    model_macros_core::expand(input.into()).into()
}
