//! `gait::fit::fit_chain` on chains other than the paper's two segments (issue 22):
//! targets made and checked by an independent gait computation on the planar chain's
//! closed form, a third segment of (near) zero mass that leaves the two-segment fit as
//! it was, a single pendulum against its elliptic-integral period, and refusals.
//!
//! The independent side: the closed form of the chain in absolute angles (as in
//! `control_chain.rs`, written out again here so that neither file leans on the other),
//! integrated by classical RK4 at a fixed step; turning points (zeros of omega1) located
//! by bisection on the RK4 step; swings, T1/2, the forward amplitude and the step
//! lengths by the rules of docs/conventions.md "Gait numbers", written from the rules,
//! not from `gait::gait_numbers`.

use crate::chain_support::{closed_form_acc, leg_with_foot, spec, Seg};
use model_core::gait::fit::{
    fit_chain, ChainFitBounds, ChainFitOptions, FitStatus, GaitTarget, Interval,
};
use model_core::gait::sensitivity::GaitDefinitions;
use model_core::gait::StepDefinition;
use model_core::model::runtime::RuntimeModel;
use model_core::simulate::KneePolicy;

/// One classical RK4 step of size h from x.
fn rk4(g: f64, s: &[Seg], x: &[f64], h: f64) -> Vec<f64> {
    let n = s.len();
    let f = |x: &[f64]| -> Vec<f64> {
        x[n..]
            .iter()
            .copied()
            .chain(closed_form_acc(g, s, &x[..n], &x[n..], &vec![0.0; n]))
            .collect()
    };
    let add = |x: &[f64], k: &[f64], a: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(xi, ki)| xi + a * ki).collect()
    };
    let k1 = f(x);
    let k2 = f(&add(x, &k1, 0.5 * h));
    let k3 = f(&add(x, &k2, 0.5 * h));
    let k4 = f(&add(x, &k3, h));
    (0..2 * n)
        .map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        .collect()
}

/// A turning point: time (s) and the state there.
struct Turn {
    t: f64,
    x: Vec<f64>,
}

/// The turning points of theta1 (zeros of omega1) from x0 up to t_end, each located by
/// bisection of the RK4 step from the sample before it, and whether theta1 crossed zero
/// after the last one.
fn turning_points(g: f64, s: &[Seg], x0: &[f64], t_end: f64, h: f64) -> (Vec<Turn>, bool) {
    let n = s.len();
    let mut x = x0.to_vec();
    let mut t = 0.0;
    let mut out: Vec<Turn> = Vec::new();
    let mut crossed_after_last = false;
    while t < t_end {
        let y = rk4(g, s, &x, h);
        if x[0].signum() != y[0].signum() {
            crossed_after_last = true;
        }
        if x[n] != 0.0 && x[n].signum() != y[n].signum() {
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if rk4(g, s, &x, mid)[n].signum() == x[n].signum() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let tau = 0.5 * (lo + hi);
            out.push(Turn {
                t: t + tau,
                x: rk4(g, s, &x, tau),
            });
            crossed_after_last = false;
        }
        x = y;
        t += h;
    }
    (out, crossed_after_last)
}

/// The step point at `k` segments down the chain (m): sum_{i<k} L_i (sin, -cos)(theta_i).
fn step_point(s: &[Seg], x: &[f64], k: usize) -> (f64, f64) {
    (0..k).fold((0.0, 0.0), |(a, b), i| {
        (a + s[i].l * x[i].sin(), b - s[i].l * x[i].cos())
    })
}

/// Gait numbers of the first `swings` swings, computed here from the turning points.
#[derive(Debug)]
struct Gait {
    half_period_s: f64,
    amplitude_rad: f64,
    paper_step_m: f64,
    chord_step_m: f64,
}

impl Gait {
    fn cadence_per_min(&self) -> f64 {
        60.0 / self.half_period_s
    }
}

/// Same-side turning points merge into the one farthest from the vertical; a swing runs
/// between consecutive extremes; the forward amplitude is the mean theta1 over the
/// distinct forward extremes of the swings used; the paper's step is L_leg sin(2A) over
/// the first `k` segments, the chord the mean distance the step point moves per swing.
fn independent_gait(g: f64, s: &[Seg], x0: &[f64], swings: usize, k: usize) -> Gait {
    let (tps, closed) = turning_points(g, s, x0, 12.0, 1e-3);
    let mut extremes: Vec<Turn> = Vec::new();
    for tp in tps.into_iter().filter(|tp| tp.x[0] != 0.0) {
        match extremes.last_mut() {
            Some(last) if (last.x[0] > 0.0) == (tp.x[0] > 0.0) => {
                if tp.x[0].abs() > last.x[0].abs() {
                    *last = tp;
                }
            }
            _ => extremes.push(tp),
        }
    }
    if !closed {
        extremes.pop();
    }
    assert!(
        extremes.len() > swings,
        "{} extremes in 12 s: too few for {swings} swings",
        extremes.len()
    );
    let used = &extremes[..=swings];
    let half_period_s = (used[swings].t - used[0].t) / swings as f64;
    let forward: Vec<f64> = used.iter().map(|e| e.x[0]).filter(|a| *a > 0.0).collect();
    let amplitude_rad = forward.iter().sum::<f64>() / forward.len() as f64;
    let leg: f64 = s[..k].iter().map(|x| x.l).sum();
    let chord_step_m = used
        .windows(2)
        .map(|p| {
            let (a, b) = (step_point(s, &p[0].x, k), step_point(s, &p[1].x, k));
            (b.0 - a.0).hypot(b.1 - a.1)
        })
        .sum::<f64>()
        / swings as f64;
    Gait {
        half_period_s,
        amplitude_rad,
        paper_step_m: leg * (2.0 * amplitude_rad).sin(),
        chord_step_m,
    }
}

fn model(g: f64, s: &[Seg]) -> RuntimeModel {
    RuntimeModel::new(&spec(g, s), &[]).unwrap()
}

fn deg(d: f64) -> f64 {
    d.to_radians()
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A 3-segment fit, the step at the ankle by the paper's definition and at the toe by
/// the chord: the target is the independent gait of a known state, the fit starts
/// elsewhere, and the fitted state, re-simulated by the closed form, makes the target
/// step and cadence.
#[test]
fn a_three_segment_fit_reaches_its_step_and_cadence_by_an_independent_gait_computation() {
    let (g, segs) = leg_with_foot();
    let leg = model(g, &segs);
    let truth = [deg(18.0), deg(8.0), deg(2.0), -0.3, -0.6, 0.2];
    let start = [deg(12.0), deg(10.0), deg(5.0), 0.0, 0.0, 0.0];
    for (step, k) in [(StepDefinition::Paper, 2), (StepDefinition::Chord, 3)] {
        let made = independent_gait(g, &segs, &truth, 4, k);
        let target = GaitTarget {
            step_length_m: match step {
                StepDefinition::Paper => made.paper_step_m,
                _ => made.chord_step_m,
            },
            cadence_steps_per_min: made.cadence_per_min(),
        };
        let options = ChainFitOptions {
            definitions: GaitDefinitions {
                step,
                ..GaitDefinitions::default()
            },
            leg_segments: (k < 3).then_some(k),
            starts: 4,
            ..ChainFitOptions::for_chain(3)
        };
        let bounds = ChainFitBounds::table2(3, Some(1));
        let fit = fit_chain(&leg, &target, &start, &bounds, &options).unwrap();
        assert_eq!(fit.status, FitStatus::Reached, "{step:?}: {fit:?}");
        assert_eq!(fit.initial_state.len(), 6);
        let again = independent_gait(g, &segs, &fit.initial_state, 4, k);
        let achieved = match step {
            StepDefinition::Paper => again.paper_step_m,
            _ => again.chord_step_m,
        };
        assert!(
            relative(achieved, target.step_length_m) < 1e-5,
            "{step:?}: step {achieved} m, target {} m",
            target.step_length_m
        );
        assert!(
            relative(again.cadence_per_min(), target.cadence_steps_per_min) < 1e-5,
            "{step:?}: cadence {} /min, target {}",
            again.cadence_per_min(),
            target.cadence_steps_per_min
        );
        // limb's own report of the fitted gait agrees with the independent one.
        assert!(relative(fit.achieved.theta1_max_rad, again.amplitude_rad) < 1e-5);
    }
}

/// A third segment of 1 mg-scale mass hanging at the ankle changes the first two
/// segments' motion by about its mass ratio: the fit of theta1 and omega1 (the rest
/// held) to the gait of a known two-segment state lands where the two-segment fit does.
#[test]
fn a_massless_third_segment_fits_like_the_two_segment_chain() {
    let (g, segs) = leg_with_foot();
    let two = &segs[..2];
    let m3 = 1e-6;
    let mut three = two.to_vec();
    three.push(Seg {
        l: 0.25,
        m: m3,
        c: 0.1,
        i: m3 * (0.1 * 0.1 + 0.03 * 0.03),
    });
    let truth = [deg(16.0), deg(6.0), -0.2, -0.4];
    let made = independent_gait(g, two, &truth, 4, 2);
    let target = GaitTarget {
        step_length_m: made.paper_step_m,
        cadence_steps_per_min: made.cadence_per_min(),
    };
    let free2 = vec![true, false, true, false];
    let fit2 = fit_chain(
        &model(g, two),
        &target,
        &[deg(12.0), deg(6.0), 0.1, -0.4],
        &ChainFitBounds::table2(2, Some(1)),
        &ChainFitOptions {
            free: free2,
            ..ChainFitOptions::for_chain(2)
        },
    )
    .unwrap();
    let fit3 = fit_chain(
        &model(g, &three),
        &target,
        &[deg(12.0), deg(6.0), deg(6.0), 0.1, -0.4, -0.4],
        &ChainFitBounds::table2(3, Some(1)),
        &ChainFitOptions {
            free: vec![true, false, false, true, false, false],
            leg_segments: Some(2),
            ..ChainFitOptions::for_chain(3)
        },
    )
    .unwrap();
    assert_eq!(fit2.status, FitStatus::Reached);
    assert_eq!(fit3.status, FitStatus::Reached);
    // Two equations in two unknowns: the truth is the (local) solution.
    assert!((fit2.initial_state[0] - truth[0]).abs() < 1e-6, "{fit2:?}");
    assert!((fit2.initial_state[2] - truth[2]).abs() < 1e-5, "{fit2:?}");
    let (d_theta, d_omega) = (
        (fit3.initial_state[0] - fit2.initial_state[0]).abs(),
        (fit3.initial_state[3] - fit2.initial_state[2]).abs(),
    );
    assert!(
        d_theta < 1e-5 && d_omega < 1e-4,
        "3-segment {:?} vs 2-segment {:?}",
        fit3.initial_state,
        fit2.initial_state
    );
    assert!(relative(fit3.achieved.step_length_m, fit2.achieved.step_length_m) < 1e-6);
}

/// K(k) by the arithmetic-geometric mean: K = pi / (2 AGM(1, sqrt(1 - k^2))).
fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0, (1.0 - k * k).sqrt());
    for _ in 0..40 {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    std::f64::consts::PI / (2.0 * a)
}

/// One segment, a compound pendulum: the period at amplitude A is
/// 4 sqrt(I / (m g C)) K(sin(A/2)) (e.g. Landau & Lifshitz, Mechanics, Section 11,
/// problem 1). Fitting A and that period puts the fitted state on the energy level of
/// amplitude A: I w^2 / 2 - m g C cos(theta) = -m g C cos(A).
#[test]
fn a_pendulum_fits_the_amplitude_and_its_elliptic_period() {
    let s = [Seg {
        l: 0.6,
        m: 2.0,
        c: 0.3,
        i: 2.0 * (0.09 + 0.02),
    }];
    let g = 9.81;
    let a = deg(20.0);
    let mgc = s[0].m * g * s[0].c;
    let period = 4.0 * (s[0].i / mgc).sqrt() * elliptic_k((a / 2.0).sin());
    let target = GaitTarget {
        step_length_m: s[0].l * (2.0 * a).sin(),
        cadence_steps_per_min: 2.0 * 60.0 / period,
    };
    let fit = fit_chain(
        &model(g, &s),
        &target,
        &[deg(10.0), 0.5],
        &ChainFitBounds::table2(1, None),
        &ChainFitOptions::for_chain(1),
    )
    .unwrap();
    assert_eq!(fit.status, FitStatus::Reached, "{fit:?}");
    let x = &fit.initial_state;
    let energy = 0.5 * s[0].i * x[1] * x[1] - mgc * x[0].cos();
    assert!(
        relative(energy, -mgc * a.cos()) < 1e-6,
        "energy {energy} J, amplitude level {} J",
        -mgc * a.cos()
    );
    assert!((fit.achieved.theta1_max_rad - a).abs() < 1e-6);
    assert!(fit.hyperextension_fraction.is_nan());
}

#[test]
fn a_chain_fit_refuses_sizes_step_points_and_stops_that_do_not_fit_the_chain() {
    let (g, segs) = leg_with_foot();
    let leg = model(g, &segs);
    let target = GaitTarget {
        step_length_m: 0.4,
        cadence_steps_per_min: 90.0,
    };
    let start = [0.2, 0.1, 0.0, 0.0, 0.0, 0.0];
    let bounds = ChainFitBounds::table2(3, Some(1));
    let options = ChainFitOptions::for_chain(3);
    let err = |b: &ChainFitBounds, o: &ChainFitOptions, x: &[f64]| {
        fit_chain(&leg, &target, x, b, o).unwrap_err().to_string()
    };
    assert!(err(&bounds, &options, &start[..4]).contains("start"));
    assert!(err(&ChainFitBounds::table2(2, Some(1)), &options, &start).contains("bounds"));
    let e = err(
        &bounds,
        &ChainFitOptions {
            leg_segments: Some(4),
            ..options.clone()
        },
        &start,
    );
    assert!(e.contains("step point") && e.contains("1 to 3"), "{e}");
    let e = err(
        &bounds,
        &ChainFitOptions {
            knee: KneePolicy::Lock,
            ..options.clone()
        },
        &start,
    );
    assert!(e.contains("knee"), "{e}");
    let e = err(
        &bounds,
        &ChainFitOptions {
            free: vec![false; 6],
            ..options.clone()
        },
        &start,
    );
    assert!(e.contains("theta3") && e.contains("omega3"), "{e}");
    let mut empty = bounds.clone();
    empty.unknowns[2] = Interval {
        lower: 0.1,
        upper: 0.1,
    };
    assert!(err(&empty, &options, &start).contains("theta3"));
}
