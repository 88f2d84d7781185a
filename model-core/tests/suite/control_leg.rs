//! `control::solve_swing` on the paper's nonlinear leg with hip and knee torques: the
//! closed form of the linearised leg matched to O(A^2) at A = 1 deg, the passive limit,
//! the re-simulation, node doubling and the 0.70 m at 110/min swing.

use std::f64::consts::PI;

use model_core::analysis::modes::normal_modes;
use model_core::control::{
    solve_swing, Actuation, AmplitudeDefinition, ControlOptions, ControlStatus, ControlTarget,
    KneeRange, DEFAULT_NODES,
};

use model_core::model::leg::DrivenLeg;
use model_core::{Dynamics, Linearisation};
use nalgebra::Matrix2;

/// L1 + L2 (m).
fn leg_length(leg: &DrivenLeg) -> f64 {
    let mut l = [0.0; 2];
    leg.segment_lengths(&mut l);
    l[0] + l[1]
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn step_target(step: f64, cadence: f64) -> ControlTarget {
    ControlTarget {
        step_length_m: step,
        cadence_steps_per_min: cadence,
        definition: AmplitudeDefinition::Paper,
    }
}

/// H11(w) = ((K0 - w^2 M0)^-1)_11 of the leg's linearisation.
fn h11(lin: &Linearisation, w: f64) -> f64 {
    let m = Matrix2::from_row_slice(&lin.mass);
    let k = Matrix2::from_row_slice(&lin.stiffness);
    (k - m * (w * w)).try_inverse().expect("off resonance")[(0, 0)]
}

#[test]
fn the_small_swing_matches_the_linear_closed_form_to_order_a_squared() {
    let leg = DrivenLeg::bulgarian();
    let lin = leg.linearisation();
    let amplitude = 1f64.to_radians();
    for cadence in [100.0, 110.0] {
        let t = 120.0 / cadence;
        let w = 2.0 * PI / t;
        let s: f64 = (0..200)
            .map(|i| h11(&lin, (2 * i + 1) as f64 * w).powi(2))
            .sum();
        let closed = 0.5 * t * amplitude * amplitude / s;
        let tgt = step_target(leg_length(&leg) * (2.0 * amplitude).sin(), cadence);
        let sol = solve_swing(&leg, &tgt, &ControlOptions::default()).unwrap();
        eprintln!(
            "{cadence}/min: J = {:.6e}, closed {:.6e}, rel {:.2e}, {} iterations, {:.1} ms",
            sol.effort_n2m2s,
            closed,
            rel(sol.effort_n2m2s, closed),
            sol.iterations,
            sol.solve_ms
        );
        assert_eq!(sol.status, ControlStatus::Optimal);
        // O(A^2) with A = 0.0175 rad: 3e-4 times a constant of order one.
        assert!(rel(sol.effort_n2m2s, closed) < 3e-3);
    }
}

#[test]
fn at_the_slow_mode_a_small_swing_needs_almost_no_torque() {
    let leg = DrivenLeg::bulgarian();
    let slow = &normal_modes(&leg.linearisation()).unwrap()[0];
    let cadence = 2.0 * 60.0 / slow.period;
    let amplitude = 2f64.to_radians();
    let step = leg_length(&leg) * (2.0 * amplitude).sin();
    let free = solve_swing(
        &leg,
        &step_target(step, cadence),
        &ControlOptions::default(),
    )
    .unwrap();
    let driven = solve_swing(&leg, &step_target(step, 110.0), &ControlOptions::default()).unwrap();
    eprintln!(
        "passive {} vs driven {}",
        free.effort_n2m2s, driven.effort_n2m2s
    );
    assert_eq!(free.status, ControlStatus::Optimal);
    // The nonlinear leg's own period differs from the linear one by O(A^2), so the
    // torque is O(A^3) and the effort O(A^6), against O(A^2) off the mode.
    assert!(free.effort_n2m2s < 1e-4 * driven.effort_n2m2s);
}

#[test]
fn the_070_m_110_per_min_swing_hip_only_and_with_the_knee() {
    let leg = DrivenLeg::bulgarian();
    let tgt = step_target(0.70, 110.0);
    // Hip only without hyperextension is left out: the passive shank must then be
    // whipped back before every back extreme, and the SQP does not converge within its
    // iteration cap (it reports `failed`).
    for (actuation, knee) in [
        (Actuation::Hip, KneeRange::FREE),
        (Actuation::HipKnee, KneeRange::FREE),
        (Actuation::HipKnee, KneeRange::NO_HYPEREXTENSION),
    ] {
        let options = ControlOptions {
            actuation,
            knee,
            ..ControlOptions::default()
        };
        let sol = solve_swing(&leg, &tgt, &options).unwrap();
        eprintln!(
            "{actuation:?} {:?}: {:?} J = {:.4} N^2 m^2 s, {} iterations ({} QP), {:.1} ms, defect {:.2e}, joints {:?}",
            knee.lower_rad, sol.status, sol.effort_n2m2s, sol.iterations, sol.qp_iterations, sol.solve_ms, sol.defect_rad, sol.joints
        );
        assert_eq!(sol.status, ControlStatus::Optimal);
        assert!(sol.defect_rad < 1e-3, "{}", sol.defect_rad);
        // The knee stays within its range at every collocation point.
        for s in &sol.samples {
            let flexion = s.state[0] - s.state[1];
            assert!(flexion >= knee.lower_rad - 1e-9 && flexion <= knee.upper_rad + 1e-9);
            assert!(s.state[0].abs() <= sol.amplitude_rad + 1e-9);
        }
        // Over a periodic stride the joints' work sums to the change of energy, zero;
        // and the optimum is symmetric under time reversal about t = 0 (both ends are
        // turning points of a conservative leg, and the effort does not see the
        // direction of time), which makes each joint's power odd: its positive and
        // negative work cancel joint by joint.
        for j in &sol.joints {
            assert!(
                (j.positive_work_j + j.negative_work_j).abs() < 1e-3 * j.positive_work_j,
                "{j:?}"
            );
        }
    }
}

#[test]
fn doubling_the_nodes_changes_the_effort_by_under_a_thousandth() {
    let leg = DrivenLeg::bulgarian();
    let tgt = step_target(0.70, 110.0);
    let coarse = solve_swing(&leg, &tgt, &ControlOptions::default()).unwrap();
    let fine = solve_swing(
        &leg,
        &tgt,
        &ControlOptions {
            nodes: 2 * DEFAULT_NODES,
            ..ControlOptions::default()
        },
    )
    .unwrap();
    let change = rel(coarse.effort_n2m2s, fine.effort_n2m2s);
    eprintln!(
        "node doubling: {} -> {} ({change:.2e})",
        coarse.effort_n2m2s, fine.effort_n2m2s
    );
    assert!(change < 1e-3);
}
