//! Symbolic mechanics for limb: the normal library behind the `limb_model!` macro.
//!
//! The pipeline is [`mechanics::derive`] (a [`mechanics::ChainSpec`] to K, V, L, H, the
//! Euler-Lagrange equations, M(q), the explicit accelerations, the Jacobian and the
//! linearisation), [`print`](mod@print) (canonical text and LaTeX), and [`compile::build_programs`]
//! (the [`program::ModelPrograms`]: straight-line programs, [`lower`]ed from the
//! expressions, that the macro emits as Rust, that [`interpret`] runs as a reference, or
//! that [`machine`] translates into register machines for fast evaluation at run time).
//! The rules a declaration obeys, shared by the macro and the model file, are in
//! [`declaration`]; [`pinned`] is the canonical pinned form of a model's equations and
//! its diff (`limb check`), [`macro_source`] prints a chain as a `limb_model!`
//! declaration. [`walker`] derives a planar passive walker (a stance leg pinned at the
//! ground, a swing leg, a slope) and its heel strike, a plastic impact that exchanges
//! the legs; [`kneed`] the walker with knees (thigh and shank, the knee lock as a second
//! impact), and [`kneed_functions`] the numeric functions its stride runs on, shared by
//! the run-time walker and the macro; [`walker_print`] prints a walker (`limb equations` for a walker).

pub mod calculus;
pub mod compile;
pub mod declaration;
pub mod equations;
pub mod expr;
pub mod interpret;
pub mod kneed;
pub mod kneed_functions;
pub mod lower;
pub mod machine;
pub mod macro_source;
pub mod mechanics;
pub mod num;
pub mod pinned;
pub mod print;
pub mod program;
pub mod simplify;
pub mod trig;
pub mod walker;
pub mod walker_print;

pub use expr::{Expr, Symbol, SymbolKind};
pub use mechanics::{derive, ChainSpec, InertiaReference, JointSpec, Mechanics, SegmentSpec};
pub use num::Num;
