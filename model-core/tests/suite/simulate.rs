//! The simulation layer checked against independent truths: the linear normal-mode
//! solution (cubic convergence in the amplitude), a hand-written energy, plain bisection
//! on the same dense output, the kinematic angular momentum about the hip and Carnot's
//! impact-loss formula, the closed-form compound pendulum of the locked leg, and the
//! free accelerations behind the knee moment.

use std::f64::consts::PI;

use model_core::analysis::modes::normal_modes;
use model_core::data::population::PaperResults;
use model_core::gait::{
    hyperextension_fraction, GaitOptions, GaitReport, HalfPeriodDefinition, StepDefinition,
};
use model_core::integrate::{integrate, Control, IntegrationError, Method, Observer, Step};
use model_core::model::leg::{PaperLeg, PaperLegParams};
use model_core::simulate::{
    column_names, hip_angular_momentum, simulate, simulate_with, KneeDirection, KneePolicy,
    LockedLeg, Progress, RunEnd, SampleRow, SampledTrajectory, SimulateError, Simulation,
    SimulationOptions,
};
use model_core::{limb_model, Dynamics, FirstOrder};

/// Figure 4 (9 deg) and Figure 5 (25 deg) initial states from the paper's fixture.
fn figure_state(figure: u32) -> [f64; 4] {
    let paper = PaperResults::embedded().expect("paper results");
    let f = if figure == 4 {
        &paper.figure4
    } else {
        &paper.figure5
    };
    [f.theta1_0.si, f.theta2_0.si, f.omega1_0.si, f.omega2_0.si]
}

fn dop853(tol: f64) -> Method {
    Method::Dop853 {
        rtol: tol,
        atol: tol,
    }
}

fn options(method: Method) -> SimulationOptions {
    SimulationOptions::default().with_method(method)
}

/// H written by hand from the Lagrangian of Section 2 (paper Eq. 22-25, signs restored
/// as in docs/paper-notes.md): K = (I1 + m2 L1^2) w1^2 / 2 + m2 L1 C2 cos(th1 - th2) w1 w2
/// + I2 w2^2 / 2, V = -g (m1 C1 + m2 L1) cos th1 - g m2 C2 cos th2.
fn hand_energy(p: &PaperLegParams, x: &[f64]) -> f64 {
    let (t1, t2, w1, w2) = (x[0], x[1], x[2], x[3]);
    let k = 0.5 * (p.I1 + p.m2 * p.L1 * p.L1) * w1 * w1
        + p.m2 * p.L1 * p.C2 * (t1 - t2).cos() * w1 * w2
        + 0.5 * p.I2 * w2 * w2;
    let v = -p.g * (p.m1 * p.C1 + p.m2 * p.L1) * t1.cos() - p.g * p.m2 * p.C2 * t2.cos();
    k + v
}

/// The hand-written mass matrix of Eq. 28-29.
fn hand_mass(p: &PaperLegParams, t1: f64, t2: f64) -> [[f64; 2]; 2] {
    let b = p.m2 * p.L1 * p.C2 * (t1 - t2).cos();
    [[p.I1 + p.m2 * p.L1 * p.L1, b], [b, p.I2]]
}

/// Angular momentum about the hip from the kinematics: the thigh rotating about the hip
/// (I1 w1), and the shank as a body with centre of mass at r = L1 e1 + C2 e2 moving with
/// v = r', plus its spin about its centre of mass (I2 - m2 C2^2) w2 (parallel axes).
fn kinematic_hip_momentum(p: &PaperLegParams, x: &[f64]) -> f64 {
    let (t1, t2, w1, w2) = (x[0], x[1], x[2], x[3]);
    let r = [
        p.L1 * t1.sin() + p.C2 * t2.sin(),
        -p.L1 * t1.cos() - p.C2 * t2.cos(),
    ];
    let v = [
        p.L1 * t1.cos() * w1 + p.C2 * t2.cos() * w2,
        p.L1 * t1.sin() * w1 + p.C2 * t2.sin() * w2,
    ];
    let cross = r[0] * v[1] - r[1] * v[0];
    p.I1 * w1 + p.m2 * cross + (p.I2 - p.m2 * p.C2 * p.C2) * w2
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

// ---------------------------------------------------------------------------------
// The linear normal-mode solution.

/// x(t) = sum_k v_k (A_k cos w_k t + B_k sin w_k t), fitted to (q0, w0).
struct LinearSolution {
    omega: [f64; 2],
    shape: [[f64; 2]; 2],
    a: [f64; 2],
    b: [f64; 2],
}

impl LinearSolution {
    fn new(leg: &PaperLeg, x0: &[f64]) -> Self {
        let modes = normal_modes(&leg.linearisation()).expect("modes");
        let omega = [modes[0].omega, modes[1].omega];
        let shape = [
            [modes[0].shape[0], modes[0].shape[1]],
            [modes[1].shape[0], modes[1].shape[1]],
        ];
        // Solve V c = y with V = [v_0 v_1] (columns are the shapes).
        let det = shape[0][0] * shape[1][1] - shape[1][0] * shape[0][1];
        let solve = |y0: f64, y1: f64| {
            [
                (y0 * shape[1][1] - shape[1][0] * y1) / det,
                (shape[0][0] * y1 - y0 * shape[0][1]) / det,
            ]
        };
        let a = solve(x0[0], x0[1]);
        let c = solve(x0[2], x0[3]);
        LinearSolution {
            omega,
            shape,
            a,
            b: [c[0] / omega[0], c[1] / omega[1]],
        }
    }

    fn q(&self, t: f64) -> [f64; 2] {
        let mut q = [0.0; 2];
        for k in 0..2 {
            let amp = self.a[k] * (self.omega[k] * t).cos() + self.b[k] * (self.omega[k] * t).sin();
            q[0] += amp * self.shape[k][0];
            q[1] += amp * self.shape[k][1];
        }
        q
    }
}

/// max over samples of |q(t) - q_lin(t)| / amplitude, for x0 = amplitude * dir.
fn linear_error(leg: &PaperLeg, amplitude: f64, dir: [f64; 4], t_end: f64) -> f64 {
    let x0: Vec<f64> = dir.iter().map(|d| amplitude * d).collect();
    let lin = LinearSolution::new(leg, &x0);
    let run = simulate(leg, &x0, t_end, &options(dop853(1e-13)).sample_every(0.01)).unwrap();
    let s = run.samples.as_ref().unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..s.len() {
        let ql = lin.q(s.t[k]);
        worst = worst
            .max((s.theta[0][k] - ql[0]).abs())
            .max((s.theta[1][k] - ql[1]).abs());
    }
    worst / amplitude
}

/// All corrections to the linear equations are cubic (sin th = th - th^3/6,
/// cos(th1 - th2) = 1 - O(th^2) in M, w^2 sin(th1 - th2)), so the deviation from the
/// normal-mode solution is amplitude^3 times a fixed function of t, plus O(amplitude^5):
/// relative to the amplitude it shrinks 4x when the amplitude halves.
#[test]
fn small_angle_runs_follow_the_normal_modes_to_cubic_order() {
    let leg = PaperLeg::bulgarian();
    // Both modes excited, with velocities too.
    let dir = [1.0, 0.6, 2.0, -3.0];
    let amps = [0.02, 0.01, 0.005];
    let errs: Vec<f64> = amps
        .iter()
        .map(|&a| linear_error(&leg, a, dir, 10.0))
        .collect();
    for (a, e) in amps.iter().zip(&errs) {
        eprintln!(
            "amplitude {a} rad: max |q - q_lin| / amplitude = {e:.3e} (/ amplitude^2 = {:.3})",
            e / (a * a)
        );
    }
    for pair in errs.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(
            (3.8..=4.2).contains(&ratio),
            "relative error should shrink 4x per halving, got {ratio}"
        );
    }
    // At 1e-3 rad the relative error is the same constant times amplitude^2 (the
    // O(amplitude^5) remainder is invisible at this size).
    let a = 1e-3;
    let e = linear_error(&leg, a, dir, 10.0);
    let c = errs[2] / (amps[2] * amps[2]);
    eprintln!(
        "amplitude {a} rad: relative error {e:.3e} = {:.3} amplitude^2",
        e / (a * a)
    );
    assert!(rel(e / (a * a), c) < 1e-3, "{e}");
}

/// A pure slow mode keeps its shape; its swings last pi / omega_slow in the limit of
/// small amplitude, with a shift of order amplitude^2.
#[test]
fn slow_mode_half_period_tends_to_pi_over_omega_slow() {
    let leg = PaperLeg::bulgarian();
    let modes = normal_modes(&leg.linearisation()).unwrap();
    let slow = &modes[0];
    let target = PI / slow.omega;
    let mut shifts = Vec::new();
    for a in [0.04, 0.02] {
        let x0 = [a * slow.shape[0], a * slow.shape[1], 0.0, 0.0];
        let run = simulate(&leg, &x0, 20.0, &options(dop853(1e-12))).unwrap();
        for hp in [
            HalfPeriodDefinition::Swings,
            HalfPeriodDefinition::ZeroCrossings,
        ] {
            let g = run
                .gait_numbers(&GaitOptions {
                    half_period: hp,
                    ..Default::default()
                })
                .unwrap();
            eprintln!(
                "slow mode at {a} rad, {hp:?}: T1/2 = {:.6} s over {} swings, pi/omega_slow = {target:.6} s",
                g.half_period_s, g.swings
            );
            assert!(g.swings >= 25);
            assert!(rel(g.half_period_s, target) < 2e-3);
            if hp == HalfPeriodDefinition::Swings {
                shifts.push(g.half_period_s - target);
                assert!(rel(g.theta1_max_rad, a) < 1e-3);
            }
        }
    }
    let ratio = shifts[0] / shifts[1];
    assert!((3.5..=4.5).contains(&ratio), "shift ratio {ratio}");
}

// ---------------------------------------------------------------------------------
// Energy.

#[test]
fn dop853_at_1e12_keeps_the_figure5_energy_to_1e10() {
    let leg = PaperLeg::bulgarian();
    let x0 = figure_state(5);
    let run = simulate(&leg, &x0, 20.0, &options(dop853(1e-12)).sample_every(0.01)).unwrap();
    eprintln!(
        "Figure 5, DOP853 rtol = atol = 1e-12, 20 s: max energy drift {:.3e} ({} checks, {} rhs evaluations)",
        run.energy.max_drift, run.energy.checks, run.stats.rhs_evaluations
    );
    assert!(run.energy.max_drift < 1e-10);
    // The drift is relative to H(0) - V(0), from the hand-written energy.
    let p = leg.params();
    let h0 = hand_energy(p, &x0);
    let scale = h0 - hand_energy(p, &[0.0; 4]);
    assert!(rel(run.energy.initial_j, h0) < 1e-14);
    assert!(rel(run.energy.scale_j, scale) < 1e-12);
    // The sampled energies are the hand-written H at the sampled states, and their
    // drift is within the reported maximum (which also covers every step end).
    let s = run.samples.as_ref().unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..s.len() {
        let x = s.state(k).unwrap();
        assert!((s.energy[k] - hand_energy(p, &x)).abs() < 1e-12 * h0.abs());
        worst = worst.max((hand_energy(p, &x) - h0).abs() / scale);
    }
    assert!(worst <= run.energy.max_drift * (1.0 + 1e-6) + 1e-15);
    assert_eq!(
        run.energy.checks,
        (s.len() + run.stats.accepted_steps as usize) as u64
    );
}

/// Per-window maxima of the relative energy error |H - H(0)| / (H(0) - V(0)) of a run
/// of the Figure 4 state over 10^4 s, streamed (nothing kept but the maxima).
fn energy_error_windows(leg: &PaperLeg, method: Method, windows: usize) -> (Vec<f64>, Simulation) {
    let x0 = figure_state(4);
    let p = *leg.params();
    let h0 = hand_energy(&p, &x0);
    let scale = h0 - hand_energy(&p, &[0.0; 4]);
    let t_end = 1e4;
    let mut window_max = vec![0.0f64; windows];
    let mut rows = 0u64;
    let mut sink = |row: &SampleRow<'_>| -> Result<(), std::convert::Infallible> {
        let k = ((row.t / t_end * windows as f64) as usize).min(windows - 1);
        let e = (row.energy - h0).abs() / scale;
        window_max[k] = window_max[k].max(e);
        rows += 1;
        Ok(())
    };
    let opts = options(method).sample_every(0.5);
    let started = std::time::Instant::now();
    let run = simulate_with(leg, &x0, t_end, &opts, Some(&mut sink), None).unwrap();
    eprintln!(
        "{}, h = 0.02 s, 10^4 s: {} steps, {:.2?} wall; drift per 10^3 s window: {:?}; max {:.3e}",
        method.name(),
        run.stats.accepted_steps,
        started.elapsed(),
        window_max
            .iter()
            .map(|m| format!("{m:.2e}"))
            .collect::<Vec<_>>(),
        run.energy.max_drift
    );
    assert_eq!(rows, 20_001);
    (window_max, run)
}

/// Gauss-Legendre is symplectic: its energy error oscillates but does not grow. Over
/// 10^4 s the largest error over the whole run is no larger than over the first tenth,
/// while RK4 (not symplectic) with the same step drifts steadily.
#[test]
fn gauss_legendre_energy_stays_bounded_over_1e4_s() {
    let leg = PaperLeg::bulgarian();
    let (gauss, run) = energy_error_windows(&leg, Method::Gauss2 { step: 0.02 }, 10);
    assert!(run.energy.max_drift < 1e-6);
    assert!(gauss.iter().all(|&m| m <= 1.5 * gauss[0]), "{gauss:?}");
    let (rk4, _) = energy_error_windows(&leg, Method::Rk4 { step: 0.02 }, 10);
    assert!(rk4[9] > 5.0 * rk4[0], "{rk4:?}");
    assert!(rk4[9] > 10.0 * gauss[9]);
}

// ---------------------------------------------------------------------------------
// Events.

/// Re-runs the same integration (same method and options, so the same steps) and finds
/// every sign change of omega1, theta1 and theta1 - theta2 on each step's dense output by
/// plain bisection, on a scan of 256 points per step (the simulation checks signs at the
/// step ends only and finds the pairs of crossings inside a step through the zeros of
/// the derivatives).
struct Bisection {
    scan: usize,
    /// (function index, time) of every crossing found.
    found: Vec<(usize, f64)>,
}

fn g_of(i: usize, x: &[f64]) -> f64 {
    match i {
        0 => x[2],
        1 => x[0],
        _ => x[0] - x[1],
    }
}

impl Observer for Bisection {
    #[allow(clippy::needless_range_loop)] // i picks both the function and its column
    fn observe(&mut self, step: &Step<'_>) -> Control {
        let m = self.scan;
        let mut x = vec![0.0; 4];
        let times: Vec<f64> = (0..=m)
            .map(|k| {
                if k == m {
                    step.t1
                } else {
                    step.t0 + step.h() * k as f64 / m as f64
                }
            })
            .collect();
        let values: Vec<[f64; 3]> = times
            .iter()
            .map(|&t| {
                step.state_at(t, &mut x);
                [g_of(0, &x), g_of(1, &x), g_of(2, &x)]
            })
            .collect();
        for i in 0..3 {
            for k in 0..m {
                let (ga, gb) = (values[k][i], values[k + 1][i]);
                let changes = (ga < 0.0 && gb >= 0.0) || (ga > 0.0 && gb <= 0.0);
                if !changes {
                    continue;
                }
                let (mut lo, mut hi) = (times[k], times[k + 1]);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    step.state_at(mid, &mut x);
                    let gm = g_of(i, &x);
                    if (gm < 0.0) == (ga < 0.0) && gm != 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                self.found.push((i, 0.5 * (lo + hi)));
            }
        }
        Control::Continue
    }
}

#[test]
fn event_times_agree_with_bisection_on_the_same_dense_output() {
    let leg = PaperLeg::bulgarian();
    // The last case, at a loose tolerance over 100 s, has pairs of knee crossings and
    // of turning points inside single steps.
    let dopri5 = Method::Dopri5 {
        rtol: 1e-8,
        atol: 1e-8,
    };
    for (x0, method, t_end) in [
        (figure_state(5), dop853(1e-10), 20.0),
        (figure_state(4), dopri5, 20.0),
        (figure_state(5), Method::Gauss2 { step: 0.01 }, 20.0),
        ([1.0, 0.0, 0.0, 1.0], dop853(1e-6), 100.0),
    ] {
        let opts = options(method);
        let run = simulate(&leg, &x0, t_end, &opts).unwrap();
        let mut bis = Bisection {
            scan: 256,
            found: Vec::new(),
        };
        integrate(
            &FirstOrder(&leg),
            method,
            0.0,
            &x0,
            t_end,
            &opts.integrator,
            &mut bis,
        )
        .unwrap();
        let of =
            |i: usize| -> Vec<f64> { bis.found.iter().filter(|f| f.0 == i).map(|f| f.1).collect() };
        let lists: [(&str, Vec<f64>, Vec<f64>); 3] = [
            (
                "turning points",
                run.turning_points.iter().map(|tp| tp.t).collect(),
                of(0),
            ),
            ("zero crossings", run.zero_crossings_s.clone(), of(1)),
            (
                "knee crossings",
                run.knee_crossings.iter().map(|c| c.t_s).collect(),
                of(2),
            ),
        ];
        for (what, located, bisected) in lists {
            assert_eq!(
                located.len(),
                bisected.len(),
                "{what} with {}",
                method.name()
            );
            assert!(located.len() >= 20, "{what}: {}", located.len());
            let worst = located
                .iter()
                .zip(&bisected)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            eprintln!(
                "{}: {} {what}, max |t_event - t_bisection| = {worst:.2e} s",
                method.name(),
                located.len()
            );
            assert!(
                worst <= 1e-12 + 8.0 * f64::EPSILON * 20.0,
                "{what}: {worst:e}"
            );
        }
        // Turning points carry the dense state there: omega1 = 0 to the time tolerance.
        for tp in &run.turning_points {
            assert!(tp.theta2.is_some());
        }
        // Crossings alternate in direction.
        for pair in run.knee_crossings.windows(2) {
            assert_ne!(pair[0].direction, pair[1].direction);
        }
    }
}

/// Between two consecutive samples each function (omega1, theta1, theta1 - theta2) has
/// changed sign exactly when an odd number of its events were located in between: no
/// crossing is lost or invented (pairs inside one sample interval are left to the
/// bisection test).
fn check_events_against_samples(run: &Simulation) {
    let s = run.samples.as_ref().unwrap();
    let events: [Vec<f64>; 3] = [
        run.turning_points.iter().map(|tp| tp.t).collect(),
        run.zero_crossings_s.clone(),
        run.knee_crossings.iter().map(|c| c.t_s).collect(),
    ];
    let value = |i: usize, k: usize| match i {
        0 => s.omega[0][k],
        1 => s.theta[0][k],
        _ => s.theta[0][k] - s.theta[1][k],
    };
    for (i, times) in events.iter().enumerate() {
        if i == 2 && run.knee != KneePolicy::Ignore {
            continue;
        }
        let mut next = 0;
        for k in 0..s.len() - 1 {
            let (a, b) = (s.t[k], s.t[k + 1]);
            while next < times.len() && times[next] <= a {
                next += 1;
            }
            let mut count = 0;
            while next + count < times.len() && times[next + count] <= b {
                count += 1;
            }
            let (ga, gb) = (value(i, k), value(i, k + 1));
            if ga == 0.0 || gb == 0.0 {
                continue;
            }
            let changed = (ga > 0.0) != (gb > 0.0);
            assert_eq!(
                changed,
                count % 2 == 1,
                "function {i} over [{a}, {b}]: sign {ga} -> {gb}, {count} events"
            );
        }
    }
}

/// The exact hyperextended fraction (from located crossings) against the fraction of a
/// finely sampled run with linear interpolation between samples.
#[test]
fn hyperextended_fraction_is_exact() {
    let leg = PaperLeg::bulgarian();
    for fig in [4, 5] {
        let x0 = figure_state(fig);
        let opts = options(dop853(1e-11)).sample_every(1e-4);
        let run = simulate(&leg, &x0, 20.0, &opts).unwrap();
        let s = run.samples.as_ref().unwrap();
        let sampled = hyperextension_fraction(&s.t, &s.theta[0], &s.theta[1]).unwrap();
        eprintln!(
            "Figure {fig}: hyperextended {:.7} of the run (sampled every 0.1 ms: {sampled:.7}); {} crossings; hyperextended at start: {}",
            run.hyperextension_fraction,
            run.knee_crossings.len(),
            run.hyperextended_at_start
        );
        assert!(run.hyperextended_at_start);
        assert_eq!(
            run.knee_crossings[0].direction,
            KneeDirection::Flexing,
            "starts hyperextending, so the first crossing ends it"
        );
        assert!((run.hyperextension_fraction - sampled).abs() < 1e-6);
        assert!(run.hyperextension_fraction > 0.0 && run.hyperextension_fraction < 1.0);
        check_events_against_samples(&run);
    }
    // Large swings at a loose tolerance: many knee grazings, all accounted for.
    let run = simulate(
        &leg,
        &[1.0, 0.0, 0.0, 1.0],
        100.0,
        &options(dop853(1e-6)).sample_every(1e-3),
    )
    .unwrap();
    check_events_against_samples(&run);
}

// ---------------------------------------------------------------------------------
// The knee stop.

/// The compound pendulum of the locked leg in closed form:
/// (I1 + m2 L1^2 + 2 m2 L1 C2 + I2) theta'' = -g (m1 C1 + m2 L1 + m2 C2) sin theta.
#[test]
fn the_locked_leg_is_the_rigid_compound_pendulum() {
    let leg = PaperLeg::bulgarian();
    let p = *leg.params();
    let locked = LockedLeg::new(&leg).unwrap();
    let inertia = p.I1 + p.m2 * p.L1 * p.L1 + 2.0 * p.m2 * p.L1 * p.C2 + p.I2;
    for theta in [-0.7, -0.2, 0.0, 0.1, 0.45, 1.2] {
        for omega in [-3.0, 0.0, 1.5] {
            let s = locked.state(theta, omega);
            let expected = -p.g * (p.m1 * p.C1 + p.m2 * p.L1 + p.m2 * p.C2) * theta.sin() / inertia;
            assert!((s.acceleration - expected).abs() < 1e-13 * (1.0 + expected.abs()));
            assert!(rel(s.inertia, inertia) < 1e-14);
            // The knee moment from the free accelerations: lambda = -B a_free / (B M^-1 B^T).
            let q = [theta, theta];
            let w = [omega, omega];
            let mut a = [0.0; 2];
            leg.accelerations(&q, &w, &mut a);
            let m = hand_mass(&p, theta, theta);
            let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
            // B M^-1 B^T with B = (1, -1).
            let bmb = (m[1][1] + m[0][0] + 2.0 * m[0][1]) / det;
            let lambda = -(a[0] - a[1]) / bmb;
            assert!((s.knee_moment - lambda).abs() < 1e-12 * (1.0 + lambda.abs()));
        }
    }
    assert!(LockedLeg::new(&pendulum()).is_none());
}

#[test]
fn knee_lock_conserves_hip_angular_momentum_and_loses_energy() {
    let leg = PaperLeg::bulgarian();
    let p = *leg.params();
    for fig in [4, 5] {
        let x0 = figure_state(fig);
        let opts = options(dop853(1e-11))
            .with_knee(KneePolicy::Lock)
            .sample_every(0.005);
        let run = simulate(&leg, &x0, 20.0, &opts).unwrap();
        let impacts: Vec<_> = run
            .locks
            .iter()
            .filter(|l| l.impact.omega_before[0] != l.impact.omega_before[1])
            .collect();
        eprintln!(
            "Figure {fig}, knee lock: {} locks ({} impacts), {} unlocks ({} at the impact), {:.4} J lost in impacts, drift {:.2e}, {} phases",
            run.locks.len(),
            impacts.len(),
            run.unlocks.len(),
            run.unlocks.iter().filter(|u| u.immediate).count(),
            run.energy.lost_at_impacts_j,
            run.energy.max_drift,
            run.phases
        );
        assert!(impacts.len() >= 10);
        // The paper's initial states are straight and about to hyperextend: locked from 0.
        assert_eq!(run.locks[0].t_s, 0.0);
        assert_eq!(run.locks[0].energy_lost_j, 0.0);
        for lock in &impacts {
            let im = &lock.impact;
            // At contact the knee is straight (to the event tolerance) and closing.
            assert!((im.theta_before[0] - im.theta_before[1]).abs() < 1e-11);
            assert!(im.omega_before[0] < im.omega_before[1]);
            let before = [
                im.theta_before[0],
                im.theta_before[1],
                im.omega_before[0],
                im.omega_before[1],
            ];
            let after = [im.theta, im.theta, im.omega_after, im.omega_after];
            // Angular momentum about the hip from the kinematics, and as sum of p.
            let (hb, ha) = (
                kinematic_hip_momentum(&p, &before),
                kinematic_hip_momentum(&p, &after),
            );
            assert!(rel(hb, hip_angular_momentum(&leg, &before[..2], &before[2..])) < 1e-14);
            assert!(rel(ha, hb) < 1e-12, "H_hip {hb} -> {ha}");
            assert!(rel(im.angular_momentum_after, hb) < 1e-12);
            // Energy is lost, by Carnot's theorem: (1/2) dw^T M dw.
            let dw = [
                im.omega_before[0] - im.omega_after,
                im.omega_before[1] - im.omega_after,
            ];
            let m = hand_mass(&p, im.theta_before[0], im.theta_before[1]);
            let carnot = 0.5
                * (m[0][0] * dw[0] * dw[0]
                    + 2.0 * m[0][1] * dw[0] * dw[1]
                    + m[1][1] * dw[1] * dw[1]);
            assert!(lock.energy_lost_j > 0.0);
            assert!(
                rel(lock.energy_lost_j, carnot) < 1e-8,
                "{} vs {carnot}",
                lock.energy_lost_j
            );
            assert!(
                rel(
                    im.energy_before - im.energy_after,
                    hand_energy(&p, &before) - hand_energy(&p, &after)
                ) < 1e-8
            );
        }
        let lost: f64 = run.locks.iter().map(|l| l.energy_lost_j).sum();
        assert!(rel(run.energy.lost_at_impacts_j, lost) < 1e-14);
        // Energy is conserved between impacts; H(end) = H(0) - losses up to the drift.
        let e = &run.energy;
        assert!(e.max_drift < 1e-8);
        assert!((e.final_j - (e.initial_j - e.lost_at_impacts_j)).abs() < 1e-8 * e.scale_j);
        // The knee never hyperextends.
        assert_eq!(run.hyperextension_fraction, 0.0);
        let s = run.samples.as_ref().unwrap();
        assert!((0..s.len()).all(|k| s.theta[0][k] - s.theta[1][k] >= -1e-10));
        check_locked_phases(&leg, &run);
        check_events_against_samples(&run);
        // The locked leg's knee moment is proportional to sin(theta) (see
        // `the_locked_leg_is_the_rigid_compound_pendulum`): every located unlock is at
        // the vertical, a zero crossing of theta1.
        for u in run.unlocks.iter().filter(|u| !u.immediate) {
            assert!(u.theta_rad.abs() < 1e-10, "{}", u.theta_rad);
            assert!(
                run.zero_crossings_s
                    .iter()
                    .any(|&z| (z - u.t_s).abs() < 1e-11),
                "no zero crossing at the unlock at {} s",
                u.t_s
            );
        }
    }
}

/// Between each lock and its unlock the samples have theta1 = theta2, omega1 = omega2
/// and a pushing knee moment; each located unlock is a zero of the moment, after which
/// the knee flexes.
fn check_locked_phases(leg: &PaperLeg, run: &Simulation) {
    let locked = LockedLeg::new(leg).unwrap();
    let s = run.samples.as_ref().unwrap();
    let scale = leg.params().g * leg.params().m2 * leg.params().C2; // N m
    let mut checked = 0;
    for lock in run.locks.iter().filter(|l| l.knee_moment_after_n_m > 0.0) {
        let unlock = run
            .unlocks
            .iter()
            .find(|u| u.t_s > lock.t_s)
            .map_or(run.t_end_s, |u| u.t_s);
        for k in (0..s.len()).filter(|&k| s.t[k] > lock.t_s && s.t[k] < unlock) {
            assert_eq!(s.theta[0][k], s.theta[1][k]);
            assert_eq!(s.omega[0][k], s.omega[1][k]);
            assert!(locked.knee_moment(s.theta[0][k], s.omega[0][k]) > 0.0);
            checked += 1;
        }
    }
    assert!(checked > 100);
    for u in run.unlocks.iter().filter(|u| !u.immediate) {
        assert!(
            u.knee_moment_n_m.abs() < 1e-10 * scale,
            "{}",
            u.knee_moment_n_m
        );
        // Moment positive just before, and the free knee flexes just after.
        let before = locked.knee_moment(u.theta_rad - u.omega_rad_s * 1e-4, u.omega_rad_s);
        assert!(before > 0.0);
        let k = s.t.iter().position(|&t| t > u.t_s).unwrap();
        if run.locks.iter().all(|l| l.t_s <= u.t_s || l.t_s > s.t[k]) {
            assert!(
                s.theta[0][k] - s.theta[1][k] > 0.0,
                "knee flexes after the unlock at {}",
                u.t_s
            );
        }
    }
    for u in run.unlocks.iter().filter(|u| u.immediate) {
        assert!(u.knee_moment_n_m <= 0.0);
    }
}

#[test]
fn knee_stop_ends_the_run_at_the_first_hyperextension() {
    let leg = PaperLeg::bulgarian();
    // The paper's initial states are straight and about to hyperextend: stop at once.
    for fig in [4, 5] {
        let run = simulate(
            &leg,
            &figure_state(fig),
            20.0,
            &options(dop853(1e-10))
                .with_knee(KneePolicy::Stop)
                .sample_every(0.01),
        )
        .unwrap();
        assert_eq!(run.end, RunEnd::KneeStop { t_s: 0.0 });
        assert_eq!(run.samples.as_ref().unwrap().len(), 1);
        assert_eq!(run.hyperextension_fraction, 0.0);
    }
    // A flexed knee: the stop comes where the free run first starts to hyperextend.
    let x0 = [0.3, 0.05, 0.0, 0.0];
    let free = simulate(&leg, &x0, 20.0, &options(dop853(1e-10))).unwrap();
    let first = free
        .knee_crossings
        .iter()
        .find(|c| c.direction == KneeDirection::Hyperextending)
        .unwrap();
    let stop = simulate(
        &leg,
        &x0,
        20.0,
        &options(dop853(1e-10)).with_knee(KneePolicy::Stop),
    )
    .unwrap();
    eprintln!(
        "flexed start: the knee stop ends the run at t = {:.12} s",
        stop.t_end_s
    );
    assert_eq!(stop.end, RunEnd::KneeStop { t_s: first.t_s });
    assert!((stop.final_state[0] - stop.final_state[1]).abs() < 1e-11);
    assert!(stop.final_state[2] < stop.final_state[3]);
    assert_eq!(stop.hyperextension_fraction, 0.0);
}

// ---------------------------------------------------------------------------------
// The paper's runs.

fn report(fig: u32, knee: KneePolicy, run: &Simulation, hp: HalfPeriodDefinition) -> GaitReport {
    let g = run
        .gait_numbers(&GaitOptions {
            half_period: hp,
            step: StepDefinition::Paper,
            max_swings: None,
        })
        .unwrap();
    eprintln!(
        "Figure {fig}, knee {knee}, T1/2 by {hp:?}: {:.4} s (sd {:.4} s, {} items), theta1,max {:.4} rad ({:.2} deg), step {:.4} m, cadence {:.1} steps/min, speed {:.3} m/s = {:.2} km/h",
        g.half_period_s,
        g.half_period_spread_s.sd,
        g.half_period_spread_s.count,
        g.theta1_max_rad,
        g.theta1_max_rad.to_degrees(),
        g.step_length_m,
        g.cadence_steps_per_min,
        g.speed_m_s,
        g.speed_km_h
    );
    g
}

#[test]
fn figures_4_and_5_gait_numbers() {
    let leg = PaperLeg::bulgarian();
    let p = *leg.params();
    let paper = PaperResults::embedded().unwrap();
    let modes = normal_modes(&leg.linearisation()).unwrap();
    let slow_half = PI / modes[0].omega;
    for fig in [4, 5] {
        let x0 = figure_state(fig);
        let printed = if fig == 4 {
            &paper.figure4
        } else {
            &paper.figure5
        };
        for knee in [KneePolicy::Ignore, KneePolicy::Lock] {
            let run = simulate(&leg, &x0, 20.0, &options(dop853(1e-10)).with_knee(knee)).unwrap();
            eprintln!(
                "Figure {fig}, knee {knee}: the paper printed T1/2 = {}, step {}, speed {}; hyperextended {:.4} of the run; energy drift {:.2e}; {} rhs evaluations",
                printed.half_period,
                printed.step_length,
                printed.speed,
                run.hyperextension_fraction,
                run.energy.max_drift,
                run.stats.rhs_evaluations
            );
            let swings = report(fig, knee, &run, HalfPeriodDefinition::Swings);
            let zc = report(fig, knee, &run, HalfPeriodDefinition::ZeroCrossings);
            assert!(swings.swings >= 20);
            // Energy bound: V(theta1, theta2) <= H(0) with cos theta2 <= 1 gives
            // cos theta1 >= -(H0 + g m2 C2) / (g (m1 C1 + m2 L1)).
            let h0 = hand_energy(&p, &x0);
            let bound = (-(h0 + p.g * p.m2 * p.C2) / (p.g * (p.m1 * p.C1 + p.m2 * p.L1))).acos();
            let max_tp = run
                .turning_points
                .iter()
                .map(|tp| tp.theta1)
                .fold(f64::MIN, f64::max);
            assert!(max_tp <= bound, "{max_tp} > {bound}");
            assert!(swings.theta1_max_rad <= max_tp);
            // The numbers hang together as defined.
            assert!(
                rel(
                    swings.speed_m_s,
                    swings.step_length_m / swings.half_period_s
                ) < 1e-12
            );
            assert!(
                rel(
                    zc.step_length_m,
                    (p.L1 + p.L2) * (2.0 * zc.theta1_max_rad).sin()
                ) < 1e-12
            );
            if fig == 4 {
                // At 9 deg the slow mode dominates and its nonlinear shift is ~ a^2/16
                // (under 1 %): T1/2 is near pi / omega_slow by either reading.
                assert!(rel(swings.half_period_s, slow_half) < 0.02);
                assert!(rel(zc.half_period_s, slow_half) < 0.02);
            }
            if knee == KneePolicy::Ignore {
                assert!(run.energy.max_drift < 1e-8);
            }
        }
    }
}

// ---------------------------------------------------------------------------------
// Streaming, progress, output format.

#[test]
fn streamed_rows_equal_the_collected_trajectory() {
    let leg = PaperLeg::bulgarian();
    let x0 = figure_state(5);
    let opts = options(dop853(1e-10)).sample_every(0.01);
    let collected = simulate(&leg, &x0, 3.0, &opts).unwrap();
    let s = collected.samples.as_ref().unwrap();
    assert_eq!(s.len(), 301);
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut sink = |row: &SampleRow<'_>| -> Result<(), std::io::Error> {
        rows.push(row.values().collect());
        Ok(())
    };
    let streamed = simulate_with(&leg, &x0, 3.0, &opts, Some(&mut sink), None).unwrap();
    assert!(streamed.samples.is_none());
    assert_eq!(rows.len(), s.len());
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], k as f64 * 0.01);
        assert_eq!(row[0], s.t[k]);
        assert_eq!(&row[1..5], &s.state(k).unwrap()[..]);
        assert_eq!(row[5], s.energy[k]);
    }
    assert_eq!(s.t[0], 0.0);
    assert_eq!(&s.state(0).unwrap()[..], &x0[..]);
    assert_eq!(streamed.turning_points, collected.turning_points);
    assert_eq!(streamed.stats, collected.stats);

    // The JSON contract of `limb simulate`.
    let json = serde_json::to_value(s).unwrap();
    let obj = json.as_object().unwrap();
    let names = column_names(2);
    assert_eq!(
        names,
        ["t", "theta1", "theta2", "omega1", "omega2", "energy"]
    );
    for name in &names {
        assert_eq!(obj[name].as_array().unwrap().len(), 301, "{name}");
    }
    assert_eq!(obj.len(), 6);
}

#[test]
fn progress_is_reported_and_finished() {
    let leg = PaperLeg::bulgarian();
    let mut reports: Vec<Progress> = Vec::new();
    let mut hook = |p: &Progress| reports.push(*p);
    let mut opts = options(dop853(1e-12));
    opts.progress_delay = std::time::Duration::ZERO;
    opts.progress_interval = std::time::Duration::ZERO;
    let run = simulate_with(&leg, &figure_state(5), 20.0, &opts, None, Some(&mut hook)).unwrap();
    assert!(reports.len() >= 3, "{}", reports.len());
    let last = reports.last().unwrap();
    assert!(last.finished && last.fraction == 1.0);
    assert_eq!(last.accepted_steps, run.stats.accepted_steps);
    assert!(reports.windows(2).all(|w| w[1].t_s >= w[0].t_s));
    assert_eq!(reports.iter().filter(|r| r.finished).count(), 1);
    // The default waits 2 s of wall time: a short run says nothing.
    let mut quiet = 0;
    let mut hook = |_: &Progress| quiet += 1;
    simulate_with(
        &leg,
        &figure_state(5),
        1.0,
        &options(dop853(1e-8)),
        None,
        Some(&mut hook),
    )
    .unwrap();
    assert_eq!(quiet, 0);
}

// ---------------------------------------------------------------------------------
// Other chains and bad input.

limb_model! {
    /// A single compound pendulum (for generic-N checks).
    pub Pendulum {
        gravity: g;
        segment rod { length: L, mass: m, com: C, inertia: I }
    }
}

fn pendulum() -> Pendulum {
    Pendulum::new(PendulumParams {
        g: 9.81,
        L: 0.9,
        m: 2.0,
        C: 0.45,
        I: 2.0 * 0.9 * 0.9 / 3.0,
    })
}

/// One segment: turning points of a small swing every pi / omega, omega^2 = m g C / I.
#[test]
fn a_one_segment_chain_runs_without_a_knee() {
    let pend = pendulum();
    let a = 1e-3;
    let run = simulate(&pend, &[a, 0.0], 10.0, &options(dop853(1e-12))).unwrap();
    let omega = (2.0f64 * 9.81 * 0.45 / (2.0 * 0.9 * 0.9 / 3.0)).sqrt();
    for (k, tp) in run.turning_points.iter().enumerate() {
        assert!(
            (tp.t - (k + 1) as f64 * PI / omega).abs() < 1e-6,
            "{}",
            tp.t
        );
        assert!(tp.theta2.is_none());
    }
    assert!(run.knee_crossings.is_empty());
    assert!(!run.hyperextended_at_start);
    for policy in [KneePolicy::Stop, KneePolicy::Lock] {
        let err = simulate(
            &pend,
            &[a, 0.0],
            1.0,
            &options(dop853(1e-8)).with_knee(policy),
        )
        .unwrap_err();
        assert!(matches!(err, SimulateError::KneePolicy { .. }), "{err}");
    }
}

#[test]
fn bad_input_gives_typed_errors() {
    let leg = PaperLeg::bulgarian();
    let x0 = figure_state(4);
    let o = options(dop853(1e-8));
    let err = |r: Result<Simulation, SimulateError>| r.unwrap_err();
    assert!(matches!(
        err(simulate(&leg, &x0[..3], 1.0, &o)),
        SimulateError::StateLength { dof: 2, found: 3 }
    ));
    assert!(matches!(
        err(simulate(&leg, &[0.1, f64::NAN, 0.0, 0.0], 1.0, &o)),
        SimulateError::NonFiniteState { index: 1, .. }
    ));
    for t_end in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        assert!(matches!(
            err(simulate(&leg, &x0, t_end, &o)),
            SimulateError::InvalidEndTime { .. }
        ));
    }
    assert!(matches!(
        err(simulate(&leg, &x0, 1.0, &o.clone().sample_every(-0.1))),
        SimulateError::InvalidOption {
            field: "sample_interval",
            ..
        }
    ));
    assert!(matches!(
        err(simulate(&leg, &x0, 1.0, &options(dop853(-1.0)))),
        SimulateError::Integration(_)
    ));
    assert!(matches!(
        err(simulate(
            &leg,
            &[0.1, 0.2, 0.0, 0.0],
            1.0,
            &o.clone().with_knee(KneePolicy::Lock)
        )),
        SimulateError::HyperextendedStart { .. }
    ));
    let mut sink = SampledTrajectory::new(2);
    assert!(matches!(
        err(simulate_with(&leg, &x0, 1.0, &o, Some(&mut sink), None)),
        SimulateError::NoSampleInterval
    ));
    // A failing sink stops the run with its error.
    let mut n = 0;
    let mut failing = |row: &SampleRow<'_>| -> std::io::Result<()> {
        n += 1;
        if n > 10 {
            Err(std::io::Error::other(format!("disk full at {}", row.t)))
        } else {
            Ok(())
        }
    };
    let e = err(simulate_with(
        &leg,
        &x0,
        5.0,
        &o.clone().sample_every(0.1),
        Some(&mut failing),
        None,
    ));
    match e {
        SimulateError::Sink { t, ref source } => {
            assert!((t - 1.0).abs() < 1e-12);
            assert!(source.to_string().contains("disk full"));
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("t = 1 s"));
    assert_eq!("LOCK".parse::<KneePolicy>().unwrap(), KneePolicy::Lock);
    assert!("bend"
        .parse::<KneePolicy>()
        .unwrap_err()
        .to_string()
        .contains("ignore, stop, lock"));
}

/// A fixed step far too large for the motion: RK4 at 10 s on the Figure 4 swing (a
/// period near 1.4 s) flings the state to 1e13 rad and its energy to infinity or NaN.
/// The run is an error at the time of the first such state, not a completed run whose
/// drift reads NaN; energy is checked at every step end and sample, so that time is
/// within the run and after its first step.
#[test]
fn a_run_whose_energy_stops_being_finite_is_an_error_at_that_time() {
    let leg = PaperLeg::bulgarian();
    let x0 = figure_state(4);
    let o = options(Method::Rk4 { step: 10.0 });
    match simulate(&leg, &x0, 20.0, &o) {
        Err(SimulateError::NonFiniteEnergy { t }) => assert!(t > 0.0 && t <= 20.0, "{t}"),
        Err(SimulateError::Integration(IntegrationError::NonFiniteState { t })) => {
            assert!(t > 0.0 && t <= 20.0, "{t}")
        }
        other => panic!("expected a non-finite energy, got {other:?}"),
    }
    // With samples streamed, no sample after the divergence is sent.
    let mut samples = SampledTrajectory::new(2);
    let sampled = o.clone().sample_every(0.01);
    let err = simulate_with(&leg, &x0, 20.0, &sampled, Some(&mut samples), None).unwrap_err();
    assert!(
        matches!(err, SimulateError::NonFiniteEnergy { .. }),
        "{err}"
    );
    assert!(samples.energy.iter().all(|e| e.is_finite()));
    // An accurate run of the same swing completes with a finite energy throughout.
    assert!(simulate(&leg, &x0, 20.0, &options(dop853(1e-10))).is_ok());
}
