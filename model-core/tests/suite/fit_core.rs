//! The numerical core of the fit (model_core::gait::sensitivity, model_core::numeric::trust_region) against independent truths: finite
//! differences of the flow and of the gait numbers, closed-form QP solutions, the
//! Rosenbrock function's known minimum, and Clarabel's infeasibility certificate.

use model_core::data::population::{InertiaConvention, PopulationTable};
use model_core::gait::sensitivity::{
    gait_sensitivities, GaitDefinitions, GaitSensitivities, SensitivitySettings,
};
use model_core::gait::{HalfPeriodDefinition, StepDefinition};
use model_core::integrate::variational::Variational;
use model_core::integrate::{Method, Options};
use model_core::model::leg::PaperLeg;
use model_core::numeric::qp::{
    gauss_newton_step, project, Constraints, QpError, Side, TrustRegion,
};
use model_core::numeric::trust_region::{
    residuals_fn, solve, Stall, StopReason, TrustRegionError, TrustRegionOptions,
};
use nalgebra::{DMatrix, DVector};

use crate::differences_support;
use differences_support::{assert_close, inf_norm, richardson};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn leg(population: &str, convention: InertiaConvention) -> PaperLeg {
    let table = PopulationTable::embedded().unwrap();
    let chain = table.get(population).unwrap().chain_parameters(convention);
    PaperLeg::from_chain(&chain).unwrap()
}

fn bulgarian() -> PaperLeg {
    leg("bulgarian", InertiaConvention::Paper)
}

/// A small deterministic generator (64-bit LCG, top bits), so the states are arbitrary
/// but the test is reproducible.
struct Lcg(u64);
impl Lcg {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// An initial state inside the default bounds of the issue (Table 2 of the paper):
/// theta1 in -20..30 deg, knee flexion theta1 - theta2 in 0..70 deg, |omega| <= 5 rad/s
/// (kept to +-3 rad/s so that the swings stay those of a leg, not a whirling chain).
fn random_state(rng: &mut Lcg) -> [f64; 4] {
    let th1 = rng.uniform(-20.0, 30.0) * DEG;
    let knee = rng.uniform(0.0, 70.0) * DEG;
    [
        th1,
        th1 - knee,
        rng.uniform(-3.0, 3.0),
        rng.uniform(-3.0, 3.0),
    ]
}

const TIGHT: Method = Method::Dop853 {
    rtol: 1e-13,
    atol: 1e-13,
};

fn tight_settings() -> SensitivitySettings {
    SensitivitySettings {
        method: TIGHT,
        ..SensitivitySettings::default()
    }
}

/// The step of the Richardson-extrapolated differences (`differences_support::richardson`).
///
/// Why not a plain central difference with h = 1e-6: the adaptive integrator's error
/// (~1e-13 at these tolerances) is not a smooth function of x0 (the step sequence
/// changes), so it enters the quotient as noise of 1e-13 / h = 1e-7, too close to the
/// 1e-6 asked for. Extrapolated with h = 2.5e-4 (rad or rad/s) the noise is ~4e-10 and
/// the truncation error, measured, below 1e-9 even for runs with fast-mode wiggles near
/// a change of the merging (where the h = 1e-3 quotient is still 3e-7 off and visibly
/// converging at O(h^4) to the analytic value).
const FD_STEP: f64 = 2.5e-4;

// ---------------------------------------------------------------------------------------
// Variational equations

/// S(t) = d x(t) / d x0 from the variational equations against finite differences of
/// the flow itself, at several arbitrary states and over more than one swing.
#[test]
fn variational_sensitivity_matches_flow_differences() {
    let model = bulgarian();
    let sys = Variational::new(&model);
    let options = Options::default();
    let mut rng = Lcg(11);
    for _ in 0..4 {
        let x0 = random_state(&mut rng);
        let t_end = 1.7;
        let flow = sys.flow(&x0, t_end, TIGHT, &options, ()).unwrap();
        assert_eq!(flow.t, t_end);
        let plain = |x: &[f64]| {
            model_core::integrate::integrate(
                &model_core::FirstOrder(&model),
                TIGHT,
                0.0,
                x,
                t_end,
                &options,
                (),
            )
            .unwrap()
            .x
        };
        // The augmented run's state is the plain run's (S in the error norm only makes
        // the steps smaller).
        assert_close("x(t)", &flow.x, &plain(&x0), 1e-10, 1e-11);
        let scale = inf_norm(&flow.sensitivity);
        for j in 0..4 {
            let fd = richardson(plain, &x0, j, 1e-3);
            let col: Vec<f64> = (0..4).map(|i| flow.sensitivity[i * 4 + j]).collect();
            assert_close(
                &format!("S[:, {j}] at {x0:?}"),
                &col,
                &fd,
                1e-6,
                1e-9 * scale,
            );
        }
    }
}

/// The layout: at t = 0 the augmented state is (x0, I), row-major
/// (S[i * n + j] = dx_i / dx0_j), and after a short time h, S ~ I + h J.
#[test]
fn variational_layout() {
    let model = bulgarian();
    let sys = Variational::new(&model);
    let x0 = [0.1, -0.2, 0.3, -0.4];
    let y0 = sys.initial_state(&x0);
    assert_eq!(y0.len(), 20);
    let (x, s) = sys.split(&y0);
    assert_eq!(x, &x0);
    for i in 0..4 {
        for j in 0..4 {
            assert_eq!(s[i * 4 + j], if i == j { 1.0 } else { 0.0 });
        }
    }
    // After a short time h, S ~ I + h J: d theta1 / d omega1_0 ~ h.
    let h = 1e-4;
    let flow = sys.flow(&x0, h, TIGHT, &Options::default(), ()).unwrap();
    assert!(
        (flow.sensitivity[2] - h).abs() < 1e-7,
        "{}",
        flow.sensitivity[2]
    );
    assert!((flow.sensitivity[0] - 1.0).abs() < 1e-6);
}

// ---------------------------------------------------------------------------------------
// Event-time sensitivities and gait-number gradients

/// The time of the first turning point and of the first zero crossing, and the state
/// there, against finite differences.
#[test]
fn event_time_sensitivities_match_central_differences() {
    let model = bulgarian();
    let defs = GaitDefinitions::default();
    let mut rng = Lcg(23);
    for _ in 0..4 {
        let x0 = random_state(&mut rng);
        let g = gait_sensitivities(&model, &x0, 2, &defs, &tight_settings()).unwrap();
        let tp = &g.turning_points[0];
        let zc = &g.zero_crossings[0];
        // At a turning point omega1 = 0; at a zero crossing theta1 = 0.
        assert!(
            tp.x[2].abs() < 1e-12,
            "omega1 at the turning point: {}",
            tp.x[2]
        );
        assert!(
            zc.x[0].abs() < 1e-12,
            "theta1 at the zero crossing: {}",
            zc.x[0]
        );
        let events = |x: &[f64]| {
            let g = gait_sensitivities(&model, x, 2, &defs, &tight_settings()).unwrap();
            let (tp, zc) = (&g.turning_points[0], &g.zero_crossings[0]);
            let mut v = vec![tp.t, zc.t];
            v.extend(&tp.x);
            v.extend(&zc.x);
            v
        };
        for j in 0..4 {
            let fd = richardson(events, &x0, j, FD_STEP);
            let mut an = vec![tp.time_gradient[j], zc.time_gradient[j]];
            an.extend((0..4).map(|i| tp.state_gradient[i * 4 + j]));
            an.extend((0..4).map(|i| zc.state_gradient[i * 4 + j]));
            let scale = inf_norm(&an);
            assert_close(
                &format!("events d/dx0_{j} at {x0:?}"),
                &an,
                &fd,
                1e-6,
                1e-9 * scale,
            );
        }
    }
}

/// The five gait numbers of the first N swings, under three definition pairs, from
/// eight arbitrary initial states inside the default bounds, for two populations and
/// both inertia conventions: gradient vs central differences to 1e-6 relative (entries
/// below 1e-9 of the gradient's largest are compared absolutely at that level).
#[test]
fn gait_gradients_match_central_differences() {
    let models = [bulgarian(), leg("russian", InertiaConvention::Rigid)];
    let settings = tight_settings();
    let definitions = [
        GaitDefinitions::default(),
        GaitDefinitions {
            half_period: HalfPeriodDefinition::ZeroCrossings,
            step: StepDefinition::Chord,
        },
        GaitDefinitions {
            half_period: HalfPeriodDefinition::Swings,
            step: StepDefinition::Ankle,
        },
    ];
    let numbers = |g: &GaitSensitivities| {
        [
            &g.half_period_s,
            &g.cadence_steps_per_s,
            &g.theta1_max_rad,
            &g.step_length_m,
            &g.speed_m_s,
        ]
        .map(|w| (w.value, w.gradient.clone()))
    };
    let mut rng = Lcg(2024);
    let mut merged_cases = 0;
    let mut worst = 0.0f64;
    for case in 0..8 {
        let model = &models[case / 4];
        let x0 = random_state(&mut rng);
        let swings = if case % 2 == 0 { 2 } else { 4 };
        for defs in &definitions {
            let g = gait_sensitivities(model, &x0, swings, defs, &settings).unwrap();
            assert_eq!(g.report.swings, swings);
            if g.turning_points.len() > g.report.turning_points_s.len() {
                merged_cases += 1;
            }
            let base = numbers(&g);
            let f = |x: &[f64]| {
                let g = gait_sensitivities(model, x, swings, defs, &settings).unwrap();
                numbers(&g).iter().map(|(v, _)| *v).collect::<Vec<_>>()
            };
            let fds: Vec<Vec<f64>> = (0..4).map(|j| richardson(f, &x0, j, FD_STEP)).collect();
            for (q, name) in ["T1/2", "cadence", "theta1max", "step", "speed"]
                .iter()
                .enumerate()
            {
                let an = &base[q].1;
                let fd: Vec<f64> = (0..4).map(|j| fds[j][q]).collect();
                let scale = inf_norm(an);
                worst = worst.max(assert_close(
                    &format!("d {name} / d x0 ({defs:?}, N = {swings}, x0 = {x0:?})"),
                    an,
                    &fd,
                    1e-6,
                    1e-9 * scale,
                ));
            }
        }
    }
    println!("gait-number gradients vs finite differences: worst relative error {worst:.1e}");
    // Some of these runs have fast-mode wiggles (same-side turning points merged), so
    // the merging rule is exercised, not only clean swings.
    assert!(merged_cases > 0, "no case exercised the merging rule");
}

/// The gait numbers of the variational run are those of an ordinary simulation fed to
/// gait::gait_numbers (the `limb gait` path), and the default tolerance (1e-10) gives
/// gradients that agree with the tight ones to 1e-6.
#[test]
fn gait_numbers_agree_with_a_plain_simulation() {
    use model_core::gait::{gait_numbers, GaitEvents, GaitOptions, TurningPoint};
    use model_core::integrate::{integrate, Event, EventDetector};
    let model = bulgarian();
    let mut rng = Lcg(5);
    for _ in 0..4 {
        let x0 = random_state(&mut rng);
        let g = gait_sensitivities(
            &model,
            &x0,
            4,
            &GaitDefinitions::default(),
            &tight_settings(),
        )
        .unwrap();
        let mut det = EventDetector::new(vec![Event::zero_of(2), Event::zero_of(0)]);
        integrate(
            &model_core::FirstOrder(&model),
            TIGHT,
            0.0,
            &x0,
            g.t_end + 0.5,
            &Options::default(),
            &mut det,
        )
        .unwrap();
        let events = GaitEvents {
            turning_points: det
                .hits_of(0)
                .map(|h| TurningPoint {
                    t: h.t,
                    theta1: h.x[0],
                    theta2: Some(h.x[1]),
                })
                .collect(),
            zero_crossings: det.hits_of(1).map(|h| h.t).collect(),
        };
        let opts = GaitOptions {
            max_swings: Some(4),
            ..GaitOptions::default()
        };
        let mut l = [0.0; 2];
        model_core::Dynamics::segment_lengths(&model, &mut l);
        let plain = gait_numbers(&events, l[0], l[1], &opts).unwrap();
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        assert!(rel(g.half_period_s.value, plain.half_period_s) < 1e-10);
        assert!(rel(g.theta1_max_rad.value, plain.theta1_max_rad) < 1e-10);
        assert!(rel(g.step_length_m.value, plain.step_length_m) < 1e-10);

        let d = gait_sensitivities(
            &model,
            &x0,
            4,
            &GaitDefinitions::default(),
            &SensitivitySettings::default(),
        )
        .unwrap();
        for (a, b) in [
            (&d.half_period_s, &g.half_period_s),
            (&d.step_length_m, &g.step_length_m),
        ] {
            let scale = inf_norm(&b.gradient);
            assert_close(
                "default-tolerance gradient",
                &a.gradient,
                &b.gradient,
                1e-6,
                1e-9 * scale,
            );
        }
    }
}

#[test]
fn gait_sensitivities_report_bad_requests() {
    let model = bulgarian();
    let defs = GaitDefinitions::default();
    let s = SensitivitySettings::default();
    assert!(matches!(
        gait_sensitivities(&model, &[0.1, 0.0, 0.0], 2, &defs, &s),
        Err(
            model_core::gait::sensitivity::SensitivityError::DimensionMismatch {
                expected: 4,
                found: 3
            }
        )
    ));
    assert!(matches!(
        gait_sensitivities(&model, &[0.1, 0.0, 0.0, 0.0], 0, &defs, &s),
        Err(model_core::gait::sensitivity::SensitivityError::InvalidRequest(_))
    ));
    // Hanging at rest: no swing at all within t_max.
    let short = SensitivitySettings {
        t_max: 2.0,
        ..SensitivitySettings::default()
    };
    assert!(matches!(
        gait_sensitivities(&model, &[0.0; 4], 2, &defs, &short),
        Err(
            model_core::gait::sensitivity::SensitivityError::TooFewSwings {
                swings_found: 0,
                ..
            }
        )
    ));
}

// ---------------------------------------------------------------------------------------
// The QP step

/// r(x) = J x - b with J = [[2, 1], [1, 3], [1, -1]]: the constrained least-squares
/// minimiser with x1 <= 0.2 active has the closed form x1 = 0.2, x2 = the 1-D least
/// squares of the rest; the multiplier of the bound is -dF/dx1 there. With a trust
/// region large enough not to bind, one QP step from any feasible x lands on it.
#[test]
fn qp_step_matches_the_closed_form_with_an_active_bound() {
    let j = DMatrix::from_row_slice(3, 2, &[2.0, 1.0, 1.0, 3.0, 1.0, -1.0]);
    let b = DVector::from_column_slice(&[1.0, 2.0, 0.5]);
    // Unconstrained minimiser, to make sure the bound really cuts it off.
    let jt = j.transpose();
    let free_min = (&jt * &j).lu().solve(&(&jt * &b)).unwrap();
    assert!(free_min[0] > 0.2, "{free_min}");
    let u = 0.2;
    let c0 = j.column(0).clone_owned();
    let c1 = j.column(1).clone_owned();
    let rest = &b - &c0 * u;
    let x2 = c1.dot(&rest) / c1.dot(&c1);
    let xs = DVector::from_column_slice(&[u, x2]);
    let grad: DVector<f64> = &jt * (&j * &xs - &b);
    assert!(grad[1].abs() < 1e-14);
    let lambda = -grad[0];
    assert!(lambda > 0.0);

    let constraints = Constraints::boxed(vec![-1.0, -1.0], vec![u, 1.0]);
    let x = [-0.3, 0.4];
    let xv = DVector::from_column_slice(&x);
    let r = &j * &xv - &b;
    let trust = TrustRegion {
        radius: 10.0,
        scale: &[1.0, 1.0],
    };
    let step = gauss_newton_step(&x, &r, &j, &constraints, &[true, true], &trust).unwrap();
    let end = [x[0] + step.step[0], x[1] + step.step[1]];
    assert!((end[0] - u).abs() < 1e-9, "{end:?}");
    assert!((end[1] - x2).abs() < 1e-8, "{end:?} vs {x2}");
    assert!(end[0] <= u, "the bound holds exactly");
    // Predicted reduction: F(x) - F(x*) for a linear model, exactly.
    let f = |v: &DVector<f64>| 0.5 * (&j * v - &b).norm_squared();
    let pred = f(&xv) - f(&xs);
    assert!((step.predicted_reduction - pred).abs() < 1e-8 * pred);
    assert!(!step.at_trust_boundary);
    assert_eq!(step.active.bounds.len(), 1, "{:?}", step.active);
    let ab = &step.active.bounds[0];
    assert_eq!((ab.index, ab.side, ab.value), (0, Side::Upper, u));
    assert!(
        (ab.multiplier - lambda).abs() < 1e-6 * lambda,
        "{} vs {lambda}",
        ab.multiplier
    );
    assert!(step.active.rows.is_empty());
}

/// The same residuals with the trust region binding: with J = I and r = -(3, 1), the
/// step is the target clipped to the box ||D d||_inf <= Delta, per component.
#[test]
fn qp_step_is_clipped_by_the_trust_region_and_mask() {
    let j = DMatrix::identity(3, 3);
    let r = DVector::from_column_slice(&[-3.0, -1.0, 2.0]);
    let constraints = Constraints::unbounded(3);
    let scale = [1.0, 4.0, 1.0];
    let trust = TrustRegion {
        radius: 0.5,
        scale: &scale,
    };
    let step = gauss_newton_step(
        &[0.0; 3],
        &r,
        &j,
        &constraints,
        &[true, true, false],
        &trust,
    )
    .unwrap();
    // d = argmin 0.5 |d - (3, 1, .)|^2 with |d1| <= 0.5, |4 d2| <= 0.5, d3 fixed at 0.
    assert!((step.step[0] - 0.5).abs() < 1e-9, "{:?}", step.step);
    assert!((step.step[1] - 0.125).abs() < 1e-9, "{:?}", step.step);
    assert_eq!(step.step[2], 0.0);
    assert!(step.at_trust_boundary);
    assert!((step.scaled_norm - 0.5).abs() < 1e-9);
    assert!(step.active.is_empty(), "trust-region faces are not bounds");
}

/// A linear row (a "knee" theta1 - theta2 <= 0.3) that cuts off the unconstrained
/// minimiser: the step ends on the row, reported by name, at the closed form (the
/// projection of the target onto the half-plane, for J = I).
#[test]
fn qp_step_stops_on_a_linear_row() {
    let j = DMatrix::identity(2, 2);
    let target = [1.0, 0.0];
    let r = DVector::from_column_slice(&[-target[0], -target[1]]);
    let constraints = Constraints::unbounded(2).with_row("knee flexion", vec![1.0, -1.0], 0.0, 0.3);
    let trust = TrustRegion {
        radius: 10.0,
        scale: &[1.0, 1.0],
    };
    let step = gauss_newton_step(&[0.0, 0.0], &r, &j, &constraints, &[true, true], &trust).unwrap();
    // Projection of (1, 0) onto x1 - x2 = 0.3: (1, 0) - 0.35 (1, -1) = (0.65, 0.35).
    assert!((step.step[0] - 0.65).abs() < 1e-8, "{:?}", step.step);
    assert!((step.step[1] - 0.35).abs() < 1e-8, "{:?}", step.step);
    assert!(step.step[0] - step.step[1] <= 0.3, "the row holds strictly");
    assert_eq!(step.active.rows.len(), 1);
    let row = &step.active.rows[0];
    assert_eq!(
        (row.index, row.name.as_str(), row.side),
        (0, "knee flexion", Side::Upper)
    );
    // Multiplier: -dF/d(row) = 0.35 (the residual left along the row's normal / |a|^2).
    assert!((row.multiplier - 0.35).abs() < 1e-6, "{}", row.multiplier);
}

/// Clarabel's infeasibility certificate comes back as the typed error, from the QP step
/// and from the fit (which projects the start first).
#[test]
fn infeasible_constraints_are_a_typed_error() {
    let constraints = Constraints::boxed(vec![0.0, 0.0], vec![1.0, 1.0]).with_row(
        "too much",
        vec![1.0, 1.0],
        3.0,
        f64::INFINITY,
    );
    let j = DMatrix::identity(2, 2);
    let r = DVector::from_column_slice(&[1.0, 1.0]);
    let trust = TrustRegion {
        radius: 1.0,
        scale: &[1.0, 1.0],
    };
    let err =
        gauss_newton_step(&[0.5, 0.5], &r, &j, &constraints, &[true, true], &trust).unwrap_err();
    assert!(matches!(err, QpError::Infeasible { .. }), "{err:?}");
    assert!(matches!(
        project(&[0.5, 0.5], &constraints, &[true, true], &[1.0, 1.0]),
        Err(QpError::Infeasible { .. })
    ));
    let mut calls = 0;
    let mut res = residuals_fn(|x: &[f64]| {
        calls += 1;
        Ok::<_, ()>((DVector::from_column_slice(x), DMatrix::identity(2, 2)))
    });
    let out = solve(
        &mut res,
        &[0.5, 0.5],
        &constraints,
        &[true, true],
        &TrustRegionOptions::default(),
    );
    match out {
        Err(TrustRegionError::Qp {
            iteration: 0,
            error: QpError::Infeasible { .. },
        }) => {}
        other => panic!("expected the infeasible QP, got {other:?}"),
    }
    assert_eq!(calls, 0, "no evaluation before a feasible start exists");
}

#[test]
fn bad_qp_input_is_reported() {
    let j = DMatrix::identity(2, 2);
    let r = DVector::from_column_slice(&[1.0, 1.0]);
    let trust = TrustRegion {
        radius: 1.0,
        scale: &[1.0, 1.0],
    };
    let inverted = Constraints::boxed(vec![1.0, 0.0], vec![0.0, 1.0]);
    assert!(matches!(
        gauss_newton_step(&[0.5, 0.5], &r, &j, &inverted, &[true, true], &trust),
        Err(QpError::InvalidInput(_))
    ));
    let ok = Constraints::boxed(vec![0.0, 0.0], vec![1.0, 1.0]);
    let nan = DVector::from_column_slice(&[f64::NAN, 1.0]);
    assert!(matches!(
        gauss_newton_step(&[0.5, 0.5], &nan, &j, &ok, &[true, true], &trust),
        Err(QpError::InvalidInput(_))
    ));
    assert!(matches!(
        gauss_newton_step(&[1.5, 0.5], &r, &j, &ok, &[true, true], &trust),
        Err(QpError::InvalidInput(_))
    ));
}

// ---------------------------------------------------------------------------------------
// The trust-region loop

fn rosenbrock(x: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>), ()> {
    let r = DVector::from_column_slice(&[10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]]);
    let j = DMatrix::from_row_slice(2, 2, &[-20.0 * x[0], 10.0, -1.0, 0.0]);
    Ok((r, j))
}

#[test]
fn rosenbrock_converges_to_its_minimum() {
    let mut res = residuals_fn(rosenbrock);
    let options = TrustRegionOptions {
        tolerance: 1e-12,
        ..TrustRegionOptions::default()
    };
    let sol = solve(
        &mut res,
        &[-1.2, 1.0],
        &Constraints::unbounded(2),
        &[true, true],
        &options,
    )
    .unwrap();
    assert_eq!(sol.termination, StopReason::Converged);
    assert!(
        (sol.x[0] - 1.0).abs() < 1e-10 && (sol.x[1] - 1.0).abs() < 1e-10,
        "{:?}",
        sol.x
    );
    assert!(sol.residuals.iter().all(|r| r.abs() <= 1e-12));
    assert!(sol.iterations < 50 && sol.evaluations == sol.iterations + 1);
    assert!(sol.active.is_none());
    assert!(!sol.start_projected);
}

/// With x1 <= 0.5 the minimum of 0.5 |r|^2 on the feasible set is (0.5, 0.25), where
/// r = (0, 0.5): the fit stalls there (no predicted reduction) and names the bound.
#[test]
fn bounded_rosenbrock_stops_at_the_bound_and_reports_it() {
    let mut res = residuals_fn(rosenbrock);
    let constraints = Constraints::boxed(vec![-2.0, -2.0], vec![0.5, 2.0]);
    let sol = solve(
        &mut res,
        &[-1.2, 1.0],
        &constraints,
        &[true, true],
        &TrustRegionOptions::default(),
    )
    .unwrap();
    assert!(
        matches!(
            sol.termination,
            StopReason::Stalled(Stall::NoPredictedReduction)
        ),
        "{:?}",
        sol.termination
    );
    assert!(
        (sol.x[0] - 0.5).abs() < 1e-9 && (sol.x[1] - 0.25).abs() < 1e-7,
        "{:?}",
        sol.x
    );
    assert!(sol.x[0] <= 0.5);
    assert!((sol.residuals[1] - 0.5).abs() < 1e-9);
    let active = sol.active.clone().unwrap().unwrap();
    assert_eq!(active.bounds.len(), 1, "{active:?}");
    let b = &active.bounds[0];
    assert_eq!((b.index, b.side, b.value), (0, Side::Upper, 0.5));
    // dF/dx1 at (0.5, 0.25) is -(1 - x1) = -0.5: relaxing the bound lowers the cost at
    // rate 0.5.
    assert!((b.multiplier - 0.5).abs() < 1e-6, "{}", b.multiplier);
    assert!(active.rows.is_empty());
}

/// Fixed unknowns stay at their start values; the iteration limit is reported.
#[test]
fn mask_and_iteration_limit() {
    let mut res = residuals_fn(rosenbrock);
    let sol = solve(
        &mut res,
        &[0.3, 1.0],
        &Constraints::unbounded(2),
        &[false, true],
        &TrustRegionOptions::default(),
    )
    .unwrap();
    assert_eq!(sol.x[0], 0.3);
    // Only x2 moves: the best is x2 = x1^2, leaving r = (0, 0.7).
    assert!((sol.x[1] - 0.09).abs() < 1e-8, "{:?}", sol.x);
    assert!(matches!(sol.termination, StopReason::Stalled(_)));
    assert_eq!(sol.active.unwrap().unwrap().bounds.len(), 0);

    let mut res = residuals_fn(rosenbrock);
    let options = TrustRegionOptions {
        max_iterations: 3,
        ..TrustRegionOptions::default()
    };
    let sol = solve(
        &mut res,
        &[-1.2, 1.0],
        &Constraints::unbounded(2),
        &[true, true],
        &options,
    )
    .unwrap();
    assert_eq!(sol.termination, StopReason::MaxIterations);
    assert_eq!(sol.iterations, 3);

    let mut res = residuals_fn(rosenbrock);
    let bad = solve(
        &mut res,
        &[3.0, 1.0],
        &Constraints::boxed(vec![0.0, 0.0], vec![1.0, 1.0]),
        &[false, true],
        &TrustRegionOptions::default(),
    );
    assert!(matches!(bad, Err(TrustRegionError::InvalidInput(_))));
}

/// A trial point where the residuals cannot be evaluated is a rejected step, not the
/// end of the fit; an error at the start is.
#[test]
fn failed_evaluations_shrink_the_step() {
    // r = x - 1 from x = 0 with the radius doubling from 0.1: the second trial lands at
    // 0.3, inside a hole where the residuals cannot be evaluated.
    let mut res = residuals_fn(|x: &[f64]| {
        if x[0] > 0.25 && x[0] < 0.35 {
            Err("no swings here")
        } else {
            Ok((
                DVector::from_column_slice(&[x[0] - 1.0]),
                DMatrix::from_element(1, 1, 1.0),
            ))
        }
    });
    let sol = solve(
        &mut res,
        &[0.0],
        &Constraints::unbounded(1),
        &[true],
        &TrustRegionOptions::default(),
    )
    .unwrap();
    assert_eq!(sol.termination, StopReason::Converged);
    assert!((sol.x[0] - 1.0).abs() <= 1e-6);
    assert!(sol.failed_evaluations >= 1, "{sol:?}");
    assert_eq!(sol.last_failure, Some("no swings here"));
    assert!(sol.rejected_steps >= sol.failed_evaluations);
    assert!(sol.history.iter().any(|it| it.ratio == f64::NEG_INFINITY));

    let mut res = residuals_fn(|_: &[f64]| Err::<(DVector<f64>, DMatrix<f64>), _>("broken"));
    let out = solve(
        &mut res,
        &[0.0, 0.0],
        &Constraints::unbounded(2),
        &[true, true],
        &TrustRegionOptions::default(),
    );
    assert!(matches!(out, Err(TrustRegionError::Residual("broken"))));
}

/// A start that violates a row is projected onto the feasible set before the first
/// evaluation (the knee: theta1 - theta2 >= 0).
#[test]
fn infeasible_start_is_projected() {
    let constraints = Constraints::boxed(vec![-1.0, -1.0], vec![1.0, 1.0]).with_row(
        "knee flexion",
        vec![1.0, -1.0],
        0.0,
        1.2,
    );
    let y = project(&[0.0, 0.4], &constraints, &[true, true], &[1.0, 1.0]).unwrap();
    assert!(y[0] - y[1] >= 0.0, "{y:?}");
    assert!(
        (y[0] - 0.2).abs() < 1e-7 && (y[1] - 0.2).abs() < 1e-7,
        "{y:?}"
    );
    // Fixed theta1: only theta2 moves.
    let y = project(&[0.0, 0.4], &constraints, &[false, true], &[1.0, 1.0]).unwrap();
    assert_eq!(y[0], 0.0);
    assert!(y[1] <= 0.0 && y[1] > -1e-6, "{y:?}");
}

// ---------------------------------------------------------------------------------------
// The pieces together on the leg (the CLI's fit is built on these; here only to see
// that the core converges and what it costs)

/// Relative residuals of step length and cadence against targets, over N swings.
struct GaitTarget<'m> {
    model: &'m PaperLeg,
    swings: usize,
    step_m: f64,
    cadence_per_s: f64,
    settings: SensitivitySettings,
}

impl model_core::numeric::trust_region::Residuals for GaitTarget<'_> {
    type Error = model_core::gait::sensitivity::SensitivityError;
    fn evaluate(&mut self, x: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>), Self::Error> {
        let g = gait_sensitivities(
            self.model,
            x,
            self.swings,
            &GaitDefinitions::default(),
            &self.settings,
        )?;
        let r = DVector::from_column_slice(&[
            g.step_length_m.value / self.step_m - 1.0,
            g.cadence_steps_per_s.value / self.cadence_per_s - 1.0,
        ]);
        let mut j = DMatrix::zeros(2, 4);
        for c in 0..4 {
            j[(0, c)] = g.step_length_m.gradient[c] / self.step_m;
            j[(1, c)] = g.cadence_steps_per_s.gradient[c] / self.cadence_per_s;
        }
        Ok((r, j))
    }
}

/// The default bounds of the issue (Table 2): theta1 -20..30 deg, knee flexion 0..70
/// deg (so theta2 within -90..30 deg), omegas within +-5 rad/s.
fn table2_constraints() -> Constraints {
    Constraints::boxed(
        vec![-20.0 * DEG, -90.0 * DEG, -5.0, -5.0],
        vec![30.0 * DEG, 30.0 * DEG, 5.0, 5.0],
    )
    .with_row("knee flexion", vec![1.0, -1.0, 0.0, 0.0], 0.0, 70.0 * DEG)
}

#[test]
fn leg_fit_reaches_a_simulated_gait_and_reports_an_unreachable_one() {
    let model = bulgarian();
    let constraints = table2_constraints();
    let mut rng = Lcg(99);
    let options = TrustRegionOptions::default();
    for _ in 0..3 {
        let truth = random_state(&mut rng);
        let g = gait_sensitivities(
            &model,
            &truth,
            4,
            &GaitDefinitions::default(),
            &SensitivitySettings::default(),
        )
        .unwrap();
        let mut target = GaitTarget {
            model: &model,
            swings: 4,
            step_m: g.step_length_m.value,
            cadence_per_s: g.cadence_steps_per_s.value,
            settings: SensitivitySettings::default(),
        };
        // From a fixed start the core may end in a local minimum or against a jump of the
        // gait numbers (where a fast-mode wiggle changes the merged swings; multi-start
        // is the CLI's job): print what it does, and demand convergence from a start
        // nearby (1.5 deg, 2 deg, 0.1 rad/s off).
        let far = solve(
            &mut target,
            &[5.0 * DEG, 0.0, 0.0, 0.0],
            &constraints,
            &[true; 4],
            &options,
        )
        .unwrap();
        println!(
            "from (5 deg, 0, 0, 0): {:?} after {} iterations, {} integrations, {:.1} ms, r = {:?}",
            far.termination,
            far.iterations,
            far.evaluations,
            far.elapsed_ms,
            far.residuals.as_slice()
        );
        let start = [
            truth[0] + 1.5 * DEG,
            truth[1] - 2.0 * DEG,
            truth[2] + 0.1,
            truth[3] - 0.1,
        ];
        let sol = solve(&mut target, &start, &constraints, &[true; 4], &options).unwrap();
        println!(
            "target step {:.4} m, cadence {:.2}/min: {:?} after {} iterations, {} integrations, {:.1} ms; x = {:?}",
            target.step_m,
            60.0 * target.cadence_per_s,
            sol.termination,
            sol.iterations,
            sol.evaluations,
            sol.elapsed_ms,
            sol.x
        );
        assert_eq!(sol.termination, StopReason::Converged, "{sol:?}");
        assert!(constraints.violation(&sol.x) == 0.0, "{:?}", sol.x);
        assert!(sol.x[0] - sol.x[1] >= 0.0);
    }

    // 40 steps/min with a 0.3 m step: far slower than any passive swing in the bounds.
    let mut target = GaitTarget {
        model: &model,
        swings: 4,
        step_m: 0.3,
        cadence_per_s: 40.0 / 60.0,
        settings: SensitivitySettings::default(),
    };
    let sol = solve(
        &mut target,
        &[5.0 * DEG, 0.0, 0.0, 0.0],
        &constraints,
        &[true; 4],
        &options,
    )
    .unwrap();
    println!(
        "unreachable: {:?} after {} iterations, {} integrations, {:.1} ms; x = {:?}, r = {:?}, active {:?}",
        sol.termination,
        sol.iterations,
        sol.evaluations,
        sol.elapsed_ms,
        sol.x,
        sol.residuals.as_slice(),
        sol.active
    );
    // Not reached, and said so; the cadence stays far above 40/min. (What stops this
    // single start is not a bound but the gait numbers' own landscape: the cost stops
    // falling against a jump where a fast-mode wiggle changes the merged swings.)
    assert_ne!(sol.termination, StopReason::Converged);
    assert!(sol.residuals[1] > 0.5, "{:?}", sol.residuals);
    assert!(constraints.violation(&sol.x) == 0.0);
    assert!(sol.active.clone().unwrap().is_ok());
}

/// Cost of one gradient evaluation for the Bulgarian leg over 4 swings (printed; the
/// criterion bench of the CLI issue is the reference for speed).
#[test]
fn time_per_gradient_evaluation() {
    let model = bulgarian();
    let x0 = [20.0 * DEG, 5.0 * DEG, -1.0, 0.5];
    let settings = SensitivitySettings::default();
    let defs = GaitDefinitions::default();
    let reps = 50;
    let t = std::time::Instant::now();
    let mut steps = 0;
    for _ in 0..reps {
        let g = gait_sensitivities(&model, &x0, 4, &defs, &settings).unwrap();
        steps = g.stats.accepted_steps + g.stats.rejected_steps;
    }
    let ms = t.elapsed().as_secs_f64() * 1e3 / reps as f64;
    println!("gait_sensitivities, Bulgarian, 4 swings, DOP853 1e-10: {ms:.3} ms per evaluation ({steps} steps)");
}
