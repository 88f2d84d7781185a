//! Dense cubic Hermite interpolation on one interval: the cubic p(t) on [t0, t1] with
//! p(t0) = y0, p(t1) = y1, p'(t0) = d0, p'(t1) = d1 (values in any unit, slopes in that
//! unit per second). Exact for cubics; with exact slopes its error is O(h^4) for an
//! interval of length h (with the central-difference slopes of sampled data, O(h^3)).
//!
//! Users: the gait numbers of sampled data (turning points and zero crossings between
//! samples, theta2 at a turning point) and the resampling of measured gait cycles for
//! the asymmetry measures. (The integrators' dense output carries its own interpolants,
//! one per method, written for all components of a state at once.)

use crate::numeric::root::bracketed_root;

/// The cubic Hermite interpolant on [t0, t1] (s) through values y0, y1 with slopes d0,
/// d1 (per second).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicHermite {
    t0: f64,
    t1: f64,
    h: f64,
    y0: f64,
    y1: f64,
    d0: f64,
    d1: f64,
}

impl CubicHermite {
    /// The interpolant on [t0, t1] (t1 > t0) with end values `y0`, `y1` and end slopes
    /// `d0`, `d1`.
    #[inline]
    pub fn new(t0: f64, t1: f64, y0: f64, y1: f64, d0: f64, d1: f64) -> Self {
        CubicHermite {
            t0,
            t1,
            h: t1 - t0,
            y0,
            y1,
            d0,
            d1,
        }
    }

    /// p at the fraction s = (t - t0) / (t1 - t0) of the interval (0 at t0, 1 at t1).
    #[inline]
    pub fn value_at_fraction(&self, s: f64) -> f64 {
        let s2 = s * s;
        let s3 = s2 * s;
        (2.0 * s3 - 3.0 * s2 + 1.0) * self.y0
            + (s3 - 2.0 * s2 + s) * self.h * self.d0
            + (-2.0 * s3 + 3.0 * s2) * self.y1
            + (s3 - s2) * self.h * self.d1
    }

    /// p(t).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.value_at_fraction((t - self.t0) / self.h)
    }

    /// p'(t) (per second).
    #[inline]
    pub fn derivative(&self, t: f64) -> f64 {
        let s = (t - self.t0) / self.h;
        let s2 = s * s;
        ((6.0 * s2 - 6.0 * s) * self.y0
            + (3.0 * s2 - 4.0 * s + 1.0) * self.h * self.d0
            + (-6.0 * s2 + 6.0 * s) * self.y1
            + (3.0 * s2 - 2.0 * s) * self.h * self.d1)
            / self.h
    }

    /// The zero of p on [t0, t1] when y0 and y1 have opposite signs (or one is zero), to
    /// machine precision.
    pub fn zero(&self) -> f64 {
        bracketed_root(|t| self.value(t), self.t0, self.y0, self.t1, self.y1)
    }

    /// The extremum of p on [t0, t1] when d0 and d1 have opposite signs (or one is
    /// zero): (t, p(t)), the zero of p' to machine precision.
    pub fn extremum(&self) -> (f64, f64) {
        let t = bracketed_root(|t| self.derivative(t), self.t0, self.d0, self.t1, self.d1);
        (t, self.value(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// p(t) = t^3 - 2 t^2 - 0.5 t + 1 and its derivative: a cubic, reproduced exactly.
    fn cubic(t: f64) -> (f64, f64) {
        (
            t * t * t - 2.0 * t * t - 0.5 * t + 1.0,
            3.0 * t * t - 4.0 * t - 0.5,
        )
    }

    #[test]
    fn reproduces_a_cubic_and_its_slope() {
        let (a, b) = (0.25, 1.75);
        let ((ya, da), (yb, db)) = (cubic(a), cubic(b));
        let p = CubicHermite::new(a, b, ya, yb, da, db);
        for k in 0..=20 {
            let t = a + (b - a) * f64::from(k) / 20.0;
            let (y, d) = cubic(t);
            assert!((p.value(t) - y).abs() < 1e-14, "p({t})");
            assert!((p.derivative(t) - d).abs() < 1e-13, "p'({t})");
            let s = (t - a) / (b - a);
            assert_eq!(p.value_at_fraction(s), p.value(t));
        }
        assert_eq!(p.value(a), ya);
    }

    #[test]
    fn zero_and_extremum_of_a_cubic() {
        // p' = 0 at t = (4 + sqrt(22)) / 6 (the minimum), p = 0 near 0.6660 (a zero of
        // t^3 - 2 t^2 - 0.5 t + 1 between 0.5 and 1).
        let (a, b) = (0.5, 2.0);
        let ((ya, da), (yb, db)) = (cubic(a), cubic(b));
        let p = CubicHermite::new(a, b, ya, yb, da, db);
        let (t_min, p_min) = p.extremum();
        let exact = (4.0 + 22f64.sqrt()) / 6.0;
        assert!((t_min - exact).abs() < 1e-12, "{t_min} vs {exact}");
        assert!((p_min - cubic(exact).0).abs() < 1e-14);
        let q = CubicHermite::new(a, 1.0, ya, cubic(1.0).0, da, cubic(1.0).1);
        let z = q.zero();
        assert!(cubic(z).0.abs() < 1e-15, "p({z}) = {}", cubic(z).0);
        assert!(z > 0.5 && z < 1.0);
    }
}
