//! The road to chaos along the slope (`model_core::walk::sweep`), against the published
//! cascades and against independent truths:
//!
//! - Garcia, Chatterjee, Ruina & Coleman (1998), "The simplest walking model", Sec. 4 and
//!   Fig. 6: the period-one gait is stable up to gamma of about 0.015, then period
//!   doubling (period 2, then 4), then chaos, and the walker falls near gamma = 0.019;
//! - Goswami, Thuilot & Espiau (1998), the compass gait: the first period doubling near
//!   a slope of 4.4 deg;
//! - the Lyapunov exponent on a stable period-one gait is ln of the largest |lambda| of
//!   its linearised stride map, which Newton's method gives independently;
//! - a period-2 point of the diagram maps to itself under two strides.

use model_core::walk::builtin::{compass, simplest_with_foot_ratio, SIMPLEST_FOOT_MASS_RATIO};
use model_core::walk::fixed_point::newton;
use model_core::walk::sweep::{detect_period, lyapunov_exponent};
use model_core::walk::{find_gaits, sweep, BoxedWalker, GaitSearch, SweepOptions};

fn simplest(slope: f64) -> Result<BoxedWalker, String> {
    simplest_with_foot_ratio(slope, SIMPLEST_FOOT_MASS_RATIO)
        .map(|w| Box::new(w) as BoxedWalker)
        .map_err(|e| e.to_string())
}

fn compass_at(slope: f64) -> Result<BoxedWalker, String> {
    compass(slope)
        .map(|w| Box::new(w) as BoxedWalker)
        .map_err(|e| e.to_string())
}

#[test]
fn the_simplest_walker_doubles_its_period_into_chaos_and_falls_as_garcia_found() {
    // gamma = 0.012, 0.0125, ..., 0.0195.
    let options = SweepOptions::evenly(0.012, 0.0195, 16, 120);
    let report = sweep(simplest, &options, |_, _| {}).unwrap();
    let at = |g: f64| {
        report
            .points
            .iter()
            .find(|p| (p.slope - g).abs() < 1e-9)
            .unwrap()
    };
    for p in &report.points {
        if p.slope < 0.0150 + 1e-9 {
            assert_eq!(p.period, Some(1), "{p:?}");
            assert!(p.period_one.as_ref().unwrap().stable);
        }
    }
    // The flip: an eigenvalue through -1 between 0.0150 and 0.0155, at about 0.0151.
    let (lo, hi) = report.first_period_doubling_bracket.unwrap();
    assert!((lo - 0.0150).abs() < 1e-9 && (hi - 0.0155).abs() < 1e-9);
    let flip = report.first_period_doubling_slope.unwrap();
    assert!(
        lo < flip && flip < hi && (flip - 0.0151).abs() < 2e-4,
        "{flip}"
    );
    assert_eq!(at(0.016).period, Some(2));
    assert_eq!(at(0.016).distinct_stance_angles.len(), 2);
    assert_eq!(report.period_doublings[0].0, 1);
    assert_eq!(report.period_doublings[1].0, 2);
    assert!(report.period_doublings[1].1 > 0.017 && report.period_doublings[1].1 < 0.0185);
    // Chaos before the fall near 0.019.
    let chaotic = at(0.019);
    assert!(!chaotic.fell && chaotic.period.is_none(), "{chaotic:?}");
    assert!(chaotic.lyapunov_exponent.unwrap() > 0.05);
    let fall = report.falling_slope.unwrap();
    assert!((0.019..=0.0195 + 1e-9).contains(&fall), "{fall}");
}

#[test]
fn the_compass_gait_doubles_its_period_near_goswamis_slope() {
    let deg = |d: f64| d.to_radians();
    let options = SweepOptions {
        lyapunov_strides: 0,
        ..SweepOptions::evenly(deg(4.0), deg(4.8), 9, 60)
    };
    let report = sweep(compass_at, &options, |_, _| {}).unwrap();
    let (lo, hi) = report.first_period_doubling_bracket.unwrap();
    let flip = report.first_period_doubling_slope.unwrap();
    assert!(lo < flip && flip < hi);
    assert!((hi - lo - deg(0.1)).abs() < 1e-9);
    // Goswami et al. 1998: near 4.4 deg.
    assert!(
        (flip.to_degrees() - 4.4).abs() < 0.1,
        "{}",
        flip.to_degrees()
    );
    // At the refined slope the period-one gait has an eigenvalue at -1.
    let w = compass(flip).unwrap();
    let g = find_gaits(&w, &GaitSearch::default())
        .into_iter()
        .min_by(|a, b| (a.z[0] - 0.31).abs().total_cmp(&(b.z[0] - 0.31).abs()))
        .unwrap();
    let closest = g
        .eigenvalues
        .iter()
        .map(|(re, im)| (re + 1.0).hypot(*im))
        .fold(f64::INFINITY, f64::min);
    assert!(closest < 1e-6, "{:?}", g.eigenvalues);
}

#[test]
fn the_lyapunov_exponent_of_a_stable_gait_is_the_log_of_its_largest_eigenvalue() {
    // The compass gait at 4.2 deg: real eigenvalues, the largest about -0.8 in modulus.
    let w = compass(4.2f64.to_radians()).unwrap();
    let g = newton(&w, &[0.305, -1.2, -0.4], &GaitSearch::default())
        .or_else(|| {
            find_gaits(&w, &GaitSearch::default())
                .into_iter()
                .find(|g| g.stable)
        })
        .unwrap();
    let largest = g
        .eigenvalues
        .iter()
        .map(|(re, im)| re.hypot(*im))
        .fold(0.0, f64::max);
    // The average of n logs carries the alignment of the first tangent vector as b / n;
    // 2 lambda(2n) - lambda(n) removes it.
    let (half, full) = (
        lyapunov_exponent(&w, &g.z, 150).unwrap(),
        lyapunov_exponent(&w, &g.z, 300).unwrap(),
    );
    let lambda = 2.0 * full - half;
    assert!(
        (lambda - largest.ln()).abs() < 1e-6,
        "{lambda} against ln {largest} = {}",
        largest.ln()
    );
}

#[test]
fn a_period_two_point_returns_after_two_strides() {
    let options = SweepOptions::evenly(0.0160, 0.0165, 2, 200);
    let report = sweep(simplest, &options, |_, _| {}).unwrap();
    let p = &report.points[0];
    assert_eq!(p.period, Some(2), "{p:?}");
    let w = simplest(p.slope).unwrap();
    // Start from the (unstable) period-one gait, nudged, and let the orbit settle on
    // the attractor.
    let gait = p.period_one.as_ref().unwrap();
    let mut z = gait.z.clone();
    z[0] += 1e-7;
    for _ in 0..400 {
        z = w.step(&z, false).unwrap().z;
    }
    let two = w.step(&w.step(&z, false).unwrap().z, false).unwrap().z;
    assert!((two[0] - z[0]).abs() < 1e-9, "{z:?} {two:?}");
    let one = w.step(&z, false).unwrap().z;
    assert!((one[0] - z[0]).abs() > 1e-3);
    // The diagram's two values are this orbit's.
    let mut pair = [z[0], one[0]];
    pair.sort_by(f64::total_cmp);
    for (a, b) in pair.iter().zip(&p.distinct_stance_angles) {
        assert!(
            (a - b).abs() < 1e-8,
            "{pair:?} {:?}",
            p.distinct_stance_angles
        );
    }
}

#[test]
fn period_detection() {
    let two: Vec<f64> = (0..20)
        .map(|k| if k % 2 == 0 { 0.2 } else { 0.3 })
        .collect();
    assert_eq!(detect_period(&two, 1e-9), Some(2));
    assert_eq!(detect_period(&[0.1; 10], 1e-9), Some(1));
    let aperiodic: Vec<f64> = (0..64).map(|k| (k as f64 * 1.7).sin()).collect();
    assert_eq!(detect_period(&aperiodic, 1e-6), None);
}

#[test]
fn bad_sweeps_are_refused_with_the_field_named() {
    let mut options = SweepOptions::evenly(0.01, 0.02, 3, 10);
    options.slopes = vec![0.02, 0.01];
    let e = sweep(simplest, &options, |_, _| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("slopes") && e.contains("increasing"), "{e}");
    options.slopes = vec![-0.01, 0.01];
    let e = sweep(simplest, &options, |_, _| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("slope") && e.contains("downhill"), "{e}");
}

/// Just past the flip (Garcia et al. 1998: about 0.0151) the orbit continued from the
/// stable gait at a smaller slope leaves the now unstable period-one gait so slowly
/// that 200 strides look aperiodic, with a small positive finite-time exponent; 2000
/// strides from the same start settle on period 2. The sweep walks such an orbit on
/// until it settles, so 200 strides per slope give the 2000-stride answer; without the
/// extension the orbit is aperiodic and it is not called chaotic unless its exponent
/// has converged.
#[test]
fn a_slow_transient_past_the_flip_settles_instead_of_passing_for_chaos() {
    let at_flip = |strides: usize, settle: Option<usize>| {
        let mut options = SweepOptions {
            chunks: 1,
            ..SweepOptions::evenly(0.0150, 0.015115, 2, strides)
        };
        if let Some(s) = settle {
            options.settle_strides = s;
        }
        let report = sweep(simplest, &options, |_, _| {}).unwrap();
        let before = &report.points[0];
        assert_eq!(before.period, Some(1), "{before:?}");
        report.points[1].clone()
    };
    // The reference: 2000 strides, the first 1000 discarded, no extension needed.
    let long = at_flip(2000, Some(0));
    assert_eq!(long.period, Some(2), "{long:?}");
    // 200 strides alone do not settle.
    let short = at_flip(200, Some(0));
    assert_eq!(short.period, None, "{short:?}");
    assert_eq!(short.strides_walked, 200);
    // 200 strides with the default extension find the same period-2 orbit.
    let extended = at_flip(200, None);
    assert_eq!(extended.period, Some(2), "{extended:?}");
    assert!(
        extended.settled && extended.strides_walked > 200,
        "{extended:?}"
    );
    for (a, b) in extended
        .distinct_stance_angles
        .iter()
        .zip(&long.distinct_stance_angles)
    {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
}
