//! The zero-lag Butterworth against SciPy's numbers (`butter`, `freqz`, `lfilter`,
//! `filtfilt`), computed once by `model-core/tests/fixtures/butterworth_scipy.py` into
//! `butterworth_scipy.json`, and against two closed-form properties: zero phase on a
//! sine, and -3 dB at the requested cut-off after Winter's double-pass correction.

use model_core::numeric::butterworth::{winter_correction, zero_lag_lowpass, Biquad, FilterError};
use serde_json::Value;

fn fixture() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/butterworth_scipy.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).expect("fixture")).expect("json")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn coefficients_equal_scipy_butter() {
    let f = fixture();
    let single = Biquad::lowpass(6.0, 100.0).unwrap();
    assert!(max_abs_diff(&single.b, &floats(&f["single"]["b"])) < 1e-15);
    assert!(max_abs_diff(&single.a, &floats(&f["single"]["a"])) < 1e-15);
    let corrected = Biquad::lowpass_corrected(6.0, 100.0, 2).unwrap();
    assert!(max_abs_diff(&corrected.b, &floats(&f["corrected"]["b"])) < 1e-15);
    assert!(max_abs_diff(&corrected.a, &floats(&f["corrected"]["a"])) < 1e-15);
    let plate = Biquad::lowpass_corrected(6.0, 1000.0, 2).unwrap();
    assert!(max_abs_diff(&plate.b, &floats(&f["plate"]["b"])) < 1e-17);
    assert!(max_abs_diff(&plate.a, &floats(&f["plate"]["a"])) < 1e-14);
}

#[test]
fn frequency_response_at_three_frequencies_equals_scipy_freqz() {
    let f = fixture();
    let freqs = floats(&f["gain"]["f_hz"]);
    let single = Biquad::lowpass(6.0, 100.0).unwrap();
    let corrected = Biquad::lowpass_corrected(6.0, 100.0, 2).unwrap();
    for (i, (s, c)) in floats(&f["gain"]["single"])
        .iter()
        .zip(floats(&f["gain"]["corrected"]))
        .enumerate()
    {
        assert!(
            (single.gain(freqs[i], 100.0) - s).abs() < 1e-14,
            "{} Hz",
            freqs[i]
        );
        assert!(
            (corrected.gain(freqs[i], 100.0) - c).abs() < 1e-14,
            "{} Hz",
            freqs[i]
        );
    }
}

#[test]
fn one_pass_and_filtfilt_equal_scipy_lfilter_and_filtfilt() {
    let f = fixture();
    let x = floats(&f["signal"]["x"]);
    let bq = Biquad::lowpass_corrected(6.0, 100.0, 2).unwrap();
    assert!(max_abs_diff(&bq.filter(&x), &floats(&f["signal"]["lfilter_corrected"])) < 1e-12);
    let y = zero_lag_lowpass(&x, 6.0, 100.0).unwrap();
    assert!(max_abs_diff(&y, &floats(&f["signal"]["filtfilt_corrected"])) < 1e-12);
    let xk = floats(&f["plate"]["x"]);
    let yk = zero_lag_lowpass(&xk, 6.0, 1000.0).unwrap();
    assert!(max_abs_diff(&yk, &floats(&f["plate"]["filtfilt_corrected"])) < 1e-10);
}

/// Winter's correction: two passes of the corrected section are -3 dB, |H|^2 = 1/sqrt(2),
/// at the requested cut-off, where two passes of the uncorrected one are -6 dB (1/2).
#[test]
fn winter_correction_puts_the_double_pass_at_minus_3_db() {
    assert!((winter_correction(2) - 0.802).abs() < 5e-4);
    for (fc, fs) in [(6.0, 100.0), (6.0, 1000.0), (10.0, 120.0)] {
        let c = Biquad::lowpass_corrected(fc, fs, 2).unwrap();
        assert!((c.gain(fc, fs).powi(2) - 0.5f64.sqrt()).abs() < 1e-12);
        let u = Biquad::lowpass(fc, fs).unwrap();
        assert!((u.gain(fc, fs).powi(2) - 0.5).abs() < 1e-12);
    }
}

/// A sine through forward-backward filtering keeps its phase: far from the ends the
/// output is |H|^2 times the input, with no shift.
#[test]
fn filtfilt_has_zero_lag_on_a_sine() {
    let fs = 100.0;
    let f0 = 3.0;
    let n = 2000;
    let x: Vec<f64> = (0..n)
        .map(|k| (2.0 * std::f64::consts::PI * f0 * k as f64 / fs + 0.3).sin())
        .collect();
    let bq = Biquad::lowpass_corrected(6.0, fs, 2).unwrap();
    let y = bq.filtfilt(&x).unwrap();
    let g2 = bq.gain(f0, fs).powi(2);
    let err = (500..1500)
        .map(|k| (y[k] - g2 * x[k]).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-9, "{err}");
    // the single causal pass lags
    let z = bq.filter(&x);
    let lag_err = (500..1500)
        .map(|k| (z[k] - bq.gain(f0, fs) * x[k]).abs())
        .fold(0.0, f64::max);
    assert!(lag_err > 0.1);
}

#[test]
fn bad_cutoff_and_short_signal_are_errors() {
    assert!(matches!(
        Biquad::lowpass_corrected(50.0, 100.0, 2),
        Err(FilterError::Cutoff { .. })
    ));
    assert!(matches!(
        Biquad::lowpass_corrected(0.0, 100.0, 2),
        Err(FilterError::Cutoff { .. })
    ));
    assert!(matches!(
        zero_lag_lowpass(&[1.0; 9], 6.0, 100.0),
        Err(FilterError::TooShort { .. })
    ));
    let flat = zero_lag_lowpass(&[2.5; 40], 6.0, 100.0).unwrap();
    assert!(flat.iter().all(|v| (v - 2.5).abs() < 1e-13));
}
