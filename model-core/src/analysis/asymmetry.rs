//! Left-right asymmetry of walking (paper Section 7.2): the step-length asymmetry and
//! the three measures of the inter-limb phase of Section 7.2.1, with the reading of
//! Section 7.2.2.
//!
//! The functions are pure and indifferent to the source of the signals: a model run,
//! a motion-capture file ([`crate::data::c3d`]) or a CSV table ([`MeasuredGait::from_csv_str`]).
//!
//! # Stride segmentation
//! Time is normalised per stride: stride i runs from the i-th left heel strike to the
//! next, t in [0, 1) with t = 0 at the left heel strike (Section 7.2.1 (1)). Both legs'
//! waveforms are taken over the *same* left-stride window and resampled to M points
//! t_j = j / M (j = 0..M-1) by cubic Hermite interpolation with central-difference
//! slopes (Catmull-Rom; exact for quadratics, error O(h^3) for sample spacing h). A stride
//! is used only when the samples cover it and are finite inside it.
//!
//! # The three phase measures
//! 1. **Cross-correlation.** PD = arg max over Delta of corr(theta_L(t), theta_R(t + Delta)),
//!    with corr the Pearson correlation coefficient over the cycle and the shift
//!    circular (the waveform is one period). The maximum over the M discrete lags is
//!    refined by the vertex of the parabola through the peak and its two neighbours.
//! 2. **Heel-strike timing.** PD = (t_HS,R - t_HS,L) / T_stride, with t_HS,R the first
//!    right heel strike in [t_HS,L, t_HS,L + T_stride).
//! 3. **Harmonic phases.** Each waveform is theta(t) = a0 + sum_k A_k cos(2 pi k t + phi_k),
//!    k = 1..N, from the discrete Fourier transform of the M samples; delta phi_k =
//!    phi_k,R - phi_k,L wrapped to [0, 2 pi).
//!
//! # Sign convention
//! If the right waveform is the left one delayed by a fraction D of the cycle,
//! theta_R(t) = theta_L(t - D), then corr(theta_L(t), theta_R(t + Delta)) peaks at
//! Delta = D (there theta_R(t + D) = theta_L(t)): PD = D, and the right heel strike
//! comes D T_stride after the left one, so methods 1 and 2 agree, and PD > 0.5 means
//! the right leg lags (Section 7.2.2). For the harmonics the same delay gives
//! phi_k,R = phi_k,L - 2 pi k D, so delta phi_1 = 2 pi (1 - D) (mod 2 pi): delta
//! phi_1 < pi when the right leg lags. The PD implied by the fundamental is
//! therefore PD_1 = 1 - delta phi_1 / (2 pi) (mod 1), reported as `pd_harmonic`.
//!
//! # Statistics over strides
//! PDs (fractions of a cycle) and phases are circular quantities, so means and SDs
//! over strides are circular (Mardia & Jupp): the mean direction atan2(mean sin,
//! mean cos) and the circular standard deviation sqrt(-2 ln R), with R the mean
//! resultant length, for a PD applied to 2 pi PD and mapped back to cycle fractions.
//! For small spread the circular SD equals the population SD (1/n) of the values.
//! Stride times and correlation peaks are ordinary (linear) statistics, sample SD.

use crate::gait::{merge_turning_points, GaitError, Sampled};
use crate::numeric::hermite::CubicHermite;
use serde::Serialize;
use std::f64::consts::PI;
use std::path::Path;

/// Why an asymmetry analysis could not run.
#[derive(Debug, thiserror::Error)]
pub enum AsymmetryError {
    /// A signal whose length differs from the time axis.
    #[error("{what} has {found} samples but the time axis has {expected}")]
    LengthMismatch {
        /// Which signal.
        what: &'static str,
        /// Length of the time axis.
        expected: usize,
        /// Length of the signal.
        found: usize,
    },
    /// Times that do not strictly increase.
    #[error("{what} do not strictly increase at index {index}")]
    NotIncreasing {
        /// Which times.
        what: &'static str,
        /// First offending index.
        index: usize,
    },
    /// A non-finite value where one is required.
    #[error("{what} is not finite at index {index}")]
    NonFinite {
        /// Which values.
        what: &'static str,
        /// Index.
        index: usize,
    },
    /// Too few points per cycle or too many harmonics for them.
    #[error("{points} points per cycle cannot carry {harmonics} harmonics (need points >= 8 and 1 <= harmonics < points / 2)")]
    BadResolution {
        /// Points per cycle asked for.
        points: usize,
        /// Harmonics asked for.
        harmonics: usize,
    },
    /// Two waveforms of different lengths.
    #[error("waveforms of different lengths: {left} and {right}")]
    WaveformMismatch {
        /// Left length.
        left: usize,
        /// Right length.
        right: usize,
    },
    /// A constant waveform has no correlation coefficient.
    #[error("a waveform is constant over the cycle: no correlation coefficient")]
    ConstantWaveform,
    /// Fewer than two left heel strikes: no stride.
    #[error("{found} left heel strikes: at least 2 are needed for one stride")]
    TooFewHeelStrikes {
        /// Left heel strikes given.
        found: usize,
    },
    /// No stride passed the checks.
    #[error("no usable stride ({skipped} skipped: {first_reason})")]
    NoUsableStride {
        /// Strides skipped.
        skipped: usize,
        /// Why the first was skipped.
        first_reason: String,
    },
    /// A window outside the sampled time range.
    #[error("window [{start_s}, {end_s}] s is outside the samples [{first_s}, {last_s}] s")]
    OutsideSamples {
        /// Window start (s).
        start_s: f64,
        /// Window end (s).
        end_s: f64,
        /// First sample time (s).
        first_s: f64,
        /// Last sample time (s).
        last_s: f64,
    },
    /// A step length that is not positive and finite.
    #[error("step length {what} = {value} m must be positive and finite")]
    BadStepLength {
        /// `"left"` or `"right"`.
        what: &'static str,
        /// The value (m).
        value: f64,
    },
    /// A CSV table that does not parse.
    #[error("CSV line {line}: {reason}")]
    Csv {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A file that could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Heel-strike detection from the signals failed.
    #[error("heel-strike detection: {0}")]
    Detection(#[from] GaitError),
}

/// Joint angles of both legs with heel-strike times: the input of [`analyse`].
///
/// Angles in degrees (flexion positive, as the Plug-in-Gait outputs and the CSV
/// columns); the phase measures do not depend on the unit or an offset. Times in s,
/// strictly increasing, not necessarily uniform; NaN marks a missing sample (strides
/// containing one are skipped).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MeasuredGait {
    /// Sample times (s).
    pub time_s: Vec<f64>,
    /// Left hip flexion (deg).
    pub left_hip_deg: Vec<f64>,
    /// Left knee flexion (deg).
    pub left_knee_deg: Vec<f64>,
    /// Right hip flexion (deg).
    pub right_hip_deg: Vec<f64>,
    /// Right knee flexion (deg).
    pub right_knee_deg: Vec<f64>,
    /// Left heel strikes (s), increasing.
    pub left_heel_strikes_s: Vec<f64>,
    /// Right heel strikes (s), increasing.
    pub right_heel_strikes_s: Vec<f64>,
}

/// The joint whose waveform is analysed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Joint {
    /// Hip flexion (for the model: theta1, the thigh).
    Hip,
    /// Knee flexion.
    Knee,
}

impl MeasuredGait {
    fn signals(&self, joint: Joint) -> (&[f64], &[f64]) {
        match joint {
            Joint::Hip => (&self.left_hip_deg, &self.right_hip_deg),
            Joint::Knee => (&self.left_knee_deg, &self.right_knee_deg),
        }
    }

    fn validate(&self) -> Result<(), AsymmetryError> {
        let n = self.time_s.len();
        for (what, s) in [
            ("left_hip_deg", &self.left_hip_deg),
            ("left_knee_deg", &self.left_knee_deg),
            ("right_hip_deg", &self.right_hip_deg),
            ("right_knee_deg", &self.right_knee_deg),
        ] {
            if s.len() != n {
                return Err(AsymmetryError::LengthMismatch {
                    what,
                    expected: n,
                    found: s.len(),
                });
            }
        }
        check_times("sample times", &self.time_s)?;
        check_times("left heel strikes", &self.left_heel_strikes_s)?;
        check_times("right heel strikes", &self.right_heel_strikes_s)
    }

    /// Reads the angle table and, optionally, a heel-strike table (CSV text).
    ///
    /// Angle table: a header row naming at least the columns
    /// `time_s,left_hip_deg,left_knee_deg,right_hip_deg,right_knee_deg` (any order,
    /// other columns ignored), then one row per sample; comma separated; blank lines
    /// and lines starting with `#` skipped; an empty field or `NaN` is a missing
    /// sample. Heel-strike table: columns `side,time_s` with side `left`/`right`
    /// (case-insensitive, also `L`/`R`). Without it the heel strikes are detected
    /// from the hip signals by [`detect_heel_strikes`].
    pub fn from_csv_str(angles: &str, heel_strikes: Option<&str>) -> Result<Self, AsymmetryError> {
        let cols = [
            "time_s",
            "left_hip_deg",
            "left_knee_deg",
            "right_hip_deg",
            "right_knee_deg",
        ];
        let table = parse_csv(angles, &cols)?;
        let mut it = table.into_iter();
        let mut next = || it.next().unwrap_or_default();
        let mut g = MeasuredGait {
            time_s: next(),
            left_hip_deg: next(),
            left_knee_deg: next(),
            right_hip_deg: next(),
            right_knee_deg: next(),
            ..Default::default()
        };
        if let Some(i) = g.time_s.iter().position(|t| !t.is_finite()) {
            return Err(AsymmetryError::NonFinite {
                what: "time_s",
                index: i,
            });
        }
        check_times("sample times", &g.time_s)?;
        match heel_strikes {
            Some(text) => {
                let (l, r) = parse_heel_strikes(text)?;
                g.left_heel_strikes_s = l;
                g.right_heel_strikes_s = r;
            }
            None => {
                g.left_heel_strikes_s = detect_heel_strikes(&g.time_s, &g.left_hip_deg)?;
                g.right_heel_strikes_s = detect_heel_strikes(&g.time_s, &g.right_hip_deg)?;
            }
        }
        Ok(g)
    }

    /// [`MeasuredGait::from_csv_str`] on files.
    pub fn from_csv_files(
        angles: impl AsRef<Path>,
        heel_strikes: Option<&Path>,
    ) -> Result<Self, AsymmetryError> {
        let read = |p: &Path| {
            std::fs::read_to_string(p).map_err(|source| AsymmetryError::Io {
                path: p.display().to_string(),
                source,
            })
        };
        let a = read(angles.as_ref())?;
        let h = heel_strikes.map(read).transpose()?;
        MeasuredGait::from_csv_str(&a, h.as_deref())
    }
}

fn check_times(what: &'static str, t: &[f64]) -> Result<(), AsymmetryError> {
    if let Some(i) = t.iter().position(|x| !x.is_finite()) {
        return Err(AsymmetryError::NonFinite { what, index: i });
    }
    match t.windows(2).position(|p| p[1] <= p[0]) {
        Some(i) => Err(AsymmetryError::NotIncreasing { what, index: i + 1 }),
        None => Ok(()),
    }
}

/// A line of a text with its number (from 1).
type NumberedLine<'a> = (usize, &'a str);

/// The header of a CSV text and the rows after it, each with its line number (from 1);
/// blank lines and `#` comments are skipped, fields are not split.
fn csv_lines(
    text: &str,
) -> Result<(NumberedLine<'_>, impl Iterator<Item = NumberedLine<'_>>), AsymmetryError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let header = lines.next().ok_or(AsymmetryError::Csv {
        line: 0,
        reason: "no header row".into(),
    })?;
    Ok((header, lines))
}

/// Parses a CSV table with a header; returns the named columns in the order asked.
fn parse_csv(text: &str, wanted: &[&str]) -> Result<Vec<Vec<f64>>, AsymmetryError> {
    let ((hline, header), lines) = csv_lines(text)?;
    let names: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    let index: Vec<usize> = wanted
        .iter()
        .map(|w| {
            names
                .iter()
                .position(|n| n.eq_ignore_ascii_case(w))
                .ok_or(AsymmetryError::Csv {
                    line: hline,
                    reason: format!("missing column `{w}` (header: {header})"),
                })
        })
        .collect::<Result<_, _>>()?;
    let mut cols = vec![Vec::new(); wanted.len()];
    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').map(|s| s.trim()).collect();
        if fields.len() != names.len() {
            return Err(AsymmetryError::Csv {
                line,
                reason: format!("{} fields, the header has {}", fields.len(), names.len()),
            });
        }
        for (c, &i) in index.iter().enumerate() {
            let f = fields[i];
            let v = if f.is_empty() || f.eq_ignore_ascii_case("nan") {
                f64::NAN
            } else {
                f.parse::<f64>().map_err(|_| AsymmetryError::Csv {
                    line,
                    reason: format!("`{f}` in column `{}` is not a number", wanted[c]),
                })?
            };
            cols[c].push(v);
        }
    }
    Ok(cols)
}

/// The (left, right) heel-strike times (s) of a heel-strike table (CSV text, columns
/// `side,time_s`; see [`MeasuredGait::from_csv_str`]).
pub fn parse_heel_strikes(text: &str) -> Result<(Vec<f64>, Vec<f64>), AsymmetryError> {
    let ((hline, header), lines) = csv_lines(text)?;
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().to_ascii_lowercase())
        .collect();
    let col = |w: &str| {
        names
            .iter()
            .position(|n| n == w)
            .ok_or(AsymmetryError::Csv {
                line: hline,
                reason: format!("missing column `{w}` (header: {header})"),
            })
    };
    let (is, it) = (col("side")?, col("time_s")?);
    let (mut left, mut right) = (Vec::new(), Vec::new());
    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').map(|s| s.trim()).collect();
        let get = |i: usize| {
            fields.get(i).copied().ok_or(AsymmetryError::Csv {
                line,
                reason: format!("{} fields, the header has {}", fields.len(), names.len()),
            })
        };
        let t: f64 = get(it)?.parse().map_err(|_| AsymmetryError::Csv {
            line,
            reason: format!("time `{}` is not a number", fields[it]),
        })?;
        if !t.is_finite() {
            return Err(AsymmetryError::Csv {
                line,
                reason: "time is not finite".into(),
            });
        }
        match get(is)?.to_ascii_lowercase().as_str() {
            "left" | "l" => left.push(t),
            "right" | "r" => right.push(t),
            other => {
                return Err(AsymmetryError::Csv {
                    line,
                    reason: format!("side `{other}` is neither left nor right"),
                })
            }
        }
    }
    left.sort_by(f64::total_cmp);
    right.sort_by(f64::total_cmp);
    Ok((left, right))
}

/// Heel strikes estimated from one leg's hip flexion: the times of peak hip flexion,
/// one per cycle (s).
///
/// This is the event the paper proposes for the model in Section 7.2.2 (the moment
/// each leg reaches theta1,max). In real walking peak hip flexion comes in late swing,
/// before initial contact: in the fixture trial (`fixtures/treadmill_walking.c3d`)
/// 0.14 to 0.16 of the cycle before the recorded foot strike. The offset is alike on
/// both sides and cancels in the heel-strike PD to within its spread (0.497 +- 0.009
/// from detected events against 0.493 +- 0.004 from the recorded ones in that
/// trial), but these are not heel strikes: use measured events when there are any. Method: the hip angle minus its mean
/// is treated as theta1 of [`crate::gait`]: turning points located by parabolic
/// interpolation, those within 20 % of the half-range of the mean dropped (jitter
/// around the mean crossing), same-side ones merged to the farthest, and the forward
/// extremes kept that lie between two crossings of the mean (complete cycles).
pub fn detect_heel_strikes(time_s: &[f64], hip_deg: &[f64]) -> Result<Vec<f64>, AsymmetryError> {
    let n = time_s.len().min(hip_deg.len());
    if hip_deg.len() != time_s.len() {
        return Err(AsymmetryError::LengthMismatch {
            what: "hip angle",
            expected: time_s.len(),
            found: hip_deg.len(),
        });
    }
    // Keep the finite samples only (gaps are bridged by the interpolation).
    let (t, x): (Vec<f64>, Vec<f64>) = (0..n)
        .filter(|&i| hip_deg[i].is_finite())
        .map(|i| (time_s[i], hip_deg[i]))
        .unzip();
    if x.is_empty() {
        return Ok(Vec::new());
    }
    let m = x.iter().sum::<f64>() / x.len() as f64;
    let centred: Vec<f64> = x.iter().map(|v| v - m).collect();
    let (lo, hi) = centred
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let threshold = 0.2 * 0.5 * (hi - lo);
    let ev = Sampled::new(&t, &centred).events()?;
    let tps: Vec<_> = ev
        .turning_points
        .into_iter()
        .filter(|tp| tp.theta1.abs() >= threshold)
        .collect();
    let zc = &ev.zero_crossings;
    Ok(merge_turning_points(&tps)
        .into_iter()
        .filter(|e| e.theta1 > 0.0)
        .filter(|e| zc.iter().any(|&z| z < e.t) && zc.iter().any(|&z| z > e.t))
        .map(|e| e.t)
        .collect())
}

/// Resamples `x(t)` over [start, end) to `m` points at start + j (end - start) / m,
/// j = 0..m-1, by cubic Hermite interpolation with central-difference slopes
/// (one-sided at the ends of the data). Fails if the window is not inside the samples
/// or a sample used is not finite.
pub fn resample_cycle(
    t: &[f64],
    x: &[f64],
    start: f64,
    end: f64,
    m: usize,
) -> Result<Vec<f64>, AsymmetryError> {
    let n = t.len();
    if x.len() != n {
        return Err(AsymmetryError::LengthMismatch {
            what: "signal",
            expected: n,
            found: x.len(),
        });
    }
    if n < 2 || !(start >= t[0] && end <= t[n - 1] && end > start) {
        return Err(AsymmetryError::OutsideSamples {
            start_s: start,
            end_s: end,
            first_s: t.first().copied().unwrap_or(f64::NAN),
            last_s: t.last().copied().unwrap_or(f64::NAN),
        });
    }
    let slope = |i: usize| {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        (x[b] - x[a]) / (t[b] - t[a])
    };
    let mut out = Vec::with_capacity(m);
    let mut i = t
        .partition_point(|&ti| ti <= start)
        .saturating_sub(1)
        .min(n - 2);
    for j in 0..m {
        let tq = start + (end - start) * j as f64 / m as f64;
        while i + 2 < n && t[i + 1] <= tq {
            i += 1;
        }
        let lo = i.saturating_sub(1);
        let hi = (i + 2).min(n - 1);
        if let Some(k) = (lo..=hi).find(|&k| !x[k].is_finite()) {
            return Err(AsymmetryError::NonFinite {
                what: "signal",
                index: k,
            });
        }
        out.push(
            CubicHermite::new(t[i], t[i + 1], x[i], x[i + 1], slope(i), slope(i + 1)).value(tq),
        );
    }
    Ok(out)
}

/// The cross-correlation phase difference of one cycle (Section 7.2.1 (1)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CorrelationPeak {
    /// PD: the lag Delta in [0, 1) (fraction of the cycle) maximising
    /// corr(theta_L(t), theta_R(t + Delta)).
    pub pd: f64,
    /// The correlation coefficient at the best discrete lag (dimensionless).
    pub r_max: f64,
}

/// PD by circular cross-correlation of two waveforms sampled at the same M points of a
/// normalised cycle (Section 7.2.1 (1)); see the module docs for the sign convention
/// and the parabolic refinement.
pub fn pd_cross_correlation(
    left: &[f64],
    right: &[f64],
) -> Result<CorrelationPeak, AsymmetryError> {
    let m = left.len();
    if right.len() != m {
        return Err(AsymmetryError::WaveformMismatch {
            left: m,
            right: right.len(),
        });
    }
    if m < 3 {
        return Err(AsymmetryError::BadResolution {
            points: m,
            harmonics: 0,
        });
    }
    let centre = |x: &[f64]| -> Result<Vec<f64>, AsymmetryError> {
        let mean = x.iter().sum::<f64>() / m as f64;
        let c: Vec<f64> = x.iter().map(|v| v - mean).collect();
        let norm = c.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(AsymmetryError::ConstantWaveform);
        }
        Ok(c.into_iter().map(|v| v / norm).collect())
    };
    let (l, r) = (centre(left)?, centre(right)?);
    // r(k) = corr(L_j, R_{j+k}); the means and norms do not change under a circular
    // shift, so the coefficient is the normalised circular inner product.
    let corr: Vec<f64> = (0..m)
        .map(|k| (0..m).map(|j| l[j] * r[(j + k) % m]).sum())
        .collect();
    let (k, &r0) = corr
        .iter()
        .enumerate()
        .fold((0, &f64::NEG_INFINITY), |best, (i, v)| {
            if *v > *best.1 {
                (i, v)
            } else {
                best
            }
        });
    let (rm, rp) = (corr[(k + m - 1) % m], corr[(k + 1) % m]);
    let denom = rm - 2.0 * r0 + rp;
    let delta = if denom < 0.0 {
        (0.5 * (rm - rp) / denom).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    Ok(CorrelationPeak {
        pd: ((k as f64 + delta) / m as f64).rem_euclid(1.0),
        r_max: r0,
    })
}

/// PD from heel-strike timing, (t_HS,R - t_HS,L) / T_stride (Section 7.2.1 (2)).
pub fn pd_heel_strike(t_hs_left: f64, t_hs_right: f64, t_stride: f64) -> f64 {
    (t_hs_right - t_hs_left) / t_stride
}

/// One harmonic of a cycle, theta(t) = ... + A_k cos(2 pi k t + phi_k).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Harmonic {
    /// Order k (1 = fundamental).
    pub k: usize,
    /// Amplitude A_k (unit of the waveform), >= 0.
    pub amplitude: f64,
    /// Phase phi_k (rad), in (-pi, pi].
    pub phase_rad: f64,
}

/// The truncated Fourier series of a waveform sampled at M points t_j = j / M of one
/// cycle (Section 7.2.1 (3)): (a0, harmonics 1..=n). From the discrete Fourier
/// transform X_k = sum_j x_j exp(-2 pi i k j / M): A_k = 2 |X_k| / M, phi_k = arg X_k;
/// exact for a trigonometric polynomial of degree < M / 2.
pub fn fourier_series(x: &[f64], n: usize) -> Result<(f64, Vec<Harmonic>), AsymmetryError> {
    let m = x.len();
    if m < 8 || 2 * n >= m {
        return Err(AsymmetryError::BadResolution {
            points: m,
            harmonics: n,
        });
    }
    let a0 = x.iter().sum::<f64>() / m as f64;
    let harmonics = (1..=n)
        .map(|k| {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, v) in x.iter().enumerate() {
                let a = 2.0 * PI * ((k * j) % m) as f64 / m as f64;
                re += v * a.cos();
                im -= v * a.sin();
            }
            Harmonic {
                k,
                amplitude: 2.0 * re.hypot(im) / m as f64,
                phase_rad: im.atan2(re),
            }
        })
        .collect();
    Ok((a0, harmonics))
}

/// delta phi = phi_R - phi_L wrapped to [0, 2 pi) (rad).
pub fn delta_phi(phi_left: f64, phi_right: f64) -> f64 {
    (phi_right - phi_left).rem_euclid(2.0 * PI)
}

/// Mean and spread over strides.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeanSd {
    /// Mean (circular mean direction for phases and PDs).
    pub mean: f64,
    /// Standard deviation (circular SD sqrt(-2 ln R) for phases and PDs).
    pub sd: f64,
    /// Number of strides.
    pub count: usize,
}

/// Circular mean and SD of angles (rad): mean direction in [0, 2 pi), circular SD
/// sqrt(-2 ln R) (rad). NaN for an empty list.
pub fn circular_stats(angles: &[f64]) -> MeanSd {
    let n = angles.len();
    if n == 0 {
        return MeanSd {
            mean: f64::NAN,
            sd: f64::NAN,
            count: 0,
        };
    }
    let s = angles.iter().map(|a| a.sin()).sum::<f64>() / n as f64;
    let c = angles.iter().map(|a| a.cos()).sum::<f64>() / n as f64;
    let r = s.hypot(c).min(1.0);
    MeanSd {
        mean: s.atan2(c).rem_euclid(2.0 * PI),
        // At R = 1, -2 ln R is -0.0, and max(-0.0, 0.0) may return either zero (which
        // one differed between build profiles); the square root of -0.0 is -0.0.
        sd: (-2.0 * r.ln()).max(0.0).sqrt().abs(),
        count: n,
    }
}

/// Circular mean and SD of cycle fractions (PDs): [`circular_stats`] of 2 pi x, mapped
/// back to [0, 1) and cycle fractions.
pub fn circular_stats_cycles(fractions: &[f64]) -> MeanSd {
    let a: Vec<f64> = fractions.iter().map(|x| 2.0 * PI * x).collect();
    let s = circular_stats(&a);
    MeanSd {
        mean: (s.mean / (2.0 * PI)).rem_euclid(1.0),
        sd: s.sd / (2.0 * PI),
        count: s.count,
    }
}

fn linear_stats(x: &[f64]) -> MeanSd {
    let n = x.len();
    if n == 0 {
        return MeanSd {
            mean: f64::NAN,
            sd: f64::NAN,
            count: 0,
        };
    }
    let m = x.iter().sum::<f64>() / n as f64;
    let sd = if n > 1 {
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    MeanSd {
        mean: m,
        sd,
        count: n,
    }
}

/// Where a PD lies against the ranges of Section 7.2.2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PdClass {
    /// |PD - 0.5| <= 0.02: within the variability of healthy adults.
    HealthyVariability,
    /// Outside the healthy band but inside the range the paper gives for pathological
    /// gait, 0.45 to 0.60 (the paper's range contains the healthy band, which takes
    /// precedence).
    PathologicalRange,
    /// Outside both stated ranges.
    OutsideStatedRanges,
    /// A mean over strides outside the healthy band, but within two standard errors
    /// (2 SD/sqrt(n)) of 0.5: the strides scatter too much for the mean to tell a lead
    /// of either limb from anti-phase. Two identical model legs, the right started half
    /// a mean stride after the left, read so when the motion is not periodic: each
    /// stride's own PD is the fixed delay over that stride's time.
    NotDistinguishable,
}

/// Which limb leads, by the sign of PD - 0.5 (Section 7.2.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Lead {
    /// PD < 0.5: the right limb leads the left.
    RightLeads,
    /// PD = 0.5: perfect anti-phase.
    AntiPhase,
    /// PD > 0.5: the right limb lags.
    RightLags,
}

/// Reading of a PD (Section 7.2.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PdInterpretation {
    /// The PD read (fraction of the cycle).
    pub pd: f64,
    /// PD - 0.5.
    pub deviation: f64,
    /// Which limb leads.
    pub lead: Lead,
    /// The range it falls in.
    pub class: PdClass,
}

/// Reads a PD against Section 7.2.2: healthy within +-0.02 of 0.5, pathological gait
/// often 0.45 to 0.60, PD > 0.5 the right limb lagging.
pub fn interpret_pd(pd: f64) -> PdInterpretation {
    let deviation = pd - 0.5;
    let lead = if deviation > 0.0 {
        Lead::RightLags
    } else if deviation < 0.0 {
        Lead::RightLeads
    } else {
        Lead::AntiPhase
    };
    let class = if deviation.abs() <= 0.02 + 1e-12 {
        PdClass::HealthyVariability
    } else if (0.45..=0.60).contains(&pd) {
        PdClass::PathologicalRange
    } else {
        PdClass::OutsideStatedRanges
    };
    PdInterpretation {
        pd,
        deviation,
        lead,
        class,
    }
}

/// [`interpret_pd`] of a mean PD over strides, which is [`PdClass::NotDistinguishable`]
/// instead of a range outside the healthy band when 0.5 lies within two standard
/// errors of the mean (n >= 2 strides; the SD is the circular SD of the strides' PDs).
pub fn interpret_pd_mean(stats: &MeanSd) -> PdInterpretation {
    let mut reading = interpret_pd(stats.mean);
    if reading.class != PdClass::HealthyVariability && stats.count >= 2 {
        let standard_error = stats.sd / (stats.count as f64).sqrt();
        if reading.deviation.abs() <= 2.0 * standard_error {
            reading.class = PdClass::NotDistinguishable;
        }
    }
    reading
}

/// Reading of delta phi_1 against anti-phase, pi (Section 7.2.1 (3)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DeltaPhiInterpretation {
    /// delta phi_1 (rad), in [0, 2 pi).
    pub delta_phi1_rad: f64,
    /// delta phi_1 - pi (rad), in [-pi, pi); negative when the right leg lags.
    pub deviation_from_pi_rad: f64,
    /// The PD a pure delay with this delta phi_1 would have: 1 - delta phi_1 / (2 pi).
    pub equivalent_pd: f64,
    /// That PD read against Section 7.2.2.
    pub pd_reading: PdInterpretation,
}

/// Reads delta phi_1 against pi and as an equivalent PD (module docs, sign convention).
pub fn interpret_delta_phi1(delta_phi1_rad: f64) -> DeltaPhiInterpretation {
    let d = delta_phi1_rad.rem_euclid(2.0 * PI);
    let pd = (1.0 - d / (2.0 * PI)).rem_euclid(1.0);
    DeltaPhiInterpretation {
        delta_phi1_rad: d,
        deviation_from_pi_rad: d - PI,
        equivalent_pd: pd,
        pd_reading: interpret_pd(pd),
    }
}

/// Left versus right step length (Section 7.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StepLengthAsymmetry {
    /// Step length of the left leg's swing (m).
    pub left_m: f64,
    /// Step length of the right leg's swing (m).
    pub right_m: f64,
    /// Symmetry index 2 |L - R| / (L + R) (dimensionless; x 100 for per cent).
    pub symmetry_index: f64,
    /// Ratio L / R (dimensionless).
    pub ratio_left_to_right: f64,
}

/// Step-length asymmetry of two step lengths (m).
pub fn step_length_asymmetry(
    left_m: f64,
    right_m: f64,
) -> Result<StepLengthAsymmetry, AsymmetryError> {
    for (what, value) in [("left", left_m), ("right", right_m)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(AsymmetryError::BadStepLength { what, value });
        }
    }
    Ok(StepLengthAsymmetry {
        left_m,
        right_m,
        symmetry_index: 2.0 * (left_m - right_m).abs() / (left_m + right_m),
        ratio_left_to_right: left_m / right_m,
    })
}

/// Section 7.2's step lengths per leg, (L1 + L2) sin(2 theta1,max) with each leg's own
/// lengths (m) and amplitude (rad), and their asymmetry. Named by the swinging leg.
/// (The paper's sentence attributes the right leg's expression to "the step from the
/// left leg", i.e. names a step by the stance leg; only the naming differs.)
pub fn paper_step_asymmetry(
    left: (f64, f64, f64),
    right: (f64, f64, f64),
) -> Result<StepLengthAsymmetry, AsymmetryError> {
    let step = |(l1, l2, th): (f64, f64, f64)| crate::gait::paper_step_length(l1, l2, th);
    step_length_asymmetry(step(left), step(right))
}

/// Options of [`analyse`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AsymmetryOptions {
    /// Points M per normalised cycle (default 100: 1 % of the cycle).
    pub points_per_cycle: usize,
    /// Harmonics N of the Fourier series (default 5).
    pub harmonics: usize,
}

impl AsymmetryOptions {
    /// Checks the resolution: at least 8 points per cycle and 1 to (points - 1) / 2
    /// harmonics, fewer than half the points.
    pub fn validate(&self) -> Result<(), AsymmetryError> {
        let (points, harmonics) = (self.points_per_cycle, self.harmonics);
        if points < 8 || 2 * harmonics >= points || harmonics == 0 {
            return Err(AsymmetryError::BadResolution { points, harmonics });
        }
        Ok(())
    }
}

impl Default for AsymmetryOptions {
    fn default() -> Self {
        AsymmetryOptions {
            points_per_cycle: 100,
            harmonics: 5,
        }
    }
}

/// Mean and SD of delta phi_k over strides.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HarmonicShift {
    /// Order k.
    pub k: usize,
    /// Circular mean of delta phi_k (rad), in [0, 2 pi).
    pub mean_rad: f64,
    /// Circular SD (rad).
    pub sd_rad: f64,
    /// Mean left amplitude A_k,L (deg).
    pub left_amplitude_deg: f64,
    /// Mean right amplitude A_k,R (deg).
    pub right_amplitude_deg: f64,
}

/// The phase measures of one joint over the strides.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointPhase {
    /// PD by cross-correlation (method 1), circular statistics, cycle fractions.
    pub pd_xcorr: MeanSd,
    /// The correlation coefficient at the peak (linear statistics).
    pub peak_correlation: MeanSd,
    /// The PD implied by delta phi_1 (method 3), 1 - delta phi_1 / (2 pi).
    pub pd_harmonic: MeanSd,
    /// delta phi_k per harmonic.
    pub delta_phi: Vec<HarmonicShift>,
    /// Reading of the mean cross-correlation PD (Section 7.2.2).
    pub pd_xcorr_reading: PdInterpretation,
    /// Reading of the mean delta phi_1 against pi.
    pub delta_phi1_reading: DeltaPhiInterpretation,
}

/// Per-stride values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StrideRecord {
    /// Left heel strike opening the stride (s).
    pub start_s: f64,
    /// Next left heel strike (s).
    pub end_s: f64,
    /// PD from heel-strike timing, if a right heel strike falls in the stride.
    pub pd_heel_strike: Option<f64>,
    /// Hip PD by cross-correlation.
    pub hip_pd_xcorr: f64,
    /// Knee PD by cross-correlation.
    pub knee_pd_xcorr: f64,
    /// Hip delta phi_1 (rad).
    pub hip_delta_phi1_rad: f64,
    /// Knee delta phi_1 (rad).
    pub knee_delta_phi1_rad: f64,
}

/// A stride left out, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SkippedStride {
    /// Start (s).
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
    /// Why.
    pub reason: String,
}

/// The asymmetry report of one trial (Section 7.2.1 and 7.2.2).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AsymmetryReport {
    /// Strides analysed.
    pub strides: usize,
    /// How strides are cut.
    pub stride_segmentation: String,
    /// How means and SDs are formed.
    pub statistics: &'static str,
    /// The options used.
    pub options: AsymmetryOptions,
    /// Stride time (s), linear statistics.
    pub stride_time_s: MeanSd,
    /// PD from heel-strike timing (method 2), circular statistics.
    pub pd_heel_strike: MeanSd,
    /// Reading of the mean heel-strike PD.
    pub pd_heel_strike_reading: PdInterpretation,
    /// Hip flexion.
    pub hip: JointPhase,
    /// Knee flexion.
    pub knee: JointPhase,
    /// Per-stride values.
    pub per_stride: Vec<StrideRecord>,
    /// Strides left out.
    pub skipped: Vec<SkippedStride>,
}

struct JointStride {
    pd: CorrelationPeak,
    left: Vec<Harmonic>,
    right: Vec<Harmonic>,
}

fn joint_stride(
    g: &MeasuredGait,
    joint: Joint,
    start: f64,
    end: f64,
    o: &AsymmetryOptions,
) -> Result<JointStride, AsymmetryError> {
    let (l, r) = g.signals(joint);
    let lw = resample_cycle(&g.time_s, l, start, end, o.points_per_cycle)?;
    let rw = resample_cycle(&g.time_s, r, start, end, o.points_per_cycle)?;
    let pd = pd_cross_correlation(&lw, &rw)?;
    let (_, left) = fourier_series(&lw, o.harmonics)?;
    let (_, right) = fourier_series(&rw, o.harmonics)?;
    Ok(JointStride { pd, left, right })
}

fn joint_summary(strides: &[JointStride], harmonics: usize) -> JointPhase {
    let pds: Vec<f64> = strides.iter().map(|s| s.pd.pd).collect();
    let rs: Vec<f64> = strides.iter().map(|s| s.pd.r_max).collect();
    let dphi = |s: &JointStride, k: usize| delta_phi(s.left[k].phase_rad, s.right[k].phase_rad);
    let pd_h: Vec<f64> = strides
        .iter()
        .map(|s| (1.0 - dphi(s, 0) / (2.0 * PI)).rem_euclid(1.0))
        .collect();
    let delta_phi = (0..harmonics)
        .map(|k| {
            let d: Vec<f64> = strides.iter().map(|s| dphi(s, k)).collect();
            let c = circular_stats(&d);
            let n = strides.len() as f64;
            HarmonicShift {
                k: k + 1,
                mean_rad: c.mean,
                sd_rad: c.sd,
                left_amplitude_deg: strides.iter().map(|s| s.left[k].amplitude).sum::<f64>() / n,
                right_amplitude_deg: strides.iter().map(|s| s.right[k].amplitude).sum::<f64>() / n,
            }
        })
        .collect::<Vec<_>>();
    let pd_xcorr = circular_stats_cycles(&pds);
    JointPhase {
        pd_xcorr,
        peak_correlation: linear_stats(&rs),
        pd_harmonic: circular_stats_cycles(&pd_h),
        pd_xcorr_reading: interpret_pd_mean(&pd_xcorr),
        delta_phi1_reading: interpret_delta_phi1(delta_phi[0].mean_rad),
        delta_phi,
    }
}

/// The phase analysis of a trial: every complete left stride (module docs), the three
/// measures per stride for hip and knee, and their circular means and SDs.
///
/// Strides whose window leaves the samples or contains a missing sample are skipped
/// and listed; the heel-strike PD of a stride without a right heel strike inside it
/// is absent (the other measures still count).
pub fn analyse(g: &MeasuredGait, o: &AsymmetryOptions) -> Result<AsymmetryReport, AsymmetryError> {
    g.validate()?;
    o.validate()?;
    let hs = &g.left_heel_strikes_s;
    if hs.len() < 2 {
        return Err(AsymmetryError::TooFewHeelStrikes { found: hs.len() });
    }
    let mut per_stride = Vec::new();
    let mut skipped = Vec::new();
    let (mut hip, mut knee) = (Vec::new(), Vec::new());
    let mut pd_hs = Vec::new();
    let mut stride_times = Vec::new();
    for w in hs.windows(2) {
        let (start, end) = (w[0], w[1]);
        let both = joint_stride(g, Joint::Hip, start, end, o)
            .and_then(|h| Ok((h, joint_stride(g, Joint::Knee, start, end, o)?)));
        let (h, k) = match both {
            Ok(v) => v,
            Err(e) => {
                skipped.push(SkippedStride {
                    start_s: start,
                    end_s: end,
                    reason: e.to_string(),
                });
                continue;
            }
        };
        let t_stride = end - start;
        let pd = g
            .right_heel_strikes_s
            .iter()
            .find(|&&t| t >= start && t < end)
            .map(|&t| pd_heel_strike(start, t, t_stride));
        if let Some(p) = pd {
            pd_hs.push(p);
        }
        stride_times.push(t_stride);
        per_stride.push(StrideRecord {
            start_s: start,
            end_s: end,
            pd_heel_strike: pd,
            hip_pd_xcorr: h.pd.pd,
            knee_pd_xcorr: k.pd.pd,
            hip_delta_phi1_rad: delta_phi(h.left[0].phase_rad, h.right[0].phase_rad),
            knee_delta_phi1_rad: delta_phi(k.left[0].phase_rad, k.right[0].phase_rad),
        });
        hip.push(h);
        knee.push(k);
    }
    if per_stride.is_empty() {
        return Err(AsymmetryError::NoUsableStride {
            skipped: skipped.len(),
            first_reason: skipped
                .first()
                .map(|s| s.reason.clone())
                .unwrap_or_default(),
        });
    }
    let pd_heel_strike = circular_stats_cycles(&pd_hs);
    Ok(AsymmetryReport {
        strides: per_stride.len(),
        stride_segmentation: format!(
            "left heel strike to next left heel strike; both legs over that window, t = 0 \
             at the left heel strike, resampled to {} points by cubic Hermite interpolation",
            o.points_per_cycle
        ),
        statistics: "PDs and phases: circular mean direction and circular SD sqrt(-2 ln R); \
                     stride time and peak correlation: mean and sample SD",
        options: *o,
        stride_time_s: linear_stats(&stride_times),
        pd_heel_strike,
        pd_heel_strike_reading: interpret_pd_mean(&pd_heel_strike),
        hip: joint_summary(&hip, o.harmonics),
        knee: joint_summary(&knee, o.harmonics),
        per_stride,
        skipped,
    })
}
