//! The derived equations against independent truths: the paper's printed Eq. 28-31, the
//! compound pendulum, the Euler-Lagrange equations evaluated by finite differences of
//! the Lagrangian, finite-difference Jacobians, and the closed-form linearisation.

use limb_tests::{
    chain_spec, paper_leg_spec, random_three_chain, CompoundPendulum, CompoundPendulumParams,
    FiveChain, FiveChainParams, LegNumbers, Rng,
};
use model_core::Dynamics;
use model_symbolic::calculus::evaluate;
use model_symbolic::{Symbol, SymbolKind};

fn random_state(rng: &mut Rng, n: usize) -> (Vec<f64>, Vec<f64>) {
    let q = (0..n).map(|_| rng.uniform(-1.5, 1.5)).collect();
    let w = (0..n).map(|_| rng.uniform(-4.0, 4.0)).collect();
    (q, w)
}

#[test]
fn generated_accelerations_match_the_papers_eq_30_31() {
    let mut rng = Rng::new(1);
    for _ in 0..500 {
        let leg = LegNumbers::random(&mut rng);
        let model = leg.model();
        let (q, w) = random_state(&mut rng, 2);
        let mut acc = [0.0; 2];
        model.accelerations(&q, &w, &mut acc);
        let paper = leg.paper_accelerations(q[0], q[1], w[0], w[1]);
        let a = leg.paper_a(q[0], q[1]);
        // The scale of each side: the sum of its terms' magnitudes.
        let scale = [
            a[0].abs() + (a[1] * w[0] * w[0]).abs() + (a[2] * w[1] * w[1]).abs(),
            a[3].abs() + (a[4] * w[0] * w[0]).abs() + (a[5] * w[1] * w[1]).abs(),
        ];
        for i in 0..2 {
            assert!(
                (acc[i] - paper[i]).abs() <= 1e-12 * scale[i],
                "theta{}'': generated {} vs paper {} at q={q:?} w={w:?}",
                i + 1,
                acc[i],
                paper[i]
            );
        }
    }
}

#[test]
fn symbolic_a1_to_a6_and_delta0_match_the_paper() {
    let mech = model_symbolic::derive(&paper_leg_spec());
    let form = mech
        .paper_form
        .as_ref()
        .expect("two segments have the paper's form");
    let (delta_sym, delta_def) = mech.delta0.clone().expect("Delta0");
    let mut rng = Rng::new(2);
    for _ in 0..200 {
        let leg = LegNumbers::random(&mut rng);
        let (t1, t2) = (rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5));
        let env = |s: &Symbol| -> Option<f64> {
            match s.kind {
                SymbolKind::Param => leg.by_name(&s.name),
                SymbolKind::Coordinate => Some([t1, t2][s.index]),
                _ => None,
            }
        };
        let delta = evaluate(&delta_def, &env).expect("Delta0 evaluates");
        let expected_delta = leg.paper_delta0(t1, t2);
        assert!((delta - expected_delta).abs() <= 1e-12 * expected_delta.abs());
        let env2 = |s: &Symbol| if *s == delta_sym { Some(delta) } else { env(s) };
        let paper = leg.paper_a(t1, t2);
        for (k, (a, paper)) in form.a.iter().zip(paper).enumerate() {
            let got = evaluate(a, &env2).expect("a_k evaluates");
            assert!(
                (got - paper).abs() <= 1e-12 * paper.abs().max(1e-300) + 1e-15,
                "a{}: {got} vs paper {paper}",
                k + 1,
            );
        }
        // The paper's remark after Eq. 31: a2 = a6 for any angles.
        assert_eq!(form.a[1], form.a[5]);
    }
}

#[test]
fn one_segment_is_the_compound_pendulum() {
    // omega^2 = g m c / I with I about the pivot = I_cm + m c^2.
    let (l, m, c, icm) = (0.8, 3.0, 0.35, 0.12);
    let model = CompoundPendulum::new(CompoundPendulumParams { l, m, c, icm });
    let lin = model.linearisation();
    let omega2 = lin.stiffness[0] / lin.mass[0];
    let expected = 9.81 * m * c / (icm + m * c * c);
    assert!((omega2 - expected).abs() <= 1e-14 * expected);
    // And the nonlinear equation is the pendulum equation theta'' = -(g m c / I) sin(theta).
    let mut acc = [0.0];
    model.accelerations(&[0.9], &[2.0], &mut acc);
    assert!((acc[0] + expected * 0.9f64.sin()).abs() <= 1e-14 * expected);
}

/// d/dt (dL/dw) - dL/dq at (q, w) with the model's accelerations a, by finite
/// differences of the Lagrangian alone: dL/dw exactly by a central difference of unit
/// step (L is quadratic in w), d/dt along the path q + w t + a t^2/2 (which has the true
/// q' and q'' at t = 0) and dL/dq by central differences of step h.
fn euler_lagrange_residual<D: Dynamics>(
    model: &D,
    q: &[f64],
    w: &[f64],
    a: &[f64],
    h: f64,
) -> Vec<f64> {
    let n = q.len();
    let lag = |q: &[f64], w: &[f64]| model.lagrangian(q, w);
    let dl_dw = |q: &[f64], w: &[f64], i: usize| {
        let mut wp = w.to_vec();
        let mut wm = w.to_vec();
        wp[i] += 1.0;
        wm[i] -= 1.0;
        (lag(q, &wp) - lag(q, &wm)) / 2.0
    };
    let along = |t: f64| -> (Vec<f64>, Vec<f64>) {
        let qt = (0..n)
            .map(|j| q[j] + w[j] * t + 0.5 * a[j] * t * t)
            .collect();
        let wt = (0..n).map(|j| w[j] + a[j] * t).collect();
        (qt, wt)
    };
    let (qp, wp) = along(h);
    let (qm, wm) = along(-h);
    (0..n)
        .map(|i| {
            let ddt = (dl_dw(&qp, &wp, i) - dl_dw(&qm, &wm, i)) / (2.0 * h);
            let mut qa = q.to_vec();
            let mut qb = q.to_vec();
            qa[i] += h;
            qb[i] -= h;
            let dl_dq = (lag(&qa, w) - lag(&qb, w)) / (2.0 * h);
            ddt - dl_dq
        })
        .collect()
}

/// Checks that the residual vanishes as the step does. Central differences err by
/// c h^2 + O(h^4), so r(h) - r(h/2) = (3/4) c h^2 measures the truncation error, and the
/// Richardson extrapolation (4 r(h/2) - r(h))/3 removes it: for the true accelerations
/// the extrapolated residual is O(h^4), h^2 times smaller than the h^2 term; a wrong acceleration
/// leaves a residual M da that does not shrink with h.
fn check_euler_lagrange<D: Dynamics>(model: &D, rng: &mut Rng) {
    let n = model.dof();
    let (q, w) = random_state(rng, n);
    let mut a = vec![0.0; n];
    model.accelerations(&q, &w, &mut a);
    let h = 1e-3;
    let energy_scale = model.kinetic_energy(&q, &w) + model.potential_energy(&q).abs();
    let rounding = 1e-14 * energy_scale / h;
    // 1 / tau: the fastest rate in the state (rad/s).
    let rate = 1.0
        + w.iter().fold(0.0f64, |m, x| m.max(x.abs()))
        + a.iter().fold(0.0f64, |m, x| m.max(x.abs())).sqrt();
    let check = |acc: &[f64]| -> bool {
        let coarse = euler_lagrange_residual(model, &q, &w, acc, h);
        let fine = euler_lagrange_residual(model, &q, &w, acc, h / 2.0);
        coarse.iter().zip(&fine).all(|(c, f)| {
            let extrapolated = (4.0 * f - c) / 3.0;
            let truncation = (c - f).abs();
            // The O(h^4) remainder is (h / tau)^2 times the O(h^2) term, tau the motion's
            // time scale; 20 is a safety factor on that ratio of derivatives.
            extrapolated.abs() <= 20.0 * (h * rate).powi(2) * truncation + rounding
        })
    };
    assert!(
        check(&a),
        "the generated accelerations do not satisfy the Euler-Lagrange equations"
    );
    // The test can fail: a 1e-4 relative error in the last acceleration breaks it.
    let mut wrong = a.clone();
    wrong[n - 1] += 1e-4 * (1.0 + a[n - 1].abs());
    assert!(!check(&wrong), "a perturbed acceleration went unnoticed");
}

#[test]
fn accelerations_satisfy_euler_lagrange_by_finite_differences() {
    let mut rng = Rng::new(3);
    for _ in 0..50 {
        check_euler_lagrange(&LegNumbers::random(&mut rng).model(), &mut rng);
        check_euler_lagrange(&random_three_chain(&mut rng), &mut rng);
    }
    let five = FiveChain::new(FiveChainParams {
        g: 9.81,
        L1: 0.5,
        m1: 8.0,
        C1: 0.2,
        I1: 0.5,
        L2: 0.4,
        m2: 3.0,
        C2: 0.18,
        I2: 0.15,
        L3: 0.25,
        m3: 1.0,
        C3: 0.1,
        I3: 0.02,
        L4: 0.2,
        m4: 0.5,
        C4: 0.1,
        I4: 0.01,
        L5: 0.1,
        m5: 0.2,
        C5: 0.05,
        I5: 0.001,
    });
    for _ in 0..10 {
        check_euler_lagrange(&five, &mut rng);
    }
}

fn check_jacobian<D: Dynamics>(model: &D, rng: &mut Rng) {
    let n = model.dof();
    let (q, w) = random_state(rng, n);
    let mut jac = vec![0.0; 4 * n * n];
    model.state_jacobian(&q, &w, &mut jac);
    let f = |x: &[f64]| -> Vec<f64> {
        let mut acc = vec![0.0; n];
        model.accelerations(&x[..n], &x[n..], &mut acc);
        x[n..].iter().copied().chain(acc).collect()
    };
    let x: Vec<f64> = q.iter().chain(&w).copied().collect();
    for k in 0..2 * n {
        let h = 1e-5;
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[k] += h;
        xm[k] -= h;
        let (fp, fm) = (f(&xp), f(&xm));
        for i in 0..2 * n {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let exact = jac[i * 2 * n + k];
            assert!(
                (fd - exact).abs() <= 1e-6 * (1.0 + exact.abs()),
                "J[{i}][{k}]: exact {exact} vs finite difference {fd}"
            );
        }
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    let mut rng = Rng::new(4);
    for _ in 0..30 {
        check_jacobian(&LegNumbers::random(&mut rng).model(), &mut rng);
        check_jacobian(&random_three_chain(&mut rng), &mut rng);
    }
}

#[test]
fn linearisation_is_the_closed_form_double_pendulum() {
    let mut rng = Rng::new(5);
    let leg = LegNumbers::random(&mut rng);
    let lin = leg.model().linearisation();
    let LegNumbers {
        g,
        l1,
        m1,
        c1,
        i1,
        m2,
        c2,
        i2,
        ..
    } = leg;
    let mass = [i1 + m2 * l1 * l1, m2 * l1 * c2, m2 * l1 * c2, i2];
    let stiffness = [g * (m1 * c1 + m2 * l1), 0.0, 0.0, g * m2 * c2];
    for k in 0..4 {
        assert!((lin.mass[k] - mass[k]).abs() <= 1e-14 * mass[0]);
        assert!((lin.stiffness[k] - stiffness[k]).abs() <= 1e-14 * stiffness[0]);
    }
}

#[test]
fn hamiltonian_in_momenta_equals_the_energy() {
    let mech = model_symbolic::derive(&paper_leg_spec());
    let h = mech.hamiltonian.clone().expect("H(q, p) for two segments");
    let (delta_sym, delta_def) = mech.delta0.clone().expect("Delta0");
    let mut rng = Rng::new(6);
    for _ in 0..100 {
        let leg = LegNumbers::random(&mut rng);
        let model = leg.model();
        let (q, w) = random_state(&mut rng, 2);
        let mut m = [0.0; 4];
        model.mass_matrix(&q, &mut m);
        let p = [m[0] * w[0] + m[1] * w[1], m[2] * w[0] + m[3] * w[1]];
        let env = |s: &Symbol| -> Option<f64> {
            match s.kind {
                SymbolKind::Param => leg.by_name(&s.name),
                SymbolKind::Coordinate => Some(q[s.index]),
                SymbolKind::Momentum => Some(p[s.index]),
                _ => None,
            }
        };
        let delta = evaluate(&delta_def, &env).expect("Delta0");
        let value =
            evaluate(&h, &|s| if *s == delta_sym { Some(delta) } else { env(s) }).expect("H");
        let energy = model.energy(&q, &w);
        let scale = model.kinetic_energy(&q, &w) + model.potential_energy(&q).abs();
        assert!(
            (value - energy).abs() <= 1e-12 * scale,
            "H(q, p) = {value} but K + V = {energy}"
        );
    }
}

#[test]
fn generated_right_hand_side_computes_each_sine_and_cosine_once() {
    let mech = model_symbolic::derive(&paper_leg_spec());
    let programs = model_symbolic::compile::build_programs(&mech);
    let explicit = programs
        .explicit
        .expect("explicit accelerations and Jacobian");
    let acc = &explicit.accelerations.function;
    // sin(theta1), sin(theta2), sin(theta1 - theta2), cos(theta1 - theta2): once each.
    assert_eq!(acc.trig_count(), 4);
    let jac = &explicit.jacobian.function;
    // plus cos(theta1) and cos(theta2).
    assert_eq!(jac.trig_count(), 6);
}

#[test]
fn interpreted_program_agrees_with_generated_code() {
    // The runtime interpreter of the straight-line program (used for model files) and the
    // macro's compiled code come from the same program: they must agree to rounding.
    let mech = model_symbolic::derive(&chain_spec(3));
    let programs = model_symbolic::compile::build_programs(&mech);
    let mut rng = Rng::new(7);
    let model = random_three_chain(&mut rng);
    let p = *model.params();
    let by_name = |name: &str| match name {
        "g" => p.g,
        "L1" => p.L1,
        "m1" => p.m1,
        "C1" => p.C1,
        "I1" => p.I1,
        "L2" => p.L2,
        "m2" => p.m2,
        "C2" => p.C2,
        "I2" => p.I2,
        "L3" => p.L3,
        "m3" => p.m3,
        "C3" => p.C3,
        "I3" => p.I3,
        other => panic!("unknown parameter {other}"),
    };
    let prelude = programs.eval_prelude(&by_name);
    let (q, w) = random_state(&mut rng, 3);
    let out = programs.mass_forces.function.eval(&prelude, &|i| match i {
        model_symbolic::program::Input::Coordinate(k) => q[*k],
        model_symbolic::program::Input::Velocity(k) => w[*k],
        other => panic!("unexpected input {other:?}"),
    });
    let layout = programs.mass_forces.layout;
    let mut m = [0.0; 9];
    let mut f = [0.0; 3];
    model.mass_matrix(&q, &mut m);
    model.forces(&q, &w, &mut f);
    for i in 0..3 {
        for j in 0..3 {
            let (got, want) = (out[layout.mass(i, j)], m[i * 3 + j]);
            assert!((got - want).abs() <= 1e-14 * (1.0 + want.abs()));
        }
    }
    for k in 0..3 {
        let got = out[layout.force(k)];
        assert!((got - f[k]).abs() <= 1e-13 * (1.0 + f[k].abs()));
    }
}

#[test]
fn exact_modes_solve_the_generated_linearisation() {
    // K v = omega^2 M v with the generated M(0) and K, for every population and both
    // inertia conventions, and for the three-segment chain.
    use model_core::analysis::modes::normal_modes;
    use model_core::data::population::{InertiaConvention, PopulationTable};
    let check = |lin: &model_core::Linearisation| {
        let n = lin.dof;
        for mode in normal_modes(lin).unwrap() {
            for i in 0..n {
                let kv: f64 = (0..n)
                    .map(|j| lin.stiffness[i * n + j] * mode.shape[j])
                    .sum();
                let mv: f64 = (0..n).map(|j| lin.mass[i * n + j] * mode.shape[j]).sum();
                assert!(
                    (kv - mode.omega_squared * mv).abs()
                        <= 1e-12 * (kv.abs() + (mode.omega_squared * mv).abs()),
                    "row {i}: K v = {kv}, omega^2 M v = {}",
                    mode.omega_squared * mv
                );
            }
        }
    };
    let table = PopulationTable::embedded().unwrap();
    for name in table.names() {
        for conv in [InertiaConvention::Paper, InertiaConvention::Rigid] {
            let leg = model_core::model::leg::PaperLeg::from_chain(
                &table.get(name).unwrap().chain_parameters(conv),
            )
            .unwrap();
            check(&leg.linearisation());
        }
    }
    check(&random_three_chain(&mut Rng::new(8)).linearisation());
}
