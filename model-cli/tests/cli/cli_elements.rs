//! `limb simulate` and `limb gait` with joint elements as a user runs them: the torque,
//! damper and spring flags, the added JSON and CSV fields, the energy balance they
//! report, a torque file equal to the same constant, and every bad input refused with
//! a message that names the flag, the joint, the file or the range.

use crate::common::{limb, scratch};

fn column(v: &serde_json::Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("no {key}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn simulate_json_gains_the_joint_torques_and_work() {
    let (code, stdout, stderr) = limb(&[
        "simulate",
        "--t-end",
        "2s",
        "--sample",
        "50ms",
        "--format",
        "json",
        "--out",
        "-",
        "--torque",
        "hip=5Nm",
        "--damping",
        "knee=0.05Nms/rad",
        "--stiffness",
        "hip=2Nm/rad",
        "--rest",
        "hip=0deg",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for key in [
        "t",
        "theta1",
        "energy",
        "hip_torque_nm",
        "knee_torque_nm",
        "hip_work_j",
        "knee_work_j",
    ] {
        assert_eq!(column(&v, key).len(), 41, "{key}");
    }
    let (theta1, omega1, omega2) = (
        column(&v, "theta1"),
        column(&v, "omega1"),
        column(&v, "omega2"),
    );
    let hip = column(&v, "hip_torque_nm");
    let knee = column(&v, "knee_torque_nm");
    for k in 0..hip.len() {
        // tau_hip = 5 - 2 theta1 (the spring about 0 rad); tau_knee = -0.05 (omega2 - omega1).
        assert!((hip[k] - (5.0 - 2.0 * theta1[k])).abs() < 1e-12);
        assert!((knee[k] + 0.05 * (omega2[k] - omega1[k])).abs() < 1e-12);
    }
    // The energy balance H(t) - H(0) = W_hip + W_knee.
    let (e, wh, wk) = (
        column(&v, "energy"),
        column(&v, "hip_work_j"),
        column(&v, "knee_work_j"),
    );
    assert!(wh.last().unwrap().abs() > 0.1);
    assert!(*wk.last().unwrap() < 0.0, "a damper dissipates");
    let scale = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max);
    for k in 0..e.len() {
        assert!((e[k] - e[0] - wh[k] - wk[k]).abs() < 1e-8 * scale);
    }
    assert!(stderr.contains("joint work hip"), "{stderr}");
}

#[test]
fn simulate_without_elements_keeps_its_columns() {
    let (code, stdout, _) = limb(&["simulate", "--t-end", "0.1s", "--out", "-"]);
    assert_eq!(code, 0);
    assert!(stdout.starts_with("t_s,theta1_rad,theta2_rad,omega1_rad_s,omega2_rad_s,energy_j\n"));
}

#[test]
fn a_torque_file_equal_to_a_constant_gives_the_same_csv() {
    let dir = scratch("torque-file");
    let file = dir.join("hip.csv");
    std::fs::write(&file, "t_s,torque_nm\n0,5\n1,5\n3,5\n").unwrap();
    let arg = format!("hip={}", file.display());
    let run = |torque: &str| {
        let (code, stdout, stderr) = limb(&[
            "simulate",
            "--t-end",
            "3s",
            "--out",
            "-",
            "--torque",
            torque,
            "--damping",
            "knee=0.05Nms/rad",
        ]);
        assert_eq!(code, 0, "{stderr}");
        stdout
    };
    let from_file = run(&arg);
    assert!(from_file.starts_with(
        "t_s,theta1_rad,theta2_rad,omega1_rad_s,omega2_rad_s,energy_j,hip_torque_nm,knee_torque_nm,hip_work_j,knee_work_j\n"
    ));
    assert_eq!(from_file, run("hip=5Nm"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gait_reports_each_joints_work() {
    let (code, stdout, stderr) = limb(&[
        "gait",
        "--json",
        "--theta1",
        "25deg",
        "--theta2",
        "25deg",
        "--omega1",
        "0rad/s",
        "--omega2",
        "0rad/s",
        "--t-end",
        "10s",
        "--damping",
        "hip=0.2Nms/rad",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let hip = v["hip_work_j"].as_f64().unwrap();
    assert!(hip < 0.0, "a hip damper dissipates: {hip}");
    assert_eq!(v["knee_work_j"].as_f64(), Some(0.0));
    assert!(v["max_energy_drift"].as_f64().unwrap() < 1e-8);
    let (code, text, _) = limb(&["gait", "--t-end", "10s", "--damping", "hip=0.2Nms/rad"]);
    assert_eq!(code, 0);
    assert!(text.contains("work done at joint `hip`"), "{text}");
    let (_, plain, _) = limb(&["gait", "--json", "--t-end", "10s"]);
    assert!(!plain.contains("hip_work_j"));
}

#[test]
fn bad_element_input_is_refused_with_a_clear_message() {
    let dir = scratch("bad-elements");
    let out = dir.join("never.csv");
    let o = out.to_str().unwrap();
    let short = dir.join("short.csv");
    std::fs::write(&short, "t_s,torque_nm\n0,1\n1.5,1\n").unwrap();
    let late = dir.join("late.csv");
    std::fs::write(&late, "t_s,torque_nm\n0.5,1\n5,1\n").unwrap();
    let back = dir.join("back.csv");
    std::fs::write(&back, "t_s,torque_nm\n0,1\n1,1\n0.5,1\n").unwrap();
    let headless = dir.join("headless.csv");
    std::fs::write(&headless, "0,1\n1,1\n").unwrap();
    let at = |p: &std::path::Path| format!("hip={}", p.display());
    let (short_arg, late_arg, back_arg, headless_arg) =
        (at(&short), at(&late), at(&back), at(&headless));
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["--torque", "ankle=5Nm"], vec!["ankle", "hip, knee"]),
        (
            vec!["--damping", "elbow=1Nms/rad"],
            vec!["elbow", "hip, knee"],
        ),
        (vec!["--torque", "hip=5"], vec!["--torque", "unit"]),
        (
            vec!["--damping", "knee=-0.05Nms/rad"],
            vec!["--damping", "zero or positive"],
        ),
        (
            vec!["--stiffness", "hip=-2Nm/rad"],
            vec!["--stiffness", "zero or positive"],
        ),
        (
            vec!["--rest", "hip=0deg"],
            vec!["--rest hip", "--stiffness"],
        ),
        (
            vec!["--torque", &short_arg],
            vec!["short.csv", "1.5 s", "2 s"],
        ),
        (vec!["--torque", &late_arg], vec!["late.csv", "0.5 s"]),
        (vec!["--torque", &back_arg], vec!["back.csv", "line 4"]),
        (
            vec!["--torque", &headless_arg],
            vec!["headless.csv", "t_s,torque_nm"],
        ),
        (vec!["--torque", "hip=missing.csv"], vec!["missing.csv"]),
        (
            vec!["--torque", "hip=1Nm", "--torque", "hip=2Nm"],
            vec!["twice"],
        ),
    ];
    for (flags, needles) in cases {
        let mut args = vec!["simulate", "--t-end", "2s", "--out", o];
        args.extend(&flags);
        let (code, _, stderr) = limb(&args);
        assert_eq!(code, 2, "{flags:?}: {stderr}");
        for needle in needles {
            assert!(
                stderr.contains(needle),
                "{flags:?}: message lacks {needle:?}: {stderr}"
            );
        }
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path() == out)
        .collect();
    assert!(left.is_empty(), "a refused run left {left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
