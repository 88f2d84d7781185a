//! The road to chaos along the slope: a walker's gait followed over a range of slopes,
//! its bifurcation diagram, the period doublings, the largest Lyapunov exponent of the
//! stride map where the motion is aperiodic, and the slope past which it falls.
//!
//! For each slope (a grid, in increasing order):
//! - the **period-one gait** is continued by Newton's method from the gait at the
//!   previous slope (a fresh multi-start search, [`find_gaits`], where there is none),
//!   with the eigenvalues of its linearised stride map, stable or not;
//! - the **attractor** is the orbit of the stride map started on the gait, nudged by
//!   1e-7 rad, when the gait is stable, and otherwise where the previous slope's orbit
//!   ended (the nudged gait at a chunk's first slope or after a fall): `transient`
//!   strides are discarded, the next `strides` recorded. The ordinate of the bifurcation diagram is the stance angle theta1
//!   just after each recorded strike (Garcia et al. 1998, Fig. 6; Goswami et al. 1998,
//!   Fig. 9);
//! - its **period**: the least p in 1, 2, 4, ... (up to 64, and at most half the
//!   strides tested) over which the recorded stance
//!   angles nearly repeat, confirmed by Newton's method on the p-fold stride map (a
//!   stable periodic orbit found exactly, so a slowly converging transient near a flip
//!   is not mistaken for a longer period), or failing that the strict test
//!   |theta_{k+p} - theta_k| < `period_tolerance` over every recorded stride; none, and
//!   the orbit is aperiodic: chaotic, or a period too long to resolve;
//! - an orbit with no period yet may be a **transient** that has not settled (near a
//!   flip an orbit leaves the unstable period-one gait so slowly that 200 strides of
//!   the simplest walker at 0.015115 rad look aperiodic, with a small positive
//!   exponent, where 2000 show period 2): such an orbit is walked on, `strides` more
//!   strides at a time, each new record tested for a period again, up to
//!   `settle_strides` strides at the slope. An orbit still without a period there is
//!   **settled** (chaotic) only if its Lyapunov exponent has converged, the estimates
//!   over the two halves of [`SweepOptions::lyapunov_strides`] agreeing to
//!   [`LYAPUNOV_AGREEMENT`]; otherwise the slope is reported **not settled**, neither
//!   periodic nor chaotic;
//! - where it is aperiodic, the **largest Lyapunov exponent** of the stride map, per
//!   stride: lambda = (1/n) sum ln |J_k v_k| over n strides of the orbit, v_k the
//!   renormalised tangent vector (Benettin et al. 1980), J_k the exact Jacobian of the
//!   stride map on the section ([`Walking::step`]). On a period-one orbit the same sum
//!   gives ln |lambda_max| of the gait's eigenvalues, which the tests check;
//! - a stride that ends without a heel strike (the walker falls back or forward) ends
//!   the orbit: the slope **fell**.
//!
//! The first period doubling is where an eigenvalue of the continued period-one gait
//! crosses -1; the grid brackets it and [`SweepReport::first_period_doubling_slope`] is
//! refined inside the bracket by bisection on the continued gait (the bracket itself is
//! reported too). The later doublings are read off the periods of the attractor: midway
//! between the first slope of period 2p and the last slope of period p before it.
//!
//! The grid is cut into [`DEFAULT_CHUNKS`] contiguous chunks run in parallel (rayon's
//! global pool); the continuation runs within a chunk, so the first slope of each chunk
//! searches afresh. The number of chunks is fixed, not the number of cores, so that a
//! sweep gives the same result on any machine.

use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::builtin::BoxedWalker;
use super::fixed_point::{eigenvalues, find_gaits, newton, spectral_radius, Gait, GaitSearch};
use super::section::Walking;

/// Chunks of a sweep's grid by default: a fixed number, not one per core, because each
/// chunk's first slope starts afresh, so the chunking is part of the result; 8 keeps up
/// to 8 cores busy.
pub const DEFAULT_CHUNKS: usize = 8;

/// How to sweep.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// The slopes (rad), increasing.
    pub slopes: Vec<f64>,
    /// Strides recorded per slope (after the transient).
    pub strides: usize,
    /// Strides discarded per slope before recording.
    pub transient: usize,
    /// Two stance angles closer than this (rad) are the same point of a periodic orbit.
    pub period_tolerance: f64,
    /// Strides over which the Lyapunov exponent is averaged (aperiodic orbits only).
    pub lyapunov_strides: usize,
    /// The most strides walked at one slope (transient included) while an orbit with
    /// no period is given time to settle; at most the transient and recorded strides,
    /// no extension.
    pub settle_strides: usize,
    /// Contiguous chunks the grid is cut into for the parallel run (at least 1).
    pub chunks: usize,
    /// The gait search.
    pub search: GaitSearch,
}

impl SweepOptions {
    /// `count` slopes evenly from `from` to `to` (rad), `strides` strides each: the
    /// first half discarded as transient, the second recorded.
    pub fn evenly(from: f64, to: f64, count: usize, strides: usize) -> SweepOptions {
        let slopes = (0..count)
            .map(|k| {
                if count == 1 {
                    from
                } else {
                    from + (to - from) * k as f64 / (count - 1) as f64
                }
            })
            .collect();
        let transient = strides / 2;
        SweepOptions {
            slopes,
            strides: strides - transient,
            transient,
            period_tolerance: 1e-6,
            lyapunov_strides: 200,
            settle_strides: default_settle_strides(strides),
            chunks: DEFAULT_CHUNKS,
            search: GaitSearch::default(),
        }
    }
}

/// The strides an orbit with no period may walk at one slope by default, for `strides`
/// strides per slope: ten times as many, and at least [`MIN_SETTLE_STRIDES`], at most
/// [`MAX_STRIDES`].
pub fn default_settle_strides(strides: usize) -> usize {
    strides
        .saturating_mul(10)
        .clamp(MIN_SETTLE_STRIDES, MAX_STRIDES)
        .max(strides)
}

/// The least default settling budget (strides): the transient of the simplest walker
/// just past its flip (0.015115 rad) settles on period 2 within it.
pub const MIN_SETTLE_STRIDES: usize = 4000;

/// How closely the Lyapunov estimates over the two halves of an orbit must agree for
/// the orbit to count as settled (relative to the larger): 25 %. A chaotic attractor's
/// finite-time exponents over 100 strides scatter by less; an orbit still drifting
/// away from an unstable gait does not keep one exponent.
pub const LYAPUNOV_AGREEMENT: f64 = 0.25;

/// Why a sweep cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// An option outside its range.
    #[error("{field} = {}: {allowed}", crate::numeric::readable::Readable(*value))]
    Invalid {
        /// The option.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The walker could not be built at a slope.
    #[error("the walker cannot be built at slope {slope} rad: {message}")]
    Build {
        /// The slope (rad).
        slope: f64,
        /// Why.
        message: String,
    },
}

/// The continued period-one gait at one slope.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodOne {
    /// The section coordinates just after the strike.
    pub z: Vec<f64>,
    /// The stance angle theta1 just after the strike (rad).
    pub stance_angle: f64,
    /// Eigenvalues (re, im) of the linearised stride map.
    pub eigenvalues: Vec<(f64, f64)>,
    /// Every |lambda| < 1.
    pub stable: bool,
    /// Its step period (s, or sqrt(L/g)).
    pub step_period: f64,
    /// Its speed, step length over step period (m/s, or sqrt(g L)).
    pub speed: f64,
}

/// One slope of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SlopePoint {
    /// The slope (rad).
    pub slope: f64,
    /// The continued period-one gait, if one was found.
    pub period_one: Option<PeriodOne>,
    /// The recorded stance angles just after each strike (rad), in stride order (empty
    /// if the walker fell during the transient).
    pub stance_angles: Vec<f64>,
    /// The distinct stance angles of the attractor (rad), increasing: p values for a
    /// period-p orbit, every recorded value for an aperiodic one.
    pub distinct_stance_angles: Vec<f64>,
    /// The least period p of the attractor (strides); None when aperiodic or fallen.
    pub period: Option<usize>,
    /// The walker fell: a stride ended without a heel strike.
    pub fell: bool,
    /// The largest Lyapunov exponent of the stride map (per stride), for aperiodic
    /// orbits.
    pub lyapunov_exponent: Option<f64>,
    /// Periodic, fallen, or aperiodic with a converged Lyapunov exponent; false for an
    /// orbit that had neither a period nor a converged exponent within
    /// [`SweepOptions::settle_strides`] strides (a transient, not chaos).
    pub settled: bool,
    /// Strides walked at this slope, the transient included.
    pub strides_walked: usize,
}

/// A whole sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepReport {
    /// One entry per slope, in the order of the grid.
    pub points: Vec<SlopePoint>,
    /// The slope (rad) where an eigenvalue of the period-one gait crosses -1, refined
    /// inside the grid interval that brackets it.
    pub first_period_doubling_slope: Option<f64>,
    /// That grid interval (rad).
    pub first_period_doubling_bracket: Option<(f64, f64)>,
    /// The doublings of the attractor's period: (from period p, slope (rad) midway between
    /// the first slope of period 2p and the last of period p before it), p = 1, 2, 4, ...
    pub period_doublings: Vec<(usize, f64)>,
    /// The least grid slope (rad) from which the walker falls at every larger slope of
    /// the grid; None if it walks at the steepest.
    pub falling_slope: Option<f64>,
    /// The least grid slope (rad) from which no period-one gait is found at any larger
    /// slope; None if one is found at the steepest.
    pub no_period_one_slope: Option<f64>,
}

impl SweepReport {
    /// The slopes whose attractor is aperiodic and settled with a positive largest
    /// Lyapunov exponent: the chaotic ones.
    pub fn chaotic(&self) -> impl Iterator<Item = &SlopePoint> {
        self.points
            .iter()
            .filter(|p| p.settled && p.lyapunov_exponent.is_some_and(|l| l > 0.0))
    }

    /// The slopes whose orbit had not settled: no period and no converged Lyapunov
    /// exponent within the settling budget.
    pub fn unsettled(&self) -> impl Iterator<Item = &SlopePoint> {
        self.points.iter().filter(|p| !p.settled)
    }

    /// The largest Lyapunov exponent over the chaotic slopes (per stride).
    pub fn max_lyapunov_exponent(&self) -> Option<f64> {
        self.chaotic()
            .filter_map(|p| p.lyapunov_exponent)
            .reduce(f64::max)
    }
}

/// What one slope hands the next within a chunk: the period-one gait and where the
/// orbit ended (section coordinates).
struct Carry {
    period_one: Option<Vec<f64>>,
    orbit_end: Option<Vec<f64>>,
}

/// The period-one gait at this slope, continued from `previous` or searched afresh;
/// with a fresh search the longest-period stable gait is taken (the first if none is
/// stable).
fn period_one<W: Walking + ?Sized>(
    walker: &W,
    previous: Option<&[f64]>,
    search: &GaitSearch,
) -> Option<Gait> {
    if let Some(z) = previous {
        if let Some(g) = newton(walker, z, search) {
            return Some(g);
        }
    }
    let gaits = find_gaits(walker, search);
    let stable = gaits.iter().position(|g| g.stable).unwrap_or(0);
    gaits.into_iter().nth(stable)
}

/// The least p in 1, 2, 4, ..., 64 with |a_{k+p} - a_k| < tol for every recorded k.
pub fn detect_period(angles: &[f64], tol: f64) -> Option<usize> {
    let mut p = 1;
    while p <= 64 && 2 * p <= angles.len() {
        if angles
            .iter()
            .zip(&angles[p..])
            .all(|(a, b)| (a - b).abs() < tol)
        {
            return Some(p);
        }
        p *= 2;
    }
    None
}

/// The stable periodic orbit the recorded stance angles settle on, as its points in
/// section coordinates (the last one `z_end`'s neighbour), or None.
///
/// The candidate period p is the least in 1, 2, 4, ..., 64 with |theta_{k+p} -
/// theta_k| below 1e3 times the tolerance over the second half of the record; Newton's
/// method on P^p (the p-fold stride map, its Jacobian the product of the p strides')
/// then finds the periodic orbit exactly, which counts if it is stable (every
/// eigenvalue of the product inside the unit circle) and its points are distinct to
/// the tolerance (else the period halves). Without a candidate, or if Newton fails, the
/// strict test (every recorded |theta_{k+p} - theta_k| below the tolerance) decides.
fn periodic_orbit<W: Walking + ?Sized>(
    walker: &W,
    z_end: &[f64],
    angles: &[f64],
    options: &SweepOptions,
) -> Option<Vec<Vec<f64>>> {
    let tol = options.period_tolerance;
    let late = &angles[angles.len() / 2..];
    if let Some(candidate) = detect_period(late, 1e3 * tol) {
        if let Some(orbit) = refine_orbit(walker, z_end, candidate, tol, options.search.tolerance) {
            return Some(orbit);
        }
    }
    let strict = detect_period(angles, tol)?;
    let mut x = z_end.to_vec();
    let mut points = Vec::with_capacity(strict);
    for _ in 0..strict {
        points.push(x.clone());
        x = walker.step(&x, false).ok()?.z;
    }
    Some(points)
}

/// Newton's method on P^p - I from z0; the orbit's points if it converges to a stable
/// orbit, its period reduced while its points repeat.
fn refine_orbit<W: Walking + ?Sized>(
    walker: &W,
    z0: &[f64],
    period: usize,
    tol: f64,
    newton_tolerance: f64,
) -> Option<Vec<Vec<f64>>> {
    let n = walker.section_dim();
    let mut z = nalgebra::DVector::from_column_slice(z0);
    for _ in 0..12 {
        let mut points = Vec::with_capacity(period);
        let mut jac = nalgebra::DMatrix::identity(n, n);
        let mut x = z.as_slice().to_vec();
        for _ in 0..period {
            points.push(x.clone());
            let s = walker.step(&x, true).ok()?;
            jac = s.jacobian.as_ref()? * jac;
            x = s.z;
        }
        let r = nalgebra::DVector::from_column_slice(&x) - &z;
        if r.amax() < newton_tolerance {
            // |mu| < 1 for the eigenvalues mu of the p-fold map's Jacobian iff the orbit
            // is stable, whatever its least period.
            if spectral_radius(&eigenvalues(&jac)) >= 1.0 {
                return None;
            }
            let mut p = period;
            while p > 1
                && (0..p / 2).all(|k| {
                    (walker.stance_angle(&points[k]) - walker.stance_angle(&points[k + p / 2]))
                        .abs()
                        < tol
                })
            {
                p /= 2;
                points.truncate(p);
            }
            return Some(points);
        }
        let step = (jac - nalgebra::DMatrix::identity(n, n))
            .lu()
            .solve(&(-r))?;
        if !step.iter().all(|v| v.is_finite()) || step.amax() > 0.1 {
            return None;
        }
        z += step;
    }
    None
}

/// The largest Lyapunov exponent of the stride map (per stride) along the orbit from
/// z0 over `strides` strides; None if the walker falls first.
pub fn lyapunov_exponent<W: Walking + ?Sized>(
    walker: &W,
    z0: &[f64],
    strides: usize,
) -> Option<f64> {
    lyapunov_halves(walker, z0, strides).map(|(whole, _, _)| whole)
}

/// The Lyapunov exponent over `strides` strides from z0 (Benettin et al. 1980), with
/// its estimates over the first and the second half of them: (whole, first, second),
/// per stride; None if the walker falls first.
fn lyapunov_halves<W: Walking + ?Sized>(
    walker: &W,
    z0: &[f64],
    strides: usize,
) -> Option<(f64, f64, f64)> {
    let n = walker.section_dim();
    let mut z = z0.to_vec();
    let mut v = nalgebra::DVector::from_element(n, 1.0 / (n as f64).sqrt());
    let half = strides / 2;
    let (mut first, mut second) = (0.0, 0.0);
    for k in 0..strides {
        let s = walker.step(&z, true).ok()?;
        let jv = s.jacobian.as_ref()? * &v;
        let norm = jv.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        if k < half {
            first += norm.ln();
        } else {
            second += norm.ln();
        }
        v = jv / norm;
        z = s.z;
    }
    Some((
        (first + second) / strides.max(1) as f64,
        first / half.max(1) as f64,
        second / (strides - half).max(1) as f64,
    ))
}

/// Whether two estimates of one Lyapunov exponent agree to [`LYAPUNOV_AGREEMENT`].
fn converged(first: f64, second: f64) -> bool {
    (first - second).abs() <= LYAPUNOV_AGREEMENT * first.abs().max(second.abs())
}

fn point<W: Walking + ?Sized>(walker: &W, carry: &mut Carry, options: &SweepOptions) -> SlopePoint {
    let slope = walker.slope();
    let gait = period_one(walker, carry.period_one.as_deref(), &options.search);
    let period_one = gait.as_ref().map(|g| PeriodOne {
        stance_angle: walker.stance_angle(&g.z),
        z: g.z.clone(),
        eigenvalues: g.eigenvalues.clone(),
        stable: g.stable,
        step_period: g.step_period,
        speed: g.speed,
    });
    carry.period_one = gait.as_ref().map(|g| g.z.clone());
    // A stable period-one gait is the attractor (up to coexisting ones): start on it,
    // rather than converging to it slowly from the previous slope's orbit when an
    // eigenvalue is near -1.
    let nudged = |g: &Gait| {
        let mut z = g.z.clone();
        z[0] += 1e-7;
        z
    };
    let start = match &gait {
        Some(g) if g.stable => Some(nudged(g)),
        _ => carry
            .orbit_end
            .clone()
            .or_else(|| gait.as_ref().map(nudged)),
    };
    let mut stance_angles = Vec::with_capacity(options.strides);
    let mut fell = start.is_none();
    carry.orbit_end = None;
    if let Some(mut z) = start {
        for k in 0..options.transient + options.strides {
            match walker.step(&z, false) {
                Ok(s) => z = s.z,
                Err(_) => {
                    fell = true;
                    break;
                }
            }
            if !z.iter().all(|v| v.is_finite()) {
                fell = true;
                break;
            }
            if k >= options.transient {
                stance_angles.push(walker.stance_angle(&z));
            }
        }
        carry.orbit_end = (!fell).then_some(z);
    }
    let mut orbit = carry
        .orbit_end
        .as_ref()
        .and_then(|z| periodic_orbit(walker, z, &stance_angles, options));
    let mut strides_walked = options.transient + options.strides;
    // No period yet: walk on, a record at a time, while the orbit may still settle.
    while orbit.is_none() && strides_walked < options.settle_strides {
        let Some(mut z) = carry.orbit_end.take() else {
            break;
        };
        let more = options.strides.min(options.settle_strides - strides_walked);
        let mut record = Vec::with_capacity(more);
        for _ in 0..more {
            match walker.step(&z, false) {
                Ok(s) if s.z.iter().all(|v| v.is_finite()) => z = s.z,
                _ => {
                    fell = true;
                    break;
                }
            }
            record.push(walker.stance_angle(&z));
        }
        strides_walked += record.len();
        if fell {
            stance_angles.extend(record);
            break;
        }
        stance_angles = record;
        orbit = periodic_orbit(walker, &z, &stance_angles, options);
        carry.orbit_end = Some(z);
    }
    let period = orbit.as_ref().map(|o| o.len());
    let mut distinct_stance_angles: Vec<f64> = match &orbit {
        Some(o) => o.iter().map(|z| walker.stance_angle(z)).collect(),
        None => stance_angles.clone(),
    };
    distinct_stance_angles.sort_by(f64::total_cmp);
    let halves = match (&carry.orbit_end, period) {
        (Some(z), None) if options.lyapunov_strides > 0 => {
            lyapunov_halves(walker, z, options.lyapunov_strides)
        }
        _ => None,
    };
    let lyapunov_exponent = halves.map(|(whole, _, _)| whole);
    // Aperiodic and still walking: settled only with one converged exponent.
    let settled = fell
        || period.is_some()
        || options.lyapunov_strides == 0
        || halves.is_some_and(|(_, a, b)| converged(a, b));
    SlopePoint {
        slope,
        period_one,
        stance_angles,
        distinct_stance_angles,
        period,
        fell,
        lyapunov_exponent,
        settled,
        strides_walked,
    }
}

/// The most negative real eigenvalue plus one (negative once one has crossed -1); None
/// without a real eigenvalue.
fn flip_margin(eigenvalues: &[(f64, f64)]) -> Option<f64> {
    eigenvalues
        .iter()
        .filter(|(_, im)| im.abs() < 1e-9)
        .map(|(re, _)| re + 1.0)
        .reduce(f64::min)
}

/// Runs the sweep; `build(slope)` makes the walker at one slope and `progress(done,
/// total)` is called (from worker threads) after each slope.
pub fn sweep<B, P>(build: B, options: &SweepOptions, progress: P) -> Result<SweepReport, SweepError>
where
    B: Fn(f64) -> Result<BoxedWalker, String> + Sync,
    P: Fn(usize, usize) + Sync,
{
    check(options)?;
    let total = options.slopes.len();
    let per_chunk = total.div_ceil(options.chunks.max(1)).max(1);
    let done = AtomicUsize::new(0);
    let chunks: Vec<&[f64]> = options.slopes.chunks(per_chunk).collect();
    let results: Result<Vec<Vec<SlopePoint>>, SweepError> = chunks
        .par_iter()
        .map(|slopes| {
            let mut carry = Carry {
                period_one: None,
                orbit_end: None,
            };
            let mut out = Vec::with_capacity(slopes.len());
            for &slope in slopes.iter() {
                let walker =
                    build(slope).map_err(|message| SweepError::Build { slope, message })?;
                out.push(point(walker.as_ref(), &mut carry, options));
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            }
            Ok(out)
        })
        .collect();
    let points: Vec<SlopePoint> = results?.into_iter().flatten().collect();
    let bracket = points.windows(2).find_map(|w| {
        let (a, b) = (w[0].period_one.as_ref()?, w[1].period_one.as_ref()?);
        (flip_margin(&a.eigenvalues)? > 0.0 && flip_margin(&b.eigenvalues)? <= 0.0)
            .then(|| (w[0].slope, w[1].slope, a.z.clone()))
    });
    let first_period_doubling_slope = bracket
        .as_ref()
        .and_then(|(lo, hi, z)| refine_flip(&build, *lo, *hi, z, &options.search));
    Ok(SweepReport {
        first_period_doubling_slope,
        first_period_doubling_bracket: bracket.map(|(lo, hi, _)| (lo, hi)),
        period_doublings: doublings(&points),
        falling_slope: last_run(&points, |p| p.fell),
        no_period_one_slope: last_run(&points, |p| p.period_one.is_none()),
        points,
    })
}

fn check(options: &SweepOptions) -> Result<(), SweepError> {
    let invalid = |field, value, allowed| {
        Err(SweepError::Invalid {
            field,
            value,
            allowed,
        })
    };
    if options.slopes.is_empty() {
        return invalid("slopes", 0.0, "at least one slope");
    }
    if let Some(s) = options
        .slopes
        .iter()
        .find(|s| !(s.is_finite() && **s > 0.0 && **s < 1.5))
    {
        return invalid("slope", *s, "0 < slope < 1.5 rad (downhill)");
    }
    if options.slopes.windows(2).any(|w| w[1] <= w[0]) {
        return invalid("slopes", f64::NAN, "strictly increasing");
    }
    if options.strides < 2 || options.strides > MAX_STRIDES {
        return invalid(
            "strides",
            options.strides as f64,
            "2 to 10^6 recorded strides per slope",
        );
    }
    if options.slopes.len() > MAX_SLOPES {
        return invalid("slopes", options.slopes.len() as f64, "at most 10^5 slopes");
    }
    if options.period_tolerance.is_nan() || options.period_tolerance <= 0.0 {
        return invalid("period_tolerance", options.period_tolerance, "> 0 rad");
    }
    Ok(())
}

/// The most strides per slope a sweep records (each a point of the bifurcation
/// diagram): 10^6, several minutes of a kneed walker at one slope.
pub const MAX_STRIDES: usize = 1_000_000;

/// The most slopes of one sweep: 10^5.
pub const MAX_SLOPES: usize = 100_000;

/// The least grid slope from which `pred` holds to the end of the grid.
fn last_run(points: &[SlopePoint], pred: impl Fn(&SlopePoint) -> bool) -> Option<f64> {
    let tail = points.iter().rev().take_while(|p| pred(p)).count();
    (tail > 0).then(|| points[points.len() - tail].slope)
}

/// (p, slope) for p = 1, 2, 4, ...: midway between the first slope of period 2p and the
/// last of period p before it.
fn doublings(points: &[SlopePoint]) -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    let mut p = 1;
    while p <= 32 {
        // The first slope of period 2p after one of period p, and the last of period p
        // before it.
        let Some(first) = points.iter().position(|q| q.period == Some(p)) else {
            break;
        };
        let Some(k) = points[first..].iter().position(|q| q.period == Some(2 * p)) else {
            break;
        };
        let k = first + k;
        let Some(j) = points[..k].iter().rposition(|q| q.period == Some(p)) else {
            break;
        };
        out.push((p, 0.5 * (points[j].slope + points[k].slope)));
        p *= 2;
    }
    out
}

/// Bisection on the slope for the flip (an eigenvalue of the continued period-one gait
/// at -1) inside [lo, hi], continuing the gait from `z` at `lo`: 30 halvings, or fewer
/// once the interval is below 1e-9 rad.
fn refine_flip<B>(build: &B, lo: f64, hi: f64, z: &[f64], search: &GaitSearch) -> Option<f64>
where
    B: Fn(f64) -> Result<BoxedWalker, String>,
{
    let (mut lo, mut hi, mut z) = (lo, hi, z.to_vec());
    for _ in 0..30 {
        if hi - lo < 1e-9 {
            break;
        }
        let mid = 0.5 * (lo + hi);
        let walker = build(mid).ok()?;
        let g = newton(walker.as_ref(), &z, search)?;
        let margin = flip_margin(&g.eigenvalues)?;
        if margin > 0.0 {
            lo = mid;
            z = g.z;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}
