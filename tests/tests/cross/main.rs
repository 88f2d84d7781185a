//! The cross-crate tests that need no snapshots, one module per subject, in one test
//! binary (one link instead of five). The snapshot tests stay binaries of their own,
//! since insta names each snapshot file after its test's module path.
//! `cargo test -p limb-tests --test cross derivation::` runs one subject's tests.

mod citations;
mod compile_fail;
mod derivation;
mod joint_elements;
mod layers;
mod runtime_vs_macro;
