//! `limb chaos` as a user runs it: the JSON contracts of a run and of a sweep, a
//! high-energy release classified chaotic and a small swing regular (each with the
//! threshold and the time the verdict rests on), the spectrum's Hamiltonian pairs, the
//! SVG figures, and bad input refused with exit code 2 and no file left behind.
//! Runs are kept short (tens of seconds of motion) so the debug build stays quick.

use crate::common::{limb, scratch};

use std::path::Path;

fn json(args: &[&str]) -> serde_json::Value {
    let (code, stdout, stderr) = limb(args);
    assert_eq!(code, 0, "limb {args:?}: {stderr}");
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("JSON of {args:?}: {e}\n{stdout}"))
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn f(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

const CHAOTIC: [&str; 10] = [
    "--theta1", "150deg", "--theta2", "150deg", "--omega1", "0rad/s", "--omega2", "0rad/s",
    "--t-end", "100s",
];

#[test]
fn short_run_json_follows_the_contract() {
    let v = json(&["chaos", "--t-end", "50s", "--json"]);
    let lambda = f(&v, "lyapunov_max_per_s");
    assert!(lambda.is_finite());
    let class = v["classification"].as_str().expect("classification");
    assert!(class == "regular" || class == "chaotic");
    assert_eq!(f(&v, "t_end_s"), 50.0);
    // The verdict carries the threshold and the time it rests on, and follows its rule.
    let threshold = f(&v, "threshold_per_s");
    assert!((threshold - 10.0 * 51f64.ln() / 50.0).abs() < 1e-12);
    assert_eq!(f(&v["criterion"], "t_end_s"), 50.0);
    assert_eq!(f(&v["criterion"], "threshold_per_s"), threshold);
    assert!(v["criterion"]["rule"]
        .as_str()
        .unwrap()
        .contains("ln(1 + t_end"));
    assert_eq!(class == "chaotic", lambda > threshold);
    // The defaults: the paper's Figure 4 state, tau = 1 s, DOP853 at 1e-10.
    let x0: Vec<f64> = v["initial_state"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!((x0[0] - 9f64.to_radians()).abs() < 1e-15 && (x0[1] - x0[0]).abs() < 1e-15);
    assert_eq!(x0[2..], [0.1, 0.1]);
    assert_eq!(f(&v, "renormalisation_interval_s"), 1.0);
    assert_eq!(f(&v["method"]["Dop853"], "rtol"), 1e-10);
    // Running estimate (one per renormalisation), convergence and energy drift.
    let running = v["running"].as_array().unwrap();
    assert_eq!(running.len(), 50);
    assert_eq!(f(running.last().unwrap(), "lyapunov_per_s"), lambda);
    for key in [
        "window_start_s",
        "spread_per_s",
        "relative_spread",
        "half_time_ratio",
        "log_growth",
    ] {
        assert!(v["convergence"][key].is_f64(), "convergence.{key}");
    }
    assert!(f(&v, "energy_drift") < 1e-8);
    assert_eq!(v["leg"], "bulgarian");
    assert_eq!(v["inertia"], "paper");
    assert!(v.get("spectrum").is_none() && v.get("poincare").is_none());

    // --tau is the renormalisation interval, with its unit.
    let w = json(&["chaos", "--t-end", "5s", "--tau", "500ms", "--json"]);
    assert_eq!(f(&w, "renormalisation_interval_s"), 0.5);
    assert_eq!(w["running"].as_array().unwrap().len(), 10);
}

#[test]
fn sweep_json_follows_the_contract() {
    let v = json(&[
        "chaos",
        "--sweep",
        "theta=5deg..45deg",
        "--steps",
        "3",
        "--t-end",
        "20s",
        "--json",
    ]);
    let rows = v["sweep"].as_array().expect("sweep rows");
    assert_eq!(rows.len(), 3);
    for (row, deg) in rows.iter().zip([5.0f64, 25.0, 45.0]) {
        assert!((f(row, "theta_rad") - deg.to_radians()).abs() < 1e-12);
        assert!(f(row, "lyapunov_max_per_s").is_finite());
        let c = row["classification"].as_str().unwrap();
        assert!(c == "regular" || c == "chaotic");
        assert_eq!(
            c == "chaotic",
            f(row, "lyapunov_max_per_s") > f(&v, "threshold_per_s")
        );
    }
    assert_eq!(f(&v, "t_end_s"), 20.0);
    assert_eq!(f(&v, "omega_rad_per_s"), 0.1, "omega from --omega1");
    // A sweep defaults to the core's sweep tolerance; an explicit one is kept.
    assert_eq!(f(&v["method"]["Dop853"], "rtol"), 1e-8);
    let w = json(&[
        "chaos",
        "--sweep",
        "theta=10deg..10deg",
        "--steps",
        "1",
        "--t-end",
        "5s",
        "--rtol",
        "1e-9",
        "--omega1",
        "0rad/s",
        "--json",
    ]);
    assert_eq!(f(&w["method"]["Dop853"], "rtol"), 1e-9);
    assert_eq!(f(&w["method"]["Dop853"], "atol"), 1e-8);
    assert_eq!(f(&w, "omega_rad_per_s"), 0.0);
    assert_eq!(w["sweep"].as_array().unwrap().len(), 1);
}

#[test]
fn high_energy_release_is_chaotic() {
    let mut args = vec!["chaos"];
    args.extend(CHAOTIC);
    let (code, table, stderr) = limb(&args);
    assert_eq!(code, 0, "{stderr}");
    // The human table states the verdict with its threshold, time, convergence, drift.
    for text in [
        "chaotic: lambda_max above the threshold",
        "= 10 * ln(1 + 100 s / 1 s) / 100 s",
        "convergence (last 20 %)",
        "energy drift",
    ] {
        assert!(table.contains(text), "table lacks `{text}`:\n{table}");
    }
    args.push("--json");
    let v = json(&args);
    assert_eq!(v["classification"], "chaotic");
    let lambda = f(&v, "lyapunov_max_per_s");
    assert!(lambda > 1.0, "lambda {lambda}");
    assert!(lambda > 2.0 * f(&v, "threshold_per_s"));
    // Converged: lambda(t_end) about lambda(t_end / 2).
    let ratio = f(&v["convergence"], "half_time_ratio");
    assert!((0.8..1.25).contains(&ratio), "ratio {ratio}");
}

#[test]
fn small_angle_swing_is_regular() {
    let v = json(&[
        "chaos", "--theta1", "2deg", "--theta2", "2deg", "--omega1", "0rad/s", "--omega2",
        "0rad/s", "--t-end", "100s", "--json",
    ]);
    assert_eq!(v["classification"], "regular");
    let lambda = f(&v, "lyapunov_max_per_s");
    assert!(lambda < 0.2 * f(&v, "threshold_per_s"), "lambda {lambda}");
    // lambda(t) t, the log growth, stays bounded: no exponential separation.
    assert!(f(&v["convergence"], "log_growth") < 10.0);
    assert!(f(&v["convergence"], "half_time_ratio") < 0.8);
}

#[test]
fn spectrum_pairs_sum_to_nearly_zero() {
    let mut args = vec!["chaos"];
    args.extend(CHAOTIC);
    args.extend(["--spectrum", "--json"]);
    let v = json(&args);
    let sp = &v["spectrum"];
    let l: Vec<f64> = sp["exponents_per_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(l.len(), 4);
    assert!(l.windows(2).all(|w| w[0] >= w[1]), "ordered: {l:?}");
    // Over 100 s the pairs cancel to about 1 % of lambda_1 (finite time, not error).
    assert!((l[0] + l[3]).abs() < 0.05 * l[0], "{l:?}");
    assert!((l[1] + l[2]).abs() < 0.05 * l[0], "{l:?}");
    assert!(f(sp, "max_relative_pair_sum") < 0.05);
    // Its lambda_1 and the one-vector estimate agree to their finite-time scatter.
    let one = f(&v, "lyapunov_max_per_s");
    assert!((l[0] - one).abs() < 0.2 * one, "{} vs {one}", l[0]);
    args.pop();
    let (code, table, stderr) = limb(&args);
    assert_eq!(code, 0, "{stderr}");
    assert!(table.contains("pair sums"), "{table}");
}

#[test]
fn figures_are_written_as_svg() {
    let dir = scratch("svg");
    let poincare = dir.join("section.svg");
    let running = dir.join("lambda.svg");
    let (code, table, stderr) = limb(&[
        "chaos",
        "--theta1",
        "25deg",
        "--theta2",
        "25deg",
        "--t-end",
        "40s",
        "--poincare",
        poincare.to_str().unwrap(),
        "--plot",
        running.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(table.contains("crossings"), "{table}");
    let svg = std::fs::read_to_string(&poincare).unwrap();
    assert!(svg.starts_with("<svg"));
    for label in [
        "theta2 [rad]",
        "omega2 [rad/s]",
        "theta1 = 0, omega1 &gt; 0",
    ] {
        assert!(svg.contains(label), "section lacks {label}");
    }
    let svg = std::fs::read_to_string(&running).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("t [s]") && svg.contains("lambda [1/s]"));

    // The sweep's plot: lambda against the angle in degrees.
    let sweep = dir.join("sweep.svg");
    let (code, table, stderr) = limb(&[
        "chaos",
        "--sweep",
        "theta=5deg..30deg",
        "--steps",
        "2",
        "--t-end",
        "10s",
        "--plot",
        sweep.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        table.contains("theta[deg]") && table.contains("threshold"),
        "{table}"
    );
    let svg = std::fs::read_to_string(&sweep).unwrap();
    assert!(svg.contains("theta [deg]") && svg.contains("lambda_max [1/s]"));
    // No progress bar when stderr is not a terminal, and no temporary files left.
    assert!(!stderr.contains("sweep ["), "{stderr}");
    assert_eq!(files_in(&dir), ["lambda.svg", "section.svg", "sweep.svg"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_is_refused_with_exit_code_2() {
    let dir = scratch("chaos-bad");
    let plot = dir.join("never.svg");
    let plot = plot.to_str().unwrap();
    for (args, says) in [
        (vec!["--sweep", "5deg..90deg"], "theta=FROM..TO"),
        (vec!["--sweep", "theta=5deg-90deg"], "no `..`"),
        (vec!["--sweep", "theta=5..90"], "has no unit"),
        (vec!["--sweep", "omega=1rad/s..2rad/s"], "only `theta`"),
        (
            vec!["--sweep", "theta=5deg..90deg", "--steps", "0"],
            "--steps must be at least 1",
        ),
        (
            vec!["--sweep", "theta=5deg..90deg", "--steps", "-3"],
            "--steps",
        ),
        (vec!["--tau", "0s"], "--tau must be a positive time"),
        (vec!["--tau", "-1s"], "negative"),
        (vec!["--tau", "1"], "has no unit"),
        (
            vec!["--tau", "20s", "--t-end", "10s"],
            "longer than --t-end",
        ),
        (vec!["--t-end", "100"], "has no unit"),
        (vec!["--t-end", "0s"], "--t-end must be positive"),
        (vec!["--theta1", "0.3"], "has no unit"),
        (vec!["--knee", "lock"], "free double pendulum"),
        (vec!["--steps", "3"], "--sweep"),
        (
            vec!["--sweep", "theta=5deg..9deg", "--theta1", "3deg"],
            "cannot be used with",
        ),
        (
            vec!["--sweep", "theta=5deg..9deg", "--spectrum"],
            "cannot be used with",
        ),
        (vec!["--poincare", "section.png"], "must name an .svg file"),
        (
            vec!["--poincare", "/nonexistent-dir/s.svg"],
            "does not exist",
        ),
    ] {
        let mut full = vec!["chaos", "--plot", plot];
        full.extend(&args);
        let (code, stdout, stderr) = limb(&full);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: `{says}` not in {stderr}");
        assert!(stdout.is_empty(), "{args:?}: {stdout}");
    }
    assert!(files_in(&dir).is_empty(), "{:?}", files_in(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reproduce_states_the_verdict_on_figures_4_and_5() {
    use model_core::analysis::chaos::{lyapunov_max, LyapunovOptions};
    use model_core::data::population::{InertiaConvention, PaperResults, PopulationTable};
    use model_core::model::leg::PaperLeg;

    let run = crate::common::reproduced();
    assert_eq!(run.code, 0, "{}", run.stderr);
    let dir = &run.dir;
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let chaos = md
        .find("## 6. Chaos: the claim of Section 5.2 tested")
        .expect("the chaos section");
    let notes = md
        .find("## 7. Section 8 answered")
        .expect("the section after the chaos test");
    assert!(chaos < notes);
    let section = &md[chaos..notes];
    assert!(section.contains("**Verdict: the claim"), "{section}");
    assert!(section.contains("threshold is 0.0691 1/s"), "{section}");

    // The numbers in report.json are the library's, for the paper's printed states.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let c = &json["chaos"];
    let table = PopulationTable::embedded().unwrap();
    let leg = PaperLeg::from_chain(
        &table
            .get("bulgarian")
            .unwrap()
            .chain_parameters(InertiaConvention::Paper),
    )
    .unwrap();
    let printed = PaperResults::embedded().unwrap();
    let mut classes = Vec::new();
    for (name, fig) in [("figure4", &printed.figure4), ("figure5", &printed.figure5)] {
        let x0 = [
            fig.theta1_0.si,
            fig.theta2_0.si,
            fig.omega1_0.si,
            fig.omega2_0.si,
        ];
        let r = lyapunov_max(&leg, &x0, &LyapunovOptions::default().until(1000.0)).unwrap();
        let row = c["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|row| row["run"] == name)
            .unwrap_or_else(|| panic!("{name} row"));
        // To rounding only: the binary and this test instantiate the generic code
        // separately, so the last bits may differ (and grow only slowly: regular runs).
        let lambda = f(row, "lyapunov_max_per_s");
        assert!(
            (lambda - r.lyapunov_max_per_s).abs() <= 1e-6 * r.lyapunov_max_per_s.abs(),
            "{name}: {lambda} vs {}",
            r.lyapunov_max_per_s
        );
        assert!((f(row, "threshold_per_s") - r.threshold_per_s).abs() <= 1e-12 * r.threshold_per_s);
        assert_eq!(f(row, "t_end_s"), 1000.0);
        assert_eq!(row["classification"], r.classification.as_str());
        assert!(section.contains(&format!("{lambda:.4e}")), "{section}");
        classes.push(r.classification.as_str());
    }
    let verdict = match (classes[0], classes[1]) {
        ("regular", "regular") => "not supported",
        ("chaotic", "chaotic") => "supported",
        _ => "mixed",
    };
    assert_eq!(c["verdict"], verdict);
    // The positive control is chaotic, so the test can see chaos in this leg.
    let control = c["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|row| row["run"] == "control")
        .expect("control row");
    assert_eq!(control["classification"], "chaotic");
    let svg =
        std::fs::read_to_string(dir.join(c["poincare_figure5_file"].as_str().unwrap())).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("theta2 [rad]"));
    assert!(c["poincare_figure5_crossings"].as_u64().unwrap() > 500);
}
