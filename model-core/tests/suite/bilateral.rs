//! Two legs of the model through the measured-gait asymmetry analysis: identical legs
//! walk in exact anti-phase (PD = 0.5, delta phi_1 = pi, equal steps); a longer right
//! leg takes longer steps, and under Section 7.2's same-frequency assumption stays in
//! anti-phase.

use model_core::analysis::asymmetry::{analyse, AsymmetryOptions};
use model_core::analysis::bilateral::{bilateral_gait, BilateralOptions, Timing};
use model_core::data::population::{InertiaConvention, PopulationTable};
use model_core::model::leg::PaperLeg;

fn bulgarian() -> model_core::ChainParameters {
    PopulationTable::embedded()
        .unwrap()
        .get("bulgarian")
        .unwrap()
        .chain_parameters(InertiaConvention::Paper)
}

const FIGURE4: [f64; 4] = [
    0.05 * std::f64::consts::PI,
    0.05 * std::f64::consts::PI,
    0.1,
    0.1,
];

#[test]
fn identical_legs_walk_in_anti_phase() {
    let leg = PaperLeg::from_chain(&bulgarian()).unwrap();
    let walk = bilateral_gait(&leg, &leg, &FIGURE4, &BilateralOptions::default()).unwrap();
    assert_eq!(walk.right_clock_scale, 1.0);
    assert_eq!(walk.step_lengths.symmetry_index, 0.0);
    let report = analyse(&walk.gait, &AsymmetryOptions::default()).unwrap();
    assert!(report.strides >= 5, "{} strides", report.strides);
    // The right leg is the left one delayed by one swing, rounded to the 10 ms grid: PD is
    // that delay over the stride.
    let expected = walk.right_delay_s / (2.0 * walk.left.half_period_s);
    assert!(
        (report.pd_heel_strike.mean - expected).abs() < 0.02,
        "heel-strike PD {} vs {expected}",
        report.pd_heel_strike.mean
    );
    for (joint, phase) in [("hip", &report.hip), ("knee", &report.knee)] {
        assert!(
            (phase.pd_xcorr.mean - 0.5).abs() < 0.03,
            "{joint} PD {}",
            phase.pd_xcorr.mean
        );
        let dphi1 = phase.delta_phi[0].mean_rad;
        assert!(
            (dphi1 - std::f64::consts::PI).abs() < 0.2,
            "{joint} delta phi1 {dphi1}"
        );
    }
}

#[test]
fn a_longer_right_leg_takes_longer_steps() {
    let chain = bulgarian();
    let left = PaperLeg::from_chain(&chain).unwrap();
    let right = PaperLeg::from_chain(&chain.with_lengths_scaled(1.05)).unwrap();
    let walk = bilateral_gait(&left, &right, &FIGURE4, &BilateralOptions::default()).unwrap();
    assert!(walk.step_lengths.right_m > walk.step_lengths.left_m);
    assert!(walk.step_lengths.symmetry_index > 0.01);
    // A geometrically similar leg 5 % longer swings sqrt(1.05) times slower (pendulum law).
    assert!(
        (walk.right_clock_scale - 1.05f64.sqrt()).abs() < 0.02,
        "clock scale {}",
        walk.right_clock_scale
    );
    let same = analyse(&walk.gait, &AsymmetryOptions::default()).unwrap();
    assert!(
        (same.hip.pd_xcorr.mean - 0.5).abs() < 0.05,
        "hip PD {}",
        same.hip.pd_xcorr.mean
    );
    // On their own clocks the legs drift apart: the per-stride PD spreads.
    let own = bilateral_gait(
        &left,
        &right,
        &FIGURE4,
        &BilateralOptions {
            timing: Timing::OwnFrequency,
            ..BilateralOptions::default()
        },
    )
    .unwrap();
    let drift = analyse(&own.gait, &AsymmetryOptions::default()).unwrap();
    assert!(
        drift.pd_heel_strike.sd > same.pd_heel_strike.sd,
        "own-frequency PD sd {} vs same-frequency {}",
        drift.pd_heel_strike.sd,
        same.pd_heel_strike.sd
    );
}

/// The CLI's default model walk (both legs Bulgarian, 9 deg and 0.1 rad/s, 20 s): the
/// motion is not periodic, so each stride's knee PD is the fixed delay over a stride
/// time that varies, and their mean lands 0.02 off 0.5 with a circular SD of 0.08 over
/// 13 strides. No reading of identical legs may call that a lead or a pathology: every
/// PD mean is healthy or not distinguishable from anti-phase.
#[test]
fn identical_legs_are_never_read_as_pathological() {
    use model_core::analysis::asymmetry::PdClass;
    let leg = PaperLeg::bulgarian();
    let start = [9f64.to_radians(), 9f64.to_radians(), 0.1, 0.1];
    let walk = bilateral_gait(&leg, &leg, &start, &BilateralOptions::default()).unwrap();
    let report = analyse(&walk.gait, &AsymmetryOptions::default()).unwrap();
    let readings = [
        ("heel strikes", report.pd_heel_strike_reading),
        ("hip", report.hip.pd_xcorr_reading),
        ("knee", report.knee.pd_xcorr_reading),
    ];
    for (what, r) in readings {
        assert!(
            matches!(
                r.class,
                PdClass::HealthyVariability | PdClass::NotDistinguishable
            ),
            "{what}: {r:?}"
        );
    }
}
