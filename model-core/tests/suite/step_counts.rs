//! Issue 12's guard against "faster" meaning "sloppier": the work and the accuracy of the
//! paper's Figure 5 run are pinned, independently of any timing.
//!
//! The case is the one the `simulate` benchmark times and the README quotes: the
//! Bulgarian leg of Table 1 with the paper's inertia convention (`PaperLeg`), from the
//! Figure 5 caption's state theta1 = theta2 = 5 pi/36 rad (25 deg), omega1 = omega2 =
//! 0.1 rad/s (`fixtures/paper_results.toml`, `[figure5]`), over 20 s, bare
//! (no observer, no events), with `Options::default()`.
//!
//! Why the counts are pinned exactly: the accepted and rejected steps and the
//! right-hand-side evaluations are deterministic functions of the step-size controller
//! (safety factor, step-ratio limits, the PI exponent beta, the error norm, the initial
//! step guess) and of the tableau. A speed-up of the integrator must leave them
//! unchanged; if they change, the controller changed, and the commit that changes them
//! must say so and why, and update the numbers here. For DOP853 the evaluations are
//! 11 per attempted step (the 12th stage of an accepted step is reused as the next
//! step's first), plus 2 for the initial step guess: 11 (830 + 167) + 830 + 2 = 11 799.
//!
//! Why the error is bounded and not pinned: the global error of the final state against
//! a reference run at rtol = atol = 1e-13 measures what the work buys. It may shrink
//! (a better controller) but must not grow; the bound is about 2x today's measured value,
//! so that a floating-point reordering passes and a sloppier controller does not.

use model_core::data::population::PaperResults;
use model_core::integrate::{integrate, Method, Options, Outcome, Stats, Termination};
use model_core::model::leg::PaperLeg;
use model_core::FirstOrder;

/// The tolerance of the pinned runs (rtol dimensionless, atol in rad and rad/s).
const TOL: f64 = 1e-10;
/// The tolerance of the reference run.
const REFERENCE_TOL: f64 = 1e-13;

/// Integrates the Figure 5 case with `method`, bare, to the caption's 20 s.
fn figure5(method: Method) -> Outcome {
    let leg = PaperLeg::bulgarian();
    let printed = PaperResults::embedded()
        .expect("embedded paper results")
        .figure5;
    let x0 = [
        printed.theta1_0.si,
        printed.theta2_0.si,
        printed.omega1_0.si,
        printed.omega2_0.si,
    ];
    let angle = 5.0 * std::f64::consts::PI / 36.0;
    assert_eq!(x0, [angle, angle, 0.1, 0.1], "the Figure 5 caption's state");
    assert_eq!(printed.duration.si, 20.0, "the Figure 5 caption's 20 s");
    let outcome = integrate(
        &FirstOrder(&leg),
        method,
        0.0,
        &x0,
        printed.duration.si,
        &Options::default(),
        (),
    )
    .expect("the Figure 5 run integrates");
    assert_eq!(outcome.termination, Termination::Completed);
    assert_eq!(outcome.t, 20.0);
    outcome
}

/// The largest absolute difference between two final states (rad and rad/s).
fn max_abs_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// The reference final state: DOP853 at rtol = atol = 1e-13.
fn reference() -> Vec<f64> {
    figure5(Method::Dop853 {
        rtol: REFERENCE_TOL,
        atol: REFERENCE_TOL,
    })
    .x
}

#[test]
fn dop853_at_1e10_takes_830_accepted_and_167_rejected_steps() {
    let run = figure5(Method::Dop853 {
        rtol: TOL,
        atol: TOL,
    });
    assert_eq!(
        run.stats,
        Stats {
            rhs_evaluations: 11_799,
            jacobian_evaluations: 0,
            accepted_steps: 830,
            rejected_steps: 167,
            newton_iterations: 0,
            lu_decompositions: 0,
        },
        "DOP853's step counts changed: a controller change must be deliberate and explained in its commit"
    );
    // Measured: 2.54e-9 (in omega2, rad/s); theta1 1.96e-10, theta2 9.23e-10 rad,
    // omega1 6.88e-10 rad/s.
    let error = max_abs_difference(&run.x, &reference());
    assert!(
        error < 5e-9,
        "DOP853 at 1e-10: global error {error:e} against the 1e-13 run exceeds 5e-9 (measured 2.54e-9)"
    );
}

#[test]
fn dopri5_at_1e10_takes_4517_accepted_steps_and_none_rejected() {
    let run = figure5(Method::Dopri5 {
        rtol: TOL,
        atol: TOL,
    });
    assert_eq!(
        run.stats,
        Stats {
            rhs_evaluations: 27_104,
            jacobian_evaluations: 0,
            accepted_steps: 4_517,
            rejected_steps: 0,
            newton_iterations: 0,
            lu_decompositions: 0,
        },
        "DOPRI5's step counts changed: a controller change must be deliberate and explained in its commit"
    );
    // Measured: 4.43e-8 (in omega2, rad/s); theta1 2.61e-9, theta2 1.21e-8 rad,
    // omega1 1.11e-8 rad/s.
    let error = max_abs_difference(&run.x, &reference());
    assert!(
        error < 9e-8,
        "DOPRI5 at 1e-10: global error {error:e} against the 1e-13 run exceeds 9e-8 (measured 4.43e-8)"
    );
}
