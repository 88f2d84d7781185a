//! How to run a simulation: method, knee policy, sampling, event location, progress.

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::integrate::{EventDetector, Method, Options};

use super::{JointStop, KneePolicy, SimulateError};

/// How to run a simulation. `SimulationOptions::default()` is the free double pendulum
/// (knee `ignore`, as in the paper) with DOP853 at rtol = atol = 1e-10, no sampling.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SimulationOptions {
    /// Integration method with its step or tolerances.
    pub method: Method,
    /// Step-loop options of the integrator; `max_steps` bounds the whole run (all
    /// phases of a `lock` run together).
    pub integrator: Options,
    /// What to do about the knee constraint.
    pub knee: KneePolicy,
    /// Stops on any joints (see [`joints`](super::joints)), at most one per joint;
    /// empty by default. Needs `knee` = `Ignore` (the knee's own stop is then the stop
    /// on joint 1 with [`JointStop::knee`]).
    pub stops: Vec<JointStop>,
    /// Sampling interval DT of the trajectory (s), finite and > 0; `None` for no
    /// samples (events, energy and statistics only).
    pub sample_interval: Option<f64>,
    /// Tolerance of event times (s), finite and > 0; default 1e-12 s.
    pub event_time_tolerance: f64,
    /// Sign checks per step for events (sub-intervals, >= 1; default 1: the step ends).
    /// A function crossing zero twice within one sub-interval is still found through the
    /// zero of its derivative between the crossings (see the notes of the source file
    /// `simulate/phase.rs`); more sub-intervals only help when the derivative itself may
    /// cross zero twice in one, i.e. with fixed steps long against the fast mode's
    /// period (about 0.58 s for the paper's leg). Each costs one dense-output
    /// evaluation and one rhs evaluation per step.
    pub event_scan: usize,
    /// Limit on knee locks plus unlocks (`lock` only), >= 1; default 10^6.
    pub max_knee_events: usize,
    /// Wall time after which a run starts to report progress; default 2 s.
    pub progress_delay: Duration,
    /// Wall time between progress reports; default 0.5 s.
    pub progress_interval: Duration,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            method: Method::Dop853 {
                rtol: 1e-10,
                atol: 1e-10,
            },
            integrator: Options::default(),
            knee: KneePolicy::Ignore,
            stops: Vec::new(),
            sample_interval: None,
            event_time_tolerance: EventDetector::DEFAULT_TIME_TOLERANCE,
            event_scan: 1,
            max_knee_events: 1_000_000,
            progress_delay: Duration::from_secs(2),
            progress_interval: Duration::from_millis(500),
        }
    }
}

impl SimulationOptions {
    /// The same options with `method`.
    pub fn with_method(mut self, method: Method) -> Self {
        self.method = method;
        self
    }

    /// The same options with knee policy `knee`.
    pub fn with_knee(mut self, knee: KneePolicy) -> Self {
        self.knee = knee;
        self
    }

    /// The same options with the joint stop `stop` added.
    pub fn with_stop(mut self, stop: JointStop) -> Self {
        self.stops.push(stop);
        self
    }

    /// The same options sampling every `dt` seconds.
    pub fn sample_every(mut self, dt: f64) -> Self {
        self.sample_interval = Some(dt);
        self
    }

    /// Checks the fields owned here (the method and integrator options are checked by
    /// the integrator when the run starts).
    pub fn validate(&self) -> Result<(), SimulateError> {
        let bad = |field, value, allowed| SimulateError::InvalidOption {
            field,
            value,
            allowed,
        };
        if let Some(dt) = self.sample_interval {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(bad(
                    "sample_interval",
                    dt,
                    "a finite sampling interval > 0 s",
                ));
            }
        }
        let tol = self.event_time_tolerance;
        if !(tol.is_finite() && tol > 0.0) {
            return Err(bad("event_time_tolerance", tol, "a finite time > 0 s"));
        }
        if self.event_scan == 0 {
            return Err(bad("event_scan", 0.0, "an integer >= 1"));
        }
        for (k, s) in self.stops.iter().enumerate() {
            let bad_stop = |reason: &str| SimulateError::InvalidStop {
                joint: s.joint,
                reason: reason.to_string(),
            };
            if s.lower_rad.is_nan() || s.upper_rad.is_nan() || s.lower_rad > s.upper_rad {
                return Err(bad_stop(&format!(
                    "the range [{}, {}] rad is empty or not a number: give lo <= hi",
                    s.lower_rad, s.upper_rad
                )));
            }
            if s.lower_rad == f64::INFINITY || s.upper_rad == f64::NEG_INFINITY {
                return Err(bad_stop("the range holds no finite angle"));
            }
            if self.stops[..k].iter().any(|o| o.joint == s.joint) {
                return Err(bad_stop("the joint has two stops: give one"));
            }
            if self.knee != KneePolicy::Ignore {
                return Err(bad_stop(&format!(
                    "joint stops replace knee policy `{}`: give the knee's stop as a joint stop (JointStop::knee) instead",
                    self.knee
                )));
            }
        }
        if self.max_knee_events == 0 {
            return Err(bad("max_knee_events", 0.0, "an integer >= 1"));
        }
        self.integrator.validate()?;
        Ok(())
    }
}
