//! The paper's study as limb reproduces it: every computation behind `limb reproduce`,
//! with its results and its verdicts as typed data; rendering them (Markdown, SVG,
//! JSON) is the CLI's business.
//!
//! - [`verdict`]: when a recomputed number agrees with a printed one, and what the
//!   chaos test says about the paper's claim;
//! - [`reproduction`]: Table 1, the modes, Figures 3-5 and Section 6 recomputed, as one
//!   [`Reproduction`] built from named steps;
//! - [`chaos_test`]: the maximal Lyapunov exponent of the paper's Figure 4 and 5 states
//!   and of a positive control (Section 5.2, docs/paper-notes.md item 5);
//! - [`section8`]: the question Section 8 leaves open, the least torque and work for
//!   the leg to walk at 4.5 km/h, beside normative swing-phase moments;
//! - [`walking`]: "Is walking chaotic?", the passive walkers' gaits and their road to
//!   chaos along the slope, beside the published ones.

pub mod chaos_test;
pub mod reproduction;
pub mod section8;
pub mod verdict;
pub mod walking;

pub use reproduction::{reproduce, reproduce_with_progress, Reproduction, StudyError, SECTIONS};
