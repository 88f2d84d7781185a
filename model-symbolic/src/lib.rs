//! Symbolic mechanics for limb: the normal library behind the `limb_model!` macro.
//!
//! The pipeline is [`mechanics::derive`] (a [`mechanics::ChainSpec`] to K, V, L, H, the
//! Euler-Lagrange equations, M(q), the explicit accelerations, the Jacobian and the
//! linearisation), [`print`] (canonical text and LaTeX), and [`codegen::build_program`]
//! (straight-line programs that the macro emits as Rust, or that run interpreted).

pub mod calculus;
pub mod codegen;
pub mod equations;
pub mod expr;
pub mod lower;
pub mod mechanics;
pub mod num;
pub mod print;
pub mod simplify;

pub use expr::{Expr, Symbol, SymbolKind};
pub use mechanics::{derive, ChainSpec, InertiaReference, Mechanics, SegmentSpec};
pub use num::Num;
