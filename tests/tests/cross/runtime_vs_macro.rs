//! The same chain built at run time (`RuntimeModel`: derived, lowered and interpreted
//! while the program runs) and by `limb_model!` at compile time gives the same numbers
//! to 1e-14 relative: accelerations with and without inputs, the Jacobians in the state
//! and the inputs, M, f, the energies, the joint torques and the linearisation, at random
//! states of random physical chains. Covered: the paper's leg (explicit, N = 2), the leg
//! with joint elements (explicit with sources), a three-segment chain and the same with
//! elements, one of them literal (Cholesky and the Jacobian from its parts), and the
//! compound pendulum (N = 1, literal gravity, a moment about the centre of mass).

use limb_tests::{random_three_chain, CompoundPendulum, CompoundPendulumParams, LegNumbers, Rng};
use model_core::model::leg::{DrivenLeg, DrivenLegParams};
use model_core::model::runtime::RuntimeModel;
use model_core::{Driven, Dynamics};
use model_symbolic::{ChainSpec, Expr, InertiaReference, JointSpec, Symbol};

/// Entries of `got` within 1e-14 of `want`'s largest magnitude (at least 1e-300).
fn agree(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}");
    let scale = want.iter().fold(1e-300f64, |s, x| s.max(x.abs()));
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-14 * scale,
            "{what} entry {k}: runtime {g} vs generated {w}"
        );
    }
}

/// Everything a `Driven` model computes, for both models at `states` random states
/// with random inputs.
fn compare(label: &str, generated: &dyn Driven, runtime: &RuntimeModel, rng: &mut Rng) {
    let n = generated.dof();
    let m = generated.inputs();
    assert_eq!(runtime.dof(), n, "{label}");
    assert_eq!(runtime.inputs(), m, "{label}");
    for k in 0..m {
        assert_eq!(runtime.input_joint(k), generated.input_joint(k), "{label}");
    }
    for j in 0..n {
        assert_eq!(runtime.joint_name(j), generated.joint_name(j), "{label}");
    }
    assert_eq!(runtime.gravity(), generated.gravity(), "{label}");
    let (mut lg, mut lr) = (vec![0.0; n], vec![0.0; n]);
    generated.segment_lengths(&mut lg);
    runtime.segment_lengths(&mut lr);
    assert_eq!(lr, lg, "{label}");
    let (lin_g, lin_r) = (generated.linearisation(), runtime.linearisation());
    agree(&format!("{label} M(0)"), &lin_r.mass, &lin_g.mass);
    agree(&format!("{label} K(0)"), &lin_r.stiffness, &lin_g.stiffness);

    for _ in 0..20 {
        let q: Vec<f64> = (0..n).map(|_| rng.uniform(-1.5, 1.5)).collect();
        let w: Vec<f64> = (0..n).map(|_| rng.uniform(-4.0, 4.0)).collect();
        let u: Vec<f64> = (0..m).map(|_| rng.uniform(-20.0, 20.0)).collect();
        let both = |f: &dyn Fn(&dyn Driven, &mut [f64]), len: usize| {
            let (mut a, mut b) = (vec![f64::NAN; len], vec![f64::NAN; len]);
            f(generated, &mut a);
            f(runtime, &mut b);
            (b, a)
        };
        let (r, g) = both(&|d, out| d.accelerations(&q, &w, out), n);
        agree(&format!("{label} theta''"), &r, &g);
        let (r, g) = both(&|d, out| d.driven_accelerations(&q, &w, &u, out), n);
        agree(&format!("{label} theta''(u)"), &r, &g);
        let (r, g) = both(&|d, out| d.state_jacobian(&q, &w, out), 4 * n * n);
        agree(&format!("{label} d x'/d x"), &r, &g);
        let (r, g) = both(&|d, out| d.mass_matrix(&q, out), n * n);
        agree(&format!("{label} M(q)"), &r, &g);
        let (r, g) = both(&|d, out| d.forces(&q, &w, out), n);
        agree(&format!("{label} f"), &r, &g);
        let (r, g) = both(&|d, out| d.joint_torques(&q, &w, &u, out), n);
        agree(&format!("{label} tau"), &r, &g);
        let (r, g) = both(
            &|d, out| {
                let (x, u_part) = out.split_at_mut(4 * n * n);
                d.driven_jacobians(&q, &w, &u, x, u_part)
            },
            4 * n * n + 2 * n * m,
        );
        agree(
            &format!("{label} d x'/d x (u)"),
            &r[..4 * n * n],
            &g[..4 * n * n],
        );
        agree(
            &format!("{label} d x'/d u"),
            &r[4 * n * n..],
            &g[4 * n * n..],
        );
        agree(
            &format!("{label} K, V"),
            &[runtime.kinetic_energy(&q, &w), runtime.potential_energy(&q)],
            &[
                generated.kinetic_energy(&q, &w),
                generated.potential_energy(&q),
            ],
        );
        // The generated H runs K's and V's programs in one body: the same bits as
        // the sum of the two.
        let h = generated.kinetic_energy(&q, &w) + generated.potential_energy(&q);
        assert_eq!(
            generated.energy(&q, &w).to_bits(),
            h.to_bits(),
            "{label} H = K + V"
        );
        agree(
            &format!("{label} H"),
            &[runtime.energy(&q, &w)],
            &[generated.energy(&q, &w)],
        );
    }
}

fn param(name: &str) -> Expr {
    Expr::sym(Symbol::param(name))
}

/// A joint with a torque input and the elements named c_NAME, k_NAME, r_NAME where
/// given.
fn joint(name: &str, segment: usize, torque: bool, elements: [Option<Expr>; 3]) -> JointSpec {
    let [damping, stiffness, rest] = elements;
    JointSpec {
        name: name.into(),
        segment,
        torque,
        damping,
        stiffness,
        rest,
    }
}

fn values(pairs: &[(&str, f64)]) -> Vec<(String, f64)> {
    pairs.iter().map(|(n, v)| (n.to_string(), *v)).collect()
}

#[test]
fn the_paper_leg_at_run_time_is_the_generated_paper_leg() {
    let mut rng = Rng::new(0x5EED_0010);
    for _ in 0..5 {
        let numbers = LegNumbers::random(&mut rng);
        let spec = ChainSpec::generic(2);
        let names = ["g", "L1", "m1", "C1", "I1", "L2", "m2", "C2", "I2"];
        let values: Vec<(String, f64)> = names
            .iter()
            .map(|n| (n.to_string(), numbers.by_name(n).unwrap()))
            .collect();
        let runtime = RuntimeModel::new(&spec, &values).expect("a leg");
        compare("PaperLeg", &numbers.model(), &runtime, &mut rng);
    }
}

#[test]
fn the_leg_with_elements_at_run_time_is_the_generated_driven_leg() {
    let mut rng = Rng::new(0x5EED_0011);
    for _ in 0..5 {
        let n = LegNumbers::random(&mut rng);
        let e: Vec<f64> = (0..6)
            .map(|k| rng.uniform(0.0, 5.0) - if k % 3 == 2 { 2.5 } else { 0.0 })
            .collect();
        let generated = DrivenLeg::new(DrivenLegParams {
            g: n.g,
            L1: n.l1,
            m1: n.m1,
            C1: n.c1,
            I1: n.i1,
            L2: n.l2,
            m2: n.m2,
            C2: n.c2,
            I2: n.i2,
            c_hip: e[0],
            k_hip: e[1],
            r_hip: e[2],
            c_knee: e[3],
            k_knee: e[4],
            r_knee: e[5],
        });
        let mut spec = ChainSpec::generic(2);
        spec.name = "DrivenLeg".into();
        let elements = |j: &str| {
            [
                param(&format!("c_{j}")),
                param(&format!("k_{j}")),
                param(&format!("r_{j}")),
            ]
            .map(Some)
        };
        spec.joints = vec![
            joint("hip", 0, true, elements("hip")),
            joint("knee", 1, true, elements("knee")),
        ];
        let runtime = RuntimeModel::new(
            &spec,
            &values(&[
                ("g", n.g),
                ("L1", n.l1),
                ("m1", n.m1),
                ("C1", n.c1),
                ("I1", n.i1),
                ("L2", n.l2),
                ("m2", n.m2),
                ("C2", n.c2),
                ("I2", n.i2),
                ("c_hip", e[0]),
                ("k_hip", e[1]),
                ("r_hip", e[2]),
                ("c_knee", e[3]),
                ("k_knee", e[4]),
                ("r_knee", e[5]),
            ]),
        )
        .expect("a driven leg");
        compare("DrivenLeg", &generated, &runtime, &mut rng);
    }
}

#[test]
fn three_segment_chains_at_run_time_are_the_generated_ones() {
    let mut rng = Rng::new(0x5EED_0012);
    for _ in 0..5 {
        let passive = random_three_chain(&mut rng);
        let p = passive.params();
        let chain = [
            ("g", p.g),
            ("L1", p.L1),
            ("m1", p.m1),
            ("C1", p.C1),
            ("I1", p.I1),
            ("L2", p.L2),
            ("m2", p.m2),
            ("C2", p.C2),
            ("I2", p.I2),
            ("L3", p.L3),
            ("m3", p.m3),
            ("C3", p.C3),
            ("I3", p.I3),
        ];
        let mut spec = ChainSpec::generic(3);
        for (s, name) in spec.segments.iter_mut().zip(["thigh", "shank", "foot"]) {
            s.name = name.into();
        }
        let runtime = RuntimeModel::new(&spec, &values(&chain)).expect("a chain");
        assert_eq!(runtime.segment_names(), ["thigh", "shank", "foot"]);
        compare("ThreeChain", &passive, &runtime, &mut rng);

        // With elements: hip { torque, damping }, knee { torque, stiffness, rest },
        // ankle { literal damping 0.5, literal stiffness 3.0 }.
        let (c_hip, k_knee, r_knee) = (
            rng.uniform(0.0, 3.0),
            rng.uniform(0.0, 40.0),
            rng.uniform(-0.5, 0.5),
        );
        let generated = limb_tests::driven_three_chain(&passive, c_hip, k_knee, r_knee);
        spec.joints = vec![
            joint("hip", 0, true, [Some(param("c_hip")), None, None]),
            joint(
                "knee",
                1,
                true,
                [None, Some(param("k_knee")), Some(param("r_knee"))],
            ),
            joint(
                "ankle",
                2,
                false,
                [Some(Expr::float(0.5)), Some(Expr::float(3.0)), None],
            ),
        ];
        let mut all = values(&chain);
        all.extend(values(&[
            ("c_hip", c_hip),
            ("k_knee", k_knee),
            ("r_knee", r_knee),
        ]));
        let runtime = RuntimeModel::new(&spec, &all).expect("a driven chain");
        compare("DrivenThreeChain", &generated, &runtime, &mut rng);
    }
}

#[test]
fn the_compound_pendulum_at_run_time_is_the_generated_one() {
    let mut rng = Rng::new(0x5EED_0013);
    for _ in 0..5 {
        let l = rng.uniform(0.2, 1.0);
        let m = rng.uniform(0.5, 10.0);
        let c = rng.uniform(0.2, 0.8) * l;
        let icm = rng.uniform(0.01, 0.1) * m * l * l;
        let generated = CompoundPendulum::new(CompoundPendulumParams { l, m, c, icm });
        let mut spec = ChainSpec::generic(1);
        spec.gravity = Expr::float(9.81);
        let s = &mut spec.segments[0];
        s.length = param("l");
        s.mass = param("m");
        s.com = param("c");
        s.inertia = param("icm");
        s.inertia_reference = InertiaReference::CentreOfMass;
        let runtime = RuntimeModel::new(
            &spec,
            &values(&[("l", l), ("m", m), ("c", c), ("icm", icm)]),
        )
        .expect("a pendulum");
        compare("CompoundPendulum", &generated, &runtime, &mut rng);
    }
}
