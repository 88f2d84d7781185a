//! Chaos, tested rather than claimed (paper Section 5.2, docs/paper-notes.md item 5).
//!
//! The paper reads phase curves that do not close as "an element of chaos". A
//! quasi-periodic motion (two incommensurate mode frequencies) does not close either, so
//! this module makes the test that separates the two: the **maximal Lyapunov
//! exponent**, the mean exponential rate at which neighbouring trajectories separate,
//! and a **Poincare section**, on which a regular orbit traces closed curves and a
//! chaotic one scatters over an area.
//!
//! # Method (Benettin et al. 1980)
//! The state x = (q, w) (rad, rad/s) of a [`Dynamics`] is integrated together with k
//! tangent vectors v_j obeying the variational equations v_j' = J(x(t)) v_j, where J is
//! the exact [`Dynamics::state_jacobian`] of the generated mechanics (the crate's one
//! system of variational equations, [`Variational`] with k tangent vectors stored one
//! after another, [`TangentLayout::Vectors`], dimension 2N (1 + k)). Every `tau`
//! seconds (the renormalisation interval) the tangent vectors are orthonormalised by
//! modified Gram-Schmidt ([`gram_schmidt`]: a QR factorisation V = Q R; for k = 1
//! simply a normalisation) and ln R_jj is added to the sum S_j. The running estimates
//! are lambda_j(t) = S_j(t) / t (1/s); with one vector lambda_1(t) tends to the
//! maximal exponent, with k = 2N to the whole spectrum ordered from the largest.
//!
//! [`TangentLayout::Vectors`]: crate::integrate::variational::TangentLayout::Vectors
//!
//! The tangent vectors live in the (q, w) coordinates of the state with the plain
//! Euclidean norm (mixing rad and rad/s). The exponents do not depend on that choice
//! (any two norms on a bounded orbit differ by a bounded factor, which contributes
//! O(1/t)), nor on the initial vector unless it is exceptional. The integrator's error
//! control sees the whole augmented state, tangents included: that bounds the error of
//! the tangent vectors too, which is what the exponent is made of. It sums the
//! components' errors in their storage order, so the layout is part of the result on
//! a chaotic orbit (where the last bit of a step size grows into every digit): the
//! vectors stay one after another, as the spectrum was established with.
//!
//! # Hamiltonian check
//! The free chain is Hamiltonian, so its spectrum comes in pairs lambda_i +
//! lambda_{2N+1-i} = 0 (and two exponents vanish: along the flow and across the energy
//! surface). [`lyapunov_spectrum`] reports the pair sums: their size against lambda_1
//! measures how far a finite run and the integration error are from that identity. In
//! (q, w) rather than canonical (q, p) coordinates the phase volume is not conserved
//! exactly but only up to the bounded factor det M(q(0)) / det M(q(t)), so the sum of
//! all exponents is O(1/t), not zero at finite t.
//!
//! # Regular or chaotic: the criterion
//! On a regular (periodic or quasi-periodic) orbit a tangent vector grows at most
//! linearly (the shear between neighbouring tori of different frequency), |v(t)| ~
//! |v(0)| (1 + t / t_ref), so that lambda(t) ~ ln(1 + t / t_ref) / t tends to zero like
//! ln(t) / t. On a chaotic orbit lambda(t) tends to a positive constant. [`Criterion`]
//! turns that into a rule at the run's own length t_end:
//!
//! > **chaotic** if lambda(t_end) > threshold = factor * ln(1 + t_end / t_ref) / t_end,
//! > **regular** otherwise,
//!
//! with `factor` = 10 and t_ref = 1 s by default: a regular orbit would have to stretch
//! its tangent vector like (1 + t / 1 s)^10, a factor of 10^30 over 1000 s, to be called
//! chaotic. The threshold falls with t_end, so a longer run resolves a smaller exponent:
//! at t_end = 1000 s it is 0.069 /s (exponents below that cannot be told from a regular
//! orbit's decay in that time). Every report carries the threshold, the factor, t_ref and
//! t_end it used, and the convergence of lambda(t) over the last 20 % of the run.
//!
//! # Poincare section
//! [`poincare_section`] locates, on the dense output of DOP853 (by the event detector
//! of [`integrate`](crate::integrate), to 1e-12 s), the crossings of theta1 = 0 with
//! omega1 > 0 and returns (theta2, omega2) there.
//!
//! # Sweep
//! [`lyapunov_sweep`] maps lambda_max against the initial angle theta = theta_i(0) for
//! every segment (theta1 = theta2 as in the paper, omega_i(0) = 0.1 rad/s unless given),
//! one independent run per angle, in parallel on all cores (rayon's global pool), with a
//! progress callback.
//!
//! ```
//! use model_core::analysis::chaos::{lyapunov_max, Classification, LyapunovOptions};
//! use model_core::model::leg::PaperLeg;
//! use model_core::data::population::{InertiaConvention, PopulationTable};
//!
//! let table = PopulationTable::embedded()?;
//! let chain = table.get("bulgarian")?.chain_parameters(InertiaConvention::Paper);
//! let leg = PaperLeg::from_chain(&chain)?;
//! // One degree at rest: a regular, practically linear swing.
//! let x0 = [1f64.to_radians(), 1f64.to_radians(), 0.0, 0.0];
//! let report = lyapunov_max(&leg, &x0, &LyapunovOptions::default().until(100.0))?;
//! assert_eq!(report.classification, Classification::Regular);
//! assert!(report.lyapunov_max_per_s < report.threshold_per_s);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::integrate::variational::Variational;
use crate::integrate::{
    integrate, Direction, Event, EventDetector, IntegrationError, Method, Options, Stats,
};
use crate::model::dynamics::{Dynamics, EnergyScale, FirstOrder};
use crate::numeric::linalg::gram_schmidt;

/// The integrator unless the caller picks another: the variational equations' default,
/// DOP853 with rtol = atol = 1e-10 (atol in rad, rad/s, and the same units for the
/// tangent components), the same as the fit's sensitivities.
pub use crate::integrate::variational::DEFAULT_METHOD;

/// The integrator of each point of a sweep unless the caller picks another: DOP853 at
/// rtol = atol = 1e-8. A sweep is a map, and at this tolerance it takes 40 % fewer
/// steps than at 1e-10 (what makes 100 angles x 1000 s fit in 10 s on 2 cores).
/// Measured on the Bulgarian leg, 100 angles from 5 to 90 deg x 1000 s, against 1e-10:
/// the same classification at every angle, the regular exponents equal to 4e-4
/// (relative), the chaotic ones within 10 %, which is their finite-time scatter (1e-10
/// against 1e-12 differ by as much); energy drift at most 1e-6. Single runs
/// ([`DEFAULT_METHOD`]) stay at 1e-10.
pub const SWEEP_METHOD: Method = Method::Dop853 {
    rtol: 1e-8,
    atol: 1e-8,
};

/// Why a chaos computation could not run.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ChaosError {
    /// The integration failed (or its options were rejected).
    #[error("integration failed: {0}")]
    Integration(#[from] IntegrationError),
    /// An option is outside its allowed range.
    #[error("invalid option `{field}` = {}: allowed is {allowed}", crate::numeric::readable::Readable(*value))]
    InvalidOption {
        /// The option's name.
        field: &'static str,
        /// The rejected value (counts as f64).
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A vector has the wrong number of components.
    #[error("`{what}` has {found} components, expected {expected}")]
    DimensionMismatch {
        /// Which vector.
        what: &'static str,
        /// The expected length (2N for states and tangent vectors).
        expected: usize,
        /// The given length.
        found: usize,
    },
    /// The tangent vectors collapsed (a zero or non-finite Gram-Schmidt pivot), e.g. an
    /// initial tangent vector of zero length or linearly dependent initial vectors.
    #[error("tangent vector {index} degenerated (norm {norm:e}) at t = {t} s")]
    DegenerateTangent {
        /// Index of the vector (0 = the one tracking the largest exponent).
        index: usize,
        /// Its norm after orthogonalisation.
        norm: f64,
        /// Time (s).
        t: f64,
    },
    /// The Poincare section needs theta2 and omega2: a chain of at least 2 segments.
    #[error("the Poincare section (theta2, omega2) needs at least 2 segments, the model has {0}")]
    TooFewSegments(usize),
}

fn invalid(field: &'static str, value: f64, allowed: &'static str) -> ChaosError {
    ChaosError::InvalidOption {
        field,
        value,
        allowed,
    }
}

/// What the Benettin loop produced, before it is dressed as a report.
struct BenettinRun {
    /// Renormalisation times (s).
    times: Vec<f64>,
    /// Running exponents at those times, k per time (1/s).
    running: Vec<Vec<f64>>,
    /// Final sums S_j of ln R_jj.
    log_sums: Vec<f64>,
    t_end: f64,
    energy_drift: f64,
    stats: Stats,
}

/// Benettin's loop from `x0` with the initial tangent vectors `tangents0`, k vectors of
/// 2N components one after another (for k = 1 simply the vector).
#[allow(clippy::too_many_arguments)]
fn benettin<D: Dynamics>(
    model: &D,
    x0: &[f64],
    tangents0: &[f64],
    t_end: f64,
    tau: f64,
    method: Method,
    options: &Options,
) -> Result<BenettinRun, ChaosError> {
    let n = 2 * model.dof();
    check_times(t_end, tau)?;
    if x0.len() != n {
        return Err(ChaosError::DimensionMismatch {
            what: "initial state",
            expected: n,
            found: x0.len(),
        });
    }
    let k = tangents0.len() / n;
    let system = Variational::with_tangent_vectors(model, k);
    let strides = system.tangent_strides();
    let mut y = system.augmented_state(x0, tangents0);
    let mut r = vec![0.0; k];
    if let Some(index) = gram_schmidt(&mut y[n..], n, k, strides, &mut r) {
        return Err(ChaosError::DegenerateTangent {
            index,
            norm: r[index],
            t: 0.0,
        });
    }
    let energy_scale = EnergyScale::of(model, x0);
    let segments = ((t_end / tau) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    let mut opts = options.clone();
    let mut stats = Stats::default();
    let mut log_sums = vec![0.0; k];
    let mut times = Vec::with_capacity(segments);
    let mut running = Vec::with_capacity(segments);
    let mut max_energy_error: f64 = 0.0;
    let mut t = 0.0;
    for i in 1..=segments {
        let t_next = if i == segments { t_end } else { i as f64 * tau };
        let out = integrate(&system, method, t, &y, t_next, &opts, ())?;
        stats += &out.stats;
        y.copy_from_slice(&out.x);
        if out.next_step.is_finite() && out.next_step > 0.0 && method.is_adaptive() {
            opts.initial_step = Some(out.next_step);
        }
        if let Some(index) = gram_schmidt(&mut y[n..], n, k, strides, &mut r) {
            return Err(ChaosError::DegenerateTangent {
                index,
                norm: r[index],
                t: t_next,
            });
        }
        log_sums
            .iter_mut()
            .zip(&r)
            .for_each(|(s, rj)| *s += rj.ln());
        t = t_next;
        times.push(t);
        running.push(log_sums.iter().map(|s| s / t).collect());
        let dof = n / 2;
        let h = model.energy(&y[..dof], &y[dof..n]);
        max_energy_error = max_energy_error.max((h - energy_scale.initial_j).abs());
    }
    Ok(BenettinRun {
        times,
        running,
        log_sums,
        t_end,
        energy_drift: energy_scale.relative_drift(max_energy_error),
        stats,
    })
}

/// The most initial angles of one sweep: 10^5 (about an hour of 1000 s runs on 2 cores).
pub const MAX_SWEEP_STEPS: usize = 100_000;

/// The most renormalisations one run may ask for: each keeps a time and a running
/// estimate, so t_end / tau bounds the run's memory (10^7: 160 MB), far past any useful
/// resolution of lambda(t).
pub const MAX_RENORMALISATIONS: f64 = 1e7;

fn check_end(t_end: f64) -> Result<(), ChaosError> {
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(invalid("t_end_s", t_end, "a finite time > 0 s"));
    }
    Ok(())
}

fn check_times(t_end: f64, tau: f64) -> Result<(), ChaosError> {
    check_end(t_end)?;
    if !(tau.is_finite() && tau > 0.0) {
        return Err(invalid(
            "renormalisation_interval_s",
            tau,
            "a finite time > 0 s",
        ));
    }
    if t_end / tau > MAX_RENORMALISATIONS {
        return Err(invalid(
            "renormalisation_interval_s",
            tau,
            "at least t_end / 10^7 (at most 10^7 renormalisations)",
        ));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------
// Classification
// ---------------------------------------------------------------------------------

/// The verdict on an orbit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Classification {
    /// lambda(t_end) at or below the threshold: indistinguishable, over this run, from
    /// the ln(t)/t decay of a periodic or quasi-periodic orbit.
    Regular,
    /// lambda(t_end) above the threshold: exponential separation.
    Chaotic,
}

impl Classification {
    /// "regular" or "chaotic".
    pub fn as_str(self) -> &'static str {
        match self {
            Classification::Regular => "regular",
            Classification::Chaotic => "chaotic",
        }
    }
}

impl std::fmt::Display for Classification {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The rule of the classification (see the module documentation): chaotic if
/// lambda(t_end) > factor * ln(1 + t_end / t_ref) / t_end.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Criterion {
    /// Multiple of the regular orbit's decay, > 0. Default 10.
    pub factor: f64,
    /// t_ref (s) of that decay, ln(1 + t / t_ref) / t, > 0. Default 1 s.
    pub reference_time_s: f64,
}

impl Default for Criterion {
    fn default() -> Self {
        Criterion {
            factor: 10.0,
            reference_time_s: 1.0,
        }
    }
}

impl Criterion {
    /// The threshold (1/s) for a run of length `t_end` (s).
    pub fn threshold_per_s(&self, t_end: f64) -> f64 {
        self.factor * (t_end / self.reference_time_s).ln_1p() / t_end
    }

    /// Applies the rule to an exponent estimated over `t_end` seconds, returning the
    /// numbers it used.
    pub fn classify(&self, lyapunov_per_s: f64, t_end: f64) -> Verdict {
        let threshold = self.threshold_per_s(t_end);
        Verdict {
            classification: if lyapunov_per_s > threshold {
                Classification::Chaotic
            } else {
                Classification::Regular
            },
            lyapunov_max_per_s: lyapunov_per_s,
            threshold_per_s: threshold,
            factor: self.factor,
            reference_time_s: self.reference_time_s,
            t_end_s: t_end,
            rule: self.rule(),
        }
    }

    /// The rule in words, with its numbers.
    pub fn rule(&self) -> String {
        format!(
            "chaotic if lambda_max(t_end) > {} * ln(1 + t_end / {} s) / t_end, regular otherwise",
            self.factor, self.reference_time_s
        )
    }

    fn validate(&self) -> Result<(), ChaosError> {
        if !(self.factor.is_finite() && self.factor > 0.0) {
            return Err(invalid(
                "criterion.factor",
                self.factor,
                "a finite number > 0",
            ));
        }
        if !(self.reference_time_s.is_finite() && self.reference_time_s > 0.0) {
            return Err(invalid(
                "criterion.reference_time_s",
                self.reference_time_s,
                "a finite time > 0 s",
            ));
        }
        Ok(())
    }
}

/// A classification and the numbers it rests on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// Regular or chaotic.
    pub classification: Classification,
    /// The exponent classified (1/s).
    pub lyapunov_max_per_s: f64,
    /// The threshold it was compared with (1/s).
    pub threshold_per_s: f64,
    /// [`Criterion::factor`].
    pub factor: f64,
    /// [`Criterion::reference_time_s`] (s).
    pub reference_time_s: f64,
    /// Integration time (s) the exponent and the threshold rest on.
    pub t_end_s: f64,
    /// The rule in words.
    pub rule: String,
}

// ---------------------------------------------------------------------------------
// Maximal exponent
// ---------------------------------------------------------------------------------

/// Options of [`lyapunov_max`], [`lyapunov_spectrum`] and each point of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LyapunovOptions {
    /// Integration time (s), > 0. Default 1000 s.
    pub t_end_s: f64,
    /// Renormalisation interval tau (s), > 0. Default 1 s. (The last interval is cut
    /// to end at t_end.)
    pub renormalisation_interval_s: f64,
    /// The integrator and its tolerances. Default [`DEFAULT_METHOD`].
    pub method: Method,
    /// Step-loop options (max_steps applies to each renormalisation interval).
    pub integrator: Options,
    /// Initial tangent vector (2N components, any non-zero length; normalised before
    /// use) of [`lyapunov_max`]; `None`: [`default_tangent`]. Ignored by the spectrum,
    /// which starts from the identity.
    pub initial_tangent: Option<Vec<f64>>,
    /// The classification rule.
    pub criterion: Criterion,
}

impl Default for LyapunovOptions {
    fn default() -> Self {
        LyapunovOptions {
            t_end_s: 1000.0,
            renormalisation_interval_s: 1.0,
            method: DEFAULT_METHOD,
            integrator: Options::default(),
            initial_tangent: None,
            criterion: Criterion::default(),
        }
    }
}

impl LyapunovOptions {
    /// The same with integration time `t_end` (s).
    pub fn until(mut self, t_end: f64) -> Self {
        self.t_end_s = t_end;
        self
    }

    /// The same with renormalisation interval `tau` (s).
    pub fn renormalise_every(mut self, tau: f64) -> Self {
        self.renormalisation_interval_s = tau;
        self
    }

    /// The same with DOP853 at `rtol`, `atol`.
    pub fn with_tolerances(mut self, rtol: f64, atol: f64) -> Self {
        self.method = Method::Dop853 { rtol, atol };
        self
    }

    /// The same with another integrator.
    pub fn with_method(mut self, method: Method) -> Self {
        self.method = method;
        self
    }

    /// The same with an initial tangent vector.
    pub fn with_tangent(mut self, v: Vec<f64>) -> Self {
        self.initial_tangent = Some(v);
        self
    }

    /// The same with another classification rule.
    pub fn with_criterion(mut self, criterion: Criterion) -> Self {
        self.criterion = criterion;
        self
    }
}

/// The deterministic default initial tangent vector of dimension `n`: components
/// (-1)^i / sqrt(i + 1), normalised, so that it has a part along every direction and
/// is aligned with none of the special ones (the flow, the coordinate axes).
pub fn default_tangent(n: usize) -> Vec<f64> {
    let v: Vec<f64> = (0..n)
        .map(|i| {
            let s = if i % 2 == 0 { 1.0 } else { -1.0 };
            s / ((i + 1) as f64).sqrt()
        })
        .collect();
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.into_iter().map(|x| x / norm).collect()
}

/// The running estimate at one renormalisation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningEstimate {
    /// Time (s).
    pub t_s: f64,
    /// lambda(t) = (sum of ln growth up to t) / t (1/s).
    pub lyapunov_per_s: f64,
}

/// How well lambda(t) has settled.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Convergence {
    /// Start (s) of the window: the last 20 % of the run, t >= 0.8 t_end.
    pub window_start_s: f64,
    /// Smallest lambda(t) in the window (1/s).
    pub min_per_s: f64,
    /// Largest lambda(t) in the window (1/s).
    pub max_per_s: f64,
    /// max - min over the window (1/s).
    pub spread_per_s: f64,
    /// spread / |lambda(t_end)| (dimensionless; infinite if lambda(t_end) = 0). Small
    /// for a converged positive exponent; 0.25 or more for a regular orbit, whose lambda
    /// still falls like 1/t to ln(t)/t (1/t alone gives 0.25 over the window).
    pub relative_spread: f64,
    /// lambda at the first renormalisation at or after t_end / 2 (1/s).
    pub lyapunov_at_half_time_per_s: f64,
    /// lambda(t_end) / lambda(t_end / 2): about 1 for a converged positive exponent,
    /// near 1/2 for a regular orbit (lambda ~ ln(t)/t).
    pub half_time_ratio: f64,
    /// ln |v(t_end)| / |v(0)| = lambda(t_end) t_end, the total log growth
    /// (dimensionless): bounded by ~ln(t) on a regular orbit, linear in t if chaotic.
    pub log_growth: f64,
}

fn convergence(times: &[f64], lambda: &[f64], t_end: f64) -> Convergence {
    let window_start = 0.8 * t_end;
    let last = *lambda.last().unwrap_or(&0.0);
    let (mut lo, mut hi) = (last, last);
    for (t, l) in times.iter().zip(lambda) {
        if *t >= window_start {
            lo = lo.min(*l);
            hi = hi.max(*l);
        }
    }
    let half = times
        .iter()
        .position(|t| *t >= 0.5 * t_end)
        .map(|i| lambda[i])
        .unwrap_or(last);
    Convergence {
        window_start_s: window_start,
        min_per_s: lo,
        max_per_s: hi,
        spread_per_s: hi - lo,
        relative_spread: (hi - lo) / last.abs(),
        lyapunov_at_half_time_per_s: half,
        half_time_ratio: last / half,
        log_growth: last * t_end,
    }
}

/// The maximal Lyapunov exponent of one run: the `limb chaos --json` contract
/// (`lyapunov_max_per_s`, `classification`, `t_end_s`, and the rest).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LyapunovReport {
    /// lambda_max(t_end) (1/s).
    pub lyapunov_max_per_s: f64,
    /// Regular or chaotic, by [`LyapunovReport::criterion`].
    pub classification: Classification,
    /// Integration time (s).
    pub t_end_s: f64,
    /// The threshold the exponent was compared with (1/s).
    pub threshold_per_s: f64,
    /// The classification with the numbers it rests on.
    pub criterion: Verdict,
    /// Renormalisation interval tau (s).
    pub renormalisation_interval_s: f64,
    /// The integrator.
    pub method: Method,
    /// Initial state (theta_1..N in rad, omega_1..N in rad/s).
    pub initial_state: Vec<f64>,
    /// Initial tangent vector (normalised).
    pub initial_tangent: Vec<f64>,
    /// Convergence of lambda(t).
    pub convergence: Convergence,
    /// lambda(t) at every renormalisation (for plotting).
    pub running: Vec<RunningEstimate>,
    /// max |H(t) - H(0)| / (H(0) - V(q = 0)) at the renormalisations (dimensionless):
    /// the integration accuracy the exponent rests on.
    pub energy_drift: f64,
    /// Work of the integration (summed over the intervals).
    pub stats: Stats,
}

/// The maximal Lyapunov exponent of `model` from `x0` = (theta, omega) (rad, rad/s) by
/// Benettin's method with one tangent vector; see the module documentation.
pub fn lyapunov_max<D: Dynamics>(
    model: &D,
    x0: &[f64],
    options: &LyapunovOptions,
) -> Result<LyapunovReport, ChaosError> {
    options.criterion.validate()?;
    let n = 2 * model.dof();
    let tangent = match &options.initial_tangent {
        Some(v) if v.len() != n => {
            return Err(ChaosError::DimensionMismatch {
                what: "initial tangent",
                expected: n,
                found: v.len(),
            })
        }
        Some(v) => v.clone(),
        None => default_tangent(n),
    };
    let run = benettin(
        model,
        x0,
        &tangent,
        options.t_end_s,
        options.renormalisation_interval_s,
        options.method,
        &options.integrator,
    )?;
    let lambda: Vec<f64> = run.running.iter().map(|r| r[0]).collect();
    let last = run.log_sums[0] / run.t_end;
    let verdict = options.criterion.classify(last, run.t_end);
    let norm = tangent.iter().map(|x| x * x).sum::<f64>().sqrt();
    Ok(LyapunovReport {
        lyapunov_max_per_s: last,
        classification: verdict.classification,
        t_end_s: run.t_end,
        threshold_per_s: verdict.threshold_per_s,
        criterion: verdict,
        renormalisation_interval_s: options.renormalisation_interval_s,
        method: options.method,
        initial_state: x0.to_vec(),
        initial_tangent: tangent.iter().map(|x| x / norm).collect(),
        convergence: convergence(&run.times, &lambda, run.t_end),
        running: run
            .times
            .iter()
            .zip(&lambda)
            .map(|(&t_s, &lyapunov_per_s)| RunningEstimate {
                t_s,
                lyapunov_per_s,
            })
            .collect(),
        energy_drift: run.energy_drift,
        stats: run.stats,
    })
}

// ---------------------------------------------------------------------------------
// Spectrum
// ---------------------------------------------------------------------------------

/// The running spectrum at one renormalisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpectrumEstimate {
    /// Time (s).
    pub t_s: f64,
    /// lambda_1(t) >= ... (in the order of the Gram-Schmidt columns) (1/s).
    pub exponents_per_s: Vec<f64>,
}

/// The full Lyapunov spectrum of one run (2N tangent vectors, QR at every
/// renormalisation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpectrumReport {
    /// lambda_1..lambda_2N at t_end (1/s), in the Gram-Schmidt order (largest first).
    pub exponents_per_s: Vec<f64>,
    /// lambda_i + lambda_{2N+1-i}, i = 1..N (1/s): zero for a Hamiltonian system, up to
    /// finite-time and integration error.
    pub pair_sums_per_s: Vec<f64>,
    /// max_i |pair sum_i| / |lambda_1| (dimensionless).
    pub max_relative_pair_sum: f64,
    /// Sum of all exponents (1/s): O(1/t) in (q, w) coordinates (see the module docs).
    pub sum_per_s: f64,
    /// Integration time (s).
    pub t_end_s: f64,
    /// Renormalisation interval (s).
    pub renormalisation_interval_s: f64,
    /// The integrator.
    pub method: Method,
    /// Initial state.
    pub initial_state: Vec<f64>,
    /// The largest exponent classified by the run's criterion.
    pub criterion: Verdict,
    /// The spectrum at every renormalisation.
    pub running: Vec<SpectrumEstimate>,
    /// Energy drift, as in [`LyapunovReport::energy_drift`].
    pub energy_drift: f64,
    /// Work of the integration.
    pub stats: Stats,
}

/// The full spectrum of `model` from `x0`: 2N tangent vectors starting from the
/// identity, re-orthonormalised by modified Gram-Schmidt every
/// `renormalisation_interval_s` (`initial_tangent` is not used).
pub fn lyapunov_spectrum<D: Dynamics>(
    model: &D,
    x0: &[f64],
    options: &LyapunovOptions,
) -> Result<SpectrumReport, ChaosError> {
    options.criterion.validate()?;
    let n = 2 * model.dof();
    let mut basis = vec![0.0; n * n];
    for j in 0..n {
        basis[j * n + j] = 1.0;
    }
    let run = benettin(
        model,
        x0,
        &basis,
        options.t_end_s,
        options.renormalisation_interval_s,
        options.method,
        &options.integrator,
    )?;
    let exponents: Vec<f64> = run.log_sums.iter().map(|s| s / run.t_end).collect();
    let pair_sums: Vec<f64> = (0..n / 2)
        .map(|i| exponents[i] + exponents[n - 1 - i])
        .collect();
    let max_rel = pair_sums.iter().fold(0.0f64, |m, s| m.max(s.abs())) / exponents[0].abs();
    Ok(SpectrumReport {
        pair_sums_per_s: pair_sums,
        max_relative_pair_sum: max_rel,
        sum_per_s: exponents.iter().sum(),
        t_end_s: run.t_end,
        renormalisation_interval_s: options.renormalisation_interval_s,
        method: options.method,
        initial_state: x0.to_vec(),
        criterion: options.criterion.classify(exponents[0], run.t_end),
        running: run
            .times
            .iter()
            .zip(run.running)
            .map(|(&t_s, exponents_per_s)| SpectrumEstimate {
                t_s,
                exponents_per_s,
            })
            .collect(),
        exponents_per_s: exponents,
        energy_drift: run.energy_drift,
        stats: run.stats,
    })
}

// ---------------------------------------------------------------------------------
// Poincare section
// ---------------------------------------------------------------------------------

/// Options of [`poincare_section`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PoincareOptions {
    /// Integration time (s), > 0. Default 1000 s.
    pub t_end_s: f64,
    /// The integrator. Default [`DEFAULT_METHOD`].
    pub method: Method,
    /// Step-loop options.
    pub integrator: Options,
    /// Time tolerance (s) of the crossing location. Default 1e-12 s.
    pub time_tolerance_s: f64,
}

impl Default for PoincareOptions {
    fn default() -> Self {
        PoincareOptions {
            t_end_s: 1000.0,
            method: DEFAULT_METHOD,
            integrator: Options {
                max_steps: 100_000_000,
                ..Options::default()
            },
            time_tolerance_s: EventDetector::DEFAULT_TIME_TOLERANCE,
        }
    }
}

/// One crossing of the section.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoincarePoint {
    /// Time of the crossing (s).
    pub t_s: f64,
    /// theta1 on the dense output at `t_s` (rad): zero to the location tolerance.
    pub theta1_rad: f64,
    /// omega1 there (rad/s), > 0.
    pub omega1_rad_per_s: f64,
    /// theta2 (rad), the section's abscissa.
    pub theta2_rad: f64,
    /// omega2 (rad/s), the section's ordinate.
    pub omega2_rad_per_s: f64,
}

/// The crossings of theta1 = 0 with omega1 > 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoincareSection {
    /// The section in words.
    pub section: String,
    /// The crossings in time order.
    pub points: Vec<PoincarePoint>,
    /// Integration time (s).
    pub t_end_s: f64,
    /// Initial state.
    pub initial_state: Vec<f64>,
    /// The integrator.
    pub method: Method,
    /// Work of the integration.
    pub stats: Stats,
}

/// The Poincare section theta1 = 0, omega1 > 0 of the run from `x0` (rad, rad/s),
/// crossings located on the dense output.
pub fn poincare_section<D: Dynamics>(
    model: &D,
    x0: &[f64],
    options: &PoincareOptions,
) -> Result<PoincareSection, ChaosError> {
    let dof = model.dof();
    if dof < 2 {
        return Err(ChaosError::TooFewSegments(dof));
    }
    if x0.len() != 2 * dof {
        return Err(ChaosError::DimensionMismatch {
            what: "initial state",
            expected: 2 * dof,
            found: x0.len(),
        });
    }
    check_end(options.t_end_s)?;
    let system = FirstOrder(model);
    let mut events = EventDetector::new(vec![Event::zero_of(0)
        .rising()
        .named("theta1 = 0, omega1 > 0")])
    .with_time_tolerance(options.time_tolerance_s)?;
    let out = integrate(
        &system,
        options.method,
        0.0,
        x0,
        options.t_end_s,
        &options.integrator,
        &mut events,
    )?;
    let points = events
        .hits()
        .iter()
        .filter(|h| h.direction == Direction::Rising && h.x[dof] > 0.0)
        .map(|h| PoincarePoint {
            t_s: h.t,
            theta1_rad: h.x[0],
            omega1_rad_per_s: h.x[dof],
            theta2_rad: h.x[1],
            omega2_rad_per_s: h.x[dof + 1],
        })
        .collect();
    Ok(PoincareSection {
        section: "theta1 = 0 rad, omega1 > 0".to_string(),
        points,
        t_end_s: out.t,
        initial_state: x0.to_vec(),
        method: options.method,
        stats: out.stats,
    })
}

// ---------------------------------------------------------------------------------
// Sweep
// ---------------------------------------------------------------------------------

/// Options of [`lyapunov_sweep`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SweepOptions {
    /// First initial angle (rad).
    pub theta_start_rad: f64,
    /// Last initial angle (rad), included.
    pub theta_end_rad: f64,
    /// Number of angles, >= 1, equally spaced from start to end inclusive (1: start
    /// only).
    pub steps: usize,
    /// Initial angular velocity of every segment (rad/s). Default 0.1 (the paper's).
    pub omega_rad_per_s: f64,
    /// Options of each run. Default: [`LyapunovOptions::default`] with [`SWEEP_METHOD`].
    pub lyapunov: LyapunovOptions,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            theta_start_rad: 5f64.to_radians(),
            theta_end_rad: 90f64.to_radians(),
            steps: 18,
            omega_rad_per_s: 0.1,
            lyapunov: LyapunovOptions::default().with_method(SWEEP_METHOD),
        }
    }
}

impl SweepOptions {
    /// `steps` angles from `theta_start` to `theta_end` (rad, inclusive), the other
    /// options at their defaults.
    pub fn over(theta_start: f64, theta_end: f64, steps: usize) -> Self {
        SweepOptions {
            theta_start_rad: theta_start,
            theta_end_rad: theta_end,
            steps,
            ..SweepOptions::default()
        }
    }

    /// The initial angles (rad).
    pub fn angles(&self) -> Vec<f64> {
        let (a, b, m) = (self.theta_start_rad, self.theta_end_rad, self.steps);
        (0..m)
            .map(|i| {
                if m == 1 {
                    a
                } else {
                    a + (b - a) * i as f64 / (m - 1) as f64
                }
            })
            .collect()
    }

    /// The initial state for angle `theta` (rad) of a chain of `dof` segments.
    pub fn initial_state(&self, theta: f64, dof: usize) -> Vec<f64> {
        let mut x = vec![theta; dof];
        x.resize(2 * dof, self.omega_rad_per_s);
        x
    }
}

/// One angle of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// theta_i(0) of every segment (rad).
    pub theta_rad: f64,
    /// lambda_max(t_end) (1/s).
    pub lyapunov_max_per_s: f64,
    /// Regular or chaotic, by the sweep's criterion.
    pub classification: Classification,
    /// Convergence of lambda(t) over the last 20 % (1/s).
    pub spread_per_s: f64,
    /// Energy drift of the run (dimensionless).
    pub energy_drift: f64,
}

/// lambda_max against the initial angle: the `limb chaos --sweep --json` contract
/// (`{"sweep": [{"theta_rad", "lyapunov_max_per_s", "classification"}, ...]}`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepReport {
    /// One row per angle, in increasing order of the index (start to end).
    pub sweep: Vec<SweepRow>,
    /// Initial angular velocity of every segment (rad/s).
    pub omega_rad_per_s: f64,
    /// Integration time of every run (s).
    pub t_end_s: f64,
    /// Renormalisation interval (s).
    pub renormalisation_interval_s: f64,
    /// The integrator.
    pub method: Method,
    /// The threshold (1/s), the same for every row (same t_end).
    pub threshold_per_s: f64,
    /// The rule in words.
    pub rule: String,
    /// Work of all runs.
    pub stats: Stats,
}

/// lambda_max for each angle of `sweep.angles()`, in parallel on rayon's global pool
/// (all cores). `progress(finished, total)` is called (from worker threads) after each
/// angle.
pub fn lyapunov_sweep<D, P>(
    model: &D,
    sweep: &SweepOptions,
    progress: P,
) -> Result<SweepReport, ChaosError>
where
    D: Dynamics + Sync,
    P: Fn(usize, usize) + Sync,
{
    if sweep.steps == 0 || sweep.steps > MAX_SWEEP_STEPS {
        return Err(invalid(
            "steps",
            sweep.steps as f64,
            "an integer from 1 to 10^5",
        ));
    }
    if !(sweep.theta_start_rad.is_finite() && sweep.theta_end_rad.is_finite()) {
        return Err(invalid(
            "theta",
            if sweep.theta_start_rad.is_finite() {
                sweep.theta_end_rad
            } else {
                sweep.theta_start_rad
            },
            "finite angles (rad)",
        ));
    }
    if !sweep.omega_rad_per_s.is_finite() {
        return Err(invalid(
            "omega_rad_per_s",
            sweep.omega_rad_per_s,
            "a finite rate (rad/s)",
        ));
    }
    check_times(
        sweep.lyapunov.t_end_s,
        sweep.lyapunov.renormalisation_interval_s,
    )?;
    sweep.lyapunov.criterion.validate()?;
    let angles = sweep.angles();
    let total = angles.len();
    let done = AtomicUsize::new(0);
    let dof = model.dof();
    let results: Result<Vec<(SweepRow, Stats)>, ChaosError> = angles
        .par_iter()
        .map(|&theta| {
            let x0 = sweep.initial_state(theta, dof);
            let r = lyapunov_max(model, &x0, &sweep.lyapunov);
            let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(finished, total);
            let r = r?;
            Ok((
                SweepRow {
                    theta_rad: theta,
                    lyapunov_max_per_s: r.lyapunov_max_per_s,
                    classification: r.classification,
                    spread_per_s: r.convergence.spread_per_s,
                    energy_drift: r.energy_drift,
                },
                r.stats,
            ))
        })
        .collect();
    let results = results?;
    let mut stats = Stats::default();
    results.iter().for_each(|(_, s)| stats += s);
    let t_end = sweep.lyapunov.t_end_s;
    Ok(SweepReport {
        sweep: results.into_iter().map(|(row, _)| row).collect(),
        omega_rad_per_s: sweep.omega_rad_per_s,
        t_end_s: t_end,
        renormalisation_interval_s: sweep.lyapunov.renormalisation_interval_s,
        method: sweep.lyapunov.method,
        threshold_per_s: sweep.lyapunov.criterion.threshold_per_s(t_end),
        rule: sweep.lyapunov.criterion.rule(),
        stats,
    })
}

// ---------------------------------------------------------------------------------
// The rule of a verdict at other times, and one run analysed three ways at once
// ---------------------------------------------------------------------------------

impl Verdict {
    /// The criterion this verdict applied.
    pub fn criterion(&self) -> Criterion {
        Criterion {
            factor: self.factor,
            reference_time_s: self.reference_time_s,
        }
    }

    /// The threshold (1/s) of the same rule for a run of length `t` (s): the curve a
    /// running estimate lambda(t) is compared with.
    pub fn threshold_at(&self, t: f64) -> f64 {
        self.criterion().threshold_per_s(t)
    }

    /// The threshold as a function of t with the rule's numbers,
    /// `factor ln(1 + t / t_ref) / t`, e.g. `10 ln(1 + t / 1 s) / t`.
    pub fn formula(&self) -> String {
        format!(
            "{} ln(1 + t / {} s) / t",
            self.factor, self.reference_time_s
        )
    }
}

/// One run analysed by [`analyse_run`]: each part has its own result, so that an error
/// can say which computation failed.
#[derive(Clone, Debug)]
pub struct RunAnalysis {
    /// The maximal exponent ([`lyapunov_max`]).
    pub report: Result<LyapunovReport, ChaosError>,
    /// The spectrum ([`lyapunov_spectrum`]), if asked for.
    pub spectrum: Option<Result<SpectrumReport, ChaosError>>,
    /// The Poincare section ([`poincare_section`]), if asked for.
    pub section: Option<Result<PoincareSection, ChaosError>>,
}

/// The maximal exponent of `model` from `x0`, and optionally its spectrum and Poincare
/// section: three independent integrations, run in parallel (rayon).
pub fn analyse_run<D: Dynamics + Sync>(
    model: &D,
    x0: &[f64],
    options: &LyapunovOptions,
    spectrum: bool,
    poincare: Option<&PoincareOptions>,
) -> RunAnalysis {
    let ((report, spectrum), section) = rayon::join(
        || {
            rayon::join(
                || lyapunov_max(model, x0, options),
                || spectrum.then(|| lyapunov_spectrum(model, x0, options)),
            )
        },
        || poincare.map(|p| poincare_section(model, x0, p)),
    );
    RunAnalysis {
        report,
        spectrum,
        section,
    }
}

#[cfg(test)]
mod verdict_rule_tests {
    use super::*;

    #[test]
    fn the_default_threshold_at_1000_s_is_the_hand_computed_value() {
        // 10 ln(1 + 1000 / 1) / 1000 = 10 * 6.90875477931522 / 1000.
        let v = Criterion::default().classify(0.05, 1000.0);
        assert!((v.threshold_per_s - 0.0690875477931522).abs() < 1e-15);
        assert_eq!(v.classification, Classification::Regular);
        assert_eq!(
            Criterion::default().classify(0.0691, 1000.0).classification,
            Classification::Chaotic
        );
        // At 100 s: 10 ln(101) / 100 = 0.461512051684126.
        assert!((v.threshold_at(100.0) - 0.461512051684126).abs() < 1e-14);
        assert_eq!(v.threshold_at(1000.0), v.threshold_per_s);
        assert_eq!(v.formula(), "10 ln(1 + t / 1 s) / t");
        let other = Criterion {
            factor: 5.0,
            reference_time_s: 2.0,
        }
        .classify(0.0, 10.0);
        assert_eq!(other.formula(), "5 ln(1 + t / 2 s) / t");
        assert!((other.threshold_at(10.0) - 5.0 * 6f64.ln() / 10.0).abs() < 1e-15);
    }
}
