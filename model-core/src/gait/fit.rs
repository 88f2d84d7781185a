//! The inverse problem: the initial state of the swing that produces a target step
//! length and cadence under the model (docs/conventions.md "Fitting"), or the plain statement
//! that the passive leg cannot, with the closest gait it reaches and what stops it.
//!
//! Unknowns: x0 = (theta1, theta2, omega1, omega2) (rad, rad/s), any subset free.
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

use crate::data::units;
use crate::gait::sensitivity::{
    gait_sensitivities, GaitDefinitions, SensitivityError, SensitivitySettings,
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

/// Names of the unknowns, in order.
pub const UNKNOWNS: [&str; 4] = ["theta1", "theta2", "omega1", "omega2"];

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

/// The result of a fit.
#[derive(Clone, Debug, Serialize)]
pub struct FitOutcome {
    /// Reached or unreachable.
    pub status: FitStatus,
    /// The fitted (or closest) initial state (rad, rad/s).
    pub initial_state: [f64; 4],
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
    /// free knee (state and sensitivities together), nine with a knee stop or lock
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
    /// Fraction of the check run (N swings' time) with the knee hyperextended.
    pub hyperextension_fraction: f64,
    /// Warnings, e.g. a large spread of swing durations.
    pub warnings: Vec<String>,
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
    fn constraints(&self) -> Constraints {
        Constraints::boxed(
            self.unknowns.iter().map(|i| i.lower).collect(),
            self.unknowns.iter().map(|i| i.upper).collect(),
        )
        .with_row(
            "knee",
            vec![1.0, -1.0, 0.0, 0.0],
            self.knee.lower,
            self.knee.upper,
        )
    }

    /// A deterministic spread of `k` feasible points over the box (Halton sequence in
    /// bases 2, 3, 5, 7 on the free unknowns, the fixed ones from `start`), each with
    /// the knee flexion pulled into its range.
    pub fn spread(&self, start: &[f64; 4], free: &[bool; 4], k: usize) -> Vec<[f64; 4]> {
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
                let mut x = *start;
                for (j, b) in [2, 3, 5, 7].iter().enumerate() {
                    if free[j] {
                        let u = 0.1 + 0.8 * halton(i, *b);
                        x[j] = self.unknowns[j].lower
                            + u * (self.unknowns[j].upper - self.unknowns[j].lower);
                    }
                }
                let flexion = (x[0] - x[1]).clamp(self.knee.lower, self.knee.upper);
                if free[1] {
                    x[1] = x[0] - flexion;
                } else if free[0] {
                    x[0] = x[1] + flexion;
                }
                x
            })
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
/// `limb gait --knee ... --swings N` (a run of `t_max` seconds).
fn simulated_gait<D: Dynamics>(
    model: &D,
    x: &[f64],
    options: &FitOptions,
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
        .gait_numbers(&gait_options(options))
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
    options: &FitOptions,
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
    options: &FitOptions,
    settings: &SensitivitySettings,
    integrations: &AtomicUsize,
) -> Result<Evaluation, GaitFailure> {
    integrations.fetch_add(1, Ordering::Relaxed);
    let s = gait_sensitivities(model, x, options.swings, &options.definitions, settings)
        .map_err(GaitFailure::Sensitivity)?;
    let cadence_target = target.cadence_steps_per_min / units::S_PER_MIN;
    let r = DVector::from_vec(vec![
        (s.step_length_m.value - target.step_length_m) / target.step_length_m,
        (s.cadence_steps_per_s.value - cadence_target) / cadence_target,
    ]);
    let mut j = DMatrix::zeros(2, 4);
    for k in 0..4 {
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
    options: &FitOptions,
    settings: &SensitivitySettings,
    integrations: &AtomicUsize,
) -> Result<Evaluation, GaitFailure> {
    let gait = |x: &[f64]| {
        integrations.fetch_add(1, Ordering::Relaxed);
        simulated_gait(model, x, options, settings.t_max)
    };
    let (g, _) = gait(x)?;
    let r = residuals_of(g.step_length_m, g.cadence_steps_per_min, target);
    let mut j = DMatrix::zeros(2, 4);
    for k in 0..4 {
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
/// fitted state by the same code as `limb gait --swings N`.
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
    check_inputs(target, start, bounds, options)?;
    let started = std::time::Instant::now();
    let settings = SensitivitySettings::default();
    let mut starts = vec![*start];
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
    let x: [f64; 4] = [sol.x[0], sol.x[1], sol.x[2], sol.x[3]];
    let status = if best.reached {
        FitStatus::Reached
    } else {
        FitStatus::Unreachable
    };
    let (achieved, hyperextension_fraction) = check_gait(model, &x, options, &settings)?;
    let warnings = spread_warnings(&achieved, options);
    let blocking = match (&status, &sol.active) {
        (FitStatus::Unreachable, Some(Ok(active))) => describe_active(active),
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

/// Refuses targets, options, bounds and fixed unknowns the fit cannot take.
fn check_inputs(
    target: &GaitTarget,
    start: &[f64; 4],
    bounds: &FitBounds,
    options: &FitOptions,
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
    if !options.free.iter().any(|f| *f) {
        return bad(
            "free",
            0.0,
            "at least one of theta1, theta2, omega1, omega2",
        );
    }
    for (name, i) in UNKNOWNS.iter().zip(&bounds.unknowns) {
        check_interval(name, i)?;
    }
    check_interval("knee", &bounds.knee)?;
    for (j, name) in UNKNOWNS.iter().enumerate() {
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
    starts: &[[f64; 4]],
    bounds: &FitBounds,
    options: &FitOptions,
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
/// hyperextended time of that motion (of N swings' duration).
fn check_gait<D: Dynamics>(
    model: &D,
    x: &[f64; 4],
    options: &FitOptions,
    settings: &SensitivitySettings,
) -> Result<(GaitReport, f64), FitError> {
    if options.knee == KneePolicy::Ignore {
        let s = gait_sensitivities(model, x, options.swings, &options.definitions, settings)
            .map_err(|e| FitError::NoStart(e.to_string()))?;
        let check = simulate(model, x, s.t_end, &SimulationOptions::default()).ok();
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
fn spread_warnings(achieved: &GaitReport, options: &FitOptions) -> Vec<String> {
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

fn describe_active(active: &ActiveSet) -> Vec<Blocking> {
    let side = |s: Side| match s {
        Side::Lower => "lower",
        Side::Upper => "upper",
    };
    active
        .bounds
        .iter()
        .map(|b| Blocking {
            name: UNKNOWNS[b.index].to_string(),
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
    GaitOptions {
        half_period: options.definitions.half_period,
        step: options.definitions.step,
        max_swings: Some(options.swings),
    }
}
