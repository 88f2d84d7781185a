//! `limb walk`: the period-one gaits of a shipped passive walker on a slope (fixed
//! points of the stride map by Newton's method with the exact sensitivity), their gait
//! numbers, the eigenvalues of the linearised stride map and their stability.

use super::walk_sweep;
use crate::error::{CliError, CliResult, EXIT_OK, EXIT_UNREACHABLE};
use crate::output::{json_text, print_stdout};
use crate::walker_source::WalkerSource;
use clap::Args;
use model_core::data::units;
use model_core::walk::{find_gaits, Gait, GaitSearch};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Arguments of `limb walk`.
#[derive(Args, Debug)]
pub struct WalkArgs {
    /// The walker: `simplest` (Garcia et al. 1998), `compass` (Goswami et al. 1998),
    /// `kneed` (Hsu Chen 2007, after McGeer 1990), `paper` (the paper's leg as both
    /// legs), or a walker model file.
    #[arg(long)]
    pub model: String,
    /// The slope angle, downhill in the direction of walking, with its unit (0.009rad, 3deg).
    #[arg(
        long,
        allow_hyphen_values = true,
        required_unless_present = "sweep",
        conflicts_with = "sweep"
    )]
    pub slope: Option<String>,
    /// Follow the gait along the slope, `slope=FROM..TO` with units (e.g.
    /// slope=0.001rad..0.02rad): the bifurcation diagram, period doublings, Lyapunov
    /// exponent and the slope past which the walker falls.
    #[arg(long, value_name = "slope=FROM..TO", allow_hyphen_values = true)]
    pub sweep: Option<String>,
    /// Number of slopes of --sweep, evenly spaced, both ends included (default 100).
    #[arg(long, value_name = "N", requires = "sweep")]
    pub steps: Option<usize>,
    /// Strides per slope of --sweep, the first half discarded as transient (default 300).
    /// An orbit with no period walks on, as many strides again at a time, up to ten
    /// times as many (at least 4000), before it is called chaotic (a converged Lyapunov
    /// exponent) or `not settled`.
    #[arg(long, value_name = "N", requires = "sweep")]
    pub strides: Option<usize>,
    /// Write the bifurcation diagram of --sweep as SVG.
    #[arg(long, value_name = "FILE.svg", requires = "sweep")]
    pub plot: Option<std::path::PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// An eigenvalue of a linearised stride map in the JSON contract.
#[derive(Serialize)]
pub(crate) struct JsonEigenvalue {
    re: f64,
    im: f64,
}

/// The contract's list of eigenvalues of `(re, im)` pairs.
pub(crate) fn json_eigenvalues(eigenvalues: &[(f64, f64)]) -> Vec<JsonEigenvalue> {
    eigenvalues
        .iter()
        .map(|&(re, im)| JsonEigenvalue { re, im })
        .collect()
}

#[derive(Serialize)]
struct JsonGait {
    kind: String,
    period: u32,
    state_after_strike: BTreeMap<String, f64>,
    step_period: f64,
    step_period_unit: &'static str,
    step_length: f64,
    speed: f64,
    half_interleg_angle_rad: f64,
    eigenvalues: Vec<JsonEigenvalue>,
    stable: bool,
}

#[derive(Serialize)]
struct JsonWalk {
    status: &'static str,
    slope_rad: f64,
    gaits: Vec<JsonGait>,
}

fn kinds(n: usize) -> Vec<String> {
    match n {
        1 => vec!["period-one".into()],
        2 => vec!["long".into(), "short".into()],
        _ => (1..=n).map(|k| format!("period-one-{k}")).collect(),
    }
}

fn json_gait(kind: String, g: &Gait, names: &[String], dimensionless: bool) -> JsonGait {
    JsonGait {
        kind,
        period: 1,
        state_after_strike: names
            .iter()
            .cloned()
            .zip(g.after_strike.iter().copied())
            .collect(),
        step_period: g.step_period,
        step_period_unit: if dimensionless { "sqrt(L/g)" } else { "s" },
        step_length: g.step_length,
        speed: g.speed,
        half_interleg_angle_rad: g.half_interleg_angle,
        eigenvalues: json_eigenvalues(&g.eigenvalues),
        stable: g.stable,
    }
}

/// Runs `limb walk`; exit 3 when no gait is found on the slope.
pub fn run(args: &WalkArgs) -> CliResult<i32> {
    if let Some(spec) = &args.sweep {
        return walk_sweep::run(&walk_sweep::SweepRequest {
            model: &args.model,
            spec,
            steps: args.steps.unwrap_or(walk_sweep::DEFAULT_STEPS),
            strides: args.strides.unwrap_or(walk_sweep::DEFAULT_STRIDES),
            plot: args.plot.as_deref(),
            json: args.json,
        });
    }
    // clap's `requires = "sweep"` on these did not refuse `--slope X --steps 5`, so
    // the sweep's own flags are refused here.
    for (flag, given) in [
        ("--steps", args.steps.is_some()),
        ("--strides", args.strides.is_some()),
        ("--plot", args.plot.is_some()),
    ] {
        if given {
            return Err(CliError::input(format!(
                "{flag} applies to --sweep only, not to a walk at one --slope"
            )));
        }
    }
    let slope_text = args.slope.as_deref().unwrap_or_default();
    let slope =
        units::parse_angle(slope_text).map_err(|e| CliError::input(format!("--slope: {e}")))?;
    if !(slope > 0.0 && slope < std::f64::consts::FRAC_PI_2) {
        return Err(CliError::input(format!(
            "--slope {slope_text}: a passive walker needs a downhill slope, 0 < slope < 90deg"
        )));
    }
    let source = WalkerSource::open(&args.model)?;
    let walker = source.at_slope(slope)?;
    let gaits = find_gaits(walker.as_ref(), &GaitSearch::default());
    let names = walker.state_names();
    let status = if gaits.is_empty() { "no_gait" } else { "ok" };
    let out = JsonWalk {
        status,
        slope_rad: slope,
        gaits: kinds(gaits.len())
            .into_iter()
            .zip(&gaits)
            .map(|(k, g)| json_gait(k, g, &names, walker.dimensionless()))
            .collect(),
    };
    let text = if args.json {
        json_text(&out)?
    } else {
        render(&args.model, &out)
    };
    print_stdout(&text)?;
    Ok(if gaits.is_empty() {
        EXIT_UNREACHABLE
    } else {
        EXIT_OK
    })
}

fn render(model: &str, out: &JsonWalk) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "walker {model} on a slope of {:.6} rad", out.slope_rad);
    if out.gaits.is_empty() {
        let _ = writeln!(
            s,
            "status: no_gait (no period-one gait found: the walker falls on this slope)"
        );
        return s;
    }
    for g in &out.gaits {
        let _ = writeln!(s, "\n{} gait (period {})", g.kind, g.period);
        let state: Vec<String> = g
            .state_after_strike
            .iter()
            .map(|(k, v)| format!("{k} = {v:.10}"))
            .collect();
        let _ = writeln!(s, "  state after strike: {}", state.join(", "));
        let _ = writeln!(
            s,
            "  step period: {:.6} {}",
            g.step_period, g.step_period_unit
        );
        let length_unit = if g.step_period_unit == "s" { "m" } else { "L" };
        let speed_unit = if g.step_period_unit == "s" {
            "m/s"
        } else {
            "sqrt(g L)"
        };
        let _ = writeln!(s, "  step length: {:.6} {length_unit}", g.step_length);
        let _ = writeln!(s, "  speed: {:.6} {speed_unit}", g.speed);
        let _ = writeln!(
            s,
            "  half inter-leg angle at strike: {:.6} rad",
            g.half_interleg_angle_rad
        );
        let eig: Vec<String> = g
            .eigenvalues
            .iter()
            .map(|e| format!("{:.6}{:+.6}i (|{:.6}|)", e.re, e.im, e.re.hypot(e.im)))
            .collect();
        let _ = writeln!(s, "  eigenvalues: {}", eig.join(", "));
        let _ = writeln!(s, "  {}", if g.stable { "stable" } else { "unstable" });
    }
    s
}
