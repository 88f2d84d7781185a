//! The joint elements as the macro derives them, against an independent assembly of the
//! same physics: the passive model's M(q) and f(q, w) (already checked against the
//! paper), plus generalised forces written out by hand from the virtual work of each
//! joint torque, solved numerically; the Jacobians against finite differences; and the
//! power balance dH/dt = sum of joint torque x relative joint rate, which checks the
//! sign conventions of the virtual work independently of any formula for Q.

use limb_tests::{random_three_chain, DrivenThreeChain, LegNumbers, Rng, ThreeChain};
use model_core::model::leg::{DrivenLeg, DrivenLegParams, PaperLeg};
use model_core::{Driven, Dynamics, JointParameters};

/// The joint data of a random test: damping (N m s/rad), stiffness (N m/rad) and rest
/// angle (rad) of each joint.
#[derive(Clone, Copy, Debug)]
struct Element {
    damping: f64,
    stiffness: f64,
    rest: f64,
}

impl Element {
    fn random(rng: &mut Rng) -> Self {
        Element {
            damping: rng.uniform(0.0, 2.0),
            stiffness: rng.uniform(0.0, 30.0),
            rest: rng.uniform(-0.5, 0.5),
        }
    }

    /// tau = u - c phi' - k (phi - r).
    fn torque(&self, input: f64, phi: f64, rate: f64) -> f64 {
        input - self.damping * rate - self.stiffness * (phi - self.rest)
    }
}

/// Solves the n x n system a x = b (row-major) with the core's LU factorisation
/// (partial pivoting), which the generated code does not use.
fn solve(mut a: Vec<f64>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    let mut pivots = vec![0; n];
    model_core::numeric::linalg::lu_factor(&mut a, n, &mut pivots).expect("a regular matrix");
    model_core::numeric::linalg::lu_solve(&a, n, &pivots, &mut b);
    b
}

/// q'' = M^-1 (f + Q) of the passive model, with Q_i = tau_i - tau_{i+1}.
fn assembled_accelerations<D: Dynamics>(
    passive: &D,
    q: &[f64],
    w: &[f64],
    tau: &[f64],
) -> Vec<f64> {
    let n = q.len();
    let mut m = vec![0.0; n * n];
    let mut f = vec![0.0; n];
    passive.mass_matrix(q, &mut m);
    passive.forces(q, w, &mut f);
    for i in 0..n {
        f[i] += tau[i] - tau.get(i + 1).copied().unwrap_or(0.0);
    }
    solve(m, f)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn random_state(rng: &mut Rng, n: usize) -> (Vec<f64>, Vec<f64>) {
    (
        (0..n).map(|_| rng.uniform(-1.2, 1.2)).collect(),
        (0..n).map(|_| rng.uniform(-4.0, 4.0)).collect(),
    )
}

fn driven_leg(numbers: &LegNumbers, hip: Element, knee: Element) -> DrivenLeg {
    DrivenLeg::new(DrivenLegParams {
        g: numbers.g,
        L1: numbers.l1,
        m1: numbers.m1,
        C1: numbers.c1,
        I1: numbers.i1,
        L2: numbers.l2,
        m2: numbers.m2,
        C2: numbers.c2,
        I2: numbers.i2,
        c_hip: hip.damping,
        k_hip: hip.stiffness,
        r_hip: hip.rest,
        c_knee: knee.damping,
        k_knee: knee.stiffness,
        r_knee: knee.rest,
    })
}

fn driven_three_chain(passive: &ThreeChain, hip: Element, knee: Element) -> DrivenThreeChain {
    limb_tests::driven_three_chain(passive, hip.damping, knee.stiffness, knee.rest)
}

/// The joints' relative angles and rates, phi_j = theta_j - theta_{j-1}.
fn relative(x: &[f64]) -> Vec<f64> {
    (0..x.len())
        .map(|j| x[j] - if j == 0 { 0.0 } else { x[j - 1] })
        .collect()
}

/// Checks a driven model at a state against the hand assembly from its passive twin,
/// the joint elements given per joint (`None` where a joint has no elements).
fn check_against_assembly<D: Driven, P: Dynamics>(
    driven: &D,
    passive: &P,
    elements: &[Element],
    q: &[f64],
    w: &[f64],
    u: &[f64],
) {
    let n = q.len();
    let (phi, rate) = (relative(q), relative(w));
    let mut input_at = vec![0.0; n];
    for (k, &uk) in u.iter().enumerate() {
        input_at[driven.input_joint(k)] = uk;
    }
    let tau: Vec<f64> = (0..n)
        .map(|j| elements[j].torque(input_at[j], phi[j], rate[j]))
        .collect();
    let mut got_tau = vec![0.0; n];
    driven.joint_torques(q, w, u, &mut got_tau);
    for j in 0..n {
        assert!(
            close(got_tau[j], tau[j], 1e-13),
            "tau{j}: {} vs {}",
            got_tau[j],
            tau[j]
        );
    }
    let want = assembled_accelerations(passive, q, w, &tau);
    let mut acc = vec![0.0; n];
    driven.driven_accelerations(q, w, u, &mut acc);
    for i in 0..n {
        assert!(
            close(acc[i], want[i], 1e-11),
            "theta{}'': {} vs {}",
            i + 1,
            acc[i],
            want[i]
        );
    }
}

#[test]
fn the_leg_with_elements_matches_the_hand_assembly_of_its_virtual_work() {
    let mut rng = Rng::new(9);
    for _ in 0..50 {
        let numbers = LegNumbers::random(&mut rng);
        let (hip, knee) = (Element::random(&mut rng), Element::random(&mut rng));
        let driven = driven_leg(&numbers, hip, knee);
        let passive = numbers.model();
        let (q, w) = random_state(&mut rng, 2);
        let u = [rng.uniform(-40.0, 40.0), rng.uniform(-20.0, 20.0)];
        check_against_assembly(&driven, &passive, &[hip, knee], &q, &w, &u);
    }
}

#[test]
fn the_three_segment_chain_with_elements_matches_the_hand_assembly() {
    let mut rng = Rng::new(10);
    let ankle = Element {
        damping: 0.5,
        stiffness: 3.0,
        rest: 0.0,
    };
    for _ in 0..30 {
        let passive = random_three_chain(&mut rng);
        let hip = Element {
            stiffness: 0.0,
            rest: 0.0,
            ..Element::random(&mut rng)
        };
        let knee = Element {
            damping: 0.0,
            ..Element::random(&mut rng)
        };
        let driven = driven_three_chain(&passive, hip, knee);
        let (q, w) = random_state(&mut rng, 3);
        let u = [rng.uniform(-40.0, 40.0), rng.uniform(-20.0, 20.0)];
        check_against_assembly(&driven, &passive, &[hip, knee, ankle], &q, &w, &u);
    }
}

#[test]
fn without_elements_and_inputs_the_driven_leg_is_the_paper_leg() {
    let mut rng = Rng::new(11);
    let none = Element {
        damping: 0.0,
        stiffness: 0.0,
        rest: 0.0,
    };
    for _ in 0..20 {
        let numbers = LegNumbers::random(&mut rng);
        let driven = driven_leg(&numbers, none, none);
        let passive: PaperLeg = numbers.model();
        let (q, w) = random_state(&mut rng, 2);
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        driven.accelerations(&q, &w, &mut a);
        passive.accelerations(&q, &w, &mut b);
        assert!(
            close(a[0], b[0], 1e-14) && close(a[1], b[1], 1e-14),
            "{a:?} vs {b:?}"
        );
        assert_eq!(driven.energy(&q, &w), passive.energy(&q, &w));
    }
}

/// Central differences of x' = (w, q''(q, w, u)) in x and in u, against the generated
/// Jacobians.
fn check_jacobians<D: Driven>(model: &D, x: &[f64], u: &[f64]) {
    let n = model.dof();
    let m = model.inputs();
    let rhs = |x: &[f64], u: &[f64]| -> Vec<f64> {
        let mut acc = vec![0.0; n];
        model.driven_accelerations(&x[..n], &x[n..], u, &mut acc);
        x[n..].iter().copied().chain(acc).collect()
    };
    let mut jac_x = vec![0.0; 4 * n * n];
    let mut jac_u = vec![0.0; 2 * n * m];
    model.driven_jacobians(&x[..n], &x[n..], u, &mut jac_x, &mut jac_u);
    let h = 1e-6;
    for col in 0..2 * n {
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[col] += h;
        xm[col] -= h;
        let (fp, fm) = (rhs(&xp, u), rhs(&xm, u));
        for row in 0..2 * n {
            let fd = (fp[row] - fm[row]) / (2.0 * h);
            let got = jac_x[row * 2 * n + col];
            assert!(close(got, fd, 1e-6), "d f{row}/d x{col}: {got} vs {fd}");
        }
    }
    for k in 0..m {
        let (mut up, mut um) = (u.to_vec(), u.to_vec());
        up[k] += h;
        um[k] -= h;
        let (fp, fm) = (rhs(x, &up), rhs(x, &um));
        for row in 0..2 * n {
            let fd = (fp[row] - fm[row]) / (2.0 * h);
            let got = jac_u[row * m + k];
            assert!(close(got, fd, 1e-6), "d f{row}/d u{k}: {got} vs {fd}");
        }
    }
}

#[test]
fn the_jacobians_in_state_and_inputs_agree_with_finite_differences() {
    let mut rng = Rng::new(12);
    for _ in 0..20 {
        let numbers = LegNumbers::random(&mut rng);
        let leg = driven_leg(
            &numbers,
            Element::random(&mut rng),
            Element::random(&mut rng),
        );
        check_jacobians_at_random_point(&leg, &mut rng);
        let passive = random_three_chain(&mut rng);
        let chain = driven_three_chain(
            &passive,
            Element::random(&mut rng),
            Element::random(&mut rng),
        );
        check_jacobians_at_random_point(&chain, &mut rng);
    }
}

/// [`check_jacobians`] at a random state and random inputs (hip, knee; N m).
fn check_jacobians_at_random_point<D: Driven>(model: &D, rng: &mut Rng) {
    let (q, w) = random_state(rng, model.dof());
    let x: Vec<f64> = q.into_iter().chain(w).collect();
    let u = [rng.uniform(-30.0, 30.0), rng.uniform(-10.0, 10.0)];
    check_jacobians(model, &x, &u);
}

/// dH/dt along the motion, by a central difference of H along x', equals the power of
/// the joint torques sum_j tau_j phi_j' (H = K + V of the segments under gravity): the
/// virtual-work derivation of Q has the signs of the work the joints do.
#[test]
fn the_energy_changes_at_the_power_of_the_joint_torques() {
    let mut rng = Rng::new(13);
    for _ in 0..20 {
        let numbers = LegNumbers::random(&mut rng);
        let leg = driven_leg(
            &numbers,
            Element::random(&mut rng),
            Element::random(&mut rng),
        );
        let (q, w) = random_state(&mut rng, 2);
        let u = [rng.uniform(-30.0, 30.0), rng.uniform(-10.0, 10.0)];
        let mut acc = [0.0; 2];
        leg.driven_accelerations(&q, &w, &u, &mut acc);
        let h = 1e-6;
        let at = |s: f64| {
            let qs: Vec<f64> = (0..2).map(|i| q[i] + s * w[i]).collect();
            let ws: Vec<f64> = (0..2).map(|i| w[i] + s * acc[i]).collect();
            leg.energy(&qs, &ws)
        };
        let dh_dt = (at(h) - at(-h)) / (2.0 * h);
        let mut tau = [0.0; 2];
        leg.joint_torques(&q, &w, &u, &mut tau);
        let rate = relative(&w);
        let power = tau[0] * rate[0] + tau[1] * rate[1];
        assert!(close(dh_dt, power, 1e-6), "dH/dt {dh_dt} vs power {power}");
    }
}

#[test]
fn joints_are_named_and_filled_from_joint_data() {
    let numbers = LegNumbers::random(&mut Rng::new(14));
    let leg = driven_leg(
        &numbers,
        Element::random(&mut Rng::new(1)),
        Element::random(&mut Rng::new(2)),
    );
    assert_eq!(DrivenLeg::JOINTS, ["hip", "knee"]);
    assert_eq!(
        (leg.joint_name(0), leg.joint_name(1)),
        (Some("hip"), Some("knee"))
    );
    assert_eq!(
        (leg.joint_index("knee"), leg.joint_index("ankle")),
        (Some(1), None)
    );
    assert_eq!(
        (leg.inputs(), leg.input_joint(0), leg.input_joint(1)),
        (2, 0, 1)
    );
    assert_eq!(
        (
            DrivenThreeChain::JOINTS.len(),
            driven_three_chain(
                &random_three_chain(&mut Rng::new(3)),
                Element::random(&mut Rng::new(4)),
                Element::random(&mut Rng::new(5))
            )
            .joint_name(2)
        ),
        (3, Some("ankle"))
    );

    let chain = model_core::ChainParameters {
        gravity: 9.81,
        segments: vec![
            model_core::SegmentParameters {
                name: "thigh".into(),
                length: 0.45,
                mass: 8.0,
                com: 0.2,
                inertia: 0.45,
            },
            model_core::SegmentParameters {
                name: "shank".into(),
                length: 0.43,
                mass: 3.5,
                com: 0.19,
                inertia: 0.18,
            },
        ],
    };
    let knee = JointParameters {
        name: "knee".into(),
        damping: 0.05,
        stiffness: 2.0,
        rest: 0.1,
    };
    let leg = DrivenLeg::from_chain_and_joints(&chain, std::slice::from_ref(&knee))
        .expect("valid joints");
    let p = leg.params();
    assert_eq!(
        (p.c_knee, p.k_knee, p.r_knee, p.c_hip, p.k_hip, p.r_hip),
        (0.05, 2.0, 0.1, 0.0, 0.0, 0.0)
    );
    let unknown = DrivenLeg::from_chain_and_joints(&chain, &[JointParameters::none("ankle")]);
    assert_eq!(
        unknown.unwrap_err().to_string(),
        "the model has no joint `ankle` with elements (its joints: hip, knee)"
    );
    let negative = JointParameters {
        damping: -1.0,
        ..knee
    };
    assert_eq!(
        DrivenLeg::from_chain_and_joints(&chain, &[negative])
            .unwrap_err()
            .to_string(),
        "joint `knee` damping (N m s/rad) = -1 is out of range: zero or a positive number"
    );
}
