//! Step-size control of the embedded methods (DOPRI5, DOP853).
//!
//! Hairer, Norsett & Wanner, *Solving Ordinary Differential Equations I* (2nd ed.,
//! 1993): the error norm (Eq. II.4.11) is the root mean square of the local error
//! estimate scaled by atol + rtol max(|x0_i|, |x1_i|); a step is accepted when the norm
//! is <= 1, and the next step is h * clamp(safety * err^-(1/(q+1)), min, max) (Eq.
//! II.4.13), with the PI ("Lund") stabilisation of Section IV.2 that also multiplies by
//! err_prev^beta. After a rejection the step may not grow on the next accepted step.
//! The starting step is the algorithm of Section II.4 ("Starting Step Size").

use super::options::{Options, Tolerance};
use super::scheme::ControllerDefaults;
use crate::model::dynamics::OdeSystem;

/// The resolved step-size controller of one integration.
#[derive(Clone, Debug)]
pub(crate) struct Controller {
    safety: f64,
    min_factor: f64,
    max_factor: f64,
    beta: f64,
    /// Exponent of the current error, 1/(q+1) - coupling * beta.
    exponent: f64,
    /// Previous accepted error norm (Hairer's `facold`), floored at 1e-4.
    err_old: f64,
    /// The last attempt was rejected.
    rejected_last: bool,
}

impl Controller {
    pub fn new(options: &Options, defaults: ControllerDefaults) -> Self {
        let beta = options.beta.unwrap_or(defaults.beta);
        Controller {
            safety: options.safety,
            min_factor: options.min_factor.unwrap_or(defaults.min_factor),
            max_factor: options.max_factor.unwrap_or(defaults.max_factor),
            beta,
            exponent: 1.0 / f64::from(defaults.error_order + 1) - defaults.beta_coupling * beta,
            err_old: 1e-4,
            rejected_last: false,
        }
    }

    /// The ratio h_new / h after a step with error norm `err`; `accept` says whether
    /// the step is taken (err <= 1 and finite).
    pub fn factor(&mut self, err: f64, accept: bool) -> f64 {
        if !err.is_finite() {
            // An overflowing trial step: shrink as much as allowed and retry.
            self.rejected_last = true;
            return self.min_factor;
        }
        let fac_err = err.powf(-self.exponent);
        if accept {
            let mut f = self.safety * fac_err * self.err_old.powf(self.beta);
            f = f.clamp(self.min_factor, self.max_factor);
            if self.rejected_last {
                f = f.min(1.0);
            }
            self.err_old = err.max(1e-4);
            self.rejected_last = false;
            f
        } else {
            self.rejected_last = true;
            (self.safety * fac_err).clamp(self.min_factor, 1.0)
        }
    }
}

/// Scaled RMS norm sqrt(1/n sum (v_i / (atol + rtol |x_i|))^2).
fn scaled_rms(v: &[f64], x: &[f64], tol: &Tolerance) -> f64 {
    let n = v.len().max(1) as f64;
    let s: f64 = v
        .iter()
        .zip(x)
        .map(|(&vi, &xi)| {
            let r = vi / tol.scale(xi, xi);
            r * r
        })
        .sum();
    (s / n).sqrt()
}

/// The starting step of Hairer, Norsett & Wanner (Section II.4) for a method of order
/// `order`: h0 = 0.01 ||x0|| / ||f0||, one explicit Euler step to estimate the second
/// derivative, then h = min(100 h0, (0.01 / max(||f0||, ||f'||))^(1/order)), bounded by
/// `h_max` (s). Costs one rhs evaluation. The norms run over the components of the
/// error norm ([`Tolerance::controlled`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn initial_step<S: OdeSystem + ?Sized>(
    sys: &S,
    t0: f64,
    x0: &[f64],
    f0: &[f64],
    tol: &Tolerance,
    order: u32,
    h_max: f64,
) -> f64 {
    // The norms over the components in the error norm only (all by default).
    let m = tol.controlled(x0.len());
    let d0 = scaled_rms(&x0[..m], &x0[..m], tol);
    let d1 = scaled_rms(&f0[..m], &x0[..m], tol);
    let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    h0 = h0.min(h_max);
    let x1: Vec<f64> = x0.iter().zip(f0).map(|(&x, &f)| x + h0 * f).collect();
    let mut f1 = vec![0.0; x0.len()];
    sys.rhs(t0 + h0, &x1, &mut f1);
    let diff: Vec<f64> = f1.iter().zip(f0).map(|(&a, &b)| a - b).collect();
    let d2 = scaled_rms(&diff[..m], &x0[..m], tol) / h0;
    let d12 = d1.max(d2);
    let h1 = if !(d12 > 1e-15) {
        // Also taken when d2 is NaN: fall back to a cautious small step.
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d12).powf(1.0 / f64::from(order))
    };
    (100.0 * h0).min(h1).min(h_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controller() -> Controller {
        let defaults = ControllerDefaults {
            error_order: 4,
            min_factor: 0.2,
            max_factor: 10.0,
            beta: 0.0,
            beta_coupling: 0.75,
        };
        Controller::new(&Options::default(), defaults)
    }

    #[test]
    fn classical_factor_and_clamps() {
        let mut c = controller();
        // err = 1 gives the safety factor.
        assert!((c.factor(1.0, true) - 0.9).abs() < 1e-15);
        // Tiny error: capped at max_factor.
        assert_eq!(c.factor(1e-30, true), 10.0);
        // Rejection shrinks, at most by min_factor.
        let f = c.factor(1e10, false);
        assert_eq!(f, 0.2);
        // No growth right after a rejection.
        assert!(c.factor(1e-30, true) <= 1.0);
        // NaN error: shrink.
        assert_eq!(c.factor(f64::NAN, false), 0.2);
    }
}
