//! The simplest walker (Garcia, Chatterjee, Ruina & Coleman 1998) at gamma = 0.009:
//! the published period-one gaits, their eigenvalues, the stride map's Jacobian, and
//! the energy balance.
//!
//! Published values (Garcia et al. 1998; the same digits are in the authors' MATLAB
//! program distributed with the paper, "initial conditions gam=0.009 ... to 1e-10"):
//! long-period gait theta* = 0.20031090049483, theta'* = -0.19983247291764, with
//! eigenvalues -0.19120868949940 +/- 0.55633363687106 i; short-period gait theta* =
//! 0.19393736960624, theta'* = -0.20386692731962, eigenvalues 4.000 and 0.459.
//! Garcia's theta is theta1 and theta' is omega1 here.

use model_core::walk::builtin::{simplest_with_foot_ratio, SIMPLEST_FOOT_MASS_RATIO};
use model_core::walk::fixed_point::newton;
use model_core::walk::{find_gaits, stride, GaitSearch, RuntimeWalker, StraightWalker};
use model_core::Dynamics;

const GAMMA: f64 = 0.009;

fn walker() -> RuntimeWalker {
    simplest_with_foot_ratio(GAMMA, SIMPLEST_FOOT_MASS_RATIO).unwrap()
}

/// The swing leg's rate after a strike from Garcia's Eq. 4 (phi' = theta' (1 - cos 2 theta)
/// in the limit), as omega2 = omega1 - phi'.
fn start(theta: f64, omega1: f64) -> [f64; 3] {
    [theta, omega1, omega1 - omega1 * (1.0 - (2.0 * theta).cos())]
}

fn modulus((re, im): (f64, f64)) -> f64 {
    re.hypot(im)
}

#[test]
fn long_and_short_gaits_match_garcia_1998() {
    let w = walker();
    let search = GaitSearch::default();
    let long = newton(&w, &start(0.2003, -0.1998), &search).expect("long gait");
    let short = newton(&w, &start(0.1939, -0.2039), &search).expect("short gait");
    assert!(
        (long.after_strike[0] - 0.20031090049483).abs() < 1e-7,
        "{:?}",
        long.after_strike
    );
    assert!(
        (long.after_strike[2] - -0.19983247291764).abs() < 1e-7,
        "{:?}",
        long.after_strike
    );
    assert!(
        (short.after_strike[0] - 0.19393736960624).abs() < 1e-7,
        "{:?}",
        short.after_strike
    );
    assert!(
        (short.after_strike[2] - -0.20386692731962).abs() < 1e-7,
        "{:?}",
        short.after_strike
    );
    // Eigenvalues: the complex pair of the long gait, and 4.000, 0.459 of the short; the
    // third is O(beta) (omega2+ hardly depends on omega2-).
    let mut l = long.eigenvalues.clone();
    l.sort_by(|a, b| modulus(*b).total_cmp(&modulus(*a)));
    // The published pair differs from ours by about 1.1e-3 (0.2 %); its modulus 0.5883
    // against our 0.5891. Our Jacobian is exact (checked against central differences
    // below); the published one came from finite differences of the stride map, whose
    // step we do not know, so the comparison is to 2e-3.
    assert!((l[0].0 - -0.19120868949940).abs() < 2e-3, "{l:?}");
    assert!((l[0].1.abs() - 0.55633363687106).abs() < 2e-3, "{l:?}");
    assert!((modulus(l[0]) - 0.5883).abs() < 2e-3, "{l:?}");
    assert!(modulus(l[2]) < 1e-6, "{l:?}");
    assert!(long.stable);
    let mut s = short.eigenvalues.clone();
    s.sort_by(|a, b| modulus(*b).total_cmp(&modulus(*a)));
    assert!((s[0].0 - 4.000).abs() < 5e-3 && s[0].1 == 0.0, "{s:?}");
    assert!((s[1].0 - 0.459).abs() < 5e-3, "{s:?}");
    assert!(!short.stable);
}

#[test]
fn multiple_starts_find_both_gaits_longest_period_first() {
    let gaits = find_gaits(&walker(), &GaitSearch::default());
    assert_eq!(gaits.len(), 2, "{gaits:?}");
    assert!((gaits[0].after_strike[0] - 0.20031090049483).abs() < 1e-7);
    assert!((gaits[1].after_strike[0] - 0.19393736960624).abs() < 1e-7);
    assert!(gaits[0].stable && !gaits[1].stable);
}

#[test]
fn the_foot_mass_ratio_is_in_the_limit() {
    // The gait with beta = 1e-9 against beta = 1e-7: the change is O(beta).
    let search = GaitSearch::default();
    let a = newton(&walker(), &start(0.2003, -0.1998), &search).unwrap();
    let b = newton(
        &simplest_with_foot_ratio(GAMMA, 1e-7).unwrap(),
        &start(0.2003, -0.1998),
        &search,
    )
    .unwrap();
    for k in 0..4 {
        assert!((a.after_strike[k] - b.after_strike[k]).abs() < 1e-6, "{k}");
    }
}

#[test]
fn stride_jacobian_matches_central_differences() {
    let w = walker();
    let x0 = [0.2, -0.2, -0.2, -0.2 * (0.4f64).cos()];
    let exact = stride(&w, &x0).unwrap().jacobian;
    let h = 1e-6;
    for j in 0..4 {
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += h;
        xm[j] -= h;
        let (p, m) = (
            stride(&w, &xp).unwrap().after,
            stride(&w, &xm).unwrap().after,
        );
        for i in 0..4 {
            let fd = (p[i] - m[i]) / (2.0 * h);
            let scale = exact[i][j].abs().max(1e-2);
            assert!(
                (fd - exact[i][j]).abs() < 1e-6 * scale.max(1.0),
                "d{i}/d{j}: fd {fd} exact {}",
                exact[i][j]
            );
        }
    }
}

#[test]
fn energy_is_conserved_in_the_swing_and_the_strike_loss_is_the_slopes_work() {
    let w = walker();
    let g = newton(&w, &start(0.2003, -0.1998), &GaitSearch::default()).unwrap();
    let (x0, xm) = (g.after_strike, g.stride.before);
    let h0 = w.energy(&x0[..2], &x0[2..]);
    let h1 = w.energy(&xm[..2], &xm[2..]);
    assert!((h1 - h0).abs() < 1e-10, "H drift {}", h1 - h0);
    let xp = g.stride.after;
    let loss = w.kinetic_energy(&xm[..2], &xm[2..]) - w.kinetic_energy(&xp[..2], &xp[2..]);
    let work = w.total_mass() * w.gravity() * g.step_length * GAMMA.sin();
    assert!(
        (loss - work).abs() < 1e-9 * work.max(1e-12) + 1e-12,
        "loss {loss} work {work}"
    );
}

#[test]
fn stance_angle_scales_as_the_cube_root_of_the_slope() {
    // Garcia et al. 1998 (abstract and the small-slope analysis): theta* ~ gamma^(1/3)
    // as gamma -> 0. The log-log slope of the long gait's stance angle between
    // gamma = 1e-5 and 1e-4 (measured: 0.33319) is 1/3 to 1e-3; the higher terms of the
    // series are O(gamma^(2/3)) relative.
    let theta = |gamma: f64| {
        let w = simplest_with_foot_ratio(gamma, SIMPLEST_FOOT_MASS_RATIO).unwrap();
        find_gaits(&w, &GaitSearch::default())[0].after_strike[0]
    };
    let (a, b) = (theta(1e-5), theta(1e-4));
    let exponent = (b / a).ln() / 10f64.ln();
    eprintln!("theta(1e-5) = {a}, theta(1e-4) = {b}, exponent {exponent}");
    assert!((exponent - 1.0 / 3.0).abs() < 1e-3, "{exponent}");
}

#[test]
fn the_strike_is_armed_only_after_mid_stance() {
    // On Garcia's long gait the swing foot passes through the slope near vertical
    // (theta1 + theta2 = 0 with the legs nearly together) before the real strike: an
    // unarmed event would end the step there. The stride ends at the later zero,
    // theta1- = -theta*, after mid-stance.
    use model_core::integrate::{integrate, Event, EventDetector, Method, Options};
    use model_core::FirstOrder;
    let w = walker();
    let g = newton(&w, &start(0.2003, -0.1998), &GaitSearch::default()).unwrap();
    let x0 = g.after_strike.clone();
    let mut events = EventDetector::new(vec![Event::when(|_, x: &[f64]| x[0] + x[1])]);
    let method = Method::Dop853 {
        rtol: 1e-12,
        atol: 1e-12,
    };
    integrate(
        &FirstOrder(&w),
        method,
        0.0,
        &x0,
        g.step_period,
        &Options::default(),
        &mut events,
    )
    .unwrap();
    let early: Vec<_> = events
        .hits()
        .iter()
        .filter(|h| h.t > 1e-6 && h.t < g.step_period - 1e-6)
        .collect();
    assert!(!early.is_empty(), "a scuffing crossing before the strike");
    for h in &early {
        // Near vertical: both legs within 0.05 rad of the normal, the swing foot passing.
        assert!(h.x[0].abs() < 0.05 && h.x[1].abs() < 0.05, "{:?}", h.x);
    }
    assert!((g.stride.before[0] + g.after_strike[0]).abs() < 1e-9);
    assert!(g.stride.before[0] < 0.0);
}
