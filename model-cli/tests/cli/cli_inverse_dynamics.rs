//! `limb inverse-dynamics` (`limb id`): the shipped trial end to end (the JSON contract,
//! CSV and figure files), the measured swing against minimum effort, and bad input
//! refused with exit 2 and a message naming the flag, the marker or the frames.

use crate::common::{limb, scratch};

fn trial() -> String {
    concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/treadmill_walking.c3d"
    )
    .to_string()
}

#[test]
fn the_trial_gives_the_contracted_json_and_files() {
    let dir = scratch("id-trial");
    let (out, cyc, svg) = (dir.join("f.csv"), dir.join("c.csv"), dir.join("p.svg"));
    let (code, stdout, stderr) = limb(&[
        "id",
        "--c3d",
        &trial(),
        "--json",
        "--out",
        out.to_str().unwrap(),
        "--cycles-out",
        cyc.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let frames = v["frames"].as_object().unwrap();
    let n = frames["t_s"].as_array().unwrap().len();
    assert_eq!(n, 2 * 1206);
    for key in [
        "t_s",
        "side",
        "phase",
        "hip_angle_rad",
        "knee_angle_rad",
        "ankle_angle_rad",
        "hip_moment_nm",
        "knee_moment_nm",
        "ankle_moment_nm",
        "hip_moment_nm_per_kg",
        "knee_moment_nm_per_kg",
        "ankle_moment_nm_per_kg",
        "hip_power_w",
        "knee_power_w",
        "ankle_power_w",
        "hip_power_w_per_kg",
        "knee_power_w_per_kg",
        "ankle_power_w_per_kg",
    ] {
        assert_eq!(frames[key].as_array().map(|a| a.len()), Some(n), "{key}");
    }
    assert_eq!(v["cycles"]["percent"].as_array().unwrap().len(), 101);
    assert_eq!(
        v["cycles"]["mean"]["hip_angle_rad"]["left"]
            .as_array()
            .unwrap()
            .len(),
        101
    );
    // the right leg has one stride with plates throughout (the left none: its double
    // supports share a plate with the right foot, which lands across both belts)
    assert_eq!(
        v["cycles"]["mean"]["hip_moment_nm"]["right"]
            .as_array()
            .unwrap()
            .len(),
        101
    );
    assert_eq!(v["cycles"]["strides"]["left"], 10);
    assert!(v["cycles"]["sd"]["ankle_power_w"]["right"].is_array());
    let m = &v["method"];
    assert_eq!(m["plane"]["progression_axis"], "-Y");
    assert_eq!(m["cutoff_hz"], 6.0);
    assert_eq!(m["body_segment_table"], "winter");
    assert!((m["body_mass_kg"].as_f64().unwrap() - 55.33).abs() < 0.01);
    assert_eq!(m["marker_map"]["right"]["hip"], "RFEP");
    assert_eq!(v["legs"][0]["swings"], 11);
    assert_eq!(v["legs"][1]["swings"], 10);
    let csv = std::fs::read_to_string(&out).unwrap();
    assert!(csv.starts_with("t_s,side,phase,hip_angle_rad"));
    assert_eq!(csv.lines().count(), 1 + n);
    assert_eq!(
        std::fs::read_to_string(&cyc).unwrap().lines().count(),
        1 + 2 * 101
    );
    // The gait-cycle figure: angle, moment and power of each joint.
    let figure = std::fs::read_to_string(&svg).unwrap();
    assert!(figure.starts_with("<svg"));
    for joint in ["hip", "knee", "ankle"] {
        for (quantity, unit) in [
            ("angle", "angle [deg]"),
            ("moment", "moment [N m/kg]"),
            ("power", "power [W/kg]"),
        ] {
            assert!(
                figure.contains(&format!("{joint} {quantity}")),
                "no {joint} {quantity} panel"
            );
            assert!(figure.contains(unit), "no axis `{unit}`");
        }
    }
    assert!(figure.contains("right toe off"), "toe off is marked");
}

/// The comparison is reported for both joints, measured beside predicted, and states
/// its one-line ratio only when the minimum-effort problem reached its optimum (on the
/// shipped trial it does not yet: the SQP ends `failed`, and the report says so).
#[test]
fn compare_control_reports_measured_beside_predicted() {
    let (code, stdout, stderr) = limb(&["id", "--c3d", &trial(), "--compare-control"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("Measured against minimum effort (21 swings"),
        "{stdout}"
    );
    for row in [
        "hip    measured",
        "hip    predicted",
        "knee   measured",
        "knee   predicted",
    ] {
        assert!(stdout.contains(row), "{row}: {stdout}");
    }
    let optimal = stdout.contains("control optimal");
    assert_eq!(
        optimal,
        stdout.contains("this person's swing costs"),
        "{stdout}"
    );
    assert_eq!(!optimal, stdout.contains("no ratio is claimed"), "{stdout}");
}

#[test]
fn an_unknown_marker_is_refused_with_the_labels_the_file_has() {
    let (code, _, stderr) = limb(&[
        "id",
        "--c3d",
        &trial(),
        "--side",
        "right",
        "--marker",
        "hip=RNOPE",
        "--marker",
        "knee=RLEK",
        "--marker",
        "ankle=RLM",
        "--marker",
        "heel=RHEE",
        "--marker",
        "toe=RMT5",
    ]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("RNOPE") && stderr.contains("RFEP"),
        "{stderr}"
    );
}

#[test]
fn a_zero_mass_is_refused() {
    let (code, _, stderr) = limb(&["id", "--c3d", &trial(), "--mass", "0kg"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--mass"), "{stderr}");
}

/// A leg swinging in place at 100 Hz, markers in mm, with a gap in the knee marker.
fn markers_csv(gap: std::ops::Range<usize>) -> String {
    let mut s = String::from("t_s");
    for m in ["HIP", "KNE", "ANK", "HEE", "TOE"] {
        s.push_str(&format!(",{m}_x_mm,{m}_y_mm,{m}_z_mm"));
    }
    s.push('\n');
    for k in 0..300 {
        let t = k as f64 / 100.0;
        let th = 0.4 * (2.0 * std::f64::consts::PI * t).sin();
        let sh = th - 0.3 - 0.3 * (2.0 * std::f64::consts::PI * t).cos();
        let hip = [0.0, 0.0, 900.0];
        let knee = [0.0, hip[1] - 420.0 * th.sin(), hip[2] - 420.0 * th.cos()];
        let ankle = [0.0, knee[1] - 420.0 * sh.sin(), knee[2] - 420.0 * sh.cos()];
        let heel = [0.0, ankle[1] + 50.0, ankle[2] - 40.0];
        let toe = [0.0, ankle[1] - 150.0, ankle[2] - 40.0];
        s.push_str(&format!("{t}"));
        for (i, p) in [hip, knee, ankle, heel, toe].iter().enumerate() {
            if i == 1 && gap.contains(&k) {
                s.push_str(",,,");
            } else {
                s.push_str(&format!(",{},{},{}", p[0], p[1], p[2]));
            }
        }
        s.push('\n');
    }
    s
}

fn marker_flags() -> Vec<&'static str> {
    vec![
        "--side",
        "right",
        "--marker",
        "hip=HIP",
        "--marker",
        "knee=KNE",
        "--marker",
        "ankle=ANK",
        "--marker",
        "heel=HEE",
        "--marker",
        "toe=TOE",
        "--mass",
        "70kg",
        "--height",
        "175cm",
    ]
}

#[test]
fn markers_csv_without_forces_computes_the_swing_and_bridges_a_short_gap() {
    let dir = scratch("id-markers");
    let (m, e) = (dir.join("m.csv"), dir.join("e.csv"));
    std::fs::write(&m, markers_csv(100..105)).unwrap();
    std::fs::write(&e, "t_s,side,event\n0.2,right,foot_strike\n0.8,right,foot_off\n1.2,right,foot_strike\n1.8,right,foot_off\n2.2,right,foot_strike\n").unwrap();
    let mut args = vec![
        "id",
        "--markers",
        m.to_str().unwrap(),
        "--events",
        e.to_str().unwrap(),
        "--json",
    ];
    args.extend(marker_flags());
    let (code, stdout, stderr) = limb(&args);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let phase = v["frames"]["phase"].as_array().unwrap();
    let hip = v["frames"]["hip_moment_nm"].as_array().unwrap();
    for (p, h) in phase.iter().zip(hip) {
        assert_eq!(
            p == "stance",
            h.is_null(),
            "stance without forces is left out, swing computed"
        );
    }
    assert!(v["notes"][0].as_str().unwrap().contains("no force plates"));
}

#[test]
fn a_gap_too_long_is_refused_naming_the_marker_and_frames() {
    let dir = scratch("id-gap");
    let (m, e) = (dir.join("m.csv"), dir.join("e.csv"));
    std::fs::write(&m, markers_csv(100..130)).unwrap();
    std::fs::write(
        &e,
        "t_s,side,event\n0.2,right,foot_strike\n0.8,right,foot_off\n",
    )
    .unwrap();
    let mut args = vec![
        "id",
        "--markers",
        m.to_str().unwrap(),
        "--events",
        e.to_str().unwrap(),
    ];
    args.extend(marker_flags());
    let (code, _, stderr) = limb(&args);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("KNE") && stderr.contains("frames 101-130"),
        "{stderr}"
    );
}

#[test]
fn a_recording_without_events_is_refused() {
    let dir = scratch("id-noevents");
    let (m, e) = (dir.join("m.csv"), dir.join("e.csv"));
    std::fs::write(&m, markers_csv(0..0)).unwrap();
    std::fs::write(&e, "t_s,side,event\n").unwrap();
    let mut args = vec![
        "id",
        "--markers",
        m.to_str().unwrap(),
        "--events",
        e.to_str().unwrap(),
    ];
    args.extend(marker_flags());
    let (code, _, stderr) = limb(&args);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("no foot-strike or foot-off events"),
        "{stderr}"
    );
    let mut args = vec!["id", "--markers", m.to_str().unwrap()];
    args.extend(marker_flags());
    let (code, _, stderr) = limb(&args);
    assert_eq!(code, 2);
    assert!(stderr.contains("--events"), "{stderr}");
}
