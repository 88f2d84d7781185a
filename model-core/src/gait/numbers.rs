//! Gait numbers from the thigh's motion: swings, half period, amplitude, cadence, step
//! length and speed (paper Section 6, and Section 7.2 for the step length per leg).
//!
//! The functions here are pure and do not care where a signal came from. They work on
//! *located events*:
//!
//! - a [`TurningPoint`] is a zero of omega1 (the thigh stops and turns), with theta1
//!   there and, when known, theta2 (needed by the chord and ankle step lengths);
//! - a zero crossing is a time at which theta1 passes the vertical.
//!
//! The simulation code locates these events exactly on its dense output and builds a
//! [`GaitEvents`] directly. Measured or otherwise sampled data goes through [`Sampled`],
//! which locates them by interpolation between samples ([`Sampled::events`]).
//!
//! Conventions (docs/conventions.md, "Gait numbers"): angles in rad from the downward vertical,
//! positive forward; theta1 the thigh, theta2 the shank, both absolute. A *swing* runs
//! from one turning point to the next turning point on the other side of the vertical;
//! consecutive turning points on the same side (wiggles of the fast mode) are merged,
//! keeping the one farthest from the vertical. One swing is one step. Every gait number
//! comes with the number of items it averages and their spread ([`Spread`]).

use serde::{Deserialize, Serialize};

use crate::data::units::{m_per_s_to_km_per_h, per_s_to_per_h, per_s_to_per_min, S_PER_MIN};
use crate::numeric::hermite::CubicHermite;
use crate::numeric::root::bracketed_root;
use crate::simulate::Simulation;
pub use crate::simulate::TurningPoint;

/// Why gait numbers could not be computed. Every failure on input data is one of these;
/// nothing in this module panics on bad data.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GaitError {
    /// Two signals that must be sampled at the same instants have different lengths.
    #[error("{what} has {found} samples but the time axis has {expected}")]
    LengthMismatch {
        /// Which signal.
        what: &'static str,
        /// Length of the time axis.
        expected: usize,
        /// Length of the signal.
        found: usize,
    },
    /// Too few samples to locate anything.
    #[error("{found} samples given, at least {needed} are needed")]
    TooFewSamples {
        /// Number of samples given.
        found: usize,
        /// Number needed.
        needed: usize,
    },
    /// A NaN or infinite value in the input.
    #[error("{what} is not finite at index {index}")]
    NonFinite {
        /// Which signal or field.
        what: &'static str,
        /// Index of the offending sample or event.
        index: usize,
    },
    /// Sample or event times that do not strictly increase.
    #[error("{what} times do not strictly increase at index {index}")]
    NotIncreasing {
        /// Which time list.
        what: &'static str,
        /// Index of the first time not larger than its predecessor.
        index: usize,
    },
    /// Not even one complete swing (two merged turning points on opposite sides).
    #[error(
        "fewer than one complete swing: {turning_points} turning points merge into {merged} \
         extremes, {swings} complete swings (at least 1 needed)"
    )]
    TooFewSwings {
        /// Turning points given.
        turning_points: usize,
        /// Extremes left after merging same-side turning points.
        merged: usize,
        /// Complete swings found.
        swings: usize,
    },
    /// The zero-crossing reading of T1/2 needs at least two zero crossings.
    #[error(
        "{found} zero crossings of theta1, at least 2 are needed for the zero-crossing half period"
    )]
    TooFewZeroCrossings {
        /// Zero crossings given (after `max_swings` is not yet applied).
        found: usize,
    },
    /// A step-length definition that needs theta2 at the turning points did not get it.
    #[error("step definition `{definition}` needs theta2 at every turning point; turning point at t = {t_s} s has none")]
    MissingTheta2 {
        /// The step definition asked for.
        definition: &'static str,
        /// Time of the turning point without theta2 (s).
        t_s: f64,
    },
    /// A step definition that needs the step point's position did not get it.
    #[error("step definition `{definition}` needs the step point's position at every turning point; turning point at t = {t_s} s has none")]
    MissingStepPoint {
        /// The step definition asked for.
        definition: &'static str,
        /// Time of the turning point without a position (s).
        t_s: f64,
    },
    /// A leg length that is not a positive finite number.
    #[error("leg length {what} = {value} m must be positive and finite")]
    BadLength {
        /// `"L1"` or `"L2"`.
        what: &'static str,
        /// The value given (m).
        value: f64,
    },
    /// `max_swings = Some(0)` asks for an average over nothing.
    #[error("max_swings must be at least 1")]
    ZeroMaxSwings,
}

/// The located events of one run: the input of [`gait_numbers`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GaitEvents {
    /// All zeros of omega1 in time order, before any merging.
    pub turning_points: Vec<TurningPoint>,
    /// All zero crossings of theta1 in time order (s). May be left empty when only the
    /// [`HalfPeriodDefinition::Swings`] reading is wanted; when given, it also tells
    /// whether the last cluster of turning points was closed (see [`swings`]).
    pub zero_crossings: Vec<f64>,
}

/// A sampled trajectory, at strictly increasing (not necessarily uniform) times.
///
/// theta1 is required. omega1 (rad/s) sharpens the location of both kinds of event
/// (cubic Hermite interpolation between samples); without it turning points come from
/// a parabola through the three samples around a discrete extremum and zero crossings
/// from a parabola through three samples around the sign change. theta2 (and omega2)
/// only provide theta2 at the turning points, for the chord and ankle step lengths.
#[derive(Clone, Copy, Debug)]
pub struct Sampled<'a> {
    /// Sample times (s), strictly increasing.
    pub t: &'a [f64],
    /// Thigh angle theta1 (rad).
    pub theta1: &'a [f64],
    /// Thigh angular velocity omega1 (rad/s), if sampled.
    pub omega1: Option<&'a [f64]>,
    /// Shank angle theta2 (rad), if sampled.
    pub theta2: Option<&'a [f64]>,
    /// Shank angular velocity omega2 (rad/s), if sampled (used only with theta2).
    pub omega2: Option<&'a [f64]>,
}

/// Sample times t0, t0 + dt, ..., for uniformly sampled data (s).
pub fn uniform_times(t0: f64, dt: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| t0 + dt * i as f64).collect()
}

impl<'a> Sampled<'a> {
    /// theta1 alone at times `t`.
    pub fn new(t: &'a [f64], theta1: &'a [f64]) -> Self {
        Sampled {
            t,
            theta1,
            omega1: None,
            theta2: None,
            omega2: None,
        }
    }

    /// Adds sampled omega1 (rad/s).
    pub fn with_omega1(mut self, omega1: &'a [f64]) -> Self {
        self.omega1 = Some(omega1);
        self
    }

    /// Adds sampled theta2 (rad) and, optionally, omega2 (rad/s).
    pub fn with_theta2(mut self, theta2: &'a [f64], omega2: Option<&'a [f64]>) -> Self {
        self.theta2 = Some(theta2);
        self.omega2 = omega2;
        self
    }

    fn validate(&self) -> Result<(), GaitError> {
        let n = self.t.len();
        if n < 3 {
            return Err(GaitError::TooFewSamples {
                found: n,
                needed: 3,
            });
        }
        let check_len = |what: &'static str, s: &[f64]| -> Result<(), GaitError> {
            if s.len() != n {
                return Err(GaitError::LengthMismatch {
                    what,
                    expected: n,
                    found: s.len(),
                });
            }
            check_finite(what, s)
        };
        check_finite("t", self.t)?;
        check_len("theta1", self.theta1)?;
        if let Some(w) = self.omega1 {
            check_len("omega1", w)?;
        }
        if let Some(th2) = self.theta2 {
            check_len("theta2", th2)?;
        }
        if let Some(w2) = self.omega2 {
            check_len("omega2", w2)?;
        }
        check_increasing("sample", self.t)
    }

    /// Both kinds of event, located by interpolation between samples.
    pub fn events(&self) -> Result<GaitEvents, GaitError> {
        Ok(GaitEvents {
            turning_points: self.turning_points()?,
            zero_crossings: self.zero_crossings()?,
        })
    }

    /// Zeros of omega1, in time order (not merged).
    ///
    /// With omega1: each sign change of omega1 between samples a and b is the root of
    /// the derivative of the cubic Hermite interpolant of theta1 on [t_a, t_b], and
    /// theta1 there is the interpolant's value (error O(h^4) in theta1). Without omega1:
    /// each discrete extremum of theta1 (a sign change of successive differences) is the
    /// vertex of the parabola through the three samples around it. A run of exactly
    /// zero omega1 (or of equal theta1 samples) counts once, at its middle.
    pub fn turning_points(&self) -> Result<Vec<TurningPoint>, GaitError> {
        self.validate()?;
        let (t, th) = (self.t, self.theta1);
        let mut out = Vec::new();
        match self.omega1 {
            Some(w) => {
                for (a, b) in sign_changes(w) {
                    let tp = if b - a >= 2 {
                        // omega1 exactly zero on samples a+1..b-1: take the middle one.
                        let m = (a + b) / 2;
                        (t[m], th[m])
                    } else {
                        CubicHermite::new(t[a], t[b], th[a], th[b], w[a], w[b]).extremum()
                    };
                    out.push(self.turning_point_at(tp.0, tp.1, a));
                }
            }
            None => {
                let diffs: Vec<f64> = th.windows(2).map(|p| p[1] - p[0]).collect();
                for (a, b) in sign_changes(&diffs) {
                    // Differences a and b have opposite signs: the samples a+1..=b are
                    // the extreme (more than one when differences a+1..b-1 are zero).
                    let (tp_t, tp_th) = if b - a >= 2 {
                        let m = (a + 1 + b) / 2;
                        (t[m], th[m])
                    } else {
                        let i = b;
                        parabola_vertex([t[i - 1], t[i], t[i + 1]], [th[i - 1], th[i], th[i + 1]])
                    };
                    out.push(self.turning_point_at(tp_t, tp_th, a));
                }
            }
        }
        Ok(out)
    }

    /// Zero crossings of theta1 (s), in time order.
    ///
    /// Each sign change of theta1 between samples a and b is the root on [t_a, t_b] of
    /// the cubic Hermite interpolant (with omega1) or of the parabola through three
    /// samples around the change (without). A run of exact zeros counts once, at its
    /// middle; touching zero without changing side is not a crossing.
    pub fn zero_crossings(&self) -> Result<Vec<f64>, GaitError> {
        self.validate()?;
        let (t, th) = (self.t, self.theta1);
        let n = t.len();
        let mut out = Vec::new();
        for (a, b) in sign_changes(th) {
            if b - a >= 2 {
                out.push(t[(a + b) / 2]);
                continue;
            }
            let root = match self.omega1 {
                Some(w) => CubicHermite::new(t[a], t[b], th[a], th[b], w[a], w[b]).zero(),
                None => {
                    // Third node on the side where it exists, preferring the nearer.
                    let c = if a == 0 {
                        b + 1
                    } else if b + 1 >= n || (t[a] - t[a - 1]) <= (t[b + 1] - t[b]) {
                        a - 1
                    } else {
                        b + 1
                    };
                    let (xs, ys) = ([t[a], t[b], t[c]], [th[a], th[b], th[c]]);
                    let f = |x: f64| newton_quadratic(xs, ys, x);
                    bracketed_root(f, t[a], th[a], t[b], th[b])
                }
            };
            out.push(root);
        }
        Ok(out)
    }

    /// A turning point at time `tt` with theta1 = `th1`, located in the interval that
    /// starts at sample `a`; theta2 interpolated there if sampled.
    fn turning_point_at(&self, tt: f64, th1: f64, a: usize) -> TurningPoint {
        let theta2 = self.theta2.map(|th2| {
            let n = self.t.len();
            // The interval [t_i, t_{i+1}] that holds tt (tt may be just outside the
            // interval the event was found in when it came from a parabola vertex).
            let mut i = a.min(n - 2);
            while i > 0 && tt < self.t[i] {
                i -= 1;
            }
            while i + 2 < n && tt > self.t[i + 1] {
                i += 1;
            }
            let (ta, tb) = (self.t[i], self.t[i + 1]);
            let h = tb - ta;
            let s = ((tt - ta) / h).clamp(0.0, 1.0);
            match self.omega2 {
                Some(w2) => CubicHermite::new(ta, tb, th2[i], th2[i + 1], w2[i], w2[i + 1])
                    .value_at_fraction(s),
                None => th2[i] + s * (th2[i + 1] - th2[i]),
            }
        });
        TurningPoint {
            t: tt,
            theta1: th1,
            theta2,
        }
    }
}

fn check_finite(what: &'static str, s: &[f64]) -> Result<(), GaitError> {
    match s.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(GaitError::NonFinite { what, index }),
        None => Ok(()),
    }
}

fn check_increasing(what: &'static str, t: &[f64]) -> Result<(), GaitError> {
    match t.windows(2).position(|p| p[1] <= p[0]) {
        Some(i) => Err(GaitError::NotIncreasing { what, index: i + 1 }),
        None => Ok(()),
    }
}

/// Pairs (a, b), a < b, of indices of consecutive *nonzero* entries with opposite
/// signs; entries strictly between a and b are exactly zero.
fn sign_changes(x: &[f64]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut last: Option<usize> = None;
    for (i, &v) in x.iter().enumerate() {
        if v == 0.0 {
            continue;
        }
        if let Some(a) = last {
            if (x[a] > 0.0) != (v > 0.0) {
                out.push((a, i));
            }
        }
        last = Some(i);
    }
    out
}

/// The interpolating parabola through three points (Newton form) evaluated at x.
fn newton_quadratic(xs: [f64; 3], ys: [f64; 3], x: f64) -> f64 {
    let f01 = (ys[1] - ys[0]) / (xs[1] - xs[0]);
    let f12 = (ys[2] - ys[1]) / (xs[2] - xs[1]);
    let f012 = (f12 - f01) / (xs[2] - xs[0]);
    ys[0] + f01 * (x - xs[0]) + f012 * (x - xs[0]) * (x - xs[1])
}

/// Vertex of the parabola through three points (x increasing, the middle one a discrete
/// extremum): (x, y), x clamped to [x0, x2].
fn parabola_vertex(xs: [f64; 3], ys: [f64; 3]) -> (f64, f64) {
    let f01 = (ys[1] - ys[0]) / (xs[1] - xs[0]);
    let f12 = (ys[2] - ys[1]) / (xs[2] - xs[1]);
    let a = (f12 - f01) / (xs[2] - xs[0]);
    if a == 0.0 || !a.is_finite() {
        return (xs[1], ys[1]);
    }
    let x = (0.5 * (xs[0] + xs[1]) - f01 / (2.0 * a)).clamp(xs[0], xs[2]);
    (x, newton_quadratic(xs, ys, x))
}

/// Merges consecutive turning points on the same side of the vertical, keeping the one
/// farthest from it (the first of equals). Turning points exactly at the vertical
/// (theta1 = 0) belong to neither side and are dropped. The result alternates sides.
pub fn merge_turning_points(turning_points: &[TurningPoint]) -> Vec<TurningPoint> {
    let mut out: Vec<TurningPoint> = Vec::new();
    for tp in turning_points.iter().filter(|tp| tp.theta1 != 0.0) {
        match out.last_mut() {
            Some(last) if (last.theta1 > 0.0) == (tp.theta1 > 0.0) => {
                if tp.theta1.abs() > last.theta1.abs() {
                    *last = *tp;
                }
            }
            _ => out.push(*tp),
        }
    }
    out
}

/// One swing (one step): from one merged turning point to the next, on the other side.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Swing {
    /// The extreme the swing starts from.
    pub start: TurningPoint,
    /// The extreme it ends at, on the other side of the vertical.
    pub end: TurningPoint,
}

impl Swing {
    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.end.t - self.start.t
    }

    /// True for a forward swing (ends in front, theta1 > 0 at the end).
    pub fn is_forward(&self) -> bool {
        self.end.theta1 > 0.0
    }

    /// The swing's forward extreme (its endpoint with theta1 > 0).
    pub fn forward_extreme(&self) -> &TurningPoint {
        if self.is_forward() {
            &self.end
        } else {
            &self.start
        }
    }
}

/// The complete swings of a run.
///
/// The turning points are merged ([`merge_turning_points`]) and each consecutive pair
/// of extremes is a swing. When `zero_crossings` is not empty, the last extreme counts
/// only if a zero crossing follows it: otherwise the run ended while still on that side,
/// and a later turning point of the same cluster could have been farther out.
pub fn swings(turning_points: &[TurningPoint], zero_crossings: &[f64]) -> Vec<Swing> {
    let mut merged = merge_turning_points(turning_points);
    if let (Some(last), Some(&zc)) = (merged.last(), zero_crossings.last()) {
        if zc <= last.t {
            merged.pop();
        }
    }
    merged
        .windows(2)
        .map(|p| Swing {
            start: p[0],
            end: p[1],
        })
        .collect()
}

/// The reading of the half period T1/2.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HalfPeriodDefinition {
    /// Mean swing duration (docs/conventions.md "Gait numbers"): for a periodic motion exactly half the period.
    #[default]
    Swings,
    /// Mean spacing of successive zero crossings of theta1 (the paper's reading of its
    /// Figures 4 and 5, Section 6).
    ZeroCrossings,
}

/// The definition of the step length.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepDefinition {
    /// (L1 + L2) sin(2 theta1,max), as the paper evaluates it in Section 6 (which writes
    /// 2 L sin(theta) but computes L sin(2 theta)) and uses per leg in Section 7.2.
    #[default]
    Paper,
    /// Straight-line distance between the ankle positions at the two turning points of
    /// a swing; the ankle is at x = L1 sin th1 + L2 sin th2, y = -L1 cos th1 - L2 cos th2
    /// relative to the hip. Needs theta2 at the turning points.
    Chord,
    /// Horizontal travel of the ankle over the swing, |x_end - x_start|. Needs theta2.
    Ankle,
}

impl StepDefinition {
    fn name(self) -> &'static str {
        match self {
            StepDefinition::Paper => "paper",
            StepDefinition::Chord => "chord",
            StepDefinition::Ankle => "ankle",
        }
    }
}

/// Options of [`gait_numbers`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GaitOptions {
    /// The reading of T1/2.
    pub half_period: HalfPeriodDefinition,
    /// The step-length definition.
    pub step: StepDefinition,
    /// Average only the first N complete swings (and, for the zero-crossing half
    /// period, the first N zero-crossing intervals); `None` uses all.
    pub max_swings: Option<usize>,
}

/// Spread of the per-item values behind a gait number: sample standard deviation
/// (n - 1 in the denominator, 0 for one item), extremes and count. Same unit as the
/// number it accompanies.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// Sample standard deviation.
    pub sd: f64,
    /// Smallest item.
    pub min: f64,
    /// Largest item.
    pub max: f64,
    /// Number of items.
    pub count: usize,
}

impl Spread {
    /// Spread of a non-empty list (an empty list gives NaNs and count 0).
    pub fn of(items: &[f64]) -> Spread {
        let n = items.len();
        if n == 0 {
            return Spread {
                sd: f64::NAN,
                min: f64::NAN,
                max: f64::NAN,
                count: 0,
            };
        }
        let m = mean(items);
        let sd = if n > 1 {
            (items.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let min = items.iter().copied().fold(f64::INFINITY, f64::min);
        let max = items.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Spread {
            sd,
            min,
            max,
            count: n,
        }
    }
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// One swing as reported.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SwingRecord {
    /// Start time (s).
    pub start_s: f64,
    /// End time (s).
    pub end_s: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// theta1 at the start (rad).
    pub theta1_start_rad: f64,
    /// theta1 at the end (rad).
    pub theta1_end_rad: f64,
    /// This swing's step length under the chosen definition (m).
    pub step_length_m: f64,
}

/// The gait numbers of one run (docs/conventions.md "Gait numbers"; paper Section 6).
///
/// Headline numbers follow the definitions: T1/2 is the mean item duration, theta1,max
/// the mean forward extreme, cadence = 1 / T1/2, step length per [`StepDefinition`]
/// (for `paper` evaluated at the mean theta1,max), speed = step length / T1/2. Each
/// `*_spread` describes the per-item values (per swing, per forward extreme or per
/// zero-crossing interval) behind the number.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitReport {
    /// The T1/2 reading used.
    pub half_period_definition: HalfPeriodDefinition,
    /// The step-length definition used.
    pub step_definition: StepDefinition,
    /// The `max_swings` limit applied, if any.
    pub max_swings: Option<usize>,
    /// Thigh and shank lengths L1, L2 (m).
    pub leg_lengths_m: [f64; 2],
    /// Number of complete swings averaged.
    pub swings: usize,
    /// Complete swings available in the run (before `max_swings`).
    pub swings_available: usize,
    /// Raw turning points given (before merging).
    pub raw_turning_points: usize,
    /// Half period T1/2 (s).
    pub half_period_s: f64,
    /// Spread of the swing durations or zero-crossing intervals (s).
    pub half_period_spread_s: Spread,
    /// Amplitude theta1,max: mean forward extreme (rad).
    pub theta1_max_rad: f64,
    /// Spread of the forward extremes (rad).
    pub theta1_max_spread_rad: Spread,
    /// Cadence 1 / T1/2 (steps/s).
    pub cadence_steps_per_s: f64,
    /// Cadence (steps/min).
    pub cadence_steps_per_min: f64,
    /// Cadence (steps/h).
    pub cadence_steps_per_h: f64,
    /// Spread of 1 / (item duration) (steps/min).
    pub cadence_spread_steps_per_min: Spread,
    /// Step length (m).
    pub step_length_m: f64,
    /// Spread of the per-swing step lengths (m).
    pub step_length_spread_m: Spread,
    /// Speed = step length / T1/2 (m/s).
    pub speed_m_s: f64,
    /// Speed (km/h).
    pub speed_km_h: f64,
    /// Spread of per-swing step length / duration (m/s); with the zero-crossing T1/2,
    /// of per-swing step length / T1/2.
    pub speed_spread_m_s: Spread,
    /// Times of the merged extremes (the swing boundaries) over the whole run (s).
    pub turning_points_s: Vec<f64>,
    /// Zero crossings of theta1 over the whole run (s).
    pub zero_crossings_s: Vec<f64>,
    /// The swings averaged, in order.
    pub swing_list: Vec<SwingRecord>,
}

/// Ankle position relative to the hip (m): x forward, y up.
pub fn ankle_position(l1: f64, l2: f64, theta1: f64, theta2: f64) -> (f64, f64) {
    (
        l1 * theta1.sin() + l2 * theta2.sin(),
        -l1 * theta1.cos() - l2 * theta2.cos(),
    )
}

/// The paper's step length (L1 + L2) sin(2 theta1,max) (m), Section 6 and 7.2.
pub fn paper_step_length(l1: f64, l2: f64, theta1_max: f64) -> f64 {
    (l1 + l2) * (2.0 * theta1_max).sin()
}

/// One swing's step length (m) under `definition`.
pub fn swing_step_length(
    swing: &Swing,
    l1: f64,
    l2: f64,
    definition: StepDefinition,
) -> Result<f64, GaitError> {
    if definition == StepDefinition::Paper {
        return Ok(paper_step_length(l1, l2, swing.forward_extreme().theta1));
    }
    let th2 = |tp: &TurningPoint| {
        tp.theta2.ok_or(GaitError::MissingTheta2 {
            definition: definition.name(),
            t_s: tp.t,
        })
    };
    let (xa, ya) = ankle_position(l1, l2, swing.start.theta1, th2(&swing.start)?);
    let (xb, yb) = ankle_position(l1, l2, swing.end.theta1, th2(&swing.end)?);
    Ok(match definition {
        StepDefinition::Chord => (xb - xa).hypot(yb - ya),
        _ => (xb - xa).abs(),
    })
}

/// The gait numbers of a run from its located events, with thigh and shank lengths
/// `l1`, `l2` (m).
///
/// Errors: fewer than one complete swing ([`GaitError::TooFewSwings`]); for the
/// zero-crossing T1/2, fewer than two zero crossings; theta2 missing for the chord or
/// ankle step; non-finite or non-increasing event times; bad lengths.
pub fn gait_numbers(
    events: &GaitEvents,
    l1: f64,
    l2: f64,
    options: &GaitOptions,
) -> Result<GaitReport, GaitError> {
    check_gait_input(events, &[l1, l2], options)?;
    let step_of = |sw: &Swing| swing_step_length(sw, l1, l2, options.step);
    numbers_of(events, [l1, l2], l1 + l2, &step_of, options)
}

/// The position (m, x forward, y up, relative to the pivot) of the distal end of a
/// chain of segments of `lengths` (m) at absolute angles `angles` (rad, from the
/// downward vertical, positive forward): sum_k L_k (sin theta_k, -cos theta_k). With
/// two segments it is [`ankle_position`].
pub fn step_point_position(lengths: &[f64], angles: &[f64]) -> (f64, f64) {
    lengths
        .iter()
        .zip(angles)
        .fold((0.0, 0.0), |(x, y), (l, th)| {
            (x + l * th.sin(), y - l * th.cos())
        })
}

/// The leg of a step on a chain of any length (issue 22): the segments above the step
/// point, and where the step point is at each turning point.
#[derive(Clone, Copy, Debug)]
pub struct StepLeg<'a> {
    /// Lengths of the segments above the step point, proximal first (m); their sum is
    /// L_leg of the paper's step L_leg sin(2 theta1,max).
    pub lengths_m: &'a [f64],
    /// The step point's position (m, [`step_point_position`]) at each entry of the
    /// events' `turning_points`, in the same order; needed by the chord and ankle
    /// definitions only.
    pub step_points_m: Option<&'a [(f64, f64)]>,
}

/// The gait numbers of a run of a chain whose leg of a step is `leg` (the paper's
/// definition with L_leg the summed length above the step point; the chord and ankle
/// definitions with the step point's positions). With the two segments of the paper's
/// leg this is [`gait_numbers`], number for number. `leg_lengths_m` of the report holds
/// the leg's first two lengths (0 for a leg of one segment).
pub fn chain_gait_numbers(
    events: &GaitEvents,
    leg: &StepLeg<'_>,
    options: &GaitOptions,
) -> Result<GaitReport, GaitError> {
    check_gait_input(events, leg.lengths_m, options)?;
    let tps = &events.turning_points;
    if let Some(points) = leg.step_points_m {
        if points.len() != tps.len() {
            return Err(GaitError::LengthMismatch {
                what: "step point positions",
                expected: tps.len(),
                found: points.len(),
            });
        }
    }
    let leg_m: f64 = leg.lengths_m.iter().sum();
    let position = |tp: &TurningPoint| {
        let missing = GaitError::MissingStepPoint {
            definition: options.step.name(),
            t_s: tp.t,
        };
        // The swings hold copies of the turning points: times match exactly.
        let i = tps
            .iter()
            .position(|p| p.t == tp.t)
            .ok_or(missing.clone())?;
        leg.step_points_m.map(|p| p[i]).ok_or(missing)
    };
    let step_of = |sw: &Swing| -> Result<f64, GaitError> {
        if options.step == StepDefinition::Paper {
            return Ok(leg_m * (2.0 * sw.forward_extreme().theta1).sin());
        }
        let (xa, ya) = position(&sw.start)?;
        let (xb, yb) = position(&sw.end)?;
        Ok(match options.step {
            StepDefinition::Chord => (xb - xa).hypot(yb - ya),
            _ => (xb - xa).abs(),
        })
    };
    let l = |i: usize| leg.lengths_m.get(i).copied().unwrap_or(0.0);
    numbers_of(events, [l(0), l(1)], leg_m, &step_of, options)
}

/// The gait numbers of checked events, with each swing's step from `step_of` and the
/// paper's step L_leg sin(2 theta1,max) from `leg_m` (m).
fn numbers_of(
    events: &GaitEvents,
    leg_lengths_m: [f64; 2],
    leg_m: f64,
    step_of: &dyn Fn(&Swing) -> Result<f64, GaitError>,
    options: &GaitOptions,
) -> Result<GaitReport, GaitError> {
    let tps = &events.turning_points;
    let merged = merge_turning_points(tps);
    let all = swings(tps, &events.zero_crossings);
    if all.is_empty() {
        return Err(GaitError::TooFewSwings {
            turning_points: tps.len(),
            merged: merged.len(),
            swings: 0,
        });
    }
    let limit = options.max_swings.unwrap_or(usize::MAX);
    let used: Vec<Swing> = all.iter().copied().take(limit).collect();

    let durations = half_period_items(&used, &events.zero_crossings, options.half_period, limit)?;
    let half_period = mean(&durations);
    let amplitudes: Vec<f64> = forward_extremes(&used).iter().map(|e| e.theta1).collect();
    let theta1_max = mean(&amplitudes);
    let steps: Vec<f64> = used.iter().map(step_of).collect::<Result<_, _>>()?;
    let step_length = match options.step {
        StepDefinition::Paper => leg_m * (2.0 * theta1_max).sin(),
        _ => mean(&steps),
    };
    let cadence_items: Vec<f64> = durations.iter().map(|d| S_PER_MIN / d).collect();
    let speed_items = speed_items(&steps, &durations, half_period, options.half_period);
    let cadence = 1.0 / half_period;
    let speed = step_length / half_period;

    Ok(GaitReport {
        half_period_definition: options.half_period,
        step_definition: options.step,
        max_swings: options.max_swings,
        leg_lengths_m,
        swings: used.len(),
        swings_available: all.len(),
        raw_turning_points: tps.len(),
        half_period_s: half_period,
        half_period_spread_s: Spread::of(&durations),
        theta1_max_rad: theta1_max,
        theta1_max_spread_rad: Spread::of(&amplitudes),
        cadence_steps_per_s: cadence,
        cadence_steps_per_min: per_s_to_per_min(cadence),
        cadence_steps_per_h: per_s_to_per_h(cadence),
        cadence_spread_steps_per_min: Spread::of(&cadence_items),
        step_length_m: step_length,
        step_length_spread_m: Spread::of(&steps),
        speed_m_s: speed,
        speed_km_h: m_per_s_to_km_per_h(speed),
        speed_spread_m_s: Spread::of(&speed_items),
        turning_points_s: merged.iter().map(|tp| tp.t).collect(),
        zero_crossings_s: events.zero_crossings.clone(),
        swing_list: swing_records(&used, &steps),
    })
}

/// The input of [`gait_numbers`] is usable: positive finite lengths, a non-zero swing
/// limit, finite turning points and zero crossings, each in increasing time.
fn check_gait_input(
    events: &GaitEvents,
    lengths: &[f64],
    options: &GaitOptions,
) -> Result<(), GaitError> {
    const NAMES: [&str; 6] = ["L1", "L2", "L3", "L4", "L5", "L6"];
    if lengths.is_empty() {
        return Err(GaitError::BadLength {
            what: "L1",
            value: f64::NAN,
        });
    }
    for (i, &value) in lengths.iter().enumerate() {
        if !(value.is_finite() && value > 0.0) {
            let what = NAMES.get(i).copied().unwrap_or("L7 or later");
            return Err(GaitError::BadLength { what, value });
        }
    }
    if options.max_swings == Some(0) {
        return Err(GaitError::ZeroMaxSwings);
    }
    let tps = &events.turning_points;
    for (i, tp) in tps.iter().enumerate() {
        if !tp.t.is_finite() {
            return Err(GaitError::NonFinite {
                what: "turning point time",
                index: i,
            });
        }
        if !tp.theta1.is_finite() {
            return Err(GaitError::NonFinite {
                what: "turning point theta1",
                index: i,
            });
        }
        if tp.theta2.is_some_and(|x| !x.is_finite()) {
            return Err(GaitError::NonFinite {
                what: "turning point theta2",
                index: i,
            });
        }
    }
    let tp_times: Vec<f64> = tps.iter().map(|tp| tp.t).collect();
    check_increasing("turning point", &tp_times)?;
    check_finite("zero crossing", &events.zero_crossings)?;
    check_increasing("zero crossing", &events.zero_crossings)
}

/// The items averaged into T1/2 (s): each used swing's duration, or the intervals
/// between successive zero crossings (at most `limit` of them).
fn half_period_items(
    used: &[Swing],
    zero_crossings: &[f64],
    definition: HalfPeriodDefinition,
    limit: usize,
) -> Result<Vec<f64>, GaitError> {
    Ok(match definition {
        HalfPeriodDefinition::Swings => used.iter().map(Swing::duration).collect(),
        HalfPeriodDefinition::ZeroCrossings => {
            let zc = zero_crossings;
            if zc.len() < 2 {
                return Err(GaitError::TooFewZeroCrossings { found: zc.len() });
            }
            zc.windows(2).map(|p| p[1] - p[0]).take(limit).collect()
        }
    })
}

/// The forward extremes: the distinct endpoints with theta1 > 0 of the swings used, in
/// time order.
fn forward_extremes(used: &[Swing]) -> Vec<TurningPoint> {
    let mut extremes: Vec<TurningPoint> = Vec::new();
    for sw in used {
        for tp in [sw.start, sw.end] {
            if tp.theta1 > 0.0 && !matches!(extremes.last(), Some(e) if e.t == tp.t) {
                extremes.push(tp);
            }
        }
    }
    extremes
}

/// The items of the speed's spread (m/s): each swing's step over its own duration, or
/// over the mean T1/2 for the zero-crossing half period.
fn speed_items(
    steps: &[f64],
    durations: &[f64],
    half_period: f64,
    definition: HalfPeriodDefinition,
) -> Vec<f64> {
    match definition {
        HalfPeriodDefinition::Swings => steps.iter().zip(durations).map(|(s, d)| s / d).collect(),
        HalfPeriodDefinition::ZeroCrossings => steps.iter().map(|s| s / half_period).collect(),
    }
}

/// One [`SwingRecord`] per used swing with its step length (m).
fn swing_records(used: &[Swing], steps: &[f64]) -> Vec<SwingRecord> {
    used.iter()
        .zip(steps)
        .map(|(sw, &step)| SwingRecord {
            start_s: sw.start.t,
            end_s: sw.end.t,
            duration_s: sw.duration(),
            theta1_start_rad: sw.start.theta1,
            theta1_end_rad: sw.end.theta1,
            step_length_m: step,
        })
        .collect()
}

/// Fraction of the sampled time with the knee hyperextended, theta2 > theta1
/// (docs/conventions.md "Angles", paper after Eq. 29). Between samples theta2 - theta1 is taken
/// as linear, so a sign change contributes the exact part of its interval. Over
/// [t_first, t_last]; dimensionless in [0, 1].
pub fn hyperextension_fraction(
    t: &[f64],
    theta1: &[f64],
    theta2: &[f64],
) -> Result<f64, GaitError> {
    let n = t.len();
    if n < 2 {
        return Err(GaitError::TooFewSamples {
            found: n,
            needed: 2,
        });
    }
    for (what, s) in [("theta1", theta1), ("theta2", theta2)] {
        if s.len() != n {
            return Err(GaitError::LengthMismatch {
                what,
                expected: n,
                found: s.len(),
            });
        }
        check_finite(what, s)?;
    }
    check_finite("t", t)?;
    check_increasing("sample", t)?;
    let mut hyper = 0.0;
    for i in 0..n - 1 {
        let (da, db) = (theta2[i] - theta1[i], theta2[i + 1] - theta1[i + 1]);
        let h = t[i + 1] - t[i];
        hyper += if da > 0.0 && db > 0.0 {
            h
        } else if da > 0.0 && db <= 0.0 {
            h * da / (da - db)
        } else if da <= 0.0 && db > 0.0 {
            h * db / (db - da)
        } else {
            0.0
        };
    }
    Ok(hyper / (t[n - 1] - t[0]))
}

// The gait numbers of a run live here, with the definitions, rather than in `simulate`,
// which then needs nothing from this layer.
impl Simulation {
    /// The inputs of [`gait_numbers`]: turning points and zero crossings.
    pub fn gait_events(&self) -> GaitEvents {
        GaitEvents {
            turning_points: self.turning_points.clone(),
            zero_crossings: self.zero_crossings_s.clone(),
        }
    }

    /// The gait numbers of the run (docs/conventions.md "Gait numbers", paper Section 6) with the
    /// model's L1 and L2. Needs two or more segments.
    pub fn gait_numbers(&self, options: &GaitOptions) -> Result<GaitReport, GaitError> {
        let l = |i: usize| self.segment_lengths_m.get(i).copied().unwrap_or(f64::NAN);
        gait_numbers(&self.gait_events(), l(0), l(1), options)
    }
}
