//! The phase loop of a run: check the inputs, let the knee stop act at t = 0 if it must,
//! integrate phase after phase (free chain, locked leg) until t_end or the knee stop,
//! and build the [`Simulation`]. The same loop runs a passive chain ([`simulate`]) and
//! a chain with joint elements under inputs u(t) ([`simulate_driven`]).

use crate::integrate::{IntegrationError, Options, Stats, Termination};
use crate::model::driven::{Driven, InputSchedule, MAX_INPUTS};
use crate::model::dynamics::Dynamics;

use super::joints::relative_angle;
use super::phase::{run_phase, Phase, PhaseKind, Watch};
use super::recorder::Recorder;
use super::result::hyperextended_time;
use super::system::{Elements, Passive, RunModel, MAX_JOINTS};
use super::{
    JointReport, KneePolicy, ProgressHook, RunEnd, SampleSink, SampledTrajectory, SimulateError,
    Simulation, SimulationOptions, StopAction, UnlockEvent,
};

/// The most samples one run may write: 10^8 rows, some 10 GB of CSV.
pub const MAX_SAMPLES: f64 = 1e8;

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
    run_model(&Passive(model), x0, t_end, options, sink, progress)
}

/// Runs the chain with joint elements `model` under the inputs u(t) of `schedule` (N m,
/// one per [`Driven::inputs`]) from the state `x0` = (theta_1..theta_N in rad,
/// omega_1..omega_N in rad/s) at t = 0 to `t_end` (s), like [`simulate`]: the same
/// events, knee policies, sampling and energy check, the check now being the balance
/// H(t) - H(0) = sum of the joints' work (see docs/conventions.md "Joint elements").
/// Each joint's work is integrated with the motion; the samples carry each joint's
/// total torque and work so far, and [`Simulation::joints`] the work over the run.
/// `schedule` is evaluated on [0, t_end] only.
pub fn simulate_driven<D: Driven + ?Sized, U: InputSchedule>(
    model: &D,
    schedule: &U,
    x0: &[f64],
    t_end: f64,
    options: &SimulationOptions,
) -> Result<Simulation, SimulateError> {
    let elements = Elements { model, schedule };
    match options.sample_interval {
        Some(_) => {
            let names = elements.joint_names();
            let mut samples = SampledTrajectory::with_joints(model.dof(), &names);
            let mut run = run_model(&elements, x0, t_end, options, Some(&mut samples), None)?;
            run.samples = Some(samples);
            Ok(run)
        }
        None => run_model(&elements, x0, t_end, options, None, None),
    }
}

/// [`simulate_driven`] with the samples streamed to `sink` and progress reported to
/// `progress`, as [`simulate_with`] does for a passive chain.
pub fn simulate_driven_with<'a, D: Driven + ?Sized, U: InputSchedule>(
    model: &D,
    schedule: &U,
    x0: &[f64],
    t_end: f64,
    options: &SimulationOptions,
    sink: Option<&'a mut dyn SampleSink>,
    progress: Option<ProgressHook<'a>>,
) -> Result<Simulation, SimulateError> {
    let elements = Elements { model, schedule };
    run_model(&elements, x0, t_end, options, sink, progress)
}

/// The run of [`simulate_with`] and [`simulate_driven_with`].
fn run_model<'a, R: RunModel + ?Sized>(
    model: &R,
    x0: &[f64],
    t_end: f64,
    options: &SimulationOptions,
    sink: Option<&'a mut dyn SampleSink>,
    progress: Option<ProgressHook<'a>>,
) -> Result<Simulation, SimulateError> {
    check_inputs(model, x0, t_end, options, sink.is_some())?;
    let n = model.model().dof();
    let joints = model.work_components();
    let h0 = model.model().energy(&x0[..n], &x0[n..]);
    if !h0.is_finite() {
        return Err(SimulateError::NonFiniteEnergy { t: 0.0 });
    }
    let mut rec = Recorder::new(n, joints, t_end, h0, options, sink, progress);
    let mut phases = PhaseLoop::new(t_end, options);
    // The state (q, w) with the joints' work, zero at t = 0.
    let mut start = x0.to_vec();
    start.resize(2 * n + joints, 0.0);
    // Straight-kneed and about to hyperextend counts as hyperextended from t = 0.
    let entering_at_start = n >= 2 && model.entering_hyperextension(x0);
    let (end, final_state) = if options.stops.is_empty() {
        match phases.start(&mut rec, model, &start, entering_at_start)? {
            None => (RunEnd::KneeStop { t_s: 0.0 }, start),
            Some(first) => phases.run(&mut rec, model, first)?,
        }
    } else {
        match rec.start_chain(model, &start) {
            Err(end) => {
                if let Some((t, source)) = rec.sink_error.take() {
                    return Err(SimulateError::Sink { t, source });
                }
                (end, start)
            }
            Ok(first) => phases.run(&mut rec, model, first)?,
        }
    };
    // A knee stop that keeps theta2 <= theta1 acts instead of a hyperextension.
    let knee_stopped = options
        .stops
        .iter()
        .any(|s| s.joint == 1 && s.upper_rad <= 0.0);
    let hyperextended_at_start =
        entering_at_start && options.knee == KneePolicy::Ignore && !knee_stopped;
    Ok(finish(
        model,
        x0,
        options,
        rec,
        phases,
        end,
        final_state,
        hyperextended_at_start,
    ))
}

/// Refuses options, end times, initial states and knee policies the run cannot take.
fn check_inputs<R: RunModel + ?Sized>(
    model: &R,
    x0: &[f64],
    t_end: f64,
    options: &SimulationOptions,
    has_sink: bool,
) -> Result<(), SimulateError> {
    let n = model.model().dof();
    options.validate()?;
    if model.work_components() > MAX_JOINTS {
        return Err(SimulateError::TooManyJoints {
            dof: n,
            limit: MAX_JOINTS,
        });
    }
    if model.input_count() > MAX_INPUTS {
        return Err(SimulateError::TooManyInputs {
            inputs: model.input_count(),
            limit: MAX_INPUTS,
        });
    }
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
    if has_sink && options.sample_interval.is_none() {
        return Err(SimulateError::NoSampleInterval);
    }
    if let Some(dt) = options.sample_interval {
        // Rows at 0, dt, ..., floor(t_end / dt) dt: at most MAX_SAMPLES of them.
        if t_end / dt >= MAX_SAMPLES {
            return Err(SimulateError::InvalidOption {
                field: "sample_interval",
                value: dt,
                allowed: "at least t_end / 10^8 (at most 10^8 samples, some 10 GB of CSV)",
            });
        }
    }
    if !options.stops.is_empty() && n > 32 {
        return Err(SimulateError::InvalidStop {
            joint: 0,
            reason: format!("joint stops take chains of at most 32 segments, the model has {n}"),
        });
    }
    for s in &options.stops {
        if s.joint >= n {
            return Err(SimulateError::InvalidStop {
                joint: s.joint,
                reason: format!(
                    "the model has {n} joint(s), 0 (the hip) to {}",
                    n.saturating_sub(1)
                ),
            });
        }
        let phi = relative_angle(&x0[..n], s.joint);
        if !(s.lower_rad <= phi && phi <= s.upper_rad) {
            return Err(SimulateError::OutsideRange {
                joint: s.joint,
                phi,
                lower: s.lower_rad,
                upper: s.upper_rad,
            });
        }
    }
    if policy != KneePolicy::Ignore && x0[1] > x0[0] {
        return Err(SimulateError::HyperextendedStart {
            theta1: x0[0],
            theta2: x0[1],
            policy,
        });
    }
    Ok(())
}

/// The state of the phase loop: time reached, the integrator's work, phases run and
/// knee events so far.
struct PhaseLoop<'s> {
    t_end: f64,
    options: &'s SimulationOptions,
    t: f64,
    stats: Stats,
    phases: usize,
    knee_events: usize,
    /// The step size reached by the last phase (s), to restart with.
    next_step: Option<f64>,
}

impl<'s> PhaseLoop<'s> {
    fn new(t_end: f64, options: &'s SimulationOptions) -> Self {
        PhaseLoop {
            t_end,
            options,
            t: 0.0,
            stats: Stats::default(),
            phases: 0,
            knee_events: 0,
            next_step: None,
        }
    }

    /// The first phase, or `None` when the knee stop (`stop`) ends the run at t = 0: a knee
    /// straight at t = 0 and about to hyperextend (`entering`) stops the run or locks the
    /// leg at once under `stop` and `lock`.
    fn start<R: RunModel + ?Sized>(
        &mut self,
        rec: &mut Recorder<'_>,
        model: &R,
        x0: &[f64],
        entering: bool,
    ) -> Result<Option<Phase>, SimulateError> {
        match rec.policy {
            KneePolicy::Stop if entering => {
                rec.emit_point(model, 0.0, x0);
                if let Some((t, source)) = rec.sink_error.take() {
                    return Err(SimulateError::Sink { t, source });
                }
                Ok(None)
            }
            KneePolicy::Lock if entering => {
                self.knee_events += 1;
                Ok(Some(rec.lock(model, 0.0, x0)))
            }
            _ => Ok(Some(Phase::free(x0.to_vec()))),
        }
    }

    /// Integrates phase after phase from `phase` until t_end or the knee stop; returns
    /// how the run ended and its final state (q, w).
    fn run<R: RunModel + ?Sized>(
        &mut self,
        rec: &mut Recorder<'_>,
        model: &R,
        mut phase: Phase,
    ) -> Result<(RunEnd, Vec<f64>), SimulateError> {
        loop {
            if self.t >= self.t_end {
                // A knee event exactly at t_end: nothing is left to integrate.
                return Ok((RunEnd::Completed, phase.full_state()));
            }
            let iopts = self.step_options()?;
            let (outcome, terminal) =
                run_phase(rec, model, &phase, self.t, self.t_end, &iopts, self.options)?;
            if let Some((t, source)) = rec.sink_error.take() {
                return Err(SimulateError::Sink { t, source });
            }
            if let Some(t) = rec.non_finite_energy {
                return Err(SimulateError::NonFiniteEnergy { t });
            }
            let outcome = outcome?;
            self.stats += &outcome.stats;
            self.phases += 1;
            self.t = outcome.t;
            self.next_step = Some(outcome.next_step);
            let full = phase.kind.to_full(&outcome.x);
            let hit = match (outcome.termination, terminal) {
                (Termination::Stopped, Some(hit)) => hit,
                _ => return Ok((RunEnd::Completed, full)),
            };
            let t = self.t;
            phase = match (phase.kind, rec.policy) {
                (PhaseKind::Chain(locks), _) => match hit.watch {
                    Watch::Bound { joint, upper, .. } => {
                        let lock = rec.stops[joint].map(|s| s.action) == Some(StopAction::Lock);
                        if !lock {
                            return Ok((
                                RunEnd::JointStop {
                                    t_s: t,
                                    joint,
                                    upper,
                                },
                                full,
                            ));
                        }
                        rec.lock_joint(model, t, &full, locks, joint, upper)
                    }
                    Watch::Release { joint } => rec.release_joint(model, t, &full, locks, joint),
                    _ => return Ok((RunEnd::Completed, full)),
                },
                (PhaseKind::Locked, _) => {
                    unlock(rec, model, t, &hit.x);
                    Phase::free(full)
                }
                (PhaseKind::Free, KneePolicy::Stop) => {
                    return Ok((RunEnd::KneeStop { t_s: t }, full))
                }
                (PhaseKind::Free, _) => rec.lock(model, t, &full),
            };
            self.knee_events += 1;
            if self.knee_events > self.options.max_knee_events {
                return Err(SimulateError::TooManyKneeEvents {
                    limit: self.options.max_knee_events,
                    t,
                });
            }
        }
    }

    /// The integrator's options for the next phase: the steps left of the run's budget,
    /// and after a knee event the step size reached.
    fn step_options(&self) -> Result<Options, SimulateError> {
        let max_steps = self.options.integrator.max_steps;
        let used = self.stats.accepted_steps + self.stats.rejected_steps;
        let budget = (max_steps as u64).saturating_sub(used) as usize;
        if budget == 0 {
            return Err(IntegrationError::TooManySteps {
                t: self.t,
                max_steps,
            }
            .into());
        }
        let mut iopts = self.options.integrator.clone();
        iopts.max_steps = budget;
        if let Some(h) = self.next_step {
            // A restart after a knee event: go on with the step size reached.
            iopts.initial_step = Some(h);
        }
        Ok(iopts)
    }
}

/// The locked leg's stop would have to pull at `t` (s), locked state `y` = (theta, W,
/// work): the knee unlocks and the shank flexes again.
fn unlock<R: RunModel + ?Sized>(rec: &mut Recorder<'_>, model: &R, t: f64, y: &[f64]) {
    let (theta, omega) = (y[0], y[1]);
    let moment = model.knee_moment(t, theta, omega);
    rec.unlocks.push(UnlockEvent {
        t_s: t,
        theta_rad: theta,
        omega_rad_s: omega,
        knee_moment_n_m: moment,
        immediate: false,
    });
}

/// The result of a run that ended as `end` in `final_state`.
#[allow(clippy::too_many_arguments)]
fn finish<R: RunModel + ?Sized>(
    model: &R,
    x0: &[f64],
    options: &SimulationOptions,
    mut rec: Recorder<'_>,
    phases: PhaseLoop<'_>,
    end: RunEnd,
    mut final_state: Vec<f64>,
    hyperextended_at_start: bool,
) -> Simulation {
    let model_names = model.joint_names();
    let model = model.model();
    let n = model.dof();
    // The full state's tail is the joints' work.
    let work = final_state.split_off(2 * n);
    let joints = (!model_names.is_empty()).then_some(JointReport {
        names: model_names,
        work_j: work,
    });
    let t_end = rec.t_end;
    let t_reached = match end {
        RunEnd::KneeStop { t_s } | RunEnd::JointStop { t_s, .. } => t_s,
        RunEnd::Completed => t_end,
    };
    rec.progress.finish(t_reached, t_end);
    let hyperextended_time =
        hyperextended_time(hyperextended_at_start, &rec.knee_crossings, t_reached);
    let v_min = model.potential_energy(&vec![0.0; n]);
    let final_energy = model.energy(&final_state[..n], &final_state[n..]);
    let mut lengths = vec![0.0; n];
    model.segment_lengths(&mut lengths);
    Simulation {
        method: options.method,
        knee: options.knee,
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
        joint_locks: rec.joint_locks,
        joint_unlocks: rec.joint_unlocks,
        energy: rec.energy.report(v_min, final_energy),
        joints,
        stats: phases.stats,
        phases: phases.phases,
        samples: None,
    }
}
