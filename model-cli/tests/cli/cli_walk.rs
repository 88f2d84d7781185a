//! `limb walk` as a user runs it: the JSON contract, Garcia's two gaits at gamma =
//! 0.009 (Garcia, Chatterjee, Ruina & Coleman 1998), the compass gait, and clear errors.

use crate::common::limb;

#[test]
fn walk_json_follows_the_contract_and_finds_garcias_gaits() {
    let (code, stdout, stderr) = limb(&[
        "walk", "--model", "simplest", "--slope", "0.009rad", "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("valid JSON");
    assert_eq!(v["status"], "ok");
    assert!((v["slope_rad"].as_f64().unwrap() - 0.009).abs() < 1e-15);
    let gaits = v["gaits"].as_array().unwrap();
    assert_eq!(gaits.len(), 2);
    // Published: long theta* = 0.20031090049483, theta'* = -0.19983247291764;
    // short 0.19393736960624, -0.20386692731962.
    let expect = [
        ("long", 0.20031090049483, -0.19983247291764, true),
        ("short", 0.19393736960624, -0.20386692731962, false),
    ];
    for (g, (kind, theta, rate, stable)) in gaits.iter().zip(expect) {
        assert_eq!(g["kind"], kind);
        assert_eq!(g["period"], 1);
        let s = &g["state_after_strike"];
        assert!((s["theta1"].as_f64().unwrap() - theta).abs() < 1e-7, "{g}");
        assert!((s["omega1"].as_f64().unwrap() - rate).abs() < 1e-7, "{g}");
        assert!((s["theta2"].as_f64().unwrap() + theta).abs() < 1e-7, "{g}");
        assert!(s["omega2"].is_f64());
        assert_eq!(g["step_period_unit"], "sqrt(L/g)");
        let (t, l, speed) = (
            g["step_period"].as_f64().unwrap(),
            g["step_length"].as_f64().unwrap(),
            g["speed"].as_f64().unwrap(),
        );
        // Step length 2 L sin(theta*) with L = 1; speed = length / period.
        assert!((l - 2.0 * theta.sin()).abs() < 1e-6);
        assert!((speed - l / t).abs() < 1e-12);
        assert!((g["half_interleg_angle_rad"].as_f64().unwrap() - theta).abs() < 1e-7);
        let eig = g["eigenvalues"].as_array().unwrap();
        assert_eq!(eig.len(), 3);
        let largest = eig
            .iter()
            .map(|e| e["re"].as_f64().unwrap().hypot(e["im"].as_f64().unwrap()))
            .fold(0.0, f64::max);
        assert_eq!(g["stable"], stable);
        assert_eq!(largest < 1.0, stable);
    }
}

#[test]
fn walk_text_lists_the_compass_gait() {
    let (code, stdout, stderr) = limb(&["walk", "--model", "compass", "--slope", "3deg"]);
    assert_eq!(code, 0, "{stderr}");
    for needle in [
        "state after strike",
        "step period",
        " s\n",
        "step length",
        "speed",
        "half inter-leg angle",
        "eigenvalues",
        "stable",
    ] {
        assert!(stdout.contains(needle), "{needle} in {stdout}");
    }
}

#[test]
fn walk_reports_a_slope_too_steep_to_walk_as_a_status() {
    let (code, stdout, _) = limb(&["walk", "--model", "simplest", "--slope", "0.5rad", "--json"]);
    assert_eq!(code, 3);
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("valid JSON");
    assert_eq!(v["status"], "no_gait");
    assert!(v["gaits"].as_array().unwrap().is_empty());
}

#[test]
fn walk_refuses_bad_input_with_exit_2() {
    let (code, _, stderr) = limb(&["walk", "--model", "stilts", "--slope", "1deg"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("unknown walker") && stderr.contains("simplest, compass, kneed, paper"),
        "{stderr}"
    );
    let (code, _, stderr) = limb(&["walk", "--model", "simplest", "--slope", "-1deg"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--slope"), "{stderr}");
    let (code, _, stderr) = limb(&["walk", "--model", "simplest", "--slope", "0.01"]);
    assert_eq!(code, 2, "{stderr}");
}

#[test]
fn walk_sweep_json_reports_the_cascade_and_writes_the_diagram() {
    let dir = std::env::temp_dir().join(format!("limb-walk-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("bifurcation.svg");
    let (code, stdout, stderr) = limb(&[
        "walk",
        "--model",
        "simplest",
        "--sweep",
        "slope=0.014rad..0.0195rad",
        "--steps",
        "12",
        "--strides",
        "80",
        "--plot",
        svg.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    // Progress is drawn only on a terminal (or with LIMB_PROGRESS=1): none here.
    assert!(
        !stderr.contains("slopes"),
        "no progress off a terminal: {stderr}"
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("valid JSON");
    assert_eq!(v["status"], "ok");
    let flip = v["first_period_doubling_slope_rad"].as_f64().unwrap();
    assert!((flip - 0.0151).abs() < 2e-4, "{flip}");
    let slopes = v["slopes"].as_array().unwrap();
    assert_eq!(slopes.len(), 12);
    for s in slopes {
        for key in [
            "slope_rad",
            "period",
            "fell",
            "stance_angles_rad",
            "lyapunov_exponent_per_stride",
            "period_one",
            "settled",
            "strides_walked",
        ] {
            assert!(s.get(key).is_some(), "{key} missing in {s}");
        }
    }
    assert!(v["unsettled_slopes_rad"].is_array() && v["settle_strides"].as_u64() >= Some(4000));
    assert_eq!(v["period_doublings"][0]["from_period"], 1);
    assert!(v["falling_slope_rad"].as_f64().unwrap() <= 0.0195 + 1e-12);
    assert!(v["max_lyapunov_exponent_per_stride"].as_f64().unwrap() > 0.0);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("stance angle"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn walk_sweep_refuses_a_malformed_range() {
    for spec in [
        "gamma=0.01rad..0.02rad",
        "slope=0.02rad..0.01rad",
        "slope=0.01..0.02rad",
        "slope=-1deg..2deg",
    ] {
        let (code, _, stderr) = limb(&["walk", "--model", "compass", "--sweep", spec]);
        assert_eq!(code, 2, "{spec}: {stderr}");
        assert!(stderr.contains("--sweep"), "{spec}: {stderr}");
    }
    let (code, _, stderr) = limb(&[
        "walk",
        "--model",
        "compass",
        "--sweep",
        "slope=1deg..2deg",
        "--steps",
        "1",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--steps"), "{stderr}");
}
