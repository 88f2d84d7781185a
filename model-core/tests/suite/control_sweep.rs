//! `control::sweep::sweep_swing` on the generated leg: a cadence sweep at 0.6 m finds
//! the passive swing (next to no torque) inside the range, and the growth above it.

use model_core::control::sweep::{sweep_swing, SweepSpec, SweepVariable};
use model_core::control::{AmplitudeDefinition, ControlOptions, ControlStatus, ControlTarget};

use model_core::model::leg::DrivenLeg;

#[test]
fn a_cadence_sweep_finds_the_passive_swing_and_the_growth_above_it() {
    let leg = DrivenLeg::bulgarian();
    let base = ControlTarget {
        step_length_m: 0.6,
        cadence_steps_per_min: 100.0,
        definition: AmplitudeDefinition::Paper,
    };
    let spec = SweepSpec {
        variable: SweepVariable::Cadence,
        from: 80.0,
        to: 130.0,
        steps: 11,
    };
    let r = sweep_swing(&leg, &base, &spec, &ControlOptions::default()).unwrap();
    for p in &r.points {
        eprintln!(
            "{:6.1} {:?} J {:10.4} peak {:?} work rate {:.4} W, {} it",
            p.value, p.status, p.effort_n2m2s, p.peak_nm, p.work_rate_w, p.iterations
        );
    }
    eprintln!(
        "passive {:?}\ntorque {:?}\nwork {:?}\n{} ms",
        r.passive, r.torque_law, r.work_rate_law, r.solve_ms
    );
    assert!(r.points.iter().all(|p| p.status == ControlStatus::Optimal));
    let passive = r.passive.expect("a passive point inside 80..130/min");
    assert!(passive.value > 80.0 && passive.value < 130.0);
    // Near the free swing the effort grows as the square of the detuning: the
    // parabola's vertex needs far less than any point of the 5/min grid.
    assert!(passive.effort_n2m2s < 0.1 * passive.sweep_minimum_n2m2s);
    let at_110 = &r.points[6];
    assert_eq!(at_110.value, 110.0);
    assert!(passive.effort_n2m2s < 1e-4 * at_110.effort_n2m2s);
    // The effort rises monotonically away from the passive point on both sides.
    let below: Vec<f64> = r
        .points
        .iter()
        .filter(|p| p.value < passive.value)
        .map(|p| p.effort_n2m2s)
        .collect();
    let above: Vec<f64> = r
        .points
        .iter()
        .filter(|p| p.value > passive.value)
        .map(|p| p.effort_n2m2s)
        .collect();
    assert!(below.windows(2).all(|w| w[0] > w[1]) && above.windows(2).all(|w| w[0] < w[1]));
    let torque = r.torque_law.expect("torque exponent");
    let work = r.work_rate_law.expect("work-rate exponent");
    assert!(torque.points >= 3 && torque.exponent.is_finite() && work.exponent > torque.exponent);
}
