//! Issue 12, item 3: the fit's variational equations with the local error controlled
//! on the state only (`Options::error_components`, `SensitivitySettings::error_on_state_only`).
//!
//! The independent truths:
//! - the state of the variational equations does not depend on the sensitivities, so
//!   with the error norm over the state alone the augmented run takes exactly the steps
//!   of a plain run of the state at the same tolerance, and its state is the plain run's
//!   bit for bit;
//! - the sensitivities, no longer in the norm, still agree with finite differences of
//!   the flow map and of the gait numbers to 1e-6 relative (the differences of runs at
//!   rtol = atol = 1e-13, Richardson-extrapolated as in `fit_core.rs`);
//! - the work saved is pinned as counts of steps and right-hand-side evaluations (they
//!   do not depend on timing), with the full norm's counts beside them.
//!
//! The default path (`error_components: None`) is the one every other test pins,
//! among them `step_counts.rs`; here `Some(dim)` is checked to be that path bit for bit.

use model_core::gait::sensitivity::{
    gait_sensitivities, GaitDefinitions, GaitSensitivities, SensitivitySettings,
};
use model_core::integrate::variational::{Variational, DEFAULT_METHOD};
use model_core::integrate::{integrate, IntegrationError, Method, Options, Stats};
use model_core::model::leg::PaperLeg;
use model_core::FirstOrder;

use crate::differences_support;
use differences_support::{assert_close, inf_norm, richardson};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The reference tolerance of the finite differences.
const TIGHT: Method = Method::Dop853 {
    rtol: 1e-13,
    atol: 1e-13,
};

/// Step of the Richardson-extrapolated central differences (rad, rad/s): noise of the
/// 1e-13 runs ~1e-13 / h ~ 4e-10, truncation O(h^4).
const FD_STEP: f64 = 2.5e-4;

/// The states of the checks (rad, rad/s): the start `limb fit --step-length 0.30m
/// --cadence 84/min` converges to (rounded), the Figure 5 caption's state, and a
/// faster swing with the knee flexed.
fn states() -> [[f64; 4]; 3] {
    [
        [0.2015, 0.1278, -0.107, -0.0378],
        [25.0 * DEG, 25.0 * DEG, 0.1, 0.1],
        [10.0 * DEG, -30.0 * DEG, 1.5, -2.0],
    ]
}

fn full_norm() -> SensitivitySettings {
    SensitivitySettings {
        error_on_state_only: false,
        ..SensitivitySettings::default()
    }
}

fn tight() -> SensitivitySettings {
    SensitivitySettings {
        method: TIGHT,
        ..SensitivitySettings::default()
    }
}

fn state_only() -> Options {
    Options {
        error_components: Some(4),
        ..Options::default()
    }
}

/// With the norm over the state, the augmented system's state takes the plain run's
/// steps and ends at its state to the last bit, for both embedded methods; with the
/// full norm it takes more steps.
#[test]
fn state_only_norm_takes_the_plain_runs_steps() {
    let model = PaperLeg::bulgarian();
    let sys = Variational::new(&model);
    let t_end = 3.0;
    let methods = [
        DEFAULT_METHOD,
        Method::Dopri5 {
            rtol: 1e-8,
            atol: 1e-8,
        },
    ];
    for method in methods {
        for x0 in states() {
            let plain = integrate(
                &FirstOrder(&model),
                method,
                0.0,
                &x0,
                t_end,
                &Options::default(),
                (),
            )
            .expect("plain run");
            let ours = sys
                .flow(&x0, t_end, method, &state_only(), ())
                .expect("state-only run");
            let full = sys
                .flow(&x0, t_end, method, &Options::default(), ())
                .expect("full-norm run");
            assert_eq!(ours.x, plain.x, "{method:?} from {x0:?}: state bit for bit");
            assert_eq!(
                (ours.stats.accepted_steps, ours.stats.rejected_steps),
                (plain.stats.accepted_steps, plain.stats.rejected_steps),
                "{method:?} from {x0:?}: the plain run's steps"
            );
            assert_eq!(ours.stats.rhs_evaluations, plain.stats.rhs_evaluations);
            let attempted = |s: &Stats| s.accepted_steps + s.rejected_steps;
            assert!(
                attempted(&full.stats) > attempted(&ours.stats),
                "{method:?} from {x0:?}: full norm {:?}, state only {:?}",
                full.stats,
                ours.stats
            );
        }
    }
}

/// `error_components = Some(dim)` is the default path bit for bit; 0 and more than the
/// dimension are refused, naming the field.
#[test]
fn error_components_of_the_whole_state_is_the_default_and_bad_values_are_refused() {
    let model = PaperLeg::bulgarian();
    let sys = Variational::new(&model);
    let x0 = states()[1];
    let default = sys
        .flow(&x0, 2.0, DEFAULT_METHOD, &Options::default(), ())
        .unwrap();
    let all = Options {
        error_components: Some(20),
        ..Options::default()
    };
    assert_eq!(
        sys.flow(&x0, 2.0, DEFAULT_METHOD, &all, ()).unwrap(),
        default
    );
    for k in [0, 21] {
        let bad = Options {
            error_components: Some(k),
            ..Options::default()
        };
        match sys.flow(&x0, 2.0, DEFAULT_METHOD, &bad, ()) {
            Err(IntegrationError::InvalidOption { field, .. }) => {
                assert_eq!(field, "error_components")
            }
            other => panic!("error_components = {k}: {other:?}"),
        }
    }
}

/// S(t) = d x(t) / d x0 with the state-only norm at the fit's 1e-10 against finite
/// differences of the plain flow at 1e-13: 1e-6 relative (entries below 1e-9 of S's
/// largest compared absolutely at that level), over several swings.
#[test]
fn state_only_sensitivities_match_flow_differences() {
    let model = PaperLeg::bulgarian();
    let sys = Variational::new(&model);
    let t_end = 4.0;
    let mut worst = 0.0f64;
    for x0 in states() {
        let flow = sys
            .flow(&x0, t_end, DEFAULT_METHOD, &state_only(), ())
            .unwrap();
        let plain = |x: &[f64]| {
            integrate(
                &FirstOrder(&model),
                TIGHT,
                0.0,
                x,
                t_end,
                &Options::default(),
                (),
            )
            .unwrap()
            .x
        };
        let scale = inf_norm(&flow.sensitivity);
        for j in 0..4 {
            let fd = richardson(plain, &x0, j, FD_STEP);
            let col: Vec<f64> = (0..4).map(|i| flow.sensitivity[i * 4 + j]).collect();
            worst = worst.max(assert_close(
                &format!("S[:, {j}] at {x0:?}"),
                &col,
                &fd,
                1e-6,
                1e-9 * scale,
            ));
        }
    }
    println!("S(t) with the state-only norm vs finite differences: worst {worst:.1e}");
}

/// The five gait numbers' gradients of the fit's default settings (state-only norm,
/// 1e-10) against finite differences of the gait numbers at 1e-13, 1e-6 relative.
#[test]
fn state_only_gait_gradients_match_central_differences() {
    let model = PaperLeg::bulgarian();
    let defs = GaitDefinitions::default();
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
    let settings = SensitivitySettings::default();
    assert!(settings.error_on_state_only, "the fit's default");
    let mut worst = 0.0f64;
    for x0 in states() {
        let g = gait_sensitivities(&model, &x0, 4, &defs, &settings).unwrap();
        let base = numbers(&g);
        let f = |x: &[f64]| {
            let g = gait_sensitivities(&model, x, 4, &defs, &tight()).unwrap();
            numbers(&g).iter().map(|(v, _)| *v).collect::<Vec<_>>()
        };
        let fds: Vec<Vec<f64>> = (0..4).map(|j| richardson(f, &x0, j, FD_STEP)).collect();
        for (q, name) in ["T1/2", "cadence", "theta1max", "step", "speed"]
            .iter()
            .enumerate()
        {
            let an = &base[q].1;
            let fd: Vec<f64> = (0..4).map(|j| fds[j][q]).collect();
            worst = worst.max(assert_close(
                &format!("d {name} / d x0 at {x0:?}"),
                an,
                &fd,
                1e-6,
                1e-9 * inf_norm(an),
            ));
        }
    }
    println!("gait gradients with the state-only norm vs finite differences: worst {worst:.1e}");
}

/// The work of one of the fit's integrations (four swings of the Bulgarian leg from
/// each state of [`states`]), pinned: (accepted, rejected, rhs evaluations) with the
/// norm over the state and over all 20 components. DOP853 costs 11 evaluations per
/// attempted step, plus the 12th of an accepted step's last stage, the initial step
/// guess's 2 and the dense output's 3 extra stages on every step an event is located
/// in. A change of these numbers is a change of the controller or of the event
/// location, and the commit must say why.
#[test]
fn state_only_norm_saves_steps_of_the_fits_integrations() {
    let model = PaperLeg::bulgarian();
    let defs = GaitDefinitions::default();
    let work = |s: &Stats| (s.accepted_steps, s.rejected_steps, s.rhs_evaluations);
    // (accepted, rejected, rhs evaluations)
    type Work = (u64, u64, u64);
    let pinned: [(Work, Work); 3] = [
        ((156, 28, 2215), (191, 11, 2448)),
        ((135, 25, 1927), (168, 15, 2213)),
        ((114, 20, 1620), (147, 22, 2038)),
    ];
    let (mut ours_total, mut full_total) = (0, 0);
    let mut measured = Vec::new();
    for (x0, (pinned_ours, pinned_full)) in states().into_iter().zip(pinned) {
        let ours = gait_sensitivities(&model, &x0, 4, &defs, &SensitivitySettings::default())
            .unwrap()
            .stats;
        let full = gait_sensitivities(&model, &x0, 4, &defs, &full_norm())
            .unwrap()
            .stats;
        println!(
            "{x0:?}: state only {:?}, full norm {:?}",
            work(&ours),
            work(&full)
        );
        measured.push((x0, (work(&ours), work(&full)), (pinned_ours, pinned_full)));
        ours_total += ours.rhs_evaluations;
        full_total += full.rhs_evaluations;
    }
    for (x0, got, pinned) in measured {
        assert_eq!(got, pinned, "(state only, full norm) from {x0:?}");
    }
    // At least a tenth fewer evaluations over the three (14 % when pinned; the
    // accepted steps are a fifth fewer, but the state alone has more rejections).
    assert!(
        10 * ours_total <= 9 * full_total,
        "{ours_total} vs {full_total}"
    );
}
