//! The trust-region Gauss-Newton loop over any residual function.
//!
//! Each iteration solves one QP ([`gauss_newton_step`]) for the step d within the bounds,
//! the rows and the trust box ||D d||_inf <= Delta, evaluates the residuals at x + d, and
//! compares the actual reduction of the cost F = 0.5 ||r||^2 with the model's predicted
//! one: rho = (F(x) - F(x + d)) / pred. The step is accepted when rho > `accept_ratio`
//! (default 1e-4); the radius shrinks to 0.25 min(Delta, ||D d||_inf) when rho < 0.25 and
//! doubles (up to `max_radius`) when rho > 0.75 with the step on the trust boundary (the
//! thresholds of Nocedal & Wright, *Numerical Optimization*, Algorithm 4.1; shrinking
//! from the step's own length makes sure a rejected interior step is not tried again).
//! A trial point where the residuals cannot be evaluated (say the leg no longer makes
//! N swings) is a rejected step.
//!
//! The loop stops with a [`StopReason`]: every |r_i| <= `tolerance` (converged); the
//! model predicts no further reduction (a constrained stationary point: the closest the
//! constraints allow); the accepted step has become negligible; the trust radius fell
//! below its floor (steps keep failing); the cost stopped falling over the last
//! iterations; or the iteration limit. When it did not
//! converge, [`Solution::active`] says which bounds and rows block the Gauss-Newton step
//! at the final point, from one more QP there with the initial radius.

use std::time::Instant;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::qp::{gauss_newton_step, project, ActiveSet, Constraints, QpError, TrustRegion};

/// Residuals r(x) and their Jacobian J = dr/dx (m x n) at the unknowns x.
///
/// One evaluation is typically one trajectory integration with its variational
/// equations. An error at the start point ends the fit; an error at a trial point
/// rejects that step.
pub trait Residuals {
    /// Why an evaluation failed.
    type Error;
    /// (r, J) at `x` (length n); r has a fixed length m for a given problem.
    fn evaluate(&mut self, x: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>), Self::Error>;
}

/// [`Residuals`] from a closure; see [`residuals_fn`].
pub struct FnResiduals<F>(pub F);

/// Wraps `FnMut(&[f64]) -> Result<(r, J), E>` as [`Residuals`].
pub fn residuals_fn<F, E>(f: F) -> FnResiduals<F>
where
    F: FnMut(&[f64]) -> Result<(DVector<f64>, DMatrix<f64>), E>,
{
    FnResiduals(f)
}

impl<F, E> Residuals for FnResiduals<F>
where
    F: FnMut(&[f64]) -> Result<(DVector<f64>, DMatrix<f64>), E>,
{
    type Error = E;
    fn evaluate(&mut self, x: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>), E> {
        (self.0)(x)
    }
}

impl<R: Residuals + ?Sized> Residuals for &mut R {
    type Error = R::Error;
    fn evaluate(&mut self, x: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>), R::Error> {
        (**self).evaluate(x)
    }
}

/// Settings of [`solve`]. Radii are in the scaled unknowns D x (dimensionless).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TrustRegionOptions {
    /// Converged when every |r_i| <= tolerance (unit of the residuals; for relative
    /// residuals, dimensionless). Default 1e-6.
    pub tolerance: f64,
    /// Iteration limit (one QP and one evaluation each). Default 50.
    pub max_iterations: usize,
    /// First trust radius Delta_0. Default 0.1 (a tenth of each box width with the
    /// default scale).
    pub initial_radius: f64,
    /// Largest radius. Default 1.
    pub max_radius: f64,
    /// Stalled when the radius falls below this. Default 1e-10.
    pub radius_floor: f64,
    /// Stalled when an accepted step has ||D d||_inf below this. Default 1e-12.
    pub step_tolerance: f64,
    /// Stationary when the predicted reduction is below this fraction of the cost
    /// 0.5 ||r||^2. Default 1e-12.
    pub stationarity_tolerance: f64,
    /// Smallest actual/predicted ratio accepted. Default 1e-4.
    pub accept_ratio: f64,
    /// No progress: stalled when the cost has fallen by less than `progress_tolerance`
    /// of itself over the last `progress_window` iterations. Defaults 10 and 1e-6 (a
    /// fit creeping along a jump of the gait numbers, or towards a local minimum with
    /// a large residual, would otherwise use up the iteration limit).
    pub progress_window: usize,
    /// See `progress_window`.
    pub progress_tolerance: f64,
    /// D, one positive factor per unknown (1 / unit). `None`: 1 / (upper - lower) for a
    /// finite box, 1 otherwise, so that radii are fractions of each unknown's range.
    pub scale: Option<Vec<f64>>,
}

impl Default for TrustRegionOptions {
    fn default() -> Self {
        TrustRegionOptions {
            tolerance: 1e-6,
            max_iterations: 50,
            initial_radius: 0.1,
            max_radius: 1.0,
            radius_floor: 1e-10,
            step_tolerance: 1e-12,
            stationarity_tolerance: 1e-12,
            accept_ratio: 1e-4,
            progress_window: 10,
            progress_tolerance: 1e-6,
            scale: None,
        }
    }
}

/// Why a stalled fit stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stall {
    /// The Gauss-Newton model predicts (almost) no reduction within the constraints: a
    /// stationary point of 0.5 ||r||^2 on the feasible set.
    NoPredictedReduction,
    /// The accepted step became negligible.
    StepBelowTolerance,
    /// The trust radius fell below its floor: the model keeps over-promising, as it does
    /// at a jump of the residuals (for gait numbers: where the swings change, a
    /// fast-mode wiggle merging differently).
    RadiusBelowFloor,
    /// The cost has not fallen measurably over the last iterations
    /// ([`TrustRegionOptions::progress_window`]).
    NoProgress,
}

/// How [`solve`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Every |r_i| <= tolerance.
    Converged,
    /// No more progress; see [`Stall`].
    Stalled(Stall),
    /// The iteration limit.
    MaxIterations,
}

/// One iteration of [`solve`], for diagnostics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Iteration {
    /// Cost 0.5 ||r||^2 before the step.
    pub cost: f64,
    /// Trust radius the step was computed with.
    pub radius: f64,
    /// ||D d||_inf of the step.
    pub step_norm: f64,
    /// Predicted reduction of the cost.
    pub predicted: f64,
    /// Actual / predicted reduction (-inf when the trial evaluation failed).
    pub ratio: f64,
    /// The step was taken.
    pub accepted: bool,
}

/// The result of a fit that ran (converged or not).
#[derive(Clone, Debug)]
pub struct Solution<E> {
    /// Final unknowns (inside the box and the rows).
    pub x: Vec<f64>,
    /// Residuals there.
    pub residuals: DVector<f64>,
    /// Jacobian there.
    pub jacobian: DMatrix<f64>,
    /// 0.5 ||r||^2.
    pub cost: f64,
    /// Why it stopped.
    pub termination: StopReason,
    /// QP iterations (one trial evaluation each).
    pub iterations: usize,
    /// Residual evaluations, the start included (= trajectory integrations).
    pub evaluations: usize,
    /// Trial steps rejected (by the ratio test or because the evaluation failed).
    pub rejected_steps: usize,
    /// Trial evaluations that failed; the last error is kept.
    pub failed_evaluations: usize,
    /// The last failed trial evaluation's error.
    pub last_failure: Option<E>,
    /// Trust radius at the end.
    pub trust_radius: f64,
    /// The start was moved into the feasible set first (clipped or projected).
    pub start_projected: bool,
    /// Wall time of the whole fit (ms).
    pub elapsed_ms: f64,
    /// Every iteration, in order.
    pub history: Vec<Iteration>,
    /// When not converged: the bounds and rows that block the Gauss-Newton step at `x`
    /// (from one QP there with the initial radius), or the QP's failure.
    pub active: Option<Result<ActiveSet, QpError>>,
}

/// Why [`solve`] could not run to a [`Solution`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrustRegionError<E> {
    /// Inconsistent input: lengths, a fixed unknown outside its bounds, bad options.
    #[error("invalid fit input: {0}")]
    InvalidInput(String),
    /// The residuals could not be evaluated at the (projected) start.
    #[error("the residuals cannot be evaluated at the start point")]
    Residual(E),
    /// The QP failed (at `iteration`; 0 for the projection of the start).
    #[error("QP failed at iteration {iteration}: {error}")]
    Qp {
        /// Iteration at which it failed.
        iteration: usize,
        /// The failure.
        error: QpError,
    },
}

fn check_evaluation(
    r: &DVector<f64>,
    j: &DMatrix<f64>,
    m: Option<usize>,
    n: usize,
) -> Result<(), String> {
    if j.ncols() != n || j.nrows() != r.len() {
        return Err(format!(
            "Jacobian is {} x {}, residuals {}, unknowns {n}",
            j.nrows(),
            j.ncols(),
            r.len()
        ));
    }
    if let Some(m) = m {
        if r.len() != m {
            return Err(format!("{} residuals, earlier {m}", r.len()));
        }
    }
    if !r.iter().chain(j.iter()).all(|v| v.is_finite()) {
        return Err("residuals or Jacobian not finite".into());
    }
    Ok(())
}

/// The default scale: 1 / (upper - lower) for a finite non-empty box, 1 otherwise.
pub fn default_scale(constraints: &Constraints) -> Vec<f64> {
    constraints
        .lower
        .iter()
        .zip(&constraints.upper)
        .map(|(lo, hi)| {
            let w = hi - lo;
            if w.is_finite() && w > 0.0 {
                1.0 / w
            } else {
                1.0
            }
        })
        .collect()
}

/// Minimises 0.5 ||r(x)||^2 from `start` within `constraints`, moving only the unknowns
/// with `free[j]` (the others keep their start values, which must satisfy their bounds).
///
/// The start is clipped into the box and, if it violates a row, projected onto the
/// feasible set. Returns a [`Solution`] for every run that got going, converged or not;
/// [`TrustRegionError`] only when it could not start or a QP failed.
pub fn solve<R: Residuals>(
    residuals: &mut R,
    start: &[f64],
    constraints: &Constraints,
    free: &[bool],
    options: &TrustRegionOptions,
) -> Result<Solution<R::Error>, TrustRegionError<R::Error>> {
    let clock = Instant::now();
    check_input(start, constraints, free, options)?;
    let scale = scale_of(constraints, options, start.len())?;
    let problem = Problem {
        constraints,
        free,
        scale: &scale,
        options,
    };
    let mut fit = Fit::at_projected_start(residuals, start, &problem)?;
    let termination = fit.iterate(residuals, &problem)?;
    let active = fit.active_set(termination, &problem);
    Ok(fit.into_solution(termination, active, clock))
}

/// The lengths agree, the start is finite, the fixed unknowns lie in their bounds and
/// the options are consistent.
fn check_input<E>(
    start: &[f64],
    constraints: &Constraints,
    free: &[bool],
    o: &TrustRegionOptions,
) -> Result<(), TrustRegionError<E>> {
    let n = start.len();
    let invalid = |s: String| Err(TrustRegionError::InvalidInput(s));
    constraints
        .validate()
        .map_err(|e| TrustRegionError::InvalidInput(e.to_string()))?;
    if constraints.dim() != n || free.len() != n {
        return invalid(format!(
            "{n} unknowns, {} bounds, {} free flags",
            constraints.dim(),
            free.len()
        ));
    }
    if !start.iter().all(|v| v.is_finite()) {
        return invalid("the start is not finite".into());
    }
    for j in 0..n {
        if !free[j] && !(constraints.lower[j]..=constraints.upper[j]).contains(&start[j]) {
            return invalid(format!(
                "fixed unknown {j} = {} lies outside its bounds [{}, {}]",
                start[j], constraints.lower[j], constraints.upper[j]
            ));
        }
    }
    if !(o.tolerance >= 0.0
        && o.initial_radius > 0.0
        && o.max_radius >= o.initial_radius
        && o.radius_floor > 0.0
        && o.radius_floor < o.initial_radius
        && o.step_tolerance >= 0.0
        && o.stationarity_tolerance >= 0.0
        && (0.0..0.25).contains(&o.accept_ratio)
        && o.max_radius.is_finite())
    {
        return invalid(format!("inconsistent trust-region options: {o:?}"));
    }
    Ok(())
}

/// D: the options' scale when it has one positive finite factor per unknown, else
/// [`default_scale`].
fn scale_of<E>(
    constraints: &Constraints,
    options: &TrustRegionOptions,
    n: usize,
) -> Result<Vec<f64>, TrustRegionError<E>> {
    match &options.scale {
        Some(s) if s.len() == n && s.iter().all(|d| d.is_finite() && *d > 0.0) => Ok(s.clone()),
        Some(_) => Err(TrustRegionError::InvalidInput(
            "scale needs one positive finite factor per unknown".into(),
        )),
        None => Ok(default_scale(constraints)),
    }
}

/// What stays fixed during a fit: the constraints, the free flags, D and the options.
struct Problem<'a> {
    constraints: &'a Constraints,
    free: &'a [bool],
    scale: &'a [f64],
    options: &'a TrustRegionOptions,
}

impl Problem<'_> {
    /// The trust box ||D d||_inf <= `radius`.
    fn trust(&self, radius: f64) -> TrustRegion<'_> {
        TrustRegion {
            radius,
            scale: self.scale,
        }
    }

    /// Every |r_i| <= tolerance.
    fn converged(&self, r: &DVector<f64>) -> bool {
        r.iter().all(|v| v.abs() <= self.options.tolerance)
    }
}

/// A successful trial evaluation: residuals, Jacobian and cost at x + d.
struct Candidate {
    residuals: DVector<f64>,
    jacobian: DMatrix<f64>,
    cost: f64,
}

/// The cost F = 0.5 ||r||^2.
fn cost_of(r: &DVector<f64>) -> f64 {
    0.5 * r.norm_squared()
}

/// The state of a running fit: the current point with its residuals and Jacobian, the
/// trust radius, the counters and the history.
struct Fit<E> {
    x: Vec<f64>,
    r: DVector<f64>,
    jac: DMatrix<f64>,
    cost: f64,
    /// Number of unknowns.
    n: usize,
    /// Number of residuals, fixed by the start.
    m: usize,
    radius: f64,
    evaluations: usize,
    iterations: usize,
    rejected_steps: usize,
    failed_evaluations: usize,
    last_failure: Option<E>,
    start_projected: bool,
    history: Vec<Iteration>,
}

impl<E> Fit<E> {
    /// Moves the start into the feasible set and evaluates the residuals there.
    fn at_projected_start<R: Residuals<Error = E>>(
        residuals: &mut R,
        start: &[f64],
        p: &Problem,
    ) -> Result<Self, TrustRegionError<E>> {
        let n = start.len();
        let x = project(start, p.constraints, p.free, p.scale).map_err(|error| {
            TrustRegionError::Qp {
                iteration: 0,
                error,
            }
        })?;
        let start_projected = x != start;
        let (r, jac) = residuals.evaluate(&x).map_err(TrustRegionError::Residual)?;
        check_evaluation(&r, &jac, None, n).map_err(TrustRegionError::InvalidInput)?;
        Ok(Fit {
            n,
            m: r.len(),
            cost: cost_of(&r),
            x,
            r,
            jac,
            radius: p.options.initial_radius,
            evaluations: 1,
            iterations: 0,
            rejected_steps: 0,
            failed_evaluations: 0,
            last_failure: None,
            start_projected,
            history: Vec::new(),
        })
    }

    /// The trust-region loop: converged or out of iterations? -> QP step -> evaluate the
    /// candidate -> ratio test and radius update -> take or reject it -> stall checks.
    // `!(a > b)` on purpose: a NaN prediction stops the iteration too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn iterate<R: Residuals<Error = E>>(
        &mut self,
        residuals: &mut R,
        p: &Problem,
    ) -> Result<StopReason, TrustRegionError<E>> {
        let o = p.options;
        loop {
            if p.converged(&self.r) {
                return Ok(StopReason::Converged);
            }
            if self.iterations >= o.max_iterations {
                return Ok(StopReason::MaxIterations);
            }
            let step = gauss_newton_step(
                &self.x,
                &self.r,
                &self.jac,
                p.constraints,
                p.free,
                &p.trust(self.radius),
            )
            .map_err(|error| TrustRegionError::Qp {
                iteration: self.iterations + 1,
                error,
            })?;
            self.iterations += 1;
            let pred = step.predicted_reduction;
            if !(pred > o.stationarity_tolerance * self.cost) {
                return Ok(StopReason::Stalled(Stall::NoPredictedReduction));
            }
            let trial = p.constraints.clamp(
                &self
                    .x
                    .iter()
                    .zip(&step.step)
                    .map(|(a, b)| a + b)
                    .collect::<Vec<_>>(),
            );
            let candidate = self.evaluate_candidate(residuals, &trial);
            let ratio = match &candidate {
                Some(c) => (self.cost - c.cost) / pred,
                None => f64::NEG_INFINITY,
            };
            let accepted = candidate.is_some() && ratio > o.accept_ratio;
            self.history.push(Iteration {
                cost: self.cost,
                radius: self.radius,
                step_norm: step.scaled_norm,
                predicted: pred,
                ratio,
                accepted,
            });
            self.update_radius(ratio, step.scaled_norm, o);
            match candidate {
                Some(c) if accepted => {
                    self.take(trial, c);
                    if step.scaled_norm <= o.step_tolerance && !p.converged(&self.r) {
                        return Ok(StopReason::Stalled(Stall::StepBelowTolerance));
                    }
                }
                _ => self.rejected_steps += 1,
            }
            if let Some(stall) = self.stalled(o) {
                return Ok(StopReason::Stalled(stall));
            }
        }
    }

    /// Residuals, Jacobian and cost at the trial point, or `None` (counted as a failed
    /// evaluation) when they cannot be evaluated or are inconsistent or not finite.
    fn evaluate_candidate<R: Residuals<Error = E>>(
        &mut self,
        residuals: &mut R,
        trial: &[f64],
    ) -> Option<Candidate> {
        let evaluated = residuals.evaluate(trial);
        self.evaluations += 1;
        match evaluated {
            Ok((rt, jt)) if check_evaluation(&rt, &jt, Some(self.m), self.n).is_ok() => {
                let cost = cost_of(&rt);
                Some(Candidate {
                    residuals: rt,
                    jacobian: jt,
                    cost,
                })
            }
            Ok(_) => {
                self.failed_evaluations += 1;
                None
            }
            Err(e) => {
                self.failed_evaluations += 1;
                self.last_failure = Some(e);
                None
            }
        }
    }

    /// Shrinks the radius to 0.25 min(Delta, ||D d||_inf) when rho < 0.25; doubles it (up
    /// to the largest) when rho > 0.75 with the step on the trust boundary.
    fn update_radius(&mut self, ratio: f64, step_norm: f64, o: &TrustRegionOptions) {
        if ratio < 0.25 {
            self.radius = 0.25 * self.radius.min(step_norm);
        } else if ratio > 0.75 && step_norm >= 0.99 * self.radius {
            self.radius = (2.0 * self.radius).min(o.max_radius);
        }
    }

    /// Moves to the accepted trial point.
    fn take(&mut self, trial: Vec<f64>, c: Candidate) {
        self.x = trial;
        self.r = c.residuals;
        self.jac = c.jacobian;
        self.cost = c.cost;
    }

    /// The radius fell below its floor, or the cost stopped falling over the last
    /// `progress_window` iterations.
    fn stalled(&self, o: &TrustRegionOptions) -> Option<Stall> {
        if self.radius < o.radius_floor {
            return Some(Stall::RadiusBelowFloor);
        }
        if o.progress_window > 0 && self.history.len() >= o.progress_window {
            let before = self.history[self.history.len() - o.progress_window].cost;
            if before - self.cost <= o.progress_tolerance * before {
                return Some(Stall::NoProgress);
            }
        }
        None
    }

    /// When not converged: the bounds and rows blocking the Gauss-Newton step at the
    /// final point, from one QP with (at least) the initial radius.
    fn active_set(
        &self,
        termination: StopReason,
        p: &Problem,
    ) -> Option<Result<ActiveSet, QpError>> {
        (termination != StopReason::Converged).then(|| {
            let trust = p.trust(p.options.initial_radius.max(self.radius));
            gauss_newton_step(&self.x, &self.r, &self.jac, p.constraints, p.free, &trust)
                .map(|s| s.active)
        })
    }

    /// The [`Solution`] at the final point; the wall time is measured from `clock`.
    fn into_solution(
        self,
        termination: StopReason,
        active: Option<Result<ActiveSet, QpError>>,
        clock: Instant,
    ) -> Solution<E> {
        Solution {
            x: self.x,
            residuals: self.r,
            jacobian: self.jac,
            cost: self.cost,
            termination,
            iterations: self.iterations,
            evaluations: self.evaluations,
            rejected_steps: self.rejected_steps,
            failed_evaluations: self.failed_evaluations,
            last_failure: self.last_failure,
            trust_radius: self.radius,
            start_projected: self.start_projected,
            elapsed_ms: clock.elapsed().as_secs_f64() * 1e3,
            history: self.history,
            active,
        }
    }
}
