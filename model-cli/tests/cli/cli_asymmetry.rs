//! `limb asymmetry` as a user runs it: the JSON contract on the real treadmill trial
//! (healthy gait: PD near 0.5 for hip and knee by every measure) and on model legs.

use crate::common::limb;

fn trial() -> String {
    format!(
        "{}/../fixtures/treadmill_walking.c3d",
        env!("CARGO_MANIFEST_DIR")
    )
}

#[test]
fn measured_c3d_json_follows_the_contract() {
    let (code, stdout, stderr) = limb(&["asymmetry", "--measured", &trial(), "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["strides"], 10);
    let pd_hs = v["pd_heel_strike"]["mean"].as_f64().unwrap();
    assert!((pd_hs - 0.5).abs() < 0.02, "heel-strike PD {pd_hs}");
    assert!(v["pd_heel_strike"]["sd"].is_f64());
    for joint in ["hip", "knee"] {
        let pd = v[joint]["pd_xcorr"]["mean"].as_f64().unwrap();
        assert!((pd - 0.5).abs() < 0.02, "{joint} PD {pd}");
        assert!(v[joint]["pd_xcorr"]["sd"].is_f64());
        let dphi = v[joint]["delta_phi"].as_array().unwrap();
        assert_eq!(dphi[0]["k"], 1);
        let d1 = dphi[0]["mean_rad"].as_f64().unwrap();
        assert!(
            (0.0..2.0 * std::f64::consts::PI).contains(&d1)
                && (d1 - std::f64::consts::PI).abs() < 0.2,
            "{joint} delta phi1 {d1}"
        );
        assert!(dphi[0]["sd_rad"].is_f64());
    }
    assert!(
        v["step_length_m"]["left"].is_null(),
        "a C3D of joint angles carries no leg lengths"
    );
}

#[test]
fn model_legs_report_step_length_asymmetry() {
    let (code, stdout, stderr) = limb(&["asymmetry", "--right-scale", "1.04", "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let (l, r) = (
        v["step_length_m"]["left"].as_f64().unwrap(),
        v["step_length_m"]["right"].as_f64().unwrap(),
    );
    assert!(
        r > l,
        "a longer right leg takes the longer step: {l} vs {r}"
    );
    assert!(v["strides"].as_u64().unwrap() >= 5);
}

#[test]
fn bad_input_is_refused() {
    let (code, _, stderr) = limb(&["asymmetry", "--measured", "/nonexistent/trial.c3d"]);
    assert_eq!(code, 2, "{stderr}");
    let (code, _, stderr) = limb(&["asymmetry", "--measured", "trial.txt"]);
    assert_eq!(code, 2);
    assert!(stderr.contains(".c3d or .csv"), "{stderr}");
    let (code, _, stderr) = limb(&["asymmetry", "--right-scale", "-1"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--right-scale"), "{stderr}");
}

/// A measured table of sine-shaped angles (anti-phase legs, 1.1 s strides), 9 s long,
/// with one sample missing at `gap` (s) if given.
pub(crate) fn sine_table(gap: Option<f64>) -> String {
    let mut text = String::from("time_s,left_hip_deg,left_knee_deg,right_hip_deg,right_knee_deg\n");
    for k in 0..900 {
        let t = k as f64 * 0.01;
        let p = 2.0 * std::f64::consts::PI * t / 1.1;
        let (l, r) = (p.sin(), (p + std::f64::consts::PI).sin());
        if gap.is_some_and(|g| (t - g).abs() < 0.005) {
            text.push_str(&format!("{t},,{},{},{}\n", 30.0 * l, 20.0 * r, 30.0 * r));
        } else {
            text.push_str(&format!(
                "{t},{},{},{},{}\n",
                20.0 * l,
                30.0 * l,
                20.0 * r,
                30.0 * r
            ));
        }
    }
    text
}

#[test]
fn the_text_report_lists_the_strides_it_skipped() {
    let dir = crate::common::scratch("asymmetry-gaps");
    let path = dir.join("angles.csv");
    std::fs::write(&path, sine_table(Some(4.0))).expect("write");
    let (code, out, err) = limb(&["asymmetry", "--measured", path.to_str().expect("UTF-8")]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("skipped strides: 1"), "{out}");
    assert!(out.contains("not finite"), "{out}");
    std::fs::write(&path, sine_table(None)).expect("write");
    let (code, out, err) = limb(&["asymmetry", "--measured", path.to_str().expect("UTF-8")]);
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains("skipped strides"), "{out}");
}
