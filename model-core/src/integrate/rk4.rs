//! The classic fourth-order Runge-Kutta method (Kutta 1901), fixed step.
//!
//! Four evaluations per step: f(t, x0) is the previous step's f(t1, x1), which the
//! dense output needs anyway. Dense output: the cubic Hermite interpolant through
//! (x0, f0) and (x1, f1), Hairer, Norsett & Wanner, *Solving ODEs I*, Eq. II.6.7
//! (local error O(h^4), which matches the method's global order 4).

use super::error::IntegrationError;
use super::observer::DenseOutput;
use super::options::{Options, Tolerance};
use super::scheme::Scheme;
use crate::model::dynamics::OdeSystem;

/// Buffers of RK4.
pub(crate) struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    y: Vec<f64>,
    /// f(t1, x1) after `finish`.
    f1: Vec<f64>,
}

impl Scheme for Rk4 {
    const ORDER: u32 = 4;
    type Dense<'a> = Hermite<'a>;

    fn new(dim: usize, _options: &Options) -> Self {
        let z = vec![0.0; dim];
        Rk4 {
            k1: z.clone(),
            k2: z.clone(),
            k3: z.clone(),
            k4: z.clone(),
            y: z.clone(),
            f1: z,
        }
    }

    fn start<S: OdeSystem + ?Sized>(&mut self, sys: &S, t0: f64, x0: &[f64]) {
        sys.rhs(t0, x0, &mut self.k1);
    }

    fn f0(&self) -> &[f64] {
        &self.k1
    }

    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        x0: &[f64],
        x1: &mut [f64],
        _tol: Option<&Tolerance>,
    ) -> Result<f64, IntegrationError> {
        let half = 0.5 * h;
        for i in 0..x0.len() {
            self.y[i] = x0[i] + half * self.k1[i];
        }
        sys.rhs(t + half, &self.y, &mut self.k2);
        for i in 0..x0.len() {
            self.y[i] = x0[i] + half * self.k2[i];
        }
        sys.rhs(t + half, &self.y, &mut self.k3);
        for i in 0..x0.len() {
            self.y[i] = x0[i] + h * self.k3[i];
        }
        sys.rhs(t + h, &self.y, &mut self.k4);
        let sixth = h / 6.0;
        for i in 0..x0.len() {
            x1[i] = x0[i] + sixth * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        Ok(0.0)
    }

    fn finish<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, h: f64, _x0: &[f64], x1: &[f64]) {
        sys.rhs(t + h, x1, &mut self.f1);
    }

    fn dense<'a>(
        &'a self,
        _sys: &'a dyn OdeSystem,
        t: f64,
        h: f64,
        x0: &'a [f64],
        x1: &'a [f64],
    ) -> Hermite<'a> {
        Hermite {
            t0: t,
            h,
            x0,
            x1,
            f0: &self.k1,
            f1: &self.f1,
        }
    }

    fn advance(&mut self) {
        std::mem::swap(&mut self.k1, &mut self.f1);
    }
}

/// Cubic Hermite interpolant of one step (values and slopes at both ends).
pub(crate) struct Hermite<'a> {
    t0: f64,
    h: f64,
    x0: &'a [f64],
    x1: &'a [f64],
    f0: &'a [f64],
    f1: &'a [f64],
}

impl DenseOutput for Hermite<'_> {
    fn state_at(&self, t: f64, out: &mut [f64]) {
        let s = (t - self.t0) / self.h;
        let h = self.h;
        for (i, o) in out.iter_mut().enumerate() {
            let d = self.x1[i] - self.x0[i];
            *o = (1.0 - s) * self.x0[i]
                + s * self.x1[i]
                + s * (s - 1.0)
                    * ((1.0 - 2.0 * s) * d + (s - 1.0) * h * self.f0[i] + s * h * self.f1[i]);
        }
    }
}
