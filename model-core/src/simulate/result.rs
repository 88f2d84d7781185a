//! What a run returns: the located events, the knee and energy reports, statistics and
//! the samples.

use serde::{Deserialize, Serialize};

use crate::integrate::{Method, Stats};

use super::joints::{JointLockEvent, JointUnlockEvent};
use super::{EnergyReport, KneeImpact, KneePolicy, SampledTrajectory};

/// A turning point of the thigh: omega1 = 0 (the event a run locates for the gait
/// numbers, docs/conventions.md "Gait numbers").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TurningPoint {
    /// Time (s).
    pub t: f64,
    /// Thigh angle theta1 at that time (rad).
    pub theta1: f64,
    /// Shank angle theta2 at that time (rad), if known.
    pub theta2: Option<f64>,
}

/// The direction of a knee crossing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KneeDirection {
    /// theta1 - theta2 falls through zero: the knee starts to hyperextend.
    Hyperextending,
    /// theta1 - theta2 rises through zero: the knee flexes again.
    Flexing,
}

/// A located zero of the knee flexion theta1 - theta2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KneeCrossing {
    /// Time (s).
    pub t_s: f64,
    /// Into or out of hyperextension.
    pub direction: KneeDirection,
}

/// A knee lock (`lock` policy): the inelastic impact at the stop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LockEvent {
    /// Time (s).
    pub t_s: f64,
    /// The impact: angle, velocities, angular momentum about the hip and energy before
    /// and after. A run that starts straight-kneed and about to hyperextend with
    /// omega1 = omega2 locks without loss.
    pub impact: KneeImpact,
    /// Energy lost in the impact (J), > 0 unless omega1 = omega2 at contact.
    pub energy_lost_j: f64,
    /// The stop's moment lambda just after (N m); <= 0 means the knee unlocked at once.
    pub knee_moment_after_n_m: f64,
}

/// A knee unlock (`lock` policy): the stop's moment lambda fell through zero and the
/// shank flexes again.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnlockEvent {
    /// Time (s).
    pub t_s: f64,
    /// theta1 = theta2 there (rad).
    pub theta_rad: f64,
    /// omega1 = omega2 there (rad/s).
    pub omega_rad_s: f64,
    /// lambda at the located time (N m): within the event tolerance of 0 (just past it),
    /// or the non-positive value just after an impact that does not hold.
    pub knee_moment_n_m: f64,
    /// True when the knee unlocked at the instant of the impact that locked it.
    pub immediate: bool,
}

/// The joints of a run with joint elements and the work each did (see
/// docs/conventions.md "Joint elements").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointReport {
    /// The joints, proximal first (`hip`, `knee`).
    pub names: Vec<String>,
    /// The work W_j = integral of tau_j phi_j' dt each joint did over the run (J),
    /// tau_j its total torque (input, damper, spring) and phi_j its relative angle:
    /// positive when the joint put energy into the chain.
    pub work_j: Vec<f64>,
}

impl JointReport {
    /// The work of the joint called `name` (J), if the run had it.
    pub fn work_of(&self, name: &str) -> Option<f64> {
        let j = self.names.iter().position(|n| n == name)?;
        Some(self.work_j[j])
    }

    /// The joints' total work (J): H(t_end) - H(0) plus the energy lost at knee impacts,
    /// to the integration tolerance.
    pub fn total_j(&self) -> f64 {
        self.work_j.iter().sum()
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum RunEnd {
    /// It reached the requested end time.
    Completed,
    /// `stop` policy: the knee started to hyperextend at `t_s` (s).
    KneeStop {
        /// Time of the stop (s).
        t_s: f64,
    },
    /// A joint stop of action `stop`: the joint left its range at `t_s` (s).
    JointStop {
        /// Time of the stop (s).
        t_s: f64,
        /// The joint (0-based, 0 the hip).
        joint: usize,
        /// At its upper (`true`) or lower bound.
        upper: bool,
    },
}

/// The result of a run: events, gait inputs, knee and energy reports, statistics, and
/// the samples when collected by [`simulate`](super::simulate).
#[derive(Clone, Debug, Serialize)]
pub struct Simulation {
    /// The method used.
    pub method: Method,
    /// The knee policy used.
    pub knee: KneePolicy,
    /// Segment lengths L_1..L_N (m), for step lengths.
    pub segment_lengths_m: Vec<f64>,
    /// Requested end time (s).
    pub t_end_requested_s: f64,
    /// Time reached (s): t_end, or the knee stop.
    pub t_end_s: f64,
    /// How it ended.
    pub end: RunEnd,
    /// The initial state (q, w).
    pub initial_state: Vec<f64>,
    /// The state (q, w) at `t_end_s`.
    pub final_state: Vec<f64>,
    /// Zeros of omega1 in time order (not merged), with theta1 and theta2 there; under
    /// `lock` also an impact at which omega1 changes sign through the jump.
    pub turning_points: Vec<TurningPoint>,
    /// Zero crossings of theta1 (s).
    pub zero_crossings_s: Vec<f64>,
    /// Zeros of theta1 - theta2 (free phases; under `stop` the last one ends the run).
    pub knee_crossings: Vec<KneeCrossing>,
    /// Under `ignore`: the knee was hyperextended at t = 0, or straight and about to
    /// be (theta1 = theta2 with omega1 < omega2, or also omega1 = omega2 with the free
    /// flexion acceleration < 0, as in the paper's Figure 4 and 5 initial states). Under
    /// `stop` and `lock` always false: the stop acts instead (see `end` and `locks`).
    pub hyperextended_at_start: bool,
    /// Total time with theta2 > theta1 (s), from the located crossings.
    pub hyperextended_time_s: f64,
    /// hyperextended_time_s / t_end_s (0 for a run of zero length).
    pub hyperextension_fraction: f64,
    /// Knee locks (`lock`).
    pub locks: Vec<LockEvent>,
    /// Knee unlocks (`lock`).
    pub unlocks: Vec<UnlockEvent>,
    /// Locks of joint stops ([`SimulationOptions::stops`](super::SimulationOptions::stops)), in time order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub joint_locks: Vec<JointLockEvent>,
    /// Unlocks of joint stops, in time order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub joint_unlocks: Vec<JointUnlockEvent>,
    /// Energy bookkeeping and drift.
    pub energy: EnergyReport,
    /// The joints' work, in a run with joint elements
    /// ([`simulate_driven`](super::simulate_driven)); `None` for a passive run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joints: Option<JointReport>,
    /// Work of the integrator, summed over the phases.
    pub stats: Stats,
    /// Integrations run (1 for a free run; more with knee locks).
    pub phases: usize,
    /// The samples, when [`simulate`](super::simulate) collected them (`None` when streamed).
    pub samples: Option<SampledTrajectory>,
}

/// Time with the knee hyperextended over [0, t_end] (s): intervals open at a
/// `Hyperextending` crossing and close at a `Flexing` one.
pub(super) fn hyperextended_time(at_start: bool, crossings: &[KneeCrossing], t_end: f64) -> f64 {
    let mut total = 0.0;
    let mut since = at_start.then_some(0.0);
    for c in crossings {
        match (c.direction, since) {
            (KneeDirection::Hyperextending, None) => since = Some(c.t_s),
            (KneeDirection::Flexing, Some(s)) => {
                total += c.t_s - s;
                since = None;
            }
            _ => {}
        }
    }
    if let Some(s) = since {
        total += (t_end - s).max(0.0);
    }
    total
}
