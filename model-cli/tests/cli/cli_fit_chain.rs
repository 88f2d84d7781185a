//! `limb fit` on chains of other than two segments (issue 22): the shipped leg with a
//! foot fitted to a gait `limb gait` reads off a known state, the arm to an amplitude
//! and period, the JSON naming every segment, and the flags for the extra coordinates
//! refused with the flag and the allowed names.

use crate::common::limb;

fn model(name: &str) -> String {
    format!("{}/../fixtures/models/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn json(stdout: &str) -> serde_json::Value {
    serde_json::from_str(stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

/// The gait `limb gait --swings 4` reads off a known state of the leg with a foot is
/// reached again from another start, and the fitted state gives it back by `limb gait`.
#[test]
fn the_leg_with_a_foot_reaches_the_gait_of_a_known_state_and_limb_gait_agrees() {
    let foot = model("leg-with-foot.toml");
    let gait = |theta: &str, omega: &str| {
        let (code, stdout, stderr) = limb(&[
            "gait", "--model", &foot, "--theta", theta, "--omega", omega, "--swings", "4", "--json",
        ]);
        assert_eq!(code, 0, "{stderr}");
        json(&stdout)
    };
    let truth = gait("20deg,15deg,10deg", "0.3rad/s,0.1rad/s,0rad/s");
    let step = format!("{}m", truth["step_length_m"].as_f64().unwrap());
    let cadence = format!("{}/min", truth["cadence_steps_per_min"].as_f64().unwrap());
    let (code, stdout, stderr) = limb(&[
        "fit",
        "--model",
        &foot,
        "--step-length",
        &step,
        "--cadence",
        &cadence,
        "--theta",
        "18deg,14deg,12deg",
        "--omega",
        "0.2rad/s,0.1rad/s,0.1rad/s",
        "--starts",
        "1",
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}\n{stdout}");
    let v = json(&stdout);
    assert_eq!(v["status"], "reached");
    let s = &v["initial_state"];
    for key in [
        "theta1_rad",
        "theta2_rad",
        "theta3_rad",
        "omega1_rad_s",
        "omega2_rad_s",
        "omega3_rad_s",
    ] {
        assert!(s[key].is_f64(), "{key}: {s}");
    }
    let names: Vec<&str> = v["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["thigh", "shank", "foot"]);
    assert_eq!(v["step_point"], "ankle");
    assert!((v["leg_length_m"].as_f64().unwrap() - (0.51 + 0.372)).abs() < 1e-12);
    assert_eq!(v["meta"]["start"]["theta_rad"].as_array().unwrap().len(), 3);
    assert_eq!(
        v["meta"]["start"]["omega_rad_s"].as_array().unwrap().len(),
        3
    );
    let list = |unit: &str, keys: [&str; 3]| {
        keys.iter()
            .map(|k| format!("{}{unit}", s[*k].as_f64().unwrap()))
            .collect::<Vec<_>>()
            .join(",")
    };
    let again = gait(
        &list("rad", ["theta1_rad", "theta2_rad", "theta3_rad"]),
        &list("rad/s", ["omega1_rad_s", "omega2_rad_s", "omega3_rad_s"]),
    );
    for key in ["step_length_m", "cadence_steps_per_min"] {
        let (a, b) = (again[key].as_f64().unwrap(), truth[key].as_f64().unwrap());
        assert!((a / b - 1.0).abs() < 1e-6, "{key}: {a} vs {b}");
    }
}

/// The arm fitted to an amplitude and period of its shoulder: the achieved amplitude
/// and period are the target's, and the report speaks of the arm's segments.
#[test]
fn the_arm_fits_an_amplitude_and_period_in_its_own_words() {
    let arm = model("arm.toml");
    let args = [
        "fit",
        "--model",
        &arm,
        "--amplitude",
        "13deg",
        "--period",
        "1.3s",
        "--theta",
        "15deg,15deg,15deg",
        "--omega",
        "0.1rad/s,0rad/s,0rad/s",
        "--starts",
        "1",
    ];
    let (code, stdout, stderr) = limb(&[&args[..], &["--json"]].concat());
    assert_eq!(code, 0, "{stderr}\n{stdout}");
    let v = json(&stdout);
    let a = v["achieved"]["theta1_max_rad"].as_f64().unwrap();
    let t = v["achieved"]["period_s"].as_f64().unwrap();
    assert!((a - 13f64.to_radians()).abs() < 1e-6, "amplitude {a} rad");
    assert!((t - 1.3).abs() < 1e-6, "period {t} s");
    assert_eq!(v["target_amplitude"]["period_s"], 1.3);
    assert_eq!(v["step_point"], serde_json::Value::Null);
    let (code, text, _) = limb(&args);
    assert_eq!(code, 0);
    assert!(text.contains("upper_arm: theta1 = "), "{text}");
    assert!(text.contains("hand: theta3 = "), "{text}");
    assert!(text.contains("to the distal end of the hand"), "{text}");
    assert!(!text.contains("knee"), "the arm has no knee: {text}");
}

fn refused(args: &[&str], needles: &[&str]) {
    let (code, stdout, stderr) = limb(args);
    assert_eq!(code, 2, "{args:?}: {stdout}\n{stderr}");
    for n in needles {
        assert!(stderr.contains(n), "{args:?}: `{n}` not in {stderr}");
    }
}

#[test]
fn the_extra_coordinates_and_targets_are_refused_with_the_flag_and_the_allowed_values() {
    let foot = model("leg-with-foot.toml");
    let arm = model("arm.toml");
    let fit = |m: &str, more: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = ["fit", "--model", m, "--starts", "1"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.extend(more.iter().map(|s| s.to_string()));
        v
    };
    let run = |v: Vec<String>, needles: &[&str]| {
        let args: Vec<&str> = v.iter().map(String::as_str).collect();
        refused(&args, needles);
    };
    let target = ["--step-length", "0.5m", "--cadence", "80/min"];
    run(
        fit(&foot, &[&target[..], &["--free", "theta4"]].concat()),
        &["--free", "theta1, theta2, theta3, omega1, omega2, omega3"],
    );
    run(
        fit(
            &foot,
            &[&target[..], &["--bound", "omega4=-1rad/s..1rad/s"]].concat(),
        ),
        &["--bound", "omega3", "knee"],
    );
    run(
        fit(
            &arm,
            &[&target[..], &["--bound", "knee=0deg..70deg"]].concat(),
        ),
        &["--bound", "no joint named `knee`", "shoulder, elbow, wrist"],
    );
    run(
        fit(&foot, &[&target[..], &["--step-point", "toe"]].concat()),
        &["--step-point", "hip, knee, ankle"],
    );
    run(
        fit(&foot, &[&target[..], &["--theta", "10deg,10deg"]].concat()),
        &["--theta", "3"],
    );
    run(
        fit(&foot, &[&target[..], &["--theta2", "10deg"]].concat()),
        &["--theta2", "--theta"],
    );
    run(
        fit(&foot, &[&target[..], &["--knee", "lock"]].concat()),
        &["--knee", "two segments"],
    );
    run(
        fit(
            &foot,
            &[
                &target[..],
                &["--free", "theta1,omega1", "--theta", "15deg,40deg,10deg"],
            ]
            .concat(),
        ),
        &["--theta", "theta2"],
    );
    run(
        fit(&foot, &["--amplitude", "50deg", "--period", "1.2s"]),
        &["--amplitude", "below 45 deg"],
    );
    run(
        fit(&foot, &["--amplitude", "20deg"]),
        &["--amplitude and --period go together"],
    );
    run(
        fit(
            &foot,
            &[
                "--amplitude",
                "20deg",
                "--period",
                "1.2s",
                "--cadence",
                "80/min",
            ],
        ),
        &["--cadence cannot be given with --amplitude"],
    );
    run(
        fit(&foot, &[]),
        &["--step-length and --cadence", "--amplitude and --period"],
    );
    run(
        fit(
            &foot,
            &[&target[..], &["--range", "ankle=1rad..0rad"]].concat(),
        ),
        &["--range", "LOW must be below HIGH"],
    );
}

/// A joint range at its limit is named in the bound diagnosis: with the foot's angle
/// the only unknown and the ankle held within 1 deg of the shank's line, the gait of the
/// foot turned 30 deg forward is out of reach, and the ankle's row blocks it.
#[test]
fn a_joint_range_at_its_limit_blocks_by_its_joints_name() {
    let foot = model("leg-with-foot.toml");
    let (code, stdout, stderr) = limb(&[
        "gait",
        "--model",
        &foot,
        "--theta",
        "15deg,10deg,40deg",
        "--omega",
        "0.2rad/s,0rad/s,0rad/s",
        "--swings",
        "4",
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let truth = json(&stdout);
    let (code, stdout, stderr) = limb(&[
        "fit",
        "--model",
        &foot,
        "--step-length",
        &format!("{}m", truth["step_length_m"].as_f64().unwrap()),
        "--cadence",
        &format!("{}/min", truth["cadence_steps_per_min"].as_f64().unwrap()),
        "--theta",
        "15deg,10deg,10.5deg",
        "--omega",
        "0.2rad/s,0rad/s,0rad/s",
        "--free",
        "theta3",
        "--range",
        "ankle=0deg..1deg",
        "--starts",
        "1",
        "--json",
    ]);
    assert_eq!(code, 3, "{stderr}\n{stdout}");
    let v = json(&stdout);
    assert_eq!(v["status"], "unreachable");
    let blocking = v["blocking"].as_array().unwrap();
    assert!(
        blocking
            .iter()
            .any(|b| b["name"] == "ankle" && b["side"] == "upper"),
        "{blocking:?}"
    );
    let rows = v["joint_rows"].as_array().unwrap();
    assert!(
        rows.iter()
            .any(|r| r["name"] == "ankle" && r["sense"] == "relative"),
        "{rows:?}"
    );
}
