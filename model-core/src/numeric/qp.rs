//! One trust-region Gauss-Newton step as a convex QP, solved with Clarabel.
//!
//! At the current unknowns x (n components, each in its own unit: rad, rad/s, N m, ...)
//! with residuals r (m) and Jacobian J (m x n), the step d minimises the Gauss-Newton
//! model
//!
//! ```text
//! 0.5 || r + J d ||^2
//! subject to  lo <= x + d <= hi                (box bounds on the unknowns)
//!             lo_k <= a_k . (x + d) <= hi_k    (linear rows, e.g. the knee flexion)
//!             || D d ||_inf <= Delta           (the trust region)
//!             d_j = 0 for fixed unknowns
//! ```
//!
//! **Why a box trust region** (and not the ellipsoid ||D d||_2 <= Delta, a second-order
//! cone): with the infinity norm every constraint is linear, so the subproblem stays a
//! QP in Clarabel's nonnegative cone; the trust box and the bounds combine per unknown
//! into one interval, so an active row is either a bound or the trust region, never a
//! mixture, and the report of what stops a fit ("theta1 at its upper bound") reads off
//! the solution directly. The ellipsoid's rotation invariance buys nothing here: the
//! unknowns have different units anyway, which the scaling D (1 / width of each box by
//! default, see [`trust_region`](super::trust_region)) takes care of.
//!
//! **Conditioning.** The QP is posed in u = D d / Delta, so that the trust box is the
//! unit box, with the objective 0.5 u^T P u + q^T u (P = A^T A, q = A^T r, A the
//! Jacobian in u) scaled so that max(|P|, |q|) = 1: its variation over the feasible set
//! is then of order one whatever the size of the residuals or of the radius, so
//! Clarabel's tolerances (1e-10) resolve the step both near convergence (tiny residuals)
//! and deep in a shrunken trust region (tiny radius). Two other forms failed on the
//! leg: normalised by ||r||^2 only (P up to 1e4 times q), Clarabel stopped with
//! "insufficient progress"; in least-squares form (r + J d as extra variables tied by
//! equality rows, which avoids squaring J's condition number) the objective carries the
//! constant 0.5 ||r||^2, and with a small trust region Clarabel's relative gap
//! tolerance then left the step a factor 4 short of the trust boundary, so the radius
//! never grew back. The Jacobians here are 2 x 4 and well scaled: squaring is harmless.
//! A damping 1e-9 max_i P_ii |u|^2 makes the minimiser unique when J has a null space
//! (two residuals, four unknowns), choosing the smallest scaled step. Rows the trust
//! box cannot reach are left out (a right-hand side of 1e9 beside the box's 1 wrecks
//! Clarabel's scaling when the radius is tiny).
//!
//! **Strict feasibility.** An interior-point solution meets `A x <= b` only to its
//! feasibility tolerance, so each inequality row is imposed a margin of
//! 1e-9 (1 + |bound|) inside its bound (at most a quarter of the row's width; a point
//! already inside that band may stay where it is, so a small trust region never makes
//! the QP infeasible). The step is then clipped exactly into the box, and unknowns at a
//! tight bound are put exactly on it. The iterates therefore satisfy every bound and
//! row exactly (the knee is never hyperextended by a round-off).
//!
//! Clarabel's failures (infeasible, iteration or time limit, numerical error, lack of
//! progress) come back as [`QpError`], never as a panic.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::NonnegativeConeT,
};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Which side of a range a bound or row sits at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// At its lower end.
    Lower,
    /// At its upper end.
    Upper,
}

/// A linear inequality `lower <= coefficients . x <= upper` on the unknowns (either end
/// may be infinite, `lower < upper`). The knee flexion theta1 - theta2 in [0, 70 deg]
/// is the row (1, -1, 0, 0) with the range [0, 1.2217] rad.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearConstraint {
    /// A name for reports, e.g. `"knee flexion"`.
    pub name: String,
    /// One coefficient per unknown.
    pub coefficients: Vec<f64>,
    /// Lower end (unit of the row's quantity), `-inf` for none.
    pub lower: f64,
    /// Upper end, `+inf` for none.
    pub upper: f64,
}

/// The feasible set of the unknowns: a box and linear rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Constraints {
    /// Lower bounds, one per unknown (`-inf` for none).
    pub lower: Vec<f64>,
    /// Upper bounds (`+inf` for none).
    pub upper: Vec<f64>,
    /// Linear rows.
    pub rows: Vec<LinearConstraint>,
}

impl Constraints {
    /// No constraints on `n` unknowns.
    pub fn unbounded(n: usize) -> Self {
        Constraints {
            lower: vec![f64::NEG_INFINITY; n],
            upper: vec![f64::INFINITY; n],
            rows: Vec::new(),
        }
    }

    /// Box bounds only.
    pub fn boxed(lower: Vec<f64>, upper: Vec<f64>) -> Self {
        Constraints {
            lower,
            upper,
            rows: Vec::new(),
        }
    }

    /// Adds the row `lower <= coefficients . x <= upper`.
    pub fn with_row(
        mut self,
        name: impl Into<String>,
        coefficients: Vec<f64>,
        lower: f64,
        upper: f64,
    ) -> Self {
        self.rows.push(LinearConstraint {
            name: name.into(),
            coefficients,
            lower,
            upper,
        });
        self
    }

    /// Number of unknowns.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    /// Checks the shapes and that every range is non-empty (`lower <= upper` for the
    /// box, `lower < upper` for rows; no NaN).
    pub fn validate(&self) -> Result<(), QpError> {
        let n = self.lower.len();
        let bad = |s: String| Err(QpError::InvalidInput(s));
        if self.upper.len() != n {
            return bad(format!(
                "{} lower bounds but {} upper bounds",
                n,
                self.upper.len()
            ));
        }
        for j in 0..n {
            let (lo, hi) = (self.lower[j], self.upper[j]);
            if lo.is_nan()
                || hi.is_nan()
                || lo > hi
                || lo == f64::INFINITY
                || hi == f64::NEG_INFINITY
            {
                return bad(format!("empty bound on unknown {j}: [{lo}, {hi}]"));
            }
        }
        for (k, row) in self.rows.iter().enumerate() {
            if row.coefficients.len() != n {
                return bad(format!(
                    "row {k} (`{}`) has {} coefficients for {n} unknowns",
                    row.name,
                    row.coefficients.len()
                ));
            }
            if !row.coefficients.iter().all(|c| c.is_finite()) {
                return bad(format!(
                    "row {k} (`{}`) has a non-finite coefficient",
                    row.name
                ));
            }
            if row.lower.is_nan() || row.upper.is_nan() || row.lower >= row.upper {
                return bad(format!(
                    "row {k} (`{}`) has an empty range [{}, {}]",
                    row.name, row.lower, row.upper
                ));
            }
        }
        Ok(())
    }

    /// `x` clipped into the box.
    pub fn clamp(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(&v, (&lo, &hi))| v.clamp(lo, hi))
            .collect()
    }

    /// The largest violation of any bound or row at `x` (0 when feasible), in the unit
    /// of the violated quantity.
    pub fn violation(&self, x: &[f64]) -> f64 {
        let mut v = 0.0f64;
        for ((&xi, &lo), &hi) in x.iter().zip(&self.lower).zip(&self.upper) {
            v = v.max(lo - xi).max(xi - hi);
        }
        for row in &self.rows {
            let a = dot(&row.coefficients, x);
            v = v.max(row.lower - a).max(a - row.upper);
        }
        v
    }
}

/// The trust region ||D d||_inf <= radius: `scale` holds D (one positive factor per
/// unknown, 1 / unit), `radius` is dimensionless.
#[derive(Clone, Copy, Debug)]
pub struct TrustRegion<'a> {
    /// Delta (> 0).
    pub radius: f64,
    /// D, one positive finite entry per unknown.
    pub scale: &'a [f64],
}

/// A bound that is tight at the step's end point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActiveBound {
    /// Index of the unknown.
    pub index: usize,
    /// Which bound.
    pub side: Side,
    /// The bound's value (unit of the unknown).
    pub value: f64,
    /// Lagrange multiplier: the rate at which the cost 0.5 ||r||^2 of the model would
    /// fall per unit the bound were relaxed (>= 0; > 0 means the bound blocks descent).
    pub multiplier: f64,
}

/// A linear row that is tight at the step's end point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActiveRow {
    /// Index in [`Constraints::rows`].
    pub index: usize,
    /// Its name.
    pub name: String,
    /// Which end of its range.
    pub side: Side,
    /// That end's value.
    pub value: f64,
    /// Lagrange multiplier, as for [`ActiveBound::multiplier`].
    pub multiplier: f64,
}

/// Bounds and rows tight at the end point of a step: slack below 1e-7 of the trust
/// radius (in the scaled unknowns).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ActiveSet {
    /// Tight bounds.
    pub bounds: Vec<ActiveBound>,
    /// Tight rows.
    pub rows: Vec<ActiveRow>,
}

impl ActiveSet {
    /// True when nothing is tight.
    pub fn is_empty(&self) -> bool {
        self.bounds.is_empty() && self.rows.is_empty()
    }
}

/// One solved step.
#[derive(Clone, Debug, PartialEq)]
pub struct QpStep {
    /// The step d (n components; 0 for fixed unknowns), with x + d inside the box.
    pub step: Vec<f64>,
    /// Reduction of the Gauss-Newton model, 0.5 ||r||^2 - 0.5 ||r + J d||^2 (>= 0 up to
    /// the QP's accuracy).
    pub predicted_reduction: f64,
    /// ||D d||_inf (dimensionless, compare with the radius).
    pub scaled_norm: f64,
    /// The trust-region box is tight for some unknown.
    pub at_trust_boundary: bool,
    /// Bounds and rows tight at x + d.
    pub active: ActiveSet,
    /// Clarabel's interior-point iterations.
    pub iterations: u32,
    /// Clarabel stopped at its reduced tolerances (`AlmostSolved`).
    pub reduced_accuracy: bool,
}

/// Why a QP step could not be computed. The Clarabel variants carry its own status.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum QpError {
    /// Shapes, NaNs or empty ranges in the input.
    #[error("invalid QP input: {0}")]
    InvalidInput(String),
    /// Clarabel refused the problem data or settings.
    #[error("Clarabel rejected the problem: {0}")]
    Setup(String),
    /// The constraints (with the trust region) admit no point (Clarabel
    /// `PrimalInfeasible`, or `AlmostPrimalInfeasible` when `almost`).
    #[error("the constraints are infeasible{}", if *almost { " (to reduced accuracy)" } else { "" })]
    Infeasible {
        /// Certified only to Clarabel's reduced tolerances.
        almost: bool,
    },
    /// The QP is unbounded below (Clarabel `DualInfeasible`): impossible with a trust
    /// region in exact arithmetic, so a breakdown of Clarabel's numerics.
    #[error("the QP is unbounded{}", if *almost { " (to reduced accuracy)" } else { "" })]
    Unbounded {
        /// Certified only to reduced tolerances.
        almost: bool,
    },
    /// Clarabel's iteration limit.
    #[error("Clarabel reached its iteration limit ({iterations} iterations)")]
    MaxIterations {
        /// Iterations done.
        iterations: u32,
    },
    /// Clarabel's time limit.
    #[error("Clarabel reached its time limit")]
    MaxTime,
    /// Clarabel stopped on a numerical error (e.g. a singular KKT system).
    #[error("Clarabel stopped on a numerical error")]
    NumericalError,
    /// Clarabel stopped for lack of progress.
    #[error("Clarabel stopped for lack of progress")]
    InsufficientProgress,
    /// Any other status (unsolved, callback).
    #[error("Clarabel ended with status {0}")]
    Other(String),
}

/// Relative damping mu / max_i P_ii of the scaled QP (see the module docs).
const DAMPING: f64 = 1e-9;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// What a QP row stands for, to map Clarabel's slacks and multipliers back.
#[derive(Clone, Copy, Debug)]
enum RowKind {
    /// Box row of unknown `j`: the bound when `bound`, else the trust region.
    Box { j: usize, side: Side, bound: bool },
    /// Linear row `k`.
    Linear { k: usize, side: Side },
}

/// Rows of the scaled QP `G u <= h`, with for each the factor rho such that the scaled
/// row is rho times the physical one (for the multipliers).
struct Rows {
    g: Vec<Vec<f64>>,
    h: Vec<f64>,
    kind: Vec<RowKind>,
    rho: Vec<f64>,
}

/// Margin by which inequality rows are imposed inside their bound (see module docs).
fn margin(bound: f64, width: f64) -> f64 {
    (1e-9 * (1.0 + bound.abs())).min(0.25 * width)
}

fn check_common(
    x: &[f64],
    constraints: &Constraints,
    free: &[bool],
    trust: &TrustRegion<'_>,
) -> Result<(), QpError> {
    constraints.validate()?;
    let n = constraints.dim();
    let bad = |s: String| Err(QpError::InvalidInput(s));
    if x.len() != n || free.len() != n || trust.scale.len() != n {
        return bad(format!(
            "lengths disagree: x {}, free mask {}, scale {}, constraints {n}",
            x.len(),
            free.len(),
            trust.scale.len()
        ));
    }
    if !x.iter().all(|v| v.is_finite()) {
        return bad("x is not finite".into());
    }
    if !trust.scale.iter().all(|d| d.is_finite() && *d > 0.0) {
        return bad("the trust-region scale must be positive and finite".into());
    }
    if !(trust.radius.is_finite() && trust.radius > 0.0) {
        return bad(format!(
            "trust radius {} must be finite and > 0",
            trust.radius
        ));
    }
    Ok(())
}

/// Assembles the rows in u = D d / Delta over the free unknowns `fi`.
fn build_rows(x: &[f64], constraints: &Constraints, fi: &[usize], trust: &TrustRegion<'_>) -> Rows {
    let k = fi.len();
    let delta = trust.radius;
    let mut rows = Rows {
        g: Vec::new(),
        h: Vec::new(),
        kind: Vec::new(),
        rho: Vec::new(),
    };
    for (a, &j) in fi.iter().enumerate() {
        let dj = trust.scale[j];
        let rho = dj / delta;
        // Upper: u_a <= min(1, D (hi - x) / Delta).
        let to_hi = (constraints.upper[j] - x[j]) * rho;
        let (ub, ub_is_bound) = if to_hi < 1.0 {
            (to_hi, true)
        } else {
            (1.0, false)
        };
        let mut e = vec![0.0; k];
        e[a] = 1.0;
        rows.g.push(e.clone());
        rows.h.push(ub);
        rows.kind.push(RowKind::Box {
            j,
            side: Side::Upper,
            bound: ub_is_bound,
        });
        rows.rho.push(rho);
        // Lower: -u_a <= -max(-1, D (lo - x) / Delta).
        let to_lo = (constraints.lower[j] - x[j]) * rho;
        let (lb, lb_is_bound) = if to_lo > -1.0 {
            (to_lo, true)
        } else {
            (-1.0, false)
        };
        e[a] = -1.0;
        rows.g.push(e);
        rows.h.push(-lb);
        rows.kind.push(RowKind::Box {
            j,
            side: Side::Lower,
            bound: lb_is_bound,
        });
        rows.rho.push(rho);
    }
    for (kk, row) in constraints.rows.iter().enumerate() {
        let coef: Vec<f64> = fi
            .iter()
            .map(|&j| row.coefficients[j] / trust.scale[j])
            .collect();
        if coef.iter().all(|c| *c == 0.0) {
            // Only fixed unknowns: a constant the caller checks.
            continue;
        }
        let ax = dot(&row.coefficients, x);
        let width = row.upper - row.lower;
        // A row farther than the trust box reaches (|u| <= 1) cannot be active: leave
        // it out, since a right-hand side of 1e9 beside the box's 1 (a tiny radius)
        // wrecks Clarabel's scaling.
        let reach: f64 = coef.iter().map(|c| c.abs()).sum::<f64>() * delta;
        // The margin is asked only as far as x already keeps it: a point inside the
        // band (or on the row) may stay where it is, so that a small trust region never
        // makes the QP infeasible; a point outside the row must come back to it.
        if row.upper.is_finite() && row.upper - ax <= 2.0 * reach {
            let b = (row.upper - margin(row.upper, width)).max(ax.min(row.upper));
            rows.g.push(coef.clone());
            rows.h.push((b - ax) / delta);
            rows.kind.push(RowKind::Linear {
                k: kk,
                side: Side::Upper,
            });
            rows.rho.push(1.0 / delta);
        }
        if row.lower.is_finite() && ax - row.lower <= 2.0 * reach {
            let b = (row.lower + margin(row.lower, width)).min(ax.max(row.lower));
            rows.g.push(coef.iter().map(|c| -c).collect());
            rows.h.push((ax - b) / delta);
            rows.kind.push(RowKind::Linear {
                k: kk,
                side: Side::Lower,
            });
            rows.rho.push(1.0 / delta);
        }
    }
    rows
}

/// Dense column-major CSC of `m` (rows x cols) keeping entries with `keep(i, j)`.
fn csc(
    rows: usize,
    cols: usize,
    at: impl Fn(usize, usize) -> f64,
    upper_only: bool,
) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(cols + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..cols {
        let last = if upper_only { (j + 1).min(rows) } else { rows };
        for i in 0..last {
            let v = at(i, j);
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(nzval.len());
    }
    CscMatrix::new(rows, cols, colptr, rowval, nzval)
}

/// Solution of the scaled QP.
struct Solved {
    u: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    iterations: u32,
    reduced_accuracy: bool,
}

/// Minimises 0.5 u^T P u + q^T u subject to G u <= h (Clarabel's nonnegative cone).
fn clarabel_solve(p: &DMatrix<f64>, q: &[f64], rows: &Rows) -> Result<Solved, QpError> {
    let k = q.len();
    let mi = rows.h.len();
    if !p.iter().chain(q).chain(&rows.h).all(|v| v.is_finite())
        || !rows.g.iter().flatten().all(|v| v.is_finite())
    {
        return Err(QpError::InvalidInput(
            "the QP data are not finite (residuals, Jacobian or bounds)".into(),
        ));
    }
    let pm = csc(k, k, |i, j| p[(i, j)], true);
    let gm = csc(mi, k, |i, j| rows.g[i][j], false);
    let settings = DefaultSettings::<f64> {
        verbose: false,
        max_iter: 200,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        ..DefaultSettings::default()
    };
    let cones = [NonnegativeConeT(mi)];
    let mut solver = DefaultSolver::new(&pm, q, &gm, &rows.h, &cones, settings)
        .map_err(|e| QpError::Setup(e.to_string()))?;
    solver.solve();
    let sol = &solver.solution;
    let reduced_accuracy = match sol.status {
        SolverStatus::Solved => false,
        SolverStatus::AlmostSolved => true,
        SolverStatus::PrimalInfeasible => return Err(QpError::Infeasible { almost: false }),
        SolverStatus::AlmostPrimalInfeasible => return Err(QpError::Infeasible { almost: true }),
        SolverStatus::DualInfeasible => return Err(QpError::Unbounded { almost: false }),
        SolverStatus::AlmostDualInfeasible => return Err(QpError::Unbounded { almost: true }),
        SolverStatus::MaxIterations => {
            return Err(QpError::MaxIterations {
                iterations: sol.iterations,
            })
        }
        SolverStatus::MaxTime => return Err(QpError::MaxTime),
        SolverStatus::NumericalError => return Err(QpError::NumericalError),
        SolverStatus::InsufficientProgress => return Err(QpError::InsufficientProgress),
        other => return Err(QpError::Other(format!("{other:?}"))),
    };
    if !sol.x.iter().all(|v| v.is_finite()) {
        return Err(QpError::NumericalError);
    }
    Ok(Solved {
        u: sol.x.clone(),
        s: sol.s.clone(),
        z: sol.z.clone(),
        iterations: sol.iterations,
        reduced_accuracy,
    })
}

/// Solves min 0.5 |r + J d|^2 over the free unknowns `fi` (`jf` holds J's free
/// columns) within the constraints and the trust box, and maps the result back.
fn solve_physical(
    x: &[f64],
    jf: &DMatrix<f64>,
    r: &[f64],
    constraints: &Constraints,
    fi: &[usize],
    trust: &TrustRegion<'_>,
) -> Result<(Vec<f64>, ActiveSet, bool, Solved), QpError> {
    let n = x.len();
    let k = fi.len();
    let delta = trust.radius;
    // d_j = (Delta / D_j) u_a, so A = J diag(w) is the Jacobian in u.
    let w: Vec<f64> = fi.iter().map(|&j| delta / trust.scale[j]).collect();
    let a = DMatrix::from_fn(jf.nrows(), k, |i, c| jf[(i, c)] * w[c]);
    let b = DVector::from_column_slice(r);
    let mut p = a.transpose() * &a;
    let mut q = a.transpose() * b;
    // kappa: the objective's variation over the unit box is O(1).
    let size = p.amax().max(q.amax());
    let kappa = if size > 0.0 && size.is_finite() {
        1.0 / size
    } else {
        1.0
    };
    p *= kappa;
    q *= kappa;
    let pmax = (0..k).map(|c| p[(c, c)]).fold(0.0f64, f64::max);
    let mu = DAMPING * if pmax > 0.0 { pmax } else { 1.0 };
    for c in 0..k {
        p[(c, c)] += mu;
    }
    let rows = build_rows(x, constraints, fi, trust);
    let solved = clarabel_solve(&p, q.as_slice(), &rows)?;
    let norm = 1.0 / kappa;

    let mut d = vec![0.0; n];
    for (a, &j) in fi.iter().enumerate() {
        let xj = (x[j] + w[a] * solved.u[a]).clamp(constraints.lower[j], constraints.upper[j]);
        d[j] = xj - x[j];
    }
    let mut active = ActiveSet::default();
    let mut at_trust = false;
    for (i, kind) in rows.kind.iter().enumerate() {
        let tight = solved.s[i] <= 1e-7;
        if !tight {
            continue;
        }
        let multiplier = norm * solved.z[i] * rows.rho[i];
        match *kind {
            RowKind::Box { j, side, bound } => {
                if bound {
                    let value = match side {
                        Side::Lower => constraints.lower[j],
                        Side::Upper => constraints.upper[j],
                    };
                    active.bounds.push(ActiveBound {
                        index: j,
                        side,
                        value,
                        multiplier,
                    });
                } else {
                    at_trust = true;
                }
            }
            RowKind::Linear { k, side } => {
                let row = &constraints.rows[k];
                active.rows.push(ActiveRow {
                    index: k,
                    name: row.name.clone(),
                    side,
                    value: match side {
                        Side::Lower => row.lower,
                        Side::Upper => row.upper,
                    },
                    multiplier,
                });
            }
        }
    }
    // Put the unknowns whose bound is tight exactly on it (the interior point stops
    // ~1e-10 short), unless that would cross a row.
    let mut snapped = d.clone();
    for b in &active.bounds {
        snapped[b.index] = b.value - x[b.index];
    }
    let end: Vec<f64> = x.iter().zip(&snapped).map(|(a, b)| a + b).collect();
    if constraints.violation(&end) <= 0.0 {
        d = snapped;
    }
    Ok((d, active, at_trust, solved))
}

fn free_indices(free: &[bool]) -> Vec<usize> {
    free.iter()
        .enumerate()
        .filter(|(_, f)| **f)
        .map(|(j, _)| j)
        .collect()
}

/// Checks rows that involve only fixed unknowns (constants the QP cannot change).
fn check_fixed_rows(x: &[f64], constraints: &Constraints, free: &[bool]) -> Result<(), QpError> {
    for (k, row) in constraints.rows.iter().enumerate() {
        let touches_free = row
            .coefficients
            .iter()
            .zip(free)
            .any(|(c, f)| *f && *c != 0.0);
        if !touches_free {
            let a = dot(&row.coefficients, x);
            let tol = 1e-9 * (1.0 + a.abs());
            if a < row.lower - tol || a > row.upper + tol {
                return Err(QpError::InvalidInput(format!(
                    "row {k} (`{}`) = {a} involves only fixed unknowns and lies outside [{}, {}]",
                    row.name, row.lower, row.upper
                )));
            }
        }
    }
    Ok(())
}

/// One trust-region Gauss-Newton step from `x` for residuals `r` with Jacobian
/// `jacobian` (m x n), within `constraints`, moving only the unknowns with `free[j]`.
///
/// `x` must lie in the box; rows are imposed on x + d (so a start that violates a row is
/// moved towards it, or the QP is [`QpError::Infeasible`] if the trust region is too
/// small to reach it). With no free unknown the step is zero and Clarabel is not called.
pub fn gauss_newton_step(
    x: &[f64],
    r: &DVector<f64>,
    jacobian: &DMatrix<f64>,
    constraints: &Constraints,
    free: &[bool],
    trust: &TrustRegion<'_>,
) -> Result<QpStep, QpError> {
    check_common(x, constraints, free, trust)?;
    let n = x.len();
    if jacobian.ncols() != n || jacobian.nrows() != r.len() {
        return Err(QpError::InvalidInput(format!(
            "Jacobian is {} x {}, expected {} x {n}",
            jacobian.nrows(),
            jacobian.ncols(),
            r.len()
        )));
    }
    if x.iter()
        .zip(constraints.lower.iter().zip(&constraints.upper))
        .any(|(v, (lo, hi))| v < lo || v > hi)
    {
        return Err(QpError::InvalidInput(
            "x lies outside the box bounds".into(),
        ));
    }
    check_fixed_rows(x, constraints, free)?;
    let fi = free_indices(free);
    let none = QpStep {
        step: vec![0.0; n],
        predicted_reduction: 0.0,
        scaled_norm: 0.0,
        at_trust_boundary: false,
        active: ActiveSet::default(),
        iterations: 0,
        reduced_accuracy: false,
    };
    if fi.is_empty() {
        return Ok(none);
    }
    let jf = DMatrix::from_fn(r.len(), fi.len(), |i, a| jacobian[(i, fi[a])]);
    let (d, active, at_trust, solved) =
        solve_physical(x, &jf, r.as_slice(), constraints, &fi, trust)?;
    let dv = DVector::from_column_slice(&d);
    let model = r + jacobian * &dv;
    let predicted_reduction = 0.5 * (norm_sq(r) - norm_sq(&model));
    let scaled_norm = d
        .iter()
        .zip(trust.scale)
        .fold(0.0f64, |m, (di, s)| m.max((di * s).abs()));
    Ok(QpStep {
        step: d,
        predicted_reduction,
        scaled_norm,
        at_trust_boundary: at_trust,
        active,
        iterations: solved.iterations,
        reduced_accuracy: solved.reduced_accuracy,
    })
}

fn norm_sq(v: &DVector<f64>) -> f64 {
    v.norm_squared()
}

/// The point of the feasible set nearest to `x` in the scaled norm ||D (y - x)||_2,
/// moving only free unknowns: a feasible start for [`trust_region::solve`](super::trust_region::solve) from any
/// guess. The free unknowns are first clipped into the box (a fixed one outside its
/// bounds is [`QpError::InvalidInput`]); if the point then satisfies every row (with the
/// rows' margin) it is returned without calling Clarabel.
pub fn project(
    x: &[f64],
    constraints: &Constraints,
    free: &[bool],
    scale: &[f64],
) -> Result<Vec<f64>, QpError> {
    let trust = TrustRegion { radius: 1.0, scale };
    check_common(x, constraints, free, &trust)?;
    for j in 0..x.len() {
        if !free[j] && !(constraints.lower[j]..=constraints.upper[j]).contains(&x[j]) {
            return Err(QpError::InvalidInput(format!(
                "fixed unknown {j} = {} lies outside its bounds [{}, {}]",
                x[j], constraints.lower[j], constraints.upper[j]
            )));
        }
    }
    let y = constraints.clamp(x);
    check_fixed_rows(&y, constraints, free)?;
    if constraints.rows.iter().all(|row| {
        let a = dot(&row.coefficients, &y);
        let width = row.upper - row.lower;
        let above_lower =
            row.lower == f64::NEG_INFINITY || a >= row.lower + 0.5 * margin(row.lower, width);
        let below_upper =
            row.upper == f64::INFINITY || a <= row.upper - 0.5 * margin(row.upper, width);
        above_lower && below_upper
    }) {
        return Ok(y);
    }
    let fi = free_indices(free);
    // Reach: the whole box, or 1e3 scaled units where it is unbounded.
    let reach = fi
        .iter()
        .map(|&j| (constraints.upper[j] - constraints.lower[j]) * scale[j])
        .fold(0.0f64, |m, w| m.max(w))
        .clamp(1.0, 1e3);
    let trust = TrustRegion {
        radius: reach,
        scale,
    };
    // min 0.5 |D (y + d - y)|^2: J = D on the free unknowns, r = 0.
    let jf = DMatrix::from_fn(
        fi.len(),
        fi.len(),
        |a, b| if a == b { scale[fi[a]] } else { 0.0 },
    );
    let r = vec![0.0; fi.len()];
    let (d, _, _, _) = solve_physical(&y, &jf, &r, constraints, &fi, &trust)?;
    Ok(y.iter().zip(&d).map(|(a, b)| a + b).collect())
}
