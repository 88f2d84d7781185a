//! `limb control` as a user runs it: the report, the JSON contract, the CSV and SVG
//! files, and bad input refused with exit code 2 before any work. (Coarse meshes keep
//! the debug build quick; the solver's accuracy is tested in model-core.)

use crate::common::{limb, scratch};

#[test]
fn the_report_names_status_effort_torques_work_defect_and_solve() {
    let (code, stdout, stderr) = limb(&[
        "control",
        "--step-length",
        "0.70m",
        "--cadence",
        "110/min",
        "--nodes",
        "20",
    ]);
    assert_eq!(code, 0, "{stderr}\n{stdout}");
    for needle in [
        "status: optimal",
        "period T = 1.090909 s",
        "amplitude A = ",
        "effort J = ",
        "hip: effort ",
        "peak ",
        "RMS ",
        "work +",
        "defect: ",
        "SQP iterations",
        "Hermite-Simpson",
        "20 intervals",
    ] {
        assert!(stdout.contains(needle), "missing `{needle}` in\n{stdout}");
    }
    assert!(!stdout.contains("knee: effort"), "hip only\n{stdout}");
}

#[test]
fn json_out_and_plot_hold_the_contract_and_agree() {
    let dir = scratch("control");
    let csv = dir.join("swing.csv");
    let svg = dir.join("swing.svg");
    let (code, stdout, stderr) = limb(&[
        "control",
        "--step-length",
        "70cm",
        "--cadence",
        "110/min",
        "--actuate",
        "hip,knee",
        "--nodes",
        "20",
        "--json",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}\n{stdout}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["status"], "optimal");
    for key in [
        "period_s",
        "amplitude_rad",
        "effort_n2m2s",
        "peak_hip_nm",
        "rms_hip_nm",
        "peak_knee_nm",
        "hip_positive_work_j",
        "knee_positive_work_j",
        "defect_rad",
        "solve_ms",
    ] {
        assert!(v[key].is_f64(), "{key}: {}", v[key]);
    }
    assert!(v["iterations"].is_u64());
    for key in ["theta1_rad", "theta2_rad", "omega1_rad_s", "omega2_rad_s"] {
        assert!(v["initial_state"][key].is_f64(), "{key}");
    }
    let samples = &v["samples"];
    let column = |k: &str| -> Vec<f64> {
        samples[k]
            .as_array()
            .unwrap_or_else(|| panic!("samples.{k}"))
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let t = column("t_s");
    assert_eq!(t.len(), 41, "nodes and midpoints of 20 intervals");
    for k in [
        "theta1_rad",
        "theta2_rad",
        "omega1_rad_s",
        "omega2_rad_s",
        "hip_nm",
        "knee_nm",
    ] {
        assert_eq!(column(k).len(), t.len(), "{k}");
    }
    // The stride's definition: T = 2 * 60 s / cadence, extremes +-A at 0 and T/2.
    let period = v["period_s"].as_f64().unwrap();
    assert!((period - 120.0 / 110.0).abs() < 1e-12);
    assert!((t[40] - period).abs() < 1e-12);
    let a = v["amplitude_rad"].as_f64().unwrap();
    let theta1 = column("theta1_rad");
    assert!((theta1[0] - a).abs() < 1e-8 && (theta1[20] + a).abs() < 1e-8);
    assert!((theta1[40] - theta1[0]).abs() < 1e-8);
    assert_eq!(
        v["initial_state"]["theta1_rad"].as_f64().unwrap(),
        theta1[0]
    );
    // RMS^2 T is the joint's effort, and the two joints' efforts add up to J.
    let rms = |j: &str| v[format!("rms_{j}_nm")].as_f64().unwrap();
    let effort = v["effort_n2m2s"].as_f64().unwrap();
    assert!(((rms("hip").powi(2) + rms("knee").powi(2)) * period / effort - 1.0).abs() < 1e-9);
    let peak = v["peak_hip_nm"].as_f64().unwrap();
    assert!(column("hip_nm")
        .iter()
        .all(|u| u.abs() <= peak * (1.0 + 1e-12)));
    // The CSV holds the same samples.
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t_s,theta1_rad,theta2_rad,omega1_rad_s,omega2_rad_s,hip_nm,knee_nm")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 41);
    assert_eq!(rows[20][1], theta1[20]);
    assert_eq!(rows[7][6], column("knee_nm")[7]);
    let figure = std::fs::read_to_string(&svg).unwrap();
    assert!(figure.starts_with("<svg") && figure.contains("torque [N m]"));
    let leftovers = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .contains(".tmp-")
        })
        .count();
    assert_eq!(leftovers, 0, "no temporary files left behind");
}

#[test]
fn bad_input_is_refused_with_exit_code_2_naming_the_field() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["--cadence", "0/min"],
            "cadence = 0 steps/min is out of range",
        ),
        (&["--cadence", "110"], "--cadence: "),
        (&["--step-length", "2m"], "longer than the leg allows"),
        (
            &["--actuate", "ankle"],
            "--actuate ankle: `ankle` is not a joint of this model; its joints are hip, knee",
        ),
        (&["--range", "knee=0deg..-90deg"], "--range knee=0deg..-90deg: the range is empty"),
        (&["--starts", "0"], "--starts 0 is out of range"),
        (&["--amplitude", "20deg"], "--amplitude and --period go together"),
        (&["--nodes", "41"], "nodes = 41"),
        (&["--out", "swing.txt"], "must name a .csv file"),
        (&["--plot", "swing.png"], "must name an .svg file"),
        (&["--population", "martian"], "martian"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["control"];
        for (flag, default) in [("--step-length", "0.7m"), ("--cadence", "110/min")] {
            if !extra.contains(&flag) {
                args.extend([flag, default]);
            }
        }
        args.extend_from_slice(extra);
        let (code, stdout, stderr) = limb(&args);
        assert_eq!(code, 2, "{extra:?}: {stderr}");
        assert!(stdout.is_empty(), "{extra:?}: {stdout}");
        assert!(stderr.contains(needle), "{extra:?}: {stderr}");
    }
}

#[test]
fn a_cadence_sweep_writes_table_json_csv_and_svg_and_finds_the_passive_swing() {
    let dir = scratch("control-sweep");
    let csv = dir.join("sweep.csv");
    let svg = dir.join("sweep.svg");
    let args = [
        "control",
        "--sweep",
        "cadence=76/min..96/min",
        "--steps",
        "5",
        "--step-length",
        "0.6m",
        "--nodes",
        "20",
    ];
    let (code, text, stderr) = limb(&args);
    assert_eq!(code, 0, "{stderr}\n{text}");
    // Up to 96/min only two points lie 15 % above the passive frequency: no exponent.
    for needle in [
        "cadence [steps/min]",
        "effort [N^2 m^2 s]",
        "passive leg: next to no torque at cadence",
        "growth with frequency: not fitted",
    ] {
        assert!(text.contains(needle), "missing `{needle}` in\n{text}");
    }
    let mut json_args = args.to_vec();
    let (csv_s, svg_s) = (csv.to_str().unwrap(), svg.to_str().unwrap());
    json_args.extend(["--json", "--out", csv_s, "--plot", svg_s]);
    let (code, stdout, stderr) = limb(&json_args);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["variable"], "cadence");
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 5);
    let values: Vec<f64> = points
        .iter()
        .map(|p| p["value"].as_f64().unwrap())
        .collect();
    assert_eq!(values, [76.0, 81.0, 86.0, 91.0, 96.0]);
    // The free swing of the Bulgarian leg at this amplitude lies between the grid's
    // points, and needs less effort than any of them.
    let passive = &v["passive"];
    let at = passive["value"].as_f64().unwrap();
    assert!(at > 76.0 && at < 96.0, "{passive}");
    let least = points
        .iter()
        .map(|p| p["effort_n2m2s"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(passive["effort_n2m2s"].as_f64().unwrap() < least);
    let table = std::fs::read_to_string(&csv).unwrap();
    assert!(table.starts_with("cadence_steps_per_min,status,effort_n2m2s,"));
    assert_eq!(table.lines().count(), 6);
    assert!(std::fs::read_to_string(&svg)
        .unwrap()
        .contains("effort [N^2 m^2 s]"));
}

#[test]
fn bad_sweeps_are_refused_with_exit_code_2() {
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "--sweep",
                "cadence=100/min..80/min",
                "--step-length",
                "0.6m",
            ],
            "empty or inverted",
        ),
        (
            &[
                "--sweep",
                "cadence=80/min..100/min",
                "--step-length",
                "0.6m",
                "--cadence",
                "90/min",
            ],
            "--cadence cannot be given with --sweep cadence",
        ),
        (
            &["--sweep", "speed=1m/s..2m/s", "--step-length", "0.6m"],
            "expected cadence=LOW..HIGH",
        ),
        (
            &["--sweep", "step-length=0.5m..0.6m"],
            "--cadence is required",
        ),
        (
            &[
                "--sweep",
                "cadence=80/min..100/min",
                "--step-length",
                "0.6m",
                "--steps",
                "1",
            ],
            "--steps 1",
        ),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["control"];
        args.extend_from_slice(extra);
        let (code, _, stderr) = limb(&args);
        assert_eq!(code, 2, "{extra:?}: {stderr}");
        assert!(stderr.contains(needle), "{extra:?}: {stderr}");
    }
}

#[test]
fn the_found_torque_through_limb_simulate_reproduces_the_motion_to_the_stated_defect() {
    let dir = scratch("control-resimulate");
    let (code, stdout, stderr) = limb(&[
        "control",
        "--step-length",
        "0.70m",
        "--cadence",
        "110/min",
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let column = |k: &str| -> Vec<f64> {
        v["samples"][k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (t, hip) = (column("t_s"), column("hip_nm"));
    let (theta1, theta2) = (column("theta1_rad"), column("theta2_rad"));
    // The hip torque as a torque file (`t_s,torque_nm`, interpolated linearly).
    let file = dir.join("hip.csv");
    let mut csv = String::from("t_s,torque_nm\n");
    for (ti, ui) in t.iter().zip(&hip) {
        csv.push_str(&format!("{ti:?},{ui:?}\n"));
    }
    std::fs::write(&file, csv).unwrap();
    let x = &v["initial_state"];
    let q = |k: &str, unit: &str| format!("{:?}{unit}", x[k].as_f64().unwrap());
    let period = *t.last().unwrap();
    let intervals = t.len() - 1;
    let torque = format!("hip={}", file.display());
    let (t1, t2, w1, w2) = (
        q("theta1_rad", "rad"),
        q("theta2_rad", "rad"),
        q("omega1_rad_s", "rad/s"),
        q("omega2_rad_s", "rad/s"),
    );
    let (t_end, every) = (format!("{period:?}s"), format!("{:?}s", period / 8.0));
    let (code, run, stderr) = limb(&[
        "simulate", "--torque", &torque, "--theta1", &t1, "--theta2", &t2, "--omega1", &w1,
        "--omega2", &w2, "--t-end", &t_end, "--sample", &every, "--rtol", "1e-11", "--out", "-",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let mut worst = 0.0f64;
    let mut compared = 0;
    for line in run.lines().skip(1) {
        let row: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        let k = (row[0] / (period / intervals as f64)).round() as usize;
        worst = worst
            .max((row[1] - theta1[k]).abs())
            .max((row[2] - theta2[k]).abs());
        compared += 1;
    }
    assert_eq!(compared, 9);
    // The stated defect is the collocated (quadratic) torque's; the file's linear
    // interpolation between the samples adds an error of about 1e-4 rad here.
    let defect = v["defect_rad"].as_f64().unwrap();
    assert!(
        worst <= 1.5 * defect,
        "{worst} vs the stated defect {defect}"
    );
}
