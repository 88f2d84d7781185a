//! The chaos test (paper Section 5.2, docs/paper-notes.md item 5) checked against what is known
//! independently of it: a near-linear swing has bounded tangent growth, so its
//! exponent falls like 1/t; the point-mass double pendulum with equal masses and
//! lengths released from (pi/2, pi/2) at rest is a classic chaotic case, whose exponent
//! must not depend on the renormalisation interval or the tolerance; a Hamiltonian
//! spectrum comes in +/- pairs; the Poincare crossings lie on theta1 = 0.
//!
//! The verdict on the paper's Figures 4 and 5 is printed (run with `--nocapture`).

use model_core::analysis::chaos::{
    default_tangent, lyapunov_max, lyapunov_spectrum, lyapunov_sweep, poincare_section, ChaosError,
    Classification, Criterion, LyapunovOptions, PoincareOptions, SweepOptions,
};
use model_core::data::population::PaperResults;
use model_core::integrate::{integrate, Method, Options};
use model_core::model::leg::{PaperLeg, PaperLegParams};
use model_core::FirstOrder;

/// Two point masses of 1 kg on massless rods of 1 m, g = 9.81 m/s^2: the centre of
/// mass at the distal end (C = L) and I = m L^2 about the proximal joint.
fn point_mass_pendulum() -> PaperLeg {
    PaperLeg::new(PaperLegParams {
        g: 9.81,
        L1: 1.0,
        m1: 1.0,
        C1: 1.0,
        I1: 1.0,
        L2: 1.0,
        m2: 1.0,
        C2: 1.0,
        I2: 1.0,
    })
}

const CLASSIC_CHAOTIC: [f64; 4] = [
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_2,
    0.0,
    0.0,
];

fn figure_state(figure: u32) -> [f64; 4] {
    let paper = PaperResults::embedded().expect("paper results");
    let f = if figure == 4 {
        &paper.figure4
    } else {
        &paper.figure5
    };
    [f.theta1_0.si, f.theta2_0.si, f.omega1_0.si, f.omega2_0.si]
}

fn rel_diff(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs())
}

#[test]
fn small_angle_exponent_falls_like_one_over_t() {
    let leg = PaperLeg::bulgarian();
    let d = 1f64.to_radians();
    let r = lyapunov_max(
        &leg,
        &[d, d, 0.0, 0.0],
        &LyapunovOptions::default().until(800.0),
    )
    .unwrap();
    // lambda(t) t = ln |v(t)| / |v(0)| stays bounded: the near-linear swing does not
    // stretch the tangent vector, it only turns it.
    let growth: Vec<(f64, f64)> = r
        .running
        .iter()
        .map(|e| (e.t_s, e.lyapunov_per_s * e.t_s))
        .collect();
    let g_max = growth.iter().fold(0.0f64, |m, &(_, g)| m.max(g.abs()));
    assert!(g_max < 5.0, "sup |lambda t| = {g_max}");
    // Hence lambda at 2t is about half lambda at t (averaged over a window, since the
    // bounded part oscillates along the orbit).
    let mean = |a: f64, b: f64| {
        let w: Vec<f64> = r
            .running
            .iter()
            .filter(|e| e.t_s > a && e.t_s <= b)
            .map(|e| e.lyapunov_per_s)
            .collect();
        w.iter().sum::<f64>() / w.len() as f64
    };
    let ratio = mean(400.0, 800.0) / mean(200.0, 400.0);
    println!(
        "1 deg: lambda(800 s) = {:.3e} /s, sup |lambda t| = {g_max:.3}, mean lambda on (400, 800] / (200, 400] = {ratio:.3}",
        r.lyapunov_max_per_s
    );
    assert!((0.35..0.7).contains(&ratio), "ratio {ratio}");
    assert_eq!(r.classification, Classification::Regular);
    assert!(r.lyapunov_max_per_s < 0.01);
    assert!(r.energy_drift < 1e-7, "drift {}", r.energy_drift);
}

#[test]
fn classic_chaotic_double_pendulum_has_a_robust_positive_exponent() {
    let pendulum = point_mass_pendulum();
    let base = LyapunovOptions::default().until(500.0);
    let reference = lyapunov_max(&pendulum, &CLASSIC_CHAOTIC, &base).unwrap();
    let half_tau = lyapunov_max(
        &pendulum,
        &CLASSIC_CHAOTIC,
        &base.clone().renormalise_every(0.5),
    )
    .unwrap();
    let tight = lyapunov_max(
        &pendulum,
        &CLASSIC_CHAOTIC,
        &base.clone().with_tolerances(1e-12, 1e-12),
    )
    .unwrap();
    let (l, l_tau, l_tol) = (
        reference.lyapunov_max_per_s,
        half_tau.lyapunov_max_per_s,
        tight.lyapunov_max_per_s,
    );
    println!(
        "point-mass pendulum from (pi/2, pi/2): lambda = {l:.4} /s (tau 1 s, tol 1e-10), \
         {l_tau:.4} (tau 0.5 s), {l_tol:.4} (tol 1e-12); threshold {:.4} /s; spread {:.3}",
        reference.threshold_per_s, reference.convergence.relative_spread
    );
    assert!(l > 0.5, "lambda {l}");
    assert_eq!(reference.classification, Classification::Chaotic);
    assert!(l > 5.0 * reference.threshold_per_s);
    assert!(rel_diff(l, l_tau) < 0.2, "tau: {l} vs {l_tau}");
    assert!(rel_diff(l, l_tol) < 0.2, "tol: {l} vs {l_tol}");
    // Converged: the last 20 % of the run moves by less than 20 %, and lambda(t_end)
    // is about lambda(t_end / 2) (it would halve on a regular orbit).
    assert!(reference.convergence.relative_spread < 0.2);
    assert!((0.8..1.25).contains(&reference.convergence.half_time_ratio));
    // A different initial tangent vector converges to the same exponent.
    let other = lyapunov_max(
        &pendulum,
        &CLASSIC_CHAOTIC,
        &base.clone().with_tangent(vec![0.0, 0.0, 1.0, 0.0]),
    )
    .unwrap();
    assert!(rel_diff(l, other.lyapunov_max_per_s) < 0.2);
}

#[test]
fn bulgarian_leg_released_high_is_chaotic() {
    let leg = PaperLeg::bulgarian();
    for deg in [120.0f64, 150.0] {
        let a = deg.to_radians();
        let r = lyapunov_max(
            &leg,
            &[a, a, 0.0, 0.0],
            &LyapunovOptions::default().until(100.0),
        )
        .unwrap();
        println!(
            "Bulgarian leg from {deg} deg at rest: lambda(100 s) = {:.3} /s ({}, threshold {:.3} /s)",
            r.lyapunov_max_per_s, r.classification, r.threshold_per_s
        );
        assert_eq!(r.classification, Classification::Chaotic);
        assert!(r.lyapunov_max_per_s > 1.0);
    }
}

#[test]
fn spectrum_comes_in_pairs_summing_to_zero() {
    let pendulum = point_mass_pendulum();
    let r = lyapunov_spectrum(
        &pendulum,
        &CLASSIC_CHAOTIC,
        &LyapunovOptions::default().until(1000.0),
    )
    .unwrap();
    let l = &r.exponents_per_s;
    println!(
        "spectrum {l:?} /s, pair sums {:?} /s, max |pair sum| / lambda1 = {:.2e}, sum {:.2e} /s",
        r.pair_sums_per_s, r.max_relative_pair_sum, r.sum_per_s
    );
    assert_eq!(l.len(), 4);
    assert!(l[0] > 0.5);
    assert!(l.windows(2).all(|w| w[0] >= w[1]), "ordered: {l:?}");
    // Finite-time exponents carry an O(1/t) bias (the tangent vectors live in (theta,
    // omega), not canonical coordinates, and the Gram-Schmidt transient decays as 1/t):
    // the pairs sum to zero within a few units of 1/t, here 1/1000 s.
    let bias = 5.0 / r.t_end_s;
    assert!((l[0] + l[3]).abs() < bias, "pair sum {} /s", l[0] + l[3]);
    assert!((l[1] + l[2]).abs() < bias, "pair sum {} /s", l[1] + l[2]);
    assert!(r.max_relative_pair_sum < bias / l[0]);
    // The two middle exponents (along the flow, across the energy surface) vanish.
    assert!(l[1].abs() < 0.01 * l[0] && l[2].abs() < 0.01 * l[0]);
    // Its largest exponent agrees with the one-vector estimate.
    let one = lyapunov_max(
        &pendulum,
        &CLASSIC_CHAOTIC,
        &LyapunovOptions::default().until(1000.0),
    )
    .unwrap();
    assert!(rel_diff(l[0], one.lyapunov_max_per_s) < 0.2);
    assert_eq!(r.running.len(), 1000);
}

/// The spectrum of two chaotic runs (the point-mass pendulum from (pi/2, pi/2) and the
/// Bulgarian leg from (150 deg, 150 deg), both at rest, 50 s, the default DOP853 at
/// 1e-10) pinned to the numbers of the code before the two systems of variational
/// equations were merged (commit 7b72d56, its own `TangentSystem`), printed there with
/// `{:?}` (which round-trips) and reproduced here bit for bit.
///
/// These numbers are not physics: a 50 s chaotic spectrum is only good to its
/// finite-time scatter (10 % or so). They guard the storage order of the tangent vectors
/// (one after another, `TangentLayout::Vectors`): the integrator's error norm sums the
/// augmented state in that order, so another order takes other steps, and on a chaotic
/// orbit the last bit of a step grows into every digit (the columns of a row-major
/// block give lambda1 = 0.9474 instead of 1.0475 /s for the pendulum). Agreement to
/// 1e-12 and the same accepted and rejected step counts show the step sequence is the
/// old one, and so that `limb chaos --spectrum` gives what it gave. The numbers rest
/// on the generated code's sine and cosine (`model_symbolic::trig`) and on the
/// platform's `ln` (pinned on x86_64 Linux). They were re-pinned when the generated
/// code moved from the platform's sine and cosine to its own: from 7b72d56 with only
/// that change applied (its emitted `sin`, `cos`, `sin_cos` and its constant folding
/// calling `trig`), which the code of today reproduces bit for bit. With glibc's they
/// were 1.0475413827159583 and 2.1593595421765652 /s for lambda1, (2705, 378) and
/// (7513, 1222) steps. If a libm whose `ln` rounds differently moves them, re-pin
/// them the same way on that platform.
#[test]
fn chaotic_spectrum_is_the_one_before_the_merge() {
    let h = std::f64::consts::FRAC_PI_2;
    let t150 = 150f64.to_radians();
    // (name, leg, start, pinned spectrum (/s), (accepted, rejected) steps)
    type Pinned = (&'static str, PaperLeg, [f64; 4], [f64; 4], (u64, u64));
    let cases: [Pinned; 2] = [
        (
            "point-mass pendulum from (pi/2, pi/2)",
            point_mass_pendulum(),
            [h, h, 0.0, 0.0],
            [
                1.0568246878581293,
                0.07173974279407741,
                -0.07569853865581344,
                -1.055715402042301,
            ],
            (2720, 376),
        ),
        (
            "Bulgarian leg from (150 deg, 150 deg)",
            PaperLeg::bulgarian(),
            [t150, t150, 0.0, 0.0],
            [
                2.596717206483388,
                0.12803445039975664,
                -0.10805452526126771,
                -2.6289005080934533,
            ],
            (7727, 1299),
        ),
    ];
    for (name, leg, x0, pinned, (accepted, rejected)) in cases {
        let r = lyapunov_spectrum(&leg, &x0, &LyapunovOptions::default().until(50.0)).unwrap();
        for (i, (got, want)) in r.exponents_per_s.iter().zip(pinned).enumerate() {
            assert!(
                rel_diff(*got, want) <= 1e-12,
                "{name}: lambda{} = {got:?} /s, before the merge {want:?} /s",
                i + 1
            );
        }
        assert_eq!(
            (r.stats.accepted_steps, r.stats.rejected_steps),
            (accepted, rejected),
            "{name}: accepted and rejected steps"
        );
    }
}

#[test]
fn poincare_points_lie_on_the_section() {
    let leg = PaperLeg::bulgarian();
    let x0 = figure_state(5);
    let opts = PoincareOptions {
        t_end_s: 200.0,
        ..PoincareOptions::default()
    };
    let s = poincare_section(&leg, &x0, &opts).unwrap();
    // About one crossing per slow period (~1.3 s).
    assert!(s.points.len() > 100, "{} points", s.points.len());
    for p in &s.points {
        assert!(
            p.theta1_rad.abs() < 1e-10,
            "theta1 = {} at {}",
            p.theta1_rad,
            p.t_s
        );
        assert!(p.omega1_rad_per_s > 0.0);
    }
    assert!(s.points.windows(2).all(|w| w[0].t_s < w[1].t_s));
    // Independently: integrating the plain state equations to each of the first
    // located times lands on theta1 = 0 (to the two runs' different step sequences).
    for p in s.points.iter().take(5) {
        let out = integrate(
            &FirstOrder(&leg),
            Method::Dop853 {
                rtol: 1e-12,
                atol: 1e-12,
            },
            0.0,
            &x0,
            p.t_s,
            &Options::default(),
            (),
        )
        .unwrap();
        assert!(out.x[0].abs() < 1e-8, "theta1 = {} at {}", out.x[0], p.t_s);
        assert!((out.x[1] - p.theta2_rad).abs() < 1e-8);
        assert!((out.x[3] - p.omega2_rad_per_s).abs() < 1e-7);
    }
}

#[test]
fn paper_figures_4_and_5_verdict() {
    let leg = PaperLeg::bulgarian();
    let opts = LyapunovOptions::default().until(1000.0);
    for figure in [4, 5] {
        let x0 = figure_state(figure);
        let r = lyapunov_max(&leg, &x0, &opts).unwrap();
        println!(
            "Figure {figure} (theta1 = theta2 = {:.4} rad, omega = {} rad/s): lambda_max({} s) = {:.3e} /s, \
             threshold {:.3e} /s -> {}; lambda(t_end)/lambda(t_end/2) = {:.2}, ln growth {:.2}, energy drift {:.1e}",
            x0[0],
            x0[2],
            r.t_end_s,
            r.lyapunov_max_per_s,
            r.threshold_per_s,
            r.classification,
            r.convergence.half_time_ratio,
            r.convergence.log_growth,
            r.energy_drift
        );
        // What the computation says (measured, not assumed; see the module docs): the
        // motions of Figures 4 and 5 are regular (quasi-periodic), the exponent falls
        // like ln(t)/t and is an order of magnitude below the threshold.
        assert_eq!(r.classification, Classification::Regular);
        assert!(r.lyapunov_max_per_s < 0.2 * r.threshold_per_s);
        assert!(r.convergence.half_time_ratio < 0.75);
    }
}

#[test]
fn sweep_runs_in_order_reports_progress_and_serialises() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let leg = PaperLeg::bulgarian();
    let sweep = SweepOptions {
        theta_start_rad: 10f64.to_radians(),
        theta_end_rad: 150f64.to_radians(),
        steps: 3,
        omega_rad_per_s: 0.1,
        lyapunov: LyapunovOptions::default().until(60.0),
    };
    assert_eq!(sweep.angles().len(), 3);
    let calls = AtomicUsize::new(0);
    let max_seen = AtomicUsize::new(0);
    let r = lyapunov_sweep(&leg, &sweep, |done, total| {
        assert_eq!(total, 3);
        calls.fetch_add(1, Ordering::Relaxed);
        max_seen.fetch_max(done, Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(calls.load(Ordering::Relaxed), 3);
    assert_eq!(max_seen.load(Ordering::Relaxed), 3);
    let thetas: Vec<f64> = r.sweep.iter().map(|row| row.theta_rad).collect();
    assert!((thetas[0] - 10f64.to_radians()).abs() < 1e-15);
    assert!((thetas[1] - 80f64.to_radians()).abs() < 1e-12);
    assert!((thetas[2] - 150f64.to_radians()).abs() < 1e-15);
    assert_eq!(r.sweep[0].classification, Classification::Regular);
    assert_eq!(r.sweep[2].classification, Classification::Chaotic);
    // Each row is the single run at that angle.
    let single = lyapunov_max(&leg, &sweep.initial_state(thetas[2], 2), &sweep.lyapunov).unwrap();
    assert_eq!(single.lyapunov_max_per_s, r.sweep[2].lyapunov_max_per_s);

    let json = serde_json::to_value(&r).unwrap();
    let rows = json["sweep"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for row in rows {
        assert!(row["theta_rad"].is_f64());
        assert!(row["lyapunov_max_per_s"].is_f64());
        let c = row["classification"].as_str().unwrap();
        assert!(c == "regular" || c == "chaotic");
    }
    assert_eq!(rows[2]["classification"], "chaotic");
}

#[test]
fn report_serialises_to_the_cli_contract() {
    let leg = PaperLeg::bulgarian();
    let x0 = figure_state(4);
    let r = lyapunov_max(&leg, &x0, &LyapunovOptions::default().until(20.0)).unwrap();
    let json = serde_json::to_value(&r).unwrap();
    assert_eq!(
        json["lyapunov_max_per_s"].as_f64(),
        Some(r.lyapunov_max_per_s)
    );
    assert_eq!(json["classification"], "regular");
    assert_eq!(json["t_end_s"].as_f64(), Some(20.0));
    assert_eq!(json["threshold_per_s"].as_f64(), Some(r.threshold_per_s));
    assert_eq!(json["criterion"]["t_end_s"].as_f64(), Some(20.0));
    assert_eq!(json["running"].as_array().unwrap().len(), 20);
    let back: model_core::analysis::chaos::LyapunovReport = serde_json::from_value(json).unwrap();
    assert_eq!(back, r);
}

#[test]
fn criterion_is_the_stated_rule() {
    let c = Criterion::default();
    let t = 1000.0;
    let thr = c.threshold_per_s(t);
    assert!((thr - 10.0 * (1.0f64 + 1000.0).ln() / 1000.0).abs() < 1e-15);
    assert_eq!(c.classify(thr, t).classification, Classification::Regular);
    assert_eq!(
        c.classify(thr * 1.0001, t).classification,
        Classification::Chaotic
    );
    let v = c.classify(0.5, t);
    assert_eq!(v.threshold_per_s, thr);
    assert_eq!(v.t_end_s, t);
    assert!(v.rule.contains("ln(1 + t_end / 1 s)"));
}

#[test]
fn renormalisation_does_not_change_the_exponent_of_one_vector() {
    // With one tangent vector, ln |Phi(t) v0| is the same whatever the renormalisation
    // interval: on a short run (no chaotic divergence of the two step sequences) the
    // estimates agree closely.
    let pendulum = point_mass_pendulum();
    let a = lyapunov_max(
        &pendulum,
        &CLASSIC_CHAOTIC,
        &LyapunovOptions::default().until(5.0),
    )
    .unwrap();
    let b = lyapunov_max(
        &pendulum,
        &CLASSIC_CHAOTIC,
        &LyapunovOptions::default()
            .until(5.0)
            .renormalise_every(0.25),
    )
    .unwrap();
    assert!(
        (a.lyapunov_max_per_s - b.lyapunov_max_per_s).abs() < 1e-6,
        "{} vs {}",
        a.lyapunov_max_per_s,
        b.lyapunov_max_per_s
    );
    assert_eq!(b.running.len(), 20);
    assert!((b.running.last().unwrap().t_s - 5.0).abs() < 1e-12);
}

#[test]
fn bad_inputs_are_rejected() {
    let leg = PaperLeg::bulgarian();
    let x0 = [0.1, 0.1, 0.0, 0.0];
    let e = lyapunov_max(
        &leg,
        &x0,
        &LyapunovOptions::default().renormalise_every(0.0),
    );
    assert!(matches!(e, Err(ChaosError::InvalidOption { .. })));
    let e = lyapunov_max(&leg, &x0, &LyapunovOptions::default().until(-1.0));
    assert!(matches!(e, Err(ChaosError::InvalidOption { .. })));
    let e = lyapunov_max(
        &leg,
        &x0,
        &LyapunovOptions::default().with_tangent(vec![1.0; 3]),
    );
    assert!(matches!(e, Err(ChaosError::DimensionMismatch { .. })));
    let e = lyapunov_max(
        &leg,
        &x0,
        &LyapunovOptions::default().with_tangent(vec![0.0; 4]),
    );
    assert!(matches!(e, Err(ChaosError::DegenerateTangent { .. })));
    let e = lyapunov_max(&leg, &x0[..3], &LyapunovOptions::default());
    assert!(matches!(e, Err(ChaosError::DimensionMismatch { .. })));
    let sweep = SweepOptions {
        steps: 0,
        ..SweepOptions::default()
    };
    assert!(lyapunov_sweep(&leg, &sweep, |_, _| {}).is_err());
    let t = default_tangent(4);
    assert!((t.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-15);
}
