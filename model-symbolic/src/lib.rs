//! Symbolic mechanics.
