//! `limb equations` and `limb modes` as a user runs them: the JSON contract, the table,
//! the paper's Bulgarian values, and clear errors with the bad-input exit code.

use crate::common::limb;

#[test]
fn modes_json_follows_the_contract() {
    let (code, stdout, stderr) = limb(&["modes", "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("valid JSON");
    let pops = v["populations"].as_array().expect("populations list");
    let names: Vec<&str> = pops.iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["bulgarian", "russian", "german", "us-american"]);
    for p in pops {
        assert_eq!(p["inertia"], "paper");
        let modes = p["modes"].as_array().unwrap();
        assert_eq!(modes.len(), 2);
        let slow = modes[0]["omega_rad_s"].as_f64().unwrap();
        let fast = modes[1]["omega_rad_s"].as_f64().unwrap();
        assert!(slow < fast, "slow mode first");
        for m in modes {
            let omega = m["omega_rad_s"].as_f64().unwrap();
            let period = m["period_s"].as_f64().unwrap();
            let half = m["half_period_s"].as_f64().unwrap();
            assert!((period - 2.0 * std::f64::consts::PI / omega).abs() < 1e-12 * period);
            assert!((half - period / 2.0).abs() < 1e-12 * period);
            assert!(m["amplitude_ratio"].is_f64());
        }
        for key in ["omega_rad_s", "amplitude_ratio"] {
            assert!(p["paper_approximation"][key].is_f64());
            assert!(p["paper_printed"][key].is_f64());
        }
    }
    // The paper's approximation reproduces the Bulgarian Eq. 38 (4.709 rad/s, 1.618) to 0.1 %.
    let bg = &pops[0];
    let w = bg["paper_approximation"]["omega_rad_s"].as_f64().unwrap();
    let r = bg["paper_approximation"]["amplitude_ratio"]
        .as_f64()
        .unwrap();
    assert!(
        (w / 4.709 - 1.0).abs() < 1e-3 && (r / 1.618 - 1.0).abs() < 1e-3,
        "omega {w}, r {r}"
    );
}

#[test]
fn modes_table_names_units_and_the_verdict() {
    let (code, stdout, _) = limb(&["modes", "--population", "german", "--inertia", "rigid"]);
    assert_eq!(code, 0);
    assert!(stdout.contains("omega [rad/s]") && stdout.contains("period [s]"));
    assert!(stdout.contains("rigid"));
    assert!(
        stdout.contains("NOT reproduced"),
        "the German Eq. 38 values do not follow from Table 1:\n{stdout}"
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let (code, _, stderr) = limb(&["modes", "--population", "martian"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("martian") && stderr.contains("bulgarian"),
        "{stderr}"
    );
    let (code, _, stderr) = limb(&["modes", "--data", "/nonexistent/table.toml"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("/nonexistent/table.toml"));
    let (code, _, _) = limb(&["equations", "--segments", "0"]);
    assert_eq!(code, 2);
}

#[test]
fn equations_in_three_formats() {
    let (code, text, _) = limb(&["equations"]);
    assert_eq!(code, 0);
    assert!(text.contains("Delta0 = ") && text.contains("a6 = "));
    let (code, latex, _) = limb(&["equations", "--format", "latex"]);
    assert_eq!(code, 0);
    assert!(latex.contains("\\begin{align*}") && latex.contains("\\Delta_{0}"));
    let (code, json, _) = limb(&["equations", "--format", "json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v["equations"]
        .as_array()
        .unwrap()
        .iter()
        .any(|e| e["name"] == "a1"));
    let (code, chain, _) = limb(&["equations", "--segments", "3"]);
    assert_eq!(code, 0);
    assert!(chain.contains("M[3][3] = I3"));
}

/// With `--elements`, the generalised forces of the joint torques by virtual work
/// (Q1 = tau_hip - tau_knee, Q2 = tau_knee for the leg) and their Jacobian.
#[test]
fn equations_with_joint_elements() {
    let (code, text, _) = limb(&["equations", "--elements"]);
    assert_eq!(code, 0);
    assert!(text.contains("# generalised_forces"), "{text}");
    assert!(text.contains("tau_knee = k_knee*r_knee + k_knee*theta1 - k_knee*theta2 + c_knee*omega1 - c_knee*omega2 + u_knee"), "{text}");
    assert!(
        text.contains("u_hip - u_knee\n") || text.contains("+ u_hip - u_knee\nQ2"),
        "{text}"
    );
    assert!(
        text.contains("theta1'' = a1 - a2*omega1^2 - a3*omega2^2 + b1"),
        "{text}"
    );
    assert!(text.contains("d(theta1'')/d(u_hip) = I2/Delta0"), "{text}");
    assert!(
        text.contains("#   u_hip: torque input at joint `hip`"),
        "{text}"
    );
    let (code, chain, _) = limb(&["equations", "--segments", "3", "--elements"]);
    assert_eq!(code, 0);
    assert!(chain.contains("Q3 = "), "{chain}");
    assert!(chain.contains("d(f2)/d(u_joint3) = -1"), "{chain}");
    let (_, passive, _) = limb(&["equations"]);
    assert!(!passive.contains("generalised_forces"));
}

#[test]
fn modes_of_an_individual_follow_the_contract() {
    let (code, stdout, stderr) = limb(&[
        "modes", "--height", "180cm", "--mass", "78kg", "--sex", "male", "--bsp", "de-leva",
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let pops = v["populations"].as_array().unwrap();
    assert_eq!(pops.len(), 1);
    assert_eq!(pops[0]["name"], "individual");
    assert!(pops[0]["modes"][0]["omega_rad_s"].as_f64().unwrap() > 3.0);
    assert!(v["individual"]["sagittal_swing_radius"]
        .as_str()
        .unwrap()
        .contains("TRANSVERSE"));
    // Winter's table has no longitudinal moment, which the paper's convention needs.
    let (code, _, stderr) = limb(&[
        "modes", "--height", "180cm", "--mass", "78kg", "--sex", "male", "--bsp", "winter",
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("rigid"), "{stderr}");
    let (code, _, stderr) = limb(&[
        "modes", "--height", "180", "--mass", "78kg", "--sex", "male",
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("unit"), "{stderr}");
}
