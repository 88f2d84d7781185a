//! The integrators checked against independent truths: closed-form solutions
//! (convergence orders, error control, event times), conserved energy (long runs),
//! plain bisection on the same dense output (event location), exact evaluation counts,
//! and typed errors for bad input.

use std::f64::consts::{FRAC_PI_2, PI};

use model_core::integrate::{
    from_fn, integrate, integrate_sampled, Control, Direction, Event, EventDetector, EventHit,
    IntegrationError, Method, Observer, Options, Outcome, Sampler, Samples, Step, Termination,
};
use model_core::{Dynamics, FirstOrder, Linearisation, OdeSystem};

// ---------------------------------------------------------------------------------
// Test problems with known solutions or invariants.

/// x'' = -omega^2 x as x = (position, velocity); from (1, 0): (cos wt, -w sin wt).
struct Oscillator {
    omega: f64,
}

impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -self.omega * self.omega * x[0];
    }
}

fn oscillator_exact(omega: f64, t: f64) -> [f64; 2] {
    [(omega * t).cos(), -omega * (omega * t).sin()]
}

/// y' = y cos t, y(0) = 1: y = exp(sin t). Nonlinear in t, non-autonomous.
struct ExpSin;

impl OdeSystem for ExpSin {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * t.cos();
    }
}

/// The simple pendulum theta'' = -(g/L) sin theta, x = (theta, omega), with its exact
/// Jacobian. Energy per unit m L^2: E = omega^2 / 2 - (g/L) cos theta.
struct Pendulum {
    g_over_l: f64,
}

impl Pendulum {
    fn energy(&self, x: &[f64]) -> f64 {
        0.5 * x[1] * x[1] - self.g_over_l * x[0].cos()
    }
}

impl OdeSystem for Pendulum {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -self.g_over_l * x[0].sin();
    }
    fn jacobian(&self, _t: f64, x: &[f64], jac: &mut [f64]) {
        jac.copy_from_slice(&[0.0, 1.0, -self.g_over_l * x[0].cos(), 0.0]);
    }
}

/// x' = x^2, x(0) = 1: x = 1 / (1 - t), which blows up at t = 1.
struct BlowUp;

impl OdeSystem for BlowUp {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * x[0];
    }
}

/// x' = v (a constant), to test switching systems at an event.
struct Drift {
    v: f64,
}

impl OdeSystem for Drift {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, _x: &[f64], dx: &mut [f64]) {
        dx[0] = self.v;
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn run<S: OdeSystem>(sys: &S, method: Method, x0: &[f64], t_end: f64) -> Outcome {
    integrate(sys, method, 0.0, x0, t_end, &Options::default(), ())
        .unwrap_or_else(|e| panic!("{} failed: {e}", method.name()))
}

fn fixed(name: &str, step: f64) -> Method {
    match name {
        "rk4" => Method::Rk4 { step },
        "dopri5" => Method::Dopri5Fixed { step },
        "dop853" => Method::Dop853Fixed { step },
        "gauss2" => Method::Gauss2 { step },
        "gauss3" => Method::Gauss3 { step },
        _ => unreachable!(),
    }
}

fn sci(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.3e}")).collect();
    format!("[{}]", parts.join(", "))
}

/// Observed orders log2(e(h) / e(h/2)) along a sequence of halved steps.
fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Largest error over all step ends of a fixed-step run, against a closed form.
fn max_step_error<S: OdeSystem>(
    sys: &S,
    method: Method,
    x0: &[f64],
    t_end: f64,
    exact: impl Fn(f64) -> Vec<f64>,
) -> f64 {
    let mut worst: f64 = 0.0;
    let observer = from_fn(|step: &Step<'_>| {
        worst = worst.max(max_abs_diff(step.x1, &exact(step.t1)));
        Control::Continue
    });
    integrate(sys, method, 0.0, x0, t_end, &Options::default(), observer)
        .unwrap_or_else(|e| panic!("{} failed: {e}", method.name()));
    worst
}

/// Global errors (the maximum over the run, which unlike the end-point error does not
/// depend on where the leading error term happens to be small) for steps h, h/2, h/4 on
/// both closed-form problems.
fn global_errors(name: &str, h: f64) -> (Vec<f64>, Vec<f64>) {
    let osc = Oscillator { omega: 1.0 };
    let mut e_osc = Vec::new();
    let mut e_exp = Vec::new();
    for k in 0..3 {
        let step = h / f64::from(1 << k);
        e_osc.push(max_step_error(
            &osc,
            fixed(name, step),
            &[1.0, 0.0],
            10.0,
            |t| oscillator_exact(1.0, t).to_vec(),
        ));
        e_exp.push(max_step_error(
            &ExpSin,
            fixed(name, step),
            &[1.0],
            6.0,
            |t| vec![t.sin().exp()],
        ));
    }
    (e_osc, e_exp)
}

fn assert_order(name: &str, h: f64, nominal: f64) {
    let (e_osc, e_exp) = global_errors(name, h);
    for (problem, e) in [("oscillator", &e_osc), ("exp(sin t)", &e_exp)] {
        let p = orders(e);
        println!("{name} {problem}: errors {}, orders {p:.3?}", sci(e));
        for &pi in &p {
            assert!(
                (pi - nominal).abs() <= 0.3,
                "{name} on {problem}: observed order {pi:.3} vs {nominal} (errors {})",
                sci(e)
            );
        }
    }
}

// ---------------------------------------------------------------------------------
// Convergence orders (fixed step, halving).

#[test]
fn rk4_converges_at_order_4() {
    assert_order("rk4", 0.1, 4.0);
}

#[test]
fn dopri5_fixed_step_converges_at_order_5() {
    assert_order("dopri5", 0.2, 5.0);
}

#[test]
fn dop853_fixed_step_converges_at_order_8() {
    assert_order("dop853", 0.4, 8.0);
}

#[test]
fn gauss2_converges_at_order_4() {
    assert_order("gauss2", 0.2, 4.0);
}

#[test]
fn gauss3_converges_at_order_6() {
    assert_order("gauss3", 0.4, 6.0);
}

/// Max error of the dense output at 3/10 of every step (not the midpoint, where the
/// 2-stage collocation polynomial is superconvergent), against the closed form of the
/// oscillator.
fn dense_midpoint_error(method: Method) -> f64 {
    let mut worst: f64 = 0.0;
    let mut x = [0.0; 2];
    let observer = from_fn(|step: &Step<'_>| {
        let t = step.t0 + 0.3 * step.h();
        step.state_at(t, &mut x);
        worst = worst.max(max_abs_diff(&x, &oscillator_exact(1.0, t)));
        Control::Continue
    });
    let osc = Oscillator { omega: 1.0 };
    integrate(
        &osc,
        method,
        0.0,
        &[1.0, 0.0],
        10.0,
        &Options::default(),
        observer,
    )
    .expect("integrates");
    worst
}

/// The continuous extensions converge too: globally at min(p, p* + 1) for the explicit
/// methods (RK4 with cubic Hermite: 4; DOPRI5 with Shampine's quartic: 5; DOP853 with
/// its 7th-order extension: 8) and at s + 1 for the collocation polynomial.
#[test]
fn dense_output_converges_at_its_order() {
    for (name, h, nominal) in [
        ("rk4", 0.1, 4.0),
        ("dopri5", 0.2, 5.0),
        ("dop853", 0.4, 8.0),
        ("gauss2", 0.2, 3.0),
        ("gauss3", 0.4, 4.0),
    ] {
        let e: Vec<f64> = (0..3)
            .map(|k| dense_midpoint_error(fixed(name, h / f64::from(1 << k))))
            .collect();
        let p = orders(&e);
        println!("{name} dense: errors {}, orders {p:.3?}", sci(&e));
        for &pi in &p {
            assert!(
                (pi - nominal).abs() <= 0.35,
                "{name} dense order {pi:.3} vs {nominal}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------
// Error control.

/// Adaptive runs reach the requested tolerance: the global error over the run (at step
/// ends and in the dense output between them) is a modest multiple of the tolerance,
/// and shrinks with it.
#[test]
fn adaptive_methods_meet_the_tolerance() {
    let osc = Oscillator { omega: 2.0 };
    for (adaptive, tols) in [
        ("DOPRI5", [1e-5, 1e-7, 1e-9]),
        ("DOP853", [1e-7, 1e-9, 1e-11]),
    ] {
        let mut previous = f64::INFINITY;
        for tol in tols {
            let method = if adaptive == "DOPRI5" {
                Method::Dopri5 {
                    rtol: tol,
                    atol: tol,
                }
            } else {
                Method::Dop853 {
                    rtol: tol,
                    atol: tol,
                }
            };
            let mut worst_step: f64 = 0.0;
            let mut worst_dense: f64 = 0.0;
            let mut x = [0.0; 2];
            let observer = from_fn(|step: &Step<'_>| {
                worst_step = worst_step.max(max_abs_diff(step.x1, &oscillator_exact(2.0, step.t1)));
                for k in 1..4 {
                    let t = step.t0 + step.h() * f64::from(k) / 4.0;
                    step.state_at(t, &mut x);
                    worst_dense = worst_dense.max(max_abs_diff(&x, &oscillator_exact(2.0, t)));
                }
                Control::Continue
            });
            let out = integrate(
                &osc,
                method,
                0.0,
                &[1.0, 0.0],
                10.0,
                &Options::default(),
                observer,
            )
            .expect("integrates");
            let e_exp = max_abs_diff(&run(&ExpSin, method, &[1.0], 10.0).x, &[10f64.sin().exp()]);
            println!(
                "{adaptive} tol {tol:e}: oscillator {worst_step:.2e} (dense {worst_dense:.2e}), exp(sin t) {e_exp:.2e}, {} steps",
                out.stats.accepted_steps
            );
            for (what, e) in [
                ("steps", worst_step),
                ("dense", worst_dense),
                ("exp(sin t)", e_exp),
            ] {
                assert!(
                    e < 20.0 * tol,
                    "{adaptive} tol {tol:e}: {what} error {e:.2e}"
                );
            }
            assert!(worst_step < previous);
            previous = worst_step;
        }
    }
}

/// A too large initial step is rejected and the controller recovers.
#[test]
fn rejected_steps_are_counted_and_recovered_from() {
    let options = Options {
        initial_step: Some(5.0),
        ..Options::default()
    };
    let osc = Oscillator { omega: 1.0 };
    let method = Method::Dopri5 {
        rtol: 1e-8,
        atol: 1e-8,
    };
    let out = integrate(&osc, method, 0.0, &[1.0, 0.0], 10.0, &options, ()).expect("integrates");
    assert!(out.stats.rejected_steps >= 1, "{:?}", out.stats);
    assert!(max_abs_diff(&out.x, &oscillator_exact(1.0, 10.0)) < 1e-6);
    // DOPRI5 costs 6 evaluations per attempted step, plus f(t0) (no starting-step
    // search with an initial step given).
    let s = out.stats;
    assert_eq!(
        s.rhs_evaluations,
        1 + 6 * (s.accepted_steps + s.rejected_steps)
    );
}

// ---------------------------------------------------------------------------------
// Energy on the nonlinear pendulum.

const PENDULUM: Pendulum = Pendulum { g_over_l: 9.81 };
/// Released from 2.5 rad (143 degrees), far outside the linear range.
const PENDULUM_X0: [f64; 2] = [2.5, 0.0];

#[test]
fn dop853_conserves_pendulum_energy_at_tight_tolerance() {
    let e0 = PENDULUM.energy(&PENDULUM_X0);
    let mut worst: f64 = 0.0;
    let observer = from_fn(|step: &Step<'_>| {
        worst = worst.max(((PENDULUM.energy(step.x1) - e0) / e0).abs());
        Control::Continue
    });
    let method = Method::Dop853 {
        rtol: 1e-12,
        atol: 1e-12,
    };
    let out = integrate(
        &PENDULUM,
        method,
        0.0,
        &PENDULUM_X0,
        20.0,
        &Options::default(),
        observer,
    )
    .expect("integrates");
    println!(
        "DOP853 pendulum: max relative energy drift {worst:.2e} over 20 s, {:?}",
        out.stats
    );
    assert!(worst < 1e-10, "relative energy drift {worst:.2e}");
}

/// Max |E - E0| / |E0| in the first and the last tenth of a fixed-step run.
fn energy_error_first_and_last_tenth(method: Method, t_end: f64) -> (f64, f64) {
    let e0 = PENDULUM.energy(&PENDULUM_X0);
    let (mut first, mut last): (f64, f64) = (0.0, 0.0);
    let observer = from_fn(|step: &Step<'_>| {
        let e = ((PENDULUM.energy(step.x1) - e0) / e0).abs();
        if step.t1 <= 0.1 * t_end {
            first = first.max(e);
        } else if step.t1 >= 0.9 * t_end {
            last = last.max(e);
        }
        Control::Continue
    });
    integrate(
        &PENDULUM,
        method,
        0.0,
        &PENDULUM_X0,
        t_end,
        &Options::default(),
        observer,
    )
    .expect("integrates");
    (first, last)
}

/// Symplectic Gauss-Legendre: over 10^4 s (about 5000 periods) the energy error stays
/// at the level of the first periods, while RK4 at the same step drifts secularly.
#[test]
fn gauss_legendre_energy_error_is_bounded_over_long_runs() {
    let t_end = 1e4;
    for method in [Method::Gauss2 { step: 0.02 }, Method::Gauss3 { step: 0.05 }] {
        let (first, last) = energy_error_first_and_last_tenth(method, t_end);
        println!(
            "{}: energy error first tenth {first:.3e}, last tenth {last:.3e}",
            method.name()
        );
        assert!(
            last < 1.5 * first + 1e-13,
            "{}: {first:.3e} -> {last:.3e}",
            method.name()
        );
        assert!(first < 1e-6);
    }
    let (first, last) = energy_error_first_and_last_tenth(Method::Rk4 { step: 0.02 }, t_end);
    println!("RK4: energy error first tenth {first:.3e}, last tenth {last:.3e}");
    assert!(
        last > 5.0 * first,
        "RK4 should drift: {first:.3e} -> {last:.3e}"
    );
}

// ---------------------------------------------------------------------------------
// Events.

/// Plain bisection for a sign change of g on [a, b], to 1e-15 s.
fn bisect(mut g: impl FnMut(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let mut ga = g(a);
    while b - a > 1e-15 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let gm = g(m);
        if (gm < 0.0) == (ga < 0.0) && gm != 0.0 {
            a = m;
            ga = gm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

const OSC_EVENTS: [&str; 4] = ["zero of x", "maximum of x", "minimum of x", "x = v"];

/// The oscillator's events: zeros of the position (pi/2 + k pi), its maxima (2 pi k)
/// and minima (pi + 2 pi k) as zeros of its rate, and x0 = x1 (3 pi/4 + k pi).
fn oscillator_events() -> Vec<Event<'static>> {
    vec![
        Event::zero_of(0),
        Event::maximum_of(0),
        Event::minimum_of(0),
        Event::difference(0, 1),
    ]
}

/// `osc` from x = (1, 0) over 20 s with `method`, default options and `observer`.
fn oscillator_run<O: Observer>(osc: &Oscillator, method: Method, observer: O) -> Outcome {
    integrate(
        osc,
        method,
        0.0,
        &[1.0, 0.0],
        20.0,
        &Options::default(),
        observer,
    )
    .expect("integrates")
}

fn oscillator_closed_form_time(event: usize, occurrence: u64) -> f64 {
    let k = occurrence as f64;
    match event {
        0 => FRAC_PI_2 + (k - 1.0) * PI,
        1 => 2.0 * PI * k,
        2 => PI + 2.0 * PI * (k - 1.0),
        3 => 0.75 * PI + (k - 1.0) * PI,
        _ => unreachable!(),
    }
}

/// Event times agree with bisection on the same dense output to 1e-12 s and with the
/// closed form to the integration accuracy, for every method.
#[test]
fn events_match_bisection_and_closed_form() {
    let osc = Oscillator { omega: 1.0 };
    for (method, accuracy) in [
        (
            Method::Dop853 {
                rtol: 1e-12,
                atol: 1e-12,
            },
            1e-10,
        ),
        (
            Method::Dopri5 {
                rtol: 1e-10,
                atol: 1e-10,
            },
            1e-8,
        ),
        (Method::Rk4 { step: 0.01 }, 1e-8),
        (Method::Gauss2 { step: 0.01 }, 1e-8),
        (Method::Gauss3 { step: 0.05 }, 1e-8),
    ] {
        let mut detector = EventDetector::new(oscillator_events());
        let mut checked = 0;
        let mut x = [0.0; 2];
        let mut dx = [0.0; 2];
        // Check each new hit against bisection on the step that produced it.
        let observer = from_fn(|step: &Step<'_>| {
            let before = detector.hits().len();
            let control = detector.observe(step);
            for hit in &detector.hits()[before..] {
                let mut g = |t: f64| {
                    step.state_at(t, &mut x);
                    step.rhs(t, &x, &mut dx);
                    match hit.event {
                        0 => x[0],
                        1 | 2 => dx[0],
                        _ => x[0] - x[1],
                    }
                };
                let t_bisect = bisect(&mut g, step.t0, step.t1);
                assert!(
                    (hit.t - t_bisect).abs() <= 1e-12,
                    "{}: {} at {} vs bisection {} ({:e} s)",
                    method.name(),
                    OSC_EVENTS[hit.event],
                    hit.t,
                    t_bisect,
                    hit.t - t_bisect
                );
                checked += 1;
            }
            control
        });
        oscillator_run(&osc, method, observer);
        // 20 s: 6 zeros, 3 maxima (2 pi, 4 pi, 6 pi), 3 minima, 6 x = v crossings.
        let counts: Vec<u64> = (0..4).map(|e| detector.count(e)).collect();
        assert_eq!(counts, [6, 3, 3, 6], "{}", method.name());
        assert_eq!(checked, 18);
        let mut worst: f64 = 0.0;
        for hit in detector.hits() {
            let exact = oscillator_closed_form_time(hit.event, hit.occurrence);
            worst = worst.max((hit.t - exact).abs());
            let expected_direction = match hit.event {
                0 | 3 => {
                    if hit.occurrence % 2 == 1 {
                        Direction::Falling
                    } else {
                        Direction::Rising
                    }
                }
                1 => Direction::Falling,
                _ => Direction::Rising,
            };
            assert_eq!(hit.direction, expected_direction, "{hit:?}");
            // The hit's state is the dense output at the hit time.
            assert!(max_abs_diff(&hit.x, &oscillator_exact(1.0, hit.t)) < 1e-6);
        }
        println!(
            "{}: event times within {worst:.2e} s of the closed form",
            method.name()
        );
        assert!(worst < accuracy, "{}: {worst:e}", method.name());
        // Hits come in time order.
        assert!(detector.hits().windows(2).all(|w| w[0].t <= w[1].t));
    }
}

/// `Event::only_if` locates exactly the crossings its filter keeps, and the filter sees
/// the states at the ends of the bracketing scan sub-interval: on the trajectory (unit
/// energy), with x of opposite signs and clear of the zero, even when another event
/// located in the same sub-interval has used the detector's scratch state.
#[test]
fn only_if_skips_the_crossings_its_filter_refuses() {
    let osc = Oscillator { omega: 1.0 };
    let method = Method::Dop853 {
        rtol: 1e-12,
        atol: 1e-12,
    };
    for scan in [1, 4] {
        let seen = std::cell::Cell::new(0);
        let filtered = Event::zero_of(0).only_if(|direction, xa: &[f64], xb: &[f64]| {
            for x in [xa, xb] {
                assert!((x[0] * x[0] + x[1] * x[1] - 1.0).abs() < 1e-9, "{x:?}");
                assert!(x[0].abs() > 1e-6, "an end at the zero: {x:?}");
            }
            assert!(xa[0] * xb[0] < 0.0, "{xa:?} {xb:?}");
            assert_eq!(direction == Direction::Falling, xa[0] > 0.0);
            seen.set(seen.get() + 1);
            // Keep the zeros passed with the velocity negative at both ends.
            xa[1] < 0.0 && xb[1] < 0.0
        });
        let mut detector = EventDetector::new(vec![Event::zero_of(0), filtered]).with_scan(scan);
        oscillator_run(&osc, method, &mut detector);
        let all: Vec<f64> = detector.hits_of(0).map(|h| h.t).collect();
        let kept: Vec<f64> = detector.hits_of(1).map(|h| h.t).collect();
        // Zeros at pi/2 + k pi within 20 s: 3 falling (velocity -1), 3 rising.
        assert_eq!(all.len(), 6, "scan {scan}");
        assert_eq!(seen.get(), 6, "scan {scan}: the filter sees every crossing");
        let falling: Vec<f64> = detector
            .hits_of(0)
            .filter(|h| h.direction == Direction::Falling)
            .map(|h| h.t)
            .collect();
        assert_eq!(falling.len(), 3, "scan {scan}");
        assert_eq!(kept, falling, "scan {scan}");
        for (k, t) in kept.iter().enumerate() {
            let exact = FRAC_PI_2 + 2.0 * k as f64 * PI;
            assert!((t - exact).abs() < 1e-10, "scan {scan}: {t} vs {exact}");
        }
    }
}

/// Draining each step's hits and giving their state vectors back (the streaming use)
/// reports the same hits, with the same states, as collecting them all.
#[test]
fn drained_and_recycled_hits_are_the_collected_ones() {
    let osc = Oscillator { omega: 1.0 };
    let method = Method::Dop853 {
        rtol: 1e-12,
        atol: 1e-12,
    };
    let run = |observer: &mut dyn FnMut(&Step<'_>) -> Control| {
        oscillator_run(&osc, method, from_fn(observer));
    };
    let mut collecting = EventDetector::new(oscillator_events());
    run(&mut |step| collecting.observe(step));
    let mut streaming = EventDetector::new(oscillator_events());
    let mut drained = Vec::new();
    run(&mut |step| {
        let control = streaming.observe(step);
        let hits: Vec<EventHit> = streaming.drain_hits().collect();
        for hit in hits {
            drained.push((hit.event, hit.t, hit.x.clone(), hit.occurrence));
            streaming.recycle(hit.x);
        }
        control
    });
    let collected: Vec<_> = collecting
        .hits()
        .iter()
        .map(|h| (h.event, h.t, h.x.clone(), h.occurrence))
        .collect();
    assert!(collected.len() > 10);
    assert_eq!(drained, collected);
}

/// A terminal event stops the integration at the event, with the dense-output state;
/// a restart from there does not see the same crossing again.
#[test]
fn terminal_event_stops_at_the_event_state_and_restarts_cleanly() {
    let osc = Oscillator { omega: 1.0 };
    let method = Method::Dop853 {
        rtol: 1e-12,
        atol: 1e-12,
    };
    let options = Options::default();
    let mut detector = EventDetector::new(vec![Event::zero_of(0).terminal()]);
    let mut samples = Samples::every(0.1).expect("valid dt");
    let out = integrate(
        &osc,
        method,
        0.0,
        &[1.0, 0.0],
        20.0,
        &options,
        (&mut detector, &mut samples),
    )
    .expect("integrates");
    assert_eq!(out.termination, Termination::Stopped);
    assert!((out.t - FRAC_PI_2).abs() < 1e-10, "{}", out.t);
    assert_eq!(detector.hits().len(), 1);
    let hit = &detector.hits()[0];
    assert!(hit.terminal);
    assert_eq!(hit.t, out.t);
    assert_eq!(hit.x, out.x);
    assert!(max_abs_diff(&out.x, &[0.0, -1.0]) < 1e-10);
    // Past the crossing: x0 has already changed sign (or is exactly zero).
    assert!(out.x[0] <= 0.0);
    // The sampler saw the step cut at the event: nothing sampled after it.
    assert!(samples.times().iter().all(|&t| t <= out.t));
    assert_eq!(samples.len(), 16); // 0.0, 0.1, .., 1.5

    // Restart from the event with the same detector: the next stop is the rising zero
    // at 3 pi / 2, not the crossing just handled.
    let out2 = integrate(
        &osc,
        method,
        out.t,
        &out.x,
        20.0,
        &options,
        (&mut detector, &mut samples),
    )
    .expect("integrates");
    assert!((out2.t - 1.5 * PI).abs() < 1e-10, "{}", out2.t);
    assert_eq!(detector.hits().len(), 2);
    assert_eq!(detector.hits()[1].direction, Direction::Rising);
    // The sample grid continued from the first run (no repeated sample at the switch).
    let t = samples.times();
    assert!(
        t.windows(2).all(|w| (w[1] - w[0] - 0.1).abs() < 1e-12),
        "{t:?}"
    );
    assert_eq!(samples.len(), 48); // up to 4.7 < 3 pi / 2 = 4.712
}

/// `terminal_after(n)` stops at the n-th occurrence, e.g. after a number of swings.
#[test]
fn terminal_after_counts_occurrences() {
    let osc = Oscillator { omega: 1.0 };
    let mut detector = EventDetector::new(vec![Event::maximum_of(0).terminal_after(3)]);
    let method = Method::Dopri5 {
        rtol: 1e-10,
        atol: 1e-10,
    };
    let out = integrate(
        &osc,
        method,
        0.0,
        &[1.0, 0.0],
        100.0,
        &Options::default(),
        &mut detector,
    )
    .expect("integrates");
    assert_eq!(detector.count(0), 3);
    assert!((out.t - 6.0 * PI).abs() < 1e-7, "{}", out.t);
}

/// Switch the equations at a terminal event and continue (the pattern of a knee lock):
/// x' = 1 until x = 1 (t = 1), then x' = -2, so x(2) = -1.
#[test]
fn switching_systems_at_an_event() {
    let options = Options::default();
    for method in [
        Method::Rk4 { step: 0.3 },
        Method::Dopri5 {
            rtol: 1e-9,
            atol: 1e-9,
        },
        Method::Gauss2 { step: 0.3 },
    ] {
        let mut detector = EventDetector::new(vec![Event::when(|_t, x| x[0] - 1.0).terminal()]);
        let first = integrate(
            &Drift { v: 1.0 },
            method,
            0.0,
            &[0.0],
            2.0,
            &options,
            &mut detector,
        )
        .expect("integrates");
        assert!(
            (first.t - 1.0).abs() <= 1e-12,
            "{}: {}",
            method.name(),
            first.t
        );
        let second = integrate(
            &Drift { v: -2.0 },
            method,
            first.t,
            &first.x,
            2.0,
            &options,
            (),
        )
        .expect("integrates");
        assert_eq!(second.termination, Termination::Completed);
        assert_eq!(second.t, 2.0);
        assert!(
            (second.x[0] + 1.0).abs() < 1e-11,
            "{}: {}",
            method.name(),
            second.x[0]
        );
    }
}

/// Two crossings inside one step leave the same sign at both ends; scanning interior
/// points of the step finds them.
#[test]
fn scanning_finds_two_crossings_within_one_step() {
    let osc = Oscillator { omega: 1.0 };
    // cos t = 0.99 at 2 pi -+ acos(0.99), both inside the step [6, 7].
    let events = || vec![Event::when(|_t, x| x[0] - 0.99)];
    let method = Method::Gauss3 { step: 1.0 };
    let options = Options::default();
    let mut plain = EventDetector::new(events());
    integrate(&osc, method, 0.0, &[1.0, 0.0], 7.0, &options, &mut plain).expect("integrates");
    let mut scanning = EventDetector::new(events()).with_scan(8);
    integrate(&osc, method, 0.0, &[1.0, 0.0], 7.0, &options, &mut scanning).expect("integrates");
    let times: Vec<f64> = scanning.hits().iter().map(|h| h.t).collect();
    // Also the first crossing at acos(0.99) in [0, 1].
    assert_eq!(plain.hits().len(), 1, "{:?}", plain.hits());
    assert_eq!(times.len(), 3, "{times:?}");
    let a = 0.99f64.acos();
    for (t, exact) in times.iter().zip([a, 2.0 * PI - a, 2.0 * PI + a]) {
        // Step 1 s: the dense output (and so the crossing) is only accurate to ~1e-3.
        assert!((t - exact).abs() < 5e-3, "{t} vs {exact}");
    }
}

#[test]
fn event_on_a_missing_component_is_rejected() {
    let osc = Oscillator { omega: 1.0 };
    let mut detector = EventDetector::new(vec![Event::zero_of(5)]);
    let err = integrate(
        &osc,
        Method::Rk4 { step: 0.1 },
        0.0,
        &[1.0, 0.0],
        1.0,
        &Options::default(),
        &mut detector,
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            IntegrationError::InvalidOption {
                field: "event component",
                ..
            }
        ),
        "{err}"
    );
}

// ---------------------------------------------------------------------------------
// Sampling, streaming, observer control and statistics.

#[test]
fn sampled_trajectory_on_a_fixed_grid() {
    let osc = Oscillator { omega: 1.0 };
    let method = Method::Dop853 {
        rtol: 1e-11,
        atol: 1e-11,
    };
    let traj = integrate_sampled(
        &osc,
        method,
        0.0,
        &[1.0, 0.0],
        10.0,
        0.1,
        &Options::default(),
    )
    .expect("integrates");
    let s = &traj.samples;
    assert_eq!(s.len(), 101);
    assert_eq!(s.dim(), 2);
    for (k, (t, x)) in s.iter().enumerate() {
        assert!((t - 0.1 * k as f64).abs() < 1e-12);
        assert!(max_abs_diff(x, &oscillator_exact(1.0, t)) < 1e-9, "t = {t}");
    }
    assert_eq!(s.times().last().copied(), Some(10.0));
    assert_eq!(s.component(0).len(), 101);
    assert_eq!(s.state(0), Some(&[1.0, 0.0][..]));
    assert_eq!(traj.outcome.termination, Termination::Completed);
    assert_eq!(traj.outcome.t, 10.0);
}

/// Streaming: the sampler hands out each sample and keeps nothing; it can also stop.
#[test]
fn streaming_sampler_with_bounded_memory_and_early_stop() {
    let osc = Oscillator { omega: 1.0 };
    let mut count = 0usize;
    let mut worst: f64 = 0.0;
    let sampler = Sampler::every(0.01, |t, x: &[f64]| {
        count += 1;
        worst = worst.max(max_abs_diff(x, &oscillator_exact(1.0, t)));
        if t >= 5.0 - 1e-9 {
            Control::StopAt(t)
        } else {
            Control::Continue
        }
    })
    .expect("valid dt");
    let method = Method::Dopri5 {
        rtol: 1e-9,
        atol: 1e-9,
    };
    let out = integrate(
        &osc,
        method,
        0.0,
        &[1.0, 0.0],
        100.0,
        &Options::default(),
        sampler,
    )
    .expect("integrates");
    assert_eq!(count, 501);
    assert!(worst < 1e-7, "{worst:e}");
    assert_eq!(out.termination, Termination::Stopped);
    assert!((out.t - 5.0).abs() < 1e-12);
    assert!(max_abs_diff(&out.x, &oscillator_exact(1.0, 5.0)) < 1e-7);
}

/// Each method once: the fixed steps at 0.1 s, the adaptive ones at 1e-8.
fn one_of_each_method() -> [Method; 4] {
    let tol = 1e-8;
    [
        Method::Rk4 { step: 0.1 },
        Method::Dopri5 {
            rtol: tol,
            atol: tol,
        },
        Method::Dop853 {
            rtol: tol,
            atol: tol,
        },
        Method::Gauss2 { step: 0.1 },
    ]
}

/// Steps seen by an observer tile [t0, t_end]; `Control::Stop` ends after that step.
#[test]
fn observer_sees_contiguous_steps_and_can_stop() {
    let osc = Oscillator { omega: 1.0 };
    for method in one_of_each_method() {
        let mut ends = Vec::new();
        let observer = from_fn(|step: &Step<'_>| {
            ends.push((step.t0, step.t1));
            Control::Continue
        });
        integrate(
            &osc,
            method,
            0.5,
            &[1.0, 0.0],
            3.0,
            &Options::default(),
            observer,
        )
        .expect("integrates");
        assert_eq!(ends[0].0, 0.5);
        assert_eq!(ends.last().map(|e| e.1), Some(3.0));
        assert!(
            ends.windows(2).all(|w| w[0].1 == w[1].0),
            "{}",
            method.name()
        );

        let mut seen = 0;
        let observer = from_fn(|_step: &Step<'_>| {
            seen += 1;
            if seen == 5 {
                Control::Stop
            } else {
                Control::Continue
            }
        });
        let out = integrate(
            &osc,
            method,
            0.5,
            &[1.0, 0.0],
            3.0,
            &Options::default(),
            observer,
        )
        .expect("integrates");
        assert_eq!(out.termination, Termination::Stopped);
        assert_eq!(out.stats.accepted_steps, 5);
        assert_eq!(out.t, ends[4].1);
    }
}

/// Right-hand-side evaluations are exactly what the methods need: no hidden extra
/// work, and the DOP853 dense-output stages only when the dense output is used.
#[test]
fn evaluation_counts_are_exact() {
    let osc = Oscillator { omega: 1.0 };
    let o = Options::default();
    let x0 = [1.0, 0.0];
    let n = 100u64; // steps of 0.1 s over [0, 10]
    let rk4 = integrate(&osc, Method::Rk4 { step: 0.1 }, 0.0, &x0, 10.0, &o, ()).expect("ok");
    assert_eq!(rk4.stats.rhs_evaluations, 1 + 4 * n);
    assert_eq!(rk4.stats.accepted_steps, n);
    let d5 = integrate(
        &osc,
        Method::Dopri5Fixed { step: 0.1 },
        0.0,
        &x0,
        10.0,
        &o,
        (),
    )
    .expect("ok");
    assert_eq!(d5.stats.rhs_evaluations, 1 + 6 * n);
    let d8 = integrate(
        &osc,
        Method::Dop853Fixed { step: 0.1 },
        0.0,
        &x0,
        10.0,
        &o,
        (),
    )
    .expect("ok");
    assert_eq!(d8.stats.rhs_evaluations, 1 + 12 * n);
    let mut x = [0.0; 2];
    let dense_user = from_fn(|step: &Step<'_>| {
        step.state_at(step.t0 + 0.5 * step.h(), &mut x);
        step.state_at(step.t0 + 0.25 * step.h(), &mut x);
        Control::Continue
    });
    let d8 = integrate(
        &osc,
        Method::Dop853Fixed { step: 0.1 },
        0.0,
        &x0,
        10.0,
        &o,
        dense_user,
    )
    .expect("ok");
    assert_eq!(d8.stats.rhs_evaluations, 1 + 15 * n);
    let g2 = integrate(
        &PENDULUM,
        Method::Gauss2 { step: 0.1 },
        0.0,
        &PENDULUM_X0,
        10.0,
        &o,
        (),
    )
    .expect("ok");
    let s = g2.stats;
    assert_eq!(s.jacobian_evaluations, n);
    assert_eq!(s.lu_decompositions, n);
    assert_eq!(s.rhs_evaluations, 1 + 2 * s.newton_iterations);
    println!(
        "Gauss2 pendulum, h = 0.1 s: {:.2} Newton iterations per step",
        s.newton_iterations as f64 / n as f64
    );
    assert!(s.newton_iterations <= 8 * n);
}

// ---------------------------------------------------------------------------------
// Typed errors.

fn invalid_field(err: &IntegrationError) -> Option<&'static str> {
    match err {
        IntegrationError::InvalidOption { field, .. } => Some(field),
        _ => None,
    }
}

#[test]
fn bad_options_give_typed_errors() {
    let osc = Oscillator { omega: 1.0 };
    let x0 = [1.0, 0.0];
    let o = Options::default();
    let fails = |method: Method, t0: f64, x0: &[f64], t_end: f64, options: &Options| {
        integrate(&osc, method, t0, x0, t_end, options, ()).expect_err("must be rejected")
    };
    let dopri = |rtol, atol| Method::Dopri5 { rtol, atol };
    let dop853 = |rtol, atol| Method::Dop853 { rtol, atol };

    for (method, field) in [
        (dopri(0.0, 1e-6), "rtol"),
        (dopri(-1e-6, 1e-6), "rtol"),
        (dopri(f64::NAN, 1e-6), "rtol"),
        (dopri(1e-17, 1e-6), "rtol"),
        (dop853(1e-6, 0.0), "atol"),
        (dop853(1e-6, -1.0), "atol"),
        (dop853(1e-6, f64::INFINITY), "atol"),
        (Method::Rk4 { step: 0.0 }, "step"),
        (Method::Gauss2 { step: -0.1 }, "step"),
        (Method::Gauss3 { step: f64::NAN }, "step"),
        (
            Method::Dop853Fixed {
                step: f64::INFINITY,
            },
            "step",
        ),
    ] {
        let err = fails(method, 0.0, &x0, 1.0, &o);
        assert_eq!(invalid_field(&err), Some(field), "{method:?}: {err}");
        // The message names the field and the allowed range.
        let text = err.to_string();
        assert!(
            text.contains(field) && text.contains("allowed range"),
            "{text}"
        );
    }

    let method = dopri(1e-6, 1e-6);
    for (options, field) in [
        (
            Options {
                max_steps: 0,
                ..o.clone()
            },
            "max_steps",
        ),
        (
            Options {
                initial_step: Some(0.0),
                ..o.clone()
            },
            "initial_step",
        ),
        (
            Options {
                max_step: Some(-1.0),
                ..o.clone()
            },
            "max_step",
        ),
        (
            Options {
                safety: 1.0,
                ..o.clone()
            },
            "safety",
        ),
        (
            Options {
                min_factor: Some(2.0),
                ..o.clone()
            },
            "min_factor",
        ),
        (
            Options {
                max_factor: Some(0.5),
                ..o.clone()
            },
            "max_factor",
        ),
        (
            Options {
                beta: Some(0.5),
                ..o.clone()
            },
            "beta",
        ),
        (
            Options {
                newton_tolerance: 0.0,
                ..o.clone()
            },
            "newton_tolerance",
        ),
        (
            Options {
                newton_max_iterations: 0,
                ..o.clone()
            },
            "newton_max_iterations",
        ),
    ] {
        let err = fails(method, 0.0, &x0, 1.0, &options);
        assert_eq!(invalid_field(&err), Some(field), "{err}");
    }

    for (t0, t_end) in [
        (1.0, 1.0),
        (1.0, 0.0),
        (0.0, f64::NAN),
        (f64::NEG_INFINITY, 1.0),
    ] {
        let err = fails(method, t0, &x0, t_end, &o);
        assert!(
            matches!(err, IntegrationError::InvalidInterval { .. }),
            "{err}"
        );
    }
    let err = fails(method, 0.0, &[1.0], 1.0, &o);
    assert_eq!(
        err,
        IntegrationError::DimensionMismatch {
            expected: 2,
            found: 1
        }
    );
    let err = fails(method, 0.0, &[f64::NAN, 0.0], 1.0, &o);
    assert_eq!(err, IntegrationError::NonFiniteState { t: 0.0 });
    assert!(matches!(
        Samples::every(0.0).map(|_| ()),
        Err(IntegrationError::InvalidOption { field: "dt", .. })
    ));
    assert!(EventDetector::new(vec![])
        .with_time_tolerance(-1.0)
        .is_err());
}

#[test]
fn too_many_steps() {
    let osc = Oscillator { omega: 1.0 };
    let options = Options {
        max_steps: 50,
        ..Options::default()
    };
    let method = Method::Dopri5 {
        rtol: 1e-10,
        atol: 1e-10,
    };
    let err = integrate(&osc, method, 0.0, &[1.0, 0.0], 100.0, &options, ()).unwrap_err();
    match err {
        IntegrationError::TooManySteps { t, max_steps: 50 } => assert!(t > 0.0 && t < 100.0),
        other => panic!("{other}"),
    }
    // A fixed-step run that needs more steps is refused before it starts.
    let err = integrate(
        &osc,
        Method::Rk4 { step: 1e-3 },
        0.0,
        &[1.0, 0.0],
        100.0,
        &options,
        (),
    )
    .unwrap_err();
    assert_eq!(
        err,
        IntegrationError::TooManySteps {
            t: 0.0,
            max_steps: 50
        }
    );
}

/// x' = x^2 from x(0) = 1 blows up at t = 1.
#[test]
fn blow_up_gives_step_size_underflow_or_non_finite_state() {
    let method = Method::Dopri5 {
        rtol: 1e-8,
        atol: 1e-8,
    };
    let err = integrate(&BlowUp, method, 0.0, &[1.0], 2.0, &Options::default(), ()).unwrap_err();
    match err {
        IntegrationError::StepSizeUnderflow { t, h } => {
            assert!((t - 1.0).abs() < 1e-6 && h < 1e-10, "t = {t}, h = {h:e}")
        }
        other => panic!("{other}"),
    }
    let err = integrate(
        &BlowUp,
        Method::Rk4 { step: 0.5 },
        0.0,
        &[1.0],
        10.0,
        &Options::default(),
        (),
    )
    .unwrap_err();
    assert!(
        matches!(err, IntegrationError::NonFiniteState { .. }),
        "{err}"
    );
}

/// The implicit stage equations of x' = x^2 have no solution for a step past the blow-up.
#[test]
fn gauss_newton_failure_is_reported() {
    for method in [Method::Gauss2 { step: 2.0 }, Method::Gauss3 { step: 2.0 }] {
        let err =
            integrate(&BlowUp, method, 0.0, &[1.0], 4.0, &Options::default(), ()).unwrap_err();
        assert!(
            matches!(
                err,
                IntegrationError::NewtonFailed { t: 0.0, .. }
                    | IntegrationError::SingularNewtonMatrix { .. }
            ),
            "{}: {err}",
            method.name()
        );
    }
}

// ---------------------------------------------------------------------------------
// Mechanics through the `Dynamics` interface, and a double pendulum.

/// A point mass `m` (kg) on a massless rod of length `l` (m), as a [`Dynamics`] with
/// one degree of freedom, so that it is integrated through `FirstOrder`.
struct PointPendulum {
    m: f64,
    l: f64,
    g: f64,
}

impl Dynamics for PointPendulum {
    fn dof(&self) -> usize {
        1
    }
    fn accelerations(&self, q: &[f64], _w: &[f64], acc: &mut [f64]) {
        acc[0] = -self.g / self.l * q[0].sin();
    }
    fn state_jacobian(&self, q: &[f64], _w: &[f64], jac: &mut [f64]) {
        jac.copy_from_slice(&[0.0, 1.0, -self.g / self.l * q[0].cos(), 0.0]);
    }
    fn mass_matrix(&self, _q: &[f64], mass: &mut [f64]) {
        mass[0] = self.m * self.l * self.l;
    }
    fn forces(&self, q: &[f64], _w: &[f64], forces: &mut [f64]) {
        forces[0] = -self.m * self.g * self.l * q[0].sin();
    }
    fn kinetic_energy(&self, _q: &[f64], w: &[f64]) -> f64 {
        0.5 * self.m * self.l * self.l * w[0] * w[0]
    }
    fn potential_energy(&self, q: &[f64]) -> f64 {
        -self.m * self.g * self.l * q[0].cos()
    }
    fn segment_lengths(&self, lengths: &mut [f64]) {
        lengths[0] = self.l;
    }
    fn linearisation(&self) -> Linearisation {
        Linearisation {
            dof: 1,
            mass: vec![self.m * self.l * self.l],
            stiffness: vec![self.m * self.g * self.l],
        }
    }
    fn gravity(&self) -> f64 {
        self.g
    }
}

/// Complete elliptic integral of the first kind K(k) by the arithmetic-geometric mean.
fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0, (1.0 - k * k).sqrt());
    while (a - b).abs() > 1e-16 * a {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    PI / (2.0 * a)
}

/// The turning points (zeros of omega, i.e. extrema of theta) of a large-amplitude
/// pendulum are k T/2 apart, with the exact period T = 4 sqrt(l/g) K(sin(theta0/2)).
#[test]
fn pendulum_turning_points_match_the_elliptic_period() {
    let model = PointPendulum {
        m: 3.0,
        l: 0.8,
        g: 9.81,
    };
    let system = FirstOrder(&model);
    let theta0: f64 = 2.5;
    let half_period = 2.0 * (model.l / model.g).sqrt() * elliptic_k((0.5 * theta0).sin());
    let x0 = [theta0, 0.0];
    let e0 = model.energy(&x0[..1], &x0[1..]);
    for (method, accuracy) in [
        (
            Method::Dop853 {
                rtol: 1e-12,
                atol: 1e-12,
            },
            1e-9,
        ),
        (Method::Gauss3 { step: 0.005 }, 1e-8),
    ] {
        // Turning point = zero of omega, state component N + 0 with N = 1 coordinate;
        // the same as the extremum of theta through the rhs.
        let mut detector = EventDetector::new(vec![Event::zero_of(1), Event::extremum_of(0)]);
        let out = integrate(
            &system,
            method,
            0.0,
            &x0,
            10.0,
            &Options::default(),
            &mut detector,
        )
        .expect("integrates");
        let turning: Vec<&_> = detector.hits_of(0).collect();
        assert_eq!(turning.len(), (10.0 / half_period) as usize);
        for hit in &turning {
            let exact = half_period * hit.occurrence as f64;
            assert!(
                (hit.t - exact).abs() < accuracy,
                "{}: {} vs {exact}",
                method.name(),
                hit.t
            );
        }
        for (a, b) in detector.hits_of(0).zip(detector.hits_of(1)) {
            assert!((a.t - b.t).abs() < accuracy);
        }
        let drift = ((model.energy(&out.x[..1], &out.x[1..]) - e0) / e0).abs();
        println!(
            "{}: T/2 = {half_period:.12} s, energy drift {drift:.1e}",
            method.name()
        );
        assert!(drift < 1e-9);
    }
}

/// A double pendulum of point masses (the paper's free leg with point masses): chaotic
/// at this energy, but DOP853 at rtol = atol = 1e-12 still keeps the energy to 1e-10.
struct DoublePendulum {
    m1: f64,
    m2: f64,
    l1: f64,
    l2: f64,
    g: f64,
}

impl DoublePendulum {
    fn energy(&self, x: &[f64]) -> f64 {
        let (t1, t2, w1, w2) = (x[0], x[1], x[2], x[3]);
        let k = 0.5 * (self.m1 + self.m2) * self.l1 * self.l1 * w1 * w1
            + 0.5 * self.m2 * self.l2 * self.l2 * w2 * w2
            + self.m2 * self.l1 * self.l2 * w1 * w2 * (t1 - t2).cos();
        let v = -(self.m1 + self.m2) * self.g * self.l1 * t1.cos()
            - self.m2 * self.g * self.l2 * t2.cos();
        k + v
    }
}

impl OdeSystem for DoublePendulum {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let (t1, t2, w1, w2) = (x[0], x[1], x[2], x[3]);
        let (m1, m2, l1, l2, g) = (self.m1, self.m2, self.l1, self.l2, self.g);
        let d = t1 - t2;
        let den = 2.0 * m1 + m2 - m2 * (2.0 * d).cos();
        dx[0] = w1;
        dx[1] = w2;
        dx[2] = (-g * (2.0 * m1 + m2) * t1.sin()
            - m2 * g * (t1 - 2.0 * t2).sin()
            - 2.0 * d.sin() * m2 * (w2 * w2 * l2 + w1 * w1 * l1 * d.cos()))
            / (l1 * den);
        dx[3] = 2.0
            * d.sin()
            * (w1 * w1 * l1 * (m1 + m2) + g * (m1 + m2) * t1.cos() + w2 * w2 * l2 * m2 * d.cos())
            / (l2 * den);
    }
}

#[test]
fn dop853_conserves_double_pendulum_energy() {
    let leg = DoublePendulum {
        m1: 7.0,
        m2: 3.5,
        l1: 0.45,
        l2: 0.45,
        g: 9.81,
    };
    let x0 = [1.2, -0.5, 0.0, 2.0];
    let e0 = leg.energy(&x0);
    let mut worst: f64 = 0.0;
    let observer = from_fn(|step: &Step<'_>| {
        worst = worst.max(((leg.energy(step.x1) - e0) / e0).abs());
        Control::Continue
    });
    let method = Method::Dop853 {
        rtol: 1e-12,
        atol: 1e-12,
    };
    let out =
        integrate(&leg, method, 0.0, &x0, 20.0, &Options::default(), observer).expect("integrates");
    println!("double pendulum: energy drift {worst:.1e}, {:?}", out.stats);
    assert!(worst < 1e-10, "{worst:e}");
}

/// n coupled rotations: x' = A x with A antisymmetric, for any dimension n.
struct Rotations(usize);

impl OdeSystem for Rotations {
    fn dim(&self) -> usize {
        self.0
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let n = self.0;
        for i in 0..n {
            dx[i] = x[(i + 1) % n] - x[(i + n - 1) % n] + 0.3 * x[(i + 2) % n];
        }
    }
}

/// `Step::component_at` is `state_at`'s component, and `Step::difference_at` the
/// difference of two, to the bit, for every method, for state dimensions with (4) and
/// without (3, 5) a fixed-size interpolant, inside the step and at its ends.
#[test]
fn one_interpolated_component_is_the_same_as_in_the_whole_state() {
    for n in [3, 4, 5] {
        for method in one_of_each_method() {
            let (mut x, mut scratch) = (vec![0.0; n], vec![0.0; n]);
            let mut compared = 0;
            let observer = from_fn(|step: &Step<'_>| {
                for f in [0.0, 0.13, 0.5, 0.91, 1.0] {
                    let t = if f == 1.0 {
                        step.t1
                    } else {
                        step.t0 + f * step.h()
                    };
                    step.state_at(t, &mut x);
                    for (i, xi) in x.iter().enumerate() {
                        let one = step.component_at(t, i, &mut scratch);
                        assert_eq!(one.to_bits(), xi.to_bits(), "{} n = {n}", method.name());
                        compared += 1;
                        for (j, xj) in x.iter().enumerate() {
                            let d = step.difference_at(t, i, j, &mut scratch);
                            assert_eq!(
                                d.to_bits(),
                                (xi - xj).to_bits(),
                                "{} n = {n}",
                                method.name()
                            );
                        }
                    }
                }
                Control::Continue
            });
            let x0: Vec<f64> = (0..n).map(|i| 1.0 / (1.0 + i as f64)).collect();
            integrate(
                &Rotations(n),
                method,
                0.0,
                &x0,
                2.0,
                &Options::default(),
                observer,
            )
            .expect("integrates");
            assert!(compared > 5 * n, "{}", method.name());
        }
    }
}
