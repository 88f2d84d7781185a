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

//!
//! # Layers
//!
//! The crate is built in four layers, each depending only on the ones before it (a test,
//! `tests/tests/cross/layers.rs`, reads the sources and fails on an import that points
//! up):
//!
//! 1. [`algebra`]: expressions, exact numbers, simplification, trigonometry,
//!    calculus, printing;
//! 2. [`mechanics`]: the planar chain's Lagrangian and equations, the walkers and their
//!    impacts;
//! 3. [`codegen`]: straight-line programs, lowering, compiling a model's programs, the
//!    register machines and the reference interpreter;
//! 4. [`formats`]: the declaration's rules, `limb_model!` source, the pinned form,
//!    walker printing.
//!
//! Each module is also re-exported at the crate root under its own name
//! (`model_symbolic::expr`, `model_symbolic::machine`, ...): those flat paths are the
//! crate's public API, which the macro and the runtime use, so that moving a module
//! between layers does not change them.

pub mod algebra;
pub mod codegen;
pub mod formats;
pub mod mechanics;

pub use algebra::{calculus, expr, num, print, simplify, trig};
pub use codegen::{compile, interpret, kneed_functions, lower, machine, program};
pub use formats::{declaration, macro_source, pinned, walker_print};
pub use mechanics::{equations, kneed, walker};

pub use expr::{Expr, Symbol, SymbolKind};
pub use mechanics::{derive, ChainSpec, InertiaReference, JointSpec, Mechanics, SegmentSpec};
pub use num::Num;
