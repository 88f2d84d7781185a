//! `limb simulate` and `limb gait` as a user runs them: the JSON contracts, the CSV
//! header with units, the figure, and bad input refused with a clear message, a
//! non-zero exit and no file left behind.

use crate::common::{limb, scratch};

#[test]
fn simulate_json_follows_the_contract() {
    let (code, stdout, stderr) = limb(&[
        "simulate", "--theta1", "25deg", "--theta2", "25deg", "--t-end", "2s", "--sample", "100ms",
        "--format", "json", "--out", "-",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    for key in ["t", "theta1", "theta2", "omega1", "omega2", "energy"] {
        assert_eq!(
            v[key].as_array().unwrap_or_else(|| panic!("{key}")).len(),
            21,
            "{key}"
        );
    }
    assert!(
        (v["theta1"][0].as_f64().unwrap() - 25f64.to_radians()).abs() < 1e-15,
        "SI: radians"
    );
    let e: Vec<f64> = v["energy"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        e.iter().all(|x| (x - e[0]).abs() < 1e-8 * e[0].abs()),
        "energy conserved"
    );
}

#[test]
fn simulate_writes_csv_and_svg_files() {
    let dir = scratch("files");
    let csv = dir.join("run.csv");
    let svg = dir.join("run.svg");
    let (code, _, stderr) = limb(&[
        "simulate",
        "--t-end",
        "1s",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let file = std::fs::read_to_string(&csv).unwrap();
    // The file's metadata comes first, as `#` lines (docs/outputs.md).
    let text: String = file
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(text.starts_with("t_s,theta1_rad,theta2_rad,omega1_rad_s,omega2_rad_s,energy_j\n"));
    assert_eq!(text.lines().count(), 1 + 101);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("t [s]"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gait_json_follows_the_contract() {
    let (code, stdout, stderr) = limb(&["gait", "--json", "--swings", "4"]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for key in [
        "half_period_s",
        "theta1_max_rad",
        "cadence_steps_per_min",
        "step_length_m",
        "speed_m_s",
        "max_energy_drift",
    ] {
        assert!(v[key].is_f64(), "{key}");
    }
    assert_eq!(v["swings"], 4);
    assert!(v["turning_points_s"].as_array().unwrap().len() >= 5);
    assert!(!v["zero_crossings_s"].as_array().unwrap().is_empty());
    let t = v["half_period_s"].as_f64().unwrap();
    assert!((v["cadence_steps_per_min"].as_f64().unwrap() - 60.0 / t).abs() < 1e-9);
    assert!(
        (v["speed_m_s"].as_f64().unwrap() - v["step_length_m"].as_f64().unwrap() / t).abs() < 1e-12
    );
    assert!(v["max_energy_drift"].as_f64().unwrap() < 1e-8);
}

#[test]
fn bad_input_is_refused_and_leaves_no_file() {
    let dir = scratch("simulate-bad");
    let out = dir.join("never.csv");
    let o = out.to_str().unwrap();
    let txt = dir.join("run.txt");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["simulate", "--theta1", "9", "--out", o], "unit"),
        (vec!["simulate", "--rtol", "-1e-9", "--out", o], "--rtol"),
        (vec!["simulate", "--t-end", "0s", "--out", o], "--t-end"),
        (vec!["simulate", "--t-end", "-3s", "--out", o], "--t-end"),
        (
            vec!["simulate", "--population", "atlantean", "--out", o],
            "atlantean",
        ),
        (
            vec!["simulate", "--out", "/nonexistent-dir/run.csv"],
            "/nonexistent-dir",
        ),
        (
            vec!["simulate", "--out", txt.to_str().unwrap()],
            ".csv or .json",
        ),
        (vec!["gait", "--swings", "0"], "--swings"),
        (
            vec![
                "simulate", "--method", "dop853", "--step", "1ms", "--out", o,
            ],
            "--step",
        ),
    ];
    for (args, needle) in cases {
        let (code, _, stderr) = limb(&args);
        assert_ne!(code, 0, "{args:?} succeeded");
        assert!(
            stderr.contains(needle),
            "{args:?}: message lacks {needle:?}: {stderr}"
        );
    }
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(left.is_empty(), "files left behind: {left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The CSV streamed to stdout is the same text whether it goes through the writer
/// thread or not (the JSON of the same run has the same numbers), and a failing
/// stdout (a full disk) ends the run with the I/O error and a non-zero exit.
#[cfg(unix)]
#[test]
fn csv_to_stdout_matches_the_json_and_a_full_disk_is_an_error() {
    let args = ["simulate", "--t-end", "30s", "--sample", "0.01s"];
    let (code, csv, stderr) = limb(&[&args[..], &["--out", "-"]].concat());
    assert_eq!(code, 0, "{stderr}");
    let (code, json, stderr) = limb(&[&args[..], &["--out", "-", "--format", "json"]].concat());
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3002, "header and 3001 rows");
    let columns = ["t", "theta1", "theta2", "omega1", "omega2", "energy"];
    for (k, line) in lines[1..].iter().enumerate() {
        let fields: Vec<f64> = line
            .split(',')
            .map(|f| f.parse().expect("a number"))
            .collect();
        for (c, name) in columns.iter().enumerate() {
            assert_eq!(
                fields[c],
                v[name][k].as_f64().expect("a number"),
                "row {k} {name}"
            );
        }
    }

    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_limb"))
        .args(["simulate", "--t-end", "100s", "--out", "-"])
        .stdout(full)
        .output()
        .expect("limb runs");
    assert_ne!(out.status.code(), Some(0));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("No space left"), "{stderr}");
}
