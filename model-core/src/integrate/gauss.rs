//! Gauss-Legendre collocation (2 stages, order 4; 3 stages, order 6), fixed step.
//!
//! The stage increments Z_i = X_i - x0 solve Z_i = h sum_j a_ij f(t + c_j h, x0 + Z_j),
//! by simplified Newton with the Jacobian at the step start:
//! (I - h A (x) J) dZ = -(Z - h (A (x) I) F(Z)), one LU factorisation per step
//! (Hairer, Norsett & Wanner, *Solving ODEs II*, Section IV.8). The first guess
//! extrapolates the previous step's collocation polynomial. The iteration runs until
//! the scaled correction is below [`Options::newton_tolerance`] (default 1e-14), so the
//! result is the collocation solution to round-off and keeps its symplecticity: on a
//! Hamiltonian system the energy error stays bounded, without secular drift.
//!
//! The collocation polynomial u of degree s through (t0, x0) and the stage values is the
//! dense output, and x1 = u(t0 + h) (so the dense output is continuous across steps).

use super::error::IntegrationError;
use super::observer::DenseOutput;
use super::options::{Options, Tolerance};
use super::scheme::Scheme;
use super::stats::Stats;
use super::tableau::gauss::{Collocation, GAUSS2, GAUSS3};
use crate::model::dynamics::OdeSystem;
use crate::numeric::linalg::{lu_factor, lu_solve};

/// Selects the tableau of an s-stage method.
pub(crate) trait GaussTableau<const S: usize> {
    const TABLEAU: Collocation<S>;
}

/// Marker for the 2-stage method.
pub(crate) struct Two;
/// Marker for the 3-stage method.
pub(crate) struct Three;

impl GaussTableau<2> for Two {
    const TABLEAU: Collocation<2> = GAUSS2;
}
impl GaussTableau<3> for Three {
    const TABLEAU: Collocation<3> = GAUSS3;
}

/// The 2-stage method.
pub(crate) type Gauss2 = Gauss<2, Two>;
/// The 3-stage method.
pub(crate) type Gauss3 = Gauss<3, Three>;

/// l_i(s): the Lagrange basis polynomial on the nodes {0, c_0, .., c_{S-1}} that is 1 at
/// c_i and 0 at the other nodes (and at 0).
fn lagrange<const S: usize>(c: &[f64; S], i: usize, s: f64) -> f64 {
    let mut v = s / c[i];
    for (j, &cj) in c.iter().enumerate() {
        if j != i {
            v *= (s - cj) / (c[i] - cj);
        }
    }
    v
}

/// Buffers of an s-stage Gauss-Legendre method.
pub(crate) struct Gauss<const S: usize, T> {
    n: usize,
    tolerance: f64,
    max_iterations: usize,
    /// d_i = l_i(1): x1 = x0 + sum d_i Z_i.
    d: [f64; S],
    /// w[i][j] = l_j(1 + c_i) - l_j(1): the next step's guess Z'_i = sum_j w_ij Z_j.
    w: [[f64; S]; S],
    f0: Vec<f64>,
    /// Stage increments Z, S blocks of n.
    z: Vec<f64>,
    /// Stage derivatives F, then the Newton right-hand side / correction.
    f: Vec<f64>,
    delta: Vec<f64>,
    y: Vec<f64>,
    jac: Vec<f64>,
    /// Newton matrix (S n)^2 and its pivots.
    m: Vec<f64>,
    piv: Vec<usize>,
    /// A previous step exists, so Z can be extrapolated.
    have_previous: bool,
    iterations: u64,
    factorisations: u64,
    _tableau: std::marker::PhantomData<T>,
}

impl<const S: usize, T: GaussTableau<S>> Scheme for Gauss<S, T> {
    const ORDER: u32 = 2 * S as u32;
    type Dense<'a>
        = CollocationDense<'a, S>
    where
        Self: 'a;

    fn new(dim: usize, options: &Options) -> Self {
        let tab = T::TABLEAU;
        let mut d = [0.0; S];
        let mut w = [[0.0; S]; S];
        for j in 0..S {
            d[j] = lagrange(&tab.c, j, 1.0);
        }
        for i in 0..S {
            for j in 0..S {
                w[i][j] = lagrange(&tab.c, j, 1.0 + tab.c[i]) - d[j];
            }
        }
        let sn = S * dim;
        Gauss {
            n: dim,
            tolerance: options.newton_tolerance,
            max_iterations: options.newton_max_iterations,
            d,
            w,
            f0: vec![0.0; dim],
            z: vec![0.0; sn],
            f: vec![0.0; sn],
            delta: vec![0.0; sn],
            y: vec![0.0; dim],
            jac: vec![0.0; dim * dim],
            m: vec![0.0; sn * sn],
            piv: vec![0; sn],
            have_previous: false,
            iterations: 0,
            factorisations: 0,
            _tableau: std::marker::PhantomData,
        }
    }

    fn start<Sys: OdeSystem + ?Sized>(&mut self, sys: &Sys, t0: f64, x0: &[f64]) {
        sys.rhs(t0, x0, &mut self.f0);
        self.have_previous = false;
    }

    fn f0(&self) -> &[f64] {
        &self.f0
    }

    fn attempt<Sys: OdeSystem + ?Sized>(
        &mut self,
        sys: &Sys,
        t: f64,
        h: f64,
        x0: &[f64],
        x1: &mut [f64],
        _tol: Option<&Tolerance>,
    ) -> Result<f64, IntegrationError> {
        let n = self.n;
        let sn = S * n;
        let tab = T::TABLEAU;

        // First guess.
        if self.have_previous {
            for i in 0..S {
                for p in 0..n {
                    let mut v = 0.0;
                    for j in 0..S {
                        v += self.w[i][j] * self.z[j * n + p];
                    }
                    self.delta[i * n + p] = v;
                }
            }
            self.z.copy_from_slice(&self.delta);
        } else {
            for i in 0..S {
                for p in 0..n {
                    self.z[i * n + p] = tab.c[i] * h * self.f0[p];
                }
            }
        }

        // Newton matrix I - h (A (x) J), factorised once.
        sys.jacobian(t, x0, &mut self.jac);
        for i in 0..S {
            for j in 0..S {
                let ha = h * tab.a[i][j];
                for p in 0..n {
                    let row = (i * n + p) * sn + j * n;
                    for q in 0..n {
                        let id = if i == j && p == q { 1.0 } else { 0.0 };
                        self.m[row + q] = id - ha * self.jac[p * n + q];
                    }
                }
            }
        }
        self.factorisations += 1;
        if lu_factor(&mut self.m, sn, &mut self.piv).is_err() {
            return Err(IntegrationError::SingularNewtonMatrix { t, h });
        }

        let mut previous = f64::INFINITY;
        let mut k = 0;
        loop {
            k += 1;
            self.iterations += 1;
            for j in 0..S {
                for p in 0..n {
                    self.y[p] = x0[p] + self.z[j * n + p];
                }
                sys.rhs(t + tab.c[j] * h, &self.y, &mut self.f[j * n..(j + 1) * n]);
            }
            // delta = -(Z - h A F)
            for i in 0..S {
                for p in 0..n {
                    let mut af = 0.0;
                    for j in 0..S {
                        af += tab.a[i][j] * self.f[j * n + p];
                    }
                    self.delta[i * n + p] = h * af - self.z[i * n + p];
                }
            }
            lu_solve(&self.m, sn, &self.piv, &mut self.delta);
            let mut norm: f64 = 0.0;
            for i in 0..S {
                for p in 0..n {
                    let dz = self.delta[i * n + p];
                    self.z[i * n + p] += dz;
                    norm = norm.max(dz.abs() / (1.0 + x0[p].abs()));
                }
            }
            let fail = |correction: f64| IntegrationError::NewtonFailed {
                t,
                h,
                iterations: k,
                correction,
                tolerance: self.tolerance,
            };
            if !norm.is_finite() {
                return Err(fail(norm));
            }
            if norm <= self.tolerance {
                break;
            }
            // With contraction rate theta, the error left after this correction is
            // about theta / (1 - theta) times it (Hairer & Wanner, Solving ODEs II,
            // Section IV.8): stop when that is below the tolerance.
            let theta = norm / previous;
            if k >= 2 && theta < 1.0 && theta / (1.0 - theta) * norm <= self.tolerance {
                break;
            }
            if k >= 2 && norm >= previous {
                // No more contraction: either round-off level has been reached (accept)
                // or the iteration does not converge with this step (fail).
                if norm <= 100.0 * self.tolerance {
                    break;
                }
                return Err(fail(norm));
            }
            if k >= self.max_iterations {
                return Err(fail(norm));
            }
            previous = norm;
        }

        for p in 0..n {
            let mut v = 0.0;
            for j in 0..S {
                v += self.d[j] * self.z[j * n + p];
            }
            x1[p] = x0[p] + v;
        }
        Ok(0.0)
    }

    fn finish<Sys: OdeSystem + ?Sized>(
        &mut self,
        _sys: &Sys,
        _t: f64,
        _h: f64,
        _x0: &[f64],
        _x1: &[f64],
    ) {
    }

    fn dense<'a>(
        &'a self,
        _sys: &'a dyn OdeSystem,
        t: f64,
        h: f64,
        x0: &'a [f64],
        _x1: &'a [f64],
    ) -> CollocationDense<'a, S> {
        CollocationDense {
            c: T::TABLEAU.c,
            t0: t,
            h,
            x0,
            z: &self.z,
        }
    }

    fn advance(&mut self) {
        self.have_previous = true;
    }

    fn add_stats(&self, stats: &mut Stats) {
        stats.newton_iterations += self.iterations;
        stats.lu_decompositions += self.factorisations;
    }
}

/// The collocation polynomial of one step: u(t0 + s h) = x0 + sum_i Z_i l_i(s).
pub(crate) struct CollocationDense<'a, const S: usize> {
    c: [f64; S],
    t0: f64,
    h: f64,
    x0: &'a [f64],
    z: &'a [f64],
}

impl<const S: usize> DenseOutput for CollocationDense<'_, S> {
    fn state_at(&self, t: f64, out: &mut [f64]) {
        let s = (t - self.t0) / self.h;
        let mut l = [0.0; S];
        for (i, li) in l.iter_mut().enumerate() {
            *li = lagrange(&self.c, i, s);
        }
        let n = self.x0.len();
        for (p, o) in out.iter_mut().enumerate() {
            let mut v = self.x0[p];
            for (i, &li) in l.iter().enumerate() {
                v += li * self.z[i * n + p];
            }
            *o = v;
        }
    }
}
