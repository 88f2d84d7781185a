//! Two legs of the model walking: left and right swing legs (each a [`Dynamics`] with
//! its own parameters) turned into the joint-angle signals and gait events that the
//! asymmetry measures of paper Section 7.2 take, so that model and measured gait go
//! through the same analysis ([`crate::analysis::asymmetry::analyse`]).
//!
//! # The model's gait cycle
//! Both legs start from the same initial state. The right leg swings half a left stride
//! later (healthy anti-phase gait). Under Section 7.2's assumption that "the angular
//! frequency omega is the same for both legs" ([`Timing::SameFrequency`], the default)
//! the right leg's motion is replayed on a clock scaled so that its mean swing takes as
//! long as the left's; the legs then differ in amplitude and waveform only (and in step
//! length, Section 7.2's measure). With [`Timing::OwnFrequency`] each leg keeps its own
//! period and the phase measures show the drift that a frequency mismatch causes.
//!
//! Gait events: Section 7.2.2 suggests the times of maximal thigh angle as the discrete
//! events of the model; they stand in for heel strikes here (the forward turning points
//! of the thigh, docs/conventions.md "Gait numbers").
//!
//! Signals: hip angle = theta1 (thigh flexion from the vertical, deg) and knee flexion =
//! theta1 - theta2 (deg), the sagittal conventions of measured gait (flexion positive).

use crate::analysis::asymmetry::{
    step_length_asymmetry, AsymmetryError, MeasuredGait, StepLengthAsymmetry,
};
use crate::gait::{merge_turning_points, GaitError, GaitOptions, GaitReport};
use crate::model::dynamics::Dynamics;
use crate::simulate::{simulate, SampledTrajectory, SimulateError, Simulation, SimulationOptions};
use serde::Serialize;

/// How the right leg's clock relates to the left's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Timing {
    /// Section 7.2: the same omega for both legs (right clock scaled to the left's T1/2).
    #[default]
    SameFrequency,
    /// Each leg swings at its own frequency.
    OwnFrequency,
}

/// Options of a two-leg run.
#[derive(Clone, Debug)]
pub struct BilateralOptions {
    /// Duration of the analysed walk (s), after the right leg's start.
    pub t_end: f64,
    /// Sampling interval of the signals (s); 0.01 s matches 100 Hz motion capture.
    pub sample_interval: f64,
    /// Clock of the right leg.
    pub timing: Timing,
    /// Integration (method, knee policy); its sampling is set here.
    pub simulation: SimulationOptions,
}

impl Default for BilateralOptions {
    fn default() -> Self {
        BilateralOptions {
            t_end: 20.0,
            sample_interval: 0.01,
            timing: Timing::SameFrequency,
            simulation: SimulationOptions::default(),
        }
    }
}

/// Why a two-leg run failed.
#[derive(Debug, thiserror::Error)]
pub enum BilateralError {
    /// A bad option.
    #[error("{field} = {} is out of range: {allowed}", crate::numeric::readable::Readable(*value))]
    InvalidOption {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// The simulation of one leg failed.
    #[error("the {side} leg's simulation failed: {source}")]
    Simulation {
        side: &'static str,
        #[source]
        source: SimulateError,
    },
    /// A leg's gait numbers could not be formed (too short a run, no swings).
    #[error("the {side} leg has no gait numbers: {source}")]
    Gait {
        side: &'static str,
        #[source]
        source: GaitError,
    },
    /// The step lengths are not positive.
    #[error(transparent)]
    Asymmetry(#[from] AsymmetryError),
}

/// The two legs' signals and step lengths.
#[derive(Clone, Debug)]
pub struct BilateralGait {
    /// Signals and events in the measured-gait form.
    pub gait: MeasuredGait,
    /// Each leg's gait numbers (its own clock).
    pub left: GaitReport,
    /// See `left`.
    pub right: GaitReport,
    /// Section 7.2's step lengths (L1 + L2) sin(2 theta1,max) and their asymmetry.
    pub step_lengths: StepLengthAsymmetry,
    /// Factor by which the right leg's clock was stretched (1 for own frequency).
    pub right_clock_scale: f64,
    /// Delay of the right leg's start (s): half a left stride, on the sample grid.
    pub right_delay_s: f64,
}

fn forward_extremes(run: &Simulation) -> Vec<f64> {
    merge_turning_points(&run.turning_points)
        .iter()
        .filter(|tp| tp.theta1 > 0.0)
        .map(|tp| tp.t)
        .collect()
}

fn gait_of<D: Dynamics + ?Sized>(
    leg: &D,
    x0: &[f64; 4],
    t_end: f64,
    options: &SimulationOptions,
    side: &'static str,
) -> Result<GaitReport, BilateralError> {
    let run = simulate(leg, x0, t_end, options)
        .map_err(|source| BilateralError::Simulation { side, source })?;
    run.gait_numbers(&GaitOptions::default())
        .map_err(|source| BilateralError::Gait { side, source })
}

/// Simulates both legs from `x0` = (theta1, theta2, omega1, omega2) and builds the
/// signals of the walk (see the module documentation): each leg on its own clock first
/// for its period and gait numbers, then both sampled on one grid, the right leg
/// delayed by half a left stride (and its clock stretched for `SameFrequency`).
pub fn bilateral_gait<L: Dynamics + ?Sized, R: Dynamics + ?Sized>(
    left: &L,
    right: &R,
    x0: &[f64; 4],
    options: &BilateralOptions,
) -> Result<BilateralGait, BilateralError> {
    check_options(options)?;
    let dt = options.sample_interval;
    let left_report = gait_of(left, x0, options.t_end, &options.simulation, "left")?;
    let right_report = gait_of(right, x0, options.t_end, &options.simulation, "right")?;
    let scale = match options.timing {
        Timing::SameFrequency => right_report.half_period_s / left_report.half_period_s,
        Timing::OwnFrequency => 1.0,
    };
    // Half a left stride (one swing) later, on the sample grid.
    let delay_steps = (left_report.half_period_s / dt).round() as usize;
    let delay = delay_steps as f64 * dt;
    let total = options.t_end + delay;
    let n = (total / dt).floor() as usize + 1;

    let left_run = sampled_run(left, x0, total, dt, options, "left")?;
    // The right leg sampled every dt * scale of its own time is on the left's grid.
    let right_run = sampled_run(
        right,
        x0,
        options.t_end * scale,
        dt * scale,
        options,
        "right",
    )?;
    let (Some(ls), Some(rs)) = (&left_run.samples, &right_run.samples) else {
        unreachable!("sampling was requested")
    };
    let mut gait = joint_signals(ls, rs, delay_steps, n);
    let m = gait.time_s.len();
    let (t_first, t_last) = (gait.time_s[0], gait.time_s[m - 1]);
    gait.left_heel_strikes_s = forward_extremes(&left_run)
        .into_iter()
        .filter(|t| *t >= t_first && *t <= t_last)
        .collect();
    gait.right_heel_strikes_s = forward_extremes(&right_run)
        .into_iter()
        .map(|t| delay + t / scale)
        .filter(|t| *t >= t_first && *t <= t_last)
        .collect();
    let step_lengths =
        step_length_asymmetry(left_report.step_length_m, right_report.step_length_m)?;
    Ok(BilateralGait {
        gait,
        left: left_report,
        right: right_report,
        step_lengths,
        right_clock_scale: scale,
        right_delay_s: delay,
    })
}

/// A finite sampling interval > 0 s and a run longer than ten of them.
fn check_options(options: &BilateralOptions) -> Result<(), BilateralError> {
    let dt = options.sample_interval;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(BilateralError::InvalidOption {
            field: "sample_interval",
            value: dt,
            allowed: "a finite interval > 0 s",
        });
    }
    if !(options.t_end.is_finite() && options.t_end > 10.0 * dt) {
        return Err(BilateralError::InvalidOption {
            field: "t_end",
            value: options.t_end,
            allowed: "a finite duration longer than ten sampling intervals",
        });
    }
    Ok(())
}

/// One leg's run to `t_end` (s) sampled every `dt` (s) of its own time.
fn sampled_run<D: Dynamics + ?Sized>(
    leg: &D,
    x0: &[f64; 4],
    t_end: f64,
    dt: f64,
    options: &BilateralOptions,
    side: &'static str,
) -> Result<Simulation, BilateralError> {
    simulate(leg, x0, t_end, &options.simulation.clone().sample_every(dt))
        .map_err(|source| BilateralError::Simulation { side, source })
}

/// Hip and knee flexion (deg) of both legs on the left's grid (`n` points), the right
/// leg's sample k next to the left's k + `delay_steps`; heel strikes left empty.
fn joint_signals(
    ls: &SampledTrajectory,
    rs: &SampledTrajectory,
    delay_steps: usize,
    n: usize,
) -> MeasuredGait {
    let m = (n - delay_steps)
        .min(rs.len())
        .min(ls.len().saturating_sub(delay_steps));
    let mut gait = MeasuredGait {
        time_s: Vec::with_capacity(m),
        left_hip_deg: Vec::with_capacity(m),
        left_knee_deg: Vec::with_capacity(m),
        right_hip_deg: Vec::with_capacity(m),
        right_knee_deg: Vec::with_capacity(m),
        left_heel_strikes_s: Vec::new(),
        right_heel_strikes_s: Vec::new(),
    };
    for k in 0..m {
        let j = k + delay_steps;
        gait.time_s.push(ls.t[j]);
        gait.left_hip_deg.push(ls.theta[0][j].to_degrees());
        gait.left_knee_deg
            .push((ls.theta[0][j] - ls.theta[1][j]).to_degrees());
        gait.right_hip_deg.push(rs.theta[0][k].to_degrees());
        gait.right_knee_deg
            .push((rs.theta[0][k] - rs.theta[1][k]).to_degrees());
    }
    gait
}
