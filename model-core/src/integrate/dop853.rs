//! Dormand-Prince 8(5,3), the stepping and the 7th-order dense output (coefficients in
//! [`tableau::dop853`](super::tableau::dop853)).
//!
//! Twelve rhs evaluations per accepted step (11 stages plus f(t + h, x1), which is the
//! next step's first stage). The dense output needs three more; they are computed only
//! when an observer first asks for an interior state of the step, so that runs which
//! look only at step ends do not pay for them.

use std::cell::RefCell;

use super::error::IntegrationError;
use super::observer::DenseOutput;
use super::options::{Options, Tolerance};
use super::scheme::{
    advance_fixed, combine, combine_fixed, weighted_sum, ControllerDefaults, Embedded, Scheme,
};
use super::tableau::dop853::{A, B, BHH, C, D, E5, STAGES, STAGES_DENSE};
use crate::model::dynamics::OdeSystem;

/// Index of the stage f(t + h, x1).
const LAST: usize = STAGES;

/// Buffers of DOP853.
pub(crate) struct Dop853 {
    n: usize,
    /// Stages 0..=12, contiguous (12 is f(t + h, x1)).
    k: Vec<f64>,
    y: Vec<f64>,
    dense: RefCell<DenseCache>,
}

/// Lazily computed part of the dense output.
struct DenseCache {
    ready: bool,
    /// All 16 stages (0..=12 copied from the step, 13..=15 computed here).
    k: Vec<f64>,
    y: Vec<f64>,
    /// Coefficients r_0..r_6, contiguous.
    r: Vec<f64>,
}

impl Scheme for Dop853 {
    const ORDER: u32 = 8;
    type Dense<'a> = Dop853Dense<'a>;

    fn new(dim: usize, _options: &Options) -> Self {
        Dop853 {
            n: dim,
            k: vec![0.0; (STAGES + 1) * dim],
            y: vec![0.0; dim],
            dense: RefCell::new(DenseCache {
                ready: false,
                k: vec![0.0; STAGES_DENSE * dim],
                y: vec![0.0; dim],
                r: vec![0.0; 7 * dim],
            }),
        }
    }

    fn start<S: OdeSystem + ?Sized>(&mut self, sys: &S, t0: f64, x0: &[f64]) {
        sys.rhs(t0, x0, &mut self.k[..self.n]);
    }

    fn f0(&self) -> &[f64] {
        &self.k[..self.n]
    }

    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        x0: &[f64],
        x1: &mut [f64],
        tol: Option<&Tolerance>,
    ) -> Result<f64, IntegrationError> {
        let n = self.n;
        // Hairer, Norsett & Wanner, Section II.10: err = h E5^2 / sqrt(n (E5^2 + 0.01 E3^2)),
        // with E5, E3 the scaled 2-norms of the 5th- and 3rd-order estimates; it behaves
        // like the 5th-order estimate for small h and stays reliable for large h.
        // The norm runs over the first m components (all unless the options restrict
        // it); restricted, the general loop with the stage stride n.
        let sums = match n {
            2 => self.attempt_fixed::<2, S>(sys, t, h, x0, x1, tol),
            4 => self.attempt_fixed::<4, S>(sys, t, h, x0, x1, tol),
            6 => self.attempt_fixed::<6, S>(sys, t, h, x0, x1, tol),
            8 => self.attempt_fixed::<8, S>(sys, t, h, x0, x1, tol),
            _ => {
                for s in 1..STAGES {
                    let (done, rest) = self.k.split_at_mut(s * n);
                    combine(&mut self.y, x0, h, A[s], done);
                    sys.rhs(t + C[s] * h, &self.y, &mut rest[..n]);
                }
                combine(x1, x0, h, &B, &self.k);
                tol.map(|tol| error_sums_any(&self.k, n, tol.controlled(n), x0, x1, tol))
            }
        };
        let (Some(tol), Some((e5, e3))) = (tol, sums) else {
            return Ok(0.0);
        };
        let m = tol.controlled(n);
        let mut deno = e5 + 0.01 * e3;
        if !(deno > 0.0) {
            deno = 1.0;
        }
        Ok(h.abs() * e5 / (m.max(1) as f64 * deno).sqrt())
    }

    fn finish<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, h: f64, _x0: &[f64], x1: &[f64]) {
        let n = self.n;
        sys.rhs(t + h, x1, &mut self.k[LAST * n..(LAST + 1) * n]);
        self.dense.get_mut().ready = false;
    }

    fn dense<'a>(
        &'a self,
        sys: &'a dyn OdeSystem,
        t: f64,
        h: f64,
        x0: &'a [f64],
        x1: &'a [f64],
    ) -> Dop853Dense<'a> {
        Dop853Dense {
            scheme: self,
            sys,
            t0: t,
            h,
            x0,
            x1,
        }
    }

    fn f_end(&self) -> Option<&[f64]> {
        Some(&self.k[LAST * self.n..(LAST + 1) * self.n])
    }

    fn advance(&mut self) {
        let n = self.n;
        self.k.copy_within(LAST * n..(LAST + 1) * n, 0);
    }
}

/// Stage s of a step of dimension N: y = x0 + h sum_j A[s][j] k_j, then k_s = f(t +
/// C[s] h, y). A macro rather than a loop over s so that each stage's row of the
/// tableau is a constant the compiler unrolls into straight-line code (the loop over s
/// kept the rows' lengths and indices as data); the same operations in the same order,
/// so the same bits.
macro_rules! stage {
    ($self:ident, $sys:ident, $t:ident, $h:ident, $x0:ident, $n:ident; $($s:literal)*) => {
        $({
            let (done, rest) = $self.k.split_at_mut($s * $n);
            combine_fixed::<$n>(&mut $self.y, $x0, $h, A[$s], done);
            $sys.rhs($t + C[$s] * $h, &$self.y, &mut rest[..$n]);
        })*
    };
}

impl Dop853 {
    /// The eleven stages after the first and the 8th-order solution, for dimension N,
    /// then with `tol` the error sums (E5^2, E3^2) of [`error_sums_fixed`], which reuse
    /// the solution's weighted sum of the stages.
    #[inline(always)]
    fn attempt_fixed<const N: usize, S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        x0: &[f64],
        x1: &mut [f64],
        tol: Option<&Tolerance>,
    ) -> Option<(f64, f64)> {
        stage!(self, sys, t, h, x0, N; 1 2 3 4 5 6 7 8 9 10 11);
        // combine_fixed's x1 = x0 + h sum_j B_j k_j, keeping the sum.
        let b = weighted_sum::<N>(&B, &self.k);
        advance_fixed::<N>(x1, x0, h, &b);
        let tol = tol?;
        let m = tol.controlled(N);
        Some(if m < N {
            error_sums_any(&self.k, N, m, x0, x1, tol)
        } else {
            error_sums_fixed::<N>(&self.k, &b, x0, x1, tol)
        })
    }
}

/// The squared scaled 2-norms (E5^2, E3^2) of the 5th- and 3rd-order error estimates
/// of a step over the first `m` of the `n` components (the stages' stride): the general
/// loop.
fn error_sums_any(
    k: &[f64],
    n: usize,
    m: usize,
    x0: &[f64],
    x1: &[f64],
    tol: &Tolerance,
) -> (f64, f64) {
    let (mut e5, mut e3) = (0.0, 0.0);
    for i in 0..m {
        let sk = tol.scale(x0[i], x1[i]);
        let mut b = 0.0;
        for &(j, w) in B.iter() {
            b += w * k[j * n + i];
        }
        let mut bhh = 0.0;
        for &(j, w) in BHH.iter() {
            bhh += w * k[j * n + i];
        }
        let mut er = 0.0;
        for &(j, w) in E5.iter() {
            er += w * k[j * n + i];
        }
        let r3 = (b - bhh) / sk;
        let r5 = er / sk;
        e3 += r3 * r3;
        e5 += r5 * r5;
    }
    (e5, e3)
}

/// [`error_sums_any`] over all components, compiled for the state dimension N, with
/// `b` = sum_j B_j k_j already summed for the solution (the same sums in the same
/// order, so the same result to the last bit; see `scheme::combine`).
#[inline(always)]
fn error_sums_fixed<const N: usize>(
    k: &[f64],
    b: &[f64; N],
    x0: &[f64],
    x1: &[f64],
    tol: &Tolerance,
) -> (f64, f64) {
    let (bhh, er) = (weighted_sum::<N>(&BHH, k), weighted_sum::<N>(&E5, k));
    let (mut e5, mut e3) = (0.0, 0.0);
    for i in 0..N {
        let sk = tol.scale(x0[i], x1[i]);
        let r3 = (b[i] - bhh[i]) / sk;
        let r5 = er[i] / sk;
        e3 += r3 * r3;
        e5 += r5 * r5;
    }
    (e5, e3)
}

impl Embedded for Dop853 {
    const CONTROLLER: ControllerDefaults = ControllerDefaults {
        error_order: 7,
        min_factor: 0.333,
        max_factor: 6.0,
        // Hairer's DOP853 code defaults to beta = 0; with 0.04 (its DOPRI5 value) the
        // pendulum of the tests needs fewer attempted steps at every tolerance tried
        // (1e-6 .. 1e-12), with the rejection rate down from about 15 % to 5 %.
        beta: 0.04,
        beta_coupling: 0.2,
    };
}

/// The 7th-order interpolant of a DOP853 step (three extra stages on first use).
pub(crate) struct Dop853Dense<'a> {
    scheme: &'a Dop853,
    sys: &'a dyn OdeSystem,
    t0: f64,
    h: f64,
    x0: &'a [f64],
    x1: &'a [f64],
}

impl Dop853Dense<'_> {
    /// The interpolant's coefficients (prepared on first use) and the fraction of the
    /// step at `t` (s).
    fn coefficients_at(&self, t: f64) -> (std::cell::RefMut<'_, DenseCache>, f64) {
        let mut cache = self.scheme.dense.borrow_mut();
        if !cache.ready {
            self.prepare(&mut cache);
        }
        (cache, (t - self.t0) / self.h)
    }

    fn prepare(&self, cache: &mut DenseCache) {
        match self.scheme.n {
            2 => self.prepare_fixed::<2>(cache),
            4 => self.prepare_fixed::<4>(cache),
            6 => self.prepare_fixed::<6>(cache),
            8 => self.prepare_fixed::<8>(cache),
            _ => self.prepare_any(cache),
        }
    }

    /// [`Dop853Dense::prepare_any`] compiled for the state dimension N: the same sums
    /// in the same order (so the same bits), with the tableau's rows as constants.
    #[inline(always)]
    fn prepare_fixed<const N: usize>(&self, cache: &mut DenseCache) {
        let h = self.h;
        let x0 = self.x0;
        cache.k[..(LAST + 1) * N].copy_from_slice(&self.scheme.k);
        for s in LAST + 1..STAGES_DENSE {
            let (done, rest) = cache.k.split_at_mut(s * N);
            combine_fixed::<N>(&mut cache.y, x0, h, A[s], done);
            self.sys.rhs(self.t0 + C[s] * h, &cache.y, &mut rest[..N]);
        }
        let (k, _) = cache.k.as_chunks::<N>();
        let (r, _) = cache.r.as_chunks_mut::<N>();
        for i in 0..N {
            let dx = self.x1[i] - x0[i];
            let b = h * k[0][i] - dx;
            r[0][i] = dx;
            r[1][i] = b;
            r[2][i] = dx - h * k[LAST][i] - b;
        }
        for (m, row) in D.iter().enumerate() {
            let mut acc = [0.0; N];
            for (j, &w) in row.iter().enumerate() {
                if w != 0.0 {
                    for i in 0..N {
                        acc[i] += w * k[j][i];
                    }
                }
            }
            for i in 0..N {
                r[3 + m][i] = h * acc[i];
            }
        }
        cache.ready = true;
    }

    /// The three extra stages and the coefficients r_0..r_6 of the interpolant, any
    /// dimension.
    fn prepare_any(&self, cache: &mut DenseCache) {
        let n = self.scheme.n;
        let h = self.h;
        let x0 = self.x0;
        cache.k[..(LAST + 1) * n].copy_from_slice(&self.scheme.k);
        for s in LAST + 1..STAGES_DENSE {
            let (done, rest) = cache.k.split_at_mut(s * n);
            combine(&mut cache.y, x0, h, A[s], done);
            self.sys.rhs(self.t0 + C[s] * h, &cache.y, &mut rest[..n]);
        }
        // x(t0 + s h) = x0 + s (r0 + (1-s) (r1 + s (r2 + (1-s) (r3 + s (r4 + (1-s) (r5 + s r6))))))
        for i in 0..n {
            let dx = self.x1[i] - x0[i];
            let b = h * cache.k[i] - dx;
            cache.r[i] = dx;
            cache.r[n + i] = b;
            cache.r[2 * n + i] = dx - h * cache.k[LAST * n + i] - b;
            for (m, row) in D.iter().enumerate() {
                let mut acc = 0.0;
                for (j, &w) in row.iter().enumerate() {
                    if w != 0.0 {
                        acc += w * cache.k[j * n + i];
                    }
                }
                cache.r[(3 + m) * n + i] = h * acc;
            }
        }
        cache.ready = true;
    }
}

impl DenseOutput for Dop853Dense<'_> {
    fn state_at(&self, t: f64, out: &mut [f64]) {
        let (cache, s) = self.coefficients_at(t);
        match self.scheme.n {
            2 => interpolate_fixed::<2>(&cache.r, self.x0, s, out),
            4 => interpolate_fixed::<4>(&cache.r, self.x0, s, out),
            6 => interpolate_fixed::<6>(&cache.r, self.x0, s, out),
            8 => interpolate_fixed::<8>(&cache.r, self.x0, s, out),
            n => {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = interpolate_component(&cache.r, n, self.x0, s, i);
                }
            }
        }
    }

    fn component_at(&self, t: f64, i: usize, _scratch: &mut [f64]) -> f64 {
        let (cache, s) = self.coefficients_at(t);
        interpolate_component(&cache.r, self.scheme.n, self.x0, s, i)
    }

    fn difference_at(&self, t: f64, i: usize, j: usize, _scratch: &mut [f64]) -> f64 {
        let (cache, s) = self.coefficients_at(t);
        let n = self.scheme.n;
        interpolate_component(&cache.r, n, self.x0, s, i)
            - interpolate_component(&cache.r, n, self.x0, s, j)
    }
}

/// Component `i` of the interpolant at the fraction `s` of the step, for the state
/// dimension `n` (the coefficients `r` stored one block of n per order).
#[inline(always)]
fn interpolate_component(r: &[f64], n: usize, x0: &[f64], s: f64, i: usize) -> f64 {
    let s1 = 1.0 - s;
    let r = |m: usize| r[m * n + i];
    let inner = r(3) + s * (r(4) + s1 * (r(5) + s * r(6)));
    x0[i] + s * (r(0) + s1 * (r(1) + s * (r(2) + s1 * inner)))
}

/// The interpolant at the fraction `s` of the step, for the state dimension N known at
/// compile time: [`interpolate_component`] for each component, so the same bits.
#[inline(always)]
fn interpolate_fixed<const N: usize>(r: &[f64], x0: &[f64], s: f64, out: &mut [f64]) {
    for (i, o) in out[..N].iter_mut().enumerate() {
        *o = interpolate_component(r, N, x0, s, i);
    }
}
