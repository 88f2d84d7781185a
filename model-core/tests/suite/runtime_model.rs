//! The runtime model's Jacobians against finite differences of its accelerations, its
//! joints and inputs, and the typed errors of bad parameter values.

use model_core::model::chain::ParameterError;
use model_core::model::runtime::{RuntimeModel, RuntimeModelError};
use model_core::{Driven, Dynamics};
use model_symbolic::{ChainSpec, Expr, JointSpec};

/// Values for `ChainSpec::generic(n)` (and its joints `joint1..`): limb-like segments
/// that differ from each other, and elements of every kind at every joint.
fn values(n: usize, elements: bool) -> Vec<(String, f64)> {
    let mut v = vec![("g".to_string(), 9.81)];
    for i in 1..=n {
        let k = i as f64;
        let (l, m) = (0.5 - 0.07 * k, 9.0 / k);
        let c = (0.4 + 0.03 * k) * l;
        v.extend([
            (format!("L{i}"), l),
            (format!("m{i}"), m),
            (format!("C{i}"), c),
            (format!("I{i}"), m * c * c + 0.08 * m * l * l),
        ]);
        if elements {
            v.extend([
                (format!("c_joint{i}"), 0.3 * k),
                (format!("k_joint{i}"), 4.0 + k),
                (format!("r_joint{i}"), 0.1 - 0.05 * k),
            ]);
        }
    }
    v
}

fn model(n: usize, elements: bool) -> RuntimeModel {
    let spec = ChainSpec::generic(n);
    let spec = if elements {
        spec.with_elements_at_every_joint()
    } else {
        spec
    };
    RuntimeModel::new(&spec, &values(n, elements)).expect("a model")
}

/// d x'/d x and d x'/d u by central differences of the driven accelerations.
fn finite_differences(
    model: &RuntimeModel,
    q: &[f64],
    w: &[f64],
    u: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let (n, m) = (model.dof(), model.inputs());
    let rhs = |x: &[f64], u: &[f64]| {
        let mut acc = vec![0.0; n];
        model.driven_accelerations(&x[..n], &x[n..], u, &mut acc);
        x[n..].iter().copied().chain(acc).collect::<Vec<f64>>()
    };
    let x: Vec<f64> = q.iter().chain(w).copied().collect();
    let h = 1e-6;
    let mut jac_x = vec![0.0; 4 * n * n];
    for k in 0..2 * n {
        let (mut plus, mut minus) = (x.clone(), x.clone());
        plus[k] += h;
        minus[k] -= h;
        let (fp, fm) = (rhs(&plus, u), rhs(&minus, u));
        for i in 0..2 * n {
            jac_x[i * 2 * n + k] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut jac_u = vec![0.0; 2 * n * m];
    for k in 0..m {
        let (mut plus, mut minus) = (u.to_vec(), u.to_vec());
        plus[k] += h;
        minus[k] -= h;
        let (fp, fm) = (rhs(&x, &plus), rhs(&x, &minus));
        for i in 0..2 * n {
            jac_u[i * m + k] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    (jac_x, jac_u)
}

/// Both Jacobians, explicit (N = 1, 2) and from their parts (N = 3, 4), with and
/// without joint elements, at states away from rest, match central differences to
/// 1e-7 of their scale (the differences' own error is about h^2 = 1e-12 times the
/// third derivative, and 1e-16 / h of rounding).
#[test]
fn jacobians_match_finite_differences() {
    for (n, elements) in (1..=4).flat_map(|n| [(n, false), (n, true)]) {
        let model = model(n, elements);
        let q: Vec<f64> = (0..n).map(|i| 0.5 - 0.3 * i as f64).collect();
        let w: Vec<f64> = (0..n).map(|i| 1.1 - 0.9 * i as f64).collect();
        let u: Vec<f64> = (0..model.inputs()).map(|k| 2.0 - 1.5 * k as f64).collect();
        let (m_inputs, dim) = (model.inputs(), 2 * n);
        let mut jac_x = vec![f64::NAN; dim * dim];
        let mut jac_u = vec![f64::NAN; dim * m_inputs];
        model.driven_jacobians(&q, &w, &u, &mut jac_x, &mut jac_u);
        let (fd_x, fd_u) = finite_differences(&model, &q, &w, &u);
        for (what, got, want) in [("x", &jac_x, &fd_x), ("u", &jac_u, &fd_u)] {
            let scale = want.iter().fold(1.0f64, |s, x| s.max(x.abs()));
            for (k, (g, f)) in got.iter().zip(want.iter()).enumerate() {
                assert!(
                    (g - f).abs() <= 1e-7 * scale,
                    "N = {n}, elements {elements}: d x'/d {what} entry {k}: {g} vs {f}"
                );
            }
        }
        // The state Jacobian without inputs is the driven one at u = 0.
        let zero = vec![0.0; m_inputs];
        model.driven_jacobians(&q, &w, &zero, &mut jac_x, &mut jac_u);
        let mut passive = vec![f64::NAN; dim * dim];
        model.state_jacobian(&q, &w, &mut passive);
        assert_eq!(passive, jac_x, "N = {n}");
    }
}

/// Inputs are numbered proximal first and name their joints; the joint torques are
/// tau_j = u_j - c_j phi_j' - k_j (phi_j - r_j) on the relative angles.
#[test]
fn joints_inputs_and_torques_follow_the_spec() {
    let model = model(3, true);
    let v = values(3, true);
    let value = |name: &str| v.iter().find(|(n, _)| n == name).unwrap().1;
    assert_eq!(model.inputs(), 3);
    assert_eq!(
        (0..3).map(|k| model.input_joint(k)).collect::<Vec<_>>(),
        [0, 1, 2]
    );
    assert_eq!(model.joint_name(1), Some("joint2"));
    assert_eq!(model.joint_index("joint3"), Some(2));
    let (q, w, u) = ([0.3, -0.1, 0.2], [0.5, -0.4, 1.0], [1.5, -2.0, 0.25]);
    let mut tau = [0.0; 3];
    model.joint_torques(&q, &w, &u, &mut tau);
    for j in 0..3 {
        let (phi, rate) = if j == 0 {
            (q[0], w[0])
        } else {
            (q[j] - q[j - 1], w[j] - w[j - 1])
        };
        let name = format!("joint{}", j + 1);
        let want = u[j]
            - value(&format!("c_{name}")) * rate
            - value(&format!("k_{name}")) * (phi - value(&format!("r_{name}")));
        assert!(
            (tau[j] - want).abs() <= 1e-14 * want.abs().max(1.0),
            "{j}: {} vs {want}",
            tau[j]
        );
    }
    // A chain without elements has free hinges: no inputs, no names, no torques.
    let free = model_free_three();
    assert_eq!(free.inputs(), 0);
    assert_eq!(free.joint_name(0), None);
    let mut tau = [f64::NAN; 3];
    free.joint_torques(&q, &w, &[], &mut tau);
    assert_eq!(tau, [0.0; 3]);
    assert_eq!(free.segment_names(), ["segment1", "segment2", "segment3"]);
    assert_eq!(free.name(), "Chain3");
    assert_eq!(free.mechanics().dof, 3);
}

fn model_free_three() -> RuntimeModel {
    model(3, false)
}

/// Shared by reference across threads (rayon), cloned, printed.
#[test]
fn a_runtime_model_is_send_sync_clone_and_debug() {
    fn assert_traits<T: Send + Sync + Clone + std::fmt::Debug>() {}
    assert_traits::<RuntimeModel>();
    let model = model(3, true);
    let copy = model.clone();
    let printed = format!("{copy:?}");
    assert!(
        printed.contains("Chain3") && printed.contains("k_joint2"),
        "{printed}"
    );
    // Evaluations on several threads at once give the same numbers as on one.
    let (q, w) = ([0.2, 0.1, -0.3], [0.4, 0.0, -0.6]);
    let mut want = [0.0; 3];
    model.accelerations(&q, &w, &mut want);
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| {
                let mut acc = [0.0; 3];
                for _ in 0..1000 {
                    model.accelerations(&q, &w, &mut acc);
                    assert_eq!(acc, want);
                }
            });
        }
    });
}

fn err(spec: &ChainSpec, values: &[(String, f64)]) -> RuntimeModelError {
    RuntimeModel::new(spec, values).expect_err("bad values")
}

fn with(values: &[(String, f64)], name: &str, value: f64) -> Vec<(String, f64)> {
    values
        .iter()
        .map(|(n, v)| (n.clone(), if n == name { value } else { *v }))
        .collect()
}

#[test]
fn bad_values_are_typed_errors_naming_the_parameter() {
    let spec = ChainSpec::generic(2);
    let good = values(2, false);
    assert!(RuntimeModel::new(&spec, &good).is_ok());

    let missing: Vec<_> = good.iter().filter(|(n, _)| n != "C2").cloned().collect();
    let e = err(&spec, &missing);
    assert_eq!(
        e,
        RuntimeModelError::Missing {
            model: "Chain2".into(),
            name: "C2".into()
        }
    );
    assert!(e.to_string().contains("`C2`"), "{e}");

    let mut unknown = good.clone();
    unknown.push(("k_knee".into(), 3.0));
    let e = err(&spec, &unknown);
    assert!(
        matches!(&e, RuntimeModelError::Unknown { name, known, .. } if name == "k_knee" && known.contains("L1")),
        "{e:?}"
    );
    assert!(e.to_string().contains("`k_knee`"), "{e}");

    let mut twice = good.clone();
    twice.push(("m1".into(), 3.0));
    assert_eq!(
        err(&spec, &twice),
        RuntimeModelError::Duplicate { name: "m1".into() }
    );

    let e = err(&spec, &with(&good, "I1", f64::NAN));
    assert!(
        matches!(&e, RuntimeModelError::NotFinite { name, .. } if name == "I1"),
        "{e:?}"
    );

    let e = err(&spec, &with(&good, "m2", -1.0));
    assert!(
        matches!(&e, RuntimeModelError::OutOfRange(ParameterError::OutOfRange { field, value, .. })
            if field.contains("segment2") && field.contains("mass") && *value == -1.0),
        "{e:?}"
    );
    let e = err(&spec, &with(&good, "C1", 0.9));
    assert!(
        matches!(&e, RuntimeModelError::OutOfRange(ParameterError::OutOfRange { field, .. })
            if field.contains("segment1") && field.contains("centre of mass")),
        "{e:?}"
    );
    assert!(
        e.to_string().contains("between 0 and the segment length"),
        "{e}"
    );
    let e = err(&spec, &with(&good, "I2", 1e-4));
    assert!(e.to_string().contains("parallel-axis"), "{e}");
    let e = err(&spec, &with(&good, "g", 0.0));
    assert!(e.to_string().contains("gravity"), "{e}");

    let elements = ChainSpec::generic(2).with_elements_at_every_joint();
    let e = err(&elements, &with(&values(2, true), "c_joint2", -0.1));
    assert!(e.to_string().contains("joint `joint2` damping"), "{e}");

    let mut empty = ChainSpec::generic(1);
    empty.segments.clear();
    assert_eq!(
        err(&empty, &[("g".into(), 9.81)]),
        RuntimeModelError::NoSegments {
            model: "Chain1".into()
        }
    );
}

/// A chain whose numbers are literal in the spec needs no values, and reads them from
/// the spec: a compound pendulum with a literal moment about its centre of mass.
#[test]
fn literal_numbers_need_no_values() {
    let mut spec = ChainSpec::generic(1);
    spec.gravity = Expr::float(9.81);
    let s = &mut spec.segments[0];
    s.length = Expr::float(0.8);
    s.mass = Expr::float(2.0);
    s.com = Expr::float(0.4);
    s.inertia = Expr::float(0.1);
    s.inertia_reference = model_symbolic::InertiaReference::CentreOfMass;
    spec.joints = vec![JointSpec {
        name: "shoulder".into(),
        segment: 0,
        torque: false,
        damping: Some(Expr::float(0.5)),
        stiffness: None,
        rest: None,
    }];
    let model = RuntimeModel::new(&spec, &[]).expect("a literal chain");
    // theta'' = -(m g C sin theta + c w) / (I_cm + m C^2).
    let (q, w) = (0.3f64, 0.7);
    let mut acc = [0.0];
    model.accelerations(&[q], &[w], &mut acc);
    let want = -(2.0 * 9.81 * 0.4 * q.sin() + 0.5 * w) / (0.1 + 2.0 * 0.4 * 0.4);
    assert!(
        (acc[0] - want).abs() <= 1e-14 * want.abs(),
        "{} vs {want}",
        acc[0]
    );
    assert_eq!(model.joint_name(0), Some("shoulder"));
    assert_eq!(model.inputs(), 0);
    let e = err(&spec, &[("g".into(), 9.81)]);
    assert!(
        matches!(&e, RuntimeModelError::Unknown { known, .. } if known == "none"),
        "{e:?}"
    );
}

/// Every shipped model file becomes a runtime model with its segments and joints, and
/// the leg with a foot, released from theta = (20, 10, 0) deg, conserves its energy to
/// 1e-9 over 20 s (DOP853, rtol = atol = 1e-10).
#[test]
fn the_shipped_model_files_run() {
    use model_core::data::model_file::{shipped, ModelFile};
    use model_core::integrate::Method;
    use model_core::simulate::{simulate, SimulationOptions};
    for shipped in shipped() {
        let file = ModelFile::shipped(shipped.name).expect("a shipped file");
        let model = RuntimeModel::new(&file.spec, &file.values)
            .unwrap_or_else(|e| panic!("{}: {e}", shipped.name));
        assert_eq!(
            model.segment_names(),
            file.segment_names,
            "{}",
            shipped.name
        );
        let joints: Vec<String> = (0..model.dof())
            .filter_map(|j| model.joint_name(j).map(str::to_string))
            .collect();
        assert_eq!(joints, file.joint_names, "{}", shipped.name);
    }
    let file = ModelFile::shipped("leg-with-foot").expect("the leg with a foot");
    let model = RuntimeModel::new(&file.spec, &file.values).expect("a model");
    assert_eq!(model.dof(), 3);
    let x0 = [20f64.to_radians(), 10f64.to_radians(), 0.0, 0.0, 0.0, 0.0];
    let options = SimulationOptions::default().with_method(Method::Dop853 {
        rtol: 1e-10,
        atol: 1e-10,
    });
    let run = simulate(&model, &x0, 20.0, &options).expect("a run");
    assert!(run.energy.max_drift <= 1e-9, "{:?}", run.energy);
    assert!(run.energy.scale_j > 1.0, "{:?}", run.energy);
}
