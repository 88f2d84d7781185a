//! What a new user's pass over the CLI found (issue 22), each as the behaviour that
//! mends it: outputs checked by writing before the work, a diverged run an error,
//! options refused or let through to limb's own range messages, the exit codes in
//! `--help`.

use super::common::{limb, scratch};
use std::time::{Duration, Instant};

/// A directory in which no process, not even root, can create a file: the kernel's
/// process file system refuses every new name.
const UNWRITABLE_DIR: &str = "/proc";

/// The names left in `dir`.
fn left_in(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .expect("scratch lists")
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .collect()
}

/// A scratch directory made read-only, if this process then really cannot create a
/// file in it (it can as root): None where the permission does not bind.
fn read_only_dir(name: &str) -> Option<super::common::Scratch> {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch(name);
    std::fs::set_permissions(&*dir, std::fs::Permissions::from_mode(0o555)).ok()?;
    let probe = dir.join("probe");
    if std::fs::write(&probe, b"x").is_ok() {
        let _ = std::fs::remove_file(&probe);
        let _ = std::fs::set_permissions(&*dir, std::fs::Permissions::from_mode(0o755));
        return None;
    }
    Some(dir)
}

#[test]
fn an_output_that_cannot_be_created_stops_the_run_before_any_file_is_written() {
    let dir = scratch("findings-unwritable-plot");
    let csv = dir.join("ok.csv");
    let plot = format!("{UNWRITABLE_DIR}/x.svg");
    let (code, _, err) = limb(&[
        "simulate",
        "--t-end",
        "1s",
        "--out",
        csv.to_str().expect("UTF-8"),
        "--plot",
        &plot,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--plot") && err.contains("cannot create"),
        "{err}"
    );
    assert!(left_in(&dir).is_empty(), "left: {:?}", left_in(&dir));
    // The same with the trajectory itself unwritable.
    let (code, _, err) = limb(&[
        "simulate",
        "--t-end",
        "1s",
        "--out",
        &format!("{UNWRITABLE_DIR}/run.csv"),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--out"), "{err}");
    // A read-only directory, where the permission binds this process.
    if let Some(ro) = read_only_dir("findings-read-only") {
        let svg = ro.join("x.svg");
        let (code, _, err) = limb(&[
            "simulate",
            "--t-end",
            "1s",
            "--out",
            csv.to_str().expect("UTF-8"),
            "--plot",
            svg.to_str().expect("UTF-8"),
        ]);
        assert_eq!(code, 2, "{err}");
        assert!(!csv.exists(), "{} was written", csv.display());
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(&*ro, std::fs::Permissions::from_mode(0o755));
    }
}

#[test]
fn a_walk_sweep_with_an_unwritable_plot_fails_before_sweeping() {
    let started = Instant::now();
    let (code, _, err) = limb(&[
        "walk",
        "--model",
        "simplest",
        "--sweep",
        "slope=0.01rad..0.02rad",
        "--steps",
        "40",
        "--plot",
        &format!("{UNWRITABLE_DIR}/sweep.svg"),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--plot"), "{err}");
    // No slope was swept: no progress line, and no sweep's time.
    assert!(!err.contains("slopes"), "{err}");
    assert!(
        started.elapsed() < Duration::from_secs(5),
        "{:?}",
        started.elapsed()
    );
}

#[test]
fn a_diverged_run_is_an_error_with_its_time_and_leaves_no_file() {
    let dir = scratch("findings-diverged");
    let csv = dir.join("nan.csv");
    let (code, _, err) = limb(&[
        "simulate",
        "--method",
        "rk4",
        "--step",
        "10s",
        "--out",
        csv.to_str().expect("UTF-8"),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("not finite") && err.contains("at t = "),
        "{err}"
    );
    assert!(left_in(&dir).is_empty(), "left: {:?}", left_in(&dir));
    // The same run to stdout, as JSON, and read by `gait`.
    let (code, out, err) = limb(&[
        "simulate", "--method", "rk4", "--step", "10s", "--format", "json",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(out.is_empty(), "{out}");
    let (code, _, err) = limb(&["gait", "--method", "rk4", "--step", "10s"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not finite"), "{err}");
}

#[test]
fn tolerances_with_a_fixed_step_method_are_refused() {
    for method in ["rk4", "gauss", "gauss3"] {
        for flag in ["--rtol", "--atol"] {
            let (code, _, err) = limb(&[
                "simulate", "--t-end", "1s", "--method", method, flag, "1e-6",
            ]);
            assert_eq!(code, 2, "{method} {flag}: {err}");
            assert!(err.contains(flag) && err.contains("adaptive"), "{err}");
        }
    }
    // The adaptive methods still take them.
    let (code, _, err) = limb(&[
        "simulate", "--t-end", "1s", "--method", "dopri5", "--rtol", "1e-8",
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn negative_values_reach_limbs_own_range_messages() {
    let cases: [&[&str]; 3] = [
        &["simulate", "--sample", "-1ms"],
        &[
            "simulate", "--height", "180cm", "--mass", "-70kg", "--sex", "male",
        ],
        &[
            "gait", "--height", "-180cm", "--mass", "70kg", "--sex", "male",
        ],
    ];
    for args in cases {
        let (code, _, err) = limb(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(!err.contains("unexpected argument"), "{args:?}: {err}");
        assert!(err.contains("cannot be negative"), "{args:?}: {err}");
    }
}

#[test]
fn an_infinite_mass_in_a_model_file_must_be_finite() {
    let dir = scratch("findings-infinite-mass");
    let file = dir.join("inf.toml");
    std::fs::write(
        &file,
        "name = \"rod\"\ngravity = 9.81\n\n[[segment]]\nname = \"a\"\nlength = 0.4\nmass = inf\ncom = 0.2\ninertia = 0.1\n",
    )
    .expect("write the model");
    let (code, _, err) = limb(&[
        "simulate",
        "--model",
        file.to_str().expect("UTF-8"),
        "--t-end",
        "1s",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("must be finite, got inf"), "{err}");
    assert!(!err.contains("positive"), "{err}");
}

#[test]
fn the_step_cap_is_a_documented_settable_flag() {
    let (code, out, _) = limb(&["simulate", "--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("--max-steps"), "{out}");
    let (code, _, err) = limb(&["simulate", "--t-end", "1s", "--max-steps", "10"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("more than 10 steps") && err.contains("--max-steps"),
        "{err}"
    );
    // 1 s of rk4 at 1 ms is 1000 steps (give or take the last): within a cap of 1001, beyond one of 999.
    let rk4 = [
        "simulate", "--t-end", "1s", "--method", "rk4", "--step", "1ms",
    ];
    let (code, _, err) = limb(&[&rk4[..], &["--max-steps", "1001"]].concat());
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = limb(&[&rk4[..], &["--max-steps", "999"]].concat());
    assert_eq!(code, 1, "{err}");
    for bad in ["0", "-5", "100000000000"] {
        let (code, _, err) = limb(&["simulate", "--t-end", "1s", "--max-steps", bad]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains("--max-steps"), "{bad}: {err}");
    }
}

#[test]
fn exit_status_3_is_documented_where_a_command_returns_it() {
    for (command, words) in [
        ("control", "3 infeasible"),
        ("walk", "with --sweep"),
        ("fit", "3 the target is unreachable"),
    ] {
        let (code, out, _) = limb(&[command, "--help"]);
        assert_eq!(code, 0);
        assert!(
            out.contains("Exit status") && out.contains(words),
            "{command}: {out}"
        );
    }
}

/// The number after `key = ` in `line`.
fn value_after(line: &str, key: &str) -> f64 {
    let at = line
        .find(&format!("{key} = "))
        .unwrap_or_else(|| panic!("{key} in {line}"));
    line[at + key.len() + 3..]
        .split_whitespace()
        .next()
        .and_then(|v| v.trim_end_matches(',').parse().ok())
        .unwrap_or_else(|| panic!("a number after {key} in {line}"))
}

#[test]
fn an_individual_s_segments_are_said_with_their_parameters() {
    let individual = ["--height", "180cm", "--mass", "78kg", "--sex", "male"];
    let (code, _, err) = limb(&[&["gait", "--t-end", "5s"][..], &individual[..]].concat());
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("de-leva"), "{err}");
    let thigh = err
        .lines()
        .find(|l| {
            l.trim_start_matches("limb:")
                .trim_start()
                .starts_with("thigh")
        })
        .unwrap_or_else(|| panic!("no thigh line: {err}"));
    // de Leva (1996) Table 4, male thigh: 422.2 mm for a stature of 1741 mm, scaled
    // to 1.80 m; 14.16 % of the body mass; the centre of mass at 40.95 % of the length.
    let length = 0.4222 * 1.80 / 1.741;
    assert!((value_after(thigh, "L") - length).abs() < 1e-4, "{thigh}");
    assert!(
        (value_after(thigh, "m") - 0.1416 * 78.0).abs() < 1e-3,
        "{thigh}"
    );
    assert!(
        (value_after(thigh, "C") - 0.4095 * length).abs() < 1e-4,
        "{thigh}"
    );
    assert!(value_after(thigh, "I") > 0.0, "{thigh}");
    assert!(
        err.lines()
            .any(|l| l.contains("shank") && l.contains("I = ")),
        "{err}"
    );
}

#[test]
fn equations_take_the_individual_flags_and_print_their_values() {
    let individual = ["--height", "180cm", "--mass", "78kg", "--sex", "male"];
    let (code, out, err) = limb(&[&["equations"][..], &individual[..]].concat());
    assert_eq!(code, 0, "{err}");
    let l1 = out
        .lines()
        .find(|l| l.trim_start_matches('#').trim_start().starts_with("L1 = "))
        .unwrap_or_else(|| panic!("no L1 value: {out}"));
    assert!(
        (value_after(l1, "L1") - 0.4222 * 1.80 / 1.741).abs() < 1e-12,
        "{l1}"
    );
    assert!(out.contains("K = "), "the equations follow: {out}");
    let (code, out, err) =
        limb(&[&["equations", "--format", "json"][..], &individual[..]].concat());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let m1 = v["values"]
        .as_array()
        .and_then(|a| a.iter().find(|p| p[0] == "m1"))
        .and_then(|p| p[1].as_f64())
        .expect("m1 in values");
    assert!((m1 - 0.1416 * 78.0).abs() < 1e-12, "{m1}");
    // A population's values too, and refusals where the values cannot apply.
    let (code, out, _) = limb(&["equations", "--population", "german"]);
    assert_eq!(code, 0);
    assert!(out.contains("german population"), "{out}");
    let (code, _, err) = limb(&["equations", "--inertia", "rigid"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--inertia"), "{err}");
    let (code, _, err) = limb(&[&["equations", "--segments", "3"][..], &individual[..]].concat());
    assert_eq!(code, 2, "{err}");
}

#[test]
fn a_simulate_plot_draws_every_segment_under_its_name_and_only_a_knee_hyperextends() {
    let dir = scratch("findings-arm-plot");
    let svg = dir.join("arm.svg");
    let (code, _, err) = limb(&[
        "simulate",
        "--model",
        "arm",
        "--theta",
        "20deg,10deg,0deg",
        "--omega",
        "0rad/s,0rad/s,0rad/s",
        "--t-end",
        "1s",
        "--format",
        "csv",
        "--out",
        dir.join("arm.csv").to_str().expect("UTF-8"),
        "--plot",
        svg.to_str().expect("UTF-8"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("knee") && !err.contains("hyperext"), "{err}");
    let text = std::fs::read_to_string(&svg).expect("the plot");
    for label in ["theta1 (upper_arm)", "theta2 (forearm)", "theta3 (hand)"] {
        assert!(text.contains(label), "missing {label}");
    }
    assert!(!text.contains("thigh") && !text.contains("shank"));
    // The paper's leg keeps its knee.
    let (code, _, err) = limb(&[
        "simulate",
        "--t-end",
        "1s",
        "--format",
        "csv",
        "--out",
        dir.join("leg.csv").to_str().expect("UTF-8"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("knee hyperextended"), "{err}");
}
