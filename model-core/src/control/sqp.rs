//! The SQP that solves the transcribed stride: each iteration one sparse convex QP,
//! solved by Clarabel, then a backtracking line search on an exact-penalty merit
//! function.
//!
//! At the variables z with multipliers lambda (of the defect rows), the QP for the step d:
//!
//! ```text
//! minimise    0.5 d^T H d + grad J(z)^T d
//! subject to  C(z) d = -c(z)                  (linearised defects and boundary rows)
//!             G (z + d) <= g                  (the bounds, linear, so exact)
//! ```
//!
//! with C the exact Jacobian of the defects (from [`Driven::driven_jacobians`]) and H
//! the effort's Hessian, exact: 2 w_p on each torque (w_p the Simpson weight), zero on
//! the states. The defects' own curvature (lambda^T d^2 c, from central differences of
//! the exact Jacobians, made positive semidefinite point by point) was tried and left
//! out: on the 0.70 m, 110/min swing it took 13 iterations where this takes 9, and
//! from 120/min up it did not converge within 100, where this takes 9 to 22. The
//! equality rows fix the states given the torques, so H need not be definite on them.
//! Clarabel's duals of the equality rows are the multipliers lambda.
//!
//! **Line search.** Merit phi(z) = J(z) + rho ||c(z)||_1 with rho >= 2 ||lambda||_inf
//! (an exact penalty, lambda from the last QP); the step is halved until phi decreases by 1e-4 of its
//! directional derivative, which is negative for a convex QP's step. **Convergence**:
//! max |c| <= tol and the QP step's predicted change |grad J . d| + d^T H d
//! <= tol (1 + J).
//!
//! **Bounds, elastically.** The linear bounds (thigh range, knee range) enter each QP
//! with a slack and an exact l1 penalty (an Sl1QP), and the merit function carries the
//! same penalty on their violation: a start far from the solution, whose linearisation
//! admits no stride within the bounds, still gets a step. A converged point that
//! violates a bound has the penalty raised a hundredfold and the SQP goes on; once the
//! penalty reaches 1e10 per rad (or raising it no longer reduces the violation), the target is infeasible and the most violated bound
//! is named, with where and by how much.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT::{NonnegativeConeT, ZeroConeT},
};

use super::collocation::{BoundKind, Bounds, Scratch, Transcription, Triplets};
use crate::model::driven::Driven;

/// How the SQP ended.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum SqpEnd {
    /// Converged to a KKT point.
    Converged,
    /// Converged to a minimum of the bounds' violation that does not meet them, or a
    /// QP had no point meeting the linearised defects; the string names the blocking
    /// constraint.
    Infeasible(String),
    /// Stopped without converging, for the stated reason.
    Failed(String),
}

/// The SQP's result.
pub(crate) struct SqpResult {
    pub z: Vec<f64>,
    pub end: SqpEnd,
    /// QPs solved.
    pub iterations: usize,
    /// Clarabel iterations over all QPs.
    pub qp_iterations: u32,
    /// max |c| at the end (rad, rad/s, N m).
    pub max_defect: f64,
    /// The effort at the end (N^2 m^2 s).
    pub effort: f64,
}

/// One QP's outcome.
enum QpOutcome {
    Step {
        d: Vec<f64>,
        lambda: Vec<f64>,
        /// The bound rows' multipliers (>= 0).
        mu: Vec<f64>,
        /// Sum of the elastic slacks: the bounds' violation the step leaves.
        slack: f64,
        iterations: u32,
    },
    Infeasible,
    Failed(String),
}

/// The first elastic penalty (N^2 m^2 s per rad of violation): fixed, not tied to the
/// multipliers (they grow with it while a bound is violated, a feedback that drives
/// both to overflow); raised a hundredfold each time the SQP converges with a violation.
const INITIAL_ELASTIC: f64 = 1e4;

/// The largest elastic penalty (per rad of violation) before a violated bound is
/// declared infeasible.
const MAX_ELASTIC: f64 = 1e10;

/// The bounds' total violation sum max(0, G z - g) (rad).
fn violation(bounds: &Bounds, z: &[f64]) -> f64 {
    bounds
        .rows
        .iter()
        .zip(&bounds.rhs)
        .map(|(cols, g)| (cols.iter().map(|&(j, a)| a * z[j]).sum::<f64>() - g).max(0.0))
        .sum()
}

/// The most violated bound, in words.
fn worst_bound<D: Driven + ?Sized>(
    tr: &Transcription<'_, D>,
    bounds: &Bounds,
    z: &[f64],
) -> String {
    let mut worst = (0.0, 0usize);
    for (r, (cols, g)) in bounds.rows.iter().zip(&bounds.rhs).enumerate() {
        let v = cols.iter().map(|&(j, a)| a * z[j]).sum::<f64>() - g;
        if v > worst.0 {
            worst = (v, r);
        }
    }
    let (amount, r) = worst;
    let point = bounds.rows[r][0].0 / tr.block();
    let what = match bounds.kind[r] {
        BoundKind::Joint(k) => {
            let range = &tr.ranges[k];
            let name = tr.model.joint_name(range.joint);
            match (range.joint, name) {
                (1, None | Some("knee")) => format!(
                    "knee flexion within [{:.1} deg, {:.1} deg]",
                    -range.upper_rad.to_degrees() + 0.0,
                    -range.lower_rad.to_degrees() + 0.0
                ),
                (j, name) => format!(
                    "joint `{}` (theta{} - theta{j}) within [{:.1} deg, {:.1} deg]",
                    name.map_or_else(|| format!("joint {j}"), str::to_string),
                    j + 1,
                    range.lower_rad.to_degrees(),
                    range.upper_rad.to_degrees()
                ),
            }
        }
        BoundKind::Thigh => format!(
            "thigh within [-A, A] = [{:.2} deg, {:.2} deg]",
            -tr.amplitude.to_degrees(),
            tr.amplitude.to_degrees()
        ),
    };
    format!(
        "{what} (violated by {:.3} deg at t = {:.4} s at the least violation found)",
        amount.to_degrees(),
        tr.time(point)
    )
}

/// Solves the transcription from the start `z`.
pub(crate) fn solve<D: Driven + ?Sized>(
    tr: &Transcription<'_, D>,
    mut z: Vec<f64>,
    max_iterations: usize,
    tol: f64,
) -> SqpResult {
    let nv = tr.variables();
    let neq = tr.equalities();
    let bounds = tr.bounds();
    let mut scratch = Scratch::new(tr.n, tr.inputs);
    let mut c = Vec::with_capacity(neq);
    let mut jac = Triplets::default();
    let mut grad = vec![0.0; nv];
    let mut rho = 0.0f64;
    let mut elastic = INITIAL_ELASTIC;
    let mut last_violation = f64::INFINITY;
    let mut qp_iterations = 0;
    let mut trial = vec![0.0; nv];
    let mut c_trial = Vec::with_capacity(neq);
    let mut multipliers: Option<(Vec<f64>, Vec<f64>)> = None;
    let result = |z: Vec<f64>, end, iterations, qp_iterations, c: &[f64]| SqpResult {
        effort: tr.effort(&z),
        max_defect: c.iter().fold(0.0f64, |m, v| m.max(v.abs())),
        z,
        end,
        iterations,
        qp_iterations,
    };
    for iteration in 1..=max_iterations {
        tr.defects(&z, &mut scratch, &mut c);
        tr.defect_jacobian(&z, &mut scratch, &mut jac);
        tr.effort_gradient(&z, &mut grad);
        let hessian = hessian_blocks(tr);
        // Optimal already? The first-order conditions at z with the last QP's
        // multipliers, checked before another QP: near zero effort that QP is nearly
        // singular and may fail at a point that is the solution.
        if let Some((lambda, mu)) = &multipliers {
            let max_c = c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if max_c <= tol
                && violation(&bounds, &z) <= tol
                && kkt_holds(&bounds, &z, &jac, &grad, lambda, mu, tr.effort(&z))
            {
                return result(z, SqpEnd::Converged, iteration - 1, qp_iterations, &c);
            }
        }
        let mut outcome = qp(tr, &z, &c, &jac, &grad, &hessian, &bounds, elastic, 1.0);
        if let QpOutcome::Failed(_) = outcome {
            // Scaled so that the objective's gradient is of order one: a near-zero
            // effort makes the unscaled QP's objective tiny beside its constraints.
            let g = grad.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if g > 0.0 && !(1e-2..=1e2).contains(&g) {
                outcome = qp(tr, &z, &c, &jac, &grad, &hessian, &bounds, elastic, 1.0 / g);
            }
        }
        let (d, new_lambda, slack) = match outcome {
            QpOutcome::Step {
                d,
                lambda,
                mu,
                slack,
                iterations,
            } => {
                qp_iterations += iterations;
                multipliers = Some((lambda.clone(), mu));
                (d, lambda, slack)
            }
            QpOutcome::Infeasible => {
                return result(
                    z,
                    SqpEnd::Infeasible(
                        "the swing's extremes with periodicity (the linearised dynamics admit no such stride)".into(),
                    ),
                    iteration,
                    qp_iterations,
                    &c,
                );
            }
            QpOutcome::Failed(reason) => {
                return result(
                    z,
                    SqpEnd::Failed(format!("the QP of iteration {iteration}: {reason}")),
                    iteration,
                    qp_iterations,
                    &c,
                );
            }
        };
        let lambda_max = new_lambda.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if rho < 1.5 * lambda_max {
            rho = 2.0 * lambda_max;
        }
        let max_c = c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let gd: f64 = grad.iter().zip(&d).map(|(g, d)| g * d).sum();
        let dhd = quadratic_form(tr, &hessian, &d);
        let effort = tr.effort(&z);
        let v = violation(&bounds, &z);
        let l1 = |c: &[f64]| c.iter().map(|v| v.abs()).sum::<f64>();
        let phi = effort + rho * l1(&c) + elastic * v;
        let slope = gd - rho * l1(&c) - elastic * (v - slack);
        // Stationary: the QP predicts no change of the effort, or none of the merit
        // function that its floating-point value can show (a large elastic penalty).
        let flat = gd.abs() + dhd <= tol * (1.0 + effort) || slope.abs() + dhd <= 1e-12 * phi.abs();
        if max_c <= tol && flat {
            for (zi, di) in z.iter_mut().zip(&d) {
                *zi += di;
            }
            tr.defects(&z, &mut scratch, &mut c);
            let v = violation(&bounds, &z);
            if v <= tol {
                return result(z, SqpEnd::Converged, iteration, qp_iterations, &c);
            }
            // A minimum of the penalised problem that still violates a bound: either
            // no stride meets it, or the penalty is too weak. Strengthen it, unless
            // the last strengthening did not reduce the violation.
            if elastic >= MAX_ELASTIC || v >= 0.99 * last_violation {
                let blocking = worst_bound(tr, &bounds, &z);
                return result(
                    z,
                    SqpEnd::Infeasible(blocking),
                    iteration,
                    qp_iterations,
                    &c,
                );
            }
            last_violation = v;
            elastic *= 100.0;
            continue;
        }
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            for ((t, zi), di) in trial.iter_mut().zip(&z).zip(&d) {
                *t = zi + alpha * di;
            }
            tr.defects(&trial, &mut scratch, &mut c_trial);
            let phi_trial =
                tr.effort(&trial) + rho * l1(&c_trial) + elastic * violation(&bounds, &trial);
            if phi_trial.is_finite() && phi_trial <= phi + 1e-4 * alpha * slope.min(0.0) {
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted && v > tol && max_c <= 1e-6 {
            // No decrease to floating-point precision, the defects met and a bound
            // violated: the least violation the penalty can reach.
            let blocking = worst_bound(tr, &bounds, &z);
            return result(
                z,
                SqpEnd::Infeasible(blocking),
                iteration,
                qp_iterations,
                &c,
            );
        }
        if !accepted {
            return result(
                z,
                SqpEnd::Failed(format!(
                    "the line search of iteration {iteration} found no decrease of the merit function"
                )),
                iteration,
                qp_iterations,
                &c,
            );
        }
        std::mem::swap(&mut z, &mut trial);
    }
    tr.defects(&z, &mut scratch, &mut c);
    result(
        z,
        SqpEnd::Failed(format!(
            "no convergence within {max_iterations} SQP iterations"
        )),
        max_iterations,
        qp_iterations,
        &c,
    )
}

/// The relative tolerance of the first-order (KKT) conditions in [`kkt_holds`].
const KKT_TOL: f64 = 1e-7;

/// Whether z (meeting the defects and bounds) satisfies the first-order conditions of
/// the transcribed problem with the multipliers lambda (defects) and mu (bounds,
/// >= 0): the Lagrangian's gradient grad J + C^T lambda + G^T mu vanishes to
/// > [`KKT_TOL`] relative to its largest term, and complementarity sum mu_r (g_r - G_r z)
/// > is below [`KKT_TOL`] times the effort (Nocedal & Wright, *Numerical Optimization*,
/// > 2nd ed., Theorem 12.1).
fn kkt_holds(
    bounds: &Bounds,
    z: &[f64],
    jac: &Triplets,
    grad: &[f64],
    lambda: &[f64],
    mu: &[f64],
    effort: f64,
) -> bool {
    let mut r = grad.to_vec();
    let mut ct = vec![0.0; grad.len()];
    for ((&i, &j), &v) in jac.rows.iter().zip(&jac.cols).zip(&jac.vals) {
        ct[j] += v * lambda[i];
    }
    let mut gt = vec![0.0; grad.len()];
    let mut complementarity = 0.0;
    for (row, (cols, g)) in bounds.rows.iter().zip(&bounds.rhs).enumerate() {
        let m = mu[row].max(0.0);
        let gz: f64 = cols.iter().map(|&(j, a)| a * z[j]).sum();
        complementarity += m * (g - gz).max(0.0);
        for &(j, a) in cols {
            gt[j] += a * m;
        }
    }
    let norm = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for ((ri, ci), gi) in r.iter_mut().zip(&ct).zip(&gt) {
        *ri += ci + gi;
    }
    let scale = norm(grad).max(norm(&ct)).max(norm(&gt));
    norm(&r) <= KKT_TOL * scale && complementarity <= KKT_TOL * effort.max(f64::MIN_POSITIVE)
}

/// The QP's Hessian, point by point (block x block each): the effort's, 2 w_p on
/// each torque, exact, and zero on the states.
fn hessian_blocks<D: Driven + ?Sized>(tr: &Transcription<'_, D>) -> Vec<f64> {
    let (n, b) = (tr.n, tr.block());
    let mut out = vec![0.0; tr.points() * b * b];
    for p in 0..tr.points() {
        let block = &mut out[p * b * b..(p + 1) * b * b];
        for k in 0..tr.actuated.len() {
            block[(n + k) * b + n + k] = 2.0 * tr.weight(p);
        }
    }
    out
}

/// d^T H d for the block-diagonal H.
fn quadratic_form<D: Driven + ?Sized>(tr: &Transcription<'_, D>, h: &[f64], d: &[f64]) -> f64 {
    let b = tr.block();
    let mut s = 0.0;
    for p in 0..tr.points() {
        let dp = &d[p * b..(p + 1) * b];
        let hp = &h[p * b * b..(p + 1) * b * b];
        for i in 0..b {
            for j in 0..b {
                s += dp[i] * hp[i * b + j] * dp[j];
            }
        }
    }
    s
}

/// Builds and solves one QP with Clarabel, sparse: P block-diagonal (upper triangle),
/// the variables d and one elastic slack t_r >= 0 per bound row, A = [C 0; G -I; 0 -I].
/// The bounds are imposed elastically, G (z + d) <= g + t with the penalty
/// `elastic` sum t in the objective, so that a QP always has a point meeting the bounds'
/// rows (an Sl1QP, Fletcher, *Practical Methods of Optimization*, 2nd ed., Section 12.4).
/// The objective is multiplied by `scale` (the step is unchanged; the multipliers are
/// returned unscaled).
#[allow(clippy::too_many_arguments)]
fn qp<D: Driven + ?Sized>(
    tr: &Transcription<'_, D>,
    z: &[f64],
    c: &[f64],
    jac: &Triplets,
    grad: &[f64],
    hessian: &[f64],
    bounds: &Bounds,
    elastic: f64,
    scale: f64,
) -> QpOutcome {
    let nv = tr.variables();
    let nb = bounds.rows.len();
    let nx = nv + nb;
    let neq = c.len();
    let b = tr.block();
    // P: the upper triangle of each point's block.
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for p in 0..tr.points() {
        let hp = &hessian[p * b * b..(p + 1) * b * b];
        for i in 0..b {
            for j in i..b {
                let v = hp[i * b + j];
                if v != 0.0 {
                    pi.push(p * b + i);
                    pj.push(p * b + j);
                    pv.push(scale * v);
                }
            }
        }
    }
    let pm = CscMatrix::new_from_triplets(nx, nx, pi, pj, pv);
    let mut q: Vec<f64> = grad.iter().map(|g| scale * g).collect();
    q.resize(nx, scale * elastic);
    // A: the equality rows, then the elastic bounds, then t >= 0.
    let (mut ai, mut aj, mut av) = (jac.rows.clone(), jac.cols.clone(), jac.vals.clone());
    let mut rhs: Vec<f64> = c.iter().map(|v| -v).collect();
    for (r, cols) in bounds.rows.iter().enumerate() {
        let gz: f64 = cols.iter().map(|&(j, a)| a * z[j]).sum();
        for &(j, a) in cols {
            ai.push(neq + r);
            aj.push(j);
            av.push(a);
        }
        ai.push(neq + r);
        aj.push(nv + r);
        av.push(-1.0);
        rhs.push(bounds.rhs[r] - gz);
    }
    for r in 0..nb {
        ai.push(neq + nb + r);
        aj.push(nv + r);
        av.push(-1.0);
        rhs.push(0.0);
    }
    let am = CscMatrix::new_from_triplets(neq + 2 * nb, nx, ai, aj, av);
    if !q.iter().chain(&rhs).chain(&jac.vals).all(|v| v.is_finite()) {
        return QpOutcome::Failed("the QP data are not finite".into());
    }
    let settings = DefaultSettings::<f64> {
        verbose: false,
        max_iter: 500,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        ..DefaultSettings::default()
    };
    let cones = [ZeroConeT(neq), NonnegativeConeT(2 * nb)];
    let mut solver = match DefaultSolver::new(&pm, &q, &am, &rhs, &cones, settings) {
        Ok(s) => s,
        Err(e) => return QpOutcome::Failed(format!("Clarabel could not set up the QP: {e}")),
    };
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return QpOutcome::Infeasible
        }
        other => return QpOutcome::Failed(format!("Clarabel stopped with status {other:?}")),
    }
    if !sol.x.iter().all(|v| v.is_finite()) {
        return QpOutcome::Failed("Clarabel returned a non-finite step".into());
    }
    QpOutcome::Step {
        d: sol.x[..nv].to_vec(),
        lambda: sol.z[..neq].iter().map(|l| l / scale).collect(),
        mu: sol.z[neq..neq + nb].iter().map(|m| m / scale).collect(),
        slack: sol.x[nv..].iter().map(|t| t.max(0.0)).sum(),
        iterations: sol.iterations,
    }
}
