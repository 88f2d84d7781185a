//! `limb fit` as a user runs it: the JSON contract and exit codes for a reachable and an
//! unreachable target, the fitted state checked with `limb gait --swings N`, and bad
//! input refused with exit code 2.

use crate::common::limb;

#[test]
fn a_reachable_target_is_reached_and_checks_out_with_limb_gait() {
    let (code, stdout, stderr) = limb(&[
        "fit",
        "--step-length",
        "30cm",
        "--cadence",
        "5040/h",
        "--json",
        "--starts",
        "4",
    ]);
    assert_eq!(code, 0, "{stderr}\n{stdout}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["status"], "reached");
    for key in ["theta1_rad", "theta2_rad", "omega1_rad_s", "omega2_rad_s"] {
        assert!(v["initial_state"][key].is_f64(), "{key}");
    }
    for key in ["step_length_m", "cadence_steps_per_min", "half_period_s"] {
        assert!(v["achieved"][key].is_f64(), "{key}");
    }
    assert!(v["residuals"]["step_length"].as_f64().unwrap().abs() < 1e-6);
    assert!(v["residuals"]["cadence"].as_f64().unwrap().abs() < 1e-6);
    assert!(v["iterations"].is_u64() && v["solve_ms"].is_f64());
    // The fitted state, run through `limb gait --swings 4`, gives the target gait.
    let s = &v["initial_state"];
    let arg = |k: &str, unit: &str| format!("{}{unit}", s[k].as_f64().unwrap());
    let (t1, t2, w1, w2) = (
        arg("theta1_rad", "rad"),
        arg("theta2_rad", "rad"),
        arg("omega1_rad_s", "rad/s"),
        arg("omega2_rad_s", "rad/s"),
    );
    let (code, gait, stderr) = limb(&[
        "gait", "--swings", "4", "--json", "--theta1", &t1, "--theta2", &t2, "--omega1", &w1,
        "--omega2", &w2, "--t-end", "30s",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let g: serde_json::Value = serde_json::from_str(&gait).unwrap();
    assert!(
        (g["step_length_m"].as_f64().unwrap() / 0.30 - 1.0).abs() < 1e-6,
        "{}",
        g["step_length_m"]
    );
    assert!(
        (g["cadence_steps_per_min"].as_f64().unwrap() / 84.0 - 1.0).abs() < 1e-6,
        "{}",
        g["cadence_steps_per_min"]
    );
}

#[test]
fn a_target_too_slow_is_unreachable_with_its_own_exit_code() {
    let (code, stdout, _) = limb(&[
        "fit",
        "--step-length",
        "0.3m",
        "--cadence",
        "40/min",
        "--json",
        "--starts",
        "2",
    ]);
    assert_eq!(code, 3);
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["status"], "unreachable");
    assert!(v["achieved"]["cadence_steps_per_min"].as_f64().unwrap() > 50.0);
    let (code, text, _) = limb(&[
        "fit",
        "--step-length",
        "0.3m",
        "--cadence",
        "40/min",
        "--starts",
        "1",
    ]);
    assert_eq!(code, 3);
    assert!(
        text.contains("unreachable") && text.contains("blocked by"),
        "{text}"
    );
}

#[test]
fn bad_input_is_refused() {
    for (args, needle) in [
        (
            vec!["fit", "--step-length", "-0.3m", "--cadence", "84/min"],
            "step",
        ),
        (
            vec!["fit", "--step-length", "0.3m", "--cadence", "0/min"],
            "cadence",
        ),
        (
            vec!["fit", "--step-length", "0.3", "--cadence", "84/min"],
            "unit",
        ),
        (
            vec![
                "fit",
                "--step-length",
                "0.3m",
                "--cadence",
                "84/min",
                "--bound",
                "theta1=25deg..-10deg",
            ],
            "inverted",
        ),
        (
            vec![
                "fit",
                "--step-length",
                "0.3m",
                "--cadence",
                "84/min",
                "--bound",
                "theta1=5deg..5deg",
            ],
            "empty",
        ),
        (
            vec![
                "fit",
                "--step-length",
                "0.3m",
                "--cadence",
                "84/min",
                "--bound",
                "hip=0deg..5deg",
            ],
            "hip",
        ),
        (
            vec![
                "fit",
                "--step-length",
                "0.3m",
                "--cadence",
                "84/min",
                "--free",
                "theta1,ankle",
            ],
            "ankle",
        ),
    ] {
        let (code, _, stderr) = limb(&args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
}

#[test]
fn a_knee_lock_fit_reaches_a_gait_the_locked_leg_makes() {
    // Target: the gait of a known state under the knee lock, by `limb gait --knee lock`.
    let (code, gait, stderr) = limb(&[
        "gait",
        "--knee",
        "lock",
        "--swings",
        "4",
        "--json",
        "--theta1",
        "20deg",
        "--theta2",
        "12deg",
        "--omega1",
        "0.4rad/s",
        "--omega2",
        "-0.2rad/s",
        "--t-end",
        "30s",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let g: serde_json::Value = serde_json::from_str(&gait).unwrap();
    let step = format!("{}m", g["step_length_m"].as_f64().unwrap());
    let cadence = format!("{}/min", g["cadence_steps_per_min"].as_f64().unwrap());
    let (code, stdout, stderr) = limb(&[
        "fit",
        "--knee",
        "lock",
        "--step-length",
        &step,
        "--cadence",
        &cadence,
        "--starts",
        "4",
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}\n{stdout}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["status"], "reached");
    assert_eq!(
        v["hyperextension_fraction"].as_f64().unwrap(),
        0.0,
        "a locked knee never hyperextends"
    );
}
