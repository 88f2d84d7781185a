//! The inverse problem: the initial state of the swing that produces a target step
//! length and cadence under the model (docs/conventions.md "Fitting"), or the plain statement
//! that the passive leg cannot, with the closest gait it reaches and what stops it.
//!
//! Unknowns: x0 = (theta1..thetaN, omega1..omegaN) (rad, rad/s) of a chain of N = 1 to
//! 6 segments ([`fit_chain`]; [`fit_gait`] is the paper's two-segment leg), any subset
//! free.
//! Residuals: the relative errors of the step length and the cadence, both computed as
//! `limb gait --swings N` computes them (the mean over the first N complete swings,
//! [`crate::gait`]), with exact gradients from the variational equations and the
//! implicit-function theorem at the events ([`gait_sensitivities`]). Each
//! iteration is one convex QP solved by Clarabel ([`solve`]) within the
//! bounds and the knee row. Several starts (a deterministic spread over the box plus the
//! user's start) run in parallel; the best result is kept.
//!
//! Default bounds follow Table 2 of the paper: hip angle theta1 in [-20, 30] deg, knee
//! flexion theta1 - theta2 in [0, 70] deg (never hyperextended at the start), angular
//! velocities within +-5 rad/s; theta2's own box [-90, 30] deg is the one those imply.
//! On a longer chain ([`ChainFitBounds::table2`]) the knee row and theta2's box belong to
//! the joint named `knee`; any other segment's angle is within +-90 deg of the vertical,
//! and joint ranges of the relative angles theta_j - theta_(j-1) add rows.

use crate::data::units;
use crate::gait::sensitivity::{
    chain_gait_sensitivities, GaitDefinitions, SensitivityError, SensitivitySettings,
};
use crate::gait::{GaitOptions, GaitReport};
use crate::model::dynamics::Dynamics;
use crate::numeric::qp::{ActiveSet, Constraints, QpError, Side};
use crate::numeric::trust_region::{
    residuals_fn, solve, Solution, StopReason, TrustRegionError, TrustRegionOptions,
};
use crate::simulate::{simulate, KneePolicy, SimulationOptions};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Names of the unknowns of the two-segment leg, in order.
pub const UNKNOWNS: [&str; 4] = ["theta1", "theta2", "omega1", "omega2"];

/// The longest chain a fit takes (segments).
pub const MAX_SEGMENTS: usize = 6;

/// Names of the unknowns of a chain of `dof` segments, in order: theta1..thetaN, then
/// omega1..omegaN.
pub fn unknown_names(dof: usize) -> Vec<String> {
    (1..=dof)
        .map(|i| format!("theta{i}"))
        .chain((1..=dof).map(|i| format!("omega{i}")))
        .collect()
}

/// The most starts of one fit: 10^4, each at most a few hundred integrations.
pub const MAX_STARTS: usize = 10_000;

/// The gait to reach.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GaitTarget {
    /// Step length (m), > 0, under the chosen step definition.
    pub step_length_m: f64,
    /// Cadence (steps/min), > 0.
    pub cadence_steps_per_min: f64,
}

/// A closed interval [lower, upper] (unit of its quantity).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Lower end.
    pub lower: f64,
    /// Upper end.
    pub upper: f64,
}

/// Bounds of the unknowns (rad, rad/s) and of the knee flexion theta1 - theta2 (rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FitBounds {
    /// theta1, theta2, omega1, omega2.
    pub unknowns: [Interval; 4],
    /// Knee flexion theta1 - theta2.
    pub knee: Interval,
}

impl Default for FitBounds {
    /// Table 2 of the paper (see the module documentation).
    fn default() -> Self {
        let deg = |d: f64| d.to_radians();
        FitBounds {
            unknowns: [
                Interval {
                    lower: deg(-20.0),
                    upper: deg(30.0),
                },
                Interval {
                    lower: deg(-90.0),
                    upper: deg(30.0),
                },
                Interval {
                    lower: -5.0,
                    upper: 5.0,
                },
                Interval {
                    lower: -5.0,
                    upper: 5.0,
                },
            ],
            knee: Interval {
                lower: 0.0,
                upper: deg(70.0),
            },
        }
    }
}

/// The sense of a row on a joint's angle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointSense {
    /// The relative angle theta_j - theta_(j-1) (docs/conventions.md "Joint elements").
    Relative,
    /// The flexion theta_(j-1) - theta_j, the knee's sense in the paper's Table 2.
    Flexion,
}

/// A row `lower <= angle of joint j <= upper` (rad) of a chain's fit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointRow {
    /// The name the bound diagnosis gives the row (the model's joint name).
    pub name: String,
    /// The joint, 1..N-1 (joint j acts between segments j - 1 and j, 0-based).
    pub joint: usize,
    /// Relative angle or flexion.
    pub sense: JointSense,
    /// The allowed range (rad).
    pub range: Interval,
}

impl JointRow {
    /// The row's coefficients on x = (theta, omega) of a chain of `dof` segments.
    fn coefficients(&self, dof: usize) -> Vec<f64> {
        let mut c = vec![0.0; 2 * dof];
        let s = match self.sense {
            JointSense::Relative => -1.0,
            JointSense::Flexion => 1.0,
        };
        c[self.joint - 1] = s;
        c[self.joint] = -s;
        c
    }

    /// Moves the distal angle of the row (or, if that is held, the proximal one) so
    /// that the row is within its range.
    fn pull_in(&self, x: &mut [f64], free: &[bool]) {
        let (p, d) = (self.joint - 1, self.joint);
        let clamp = |v: f64| v.clamp(self.range.lower, self.range.upper);
        match self.sense {
            JointSense::Flexion => {
                let flexion = clamp(x[p] - x[d]);
                if free[d] {
                    x[d] = x[p] - flexion;
                } else if free[p] {
                    x[p] = x[d] + flexion;
                }
            }
            JointSense::Relative => {
                let relative = clamp(x[d] - x[p]);
                if free[d] {
                    x[d] = x[p] + relative;
                } else if free[p] {
                    x[p] = x[d] - relative;
                }
            }
        }
    }
}

/// Bounds of the unknowns of a chain of N segments (rad, rad/s), theta1..thetaN then
/// omega1..omegaN, and rows on its joints' angles (rad).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChainFitBounds {
    /// One interval per unknown, in the order of [`unknown_names`].
    pub unknowns: Vec<Interval>,
    /// Rows on joint angles, each pulled into its range in this order by the spread.
    pub rows: Vec<JointRow>,
}

/// Halton bases of the spread: the first twelve primes, one per unknown of a chain of
/// up to six segments.
const HALTON_BASES: [usize; 2 * MAX_SEGMENTS] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37];

impl ChainFitBounds {
    /// The defaults after the paper's Table 2 for a chain of `dof` segments whose joint
    /// `knee` (1..N-1), if any, is the knee: theta1 in [-20, 30] deg, the knee's flexion
    /// theta_(k-1) - theta_k in [0, 70] deg with theta_k in [-90, 30] deg when the knee
    /// is joint 1 (the box those imply, as on the paper's leg), every other angle within
    /// +-90 deg of the vertical, every rate within +-5 rad/s. On the two-segment leg
    /// with its knee at joint 1 these are [`FitBounds::default`].
    pub fn table2(dof: usize, knee: Option<usize>) -> Self {
        let table = FitBounds::default();
        let quarter = Interval {
            lower: -std::f64::consts::FRAC_PI_2,
            upper: std::f64::consts::FRAC_PI_2,
        };
        let mut unknowns = Vec::with_capacity(2 * dof);
        for i in 0..dof {
            unknowns.push(match i {
                0 => table.unknowns[0],
                1 if knee == Some(1) => table.unknowns[1],
                _ => quarter,
            });
        }
        unknowns.extend((0..dof).map(|_| table.unknowns[2]));
        let rows = knee
            .filter(|k| (1..dof).contains(k))
            .map(|k| JointRow {
                name: "knee".to_string(),
                joint: k,
                sense: JointSense::Flexion,
                range: table.knee,
            })
            .into_iter()
            .collect();
        ChainFitBounds { unknowns, rows }
    }

    /// Segments of the chain these bounds are for.
    pub fn dof(&self) -> usize {
        self.unknowns.len() / 2
    }

    /// Sets (or adds) the row named `row.name`.
    pub fn set_row(&mut self, row: JointRow) {
        match self.rows.iter_mut().find(|r| r.name == row.name) {
            Some(r) => *r = row,
            None => self.rows.push(row),
        }
    }

    fn constraints(&self) -> Constraints {
        let dof = self.dof();
        self.rows.iter().fold(
            Constraints::boxed(
                self.unknowns.iter().map(|i| i.lower).collect(),
                self.unknowns.iter().map(|i| i.upper).collect(),
            ),
            |c, r| {
                c.with_row(
                    r.name.clone(),
                    r.coefficients(dof),
                    r.range.lower,
                    r.range.upper,
                )
            },
        )
    }

    /// A deterministic spread of `k` points over the box (Halton sequence in the first
    /// 2N primes on the free unknowns, the fixed ones from `start`), each with every
    /// row pulled into its range ([`FitBounds::spread`] on the two-segment leg).
    pub fn spread(&self, start: &[f64], free: &[bool], k: usize) -> Vec<Vec<f64>> {
        let halton = |mut i: usize, base: usize| {
            let (mut f, mut r) = (1.0, 0.0);
            while i > 0 {
                f /= base as f64;
                r += f * (i % base) as f64;
                i /= base;
            }
            r
        };
        (1..=k)
            .map(|i| {
                let mut x = start.to_vec();
                for (j, b) in HALTON_BASES.iter().enumerate().take(x.len()) {
                    if free[j] {
                        let u = 0.1 + 0.8 * halton(i, *b);
                        x[j] = self.unknowns[j].lower
                            + u * (self.unknowns[j].upper - self.unknowns[j].lower);
                    }
                }
                for row in &self.rows {
                    row.pull_in(&mut x, free);
                }
                x
            })
            .collect()
    }
}

impl From<&FitBounds> for ChainFitBounds {
    /// The two-segment leg's bounds: the knee row is the flexion of joint 1.
    fn from(b: &FitBounds) -> Self {
        ChainFitBounds {
            unknowns: b.unknowns.to_vec(),
            rows: vec![JointRow {
                name: "knee".to_string(),
                joint: 1,
                sense: JointSense::Flexion,
                range: b.knee,
            }],
        }
    }
}

/// How to fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// Swings averaged (first N complete swings after t = 0), >= 1.
    pub swings: usize,
    /// Definitions of T1/2 and of the step length.
    pub definitions: GaitDefinitions,
    /// Which unknowns move; the others keep the start's values.
    pub free: [bool; 4],
    /// Reached when both |relative residuals| <= tolerance.
    pub tolerance: f64,
    /// Starts: 1 uses the user's start only; more adds a deterministic spread.
    pub starts: usize,
    /// Iteration limit per start.
    pub max_iterations: usize,
    /// Knee policy of the motion (as `limb simulate --knee`). `Ignore` (the paper's
    /// free double pendulum) has exact gradients; `Stop` and `Lock` are fitted with
    /// central-difference gradients of the simulated gait numbers.
    pub knee: KneePolicy,
    /// Warn when the swing durations spread by more than this fraction of T1/2.
    pub spread_warning: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            swings: 4,
            definitions: GaitDefinitions::default(),
            free: [true; 4],
            tolerance: 1e-6,
            starts: 1,
            max_iterations: 60,
            knee: KneePolicy::Ignore,
            spread_warning: 0.10,
        }
    }
}

/// How to fit a chain of N segments: [`FitOptions`] with one free flag per unknown and
/// the step point.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainFitOptions {
    /// Swings averaged (first N complete swings after t = 0), >= 1.
    pub swings: usize,
    /// Definitions of T1/2 and of the step length.
    pub definitions: GaitDefinitions,
    /// The step point: the leg of a step is the first `leg_segments` segments (1..N);
    /// `None` for the whole chain (the distal end of the last segment).
    pub leg_segments: Option<usize>,
    /// Which unknowns move, in the order of [`unknown_names`]; the others keep the
    /// start's values.
    pub free: Vec<bool>,
    /// Reached when both |relative residuals| <= tolerance.
    pub tolerance: f64,
    /// Starts: 1 uses the user's start only; more adds a deterministic spread.
    pub starts: usize,
    /// Iteration limit per start.
    pub max_iterations: usize,
    /// Knee policy of the motion, as in [`FitOptions::knee`]; `Stop` and `Lock` only on
    /// a chain of two segments.
    pub knee: KneePolicy,
    /// Warn when the swing durations spread by more than this fraction of T1/2.
    pub spread_warning: f64,
}

impl ChainFitOptions {
    /// The defaults of [`FitOptions`] on a chain of `dof` segments, every unknown free,
    /// the step point at the distal end.
    pub fn for_chain(dof: usize) -> Self {
        FitOptions::default().to_chain(dof)
    }
}

impl FitOptions {
    /// These options on a chain of `dof` segments: the four free flags of the
    /// two-segment leg when `dof` is 2, else every unknown free; the step point at the
    /// distal end.
    pub fn to_chain(&self, dof: usize) -> ChainFitOptions {
        ChainFitOptions {
            swings: self.swings,
            definitions: self.definitions,
            leg_segments: None,
            free: if dof == 2 {
                self.free.to_vec()
            } else {
                vec![true; 2 * dof]
            },
            tolerance: self.tolerance,
            starts: self.starts,
            max_iterations: self.max_iterations,
            knee: self.knee,
            spread_warning: self.spread_warning,
        }
    }
}

/// Why a fit could not run.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// A bad target, bound or option: names the field and the allowed range.
    #[error("{field} = {} is out of range: {allowed}", crate::numeric::readable::Readable(*value))]
    InvalidInput {
        field: String,
        value: f64,
        allowed: String,
    },
    /// No start could even be evaluated.
    #[error("no start point could be evaluated: {0}")]
    NoStart(String),
    /// The QP solver failed.
    #[error("the QP solver failed at iteration {iteration}: {error}")]
    Qp { iteration: usize, error: QpError },
}

/// Reached or not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FitStatus {
    /// Both residuals within the tolerance.
    Reached,
    /// The passive leg does not reach the target within the bounds.
    Unreachable,
}

/// A bound or row that holds the fit back.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Blocking {
    /// `theta1`, ..., or `knee` (the flexion theta1 - theta2).
    pub name: String,
    /// `lower` or `upper`.
    pub side: &'static str,
    /// The bound (rad or rad/s).
    pub value: f64,
    /// Rate of decrease of the cost if the bound were relaxed (>= 0).
    pub multiplier: f64,
}

/// The result of a fit; `S` is the initial state's type: `[f64; 4]` for the
/// two-segment leg ([`fit_gait`]), `Vec<f64>` of 2N values for a chain ([`fit_chain`]).
#[derive(Clone, Debug, Serialize)]
pub struct FitOutcome<S = [f64; 4]> {
    /// Reached or unreachable.
    pub status: FitStatus,
    /// The fitted (or closest) initial state (rad, rad/s): theta1..thetaN, omega1..omegaN.
    pub initial_state: S,
    /// The gait numbers it produces (as `limb gait --swings N`).
    pub achieved: GaitReport,
    /// (achieved - target)/target for the step length and the cadence.
    pub residual_step_length: f64,
    /// See `residual_step_length`.
    pub residual_cadence: f64,
    /// Why the best start's solver stopped.
    pub termination: StopReason,
    /// Iterations of the best start.
    pub iterations: usize,
    /// Iterations summed over all starts.
    pub total_iterations: usize,
    /// Trajectory integrations over all starts: one per residual evaluation with the
    /// free knee (state and sensitivities together), 4N + 1 with a knee stop or lock
    /// (the point and its central differences); the final check runs not counted.
    pub integrations: usize,
    /// Starts run.
    pub starts: usize,
    /// Starts that reached the target.
    pub starts_reached: usize,
    /// Wall time of the whole fit (ms).
    pub solve_ms: f64,
    /// What blocks the fit when it is unreachable.
    pub blocking: Vec<Blocking>,
    /// Fraction of the check run (N swings' time) with the second segment ahead of the
    /// first, theta2 > theta1 (the knee hyperextended on a leg); NaN on one segment.
    pub hyperextension_fraction: f64,
    /// Warnings, e.g. a large spread of swing durations.
    pub warnings: Vec<String>,
}

impl<S> FitOutcome<S> {
    /// The same outcome with the initial state mapped by `f`.
    fn map_state<T>(self, f: impl FnOnce(S) -> T) -> FitOutcome<T> {
        FitOutcome {
            status: self.status,
            initial_state: f(self.initial_state),
            achieved: self.achieved,
            residual_step_length: self.residual_step_length,
            residual_cadence: self.residual_cadence,
            termination: self.termination,
            iterations: self.iterations,
            total_iterations: self.total_iterations,
            integrations: self.integrations,
            starts: self.starts,
            starts_reached: self.starts_reached,
            solve_ms: self.solve_ms,
            blocking: self.blocking,
            hyperextension_fraction: self.hyperextension_fraction,
            warnings: self.warnings,
        }
    }
}

fn check_interval(name: &str, i: &Interval) -> Result<(), FitError> {
    if !(i.lower.is_finite() && i.upper.is_finite() && i.lower < i.upper) {
        return Err(FitError::InvalidInput {
            field: format!("bound {name}"),
            value: i.lower,
            allowed: format!(
                "a finite, non-empty interval lower < upper (got {} .. {})",
                i.lower, i.upper
            ),
        });
    }
    Ok(())
}

impl FitBounds {
    /// A deterministic spread of `k` feasible points over the box (Halton sequence in
    /// bases 2, 3, 5, 7 on the free unknowns, the fixed ones from `start`), each with
    /// the knee flexion pulled into its range ([`ChainFitBounds::spread`]).
    pub fn spread(&self, start: &[f64; 4], free: &[bool; 4], k: usize) -> Vec<[f64; 4]> {
        ChainFitBounds::from(self)
            .spread(start, free, k)
            .into_iter()
            .map(|x| [x[0], x[1], x[2], x[3]])
            .collect()
    }
}

/// Why a residual evaluation gave no value.
#[derive(Debug)]
enum Evaluate {
    /// The gait numbers or their gradients could not be computed.
    Failed(GaitFailure),
    /// An earlier start reached the target; this one stops.
    Cancelled,
}

impl std::fmt::Display for Evaluate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Evaluate::Failed(e) => write!(f, "{e}"),
            Evaluate::Cancelled => f.write_str("cancelled: an earlier start reached the target"),
        }
    }
}

struct Evaluation {
    residuals: DVector<f64>,
    jacobian: DMatrix<f64>,
}

/// Why the gait numbers of a trial state could not be formed.
#[derive(Debug)]
enum GaitFailure {
    /// From the variational equations (free knee).
    Sensitivity(SensitivityError),
    /// From a simulation with a knee stop or lock.
    Simulation(String),
}

impl std::fmt::Display for GaitFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GaitFailure::Sensitivity(e) => write!(f, "{e}"),
            GaitFailure::Simulation(e) => f.write_str(e),
        }
    }
}

/// The gait of the first N swings from x under a knee stop or lock, by the same code as
/// `limb gait --knee ... --swings N` (a run of `t_max` seconds; two segments).
fn simulated_gait<D: Dynamics>(
    model: &D,
    x: &[f64],
    options: &ChainFitOptions,
    t_max: f64,
) -> Result<(GaitReport, f64), GaitFailure> {
    let run = simulate(
        model,
        x,
        t_max,
        &SimulationOptions::default().with_knee(options.knee),
    )
    .map_err(|e| GaitFailure::Simulation(e.to_string()))?;
    let report = run
        .gait_numbers(&gait_options_of(&options.definitions, options.swings))
        .map_err(|e| GaitFailure::Simulation(e.to_string()))?;
    Ok((report, run.hyperextension_fraction))
}

fn residuals_of(step_length_m: f64, cadence_steps_per_min: f64, target: &GaitTarget) -> [f64; 2] {
    [
        (step_length_m - target.step_length_m) / target.step_length_m,
        (cadence_steps_per_min - target.cadence_steps_per_min) / target.cadence_steps_per_min,
    ]
}

/// Residuals and Jacobian at x. With the free knee the Jacobian is exact (variational
/// equations and event-time sensitivities); with a knee stop or lock the motion has
/// impacts that the variational equations do not cross, and the Jacobian comes from
/// central differences of the simulated gait numbers (step 1e-6 of each unknown's
/// scale; the integrator's 1e-10 tolerance keeps their error near 1e-4 relative, ample
/// for Gauss-Newton steps, while the residuals themselves are exact).
fn evaluate<D: Dynamics>(
    model: &D,
    x: &[f64],
    target: &GaitTarget,
    options: &ChainFitOptions,
    settings: &SensitivitySettings,
    integrations: &AtomicUsize,
) -> Result<Evaluation, GaitFailure> {
    if options.knee == KneePolicy::Ignore {
        evaluate_exact(model, x, target, options, settings, integrations)
    } else {
        evaluate_by_differences(model, x, target, options, settings, integrations)
    }
}

/// Residuals and exact Jacobian at x with the free knee, from the sensitivities.
fn evaluate_exact<D: Dynamics>(
    model: &D,
    x: &[f64],
    target: &GaitTarget,
    options: &ChainFitOptions,
    settings: &SensitivitySettings,
    integrations: &AtomicUsize,
) -> Result<Evaluation, GaitFailure> {
    integrations.fetch_add(1, Ordering::Relaxed);
    let s = chain_gait_sensitivities(
        model,
        x,
        options.swings,
        &options.definitions,
        options.leg_segments,
        settings,
    )
    .map_err(GaitFailure::Sensitivity)?;
    let cadence_target = target.cadence_steps_per_min / units::S_PER_MIN;
    let r = DVector::from_vec(vec![
        (s.step_length_m.value - target.step_length_m) / target.step_length_m,
        (s.cadence_steps_per_s.value - cadence_target) / cadence_target,
    ]);
    let n = x.len();
    let mut j = DMatrix::zeros(2, n);
    for k in 0..n {
        j[(0, k)] = s.step_length_m.gradient[k] / target.step_length_m;
        j[(1, k)] = s.cadence_steps_per_s.gradient[k] / cadence_target;
    }
    Ok(Evaluation {
        residuals: r,
        jacobian: j,
    })
}

/// Residuals at x under a knee stop or lock, with the Jacobian by central differences
/// of the simulated gait numbers (see [`evaluate`]).
fn evaluate_by_differences<D: Dynamics>(
    model: &D,
    x: &[f64],
    target: &GaitTarget,
    options: &ChainFitOptions,
    settings: &SensitivitySettings,
    integrations: &AtomicUsize,
) -> Result<Evaluation, GaitFailure> {
    let gait = |x: &[f64]| {
        integrations.fetch_add(1, Ordering::Relaxed);
        simulated_gait(model, x, options, settings.t_max)
    };
    let (g, _) = gait(x)?;
    let r = residuals_of(g.step_length_m, g.cadence_steps_per_min, target);
    let n = x.len();
    let mut j = DMatrix::zeros(2, n);
    for k in 0..n {
        let h = 1e-6 * x[k].abs().max(1.0);
        let mut xp = x.to_vec();
        let mut xm = x.to_vec();
        xp[k] += h;
        xm[k] -= h;
        let (gp, _) = gait(&xp)?;
        let (gm, _) = gait(&xm)?;
        let (rp, rm) = (
            residuals_of(gp.step_length_m, gp.cadence_steps_per_min, target),
            residuals_of(gm.step_length_m, gm.cadence_steps_per_min, target),
        );
        j[(0, k)] = (rp[0] - rm[0]) / (2.0 * h);
        j[(1, k)] = (rp[1] - rm[1]) / (2.0 * h);
    }
    Ok(Evaluation {
        residuals: DVector::from_vec(r.to_vec()),
        jacobian: j,
    })
}

/// Fits the initial state of `model` (two segments) to `target` from `start`: checks
/// the inputs, runs the starts in parallel, keeps the best, and reports the gait of the
/// fitted state by the same code as `limb gait --swings N`. [`fit_chain`] on the
/// two-segment leg, with its knee row at joint 1.
pub fn fit_gait<D: Dynamics + Sync>(
    model: &D,
    target: &GaitTarget,
    start: &[f64; 4],
    bounds: &FitBounds,
    options: &FitOptions,
) -> Result<FitOutcome, FitError> {
    fit_gait_with_progress(model, target, start, bounds, options, |_, _| {})
}

/// [`fit_gait`], calling `progress(finished, total)` (from worker threads) each time a
/// start ends, cancelled ones included, for a progress display; the result does not
/// depend on it.
pub fn fit_gait_with_progress<D, P>(
    model: &D,
    target: &GaitTarget,
    start: &[f64; 4],
    bounds: &FitBounds,
    options: &FitOptions,
    progress: P,
) -> Result<FitOutcome, FitError>
where
    D: Dynamics + Sync,
    P: Fn(usize, usize) + Sync,
{
    let outcome = fit_chain_with_progress(
        model,
        target,
        start,
        &ChainFitBounds::from(bounds),
        &options.to_chain(2),
        progress,
    )?;
    Ok(outcome.map_state(|x| [x[0], x[1], x[2], x[3]]))
}

/// Fits the initial state x0 = (theta1..thetaN, omega1..omegaN) of `model`, a chain of
/// N = 1 to 6 segments, to `target` from `start`, within `bounds`, the step length
/// measured at the step point of `options.leg_segments` (issue 22): checks the inputs,
/// runs the starts in parallel, keeps the best, and reports the gait of the fitted
/// state.
pub fn fit_chain<D: Dynamics + Sync>(
    model: &D,
    target: &GaitTarget,
    start: &[f64],
    bounds: &ChainFitBounds,
    options: &ChainFitOptions,
) -> Result<FitOutcome<Vec<f64>>, FitError> {
    fit_chain_with_progress(model, target, start, bounds, options, |_, _| {})
}

/// [`fit_chain`], calling `progress(finished, total)` (from worker threads) each time a
/// start ends, as [`fit_gait_with_progress`] does.
pub fn fit_chain_with_progress<D, P>(
    model: &D,
    target: &GaitTarget,
    start: &[f64],
    bounds: &ChainFitBounds,
    options: &ChainFitOptions,
    progress: P,
) -> Result<FitOutcome<Vec<f64>>, FitError>
where
    D: Dynamics + Sync,
    P: Fn(usize, usize) + Sync,
{
    check_chain(model.dof(), start, bounds, options)?;
    check_inputs(target, start, bounds, options)?;
    let started = std::time::Instant::now();
    let settings = SensitivitySettings::default();
    let mut starts = vec![start.to_vec()];
    starts.extend(bounds.spread(start, &options.free, options.starts - 1));
    let integrations = AtomicUsize::new(0);
    let runs = run_starts(
        model,
        target,
        &starts,
        bounds,
        options,
        &settings,
        &integrations,
        &progress,
    );
    let integrations = integrations.into_inner();
    let best = pick_best(runs, options.tolerance)?;
    let sol = &best.solution;
    let x = sol.x.clone();
    let status = if best.reached {
        FitStatus::Reached
    } else {
        FitStatus::Unreachable
    };
    let (achieved, hyperextension_fraction) = check_gait(model, &x, options, &settings)?;
    let warnings = spread_warnings(&achieved, options);
    let blocking = match (&status, &sol.active) {
        (FitStatus::Unreachable, Some(Ok(active))) => describe_active(active, bounds.dof()),
        _ => Vec::new(),
    };
    let cadence_target = target.cadence_steps_per_min;
    Ok(FitOutcome {
        status,
        initial_state: x,
        residual_step_length: (achieved.step_length_m - target.step_length_m)
            / target.step_length_m,
        residual_cadence: (achieved.cadence_steps_per_min - cadence_target) / cadence_target,
        achieved,
        termination: sol.termination,
        iterations: sol.iterations,
        total_iterations: best.total_iterations,
        integrations,
        starts: starts.len(),
        starts_reached: best.starts_reached,
        solve_ms: started.elapsed().as_secs_f64() * 1e3,
        blocking,
        hyperextension_fraction,
        warnings,
    })
}

/// Refuses a chain, start, bounds or options whose sizes do not agree with the model's
/// `dof` segments, a step point off the chain, and a knee stop or lock off the
/// two-segment leg.
fn check_chain(
    dof: usize,
    start: &[f64],
    bounds: &ChainFitBounds,
    options: &ChainFitOptions,
) -> Result<(), FitError> {
    let bad = |field: &str, value: f64, allowed: String| {
        Err(FitError::InvalidInput {
            field: field.into(),
            value,
            allowed,
        })
    };
    if !(1..=MAX_SEGMENTS).contains(&dof) {
        return bad(
            "segments",
            dof as f64,
            format!("a chain of 1 to {MAX_SEGMENTS} segments"),
        );
    }
    for (field, len) in [
        ("start", start.len()),
        ("bounds", bounds.unknowns.len()),
        ("free", options.free.len()),
    ] {
        if len != 2 * dof {
            return bad(
                field,
                len as f64,
                format!(
                    "{} values, theta1..theta{dof} then omega1..omega{dof}, for the model's {dof} segments",
                    2 * dof
                ),
            );
        }
    }
    for row in &bounds.rows {
        if !(1..dof).contains(&row.joint) {
            return bad(
                &format!("bound {}", row.name),
                row.joint as f64,
                format!("a joint between two segments, 1 to {}", dof - 1),
            );
        }
    }
    if let Some(k) = options.leg_segments {
        if !(1..=dof).contains(&k) {
            return bad(
                "step point",
                k as f64,
                format!("the leg of a step ends 1 to {dof} segments down the chain"),
            );
        }
    }
    if options.knee != KneePolicy::Ignore && dof != 2 {
        return bad(
            "knee policy",
            dof as f64,
            "a knee stop or lock in a fit needs the two-segment leg; on a chain of another length the knee is free (`ignore`)".to_string(),
        );
    }
    Ok(())
}

/// Refuses targets, options, bounds and fixed unknowns the fit cannot take.
fn check_inputs(
    target: &GaitTarget,
    start: &[f64],
    bounds: &ChainFitBounds,
    options: &ChainFitOptions,
) -> Result<(), FitError> {
    let bad = |field: &str, value: f64, allowed: &str| {
        Err(FitError::InvalidInput {
            field: field.into(),
            value,
            allowed: allowed.into(),
        })
    };
    if !(target.step_length_m.is_finite() && target.step_length_m > 0.0) {
        return bad("step length (m)", target.step_length_m, "a positive length");
    }
    if !(target.cadence_steps_per_min.is_finite() && target.cadence_steps_per_min > 0.0) {
        return bad(
            "cadence (steps/min)",
            target.cadence_steps_per_min,
            "a positive rate",
        );
    }
    if options.swings == 0 {
        return bad("swings", 0.0, "at least 1");
    }
    if options.starts == 0 || options.starts > MAX_STARTS {
        return bad("starts", options.starts as f64, "1 to 10000");
    }
    if !(options.tolerance.is_finite() && options.tolerance > 0.0 && options.tolerance < 0.1) {
        return bad(
            "tol",
            options.tolerance,
            "a relative residual in (0, 0.1): a looser one would call a gait over 10 % off its target reached",
        );
    }
    let names = unknown_names(bounds.dof());
    if !options.free.iter().any(|f| *f) {
        return bad(
            "free",
            0.0,
            &format!("at least one of {}", names.join(", ")),
        );
    }
    for (name, i) in names.iter().zip(&bounds.unknowns) {
        check_interval(name, i)?;
    }
    for row in &bounds.rows {
        check_interval(&row.name, &row.range)?;
    }
    for (j, name) in names.iter().enumerate() {
        let bound = &bounds.unknowns[j];
        // Not inside (NaN included).
        if !options.free[j] && !(bound.lower..=bound.upper).contains(&start[j]) {
            return bad(
                &format!("{name} (fixed)"),
                start[j],
                "a value inside its bound, since it does not move",
            );
        }
    }
    Ok(())
}

/// Runs the trust-region solver from every start in parallel, counting the
/// integrations. A start that reaches the target cancels the starts after it (not those
/// before), so the lowest-index start that reaches always runs to the end: the result
/// does not depend on the number of cores or on timing. `progress(finished, total)` is
/// called as each start ends.
#[allow(clippy::too_many_arguments)]
fn run_starts<D: Dynamics + Sync>(
    model: &D,
    target: &GaitTarget,
    starts: &[Vec<f64>],
    bounds: &ChainFitBounds,
    options: &ChainFitOptions,
    settings: &SensitivitySettings,
    integrations: &AtomicUsize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Vec<Result<Solution<Evaluate>, TrustRegionError<Evaluate>>> {
    let constraints = bounds.constraints();
    let tr = TrustRegionOptions {
        tolerance: options.tolerance,
        max_iterations: options.max_iterations,
        ..TrustRegionOptions::default()
    };
    let lowest_reached = AtomicUsize::new(usize::MAX);
    let finished = AtomicUsize::new(0);
    starts
        .par_iter()
        .enumerate()
        .map(|(i, x0)| {
            let mut residuals = residuals_fn(|x: &[f64]| {
                if lowest_reached.load(Ordering::Relaxed) < i {
                    return Err(Evaluate::Cancelled);
                }
                evaluate(model, x, target, options, settings, integrations)
                    .map(|e| (e.residuals, e.jacobian))
                    .map_err(Evaluate::Failed)
            });
            let run = solve(&mut residuals, x0, &constraints, &options.free, &tr);
            if let Ok(sol) = &run {
                if sol.residuals.iter().all(|r| r.abs() <= options.tolerance) {
                    lowest_reached.fetch_min(i, Ordering::Relaxed);
                }
            }
            progress(finished.fetch_add(1, Ordering::Relaxed) + 1, starts.len());
            run
        })
        .collect()
}

/// The best start's solution, with the tallies over all starts.
struct Best {
    solution: Solution<Evaluate>,
    /// Its residuals are within the tolerance.
    reached: bool,
    total_iterations: usize,
    starts_reached: usize,
}

/// The best run: the first start that reached the target, else the lowest cost. A QP
/// failure ends the fit; with no solution at all, the first start's error is reported.
fn pick_best(
    runs: Vec<Result<Solution<Evaluate>, TrustRegionError<Evaluate>>>,
    tolerance: f64,
) -> Result<Best, FitError> {
    let mut total_iterations = 0;
    // The best: the first start that reached the target, else the lowest cost.
    let mut best: Option<Solution<Evaluate>> = None;
    let mut best_reached = false;
    let mut first_error = None;
    let mut reached = 0;
    for run in runs {
        match run {
            Ok(sol) => {
                total_iterations += sol.iterations;
                let ok = sol.residuals.iter().all(|r| r.abs() <= tolerance);
                reached += ok as usize;
                let better = match &best {
                    None => true,
                    Some(b) => {
                        (ok && !best_reached) || (ok == best_reached && !ok && sol.cost < b.cost)
                    }
                };
                if better {
                    best_reached = ok;
                    best = Some(sol);
                }
            }
            Err(TrustRegionError::Qp { iteration, error }) => {
                return Err(FitError::Qp { iteration, error })
            }
            Err(TrustRegionError::Residual(Evaluate::Cancelled)) => {}
            Err(e) => {
                first_error.get_or_insert_with(|| match e {
                    TrustRegionError::Residual(inner) => inner.to_string(),
                    other => other.to_string(),
                });
            }
        }
    }
    let Some(best) = best else {
        return Err(FitError::NoStart(first_error.unwrap_or_default()));
    };
    Ok(Best {
        solution: best,
        reached: best_reached,
        total_iterations,
        starts_reached: reached,
    })
}

/// The gait of the fitted state by the same code as `limb gait --swings N`, and the
/// hyperextended time of that motion (of N swings' duration; NaN on one segment).
fn check_gait<D: Dynamics>(
    model: &D,
    x: &[f64],
    options: &ChainFitOptions,
    settings: &SensitivitySettings,
) -> Result<(GaitReport, f64), FitError> {
    if options.knee == KneePolicy::Ignore {
        let s = chain_gait_sensitivities(
            model,
            x,
            options.swings,
            &options.definitions,
            options.leg_segments,
            settings,
        )
        .map_err(|e| FitError::NoStart(e.to_string()))?;
        let check = if model.dof() >= 2 {
            simulate(model, x, s.t_end, &SimulationOptions::default()).ok()
        } else {
            None
        };
        Ok((
            s.report,
            check
                .as_ref()
                .map_or(f64::NAN, |c| c.hyperextension_fraction),
        ))
    } else {
        simulated_gait(model, x, options, settings.t_max)
            .map_err(|e| FitError::NoStart(e.to_string()))
    }
}

/// A warning when the swing durations behind the averaged numbers spread by more than
/// `options.spread_warning` of T1/2.
fn spread_warnings(achieved: &GaitReport, options: &ChainFitOptions) -> Vec<String> {
    let mut warnings = Vec::new();
    let spread = achieved.half_period_spread_s;
    if spread.max - spread.min > options.spread_warning * achieved.half_period_s {
        warnings.push(format!(
            "the swing durations spread from {:.4} s to {:.4} s, more than {:.0} % of T1/2 = {:.4} s: the fitted numbers average unequal swings",
            spread.min,
            spread.max,
            100.0 * options.spread_warning,
            achieved.half_period_s
        ));
    }
    warnings
}

/// The active bounds and rows, by the unknowns' names of a chain of `dof` segments
/// and the rows' own names.
fn describe_active(active: &ActiveSet, dof: usize) -> Vec<Blocking> {
    let side = |s: Side| match s {
        Side::Lower => "lower",
        Side::Upper => "upper",
    };
    let names = unknown_names(dof);
    active
        .bounds
        .iter()
        .map(|b| Blocking {
            name: names[b.index].clone(),
            side: side(b.side),
            value: b.value,
            multiplier: b.multiplier,
        })
        .chain(active.rows.iter().map(|r| Blocking {
            name: r.name.clone(),
            side: side(r.side),
            value: r.value,
            multiplier: r.multiplier,
        }))
        .collect()
}

/// The gait options that match a fit's definitions and swings (for `limb gait`).
pub fn gait_options(options: &FitOptions) -> GaitOptions {
    gait_options_of(&options.definitions, options.swings)
}

/// The gait options of `definitions` over the first `swings` swings.
fn gait_options_of(definitions: &GaitDefinitions, swings: usize) -> GaitOptions {
    GaitOptions {
        half_period: definitions.half_period,
        step: definitions.step,
        max_swings: Some(swings),
    }
}
