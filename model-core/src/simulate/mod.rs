//! Simulation of a chain from an initial state: the trajectory (streamed or collected),
//! the located events that gait numbers need, the knee constraint, energy drift and the
//! work done. One call, [`simulate`] (or [`simulate_with`] to stream), takes a model, an
//! initial state and [`SimulationOptions`] to a [`Simulation`]; `limb simulate` and
//! `limb gait` sit on it.
//!
//! # What a run locates
//! On the integrator's dense output, by the bracketing root finder of
//! [`numeric::root`](crate::numeric::root) to [`SimulationOptions::event_time_tolerance`]
//! (1e-12 s by default):
//! - **turning points** of the thigh: zeros of omega1, with theta1 and theta2 there
//!   (the input of [`gait_numbers`](crate::gait::gait_numbers), docs/conventions.md "Gait
//!   numbers", paper Section 6);
//! - **zero crossings** of theta1 (the paper's reading of T1/2);
//! - **knee crossings**: zeros of the flexion theta1 - theta2 with their direction, so
//!   that the hyperextended time (theta2 > theta1, excluded by the paper after Eq. 29 but
//!   reached by its free runs, docs/paper-notes.md item 6) is exact rather than sampled;
//! - under [`KneePolicy::Lock`], knee **locks** (inelastic impacts, with the energy lost)
//!   and **unlocks** (the stop's moment falling through zero); see [`knee`] for the
//!   mechanics.
//!
//! Signs are checked at the step ends; two crossings inside one step (a knee grazing the
//! stop, a small wiggle of the thigh from the fast mode) are found through the zero of
//! the function's derivative between them (omega1, omega1 - omega2, omega1'), so the
//! lists do not depend on the step size or on [`SimulationOptions::event_scan`].
//!
//! # Where the pieces live
//! `run` holds the phase loop, `phase` the observer of one phase and
//! its named events, `recorder` what the phases collect, `energy` the drift check,
//! `result` the returned [`Simulation`], [`knee`] the mechanics of the knee stop.
//!
//! # Energy drift
//! H = K + V is conserved by the free equations (paper Eq. 23, 25) and by the locked
//! leg. The run evaluates H at the end of every accepted step and at every sample and
//! reports max |H(t) - H_ref| / (H(0) - V_min), where V_min is the potential energy of
//! the leg hanging at rest (q = 0) and H_ref is H(0), or under `Lock` the energy just
//! after the last impact (the impact's loss is physics, reported separately, not
//! drift). Relative to |H| alone the number would hide errors behind the large constant
//! in V.
//!
//! # Joint elements
//! [`simulate_driven`] runs a [`Driven`](crate::model::driven::Driven) chain under
//! inputs u(t) with the same events, knee policies and sampling, carrying each joint's
//! work W_j = integral of tau_j phi_j' dt as extra ODE components; the energy check is
//! then the balance H(t) - H_ref = W(t) - W_ref (docs/conventions.md "Joint elements").
//! Passive runs ([`simulate`]) integrate the model's plain first-order view, unchanged.
//!
//! # Streaming
//! With [`SimulationOptions::sample_interval`] = DT the dense output is sampled at
//! t = 0, DT, 2 DT, ... (and t_end when it is on the grid) into rows (t, theta_1..N,
//! omega_1..N, energy) handed to a [`SampleSink`] one at a time, so a run of any length
//! needs bounded memory; [`simulate`] collects them into a [`SampledTrajectory`]. Runs
//! that last longer than [`SimulationOptions::progress_delay`] of wall time report
//! [`Progress`] to a callback.
//!
//! ```
//! use model_core::model::leg::PaperLeg;
//! use model_core::data::population::{InertiaConvention, PopulationTable};
//! use model_core::simulate::{simulate, SimulationOptions};
//! use model_core::gait::GaitOptions;
//!
//! let table = PopulationTable::embedded()?;
//! let chain = table.get("bulgarian")?.chain_parameters(InertiaConvention::Paper);
//! let leg = PaperLeg::from_chain(&chain)?;
//! let x0 = [0.157, 0.157, 0.1, 0.1]; // theta1, theta2 (rad), omega1, omega2 (rad/s)
//! let run = simulate(&leg, &x0, 5.0, &SimulationOptions::default().sample_every(0.01))?;
//! assert_eq!(run.samples.as_ref().map(|s| s.len()), Some(501));
//! assert!(run.energy.max_drift < 1e-8);
//! let gait = run.gait_numbers(&GaitOptions::default())?;
//! assert!(gait.half_period_s > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod joints;
pub mod knee;

pub mod decimal;
mod energy;
mod error;
mod joint_run;
mod options;
mod output;
mod phase;
mod recorder;
mod result;
mod run;
mod system;

pub use energy::EnergyReport;
pub use error::SimulateError;
pub use joints::{
    free_momenta, relative_angle, JointImpact, JointLockEvent, JointStop, JointUnlockEvent,
    ParseStopActionError, StopAction,
};
pub use knee::{
    hip_angular_momentum, knee_impact, KneeImpact, KneePolicy, LockedLeg, LockedState,
    ParseKneePolicyError,
};
pub use options::SimulationOptions;
pub use output::{
    column_names, column_units, csv_header, csv_header_with_joints, joint_column_names,
    push_csv_row, write_csv_row, Progress, ProgressHook, SampleRow, SampleSink, SampledTrajectory,
    SinkError,
};
pub use result::{
    JointReport, KneeCrossing, KneeDirection, LockEvent, RunEnd, Simulation, TurningPoint,
    UnlockEvent,
};
pub use run::{simulate, simulate_driven, simulate_driven_with, simulate_with, MAX_SAMPLES};
pub use system::MAX_JOINTS;
