//! Outputs that say what they are (issue 23): progress on stderr only, `--degrees`,
//! the `meta` and `units` objects, CSV comment lines and `--from-meta` reruns.

use crate::common::{limb, scratch};
use std::process::Command;

/// Runs `limb` with `args` and the environment `env`: (exit code, stdout, stderr).
fn limb_env(args: &[&str], env: &[(&str, &str)]) -> (i32, Vec<u8>, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_limb"));
    cmd.args(args).env_remove("LIMB_PROGRESS");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("limb runs");
    (
        out.status.code().unwrap_or(-1),
        out.stdout,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const SWEEP: [&str; 8] = [
    "chaos",
    "--sweep",
    "theta=5deg..25deg",
    "--steps",
    "3",
    "--t-end",
    "5s",
    "--json",
];

#[test]
fn forced_progress_goes_to_stderr_and_leaves_stdout_byte_identical() {
    let (code, plain, quiet_err) = limb_env(&SWEEP, &[]);
    assert_eq!(code, 0, "{quiet_err}");
    let (code, shown, err) = limb_env(&SWEEP, &[("LIMB_PROGRESS", "1")]);
    assert_eq!(code, 0, "{err}");
    let progress: Vec<&str> = err.lines().filter(|l| l.contains("chaos sweep")).collect();
    assert!(!progress.is_empty(), "no progress lines: {err}");
    assert!(
        progress.last().unwrap().contains("3/3 angles"),
        "the last line counts every angle: {progress:?}"
    );
    // The JSON's date is the only difference between two runs.
    let strip = |b: &[u8]| {
        let mut v: serde_json::Value = serde_json::from_slice(b).unwrap();
        v["meta"]["date_utc"] = serde_json::Value::Null;
        v
    };
    assert_eq!(strip(&plain), strip(&shown));
    let text = |b: &[u8]| String::from_utf8(b.to_vec()).unwrap();
    let date = |b: &[u8]| strip_date(&text(b));
    assert_eq!(date(&plain), date(&shown), "stdout differs beyond the date");
}

/// The text with the value of `"date_utc"` blanked.
fn strip_date(text: &str) -> String {
    let v: serde_json::Value = serde_json::from_str(text).expect("JSON");
    match v["meta"]["date_utc"].as_str() {
        Some(d) => text.replace(d, "DATE"),
        None => text.to_string(),
    }
}

#[test]
fn without_a_terminal_or_the_variable_and_with_quiet_no_progress_is_printed() {
    let (code, _, err) = limb_env(&SWEEP, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("sweep"), "stderr is not a terminal: {err}");
    let mut quiet = SWEEP.to_vec();
    quiet.push("--quiet");
    let (code, _, err) = limb_env(&quiet, &[("LIMB_PROGRESS", "1")]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("sweep"), "--quiet silences it: {err}");
}

/// A fit with eight starts, as JSON, of a target the leg cannot reach: every start runs
/// to its end (a start that reaches cancels the later ones, at a moment that depends on
/// the threads, which would change the work tallies), so two runs print the same bytes
/// but for the date and the solver's wall time.
const FIT: [&str; 8] = [
    "fit",
    "--step-length",
    "0.3m",
    "--cadence",
    "40/min",
    "--starts",
    "8",
    "--json",
];

#[test]
fn a_fit_of_many_starts_counts_them_on_stderr_and_leaves_stdout_alone() {
    let (code, plain, err) = limb_env(&FIT, &[]);
    assert_eq!(code, 3, "unreachable: {err}");
    assert!(!err.contains("fitting"), "stderr is not a terminal: {err}");
    let (code, shown, err) = limb_env(&FIT, &[("LIMB_PROGRESS", "1")]);
    assert_eq!(code, 3, "unreachable: {err}");
    let progress: Vec<&str> = err.lines().filter(|l| l.contains("fitting")).collect();
    assert!(!progress.is_empty(), "no progress lines: {err}");
    let last = progress.last().unwrap();
    assert!(
        last.contains("8/8 starts") && last.contains("ETA"),
        "the last line counts every start: {progress:?}"
    );
    // The date and the solver's wall time are the only differences between two runs.
    let strip = |b: &[u8]| {
        let text = String::from_utf8(b.to_vec()).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let ms = v["solve_ms"].to_string();
        strip_date(&text).replace(&format!("\"solve_ms\": {ms}"), "MS")
    };
    assert!(strip(&plain).contains("MS"), "solve_ms is blanked");
    assert_eq!(
        strip(&plain),
        strip(&shown),
        "stdout differs beyond the times"
    );
    let mut quiet = FIT.to_vec();
    quiet.push("--quiet");
    let (code, _, err) = limb_env(&quiet, &[("LIMB_PROGRESS", "1")]);
    assert_eq!(code, 3, "{err}");
    assert!(!err.contains("fitting"), "--quiet silences it: {err}");
}

/// The rows of a CSV text without its `#` lines: (header, rows of numbers).
fn csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines
        .next()
        .expect("a header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn degrees_are_the_radians_times_180_over_pi_to_the_last_digit() {
    let dir = scratch("degrees");
    let (rad, deg) = (dir.join("rad.csv"), dir.join("deg.csv"));
    for (path, extra) in [(&rad, None), (&deg, Some("--degrees"))] {
        let mut args = vec!["simulate", "--t-end", "2s", "--out", path.to_str().unwrap()];
        args.extend(extra);
        let (code, _, err) = limb(&args);
        assert_eq!(code, 0, "{err}");
    }
    let (h_rad, r_rad) = csv(&std::fs::read_to_string(&rad).unwrap());
    let (h_deg, r_deg) = csv(&std::fs::read_to_string(&deg).unwrap());
    assert_eq!(
        h_deg,
        [
            "t_s",
            "theta1_deg",
            "theta2_deg",
            "omega1_deg_s",
            "omega2_deg_s",
            "energy_j"
        ]
    );
    assert_eq!(r_rad.len(), 201);
    assert_eq!(r_rad.len(), r_deg.len());
    for (a, b) in r_rad.iter().zip(&r_deg) {
        for (k, name) in h_rad.iter().enumerate() {
            let (x, y): (f64, f64) = (a[k].parse().unwrap(), b[k].parse().unwrap());
            if name.ends_with("_rad") || name.ends_with("_rad_s") {
                // Both are printed as shortest round-trip decimals: the degree value
                // read back is the radian value read back times 180/pi, to the bit.
                assert_eq!(
                    y,
                    x * (180.0 / std::f64::consts::PI),
                    "{name}: {x} rad, {y} deg"
                );
            } else {
                assert_eq!(a[k], b[k], "{name} is not an angle and stays as it is");
            }
        }
    }
}

/// Checks that the CSV `deg` is the CSV `rad` with every angle column (`_rad`,
/// `_rad_s`) renamed to `_deg`/`_deg_s` and its values times 180/pi to the bit (both
/// are printed as shortest round-trip decimals), every other column as it is.
fn assert_degrees_of(rad: &str, deg: &str) {
    let (h_rad, r_rad) = csv(rad);
    let (h_deg, r_deg) = csv(deg);
    let renamed: Vec<String> = h_rad
        .iter()
        .map(
            |c| match (c.strip_suffix("_rad_s"), c.strip_suffix("_rad")) {
                (Some(base), _) => format!("{base}_deg_s"),
                (None, Some(base)) => format!("{base}_deg"),
                _ => c.clone(),
            },
        )
        .collect();
    assert_eq!(h_deg, renamed);
    assert!(h_rad.iter().any(|c| c.ends_with("_rad")), "{h_rad:?}");
    assert!(!r_rad.is_empty());
    assert_eq!(r_rad.len(), r_deg.len());
    for (a, b) in r_rad.iter().zip(&r_deg) {
        for (k, name) in h_rad.iter().enumerate() {
            if name.ends_with("_rad") || name.ends_with("_rad_s") {
                let (x, y): (f64, f64) = (a[k].parse().unwrap(), b[k].parse().unwrap());
                assert_eq!(
                    y,
                    x * (180.0 / std::f64::consts::PI),
                    "{name}: {x} rad, {y} deg"
                );
            } else {
                assert_eq!(a[k], b[k], "{name} is not an angle and stays as it is");
            }
        }
    }
}

#[test]
fn chaos_sweep_csv_and_section_plot_in_degrees() {
    let dir = scratch("chaos-degrees");
    let (rad, deg) = (dir.join("rad.csv"), dir.join("deg.csv"));
    for (path, extra) in [(&rad, None), (&deg, Some("--degrees"))] {
        let mut args = vec![
            "chaos",
            "--sweep",
            "theta=5deg..25deg",
            "--steps",
            "3",
            "--t-end",
            "5s",
            "--out",
            path.to_str().unwrap(),
        ];
        args.extend(extra);
        let (code, _, err) = limb(&args);
        assert_eq!(code, 0, "{err}");
    }
    let (rad, deg) = (
        std::fs::read_to_string(&rad).unwrap(),
        std::fs::read_to_string(&deg).unwrap(),
    );
    assert!(rad.starts_with("# "), "meta lines first: {rad}");
    assert!(deg.contains("\ntheta_deg,lambda_max_per_s,"), "{deg}");
    assert_degrees_of(&rad, &deg);
    // The sweep's first angle is 5 deg: the degree column says so.
    let (_, rows) = csv(&deg);
    assert!((rows[0][0].parse::<f64>().unwrap() - 5.0).abs() < 1e-12);

    // The Poincare section of one run, in degrees.
    let svg = dir.join("section.svg");
    let (code, _, err) = limb(&[
        "chaos",
        "--theta",
        "25deg,25deg",
        "--t-end",
        "20s",
        "--poincare",
        svg.to_str().unwrap(),
        "--degrees",
    ]);
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(&svg).unwrap();
    for label in [
        "theta2 [deg]",
        "omega2 [deg/s]",
        "from theta = (25.0000, 25.0000) deg",
    ] {
        assert!(svg.contains(label), "the section lacks {label}");
    }
    assert!(!svg.contains("[rad"), "no axis left in rad");
    // --out is the sweep's table: refused for one run.
    let (code, _, err) = limb(&["chaos", "--t-end", "5s", "--out", "x.csv"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--out") && err.contains("--sweep"), "{err}");
}

#[test]
fn walk_sweep_csv_and_diagram_in_degrees() {
    let dir = scratch("walk-degrees");
    let (rad, deg) = (dir.join("rad.csv"), dir.join("deg.csv"));
    let (svg_rad, svg_deg) = (dir.join("rad.svg"), dir.join("deg.svg"));
    for (path, svg, extra) in [(&rad, &svg_rad, None), (&deg, &svg_deg, Some("--degrees"))] {
        let mut args = vec![
            "walk",
            "--model",
            "simplest",
            "--sweep",
            "slope=0.014rad..0.0195rad",
            "--steps",
            "4",
            "--strides",
            "40",
            "--out",
            path.to_str().unwrap(),
            "--plot",
            svg.to_str().unwrap(),
        ];
        args.extend(extra);
        let (code, _, err) = limb(&args);
        assert_eq!(code, 0, "{err}");
    }
    let (rad, deg) = (
        std::fs::read_to_string(&rad).unwrap(),
        std::fs::read_to_string(&deg).unwrap(),
    );
    assert!(rad.starts_with("# "), "meta lines first: {rad}");
    assert!(
        rad.contains("\nslope_rad,curve,stance_angle_rad\n"),
        "{rad}"
    );
    assert_degrees_of(&rad, &deg);
    // The first slope of the sweep, 0.014 rad, in both files.
    let (_, rows) = csv(&rad);
    assert_eq!(rows[0][0].parse::<f64>().unwrap(), 0.014);
    assert!(rows.iter().any(|r| r[1] == "attractor") && rows.iter().any(|r| r[1] == "period_one"));
    let svg = std::fs::read_to_string(&svg_deg).unwrap();
    assert!(
        svg.contains("slope gamma (deg)") && svg.contains("stance angle after heel strike (deg)"),
        "the diagram is in degrees"
    );
    let svg = std::fs::read_to_string(&svg_rad).unwrap();
    assert!(
        svg.contains("slope gamma (rad)"),
        "and in rad without --degrees"
    );
    // --out belongs to --sweep.
    let (code, _, err) = limb(&[
        "walk", "--model", "simplest", "--slope", "0.01rad", "--out", "x.csv",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--out"), "{err}");
}

#[test]
fn csv_files_carry_their_meta_as_comments_unless_told_not_to() {
    let dir = scratch("csv-meta");
    let (with, without) = (dir.join("with.csv"), dir.join("without.csv"));
    let (code, _, err) = limb(&[
        "simulate",
        "--t-end",
        "0.1s",
        "--out",
        with.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = limb(&[
        "simulate",
        "--t-end",
        "0.1s",
        "--no-csv-meta",
        "--out",
        without.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let with = std::fs::read_to_string(&with).unwrap();
    let without = std::fs::read_to_string(&without).unwrap();
    for key in [
        "limb_version",
        "command_line",
        "model",
        "initial_state",
        "integrator",
        "date_utc",
    ] {
        assert!(
            with.contains(&format!("# {key}: ")),
            "no {key} line: {with}"
        );
    }
    assert!(without.starts_with("t_s,theta1_rad"), "{without}");
    let body = |t: &str| -> String {
        t.lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(body(&with), body(&without));
    // Stdout is a stream for another program: no comments there.
    let (code, out, err) = limb(&["simulate", "--t-end", "0.1s"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("t_s,"), "{out}");
}

/// Every numeric key of `v` (walked through objects and arrays), for the units check:
/// (key, key of the object it is in).
fn numeric_keys(v: &serde_json::Value, parent: &str, out: &mut Vec<(String, String)>) {
    fn numeric(v: &serde_json::Value) -> bool {
        v.is_number()
            || v.as_array()
                .is_some_and(|a| !a.is_empty() && a.iter().all(numeric))
    }
    match v {
        serde_json::Value::Object(map) => {
            for (k, x) in map {
                if k == "units" {
                    continue;
                }
                if numeric(x) {
                    out.push((k.clone(), parent.to_string()));
                }
                numeric_keys(x, k, out);
            }
        }
        serde_json::Value::Array(items) => items.iter().for_each(|x| numeric_keys(x, parent, out)),
        _ => {}
    }
}

/// Checks the meta's parts and that `units` names every numeric key of `text`.
fn check_meta_and_units(text: &str, command: &str) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_str(text).expect("JSON");
    let meta = &v["meta"];
    assert_eq!(meta["limb_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(meta["command_line"][0], "limb");
    assert_eq!(meta["command_line"][1], command);
    assert!(meta["date_utc"].as_str().is_some_and(|d| d.ends_with('Z')));
    assert!(meta["model"]["name"].is_string(), "{meta}");
    let mut keys = Vec::new();
    numeric_keys(&v, "", &mut keys);
    for (k, parent) in keys {
        assert!(
            v["units"][&k].is_string() || v["units"][format!("{parent}.{k}")].is_string(),
            "`units` does not name the unit of `{k}`: {}",
            v["units"]
        );
    }
    v
}

#[test]
fn simulate_json_names_the_unit_of_every_number_and_records_the_run() {
    let (code, out, err) = limb(&[
        "simulate", "--t-end", "0.5s", "--theta1", "20deg", "--format", "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v = check_meta_and_units(&out, "simulate");
    assert_eq!(v["units"]["theta1"], "rad");
    assert_eq!(v["units"]["omega2"], "rad/s");
    assert_eq!(v["units"]["energy"], "J");
    let meta = &v["meta"];
    assert_eq!(meta["initial_state"]["theta_rad"][0], 20f64.to_radians());
    assert_eq!(meta["integrator"]["method"], "DOP853");
    assert_eq!(meta["integrator"]["rtol"], 1e-10);
    // Table 1's Bulgarian thigh: 51 cm and 11 kg.
    assert_eq!(meta["model"]["segments"][0]["length_m"], 0.51);
    assert_eq!(meta["model"]["segments"][0]["mass_kg"], 11.0);
}

/// A number no other call in this process gets, for scratch directories' names.
fn unique() -> usize {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// Runs `first` (which prints JSON), then `limb CMD --from-meta` on its output after
/// `between` ran, and checks the two are the same bytes but for the date.
fn rerun_is_identical(first: &[&str], between: impl FnOnce()) {
    rerun_is_identical_with(|t| t.to_string(), first, between);
}

/// [`rerun_is_identical`] with `strip` blanking more than the date (a wall time).
fn rerun_is_identical_with(strip: fn(&str) -> String, first: &[&str], between: impl FnOnce()) {
    let dir = scratch(&format!("from-meta-{}-{}", first[0], unique()));
    let (code, out, err) = limb(first);
    assert!(code == 0 || code == 3, "{err}");
    check_meta_and_units(&out, first[0]);
    let recorded = dir.join("run.json");
    std::fs::write(&recorded, &out).unwrap();
    between();
    let (code2, again, err) = limb(&[first[0], "--from-meta", recorded.to_str().unwrap()]);
    assert_eq!(code2, code, "{err}");
    assert_eq!(
        strip(&strip_date(&again)),
        strip(&strip_date(&out)),
        "the rerun differs"
    );
}

#[test]
fn simulate_from_meta_reruns_the_paper_leg_byte_for_byte() {
    rerun_is_identical(
        &[
            "simulate", "--t-end", "1s", "--theta1", "15deg", "--method", "rk4", "--step", "2ms",
            "--format", "json",
        ],
        || {},
    );
}

#[test]
fn simulate_from_meta_rebuilds_a_model_file_that_is_gone() {
    let dir = scratch("from-meta-model");
    let model = dir.join("three.toml");
    let shipped = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/models/arm.toml");
    std::fs::copy(shipped, &model).unwrap();
    let m = model.to_str().unwrap().to_string();
    rerun_is_identical(
        &[
            "simulate",
            "--model",
            &m,
            "--t-end",
            "1s",
            "--theta",
            "20deg,10deg,0deg",
            "--omega",
            "0rad/s,0rad/s,0rad/s",
            "--format",
            "json",
        ],
        || std::fs::remove_file(&model).unwrap(),
    );
}

/// A `.bioMod` run reruns from its meta: the recorded text is read as a bioMod (not as
/// TOML), by a path and by a bare file name in the working directory (which names a
/// file as well), after the file is gone.
#[test]
fn simulate_from_meta_rebuilds_a_biomod_that_is_gone() {
    let dir = scratch("from-meta-biomod");
    let model = dir.join("leg.bioMod");
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/models/leg-with-foot.bioMod"
    );
    std::fs::copy(shipped, &model).unwrap();
    let m = model.to_str().unwrap().to_string();
    let run = |m: &str| {
        [
            "simulate",
            "--model",
            m,
            "--t-end",
            "1s",
            "--theta",
            "20deg,10deg,0deg",
            "--omega",
            "0rad/s,1rad/s,0rad/s",
            "--format",
            "json",
        ]
        .map(String::from)
    };
    let args = run(&m);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    rerun_is_identical(&args, || std::fs::remove_file(&model).unwrap());

    // `--model leg.bioMod` in the working directory, `--out run.json` beside it.
    std::fs::copy(shipped, &model).unwrap();
    let in_dir = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_limb"))
            .args(args)
            .current_dir(&*dir)
            .output()
            .expect("limb runs");
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let first = run("leg.bioMod");
    let mut first: Vec<&str> = first.iter().map(String::as_str).collect();
    first.extend(["--out", "run.json"]);
    let (code, err) = in_dir(&first);
    assert_eq!(code, 0, "{err}");
    let recorded = std::fs::read_to_string(dir.join("run.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&recorded).unwrap();
    assert_eq!(v["meta"]["model"]["file"]["path"], "leg.bioMod");
    std::fs::remove_file(&model).unwrap();
    let (code, err) = in_dir(&["simulate", "--from-meta", "run.json", "--out", "again.json"]);
    assert_eq!(code, 0, "{err}");
    let again = std::fs::read_to_string(dir.join("again.json")).unwrap();
    let strip_out = |t: &str| {
        let mut v: serde_json::Value = serde_json::from_str(&strip_date(t)).unwrap();
        v["meta"]["command_line"] = serde_json::Value::Null;
        v
    };
    assert_eq!(strip_out(&again), strip_out(&recorded), "the rerun differs");
    // The command line differs only by the --out given to the rerun.
    let line = |t: &str| {
        let v: serde_json::Value = serde_json::from_str(t).unwrap();
        v["meta"]["command_line"].clone()
    };
    let mut want = line(&recorded);
    let n = want.as_array().unwrap().len();
    want[n - 1] = "again.json".into();
    assert_eq!(line(&again), want);
}

#[test]
fn from_meta_refuses_a_change_to_the_run_and_another_command() {
    let dir = scratch("from-meta-refuse");
    let (code, out, err) = limb(&["simulate", "--t-end", "0.1s", "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let file = dir.join("run.json");
    std::fs::write(&file, out).unwrap();
    let f = file.to_str().unwrap();
    let (code, _, err) = limb(&["simulate", "--from-meta", f, "--t-end", "2s"]);
    assert_eq!(code, 2);
    assert!(err.contains("--t-end"), "{err}");
    let (code, _, err) = limb(&["walk", "--from-meta", f]);
    assert_eq!(code, 2);
    assert!(err.contains("limb simulate"), "{err}");
    // Output options may change: CSV to a file instead of the recorded JSON.
    let csv_out = dir.join("again.csv");
    let (code, _, err) = limb(&[
        "simulate",
        "--from-meta",
        f,
        "--format",
        "csv",
        "--out",
        csv_out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read_to_string(&csv_out)
        .unwrap()
        .contains("\nt_s,theta1_rad"));
}

/// The text with the wall-clock numbers of a solve (`solve_ms`) blanked, which differ
/// between two runs of the same solve like the date.
fn strip_wall_time(text: &str) -> String {
    text.lines()
        .map(|l| {
            if l.trim_start().starts_with("\"solve_ms\"") {
                "    \"solve_ms\": WALL,"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn control_from_meta_reruns_the_paper_leg_and_a_model_file() {
    rerun_is_identical_with(
        strip_wall_time,
        &[
            "control",
            "--step-length",
            "0.7m",
            "--cadence",
            "110/min",
            "--nodes",
            "20",
            "--json",
        ],
        || {},
    );
    let dir = scratch("from-meta-control-model");
    let model = dir.join("leg.toml");
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/models/paper-leg.toml"
    );
    std::fs::copy(shipped, &model).unwrap();
    let m = model.to_str().unwrap().to_string();
    rerun_is_identical_with(
        strip_wall_time,
        &[
            "control",
            "--model",
            &m,
            "--step-length",
            "0.6m",
            "--cadence",
            "100/min",
            "--nodes",
            "20",
            "--json",
        ],
        || std::fs::remove_file(&model).unwrap(),
    );
}

#[test]
fn walk_from_meta_reruns_the_paper_walker_and_a_walker_file() {
    rerun_is_identical(
        &["walk", "--model", "paper", "--slope", "0.05rad", "--json"],
        || {},
    );
    let dir = scratch("from-meta-walker-file");
    let model = dir.join("compass.toml");
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/models/compass-walker.toml"
    );
    std::fs::copy(shipped, &model).unwrap();
    let m = model.to_str().unwrap().to_string();
    rerun_is_identical(
        &["walk", "--model", &m, "--slope", "3deg", "--json"],
        || std::fs::remove_file(&model).unwrap(),
    );
}

#[test]
fn chaos_gait_and_modes_json_carry_meta_and_the_unit_of_every_number() {
    for (args, command) in [
        (&["chaos", "--t-end", "5s", "--json"][..], "chaos"),
        (
            &[
                "chaos",
                "--sweep",
                "theta=5deg..10deg",
                "--steps",
                "2",
                "--t-end",
                "5s",
                "--json",
            ][..],
            "chaos",
        ),
        (&["gait", "--swings", "2", "--json"][..], "gait"),
    ] {
        let (code, out, err) = limb(args);
        assert_eq!(code, 0, "{err}");
        let v = check_meta_and_units(&out, command);
        assert_eq!(v["meta"]["integrator"]["method"], "DOP853", "{args:?}");
    }
    let (code, out, err) = limb(&["modes", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["meta"]["command_line"][1], "modes");
    let mut keys = Vec::new();
    numeric_keys(&v, "", &mut keys);
    for (k, parent) in keys {
        assert!(
            v["units"][&k].is_string() || v["units"][format!("{parent}.{k}")].is_string(),
            "{k}"
        );
    }
}

#[test]
fn asymmetry_json_names_the_unit_of_every_number_walked_or_measured() {
    let trial = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/treadmill_walking.c3d"
    );
    for args in [
        &["asymmetry", "--json"][..],
        &[
            "asymmetry",
            "--right-scale",
            "1.04",
            "--harmonics",
            "3",
            "--json",
        ][..],
        &["asymmetry", "--measured", trial, "--json"][..],
    ] {
        let (code, out, err) = limb(args);
        assert_eq!(code, 0, "{args:?}: {err}");
        let v = check_meta_and_units(&out, "asymmetry");
        let units = &v["units"];
        // A phase difference is a fraction of the stride time, its mean and SD too.
        assert_eq!(units["pd_xcorr.mean"], "1 (fraction of the stride time)");
        assert_eq!(units["stride_time_s.sd"], "s");
        assert_eq!(units["mean_rad"], "rad");
        if !args.contains(&"--measured") {
            // A model walk records its legs, its start and its integrator.
            assert!(v["meta"]["model"]["left"].is_string(), "{args:?}");
            assert!(v["meta"]["initial_state"]["theta_rad"].is_array());
            assert_eq!(v["meta"]["integrator"]["method"], "DOP853");
        }
    }
}

#[test]
fn walk_at_one_slope_draws_the_gait_with_its_heel_strikes() {
    let dir = scratch("walk-gait-plot");
    let svg = dir.join("gait.svg");
    let (code, _, err) = limb(&[
        "walk",
        "--model",
        "compass",
        "--slope",
        "3deg",
        "--plot",
        svg.to_str().unwrap(),
        "--degrees",
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    for label in [
        "stance leg (theta1)",
        "swing leg (theta2)",
        "just before heel strike",
        "just after heel strike",
        "angle from the slope normal [deg]",
        "omega [deg/s]",
    ] {
        assert!(text.contains(label), "missing {label}");
    }
    let (code, _, err) = limb(&[
        "walk",
        "--model",
        "compass",
        "--slope",
        "3deg",
        "--plot",
        dir.join("g.png").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains(".svg"), "{err}");
}

#[test]
fn control_plot_shows_the_angles_over_the_torques() {
    let dir = scratch("control-two-panels");
    let svg = dir.join("stride.svg");
    let (code, _, err) = limb(&[
        "control",
        "--step-length",
        "0.7m",
        "--cadence",
        "110/min",
        "--nodes",
        "20",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    for label in [
        "(a) angles",
        "(b) joint torques",
        "theta1 (thigh)",
        "theta2 (shank)",
        "hip torque",
        "angle [rad]",
        "torque [N m]",
    ] {
        assert!(text.contains(label), "missing {label}");
    }
}
