//! Layer 1, the algebra: canonical expressions and exact numbers, simplification
//! (including the trigonometric identities), the sine and cosine every derived function
//! evaluates with, differentiation and substitution, and printing as text and LaTeX.
//! Nothing here knows of segments, joints or programs.

pub mod calculus;
pub mod expr;
pub mod num;
pub mod print;
pub mod simplify;
pub mod trig;
