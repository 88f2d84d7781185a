//! `limb walk --model kneed|paper`: the walkers with knees end to end, through the
//! JSON contract of `limb walk` and the gait plot of `--plot`.

use crate::common::limb;

#[test]
fn walk_kneed_json_finds_chens_stable_gait() {
    let (code, stdout, stderr) =
        limb(&["walk", "--model", "kneed", "--slope", "0.0504rad", "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("valid JSON");
    assert_eq!(v["status"], "ok");
    assert!((v["slope_rad"].as_f64().unwrap() - 0.0504).abs() < 1e-15);
    let gaits = v["gaits"].as_array().unwrap();
    let g = gaits
        .iter()
        .find(|g| g["stable"] == true)
        .expect("a stable gait");
    let s = &g["state_after_strike"];
    for name in ["theta1", "theta2", "theta3", "omega1", "omega2", "omega3"] {
        assert!(s[name].is_f64(), "{name} in {g}");
    }
    // Hsu Chen (2007): theta1 = 0.2381 rad from the slope normal, omega1 = -1.1014 rad/s.
    let theta = s["theta1"].as_f64().unwrap();
    assert!((theta - 0.2381).abs() < 1e-3, "{g}");
    assert!(
        (s["omega1"].as_f64().unwrap() + 1.1014).abs() < 0.011,
        "{g}"
    );
    assert_eq!(s["theta2"], s["theta3"]);
    assert_eq!(s["omega2"], s["omega3"]);
    assert_eq!(g["step_period_unit"], "s");
    let (t, l, speed) = (
        g["step_period"].as_f64().unwrap(),
        g["step_length"].as_f64().unwrap(),
        g["speed"].as_f64().unwrap(),
    );
    // Legs of 1 m: step length 2 L sin(theta1+), speed = length / period.
    assert!((l - 2.0 * theta.sin()).abs() < 1e-9, "{l}");
    assert!((speed - l / t).abs() < 1e-12);
    assert_eq!(g["eigenvalues"].as_array().unwrap().len(), 3);
}

#[test]
fn walk_paper_reports_its_gaits_in_seconds() {
    let (code, stdout, stderr) = limb(&["walk", "--model", "paper", "--slope", "0.05rad"]);
    assert_eq!(code, 0, "{stderr}");
    for needle in [
        "state after strike",
        "theta3",
        "step period",
        " s\n",
        "stable",
    ] {
        assert!(stdout.contains(needle), "{needle} in {stdout}");
    }
}

#[test]
fn walk_kneed_down_a_cliff_is_no_gait() {
    let (code, stdout, _) = limb(&["walk", "--model", "kneed", "--slope", "0.5rad", "--json"]);
    assert_eq!(code, 3);
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("valid JSON");
    assert_eq!(v["status"], "no_gait");
}

#[test]
fn walk_kneed_plot_draws_every_segment_by_its_name() {
    let dir = crate::common::scratch("walk-kneed-plot");
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/models/kneed-walker.toml"
    );
    for (model, slope) in [
        ("kneed", "0.0504rad"),
        (file, "0.0504rad"),
        ("paper", "0.05rad"),
    ] {
        let svg = dir.join("gait.svg");
        let (code, _, stderr) = limb(&[
            "walk",
            "--model",
            model,
            "--slope",
            slope,
            "--plot",
            svg.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{model}: {stderr}");
        let text = std::fs::read_to_string(&svg).expect("the SVG is written");
        assert!(text.starts_with("<svg"), "{model}");
        // The shipped kneed walkers and the file name their segments thigh and shank.
        for label in [
            "stance leg (theta1)",
            "swing thigh (theta2)",
            "swing shank (theta3)",
            "just before heel strike",
            "just after heel strike",
            "angle from the slope normal [rad]",
            "omega [rad/s]",
        ] {
            assert!(text.contains(label), "{model}: the plot lacks {label}");
        }
        std::fs::remove_file(&svg).unwrap();
    }
}
