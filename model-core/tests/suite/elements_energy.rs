//! Runs with joint elements against independent truths: the energy balance
//! H(t) - H(0) = W_hip + W_knee, a damper's dissipation -c int phi'^2 dt, the equilibria
//! a spring or a constant torque shifts, the small-amplitude decay of a damped sprung
//! pendulum, the work-energy theorem for the locked leg, and the passive limit.

use crate::elements_support;

use elements_support::{bulgarian_chain, simpson, Constant, Joint, Pendulum, Sines, WithJoints};
use model_core::integrate::Method;
use model_core::model::driven::ZeroInputs;
use model_core::model::leg::PaperLeg;
use model_core::simulate::{
    simulate, simulate_driven, KneePolicy, SampledTrajectory, Simulation, SimulationOptions,
};
use model_core::Dynamics;

/// The Bulgarian leg with elements at hip and knee.
fn leg_with(hip: Joint, knee: Joint) -> WithJoints<PaperLeg> {
    WithJoints::new(
        PaperLeg::from_chain(&bulgarian_chain()).unwrap(),
        &[hip, knee],
    )
}

/// max over the samples of |H - H(0) - sum_j W_j| / scale.
fn worst_balance(s: &SampledTrajectory, scale: f64) -> f64 {
    (0..s.len())
        .map(|k| {
            let work: f64 = s.work.iter().map(|w| w[k]).sum();
            (s.energy[k] - s.energy[0] - work).abs() / scale
        })
        .fold(0.0, f64::max)
}

fn samples(run: &Simulation) -> &SampledTrajectory {
    run.samples.as_ref().unwrap()
}

#[test]
fn energy_balance_with_a_torque_a_damper_and_a_spring_together() {
    let leg = leg_with(
        Joint {
            c: 0.3,
            k: 2.0,
            r: 0.1,
        },
        Joint {
            c: 0.05,
            k: 1.0,
            r: -0.2,
        },
    );
    let torque = Sines {
        amplitude: vec![4.0, 0.0],
        offset: vec![0.0, -0.5],
        omega: 5.0,
    };
    let x0 = [25f64.to_radians(), 25f64.to_radians(), 0.0, 0.0];
    let options = SimulationOptions::default().sample_every(0.01);
    let run = simulate_driven(&leg, &torque, &x0, 5.0, &options).unwrap();
    let s = samples(&run);
    assert_eq!(s.joints, ["hip", "knee"]);
    let scale = run.energy.scale_j;
    let worst = worst_balance(s, scale);
    assert!(worst < 1e-8, "balance off by {worst:e} of the scale");
    assert!(run.energy.max_drift < 1e-8, "{:e}", run.energy.max_drift);
    // Not a balance of nothing: the joints move the energy by a good part of the scale.
    let report = run.joints.as_ref().unwrap();
    let h_change = run.energy.final_j - run.energy.initial_j;
    assert!(
        h_change.abs() > 0.05 * scale,
        "H changed by {h_change} J only"
    );
    assert!((report.total_j() - h_change).abs() < 1e-8 * scale);
    assert!(
        report.work_j.iter().all(|w| w.abs() > 1e-3),
        "{:?}",
        report.work_j
    );
    // The last sample's work is the run's.
    let last = s.len() - 1;
    assert_eq!(s.work[0][last], report.work_j[0]);
}

#[test]
fn energy_balance_holds_for_an_implicit_method_too() {
    let leg = leg_with(
        Joint {
            c: 0.3,
            k: 2.0,
            r: 0.1,
        },
        Joint {
            c: 0.05,
            k: 1.0,
            r: -0.2,
        },
    );
    let torque = Constant(vec![3.0, -0.5]);
    let x0 = [0.2, 0.1, 0.0, 0.0];
    let options = SimulationOptions::default()
        .with_method(Method::Gauss3 { step: 1e-3 })
        .sample_every(0.01);
    let run = simulate_driven(&leg, &torque, &x0, 1.0, &options).unwrap();
    let worst = worst_balance(samples(&run), run.energy.scale_j);
    assert!(worst < 1e-8, "{worst:e}");
}

#[test]
fn a_damper_alone_dissipates_c_times_the_integral_of_the_rate_squared() {
    let c = 0.05;
    let leg = leg_with(Joint::default(), Joint { c, k: 0.0, r: 0.0 });
    let x0 = [25f64.to_radians(), 0.0, 0.0, 0.0];
    let dt = 1e-3;
    let options = SimulationOptions::default().sample_every(dt);
    let run = simulate_driven(&leg, &ZeroInputs, &x0, 3.0, &options).unwrap();
    let s = samples(&run);
    assert_eq!(s.len() % 2, 1);
    let rate2: Vec<f64> = (0..s.len())
        .map(|k| (s.omega[1][k] - s.omega[0][k]).powi(2))
        .collect();
    let expected = -c * simpson(&rate2, dt);
    let work = run.joints.as_ref().unwrap().work_of("knee").unwrap();
    assert!(work < 0.0);
    assert!(
        (work - expected).abs() < 1e-8 * expected.abs(),
        "knee work {work} J, -c int phi'^2 = {expected} J"
    );
    // No element at the hip: it does no work at all.
    assert_eq!(run.joints.as_ref().unwrap().work_of("hip"), Some(0.0));
    // And the knee torque is the damper's, -c phi'.
    let k = 1234;
    let phi_rate = s.omega[1][k] - s.omega[0][k];
    assert!((s.torque[1][k] + c * phi_rate).abs() < 1e-15);
}

/// The hanging equilibrium of the Bulgarian leg with springs at hip and knee: the
/// gradient of V + (1/2) k_h (theta1 - r_h)^2 + (1/2) k_k (theta2 - theta1 - r_k)^2
/// vanishes, by Newton's method on the 2 x 2 system.
fn sprung_equilibrium(hip: Joint, knee: Joint) -> [f64; 2] {
    let chain = bulgarian_chain();
    let (t, s, g) = (&chain.segments[0], &chain.segments[1], chain.gravity);
    let a = g * (t.mass * t.com + s.mass * t.length);
    let b = g * s.mass * s.com;
    let mut q: [f64; 2] = [0.0, 0.0];
    for _ in 0..50 {
        let phi = q[1] - q[0];
        let r = [
            a * q[0].sin() + hip.k * (q[0] - hip.r) - knee.k * (phi - knee.r),
            b * q[1].sin() + knee.k * (phi - knee.r),
        ];
        let j = [
            a * q[0].cos() + hip.k + knee.k,
            -knee.k,
            -knee.k,
            b * q[1].cos() + knee.k,
        ];
        let det = j[0] * j[3] - j[1] * j[2];
        q[0] -= (j[3] * r[0] - j[1] * r[1]) / det;
        q[1] -= (-j[2] * r[0] + j[0] * r[1]) / det;
    }
    q
}

#[test]
fn springs_shift_the_hanging_equilibrium_to_where_gravity_balances_them() {
    let hip = Joint {
        c: 0.0,
        k: 20.0,
        r: 0.5,
    };
    let knee = Joint {
        c: 0.0,
        k: 5.0,
        r: -0.6,
    };
    let q = sprung_equilibrium(hip, knee);
    // Both springs bend the leg well away from hanging straight.
    assert!(q[0] > 0.05 && q[1] - q[0] < -0.05, "{q:?}");
    let leg = leg_with(hip, knee);
    let options = SimulationOptions::default().sample_every(0.1);
    let run = simulate_driven(&leg, &ZeroInputs, &[q[0], q[1], 0.0, 0.0], 5.0, &options).unwrap();
    let s = samples(&run);
    for k in 0..s.len() {
        for (i, qi) in q.iter().enumerate() {
            assert!(
                (s.theta[i][k] - qi).abs() < 1e-9,
                "theta{} moved at t = {}",
                i + 1,
                s.t[k]
            );
        }
    }
    // The same state without the springs falls.
    let free = simulate(&leg.chain, &[q[0], q[1], 0.0, 0.0], 1.0, &options).unwrap();
    assert!((free.final_state[0] - q[0]).abs() > 0.01);
}

#[test]
fn a_constant_torque_swings_the_pendulum_to_where_its_work_equals_the_potential_rise() {
    // From rest at q = 0 under tau, the far turning point q_m solves
    // tau q_m = m g C (1 - cos q_m) (work-energy theorem); the hip's work there is tau q_m.
    let p = Pendulum::shank();
    let tau = 1.5;
    let model = WithJoints::new(p, &[Joint::default()]);
    let run = simulate_driven(
        &model,
        &Constant(vec![tau]),
        &[0.0, 0.0],
        3.0,
        &SimulationOptions::default(),
    )
    .unwrap();
    let turn = run
        .turning_points
        .iter()
        .find(|tp| tp.theta1 > 0.01)
        .unwrap();
    // Newton on tau q - m g C (1 - cos q) = 0 from above the root q = 0.
    let mut q: f64 = 1.0;
    for _ in 0..50 {
        q -= (tau * q - p.mgc() * (1.0 - q.cos())) / (tau - p.mgc() * q.sin());
    }
    assert!((turn.theta1 - q).abs() < 1e-9, "{} vs {q}", turn.theta1);
    // The pendulum then swings back to rest at 0: the equilibrium is asin(tau / m g C).
    let equilibrium = (tau / p.mgc()).asin();
    assert!(q > equilibrium && equilibrium > 0.0);
    let back = run
        .turning_points
        .iter()
        .find(|tp| tp.t > turn.t + 0.01)
        .unwrap();
    assert!(back.theta1.abs() < 1e-9, "{}", back.theta1);
}

#[test]
fn a_damped_sprung_pendulum_decays_at_c_over_2i_with_the_damped_frequency() {
    let p = Pendulum::shank();
    let (c, k) = (0.02, 1.0);
    let model = WithJoints::new(p, &[Joint { c, k, r: 0.0 }]);
    let a0 = 1e-3;
    let run = simulate_driven(
        &model,
        &ZeroInputs,
        &[a0, 0.0],
        10.0,
        &SimulationOptions::default(),
    )
    .unwrap();
    let omega0_sq = (p.mgc() + k) / p.i;
    let gamma = c / (2.0 * p.i);
    let omega_d = (omega0_sq - gamma * gamma).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega_d;
    // Extremes of the same side one damped period apart.
    let tps: Vec<_> = run
        .turning_points
        .iter()
        .filter(|tp| tp.theta1 > 0.0)
        .collect();
    assert!(tps.len() >= 4);
    for w in tps.windows(2) {
        let dt = w[1].t - w[0].t;
        assert!((dt / period - 1.0).abs() < 1e-5, "period {dt} vs {period}");
        let ratio = w[1].theta1 / w[0].theta1;
        let expected = (-gamma * period).exp();
        assert!(
            (ratio / expected - 1.0).abs() < 1e-5,
            "{ratio} vs {expected}"
        );
    }
}

#[test]
fn without_elements_or_inputs_the_run_is_the_passive_one() {
    let leg = leg_with(Joint::default(), Joint::default());
    let x0 = [25f64.to_radians(), 25f64.to_radians(), 0.0, 0.0];
    for knee in [KneePolicy::Ignore, KneePolicy::Lock] {
        let options = SimulationOptions::default()
            .with_knee(knee)
            .sample_every(0.05);
        let passive = simulate(&leg.chain, &x0, 5.0, &options).unwrap();
        let driven = simulate_driven(&leg, &ZeroInputs, &x0, 5.0, &options).unwrap();
        let (a, b) = (samples(&passive), samples(&driven));
        assert_eq!(a.len(), b.len());
        for k in 0..a.len() {
            for i in 0..2 {
                assert!((a.theta[i][k] - b.theta[i][k]).abs() < 1e-8, "{knee}");
            }
        }
        assert_eq!(passive.locks.len(), driven.locks.len(), "{knee}");
        for (l, m) in passive.locks.iter().zip(&driven.locks) {
            assert!((l.t_s - m.t_s).abs() < 1e-8);
        }
        assert_eq!(passive.unlocks.len(), driven.unlocks.len(), "{knee}");
        assert_eq!(driven.joints.as_ref().unwrap().work_j, [0.0, 0.0]);
        assert!(passive.joints.is_none());
    }
}

#[test]
fn a_knee_spring_pressing_into_the_stop_keeps_the_leg_locked_at_rest() {
    // Rest angle past straight (phi_knee = theta2 - theta1 > 0 is hyperextension): the
    // spring pushes the straight knee into the stop, which holds it.
    let leg = leg_with(
        Joint::default(),
        Joint {
            c: 0.0,
            k: 10.0,
            r: 0.2,
        },
    );
    let options = SimulationOptions::default().with_knee(KneePolicy::Lock);
    let run = simulate_driven(&leg, &ZeroInputs, &[0.0; 4], 2.0, &options).unwrap();
    assert_eq!((run.locks.len(), run.unlocks.len()), (1, 0));
    assert!(run.locks[0].knee_moment_after_n_m > 0.0);
    assert!(
        run.final_state.iter().all(|v| v.abs() < 1e-12),
        "{:?}",
        run.final_state
    );
    // Without the stop the spring bends the knee backwards.
    let free = simulate_driven(
        &leg,
        &ZeroInputs,
        &[0.0; 4],
        0.5,
        &SimulationOptions::default(),
    )
    .unwrap();
    assert!(free.final_state[1] - free.final_state[0] > 0.01);
}

#[test]
fn a_locked_leg_under_a_hip_torque_swings_as_one_rigid_pendulum() {
    // A stiff knee spring past straight keeps the knee locked; the hip's constant
    // torque tau swings the rigid leg from rest to q_m with
    // tau q_m = (m1 C1 + m2 (L1 + C2)) g (1 - cos q_m). The knee does no work.
    let leg = leg_with(
        Joint::default(),
        Joint {
            c: 0.5,
            k: 200.0,
            r: 0.3,
        },
    );
    let tau = 20.0;
    let options = SimulationOptions::default()
        .with_knee(KneePolicy::Lock)
        .sample_every(0.01);
    let run = simulate_driven(&leg, &Constant(vec![tau, 0.0]), &[0.0; 4], 1.5, &options).unwrap();
    assert_eq!(run.unlocks.len(), 0, "{:?}", run.unlocks);
    let chain = bulgarian_chain();
    let (t, s) = (&chain.segments[0], &chain.segments[1]);
    let mgc = chain.gravity * (t.mass * t.com + s.mass * (t.length + s.com));
    let mut q: f64 = 1.0;
    for _ in 0..50 {
        q -= (tau * q - mgc * (1.0 - q.cos())) / (tau - mgc * q.sin());
    }
    let turn = run
        .turning_points
        .iter()
        .find(|tp| tp.theta1 > 0.01)
        .unwrap();
    assert!((turn.theta1 - q).abs() < 1e-9, "{} vs {q}", turn.theta1);
    let samples = samples(&run);
    assert!(samples.work[1].iter().all(|&w| w == 0.0));
    assert!(run.energy.max_drift < 1e-8, "{:e}", run.energy.max_drift);
}

#[test]
fn the_energy_balance_holds_across_knee_impacts() {
    // Impacts lose energy (physics, reported apart); between them H - H_ref = W - W_ref.
    let leg = leg_with(
        Joint {
            c: 0.1,
            k: 1.0,
            r: 0.0,
        },
        Joint {
            c: 0.02,
            k: 0.5,
            r: -0.3,
        },
    );
    let torque = Sines {
        amplitude: vec![6.0, 1.0],
        offset: vec![0.0, 0.0],
        omega: 6.0,
    };
    let options = SimulationOptions::default().with_knee(KneePolicy::Lock);
    let x0 = [0.3, 0.2, 0.0, 0.0];
    let run = simulate_driven(&leg, &torque, &x0, 5.0, &options).unwrap();
    assert!(!run.locks.is_empty() && !run.unlocks.is_empty());
    assert!(run.energy.max_drift < 1e-8, "{:e}", run.energy.max_drift);
    let work = run.joints.as_ref().unwrap().total_j();
    let h = leg.energy(&run.final_state[..2], &run.final_state[2..]);
    let balance = h - run.energy.initial_j - work + run.energy.lost_at_impacts_j;
    assert!(balance.abs() < 1e-8 * run.energy.scale_j, "{balance:e} J");
}
