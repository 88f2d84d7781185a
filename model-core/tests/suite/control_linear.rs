//! `control::solve_swing` on the linearised leg M0 q'' + K0 q = Q (a hand-written
//! `Driven` model, Q1 = tau_h - tau_k, Q2 = tau_k), where the minimum-effort stride has
//! a closed form (issue 9): with H11(w) = ((K0 - w^2 M0)^-1)_11 and W = 2 pi / T, the
//! optimal hip torque is sum over odd k of a_k cos(k W t), a_k = A H11(k W) / S,
//! S = sum over odd j of H11(j W)^2, and its effort J = (T/2) A^2 / S. On the
//! linear model the transcription is linear, so the solver's only error is the
//! discretisation's; the nonlinear leg's O(A^2) agreement is in `control_leg.rs`.

use std::f64::consts::PI;

use model_core::analysis::modes::normal_modes;
use model_core::control::{
    solve_swing, Actuation, AmplitudeDefinition, ControlError, ControlOptions, ControlStatus,
    ControlTarget, KneeRange,
};

use model_core::model::leg::PaperLeg;
use model_core::{Driven, Dynamics, Linearisation};
use nalgebra::{Matrix2, Vector2};

/// The Bulgarian leg linearised about hanging rest, with hip and knee torque inputs.
struct LinearLeg {
    m0: Matrix2<f64>,
    k0: Matrix2<f64>,
    m0_inv: Matrix2<f64>,
    lengths: [f64; 2],
    gravity: f64,
}

impl LinearLeg {
    fn bulgarian() -> Self {
        let leg = PaperLeg::bulgarian();
        let lin = leg.linearisation();
        let m0 = Matrix2::from_row_slice(&lin.mass);
        let k0 = Matrix2::from_row_slice(&lin.stiffness);
        LinearLeg {
            m0,
            k0,
            m0_inv: m0.try_inverse().expect("M0 invertible"),
            lengths: [leg.params().L1, leg.params().L2],
            gravity: leg.params().g,
        }
    }

    /// H11(w) = ((K0 - w^2 M0)^-1)_11 (rad per N m).
    fn h11(&self, w: f64) -> f64 {
        (self.k0 - self.m0 * (w * w))
            .try_inverse()
            .expect("off resonance")[(0, 0)]
    }

    fn leg_length(&self) -> f64 {
        self.lengths[0] + self.lengths[1]
    }
}

impl Dynamics for LinearLeg {
    fn dof(&self) -> usize {
        2
    }
    fn accelerations(&self, q: &[f64], w: &[f64], acc: &mut [f64]) {
        self.driven_accelerations(q, w, &[0.0, 0.0], acc)
    }
    fn state_jacobian(&self, q: &[f64], w: &[f64], jac: &mut [f64]) {
        let mut ju = [0.0; 8];
        self.driven_jacobians(q, w, &[0.0, 0.0], jac, &mut ju)
    }
    fn mass_matrix(&self, _q: &[f64], mass: &mut [f64]) {
        mass.copy_from_slice(&[
            self.m0[(0, 0)],
            self.m0[(0, 1)],
            self.m0[(1, 0)],
            self.m0[(1, 1)],
        ]);
    }
    fn forces(&self, q: &[f64], _w: &[f64], forces: &mut [f64]) {
        let f = -self.k0 * Vector2::new(q[0], q[1]);
        forces.copy_from_slice(f.as_slice());
    }
    fn kinetic_energy(&self, _q: &[f64], w: &[f64]) -> f64 {
        let w = Vector2::new(w[0], w[1]);
        0.5 * w.dot(&(self.m0 * w))
    }
    fn potential_energy(&self, q: &[f64]) -> f64 {
        let q = Vector2::new(q[0], q[1]);
        0.5 * q.dot(&(self.k0 * q))
    }
    fn segment_lengths(&self, lengths: &mut [f64]) {
        lengths.copy_from_slice(&self.lengths);
    }
    fn linearisation(&self) -> Linearisation {
        Linearisation {
            dof: 2,
            mass: self.m0.transpose().as_slice().to_vec(),
            stiffness: self.k0.transpose().as_slice().to_vec(),
        }
    }
    fn gravity(&self) -> f64 {
        self.gravity
    }
}

impl Driven for LinearLeg {
    fn inputs(&self) -> usize {
        2
    }
    fn input_joint(&self, k: usize) -> usize {
        k
    }
    fn joint_name(&self, j: usize) -> Option<&str> {
        ["hip", "knee"].get(j).copied()
    }
    fn driven_accelerations(&self, q: &[f64], _w: &[f64], u: &[f64], acc: &mut [f64]) {
        let generalised = Vector2::new(u[0] - u[1], u[1]);
        let a = self.m0_inv * (generalised - self.k0 * Vector2::new(q[0], q[1]));
        acc.copy_from_slice(a.as_slice());
    }
    fn driven_jacobians(
        &self,
        _q: &[f64],
        _w: &[f64],
        _u: &[f64],
        jac_x: &mut [f64],
        jac_u: &mut [f64],
    ) {
        jac_x.fill(0.0);
        jac_u.fill(0.0);
        jac_x[2] = 1.0;
        jac_x[4 + 3] = 1.0;
        let mk = -self.m0_inv * self.k0;
        // d Q / d u = [[1, -1], [0, 1]].
        let mb = self.m0_inv * Matrix2::new(1.0, -1.0, 0.0, 1.0);
        for i in 0..2 {
            for j in 0..2 {
                jac_x[(2 + i) * 4 + j] = mk[(i, j)];
                jac_u[(2 + i) * 2 + j] = mb[(i, j)];
            }
        }
    }
    fn joint_torques(&self, _q: &[f64], _w: &[f64], u: &[f64], tau: &mut [f64]) {
        tau.copy_from_slice(u);
    }
}

/// The closed-form optimum at amplitude `a` (rad) and period `t` (s): (a_k for odd k
/// up to `harmonics`, S, J).
fn closed_form(leg: &LinearLeg, a: f64, t: f64, harmonics: usize) -> (Vec<(f64, f64)>, f64, f64) {
    let w = 2.0 * PI / t;
    let odd: Vec<f64> = (0..harmonics).map(|i| (2 * i + 1) as f64).collect();
    let s: f64 = odd.iter().map(|k| leg.h11(k * w).powi(2)).sum();
    let coefficients = odd
        .iter()
        .map(|&k| (k * w, a * leg.h11(k * w) / s))
        .collect();
    (coefficients, s, 0.5 * t * a * a / s)
}

fn target(leg: &LinearLeg, amplitude: f64, cadence: f64) -> ControlTarget {
    ControlTarget {
        step_length_m: leg.leg_length() * (2.0 * amplitude).sin(),
        cadence_steps_per_min: cadence,
        definition: AmplitudeDefinition::Paper,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn the_hip_only_optimum_is_the_closed_form_at_100_and_110_per_min() {
    let leg = LinearLeg::bulgarian();
    let amplitude = 1f64.to_radians();
    for cadence in [100.0, 110.0] {
        let t = 120.0 / cadence;
        let sol = solve_swing(
            &leg,
            &target(&leg, amplitude, cadence),
            &ControlOptions::default(),
        )
        .expect("posed");
        assert_eq!(sol.status, ControlStatus::Optimal, "{:?}", sol.status);
        assert!((sol.amplitude_rad - amplitude).abs() < 1e-14);
        let (coefficients, _, effort) = closed_form(&leg, amplitude, t, 200);
        eprintln!(
            "cadence {cadence}: effort {} closed {} ({:.2e}), {} iterations, {:.1} ms, defect {:.2e}",
            sol.effort_n2m2s,
            effort,
            rel(sol.effort_n2m2s, effort),
            sol.iterations,
            sol.solve_ms,
            sol.defect_rad
        );
        assert!(
            rel(sol.effort_n2m2s, effort) < 1e-4,
            "{} vs {effort}",
            sol.effort_n2m2s
        );
        let tau =
            |time: f64| -> f64 { coefficients.iter().map(|(w, a)| a * (w * time).cos()).sum() };
        let peak = sol.joint("hip").expect("hip").peak_nm;
        for s in &sol.samples {
            assert!(
                (s.torques_nm[0] - tau(s.t_s)).abs() < 5e-3 * peak,
                "t = {}: {} vs {}",
                s.t_s,
                s.torques_nm[0],
                tau(s.t_s)
            );
            assert_eq!(s.torques_nm[1], 0.0);
        }
        // The thigh follows (A/S) sum H11(kW)^2 cos(kWt).
        let rms = (effort / t).sqrt();
        assert!(rel(sol.joint("hip").unwrap().rms_nm, rms) < 1e-4);
    }
}

#[test]
fn the_pure_harmonic_costs_17_percent_more_at_110_per_min() {
    let leg = LinearLeg::bulgarian();
    let amplitude = 1f64.to_radians();
    let t = 120.0 / 110.0;
    let (_, s, effort) = closed_form(&leg, amplitude, t, 200);
    let w = 2.0 * PI / t;
    // tau = (A / H11(W)) cos(W t) makes theta1 = A cos(W t): J = (T/2) (A / H11(W))^2.
    let harmonic = 0.5 * t * (amplitude / leg.h11(w)).powi(2);
    let excess = harmonic / effort - 1.0;
    assert!((excess - 0.17).abs() < 0.005, "excess {excess}");
    assert!((s / leg.h11(w).powi(2) - 1.0 - excess).abs() < 1e-12);
    let sol = solve_swing(
        &leg,
        &target(&leg, amplitude, 110.0),
        &ControlOptions::default(),
    )
    .expect("posed");
    assert!(sol.effort_n2m2s < harmonic / 1.16);
}

#[test]
fn at_the_slow_mode_cadence_the_linear_leg_swings_for_free() {
    let leg = LinearLeg::bulgarian();
    let slow = &normal_modes(&leg.linearisation()).unwrap()[0];
    // A stride is one period of the slow mode: two steps per 2 pi / omega.
    let cadence = 2.0 * 60.0 / slow.period;
    let amplitude = 10f64.to_radians();
    let free = solve_swing(
        &leg,
        &target(&leg, amplitude, cadence),
        &ControlOptions::default(),
    )
    .unwrap();
    let driven = solve_swing(
        &leg,
        &target(&leg, amplitude, 110.0),
        &ControlOptions::default(),
    )
    .unwrap();
    assert_eq!(free.status, ControlStatus::Optimal);
    assert!(
        free.effort_n2m2s < 1e-9 * driven.effort_n2m2s,
        "{} vs {}",
        free.effort_n2m2s,
        driven.effort_n2m2s
    );
}

#[test]
fn the_found_torque_re_simulated_reproduces_the_motion() {
    let leg = LinearLeg::bulgarian();
    let amplitude = 5f64.to_radians();
    let tgt = target(&leg, amplitude, 110.0);
    let coarse = solve_swing(&leg, &tgt, &ControlOptions::default()).unwrap();
    let fine = solve_swing(
        &leg,
        &tgt,
        &ControlOptions {
            nodes: 2 * ControlOptions::default().nodes,
            ..ControlOptions::default()
        },
    )
    .unwrap();
    eprintln!("defects {} {}", coarse.defect_rad, fine.defect_rad);
    // The motion the torque really makes differs from the collocated one by the
    // discretisation error only: small against A, and falling as h^4 (Hermite-Simpson's
    // order) when the mesh is halved.
    assert!(
        coarse.defect_rad < 2e-4 * amplitude,
        "{}",
        coarse.defect_rad
    );
    let ratio = coarse.defect_rad / fine.defect_rad;
    assert!(ratio > 10.0 && ratio < 25.0, "ratio {ratio}");
}

#[test]
fn the_knee_can_be_actuated_and_then_costs_less() {
    let leg = LinearLeg::bulgarian();
    let tgt = target(&leg, 5f64.to_radians(), 110.0);
    let hip = solve_swing(&leg, &tgt, &ControlOptions::default()).unwrap();
    let both = solve_swing(
        &leg,
        &tgt,
        &ControlOptions {
            actuation: Actuation::HipKnee,
            ..ControlOptions::default()
        },
    )
    .unwrap();
    assert_eq!(both.status, ControlStatus::Optimal);
    assert_eq!(both.joints.len(), 2);
    assert!(both.effort_n2m2s <= hip.effort_n2m2s * (1.0 + 1e-9));
    let sum: f64 = both.joints.iter().map(|j| j.effort_n2m2s).sum();
    assert!(rel(sum, both.effort_n2m2s) < 1e-12);
}

#[test]
fn a_knee_held_flexed_by_a_passive_knee_is_infeasible() {
    // Hip only on the linear leg: a periodic stride has zero mean acceleration, so the
    // unactuated knee row K0_21 mean(theta1) + K0_22 mean(theta2) = 0 holds, and with
    // K0 diagonal mean(theta2) = 0: the flexion theta1 - theta2 averages mean(theta1)
    // <= A = 5 deg, and cannot stay within [30 deg, 40 deg].
    let leg = LinearLeg::bulgarian();
    assert!(leg.k0[(1, 0)].abs() < 1e-12 * leg.k0[(1, 1)]);
    let options = ControlOptions {
        knee: KneeRange {
            lower_rad: 30f64.to_radians(),
            upper_rad: 40f64.to_radians(),
        },
        ..ControlOptions::default()
    };
    let sol = solve_swing(&leg, &target(&leg, 5f64.to_radians(), 110.0), &options).unwrap();
    match &sol.status {
        ControlStatus::Infeasible { constraint } => {
            assert!(
                constraint.contains("knee flexion within [30.0 deg, 40.0 deg]"),
                "{constraint}"
            )
        }
        other => panic!("expected infeasible, got {other:?}"),
    }
}

#[test]
fn bad_inputs_are_typed_errors_naming_the_field() {
    let leg = LinearLeg::bulgarian();
    let ok = target(&leg, 5f64.to_radians(), 110.0);
    let options = ControlOptions::default();
    let zero = ControlTarget {
        cadence_steps_per_min: 0.0,
        ..ok
    };
    let e = solve_swing(&leg, &zero, &options).unwrap_err();
    assert!(matches!(e, ControlError::Cadence { .. }));
    assert!(e.to_string().contains("cadence") && e.to_string().contains("above 0"));
    let long = ControlTarget {
        step_length_m: 1.01 * leg.leg_length(),
        ..ok
    };
    let e = solve_swing(&leg, &long, &options).unwrap_err();
    assert!(matches!(e, ControlError::StepTooLong { .. }), "{e}");
    assert!(e.to_string().contains("step length"));
    for (lower, upper) in [(0.5, 0.2), (0.3, 0.3)] {
        let knee = ControlOptions {
            knee: KneeRange {
                lower_rad: lower,
                upper_rad: upper,
            },
            ..ControlOptions::default()
        };
        let e = solve_swing(&leg, &ok, &knee).unwrap_err();
        assert!(matches!(e, ControlError::KneeRange { .. }), "{e}");
        assert!(e.to_string().contains("knee flexion range"));
    }
    let odd = ControlOptions {
        nodes: 41,
        ..ControlOptions::default()
    };
    assert!(matches!(
        solve_swing(&leg, &ok, &odd),
        Err(ControlError::Nodes { value: 41 })
    ));
}
