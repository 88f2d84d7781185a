//! The inverse problem end to end: gaits simulated from known initial states are
//! reached again from a different start (the gait, not necessarily the state: initial
//! states need not be unique), a gait the passive leg cannot make is reported
//! unreachable with its closest gait inside the bounds, and bad input is refused.

use model_core::gait::fit::{fit_gait, FitBounds, FitOptions, FitStatus, GaitTarget};
use model_core::gait::GaitOptions;
use model_core::model::leg::PaperLeg;
use model_core::simulate::{simulate, SimulationOptions};

fn gait_of(leg: &PaperLeg, x0: &[f64; 4], swings: usize) -> model_core::gait::GaitReport {
    let run = simulate(leg, x0, 30.0, &SimulationOptions::default()).unwrap();
    run.gait_numbers(&GaitOptions {
        max_swings: Some(swings),
        ..GaitOptions::default()
    })
    .unwrap()
}

fn inside(bounds: &FitBounds, x: &[f64; 4]) -> bool {
    let tol = 1e-12;
    x.iter()
        .zip(&bounds.unknowns)
        .all(|(v, i)| *v >= i.lower - tol && *v <= i.upper + tol)
        && {
            let k = x[0] - x[1];
            k >= bounds.knee.lower - tol && k <= bounds.knee.upper + tol
        }
}

#[test]
fn round_trip_reaches_the_gait_of_known_states() {
    let leg = PaperLeg::bulgarian();
    let bounds = FitBounds::default();
    let deg = |d: f64| d.to_radians();
    // Known states spread over the box (knee flexed, various speeds), not picked to be easy.
    let truths = [
        [deg(12.0), deg(4.0), 0.3, -0.5],
        [deg(22.0), deg(15.0), -0.8, 0.4],
        [deg(-8.0), deg(-20.0), 1.2, 0.0],
        [deg(5.0), deg(-30.0), 0.0, 2.0],
    ];
    let start = [deg(15.0), deg(10.0), 0.0, 0.0];
    let options = FitOptions::default();
    for truth in truths {
        let g = gait_of(&leg, &truth, options.swings);
        let target = GaitTarget {
            step_length_m: g.step_length_m,
            cadence_steps_per_min: g.cadence_steps_per_min,
        };
        let fit = fit_gait(
            &leg,
            &target,
            &start,
            &bounds,
            &FitOptions {
                starts: 4,
                ..options.clone()
            },
        )
        .unwrap();
        assert_eq!(
            fit.status,
            FitStatus::Reached,
            "truth {truth:?}: {:?} residuals {} {}",
            fit.termination,
            fit.residual_step_length,
            fit.residual_cadence
        );
        // The gait, recomputed by `limb gait`'s code from the fitted state.
        let again = gait_of(&leg, &fit.initial_state, options.swings);
        assert!(
            (again.step_length_m / target.step_length_m - 1.0).abs() < 1e-6,
            "step length {} vs {}",
            again.step_length_m,
            target.step_length_m
        );
        assert!((again.cadence_steps_per_min / target.cadence_steps_per_min - 1.0).abs() < 1e-6);
        assert!(
            inside(&bounds, &fit.initial_state),
            "{:?} outside the bounds",
            fit.initial_state
        );
    }
}

#[test]
fn a_gait_too_slow_for_the_passive_leg_is_unreachable() {
    // Section 6's 2400 steps/h (40/min) with a 0.3 m step: far slower than any swing.
    let leg = PaperLeg::bulgarian();
    let bounds = FitBounds::default();
    let target = GaitTarget {
        step_length_m: 0.3,
        cadence_steps_per_min: 40.0,
    };
    let fit = fit_gait(
        &leg,
        &target,
        &[0.2, 0.1, 0.0, 0.0],
        &bounds,
        &FitOptions {
            starts: 4,
            ..FitOptions::default()
        },
    )
    .unwrap();
    assert_eq!(fit.status, FitStatus::Unreachable);
    assert!(
        fit.residual_cadence > 0.3,
        "the closest cadence is still far too fast: {}",
        fit.achieved.cadence_steps_per_min
    );
    assert!(inside(&bounds, &fit.initial_state));
}

#[test]
fn bad_input_is_refused() {
    let leg = PaperLeg::bulgarian();
    let b = FitBounds::default();
    let x = [0.2, 0.1, 0.0, 0.0];
    let o = FitOptions::default();
    let err = |t: GaitTarget, b: &FitBounds, o: &FitOptions| {
        fit_gait(&leg, &t, &x, b, o).unwrap_err().to_string()
    };
    let ok = GaitTarget {
        step_length_m: 0.3,
        cadence_steps_per_min: 84.0,
    };
    assert!(err(
        GaitTarget {
            step_length_m: -0.3,
            ..ok
        },
        &b,
        &o
    )
    .contains("step length"));
    assert!(err(
        GaitTarget {
            cadence_steps_per_min: 0.0,
            ..ok
        },
        &b,
        &o
    )
    .contains("cadence"));
    let mut inverted = b;
    inverted.unknowns[0].lower = 1.0;
    inverted.unknowns[0].upper = 0.5;
    assert!(err(ok, &inverted, &o).contains("theta1"));
    let mut empty = b;
    empty.knee.upper = empty.knee.lower;
    assert!(err(ok, &empty, &o).contains("knee"));
    assert!(err(
        ok,
        &b,
        &FitOptions {
            free: [false; 4],
            ..o.clone()
        }
    )
    .contains("free"));
}
