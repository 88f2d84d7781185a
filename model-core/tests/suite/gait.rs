//! Gait numbers (docs/conventions.md "Gait numbers", paper Section 6) against closed forms and
//! hand-computed values.

use model_core::gait::{
    gait_numbers, hyperextension_fraction, merge_turning_points, swings, uniform_times, GaitError,
    GaitEvents, GaitOptions, HalfPeriodDefinition, Sampled, StepDefinition, TurningPoint,
};
use std::f64::consts::PI;

const L1: f64 = 0.45;
const L2: f64 = 0.42;

fn tp(t: f64, theta1: f64) -> TurningPoint {
    TurningPoint {
        t,
        theta1,
        theta2: None,
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// theta1 = A cos(w t): turning points at k pi / w, zero crossings at (k + 1/2) pi / w.
#[test]
fn cosine_from_exact_events() {
    let (a, w) = (0.2, 4.7);
    let n = 9;
    let events = GaitEvents {
        turning_points: (0..n)
            .map(|k| tp(k as f64 * PI / w, a * if k % 2 == 0 { 1.0 } else { -1.0 }))
            .collect(),
        // The run goes on past the last turning point, which a later zero crossing
        // closes (an unclosed last cluster would not end a swing, see `swings`).
        zero_crossings: (0..n).map(|k| (k as f64 + 0.5) * PI / w).collect(),
    };
    let r = gait_numbers(&events, L1, L2, &GaitOptions::default()).unwrap();
    assert_eq!(r.swings, 8);
    assert!(close(r.half_period_s, PI / w, 1e-14));
    assert!(r.half_period_spread_s.sd < 1e-14);
    assert!(close(r.theta1_max_rad, a, 1e-15));
    assert_eq!(r.theta1_max_spread_rad.count, 5); // forward extremes at k = 0, 2, 4, 6, 8
    assert!(close(r.step_length_m, (L1 + L2) * (2.0 * a).sin(), 1e-14));
    assert!(close(r.cadence_steps_per_s, w / PI, 1e-12));
    assert!(close(r.cadence_steps_per_min, 60.0 * w / PI, 1e-10));
    assert!(close(r.cadence_steps_per_h, 3600.0 * w / PI, 1e-8));
    assert!(close(r.speed_m_s, r.step_length_m * w / PI, 1e-12));
    assert!(close(r.speed_km_h, 3.6 * r.speed_m_s, 1e-12));
    assert_eq!(r.turning_points_s.len(), n);
    assert_eq!(r.zero_crossings_s.len(), n);

    let zc = GaitOptions {
        half_period: HalfPeriodDefinition::ZeroCrossings,
        ..Default::default()
    };
    let r = gait_numbers(&events, L1, L2, &zc).unwrap();
    assert!(close(r.half_period_s, PI / w, 1e-14));
    assert_eq!(r.half_period_spread_s.count, n - 1);
}

/// The same cosine, sampled: the located events must match the closed form.
#[test]
fn cosine_from_samples() {
    let (a, w, dt) = (0.2, 4.7, 0.01);
    let t = uniform_times(0.0, dt, 700);
    let th: Vec<f64> = t.iter().map(|&t| a * (w * t).cos()).collect();
    let om: Vec<f64> = t.iter().map(|&t| -a * w * (w * t).sin()).collect();

    // 7 s of samples. With omega1 (cubic Hermite): t = 0 has omega1 = 0 exactly, but as
    // the first sample it is no sign change; the turning points are k pi / w, k = 1..=10,
    // the zero crossings (k + 1/2) pi / w, k = 0..10.
    let ev = Sampled::new(&t, &th).with_omega1(&om).events().unwrap();
    let expect_tp: Vec<f64> = (1..=10).map(|k| k as f64 * PI / w).collect();
    assert_eq!(ev.turning_points.len(), expect_tp.len());
    for (got, k) in ev.turning_points.iter().zip(1..) {
        // Hermite derivative error ~ h^3 A w^4 / 24, over theta'' = A w^2: 9e-7 s.
        assert!(
            close(got.t, k as f64 * PI / w, 1e-6),
            "{} vs {}",
            got.t,
            k as f64 * PI / w
        );
        assert!(close(got.theta1.abs(), a, 1e-8)); // h^4 A w^4 / 384 = 2.5e-9
    }
    let expect_zc: Vec<f64> = (0..10).map(|k| (k as f64 + 0.5) * PI / w).collect();
    assert_eq!(ev.zero_crossings.len(), expect_zc.len());
    for (got, want) in ev.zero_crossings.iter().zip(&expect_zc) {
        assert!(close(*got, *want, 1e-8), "{got} vs {want}");
    }
    let r = gait_numbers(&ev, L1, L2, &GaitOptions::default()).unwrap();
    assert!(close(r.half_period_s, PI / w, 1e-6));
    assert!(close(r.theta1_max_rad, a, 1e-8));

    // Without omega1 (parabolas through three samples).
    let ev = Sampled::new(&t, &th).events().unwrap();
    assert_eq!(ev.turning_points.len(), 10);
    assert_eq!(ev.zero_crossings.len(), 10);
    for (got, k) in ev.turning_points.iter().zip(1..) {
        assert!(
            close(got.t, k as f64 * PI / w, 1e-5),
            "{} vs {}",
            got.t,
            k as f64 * PI / w
        );
        assert!(close(got.theta1.abs(), a, 1e-5));
    }
    for (got, want) in ev.zero_crossings.iter().zip(&expect_zc) {
        assert!(close(*got, *want, 1e-5), "{got} vs {want}");
    }
}

/// theta1 = A cos(w t) + b cos(5 w t + phi) with b < 0, 25 |b| > A: near each extreme
/// the fast term makes three turning points on the same side. They must merge into
/// one extreme, the farthest from the vertical. The signal is half-wave antisymmetric,
/// theta1(t + pi / w) = -theta1(t), so every swing lasts exactly pi / w, and the merged
/// extreme is the global maximum of |theta1|, found here by brute force.
#[test]
fn fast_mode_wiggles_are_merged() {
    let (a, b, phi, w) = (0.3, -0.02, 0.4, 4.0);
    let f = |t: f64| a * (w * t).cos() + b * (5.0 * w * t + phi).cos();
    let df = |t: f64| -w * (a * (w * t).sin() + 5.0 * b * (5.0 * w * t + phi).sin());
    let dt = 1e-3;
    let t = uniform_times(0.0, dt, 8000);
    let th: Vec<f64> = t.iter().map(|&t| f(t)).collect();
    let om: Vec<f64> = t.iter().map(|&t| df(t)).collect();
    let ev = Sampled::new(&t, &th).with_omega1(&om).events().unwrap();
    let merged = merge_turning_points(&ev.turning_points);
    assert!(
        ev.turning_points.len() >= 2 * merged.len(),
        "no wiggles to merge"
    );

    // Brute-force maximum of theta1 over one period, refined by golden section.
    let period = 2.0 * PI / w;
    let m = 2_000_000;
    let (mut best_t, mut best) = (0.0, f64::NEG_INFINITY);
    for i in 0..m {
        let tt = period * i as f64 / m as f64;
        if f(tt) > best {
            best = f(tt);
            best_t = tt;
        }
    }
    let (mut lo, mut hi) = (best_t - period / m as f64, best_t + period / m as f64);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if f(x1) > f(x2) {
            hi = x2
        } else {
            lo = x1
        }
    }
    let (t_max, amp) = (0.5 * (lo + hi), f(0.5 * (lo + hi)));

    for e in &merged {
        // Each merged extreme sits at t_max + k pi / w with |theta1| = amp.
        let k = ((e.t - t_max) / (PI / w)).round();
        assert!(
            close(e.t, t_max + k * PI / w, 1e-6),
            "extreme at {} (t_max {t_max})",
            e.t
        );
        assert!(
            close(e.theta1.abs(), amp, 1e-10),
            "{} vs {amp}",
            e.theta1.abs()
        );
    }
    let r = gait_numbers(&ev, L1, L2, &GaitOptions::default()).unwrap();
    assert!(r.swings >= 8);
    assert!(close(r.half_period_s, PI / w, 1e-6));
    assert!(r.half_period_spread_s.max - r.half_period_spread_s.min < 2e-6);
    assert!(close(r.theta1_max_rad, amp, 1e-10));
    assert!(close(r.step_length_m, (L1 + L2) * (2.0 * amp).sin(), 1e-9));
    // Zero crossings are untouched by the wiggles: spacing pi / w too.
    let zc = GaitOptions {
        half_period: HalfPeriodDefinition::ZeroCrossings,
        ..Default::default()
    };
    let r = gait_numbers(&ev, L1, L2, &zc).unwrap();
    assert!(close(r.half_period_s, PI / w, 1e-7));
}

/// Hand-made events with varying swings: first-N averaging, and the two T1/2 readings
/// disagreeing where the motion is not symmetric.
#[test]
fn first_n_swings_and_zero_crossing_reading() {
    let events = GaitEvents {
        turning_points: vec![
            tp(0.0, 0.30),
            tp(0.5, -0.20),
            tp(1.1, 0.26),
            tp(1.25, 0.27), // same-side wiggle, farther out: kept
            tp(1.8, -0.22),
            tp(2.6, 0.28),
        ],
        zero_crossings: vec![0.2, 0.8, 1.5, 2.2, 2.7],
    };
    let all = gait_numbers(&events, L1, L2, &GaitOptions::default()).unwrap();
    // Extremes 0.0, 0.5, 1.25, 1.8, 2.6: durations 0.5, 0.75, 0.55, 0.8.
    assert_eq!(all.swings, 4);
    assert_eq!(all.raw_turning_points, 6);
    assert!(close(
        all.half_period_s,
        (0.5 + 0.75 + 0.55 + 0.8) / 4.0,
        1e-15
    ));
    assert!(close(all.half_period_spread_s.min, 0.5, 1e-15));
    assert!(close(all.half_period_spread_s.max, 0.8, 1e-15));
    assert!(close(all.theta1_max_rad, (0.30 + 0.27 + 0.28) / 3.0, 1e-15));

    let first2 = GaitOptions {
        max_swings: Some(2),
        ..Default::default()
    };
    let r = gait_numbers(&events, L1, L2, &first2).unwrap();
    assert_eq!(r.swings, 2);
    assert_eq!(r.swings_available, 4);
    assert!(close(r.half_period_s, 0.625, 1e-15));
    // sample SD of {0.5, 0.75}
    assert!(close(r.half_period_spread_s.sd, 0.125 * 2f64.sqrt(), 1e-15));
    assert!(close(r.theta1_max_rad, (0.30 + 0.27) / 2.0, 1e-15));
    assert!(close(r.cadence_steps_per_min, 60.0 / 0.625, 1e-12));

    let zc2 = GaitOptions {
        half_period: HalfPeriodDefinition::ZeroCrossings,
        max_swings: Some(2),
        ..Default::default()
    };
    let r = gait_numbers(&events, L1, L2, &zc2).unwrap();
    assert!(close(r.half_period_s, (0.6 + 0.7) / 2.0, 1e-15));
    let zc = GaitOptions {
        half_period: HalfPeriodDefinition::ZeroCrossings,
        ..Default::default()
    };
    let r = gait_numbers(&events, L1, L2, &zc).unwrap();
    assert!(close(r.half_period_s, (2.7 - 0.2) / 4.0, 1e-15));
}

/// A run that ends before leaving the last side: that cluster is not closed by a zero
/// crossing, so its extreme does not end a swing.
#[test]
fn unclosed_last_cluster_is_dropped() {
    let tps = vec![tp(0.0, 0.3), tp(1.0, -0.3), tp(2.0, 0.1)];
    assert_eq!(swings(&tps, &[0.5, 1.5]).len(), 1);
    assert_eq!(swings(&tps, &[0.5, 1.5, 2.5]).len(), 2);
    assert_eq!(swings(&tps, &[]).len(), 2); // crossings unknown: taken as is
}

#[test]
fn chord_and_ankle_step_lengths() {
    // Values computed by hand (Python, math module) from the ankle position
    // x = L1 sin th1 + L2 sin th2, y = -L1 cos th1 - L2 cos th2.
    let events = GaitEvents {
        turning_points: vec![
            TurningPoint {
                t: 0.0,
                theta1: -0.2,
                theta2: Some(-0.5),
            },
            TurningPoint {
                t: 0.6,
                theta1: 0.35,
                theta2: Some(0.1),
            },
        ],
        zero_crossings: vec![],
    };
    let chord = GaitOptions {
        step: StepDefinition::Chord,
        ..Default::default()
    };
    let r = gait_numbers(&events, L1, L2, &chord).unwrap();
    assert!(close(r.step_length_m, 0.4879799482436406, 1e-14));
    assert!(close(r.speed_m_s, 0.4879799482436406 / 0.6, 1e-14));
    let ankle = GaitOptions {
        step: StepDefinition::Ankle,
        ..Default::default()
    };
    let r = gait_numbers(&events, L1, L2, &ankle).unwrap();
    assert!(close(r.step_length_m, 0.48699397341816375, 1e-14));
    let paper = gait_numbers(&events, L1, L2, &GaitOptions::default()).unwrap();
    assert!(close(paper.step_length_m, (L1 + L2) * 0.7f64.sin(), 1e-15));

    // A straight leg swinging symmetrically between -th and th: the chord is the
    // paper's written 2 L sin(th); the ankle's horizontal travel is the same.
    let th = 0.25;
    let straight = GaitEvents {
        turning_points: vec![
            TurningPoint {
                t: 0.0,
                theta1: -th,
                theta2: Some(-th),
            },
            TurningPoint {
                t: 0.7,
                theta1: th,
                theta2: Some(th),
            },
        ],
        zero_crossings: vec![0.35, 1.05],
    };
    for step in [StepDefinition::Chord, StepDefinition::Ankle] {
        let r = gait_numbers(
            &straight,
            L1,
            L2,
            &GaitOptions {
                step,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(
            close(r.step_length_m, 2.0 * (L1 + L2) * th.sin(), 1e-14),
            "{step:?}"
        );
    }
}

#[test]
fn typed_errors() {
    let one = GaitEvents {
        turning_points: vec![tp(0.0, 0.3)],
        zero_crossings: vec![],
    };
    assert!(matches!(
        gait_numbers(&one, L1, L2, &GaitOptions::default()),
        Err(GaitError::TooFewSwings { swings: 0, .. })
    ));
    let same_side = GaitEvents {
        turning_points: vec![tp(0.0, 0.3), tp(0.2, 0.25), tp(0.4, 0.31)],
        zero_crossings: vec![],
    };
    assert!(matches!(
        gait_numbers(&same_side, L1, L2, &GaitOptions::default()),
        Err(GaitError::TooFewSwings {
            turning_points: 3,
            merged: 1,
            swings: 0
        })
    ));
    let two = GaitEvents {
        turning_points: vec![tp(0.0, 0.3), tp(0.6, -0.3)],
        zero_crossings: vec![0.3, 0.9],
    };
    let chord = GaitOptions {
        step: StepDefinition::Chord,
        ..Default::default()
    };
    assert!(matches!(
        gait_numbers(&two, L1, L2, &chord),
        Err(GaitError::MissingTheta2 { .. })
    ));
    let zc = GaitOptions {
        half_period: HalfPeriodDefinition::ZeroCrossings,
        ..Default::default()
    };
    let no_zc = GaitEvents {
        zero_crossings: vec![],
        ..two.clone()
    };
    assert!(matches!(
        gait_numbers(&no_zc, L1, L2, &zc),
        Err(GaitError::TooFewZeroCrossings { found: 0 })
    ));
    assert!(matches!(
        gait_numbers(&two, -1.0, L2, &GaitOptions::default()),
        Err(GaitError::BadLength { .. })
    ));
    let nan = GaitEvents {
        turning_points: vec![tp(0.0, f64::NAN)],
        zero_crossings: vec![],
    };
    assert!(matches!(
        gait_numbers(&nan, L1, L2, &GaitOptions::default()),
        Err(GaitError::NonFinite { .. })
    ));
    let t = [0.0, 0.1, 0.2];
    assert!(matches!(
        Sampled::new(&t, &[0.0, 1.0]).events(),
        Err(GaitError::LengthMismatch { .. })
    ));
    assert!(matches!(
        Sampled::new(&[0.0, 0.2, 0.1], &[0.0, 1.0, 0.0]).events(),
        Err(GaitError::NotIncreasing { .. })
    ));
}

#[test]
fn hyperextension() {
    // theta2 - theta1 = t - 0.3 on [0, 1]: hyperextended for 0.7 of the time.
    let t = uniform_times(0.0, 0.1, 11);
    let th1 = vec![0.0; 11];
    let th2: Vec<f64> = t.iter().map(|t| t - 0.3 + 0.05).collect(); // crossing mid-interval
    let f = hyperextension_fraction(&t, &th1, &th2).unwrap();
    assert!(close(f, 0.75, 1e-12), "{f}");
    // Hyperextended at the start, flexing through 0.5 s, hyperextending again at 1.5 s
    // (theta2 - theta1 = 1, -1, 1 at t = 0, 1, 2): half the time. (The exactly located
    // crossings of a simulation are summed by `simulate`, checked against this in
    // model-core/tests/suite/simulate.rs.)
    let f = hyperextension_fraction(&[0.0, 1.0, 2.0], &[0.0; 3], &[1.0, -1.0, 1.0]).unwrap();
    assert!(close(f, 0.5, 1e-15));
    // Flexed at the start, hyperextended from 0.5 s on: three quarters.
    let f = hyperextension_fraction(&[0.0, 1.0, 2.0], &[0.0; 3], &[-1.0, 1.0, 3.0]).unwrap();
    assert!(close(f, 0.75, 1e-15));
}
