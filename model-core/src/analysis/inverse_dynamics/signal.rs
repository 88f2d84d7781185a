//! Sampled signals for inverse dynamics: gaps bridged before filtering, and the
//! derivatives of the filtered signals by finite differences.
//!
//! - **Gaps** (NaN samples inside a trajectory) of at most `max_gap` samples are
//!   bridged by the cubic Hermite through the samples on either side, with slopes from
//!   one-sided differences there; a longer gap, or one
//!   that touches the first or last sample, is an error naming the samples.
//! - **Derivatives**: central differences, (x[k+1] - x[k-1]) / 2h and
//!   (x[k+1] - 2 x[k] + x[k-1]) / h^2, second order in h; at the first and last sample
//!   the one-sided second-order formulas (-3 x0 + 4 x1 - x2) / 2h and
//!   (2 x0 - 5 x1 + 4 x2 - x3) / h^2 (their mirror images at the end).

// `!(a > b)` is deliberate: it is also true when a value is NaN, which must take the
// failure branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

/// A gap that cannot be bridged.
#[derive(Clone, Debug, PartialEq)]
pub struct Gap {
    /// First missing sample (0-based).
    pub first: usize,
    /// Last missing sample (0-based).
    pub last: usize,
    /// Whether it touches the first or last sample (nothing to interpolate from).
    pub at_end: bool,
}

/// Bridges the NaN gaps of `x` of at most `max_gap` samples in place; returns the first
/// gap it cannot bridge (too long, or at an end) without changing `x`.
pub fn bridge_gaps(x: &mut [f64], max_gap: usize) -> Result<usize, Gap> {
    let n = x.len();
    let mut gaps = Vec::new();
    let mut k = 0;
    while k < n {
        if x[k].is_nan() {
            let first = k;
            while k < n && x[k].is_nan() {
                k += 1;
            }
            let last = k - 1;
            let at_end = first == 0 || last == n - 1;
            if at_end || last - first + 1 > max_gap {
                return Err(Gap {
                    first,
                    last,
                    at_end,
                });
            }
            gaps.push((first, last));
        } else {
            k += 1;
        }
    }
    for &(first, last) in &gaps {
        let (a, b) = (first - 1, last + 1);
        let (xa, xb) = (x[a], x[b]);
        let slope = |i: usize, j: usize| (x[j] - x[i]) / (j as f64 - i as f64);
        let ma = if a >= 1 && !x[a - 1].is_nan() {
            slope(a - 1, a)
        } else {
            slope(a, b)
        };
        let mb = if b + 1 < n && !x[b + 1].is_nan() {
            slope(b, b + 1)
        } else {
            slope(a, b)
        };
        let h = (b - a) as f64;
        for (i, v) in x.iter_mut().enumerate().take(b).skip(first) {
            let s = (i - a) as f64 / h;
            let (h00, h10) = (
                2.0 * s.powi(3) - 3.0 * s * s + 1.0,
                s.powi(3) - 2.0 * s * s + s,
            );
            let (h01, h11) = (-2.0 * s.powi(3) + 3.0 * s * s, s.powi(3) - s * s);
            *v = h00 * xa + h10 * h * ma + h01 * xb + h11 * h * mb;
        }
    }
    Ok(gaps.len())
}

/// First and second derivatives of `x` sampled every `h` seconds (needs 4 samples).
pub fn derivatives(x: &[f64], h: f64) -> (Vec<f64>, Vec<f64>) {
    let n = x.len();
    let mut d1 = vec![f64::NAN; n];
    let mut d2 = vec![f64::NAN; n];
    if n < 4 {
        return (d1, d2);
    }
    for k in 1..n - 1 {
        d1[k] = (x[k + 1] - x[k - 1]) / (2.0 * h);
        d2[k] = (x[k + 1] - 2.0 * x[k] + x[k - 1]) / (h * h);
    }
    d1[0] = (-3.0 * x[0] + 4.0 * x[1] - x[2]) / (2.0 * h);
    d1[n - 1] = (3.0 * x[n - 1] - 4.0 * x[n - 2] + x[n - 3]) / (2.0 * h);
    d2[0] = (2.0 * x[0] - 5.0 * x[1] + 4.0 * x[2] - x[3]) / (h * h);
    d2[n - 1] = (2.0 * x[n - 1] - 5.0 * x[n - 2] + 4.0 * x[n - 3] - x[n - 4]) / (h * h);
    (d1, d2)
}

/// Pearson's correlation coefficient of two equally long samples (NaN if either is
/// constant or empty).
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

/// Unwraps angles (rad) in place so that consecutive samples differ by less than pi.
pub fn unwrap(x: &mut [f64]) {
    let tau = std::f64::consts::TAU;
    for k in 1..x.len() {
        let d = x[k] - x[k - 1];
        x[k] -= tau * (d / tau).round();
    }
}

/// `x` (samples at `t0 + k / rate`) linearly interpolated at `t`; NaN outside.
pub fn sample_at(x: &[f64], t0: f64, rate: f64, t: f64) -> f64 {
    let s = (t - t0) * rate;
    if !(s >= 0.0) || x.is_empty() {
        return f64::NAN;
    }
    let i = s.floor() as usize;
    if i + 1 >= x.len() {
        return if i + 1 == x.len() && (s - i as f64) < 1e-9 {
            x[i]
        } else {
            f64::NAN
        };
    }
    let f = s - i as f64;
    x[i] * (1.0 - f) + x[i + 1] * f
}
