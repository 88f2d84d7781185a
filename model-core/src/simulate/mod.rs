//! Simulation of a chain from an initial state: the trajectory (streamed or collected),
//! the located events that gait numbers need, the knee constraint, energy drift and the
//! work done. One call, [`simulate`] (or [`simulate_with`] to stream), takes a model, an
//! initial state and [`SimulationOptions`] to a [`Simulation`]; `limb simulate` and
//! `limb gait` sit on it.
//!
//! # What a run locates
//! On the integrator's dense output, by the bracketing root finder of
//! [`integrate`](crate::integrate) to [`SimulationOptions::event_time_tolerance`]
//! (1e-12 s by default):
//! - **turning points** of the thigh: zeros of omega1, with theta1 and theta2 there
//!   (the input of [`gait::gait_numbers`], docs/conventions.md "Gait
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
//! # Energy drift
//! H = K + V is conserved by the free equations (paper Eq. 23, 25) and by the locked
//! leg. The run evaluates H at the end of every accepted step and at every sample and
//! reports max |H(t) - H_ref| / (H(0) - V_min), where V_min is the potential energy of
//! the leg hanging at rest (q = 0) and H_ref is H(0), or under `Lock` the energy just
//! after the last impact (the impact's loss is physics, reported separately, not
//! drift). Relative to |H| alone the number would hide errors behind the large constant
//! in V.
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

pub mod knee;
mod output;

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::gait::{self, GaitError, GaitEvents, GaitOptions, GaitReport, TurningPoint};
use crate::integrate::{
    integrate, Control, Direction, Event, EventDetector, EventHit, IntegrationError, Method,
    Observer, Options, Stats, Step, Termination,
};
use crate::model::dynamics::{Dynamics, EnergyScale, FirstOrder};
use crate::numeric::root::locate_crossing;

pub use knee::{
    hip_angular_momentum, knee_impact, KneeImpact, KneePolicy, LockedLeg, LockedState,
    ParseKneePolicyError,
};
use output::ProgressTracker;
pub use output::{
    column_names, column_units, Progress, ProgressHook, SampleRow, SampleSink, SampledTrajectory,
    SinkError,
};

/// Why a simulation could not start or finish.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// The integrator refused the set-up or failed (a method parameter out of range, a
    /// non-finite state, too many steps, a failed Newton iteration, ...).
    #[error(transparent)]
    Integration(#[from] IntegrationError),
    /// The initial state does not have 2N components (theta_1..theta_N, omega_1..omega_N).
    #[error("the initial state has {found} components; a {dof}-segment model needs {} (theta1..theta{dof} in rad, then omega1..omega{dof} in rad/s)", 2 * dof)]
    StateLength {
        /// Number of segments N of the model.
        dof: usize,
        /// Length of the state given.
        found: usize,
    },
    /// A NaN or infinite initial value.
    #[error("initial state component {index} is not finite ({value})")]
    NonFiniteState {
        /// Index in (q, w).
        index: usize,
        /// The value.
        value: f64,
    },
    /// The end time is not a finite number > 0 s.
    #[error("the end time must be a finite time > 0 s, got {t_end} s")]
    InvalidEndTime {
        /// The value given (s).
        t_end: f64,
    },
    /// An option outside its range.
    #[error("invalid simulation option `{field}` = {value}: {allowed}")]
    InvalidOption {
        /// The field of [`SimulationOptions`].
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// Samples were to be streamed but no sampling interval was set.
    #[error("a sample sink was given but `sample_interval` is not set")]
    NoSampleInterval,
    /// The knee policy does not fit the model: `stop` needs at least two segments,
    /// `lock` exactly two.
    #[error("knee policy `{policy}` needs {needs}, the model has {dof} segment(s)")]
    KneePolicy {
        /// The policy asked for.
        policy: KneePolicy,
        /// What it needs, in words.
        needs: &'static str,
        /// Segments of the model.
        dof: usize,
    },
    /// Under `stop` or `lock` the initial state already violates the knee constraint
    /// theta2 <= theta1 (paper, after Eq. 29).
    #[error("the initial state is hyperextended (theta2 = {theta2} rad > theta1 = {theta1} rad), which knee policy `{policy}` forbids")]
    HyperextendedStart {
        /// Initial theta1 (rad).
        theta1: f64,
        /// Initial theta2 (rad).
        theta2: f64,
        /// The policy.
        policy: KneePolicy,
    },
    /// More knee locks and unlocks than [`SimulationOptions::max_knee_events`] (a knee
    /// chattering at the stop).
    #[error("more than {limit} knee lock/unlock events (reached t = {t} s)")]
    TooManyKneeEvents {
        /// The limit.
        limit: usize,
        /// Time reached (s).
        t: f64,
    },
    /// The sample sink failed (e.g. the output file could not be written); the run was
    /// stopped there.
    #[error("writing the sample at t = {t} s failed: {source}")]
    Sink {
        /// Time of the sample (s).
        t: f64,
        /// The sink's error.
        #[source]
        source: SinkError,
    },
}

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
    /// Sampling interval DT of the trajectory (s), finite and > 0; `None` for no
    /// samples (events, energy and statistics only).
    pub sample_interval: Option<f64>,
    /// Tolerance of event times (s), finite and > 0; default 1e-12 s.
    pub event_time_tolerance: f64,
    /// Sign checks per step for events (sub-intervals, >= 1; default 1: the step ends).
    /// A function crossing zero twice within one sub-interval is still found through the
    /// zero of its derivative between the crossings (see the notes in the source at
    /// `PhaseObserver`); more sub-intervals only help when the derivative itself may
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
        if self.max_knee_events == 0 {
            return Err(bad("max_knee_events", 0.0, "an integer >= 1"));
        }
        self.integrator.validate()?;
        Ok(())
    }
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
}

/// Energy bookkeeping of a run (J, and the dimensionless drift).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyReport {
    /// H(0) (J).
    pub initial_j: f64,
    /// V_min: the potential energy hanging at rest, q = 0 (J).
    pub hanging_potential_j: f64,
    /// The energy scale H(0) - V_min (J).
    pub scale_j: f64,
    /// H at the end of the run (J).
    pub final_j: f64,
    /// max |H(t) - H_ref| over every accepted step end and sample (J), H_ref being H(0)
    /// or the energy just after the last impact.
    pub max_error_j: f64,
    /// max_error_j / scale_j (dimensionless): the relative energy drift of the JSON
    /// contract (`max_energy_drift`). 0 for a run at rest with no error, infinite if the
    /// scale is 0 and there is an error.
    pub max_drift: f64,
    /// Energy lost in knee impacts, summed (J).
    pub lost_at_impacts_j: f64,
    /// Number of energy evaluations behind the maximum.
    pub checks: u64,
}

/// The result of a run: events, gait inputs, knee and energy reports, statistics, and
/// the samples when collected by [`simulate`].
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
    /// Energy bookkeeping and drift.
    pub energy: EnergyReport,
    /// Work of the integrator, summed over the phases.
    pub stats: Stats,
    /// Integrations run (1 for a free run; more with knee locks).
    pub phases: usize,
    /// The samples, when [`simulate`] collected them (`None` when streamed).
    pub samples: Option<SampledTrajectory>,
}

impl Simulation {
    /// The inputs of [`gait::gait_numbers`]: turning points and zero crossings.
    pub fn gait_events(&self) -> GaitEvents {
        GaitEvents {
            turning_points: self.turning_points.clone(),
            zero_crossings: self.zero_crossings_s.clone(),
        }
    }

    /// The gait numbers of the run (docs/conventions.md "Gait numbers", paper Section 6) with the
    /// model's L1 and L2. Needs two or more segments.
    pub fn gait_numbers(&self, options: &GaitOptions) -> Result<GaitReport, GaitError> {
        let l = |i: usize| self.segment_lengths_m.get(i).copied().unwrap_or(f64::NAN);
        gait::gait_numbers(&self.gait_events(), l(0), l(1), options)
    }
}

/// Index of each event in the detector's list (free and locked phases alike).
const TURN: usize = 0;
const ZERO: usize = 1;
const KNEE: usize = 2;
/// Zeros of omega1 - omega2: extrema of the knee flexion (free phase), used only to find
/// knee crossings that come in pairs inside one scan sub-interval.
const KNEE_RATE: usize = 3;
/// Zeros of omega1' (extrema of omega1), used only to find turning points that come in
/// pairs inside one scan sub-interval (a small wiggle of the fast mode).
const TURN_RATE: usize = 4;

/// Runs `model` from the state `x0` = (theta_1..theta_N in rad, omega_1..omega_N in
/// rad/s) at t = 0 to `t_end` (s), collecting the samples (if
/// [`SimulationOptions::sample_interval`] is set) into [`Simulation::samples`]. For long
/// runs stream them with [`simulate_with`].
pub fn simulate<D: Dynamics + ?Sized>(
    model: &D,
    x0: &[f64],
    t_end: f64,
    options: &SimulationOptions,
) -> Result<Simulation, SimulateError> {
    match options.sample_interval {
        Some(_) => {
            let mut samples = SampledTrajectory::new(model.dof());
            let mut run = simulate_with(model, x0, t_end, options, Some(&mut samples), None)?;
            run.samples = Some(samples);
            Ok(run)
        }
        None => simulate_with(model, x0, t_end, options, None, None),
    }
}

/// Runs `model` from `x0` at t = 0 to `t_end` (s) like [`simulate`], streaming the
/// samples to `sink` (needs [`SimulationOptions::sample_interval`]) and reporting
/// progress to `progress` once the run has taken
/// [`SimulationOptions::progress_delay`] of wall time. Memory does not grow with the
/// number of samples (only with the number of events).
pub fn simulate_with<'a, D: Dynamics + ?Sized>(
    model: &D,
    x0: &[f64],
    t_end: f64,
    options: &SimulationOptions,
    sink: Option<&'a mut dyn SampleSink>,
    progress: Option<ProgressHook<'a>>,
) -> Result<Simulation, SimulateError> {
    let n = model.dof();
    options.validate()?;
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(SimulateError::InvalidEndTime { t_end });
    }
    if x0.len() != 2 * n {
        return Err(SimulateError::StateLength {
            dof: n,
            found: x0.len(),
        });
    }
    if let Some((index, &value)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(SimulateError::NonFiniteState { index, value });
    }
    let policy = options.knee;
    match policy {
        KneePolicy::Stop if n < 2 => {
            return Err(SimulateError::KneePolicy {
                policy,
                needs: "at least two segments",
                dof: n,
            })
        }
        KneePolicy::Lock if n != 2 => {
            return Err(SimulateError::KneePolicy {
                policy,
                needs: "exactly two segments (thigh and shank)",
                dof: n,
            })
        }
        _ => {}
    }
    if sink.is_some() && options.sample_interval.is_none() {
        return Err(SimulateError::NoSampleInterval);
    }
    if policy != KneePolicy::Ignore && x0[1] > x0[0] {
        return Err(SimulateError::HyperextendedStart {
            theta1: x0[0],
            theta2: x0[1],
            policy,
        });
    }

    let energy_scale = EnergyScale::of(model, x0);
    let (h0, v_min) = (energy_scale.initial_j, energy_scale.hanging_potential_j);
    let mut rec = Recorder {
        n,
        t_end,
        policy,
        sink,
        dt: options.sample_interval,
        next_sample: 0,
        sink_error: None,
        progress: ProgressTracker::new(progress, options.progress_delay, options.progress_interval),
        energy: EnergyTracker {
            reference: h0,
            max_error: 0.0,
            checks: 0,
            lost: 0.0,
        },
        turning_points: Vec::new(),
        zero_crossings: Vec::new(),
        knee_crossings: Vec::new(),
        locks: Vec::new(),
        unlocks: Vec::new(),
        full: vec![0.0; 2 * n],
    };

    // Straight-kneed and about to hyperextend counts as hyperextended from t = 0.
    let entering_at_start = n >= 2 && knee::entering_hyperextension(model, x0);
    let hyperextended_at_start = entering_at_start && policy == KneePolicy::Ignore;
    let mut phase = Phase::Free(x0.to_vec());
    let mut end = RunEnd::Completed;
    let mut t = 0.0;
    let mut stats = Stats::default();
    let mut phases = 0;
    let mut knee_events = 0usize;
    let mut next_step: Option<f64> = None;
    let final_state: Vec<f64>;

    if entering_at_start && policy != KneePolicy::Ignore {
        // Straight at t = 0 and about to hyperextend: the stop acts at once.
        if policy == KneePolicy::Stop {
            rec.emit_point(model, 0.0, x0);
            if let Some((t, source)) = rec.sink_error.take() {
                return Err(SimulateError::Sink { t, source });
            }
            end = RunEnd::KneeStop { t_s: 0.0 };
        } else {
            phase = rec.lock(model, 0.0, x0);
            knee_events += 1;
        }
    }

    if end == RunEnd::Completed {
        loop {
            if t >= t_end {
                // A knee event exactly at t_end: nothing is left to integrate.
                final_state = match &phase {
                    Phase::Free(x) => x.clone(),
                    Phase::Locked(y) => to_full(true, y),
                };
                break;
            }
            let used = stats.accepted_steps + stats.rejected_steps;
            let budget = (options.integrator.max_steps as u64).saturating_sub(used) as usize;
            if budget == 0 {
                return Err(IntegrationError::TooManySteps {
                    t,
                    max_steps: options.integrator.max_steps,
                }
                .into());
            }
            let mut iopts = options.integrator.clone();
            iopts.max_steps = budget;
            if let Some(h) = next_step {
                // A restart after a knee event: go on with the step size reached.
                iopts.initial_step = Some(h);
            }
            let tol = options.event_time_tolerance;
            let (outcome, terminal) = match &phase {
                Phase::Free(x) => {
                    let mut events = vec![
                        Event::zero_of(n).named("omega1 = 0"),
                        Event::zero_of(0).named("theta1 = 0"),
                    ];
                    if n >= 2 {
                        let knee = Event::difference(0, 1).named("theta1 - theta2 = 0");
                        events.push(match policy {
                            KneePolicy::Ignore => knee,
                            _ => knee.falling().terminal(),
                        });
                        events.push(Event::difference(n, n + 1).named("omega1 - omega2 = 0"));
                    } else {
                        // Keep the indices: an event that never fires.
                        events.push(Event::when(|_t, _x: &[f64]| 1.0).named("none"));
                        events.push(Event::when(|_t, _x: &[f64]| 1.0).named("none"));
                    }
                    events.push(Event::extremum_of(n).named("omega1' = 0"));
                    let detector = EventDetector::new(events)
                        .with_time_tolerance(tol)?
                        .with_scan(options.event_scan);
                    let mut obs = PhaseObserver::new(&mut rec, model, detector, false, options);
                    let out = integrate(
                        &FirstOrder(model),
                        options.method,
                        t,
                        x,
                        t_end,
                        &iopts,
                        &mut obs,
                    );
                    let terminal = obs.terminal.take();
                    (out, terminal)
                }
                Phase::Locked(y) => {
                    // `Lock` has checked that the model has two segments.
                    let Some(locked) = LockedLeg::new(model) else {
                        unreachable!("lock policy with a model of {n} segments")
                    };
                    let events = vec![
                        Event::zero_of(1).named("omega = 0 (locked)"),
                        Event::zero_of(0).named("theta = 0 (locked)"),
                        Event::when(move |_t, y: &[f64]| locked.knee_moment(y[0], y[1]))
                            .falling()
                            .terminal()
                            .named("knee moment = 0"),
                        Event::when(|_t, _y: &[f64]| 1.0).named("none"),
                        Event::extremum_of(1).named("omega' = 0 (locked)"),
                    ];
                    let detector = EventDetector::new(events)
                        .with_time_tolerance(tol)?
                        .with_scan(options.event_scan);
                    let mut obs = PhaseObserver::new(&mut rec, model, detector, true, options);
                    let out = integrate(&locked, options.method, t, y, t_end, &iopts, &mut obs);
                    let terminal = obs.terminal.take();
                    (out, terminal)
                }
            };
            if let Some((t, source)) = rec.sink_error.take() {
                return Err(SimulateError::Sink { t, source });
            }
            let outcome = outcome?;
            stats += &outcome.stats;
            phases += 1;
            t = outcome.t;
            next_step = Some(outcome.next_step);
            let locked = matches!(phase, Phase::Locked(_));
            let full = to_full(locked, &outcome.x);
            let hit = match (outcome.termination, terminal) {
                (Termination::Stopped, Some(hit)) => hit,
                _ => {
                    final_state = full;
                    break;
                }
            };
            if locked {
                // The stop would have to pull: the shank flexes again.
                let (theta, omega) = (hit.x[0], hit.x[1]);
                let moment =
                    LockedLeg::new(model).map_or(f64::NAN, |l| l.knee_moment(theta, omega));
                rec.unlocks.push(UnlockEvent {
                    t_s: t,
                    theta_rad: theta,
                    omega_rad_s: omega,
                    knee_moment_n_m: moment,
                    immediate: false,
                });
                phase = Phase::Free(full);
            } else if policy == KneePolicy::Stop {
                end = RunEnd::KneeStop { t_s: t };
                final_state = full;
                break;
            } else {
                phase = rec.lock(model, t, &full);
            }
            knee_events += 1;
            if knee_events > options.max_knee_events {
                return Err(SimulateError::TooManyKneeEvents {
                    limit: options.max_knee_events,
                    t,
                });
            }
        }
    } else {
        final_state = x0.to_vec();
    }

    let t_reached = match end {
        RunEnd::KneeStop { t_s } => t_s,
        RunEnd::Completed => t_end,
    };
    rec.progress.finish(t_reached, t_end);
    let hyperextended_time =
        hyperextended_time(hyperextended_at_start, &rec.knee_crossings, t_reached);
    let final_energy = model.energy(&final_state[..n], &final_state[n..]);
    let scale = energy_scale.scale_j();
    let max_error = rec.energy.max_error;
    let max_drift = energy_scale.relative_drift(max_error);
    let mut lengths = vec![0.0; n];
    model.segment_lengths(&mut lengths);
    Ok(Simulation {
        method: options.method,
        knee: policy,
        segment_lengths_m: lengths,
        t_end_requested_s: t_end,
        t_end_s: t_reached,
        end,
        initial_state: x0.to_vec(),
        final_state,
        turning_points: rec.turning_points,
        zero_crossings_s: rec.zero_crossings,
        knee_crossings: rec.knee_crossings,
        hyperextended_at_start,
        hyperextended_time_s: hyperextended_time,
        hyperextension_fraction: if t_reached > 0.0 {
            hyperextended_time / t_reached
        } else {
            0.0
        },
        locks: rec.locks,
        unlocks: rec.unlocks,
        energy: EnergyReport {
            initial_j: h0,
            hanging_potential_j: v_min,
            scale_j: scale,
            final_j: final_energy,
            max_error_j: max_error,
            max_drift,
            lost_at_impacts_j: rec.energy.lost,
            checks: rec.energy.checks,
        },
        stats,
        phases,
        samples: None,
    })
}

/// Time with the knee hyperextended over [0, t_end] (s): intervals open at a
/// `Hyperextending` crossing and close at a `Flexing` one.
fn hyperextended_time(at_start: bool, crossings: &[KneeCrossing], t_end: f64) -> f64 {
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

/// The full state (q, w) of a phase state: the free state itself, or (theta, theta, W, W)
/// for the locked leg.
fn to_full(locked: bool, y: &[f64]) -> Vec<f64> {
    if locked {
        vec![y[0], y[0], y[1], y[1]]
    } else {
        y.to_vec()
    }
}

fn write_full(locked: bool, y: &[f64], full: &mut [f64]) {
    if locked {
        full.copy_from_slice(&[y[0], y[0], y[1], y[1]]);
    } else {
        full.copy_from_slice(y);
    }
}

/// Which equations run.
enum Phase {
    /// The free chain, state (q, w).
    Free(Vec<f64>),
    /// The locked leg, state (theta, W).
    Locked(Vec<f64>),
}

struct EnergyTracker {
    reference: f64,
    max_error: f64,
    checks: u64,
    lost: f64,
}

impl EnergyTracker {
    fn check(&mut self, h: f64) {
        let e = (h - self.reference).abs();
        // NaN propagates into the maximum.
        if e.is_nan() || e > self.max_error {
            self.max_error = e;
        }
        self.checks += 1;
    }
}

/// The run's accumulators, shared by its phases.
struct Recorder<'o> {
    n: usize,
    t_end: f64,
    policy: KneePolicy,
    sink: Option<&'o mut dyn SampleSink>,
    dt: Option<f64>,
    next_sample: u64,
    sink_error: Option<(f64, SinkError)>,
    progress: ProgressTracker<'o>,
    energy: EnergyTracker,
    turning_points: Vec<TurningPoint>,
    zero_crossings: Vec<f64>,
    knee_crossings: Vec<KneeCrossing>,
    locks: Vec<LockEvent>,
    unlocks: Vec<UnlockEvent>,
    /// Scratch full state (q, w).
    full: Vec<f64>,
}

impl Recorder<'_> {
    /// Sends the sample at `t` (s) with full state `x` to the sink; energy checked.
    fn send<D: Dynamics + ?Sized>(&mut self, model: &D, t: f64, x: &[f64]) -> Control {
        let n = self.n;
        let h = model.energy(&x[..n], &x[n..]);
        self.energy.check(h);
        let Some(sink) = self.sink.as_mut() else {
            return Control::Continue;
        };
        let row = SampleRow {
            t,
            q: &x[..n],
            w: &x[n..],
            energy: h,
        };
        match sink.sample(&row) {
            Ok(()) => Control::Continue,
            Err(e) => {
                self.sink_error = Some((t, e));
                Control::Stop
            }
        }
    }

    /// Samples a run of zero length: the grid point t = 0 only.
    fn emit_point<D: Dynamics + ?Sized>(&mut self, model: &D, t: f64, x: &[f64]) {
        if self.dt.is_some() && self.next_sample == 0 {
            self.next_sample = 1;
            self.send(model, t, x);
        }
    }

    /// The knee stop acts at time `t` on the free state `x`: the inelastic impact, then
    /// the locked leg if the stop holds, or the free leg again (knee straight, velocities
    /// equal) if it would have to pull.
    fn lock<D: Dynamics + ?Sized>(&mut self, model: &D, t: f64, x: &[f64]) -> Phase {
        let impact = knee_impact(model, x);
        let after = LockedLeg::new(model).map_or(f64::NAN, |l| {
            l.knee_moment(impact.theta, impact.omega_after)
        });
        let lost = impact.energy_lost();
        self.energy.lost += lost;
        self.energy.reference = impact.energy_after;
        if impact.omega_before[0] * impact.omega_after < 0.0 {
            // The jump reverses the thigh: a (non-smooth) turning point.
            self.turning_points.push(TurningPoint {
                t,
                theta1: impact.theta,
                theta2: Some(impact.theta),
            });
        }
        self.locks.push(LockEvent {
            t_s: t,
            impact,
            energy_lost_j: lost,
            knee_moment_after_n_m: after,
        });
        let y = vec![impact.theta, impact.omega_after];
        if after > 0.0 {
            Phase::Locked(y)
        } else {
            self.unlocks.push(UnlockEvent {
                t_s: t,
                theta_rad: impact.theta,
                omega_rad_s: impact.omega_after,
                knee_moment_n_m: after,
                immediate: true,
            });
            Phase::Free(to_full(true, &y))
        }
    }
}

/// The observer of one phase: events first (a terminal one cuts the step), then samples,
/// energy and progress on the (cut) step.
///
/// The detector sees a sign change of g only between its scan points, so a function
/// that crosses zero twice inside one scan sub-interval (a knee that grazes the stop, a
/// thigh that barely passes the vertical or barely turns in a wiggle of the fast mode)
/// would go unseen. So the zeros of each function's derivative are located too:
/// theta1' = omega1 (the turning points themselves), (theta1 - theta2)' = omega1 -
/// omega2, and omega1' (a rate event: one rhs evaluation per scan point). At each
/// extremum of g whose sign differs from that of g at both ends of its sub-interval,
/// the two crossings on either side are located on the dense output. What remains
/// unseen is a function whose derivative also crosses zero twice in one sub-interval.
struct PhaseObserver<'r, 'o, 'e, D: ?Sized> {
    rec: &'r mut Recorder<'o>,
    model: &'r D,
    detector: EventDetector<'e>,
    locked: bool,
    scan: usize,
    time_tolerance: f64,
    terminal: Option<EventHit>,
    /// The phase state at the end of the (cut) step.
    end: Vec<f64>,
    /// Scratch phase state.
    y: Vec<f64>,
}

impl<'r, 'o, 'e, D: Dynamics + ?Sized> PhaseObserver<'r, 'o, 'e, D> {
    fn new(
        rec: &'r mut Recorder<'o>,
        model: &'r D,
        detector: EventDetector<'e>,
        locked: bool,
        options: &SimulationOptions,
    ) -> Self {
        PhaseObserver {
            rec,
            model,
            detector,
            locked,
            scan: options.event_scan.max(1),
            time_tolerance: options.event_time_tolerance,
            terminal: None,
            end: Vec::new(),
            y: Vec::new(),
        }
    }

    /// The function whose extrema the event `derivative` locates, if any: theta1 (or
    /// theta, locked) for the turning points, the knee flexion for KNEE_RATE.
    fn paired(&self, derivative: usize) -> Option<usize> {
        match derivative {
            TURN => Some(ZERO),
            KNEE_RATE if !self.locked => Some(KNEE),
            TURN_RATE => Some(TURN),
            _ => None,
        }
    }

    /// Crossings missed in pairs inside one scan sub-interval (see the type's notes),
    /// as hits in time order.
    fn missed_pairs(&mut self, step: &Step<'_>, hits: &[EventHit]) -> Vec<EventHit> {
        // theta1, omega1 and the knee flexion from a free (q, w) or locked (theta, W) state.
        let n = if self.locked { 1 } else { self.rec.n };
        let value = move |f: usize, y: &[f64]| match f {
            ZERO => y[0],
            TURN => y[n],
            _ => y[0] - y[1],
        };
        let mut out = Vec::new();
        for h in hits {
            let Some(f) = self.paired(h.event) else {
                continue;
            };
            let gs = value(f, &h.x);
            if gs == 0.0 || !gs.is_finite() {
                continue;
            }
            // The detector's sub-interval [a, b] that holds the extremum.
            let (m, hh) = (self.scan, step.h());
            let k = (((h.t - step.t0) / hh * m as f64).floor().max(0.0) as usize).min(m - 1);
            let a = if k == 0 {
                step.t0
            } else {
                step.t0 + hh * (k as f64 / m as f64)
            };
            let b = if k + 1 == m {
                step.t1
            } else {
                step.t0 + hh * ((k + 1) as f64 / m as f64)
            };
            let y = &mut self.y;
            step.state_at(a, y);
            let ga = value(f, y);
            step.state_at(b, y);
            let gb = value(f, y);
            if !(ga * gb > 0.0 && ga * gs < 0.0) {
                continue;
            }
            let mut g = |t: f64| {
                step.state_at(t, y);
                value(f, y)
            };
            let t1 = locate_crossing(&mut g, a, ga, h.t, gs, self.time_tolerance);
            let t2 = locate_crossing(&mut g, h.t, gs, b, gb, self.time_tolerance);
            for (t, falling) in [(t1, ga > 0.0), (t2, gs > 0.0)] {
                // Under `stop` and `lock` the knee event is falling and terminal only.
                let stop = f == KNEE && self.rec.policy != KneePolicy::Ignore;
                if stop && !falling {
                    continue;
                }
                let mut x = vec![0.0; step.dim()];
                step.state_at(t, &mut x);
                out.push(EventHit {
                    event: f,
                    t,
                    x,
                    direction: if falling {
                        Direction::Falling
                    } else {
                        Direction::Rising
                    },
                    occurrence: 0,
                    terminal: stop,
                });
            }
        }
        out
    }

    /// theta1 (ZERO), omega1 (TURN) or the knee flexion (KNEE) of a phase state: free
    /// (q, w) or locked (theta, W).
    fn value(&self, f: usize, y: &[f64]) -> f64 {
        let n = if self.locked { 1 } else { self.rec.n };
        match f {
            ZERO => y[0],
            TURN => y[n],
            _ => y[0] - y[1],
        }
    }

    /// A phase that ends at a terminal event at `te` loses the hits the detector located
    /// after it in the same step, among them a crossing whose zero is at or before `te`
    /// but whose located time (the end of its bracket, within the tolerance) is just
    /// after: the knee unlocks exactly where the locked leg passes the vertical, since
    /// its moment is proportional to sin(theta). The next phase starts past such a
    /// crossing and would not see it either. So a change of sign of theta1 or omega1
    /// over the step that the recorded hits (`last`: ZERO then TURN, count and time of
    /// the last) do not account for is located on [last hit or t0, te] and recorded.
    fn crossings_at_the_stop(&mut self, step: &Step<'_>, te: f64, last: [Option<(usize, f64)>; 2]) {
        for (slot, f) in [(0, ZERO), (1, TURN)] {
            let (g0, ge) = (self.value(f, step.x0), self.value(f, &self.end));
            let changed = (g0 < 0.0 && ge >= 0.0) || (g0 > 0.0 && ge <= 0.0);
            let (count, from) = last[slot].unwrap_or((0, step.t0));
            if !changed || count % 2 == 1 {
                continue;
            }
            let mut y = std::mem::take(&mut self.y);
            step.state_at(from, &mut y);
            let ga = self.value(f, &y);
            if !((ga < 0.0 && ge >= 0.0) || (ga > 0.0 && ge <= 0.0)) {
                self.y = y;
                continue;
            }
            let n = if self.locked { 1 } else { self.rec.n };
            let value = move |y: &[f64]| match f {
                ZERO => y[0],
                _ => y[n],
            };
            let t = locate_crossing(
                |t: f64| {
                    step.state_at(t, &mut y);
                    value(&y)
                },
                from,
                ga,
                te,
                ge,
                self.time_tolerance,
            );
            let mut x = vec![0.0; step.dim()];
            step.state_at(t, &mut x);
            self.y = y;
            self.record(EventHit {
                event: f,
                t,
                x,
                direction: if ga > 0.0 {
                    Direction::Falling
                } else {
                    Direction::Rising
                },
                occurrence: 0,
                terminal: false,
            });
        }
    }

    fn record(&mut self, hit: EventHit) {
        let rec = &mut *self.rec;
        match hit.event {
            TURN => rec.turning_points.push(TurningPoint {
                t: hit.t,
                theta1: hit.x[0],
                theta2: if self.locked {
                    Some(hit.x[0])
                } else {
                    (rec.n >= 2).then(|| hit.x[1])
                },
            }),
            ZERO => rec.zero_crossings.push(hit.t),
            KNEE => {
                if !self.locked && rec.policy != KneePolicy::Lock {
                    rec.knee_crossings.push(KneeCrossing {
                        t_s: hit.t,
                        direction: match hit.direction {
                            Direction::Falling => KneeDirection::Hyperextending,
                            _ => KneeDirection::Flexing,
                        },
                    });
                }
                if hit.terminal {
                    self.terminal = Some(hit);
                }
            }
            _ => {}
        }
    }
}

impl<D: Dynamics + ?Sized> Observer for PhaseObserver<'_, '_, '_, D> {
    fn start(&mut self, t0: f64, x0: &[f64]) -> Result<(), IntegrationError> {
        self.detector.start(t0, x0)?;
        self.end.resize(x0.len(), 0.0);
        self.y.resize(x0.len(), 0.0);
        Ok(())
    }

    fn observe(&mut self, step: &Step<'_>) -> Control {
        let detected = self.detector.observe(step);
        let mut hits = self.detector.take_hits();
        let missed = self.missed_pairs(step, &hits);
        if !missed.is_empty() {
            hits.extend(missed);
            hits.sort_by(|a, b| a.t.total_cmp(&b.t));
        }
        // Record in time order up to the first terminal event, which ends the phase.
        let mut control = detected;
        let mut last_hit = [None; 2]; // ZERO, TURN: (count, time of the last) this step
        for hit in hits {
            let (t, terminal) = (hit.t, hit.terminal);
            if hit.event == ZERO || hit.event == TURN {
                let slot = &mut last_hit[if hit.event == ZERO { 0 } else { 1 }];
                *slot = Some((slot.map_or(0, |c: (usize, f64)| c.0) + 1, t));
            }
            self.record(hit);
            if terminal {
                control = Control::StopAt(t);
                break;
            }
        }
        let (t1, cut) = match control {
            Control::StopAt(te) if te < step.t1 => (te.max(step.t0), true),
            _ => (step.t1, false),
        };
        if cut {
            step.state_at(t1, &mut self.end);
        } else {
            self.end.copy_from_slice(step.x1);
        }
        if matches!(control, Control::StopAt(_)) {
            self.crossings_at_the_stop(step, t1, last_hit);
        }
        let locked = self.locked;
        let rec = &mut *self.rec;
        let mut sink_control = Control::Continue;
        if let Some(dt) = rec.dt {
            // The run's last step also takes a grid time that rounds just past t_end.
            let last = !cut && step.t1 >= rec.t_end;
            let slack = 1e-9 * dt + 4.0 * f64::EPSILON * t1.abs();
            loop {
                let tk = rec.next_sample as f64 * dt;
                if tk > t1 && !(last && tk <= t1 + slack) {
                    break;
                }
                rec.next_sample += 1;
                if tk >= t1 {
                    write_full(locked, &self.end, &mut rec.full);
                } else {
                    step.state_at(tk, &mut self.y);
                    write_full(locked, &self.y, &mut rec.full);
                }
                let full = std::mem::take(&mut rec.full);
                sink_control = rec.send(self.model, tk, &full);
                rec.full = full;
                if sink_control.is_stop() {
                    break;
                }
            }
        }
        write_full(locked, &self.end, &mut rec.full);
        let n = rec.n;
        let h = self.model.energy(&rec.full[..n], &rec.full[n..]);
        rec.energy.check(h);
        rec.progress.step(t1, rec.t_end);
        control.earliest(sink_control)
    }
}
