//! Model files through the CLI: the declaration `limb equations --model FILE --format
//! rust` prints reads back through the macro's own parser and validator to the same
//! equations, and the flags that do not apply to a model file are refused.

use crate::common::limb;
use model_symbolic::equations::printed_equations;
use model_symbolic::macro_source::{macro_body, type_name};
use model_symbolic::{derive, ChainSpec, Expr, InertiaReference, JointSpec, Symbol};

/// The equations (name, text) the macro derives from a declaration body.
fn equations_of_declaration(body: &str) -> Vec<(String, String)> {
    let decl: model_macros_core::ast::ModelDecl =
        syn::parse_str(body).unwrap_or_else(|e| panic!("the declaration parses: {e}\n{body}"));
    let validated = model_macros_core::validate::validate(&decl)
        .unwrap_or_else(|e| panic!("the declaration validates: {e}\n{body}"));
    printed_equations(&derive(&validated.spec))
        .into_iter()
        .map(|e| (e.name, e.text))
        .collect()
}

fn equations_of(spec: &ChainSpec) -> Vec<(String, String)> {
    printed_equations(&derive(spec))
        .into_iter()
        .map(|e| (e.name, e.text))
        .collect()
}

/// A three-segment chain with an inertia about the centre of mass, a literal length and
/// elements at two of its joints: every kind of declaration the printer writes.
fn varied_chain() -> ChainSpec {
    let p = |s: &str| Some(Expr::sym(Symbol::param(s)));
    let mut spec = ChainSpec::generic(3);
    spec.name = "leg with foot".into();
    for (seg, name) in spec.segments.iter_mut().zip(["thigh", "shank", "foot"]) {
        seg.name = name.into();
    }
    spec.segments[2].inertia_reference = InertiaReference::CentreOfMass;
    spec.segments[2].length = Expr::float(0.26);
    spec.joints = vec![
        JointSpec {
            name: "hip".into(),
            segment: 0,
            torque: true,
            damping: None,
            stiffness: p("k_hip"),
            rest: p("r_hip"),
        },
        JointSpec {
            name: "knee".into(),
            segment: 1,
            torque: false,
            damping: p("c_knee"),
            stiffness: None,
            rest: None,
        },
    ];
    spec
}

#[test]
fn the_printed_declaration_derives_the_same_equations() {
    for spec in [
        ChainSpec::generic(1),
        ChainSpec::generic(2),
        ChainSpec::generic(2).with_elements_at_every_joint(),
        varied_chain(),
    ] {
        let body = macro_body(&spec, &type_name(&spec.name), &spec.name);
        let back = equations_of_declaration(&body);
        let here = equations_of(&spec);
        assert!(!here.is_empty());
        assert_eq!(back, here, "{body}");
    }
}

#[test]
fn format_rust_needs_a_model_file() {
    let (code, _, stderr) = limb(&["equations", "--format", "rust"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("give --model FILE"), "{stderr}");
}

#[test]
fn a_model_does_not_take_a_population() {
    let dir = crate::common::scratch("model-population");
    let path = dir.join("leg.toml");
    std::fs::write(&path, "name = \"leg\"\n").unwrap();
    let (code, _, stderr) = limb(&[
        "modes",
        "--model",
        path.to_str().unwrap(),
        "--population",
        "german",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("--model gives the segments; --population does not apply"),
        "{stderr}"
    );
}

#[test]
fn theta_lists_conflict_with_the_pair_flags() {
    let (code, _, stderr) = limb(&[
        "simulate",
        "--theta",
        "9deg,9deg",
        "--theta1",
        "9deg",
        "--t-end",
        "1s",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--theta"), "{stderr}");
}

#[test]
fn theta_lists_run_the_paper_leg_like_the_pair_flags() {
    let pair = limb(&[
        "gait", "--json", "--theta1", "12deg", "--theta2", "8deg", "--omega1", "0rad/s",
        "--omega2", "0.2rad/s", "--t-end", "5s",
    ]);
    let list = limb(&[
        "gait",
        "--json",
        "--theta",
        "12deg,8deg",
        "--omega",
        "0rad/s,0.2rad/s",
        "--t-end",
        "5s",
    ]);
    assert_eq!(pair.0, 0, "{}", pair.2);
    assert_eq!(list.0, 0, "{}", list.2);
    // The same run, recorded under the command line that asked for it.
    let without_meta = |text: &str| {
        let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
        v.as_object_mut().unwrap().remove("meta");
        v
    };
    assert_eq!(without_meta(&pair.1), without_meta(&list.1));
    let (code, _, stderr) = limb(&["gait", "--theta", "12deg,8deg,1deg", "--t-end", "5s"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("3 values given, the model has 2 segments"),
        "{stderr}"
    );
}

fn json(args: &[&str]) -> serde_json::Value {
    let (code, stdout, stderr) = limb(args);
    assert_eq!(code, 0, "{args:?}: {stderr}");
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{args:?}: {e}\n{stdout}"))
}

#[test]
fn modes_of_the_paper_leg_file_are_the_bulgarian_legs() {
    let v = json(&["modes", "--model", "paper-leg", "--json"]);
    let entries = v["populations"].as_array().unwrap();
    assert_eq!(entries.len(), 1);
    assert_eq!(entries[0]["name"], "paper leg");
    let modes = entries[0]["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 2);
    // The file holds Table 1's Bulgarian leg under the paper's inertia (Eq. 32).
    let table = json(&["modes", "--population", "bulgarian", "--json"]);
    let bulgarian = table["populations"][0]["modes"].as_array().unwrap();
    for (m, b) in modes.iter().zip(bulgarian) {
        let (w, wb) = (
            m["omega_rad_s"].as_f64().unwrap(),
            b["omega_rad_s"].as_f64().unwrap(),
        );
        assert!((w - wb).abs() < 1e-9 * wb, "{w} against {wb}");
        let shape = m["shape"].as_array().unwrap();
        assert_eq!(shape.len(), 2);
        assert_eq!(shape[0].as_f64(), Some(1.0));
        assert_eq!(shape[1], m["amplitude_ratio"]);
    }
    assert!(modes[0]["omega_rad_s"].as_f64() < modes[1]["omega_rad_s"].as_f64());
}

#[test]
fn simulate_with_a_model_writes_the_contract_and_conserves_energy() {
    let v = json(&[
        "simulate",
        "--model",
        "paper-leg",
        "--format",
        "json",
        "--out",
        "-",
        "--t-end",
        "5s",
        "--theta",
        "20deg,10deg",
        "--omega",
        "0rad/s,0rad/s",
    ]);
    // The trajectory's columns, beside the `meta` and `units` every JSON output has.
    let keys: Vec<&str> = v
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .filter(|k| !["meta", "units"].contains(k))
        .collect();
    let mut expected = vec!["t", "theta1", "theta2", "omega1", "omega2", "energy"];
    let mut sorted = keys.clone();
    sorted.sort_unstable();
    expected.sort_unstable();
    assert_eq!(sorted, expected, "{keys:?}");
    assert!((v["theta1"][0].as_f64().unwrap() - 20f64.to_radians()).abs() < 1e-15);
    let energy: Vec<f64> = v["energy"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_f64().unwrap())
        .collect();
    // Released from rest at (20 deg, 10 deg): H(0) - V(hanging) = (m1 C1 + m2 L1) g (1 - cos 20 deg) + m2 C2 g (1 - cos 10 deg).
    let (g, m1, c1, l1, m2, c2) = (9.8, 11.0, 0.21114, 0.51, 3.3, 0.165912);
    let scale = (m1 * c1 + m2 * l1) * g * (1.0 - 20f64.to_radians().cos())
        + m2 * c2 * g * (1.0 - 10f64.to_radians().cos());
    let drift = energy
        .iter()
        .map(|e| (e - energy[0]).abs())
        .fold(0.0, f64::max)
        / scale;
    assert!(drift < 1e-9, "relative drift {drift}");
}

#[test]
fn a_knee_damper_in_the_file_does_negative_work() {
    let v = json(&[
        "gait",
        "--model",
        "paper-leg-knee-damper",
        "--json",
        "--t-end",
        "10s",
    ]);
    let work = v["knee_work_j"].as_f64().expect("the knee's work");
    assert!(work < 0.0, "a damper only takes energy: {work} J");
    assert_eq!(v["population"], "paper leg with knee damper");
    assert!(v["max_energy_drift"].as_f64().unwrap() < 1e-8);
}

#[test]
fn chaos_and_fit_run_on_a_model_file() {
    let v = json(&["chaos", "--model", "paper-leg", "--json", "--t-end", "20s"]);
    assert!(v["lyapunov_max_per_s"].is_f64());
    assert_eq!(v["leg"], "paper leg");
    let (code, stdout, stderr) = limb(&[
        "fit",
        "--model",
        "paper-leg",
        "--step-length",
        "0.30m",
        "--cadence",
        "84/min",
        "--starts",
        "1",
    ]);
    assert!(code == 0 || code == 3, "{stderr}");
    assert!(stdout.contains("paper leg"), "{stdout}");
}

#[test]
fn state_lists_must_fit_the_model() {
    let (code, _, stderr) = limb(&["gait", "--model", "paper-leg", "--theta", "1deg,2deg,3deg"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("3 values given, the model has 2 segments"),
        "{stderr}"
    );
    let (code, _, stderr) = limb(&[
        "simulate",
        "--model",
        "paper-leg",
        "--damping",
        "knee=1Nms/rad",
    ]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("the model file declares its joints' dampers and springs"),
        "{stderr}"
    );
}

/// A three-segment file runs through the runtime model: the simulate contract with
/// theta1..theta3 and omega1..omega3, energy conserved, and the gait read off segment 1.
#[test]
fn a_three_segment_file_simulates_with_state_lists() {
    let v = json(&[
        "simulate",
        "--model",
        "leg-with-foot",
        "--format",
        "json",
        "--out",
        "-",
        "--t-end",
        "20s",
        "--theta",
        "20deg,10deg,0deg",
        "--omega",
        "0rad/s,0rad/s,0rad/s",
    ]);
    let mut keys: Vec<&str> = v
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .filter(|k| !["meta", "units"].contains(k))
        .collect();
    keys.sort_unstable();
    let mut expected = vec![
        "t", "theta1", "theta2", "theta3", "omega1", "omega2", "omega3", "energy",
    ];
    expected.sort_unstable();
    assert_eq!(keys, expected);
    assert!((v["theta2"][0].as_f64().unwrap() - 10f64.to_radians()).abs() < 1e-15);
    assert_eq!(v["theta3"][0].as_f64(), Some(0.0));
    let energy: Vec<f64> = v["energy"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_f64().unwrap())
        .collect();
    // Energy is conserved: the spread of H over 20 s against the energy of the release
    // above the hanging rest, which is at least that of a 20 deg thigh swing of the
    // thigh's own mass (11 kg, C1 = 0.211 m): 11 * 9.8 * 0.211 * (1 - cos 20 deg) J.
    let floor = 11.0 * 9.8 * 0.211 * (1.0 - 20f64.to_radians().cos());
    let spread = energy.iter().fold(f64::MIN, |a, &e| a.max(e))
        - energy.iter().fold(f64::MAX, |a, &e| a.min(e));
    assert!(spread / floor < 1e-9, "energy spread {spread} J");

    let g = json(&[
        "gait",
        "--model",
        "leg-with-foot",
        "--json",
        "--t-end",
        "20s",
        "--theta",
        "20deg,10deg,0deg",
        "--omega",
        "0rad/s,0rad/s,0rad/s",
    ]);
    assert!(g["half_period_s"].as_f64().unwrap() > 0.3);
}

/// `limb modes --model FILE --json`: one entry named after the model, N modes slow
/// first, each shape relative to segment 1.
#[test]
fn modes_of_a_three_segment_file_have_three_shapes() {
    let v = json(&["modes", "--model", "arm", "--json"]);
    let entries = v["populations"].as_array().unwrap();
    assert_eq!(entries.len(), 1);
    assert_eq!(entries[0]["name"], "arm");
    let modes = entries[0]["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 3);
    let omegas: Vec<f64> = modes
        .iter()
        .map(|m| m["omega_rad_s"].as_f64().unwrap())
        .collect();
    assert!(omegas.windows(2).all(|w| w[0] < w[1]), "{omegas:?}");
    for m in modes {
        let shape = m["shape"].as_array().unwrap();
        assert_eq!(shape.len(), 3);
        assert_eq!(shape[0].as_f64(), Some(1.0));
    }
    // The slowest mode of a hanging chain swings every segment the same way.
    let slow = modes[0]["shape"].as_array().unwrap();
    assert!(slow.iter().all(|a| a.as_f64().unwrap() > 0.0), "{slow:?}");
}

/// `limb control --model` actuates the file's leg where asked (the paper-leg file has no
/// joints) and finds the compiled leg's stride: the file is Table 1's Bulgarian leg.
#[test]
fn control_actuates_a_passive_model_file_and_matches_the_compiled_leg() {
    let target = ["--step-length", "0.70m", "--cadence", "110/min", "--json"];
    let file = json(&[&["control", "--model", "paper-leg"][..], &target[..]].concat());
    let compiled = json(&[&["control"][..], &target[..]].concat());
    assert_eq!(file["status"], "optimal");
    let (a, b) = (
        file["effort_n2m2s"].as_f64().unwrap(),
        compiled["effort_n2m2s"].as_f64().unwrap(),
    );
    assert!((a - b).abs() <= 1e-9 * b, "{a} against {b}");
    // A knee damper takes energy: the hip's positive work per stride exceeds its
    // negative work.
    let damped = json(&[
        "control",
        "--model",
        "paper-leg-knee-damper",
        "--step-length",
        "0.6m",
        "--cadence",
        "100/min",
        "--json",
    ]);
    assert_eq!(damped["status"], "optimal");
    let plus = damped["hip_positive_work_j"].as_f64().unwrap();
    let minus = damped["hip_negative_work_j"].as_f64().unwrap();
    assert!(plus > -minus, "{plus} J against {minus} J");
}

/// An arm speaks of its own segments and joints: `gait` and `chaos` on the shipped arm
/// (shoulder, elbow, wrist) name the upper arm whose swing they read, and say nothing
/// of a thigh or a knee, which it does not have; `modes --json` names the segments of
/// each shape; the paper's leg still reports its knee.
#[test]
fn an_arm_report_has_no_thigh_and_no_knee() {
    let (code, out, err) = limb(&["gait", "--model", "arm", "--theta", "20deg,10deg,5deg"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("turning points of the upper_arm"), "{out}");
    for word in ["thigh", "knee", "hyperext"] {
        assert!(
            !out.contains(word),
            "`{word}` in the arm's gait report:\n{out}"
        );
    }
    let (code, out, err) = limb(&["chaos", "--model", "arm", "--t-end", "2s"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("arm, inertia as in the model file, free joints"),
        "{out}"
    );
    assert!(!out.contains("knee"), "{out}");
    let (code, out, err) = limb(&["modes", "--model", "arm", "--json"]);
    assert_eq!(code, 0, "{err}");
    let json: serde_json::Value = serde_json::from_str(&out).expect("modes JSON");
    let names = serde_json::json!(["upper_arm", "forearm", "hand"]);
    assert_eq!(json["populations"][0]["segments"], names, "{out}");
    assert_eq!(json["meta"]["model"]["segments"], names, "{out}");
    let (code, out, err) = limb(&["gait"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("turning points of the thigh"), "{out}");
    assert!(
        out.contains("knee hyperextended (theta2 > theta1)"),
        "{out}"
    );
}
