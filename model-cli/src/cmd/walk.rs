//! `limb walk`: the period-one gaits of a shipped passive walker on a slope (fixed
//! points of the stride map by Newton's method with the exact sensitivity), their gait
//! numbers, the eigenvalues of the linearised stride map and their stability.

use super::walk_sweep;
use crate::animate::{self, AnimateArgs};
use crate::error::{CliError, CliResult, EXIT_OK, EXIT_UNREACHABLE};
use crate::meta::{self, json_with_meta, Meta};
use crate::output::{print_stdout, write_atomic};
use crate::plot::{side_by_side_marked, Series};
use crate::walker_source::WalkerSource;
use clap::Args;
use model_core::data::units;
use model_core::walk::stride::STRIDE_METHOD;
use model_core::walk::{find_gaits, Gait, GaitSearch, Walking};
use serde::Serialize;
use serde_json::json;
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
    /// Write an SVG: at one --slope the gait (stance and swing angles over a stride and
    /// the phase portrait with the heel strikes marked); with --sweep the bifurcation
    /// diagram.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<std::path::PathBuf>,
    /// Angles in degrees (rates in deg/s) in the gait plot of one --slope, and in the
    /// bifurcation diagram and the --out CSV of --sweep (whose angle columns then end
    /// in `_deg`).
    #[arg(long)]
    pub degrees: bool,
    /// With --sweep, write the bifurcation diagram's points to this CSV file (columns
    /// slope_rad, curve, stance_angle_rad; curve `attractor` or `period_one`), after `#`
    /// lines of the run's meta.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<std::path::PathBuf>,
    /// No `#` metadata lines above the header of the --out CSV file (for tools that
    /// cannot skip comments).
    #[arg(long)]
    pub no_csv_meta: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub animate: AnimateArgs,
    /// Rerun the walk a JSON file of limb records (its meta); only output options
    /// (--json, --plot, ...) may be added.
    #[arg(long, value_name = "FILE.json")]
    pub from_meta: Option<std::path::PathBuf>,
}

/// The meta of a walk: the walker (shipped or a file, whose text is kept so a rerun
/// can rebuild it), its leg length and gravity, and the stride's integrator.
pub(crate) fn walk_meta(model: &str, walker: &dyn Walking) -> Meta {
    let mut m = json!({
        "name": walker.name(),
        "source": if meta::file_text(model).is_some() { format!("the walker file {model}") } else { format!("shipped walker {model}") },
        "leg_length_m": walker.leg_length(),
        "gravity_m_s2": walker.gravity(),
        "dimensionless": walker.dimensionless(),
        "state": walker.state_names(),
    });
    if let Some(text) = meta::file_text(model) {
        m["file"] = json!({"path": model, "text": text});
    }
    let search = GaitSearch::default();
    Meta::new()
        .with("model", m)
        .with(
            "initial_state",
            json!({
                "newton_starts": walker.starts(),
                "newton_tolerance": search.tolerance,
                "newton_max_iterations": search.max_iterations,
            }),
        )
        .integrator(
            &STRIDE_METHOD,
            "the walker's own (heel strike; a kneed walker's knee locks)",
        )
}

/// The units of a walk's keys that depend on whether the walker is dimensionless.
pub(crate) fn walk_units(dimensionless: bool) -> Vec<(&'static str, &'static str)> {
    let starts = ("newton_starts", "rad, rad/s (section coordinates)");
    if dimensionless {
        vec![
            starts,
            ("step_period", "sqrt(L/g)"),
            ("step_length", "L"),
            ("speed", "sqrt(g L)"),
            ("leg_length_m", "L (1)"),
            ("gravity_m_s2", "g (1)"),
        ]
    } else {
        vec![
            starts,
            ("step_period", "s"),
            ("step_length", "m"),
            ("speed", "m/s"),
        ]
    }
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
    if args.sweep.is_some() && args.animate.animate.is_some() {
        return Err(CliError::input(
            "--animate applies to a walk at one --slope, not to --sweep",
        ));
    }
    let animation = args.animate.request()?;
    if let Some(spec) = &args.sweep {
        return walk_sweep::run(&walk_sweep::SweepRequest {
            model: &args.model,
            spec,
            steps: args.steps.unwrap_or(walk_sweep::DEFAULT_STEPS),
            strides: args.strides.unwrap_or(walk_sweep::DEFAULT_STRIDES),
            plot: args.plot.as_deref(),
            out: args.out.as_deref(),
            csv_meta: !args.no_csv_meta,
            degrees: args.degrees,
            json: args.json,
        });
    }
    // clap's `requires = "sweep"` on these did not refuse `--slope X --steps 5`, so
    // the sweep's own flags are refused here.
    for (flag, given) in [
        ("--steps", args.steps.is_some()),
        ("--strides", args.strides.is_some()),
        ("--out", args.out.is_some()),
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
    if let Some(plot) = &args.plot {
        crate::plot::check_svg_path("--plot", plot)?;
    }
    let source = WalkerSource::open(&args.model)?;
    let walker = source.at_slope(slope)?;
    let gaits = find_gaits(walker.as_ref(), &GaitSearch::default());
    if let (Some(plot), Some(gait)) = (
        &args.plot,
        gaits.iter().find(|g| g.stable).or(gaits.first()),
    ) {
        let svg = gait_figure(
            &args.model,
            walker.as_ref(),
            &source.segment_names(),
            gait,
            args.degrees,
        )?;
        write_atomic(plot, svg.as_bytes())?;
    } else if args.plot.is_some() {
        eprintln!("limb: --plot not written: no gait on this slope");
    }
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
        let mut units: Vec<(&str, &str)> = walk_units(walker.dimensionless());
        if walker.dimensionless() {
            // The rates of a dimensionless walker are per sqrt(L/g).
            units.extend(
                names
                    .iter()
                    .filter(|n| n.starts_with("omega"))
                    .map(|n| (n.as_str(), "rad/sqrt(L/g)")),
            );
        }
        json_with_meta(&out, &walk_meta(&args.model, walker.as_ref()), &units)?
    } else {
        render(&args.model, &out)
    };
    if let Some(request) = &animation {
        write_animation(request, &args.model, walker.as_ref(), &gaits)?;
    }
    print_stdout(&text)?;
    Ok(if gaits.is_empty() {
        EXIT_UNREACHABLE
    } else {
        EXIT_OK
    })
}

/// Writes --animate: a few strides of the first stable gait (else the first gait);
/// nothing, with a note on stderr, when there is no gait.
fn write_animation(
    request: &animate::Request,
    model: &str,
    walker: &dyn model_core::walk::Walking,
    gaits: &[Gait],
) -> CliResult {
    let Some(gait) = gaits.iter().find(|g| g.stable).or(gaits.first()) else {
        eprintln!("limb: --animate not written: no gait to animate");
        return Ok(());
    };
    let unit = if walker.dimensionless() {
        "sqrt(L/g)"
    } else {
        "s"
    };
    let title = format!(
        "limb walk: {model} on a slope of {:.4} rad, {} strides of a {} gait (step period {:.4} {unit})",
        walker.slope(),
        animate::walker::STRIDES,
        if gait.stable { "stable" } else { "unstable" },
        gait.step_period
    );
    let motion = animate::walker::motion(walker, &gait.z, animate::walker::STRIDES, 0.01, title)
        .map_err(|e| CliError::failure(format!("--animate: the gait's strides: {e}")))?;
    animate::write(request, &motion)
}

/// The labels of a walker's angles, stance leg first: `stance leg (theta1)`, then the
/// swing leg's segments by their declared names (`swing thigh (theta2)`, `swing shank
/// (theta3)`), or `swing leg (theta2)` for a leg of one segment.
fn angle_labels(segments: &[String]) -> Vec<String> {
    let mut labels = vec!["stance leg (theta1)".to_string()];
    if segments.len() < 2 {
        labels.push("swing leg (theta2)".into());
    } else {
        labels.extend(
            segments
                .iter()
                .enumerate()
                .map(|(i, name)| format!("swing {name} (theta{})", i + 2)),
        );
    }
    labels
}

/// The gait as a picture: (a) every segment's angle over one stride (the stance leg,
/// then the swing leg's segments; a kneed walker's shank follows its thigh once the
/// knee locks), (b) their phase portrait with the states just before and just after
/// the heel strike marked. `segments` are the names of the leg's segments, hip first.
fn gait_figure(
    model: &str,
    walker: &dyn Walking,
    segments: &[String],
    gait: &Gait,
    degrees: bool,
) -> CliResult<String> {
    let z = &gait.z;
    let dt = gait.step_period / 400.0;
    // The full state is (angles, rates) of the stance leg and the swing leg's segments.
    let n = walker.state_names().len() / 2;
    let labels = angle_labels(segments);
    if labels.len() != n {
        return Err(CliError::failure(format!(
            "cannot draw the gait: walker {model} has {n} angles but {} named segments",
            labels.len()
        )));
    }
    let (t, x): (Vec<f64>, Vec<Vec<f64>>) = walker
        .stride_samples(z, dt)
        .map_err(|e| CliError::failure(format!("cannot draw the gait: {e}")))?
        .into_iter()
        .unzip();
    let k = if degrees {
        180.0 / std::f64::consts::PI
    } else {
        1.0
    };
    let col = |i: usize| x.iter().map(|s| k * s[i]).collect::<Vec<f64>>();
    let angles: Vec<Vec<f64>> = (0..n).map(col).collect();
    let rates: Vec<Vec<f64>> = (n..2 * n).map(col).collect();
    let marks = |state: &[f64]| -> (Vec<f64>, Vec<f64>) {
        (
            state[..n].iter().map(|v| k * v).collect(),
            state[n..2 * n].iter().map(|v| k * v).collect(),
        )
    };
    let strike_before = marks(&gait.stride.before);
    let strike_after = marks(&gait.after_strike);
    let (a, r) = if degrees {
        ("deg", "deg/s")
    } else {
        ("rad", "rad/s")
    };
    let time = if walker.dimensionless() {
        "t [sqrt(L/g)]"
    } else {
        "t [s]"
    };
    let rate = if walker.dimensionless() {
        format!("omega [{a}/sqrt(L/g)]")
    } else {
        format!("omega [{r}]")
    };
    let title = format!(
        "{model} walker on a slope of {:.4} rad: one stride ({}, period {:.4})",
        walker.slope(),
        if gait.stable { "stable" } else { "unstable" },
        gait.step_period
    );
    let over_time: Vec<Series> = labels
        .iter()
        .zip(&angles)
        .map(|(label, y)| Series { label, x: &t, y })
        .collect();
    // The phase portrait's curves without the angle symbol: `stance leg`, `swing thigh`.
    let short: Vec<&str> = labels
        .iter()
        .map(|l| l.split(" (").next().unwrap_or(l))
        .collect();
    let portrait: Vec<Series> = short
        .iter()
        .zip(angles.iter().zip(&rates))
        .map(|(label, (x, y))| Series { label, x, y })
        .collect();
    side_by_side_marked(
        &title,
        (
            "(a) angles over a stride",
            time,
            &format!("angle from the slope normal [{a}]"),
            &over_time,
        ),
        (
            "(b) phase portrait",
            &format!("theta [{a}]"),
            &rate,
            &portrait,
        ),
        &[
            Series {
                label: "just before heel strike",
                x: &strike_before.0,
                y: &strike_before.1,
            },
            Series {
                label: "just after heel strike",
                x: &strike_after.0,
                y: &strike_after.1,
            },
        ],
    )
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
