//! The second-order low-pass Butterworth filter of gait analysis, run forward and
//! backward for zero lag, with the cut-off corrected for the double pass.
//!
//! - **Design** (one biquad): the analog prototype H(s) = 1 / (s^2 + sqrt(2) s + 1)
//!   at the pre-warped cut-off Omega_c = tan(pi f_c / f_s), mapped by the bilinear
//!   transform; the coefficients equal SciPy's `butter(2, Wn)` with
//!   Wn = (2 / pi) atan(Omega_c) (checked against SciPy's numbers in
//!   `model-core/tests/suite/butterworth.rs`).
//! - **Double-pass correction** (D. A. Winter, *Biomechanics and Motor Control of Human
//!   Movement*, 4th ed., Wiley, 2009, Section 3.4.4): each pass attenuates, so two passes
//!   of a filter with cut-off f_c are -6 dB there. Winter divides the pre-warped cut-off
//!   by C = (2^(1/n) - 1)^(1/4) for n passes (C = 0.802 for n = 2), so that the two
//!   passes together are -3 dB (|H|^2 = 1/sqrt(2)) at the requested f_c.
//! - **Zero lag**: forward, then backward over the reversed output ("filtfilt"), with the
//!   ends treated as SciPy's `filtfilt` does by default: the signal is extended at each
//!   end by its odd reflection about the end sample (9 samples, 3 x the coefficient
//!   count), and each pass starts from the filter's steady state for its first sample
//!   (`lfilter_zi`), so that a constant passes unchanged.
//!
//! Written here rather than taken from a crate: the filter is one biquad, and the
//! crates that have `filtfilt` (sci-rs) bring several dependencies (ndarray, lstsq,
//! kalmanfilt, ...) for it and do not apply Winter's correction.

use std::f64::consts::{PI, SQRT_2};

/// Why a filter could not be designed or applied.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FilterError {
    /// Cut-off not in (0, f_s / 2) after the correction.
    #[error("cut-off {cutoff_hz} Hz is out of range for sampling at {rate_hz} Hz: allowed is more than 0 and less than {max_hz} Hz")]
    Cutoff {
        /// Requested cut-off (Hz).
        cutoff_hz: f64,
        /// Sampling rate (Hz).
        rate_hz: f64,
        /// The largest allowed cut-off (Hz).
        max_hz: f64,
    },
    /// Too few samples for the end extension.
    #[error("{samples} samples are too few to filter: at least {needed} are needed")]
    TooShort {
        /// Samples given.
        samples: usize,
        /// Samples needed (more than the extension).
        needed: usize,
    },
}

/// Samples of odd extension at each end, SciPy's default `padlen = 3 * max(len(a), len(b))`.
pub const PAD: usize = 9;

/// A second-order IIR section y[n] = b0 x[n] + b1 x[n-1] + b2 x[n-2] - a1 y[n-1] - a2 y[n-2]
/// (a0 = 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Biquad {
    /// Numerator b0, b1, b2.
    pub b: [f64; 3],
    /// Denominator 1, a1, a2.
    pub a: [f64; 3],
}

/// Winter's correction factor C = (2^(1/n) - 1)^(1/4) of a second-order filter run
/// `passes` times (0.802 for two passes).
pub fn winter_correction(passes: u32) -> f64 {
    (2f64.powf(1.0 / passes as f64) - 1.0).powf(0.25)
}

impl Biquad {
    /// The second-order low-pass Butterworth with pre-warped analog cut-off `omega`
    /// (Omega_c = tan(pi f_c / f_s) for a single pass), by the bilinear transform.
    fn from_warped(omega: f64) -> Biquad {
        let k1 = SQRT_2 * omega;
        let k2 = omega * omega;
        let d = 1.0 + k1 + k2;
        let b0 = k2 / d;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [1.0, 2.0 * (k2 - 1.0) / d, (1.0 - k1 + k2) / d],
        }
    }

    /// A single-pass low-pass Butterworth, -3 dB at `cutoff_hz` (SciPy's
    /// `butter(2, cutoff_hz, fs=rate_hz)`).
    pub fn lowpass(cutoff_hz: f64, rate_hz: f64) -> Result<Biquad, FilterError> {
        check_cutoff(cutoff_hz, rate_hz)?;
        Ok(Biquad::from_warped((PI * cutoff_hz / rate_hz).tan()))
    }

    /// The single pass of a zero-lag filter that is -3 dB at `cutoff_hz` after
    /// `passes` passes: Omega_c = tan(pi f_c / f_s) / C (Winter 2009, Section 3.4.4).
    pub fn lowpass_corrected(
        cutoff_hz: f64,
        rate_hz: f64,
        passes: u32,
    ) -> Result<Biquad, FilterError> {
        let c = winter_correction(passes);
        check_cutoff(cutoff_hz, rate_hz)?;
        Ok(Biquad::from_warped((PI * cutoff_hz / rate_hz).tan() / c))
    }

    /// |H(e^{i 2 pi f / f_s})| of one pass at frequency `f_hz`.
    pub fn gain(&self, f_hz: f64, rate_hz: f64) -> f64 {
        let w = 2.0 * PI * f_hz / rate_hz;
        let (c1, s1) = (w.cos(), -w.sin());
        let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
        let num = (
            self.b[0] + self.b[1] * c1 + self.b[2] * c2,
            self.b[1] * s1 + self.b[2] * s2,
        );
        let den = (
            1.0 + self.a[1] * c1 + self.a[2] * c2,
            self.a[1] * s1 + self.a[2] * s2,
        );
        (num.0.hypot(num.1)) / (den.0.hypot(den.1))
    }

    /// The steady state of the transposed direct form for a unit constant input
    /// (SciPy's `lfilter_zi`): z solves (I - A^T) z = b[1..] - a[1..] b0.
    fn steady_state(&self) -> [f64; 2] {
        let [b0, b1, b2] = self.b;
        let [_, a1, a2] = self.a;
        let r0 = b1 - a1 * b0;
        let r1 = b2 - a2 * b0;
        // [[1 + a1, -1], [a2, 1]] z = r
        let det = (1.0 + a1) + a2;
        let z0 = (r0 + r1) / det;
        let z1 = r1 - a2 * z0;
        [z0, z1]
    }

    /// One pass over `x` in place, starting from the state `z` (transposed direct form II).
    fn run(&self, x: &mut [f64], mut z: [f64; 2]) {
        let [b0, b1, b2] = self.b;
        let [_, a1, a2] = self.a;
        for v in x.iter_mut() {
            let xin = *v;
            let y = b0 * xin + z[0];
            z[0] = b1 * xin - a1 * y + z[1];
            z[1] = b2 * xin - a2 * y;
            *v = y;
        }
    }

    /// One causal pass from rest (SciPy's `lfilter(b, a, x)`).
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        self.run(&mut y, [0.0, 0.0]);
        y
    }

    /// Forward and backward (SciPy's `filtfilt(b, a, x)` with its defaults: odd
    /// extension of [`PAD`] samples at each end, each pass started at steady state).
    /// Needs more than [`PAD`] samples.
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>, FilterError> {
        let n = x.len();
        if n <= PAD {
            return Err(FilterError::TooShort {
                samples: n,
                needed: PAD + 1,
            });
        }
        let mut ext = Vec::with_capacity(n + 2 * PAD);
        ext.extend((1..=PAD).rev().map(|i| 2.0 * x[0] - x[i]));
        ext.extend_from_slice(x);
        ext.extend((1..=PAD).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
        let zi = self.steady_state();
        let first = ext[0];
        self.run(&mut ext, [zi[0] * first, zi[1] * first]);
        ext.reverse();
        let first = ext[0];
        self.run(&mut ext, [zi[0] * first, zi[1] * first]);
        ext.reverse();
        Ok(ext[PAD..PAD + n].to_vec())
    }
}

/// f_c in (0, f_s / 2). The corrected single-pass cut-off (f_s / pi) atan(tan(pi f_c / f_s) / C)
/// is then below f_s / 2 too, since atan < pi / 2.
fn check_cutoff(cutoff_hz: f64, rate_hz: f64) -> Result<(), FilterError> {
    let max_hz = rate_hz / 2.0;
    if cutoff_hz.is_finite() && rate_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < max_hz {
        Ok(())
    } else {
        Err(FilterError::Cutoff {
            cutoff_hz,
            rate_hz,
            max_hz,
        })
    }
}

/// The zero-lag low-pass of gait analysis: a second-order Butterworth run forward and
/// backward, -3 dB at `cutoff_hz` overall (Winter's correction for two passes).
pub fn zero_lag_lowpass(x: &[f64], cutoff_hz: f64, rate_hz: f64) -> Result<Vec<f64>, FilterError> {
    Biquad::lowpass_corrected(cutoff_hz, rate_hz, 2)?.filtfilt(x)
}
