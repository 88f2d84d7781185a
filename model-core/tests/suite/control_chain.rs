//! `control::solve_swing` on chains of three segments (issue 22): the stride
//! re-simulated with an independent right-hand side, the planar chain's closed form in
//! absolute angles with joint torques; the two-segment effort recovered when a third,
//! unactuated segment is all but massless; and the robustness cases that ended `failed`
//! before (a near-passive stride, a bound on an unactuated knee).

use crate::chain_support::{closed_form_acc, leg_with_foot, spec, Seg};
use model_core::control::{
    solve_swing, Actuation, AmplitudeDefinition, ControlOptions, ControlStatus, ControlTarget,
    JointRange, KneeRange, SwingSolution,
};
use model_core::data::population::{InertiaConvention, PopulationTable};
use model_core::model::leg::DrivenLeg;
use model_core::model::runtime::RuntimeModel;

/// The stride's torques on the collocation's polynomials: the quadratic through each
/// interval's end and midpoint samples.
fn torque_at(sol: &SwingSolution, t: f64) -> Vec<f64> {
    let k = (sol.samples.len() - 1) / 2;
    let h = sol.period_s / k as f64;
    let iv = ((t / h).floor() as usize).min(k - 1);
    let s = t / h - iv as f64;
    let (b0, b1, b2) = (
        2.0 * (s - 0.5) * (s - 1.0),
        -4.0 * s * (s - 1.0),
        2.0 * s * (s - 0.5),
    );
    let (l, m, r) = (
        &sol.samples[2 * iv].torques_nm,
        &sol.samples[2 * iv + 1].torques_nm,
        &sol.samples[2 * iv + 2].torques_nm,
    );
    (0..l.len())
        .map(|j| b0 * l[j] + b1 * m[j] + b2 * r[j])
        .collect()
}

/// Integrates the closed form with the stride's torque from its initial state by
/// classical RK4 at `per_interval` steps per collocation interval; returns the state at
/// every collocation point.
fn resimulate(g: f64, s: &[Seg], sol: &SwingSolution, per_interval: usize) -> Vec<Vec<f64>> {
    let n = s.len();
    let k = (sol.samples.len() - 1) / 2;
    let dt = sol.period_s / (k * 2 * per_interval) as f64;
    let f = |t: f64, x: &[f64]| -> Vec<f64> {
        let acc = closed_form_acc(g, s, &x[..n], &x[n..], &torque_at(sol, t));
        x[n..].iter().copied().chain(acc).collect()
    };
    let mut x = sol.initial_state.clone();
    let mut out = vec![x.clone()];
    let mut t = 0.0;
    for _ in 0..2 * k {
        for _ in 0..per_interval {
            let k1 = f(t, &x);
            let x2: Vec<f64> = x.iter().zip(&k1).map(|(a, b)| a + 0.5 * dt * b).collect();
            let k2 = f(t + 0.5 * dt, &x2);
            let x3: Vec<f64> = x.iter().zip(&k2).map(|(a, b)| a + 0.5 * dt * b).collect();
            let k3 = f(t + 0.5 * dt, &x3);
            let x4: Vec<f64> = x.iter().zip(&k3).map(|(a, b)| a + dt * b).collect();
            let k4 = f(t + dt, &x4);
            for i in 0..2 * n {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += dt;
        }
        out.push(x.clone());
    }
    out
}

fn target(step: f64, cadence: f64) -> ControlTarget {
    ControlTarget {
        step_length_m: step,
        cadence_steps_per_min: cadence,
        definition: AmplitudeDefinition::Paper,
    }
}

/// The largest |theta_sim - theta_opt| over the collocation points (rad).
fn angle_defect(sim: &[Vec<f64>], sol: &SwingSolution, n: usize) -> f64 {
    sim.iter()
        .zip(&sol.samples)
        .map(|(a, b)| {
            (0..n)
                .map(|i| (a[i] - b.state[i]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
#[ignore = "issue 22, not yet solved: the homotopy narrowing the ankle's range to [60, 120] deg stops at its step 4 of 8 (`failed`)"]
fn a_three_segment_stride_re_simulates_by_the_closed_form_to_a_periodic_swing_between_a_and_minus_a(
) {
    let (g, segs) = leg_with_foot();
    let model = RuntimeModel::new(&spec(g, &segs).with_torque_inputs_at(&[0, 1, 2]), &[]).unwrap();
    let options = ControlOptions {
        actuated_joints: Some(vec![0, 1, 2]),
        joint_ranges: Some(vec![
            JointRange::of_knee(&KneeRange::NO_HYPEREXTENSION),
            JointRange {
                joint: 2,
                lower_rad: 60f64.to_radians(),
                upper_rad: 120f64.to_radians(),
            },
        ]),
        leg_segments: Some(2),
        ..ControlOptions::default()
    };
    let sol = solve_swing(&model, &target(0.682, 110.0), &options).unwrap();
    assert_eq!(sol.status, ControlStatus::Optimal, "{:?}", sol.status);
    // The amplitude from the step through the ankle: L_leg = L1 + L2.
    let leg = segs[0].l + segs[1].l;
    assert!((leg * (2.0 * sol.amplitude_rad).sin() - 0.682).abs() < 1e-12);
    let sim = resimulate(g, &segs, &sol, 16);
    let n = segs.len();
    // The discretisation's error at 40 intervals (the defect of `limb control`'s own
    // re-simulation is of this order), not a fit to this run.
    let defect = angle_defect(&sim, &sol, n);
    assert!(defect < 2e-3, "re-simulation departs by {defect} rad");
    let a = sol.amplitude_rad;
    let half = sim.len() / 2;
    assert!((sim[0][0] - a).abs() < 1e-12);
    assert!(
        (sim[half][0] + a).abs() < 2e-3,
        "theta1(T/2) = {}",
        sim[half][0]
    );
    let max_theta1 = sim.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
    assert!(max_theta1 <= a + 2e-3);
    // Periodic: the state after one stride is the initial one.
    let end = sim.last().unwrap();
    for i in 0..2 * n {
        assert!(
            (end[i] - sim[0][i]).abs() < 1e-2,
            "x{i}: {} vs {}",
            end[i],
            sim[0][i]
        );
    }
    // The ranges hold on the optimum: knee not hyperextended, foot within 60..120 deg.
    for p in &sol.samples {
        assert!(p.state[1] - p.state[0] <= 1e-9);
        let ankle = (p.state[2] - p.state[1]).to_degrees();
        assert!(
            (60.0 - 1e-6..=120.0 + 1e-6).contains(&ankle),
            "ankle {ankle}"
        );
    }
}

#[test]
#[ignore = "issue 22, not yet solved: with a 1e-7 kg unactuated foot the SQP does not converge within 100 iterations"]
fn an_all_but_massless_unactuated_third_segment_gives_the_two_segment_effort() {
    let chain = PopulationTable::embedded_chain("bulgarian", InertiaConvention::Paper).unwrap();
    let two = DrivenLeg::from_chain(&chain).unwrap();
    let g = chain.gravity;
    let seg = |k: usize| {
        let s = &chain.segments[k];
        Seg {
            l: s.length,
            m: s.mass,
            c: s.com,
            i: s.inertia,
        }
    };
    // A light foot: 1e-7 kg, its centre halfway, radius of gyration 0.3 L about it.
    let (l3, m3) = (0.25, 1e-7);
    let foot = Seg {
        l: l3,
        m: m3,
        c: 0.5 * l3,
        i: m3 * ((0.3 * l3).powi(2) + (0.5 * l3).powi(2)),
    };
    let three = RuntimeModel::new(
        &spec(g, &[seg(0), seg(1), foot]).with_torque_inputs_at(&[0, 1]),
        &[],
    )
    .unwrap();
    let base = ControlOptions {
        actuation: Actuation::HipKnee,
        ..ControlOptions::default()
    };
    let t = target(0.70, 110.0);
    let two_seg = solve_swing(&two, &t, &base).unwrap();
    let three_seg = solve_swing(
        &three,
        &t,
        &ControlOptions {
            actuated_joints: Some(vec![0, 1]),
            leg_segments: Some(2),
            ..base.clone()
        },
    )
    .unwrap();
    assert_eq!(two_seg.status, ControlStatus::Optimal);
    assert_eq!(
        three_seg.status,
        ControlStatus::Optimal,
        "{:?}",
        three_seg.status
    );
    let rel = (three_seg.effort_n2m2s - two_seg.effort_n2m2s).abs() / two_seg.effort_n2m2s;
    assert!(
        rel < 1e-6,
        "efforts {} and {}: {rel:e}",
        three_seg.effort_n2m2s,
        two_seg.effort_n2m2s
    );
}

#[test]
fn the_near_passive_stride_is_optimal() {
    // 0.5 m at 84/min: close to the free swing, effort ~0.02 N^2 m^2 s; it ended
    // `failed` (Clarabel NumericalError at a collocation residual of 2e-12) before the
    // KKT check and the scaled QP.
    let sol = solve_swing(
        &DrivenLeg::bulgarian(),
        &target(0.5, 84.0),
        &ControlOptions::default(),
    )
    .unwrap();
    assert_eq!(sol.status, ControlStatus::Optimal, "{:?}", sol.status);
    assert!(sol.max_collocation_residual < 1e-9);
    assert!(sol.defect_rad < 1e-3);
}

#[test]
#[ignore = "issue 22 item 4, not yet solved: the homotopy on the knee's bound stops at its step 5 of 8 (`failed`)"]
fn the_hip_only_stride_without_knee_hyperextension_is_optimal_and_re_simulates() {
    let options = ControlOptions {
        knee: KneeRange::NO_HYPEREXTENSION,
        ..ControlOptions::default()
    };
    let sol = solve_swing(&DrivenLeg::bulgarian(), &target(0.70, 110.0), &options).unwrap();
    assert_eq!(sol.status, ControlStatus::Optimal, "{:?}", sol.status);
    // Its torque re-simulated (DOP853) reproduces the stride.
    assert!(sol.defect_rad < 1e-2, "defect {}", sol.defect_rad);
    for p in &sol.samples {
        assert!(p.state[0] - p.state[1] >= -1e-9, "knee hyperextended");
    }
}
