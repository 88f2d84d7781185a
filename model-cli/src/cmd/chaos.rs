//! `limb chaos`: the test the paper's Section 5.2 does not make (docs/paper-notes.md item 5). Phase
//! curves that do not close are also what a quasi-periodic motion draws; what separates
//! chaos from it is a positive maximal Lyapunov exponent, and the scatter of a Poincare
//! section over an area instead of closed curves. This command computes both for one
//! run of the free leg (`model_core::analysis::chaos`: Benettin's method on the variational
//! equations of the generated Jacobian), optionally the whole spectrum with the
//! Hamiltonian pair sums as a check, or maps the exponent against the initial angle.
//!
//! The classification always comes with the threshold and the integration time it rests
//! on: a finite run cannot tell a small positive exponent from the ln(t)/t decay of a
//! regular orbit, and the threshold says how small is too small for this run.

use crate::cmd::run::{KneeName, RunArgs, RunSetup};
use crate::error::{CliError, CliResult};
use crate::meta::{json_with_meta, Meta};
use crate::model_source::{load, refuse_population_flags, LoadedModel, MODEL_FILE_INERTIA};
use crate::output::{check_writable, print_stdout, write_atomic, write_atomic_with};
use crate::plot::{line_plot, Series};
use crate::render::method_text;
use clap::builder::ArgPredicate;
use clap::Args;
use model_core::analysis::chaos::{
    analyse_run, lyapunov_sweep, ChaosError, Classification, LyapunovOptions, LyapunovReport,
    PoincareOptions, PoincareSection, SpectrumReport, SweepOptions, SweepReport,
};
use model_core::data::units;
use model_core::integrate::{IntegrationError, Method};
use model_core::model::leg::PaperLeg;
use model_core::Dynamics;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Help of --t-end in this command (the run options' own says 20 s).
const T_END_HELP: &str = "Integration time the exponent and its classification rest on, with unit. The threshold falls with it (about ln(t)/t): 1000s resolves exponents above 0.069 /s, 100s only above 0.46 /s";

/// Arguments of `limb chaos`.
#[derive(Args, Debug)]
#[command(
    mut_arg("t_end", |a| a.default_value("1000s").help(T_END_HELP)),
    mut_arg("rtol", |a| a
        .default_value("1e-10")
        .default_value_if("sweep", ArgPredicate::IsPresent, Some("1e-8"))
        .help("Relative tolerance of the adaptive methods (dopri5, dop853); it controls the tangent vectors too. Default 1e-10, with --sweep 1e-8 (measured to give the same classification at every angle, in 40 % fewer steps)")),
    mut_arg("atol", |a| a
        .default_value("1e-10")
        .default_value_if("sweep", ArgPredicate::IsPresent, Some("1e-8"))
        .help("Absolute tolerance (rad, rad/s, and the same for the tangent components). Default 1e-10, with --sweep 1e-8")),
    mut_arg("theta1", |a| a.conflicts_with("sweep")),
    mut_arg("theta", |a| a.conflicts_with("sweep")),
    mut_arg("theta2", |a| a.conflicts_with("sweep")),
    mut_arg("omega2", |a| a.conflicts_with("sweep")),
    mut_arg("knee", |a| a.help("The knee constraint: only `ignore` (the free double pendulum, as in the paper) is analysed; a knee stop makes the flow non-smooth and its variational equations are not those of the Jacobian")),
)]
pub struct ChaosArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Renormalisation interval of the tangent vectors, with unit (e.g. 1s, 500ms).
    #[arg(long, default_value = "1s", allow_hyphen_values = true)]
    pub tau: String,
    /// Also the full Lyapunov spectrum (4 tangent vectors, Gram-Schmidt), with the sums
    /// of its +/- pairs, which vanish for this Hamiltonian system: a check of the run.
    #[arg(long, conflicts_with = "sweep")]
    pub spectrum: bool,
    /// Draw the Poincare section theta1 = 0, omega1 > 0 (theta2 against omega2) of the
    /// run to this SVG file.
    #[arg(long, value_name = "FILE.svg", conflicts_with = "sweep")]
    pub poincare: Option<PathBuf>,
    /// Draw the running estimate lambda(t) against t (with --sweep: lambda_max against
    /// the initial angle) to this SVG file.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Map lambda_max against the initial angle, theta=FROM..TO with units (e.g.
    /// theta=5deg..90deg): theta1(0) = theta2(0) = theta as in the paper, and
    /// omega1(0) = omega2(0) = --omega1. One run of --t-end per angle, in parallel.
    #[arg(long, value_name = "theta=FROM..TO", allow_hyphen_values = true)]
    pub sweep: Option<String>,
    /// Number of angles of --sweep, equally spaced, both ends included (default 18).
    #[arg(long, value_name = "N", requires = "sweep", allow_hyphen_values = true)]
    pub steps: Option<usize>,
    /// With --sweep, write the table of lambda_max against the initial angle to this
    /// CSV file (columns theta_rad, lambda_max_per_s, threshold_per_s, classification,
    /// spread_per_s, energy_drift), after `#` lines of the run's meta.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// No `#` metadata lines above the header of the --out CSV file (for tools that
    /// cannot skip comments).
    #[arg(long)]
    pub no_csv_meta: bool,
    /// Angles in degrees (rates in deg/s) in the Poincare section plot and the --out
    /// CSV, whose angle columns then end in `_deg` (the sweep plot's angle axis is in
    /// degrees either way).
    #[arg(long)]
    pub degrees: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Angles of a sweep when --steps is not given (every 5 deg from 5 to 90 deg).
const DEFAULT_STEPS: usize = 18;

/// Parses `theta=FROM..TO` (angles with units) into (from, to) in rad.
pub fn parse_sweep(spec: &str) -> CliResult<(f64, f64)> {
    let malformed = |why: &str| {
        CliError::input(format!(
            "--sweep {spec}: {why}; expected theta=FROM..TO with units, e.g. theta=5deg..90deg"
        ))
    };
    let (name, range) = spec.split_once('=').ok_or_else(|| malformed("no `=`"))?;
    if name.trim() != "theta" {
        return Err(malformed(&format!(
            "the swept quantity is `{}`, only `theta` (theta1(0) = theta2(0)) can be swept",
            name.trim()
        )));
    }
    let (from, to) = range
        .split_once("..")
        .ok_or_else(|| malformed("no `..` between the two angles"))?;
    let angle = |s: &str| {
        units::parse_angle(s).map_err(|e| CliError::input(format!("--sweep {spec}: {e}")))
    };
    Ok((angle(from)?, angle(to)?))
}

/// The validated inputs of either mode, for the leg `M`.
struct Inputs<M = PaperLeg> {
    setup: RunSetup<M>,
    method: Method,
    tau: f64,
    label: String,
    /// What the run leaves free, in the model's words: `free knee` for the paper's leg
    /// and a two-segment chain whose second joint is a knee, else `free joints`.
    free: &'static str,
}

/// The meta of a chaos run or sweep: the leg, the initial state, the integrator.
fn chaos_meta<M>(inputs: &Inputs<M>, inertia: &str) -> Meta {
    Meta::new()
        .with(
            "model",
            serde_json::json!({"name": inputs.label, "inertia": inertia}),
        )
        .initial_state(&inputs.setup.x0)
        .integrator(&inputs.method, inputs.setup.options.knee.as_str())
        .with("t_end_s", serde_json::json!(inputs.setup.t_end))
        .with("renormalisation_interval_s", serde_json::json!(inputs.tau))
}

/// Units of the chaos JSON's keys whose names do not carry them.
const CHAOS_UNITS: &[(&str, &str)] = &[
    ("lyapunov_max", "1/s"),
    ("exponents", "1/s"),
    ("energy_drift", "1"),
    ("theta", "rad"),
    ("omega", "rad/s"),
];

/// Validates the arguments of either mode, the cheap checks before the long computation.
fn inputs(args: &ChaosArgs) -> CliResult<Inputs> {
    let setup = checked(args, |run| run.setup())?;
    Ok(Inputs {
        method: setup.options.method,
        tau: renormalisation_interval(args, setup.t_end)?,
        setup,
        label: leg_label(args),
        free: "free knee",
    })
}

/// [`inputs`] for the model of `--model`.
fn model_inputs<'m, M: Dynamics>(
    args: &ChaosArgs,
    loaded: &'m LoadedModel<M>,
) -> CliResult<Inputs<&'m M>> {
    refuse_population_flags()?;
    let setup = checked(args, |run| run.setup_with(&loaded.model))?;
    Ok(Inputs {
        method: setup.options.method,
        tau: renormalisation_interval(args, setup.t_end)?,
        free: match loaded.description.joints() {
            j if j.len() == 2 && j.second_is_knee() => "free knee",
            _ => "free joints",
        },
        setup,
        label: loaded.description.name.clone(),
    })
}

/// The knee and path checks, then the run's setup by `setup`.
fn checked<M>(
    args: &ChaosArgs,
    setup: impl FnOnce(&RunArgs) -> CliResult<RunSetup<M>>,
) -> CliResult<RunSetup<M>> {
    if args.run.knee != KneeName::Ignore {
        return Err(CliError::input(
            "`limb chaos` analyses the free double pendulum (--knee ignore): with a knee stop the flow is not smooth, and the variational equations of its Jacobian do not give its exponent",
        ));
    }
    if !args.run.stops.stops.is_empty() {
        return Err(CliError::input(
            "`limb chaos` analyses the free chain: --stop makes the flow non-smooth (impacts, locked phases), and the variational equations of its Jacobian do not give its exponent",
        ));
    }
    check_svg_paths(args)?;
    setup(&args.run)
}

/// Refuses a --plot or --poincare that is not an .svg file in an existing directory,
/// and an --out without --sweep or that cannot be written.
fn check_svg_paths(args: &ChaosArgs) -> CliResult {
    if let Some(out) = &args.out {
        if args.sweep.is_none() {
            return Err(CliError::input(
                "--out applies to --sweep (the table of lambda_max against the initial angle)",
            ));
        }
        check_writable(out).map_err(|e| CliError::input(format!("--out: {e}")))?;
    }
    for (flag, path) in [("--plot", &args.plot), ("--poincare", &args.poincare)] {
        if let Some(p) = path {
            if !is_svg(p) {
                return Err(CliError::input(format!(
                    "{flag} {} must name an .svg file",
                    p.display()
                )));
            }
            // Refuse a path that cannot be written before a long computation, not after.
            check_writable(p).map_err(|e| CliError::input(format!("{flag}: {e}")))?;
        }
    }
    Ok(())
}

/// --tau in s: positive, finite and at most `t_end` (s).
fn renormalisation_interval(args: &ChaosArgs, t_end: f64) -> CliResult<f64> {
    let tau = units::parse_time(&args.tau).map_err(|e| CliError::input(format!("--tau: {e}")))?;
    if !(tau > 0.0 && tau.is_finite()) {
        return Err(CliError::input(format!(
            "--tau must be a positive time, got {}",
            args.tau
        )));
    }
    if t_end / tau > model_core::analysis::chaos::MAX_RENORMALISATIONS {
        return Err(CliError::input(format!(
            "--tau {} asks for {:.3e} renormalisations over --t-end {}; the most is 1e7, so --tau must be at least {} s",
            args.tau,
            t_end / tau,
            args.run.t_end,
            t_end / model_core::analysis::chaos::MAX_RENORMALISATIONS
        )));
    }
    if tau > t_end {
        return Err(CliError::input(format!(
            "--tau {} is longer than --t-end {}: the tangent vectors must be renormalised at least once before the end",
            args.tau, args.run.t_end
        )));
    }
    Ok(tau)
}

/// The leg in words: the individual (height, mass, sex, table) if given, else the population.
fn leg_label(args: &ChaosArgs) -> String {
    match (
        &args.run.data.height,
        &args.run.data.mass,
        &args.run.data.sex,
    ) {
        (Some(h), Some(m), Some(s)) => format!("individual {h} {m} {s} ({})", args.run.data.bsp),
        _ => args.run.population.clone(),
    }
}

fn chaos_error(context: &str, e: ChaosError) -> CliError {
    match e {
        ChaosError::InvalidOption { .. }
        | ChaosError::DimensionMismatch { .. }
        | ChaosError::Integration(IntegrationError::InvalidOption { .. }) => {
            CliError::input(format!("{context}: {e}"))
        }
        _ => CliError::failure(format!("{context}: {e}")),
    }
}

/// The JSON of a single run: the contract's fields (`lyapunov_max_per_s`,
/// `classification`, `t_end_s`, ...) from the report, then the leg and the extras.
#[derive(Serialize)]
struct RunJson<'a> {
    #[serde(flatten)]
    report: &'a LyapunovReport,
    leg: &'a str,
    inertia: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    spectrum: Option<&'a SpectrumReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    poincare: Option<&'a PoincareSection>,
}

/// The JSON of a sweep: `{"sweep": [{"theta_rad", "lyapunov_max_per_s",
/// "classification", ...}], ...}` and the leg.
#[derive(Serialize)]
struct SweepJson<'a> {
    #[serde(flatten)]
    report: &'a SweepReport,
    leg: &'a str,
    inertia: &'a str,
}

/// Runs the command.
pub fn run(args: &ChaosArgs) -> CliResult {
    if let Some(model) = &args.run.model.model {
        let loaded = load(model)?;
        let inputs = model_inputs(args, &loaded)?;
        return run_mode(args, &inputs, MODEL_FILE_INERTIA);
    }
    run_mode(args, &inputs(args)?, args.run.data.inertia.as_str())
}

/// The sweep or the single run of `inputs`, whose inertia convention is `inertia`.
fn run_mode<M: Dynamics + Sync>(args: &ChaosArgs, inputs: &Inputs<M>, inertia: &str) -> CliResult {
    match &args.sweep {
        Some(spec) => run_sweep(args, inputs, spec, inertia),
        None => run_single(args, inputs, inertia),
    }
}

fn options<M>(inputs: &Inputs<M>) -> LyapunovOptions {
    LyapunovOptions::default()
        .until(inputs.setup.t_end)
        .renormalise_every(inputs.tau)
        .with_method(inputs.method)
}

/// What one run computed: the exponent, and the spectrum and the section if asked for.
struct SingleRun {
    report: LyapunovReport,
    spectrum: Option<SpectrumReport>,
    section: Option<PoincareSection>,
    /// Wall time of the computation, s.
    wall_s: f64,
}

/// One run of the free leg: compute, draw the plots asked for, print the report.
fn run_single<M: Dynamics + Sync>(
    args: &ChaosArgs,
    inputs: &Inputs<M>,
    inertia: &str,
) -> CliResult {
    let run = analyse_single(args, inputs)?;
    write_single_plots(args, inputs, &run)?;
    if args.json {
        return print_stdout(&json_with_meta(
            &RunJson {
                report: &run.report,
                leg: &inputs.label,
                inertia,
                spectrum: run.spectrum.as_ref(),
                poincare: run.section.as_ref(),
            },
            &chaos_meta(inputs, inertia),
            CHAOS_UNITS,
        )?);
    }
    print_stdout(&render_single(args, inputs, &run, inertia))
}

/// The exponent of the run, with the spectrum if --spectrum and the section if --poincare.
fn analyse_single<M: Dynamics + Sync>(
    args: &ChaosArgs,
    inputs: &Inputs<M>,
) -> CliResult<SingleRun> {
    let poincare = args.poincare.as_ref().map(|_| PoincareOptions {
        t_end_s: inputs.setup.t_end,
        method: inputs.method,
        ..PoincareOptions::default()
    });
    let started = Instant::now();
    let analysis = analyse_run(
        &inputs.setup.leg,
        &inputs.setup.x0,
        &options(inputs),
        args.spectrum,
        poincare.as_ref(),
    );
    let report = analysis
        .report
        .map_err(|e| chaos_error("the Lyapunov exponent", e))?;
    let spectrum = analysis
        .spectrum
        .transpose()
        .map_err(|e| chaos_error("the Lyapunov spectrum", e))?;
    let section = analysis
        .section
        .transpose()
        .map_err(|e| chaos_error("the Poincare section", e))?;
    Ok(SingleRun {
        report,
        spectrum,
        section,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// Writes lambda(t) to --plot and the section to --poincare, where given.
fn write_single_plots<M>(args: &ChaosArgs, inputs: &Inputs<M>, run: &SingleRun) -> CliResult {
    if let Some(path) = &args.plot {
        write_atomic(path, running_plot(&inputs.label, &run.report)?.as_bytes())?;
    }
    if let (Some(path), Some(section)) = (&args.poincare, &run.section) {
        write_atomic(
            path,
            poincare_plot(&title_prefix(&inputs.label), section, args.degrees)?.as_bytes(),
        )?;
    }
    Ok(())
}

/// The text of one run: the report, the spectrum, where the plots went, the wall time.
fn render_single<M>(
    args: &ChaosArgs,
    inputs: &Inputs<M>,
    run: &SingleRun,
    inertia: &str,
) -> String {
    let mut out = render(&inputs.label, inputs.free, inertia, &run.report);
    if let Some(sp) = &run.spectrum {
        out.push_str(&render_spectrum(sp));
    }
    if let (Some(path), Some(section)) = (&args.poincare, &run.section) {
        out.push_str(&render_section_note(path, section));
    }
    if let Some(path) = &args.plot {
        let _ = writeln!(
            out,
            "Running estimate lambda(t) drawn to {}.",
            path.display()
        );
    }
    let _ = writeln!(out, "\n({:.2} s wall time)", run.wall_s);
    out
}

/// Where the section went and how to read it, with a warning if it has few points.
fn render_section_note(path: &Path, section: &PoincareSection) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\nPoincare section {}: {} crossings in {} s, drawn to {} (closed curves: regular; points scattered over an area: chaotic).",
        section.section,
        section.points.len(),
        section.t_end_s,
        path.display()
    );
    if section.points.len() < 10 {
        let _ = writeln!(
            out,
            "Few crossings: the section needs the thigh to pass theta1 = 0 moving forward, and angles are not wrapped, so a thigh rotating over the top crosses it at most once; lengthen --t-end for more points."
        );
    }
    out
}

/// The human-readable report of one run: what was integrated, then one row per finding.
pub fn render(label: &str, free: &str, inertia: &str, r: &LyapunovReport) -> String {
    let mut s = render_run_heading(label, free, inertia, r);
    let rows = verdict_rows(r)
        .into_iter()
        .chain(convergence_rows(r))
        .chain(cost_rows(r));
    for (name, value) in rows {
        let _ = writeln!(s, "  {name:<30} {value}");
    }
    s
}

/// The leg, the initial state (rad and deg, rad/s) and the integration of one run.
fn render_run_heading(label: &str, free: &str, inertia: &str, r: &LyapunovReport) -> String {
    let x = &r.initial_state;
    if x.len() != 4 {
        return format!(
            "Maximal Lyapunov exponent: {label}, inertia {inertia}, {free}\ninitial state: {}\nintegration: {} s, {}, tangent vector renormalised every {} s (Benettin)\n\n",
            crate::cmd::gait::state_text(x),
            r.t_end_s,
            method_text(&r.method),
            r.renormalisation_interval_s
        );
    }
    format!(
        "Maximal Lyapunov exponent: {label}, inertia {inertia}, {free}\ninitial state: theta1 = {:.6} rad ({:.3} deg), theta2 = {:.6} rad ({:.3} deg), omega1 = {} rad/s, omega2 = {} rad/s\nintegration: {} s, {}, tangent vector renormalised every {} s (Benettin)\n\n",
        x[0],
        x[0].to_degrees(),
        x[1],
        x[1].to_degrees(),
        x[2],
        x[3],
        r.t_end_s,
        method_text(&r.method),
        r.renormalisation_interval_s
    )
}

/// The exponent (1/s), its classification, the rule behind it and its ratio to the threshold.
fn verdict_rows(r: &LyapunovReport) -> Vec<(&'static str, String)> {
    let v = &r.criterion;
    let side = match r.classification {
        Classification::Chaotic => "above",
        Classification::Regular => "at or below",
    };
    vec![
        (
            "lambda_max(t_end)",
            format!("{:.6e} 1/s", r.lyapunov_max_per_s),
        ),
        (
            "classification",
            format!(
                "{}: lambda_max {side} the threshold {:.4e} 1/s = {} * ln(1 + {} s / {} s) / {} s",
                r.classification,
                r.threshold_per_s,
                v.factor,
                v.t_end_s,
                v.reference_time_s,
                v.t_end_s
            ),
        ),
        ("rule", v.rule.clone()),
        (
            "ratio to the threshold",
            format!("{:.3}", r.lyapunov_max_per_s / r.threshold_per_s),
        ),
    ]
}

/// How settled the estimate is: its spread at the end, its half-time ratio, the growth of v.
fn convergence_rows(r: &LyapunovReport) -> Vec<(&'static str, String)> {
    let c = &r.convergence;
    vec![
        (
            "convergence (last 20 %)",
            format!(
                "lambda in [{:.4e}, {:.4e}] 1/s for t >= {} s: spread {:.3e} 1/s ({:.3} of lambda_max)",
                c.min_per_s, c.max_per_s, c.window_start_s, c.spread_per_s, c.relative_spread
            ),
        ),
        (
            "lambda(t_end)/lambda(t_end/2)",
            format!(
                "{:.3} (about 1 if converged to a positive exponent, near 1/2 on a regular orbit)",
                c.half_time_ratio
            ),
        ),
        (
            "log growth ln|v(t)|/|v(0)|",
            format!(
                "{:.3} (bounded by about ln t on a regular orbit, linear in t if chaotic)",
                c.log_growth
            ),
        ),
    ]
}

/// The quality and the cost of the integration: energy drift, steps, evaluations.
fn cost_rows(r: &LyapunovReport) -> Vec<(&'static str, String)> {
    vec![
        (
            "energy drift",
            format!(
                "{:.2e} (max |H - H0| / (H0 - V(0)) at the renormalisations)",
                r.energy_drift
            ),
        ),
        (
            "work",
            format!(
                "{} steps ({} rejected), {} right-hand-side evaluations",
                r.stats.accepted_steps, r.stats.rejected_steps, r.stats.rhs_evaluations
            ),
        ),
    ]
}

fn render_spectrum(sp: &SpectrumReport) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:+.4e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\nLyapunov spectrum ({} tangent vectors, Gram-Schmidt every {} s, {} s):",
        sp.exponents_per_s.len(),
        sp.renormalisation_interval_s,
        sp.t_end_s
    );
    let count = sp.exponents_per_s.len();
    let _ = writeln!(
        s,
        "  {:<30} {} 1/s",
        format!("lambda_1..lambda_{count}"),
        list(&sp.exponents_per_s)
    );
    let pairs = (1..=count / 2)
        .map(|i| format!("l{i}+l{}", count + 1 - i))
        .collect::<Vec<_>>()
        .join(", ");
    let _ = writeln!(
        s,
        "  {:<30} {} 1/s (zero for a Hamiltonian system; max |sum| / |lambda_1| = {:.2e})",
        format!("pair sums {pairs}"),
        list(&sp.pair_sums_per_s),
        sp.max_relative_pair_sum
    );
    let _ = writeln!(
        s,
        "  {:<30} {:+.4e} 1/s (O(1/t) in (theta, omega) coordinates)",
        "sum of all", sp.sum_per_s
    );
    let _ = writeln!(
        s,
        "  {:<30} {} (lambda_1 against the threshold {:.4e} 1/s)",
        "classification", sp.criterion.classification, sp.criterion.threshold_per_s
    );
    s
}

/// lambda(t) and the threshold at each t, against t.
fn running_plot(label: &str, r: &LyapunovReport) -> CliResult<String> {
    let t: Vec<f64> = r.running.iter().map(|e| e.t_s).collect();
    let lambda: Vec<f64> = r.running.iter().map(|e| e.lyapunov_per_s).collect();
    let threshold: Vec<f64> = t.iter().map(|&t| r.criterion.threshold_at(t)).collect();
    // The threshold is huge at small t; start its curve where it is within view.
    let top = lambda.iter().fold(0.0f64, |m, &l| m.max(l.abs())) * 1.5;
    let first = threshold
        .iter()
        .position(|&th| th <= top.max(r.threshold_per_s * 1.5))
        .unwrap_or(0);
    line_plot(
        &format!(
            "{}lambda(t), {} at t_end = {} s",
            title_prefix(label),
            r.classification,
            r.t_end_s
        ),
        "t [s]",
        "lambda [1/s]",
        &[
            Series {
                label: "lambda(t)",
                x: &t,
                y: &lambda,
            },
            Series {
                label: &format!("threshold {}", r.criterion.formula()),
                x: &t[first..],
                y: &threshold[first..],
            },
        ],
        false,
    )
}

/// `label: ` if the label is short enough to leave the rest of a title readable.
fn title_prefix(label: &str) -> String {
    if label.len() <= 16 {
        format!("{label}: ")
    } else {
        String::new()
    }
}

/// The Poincare section as points, theta2 against omega2, in degrees (deg, deg/s) when
/// `degrees`. `prefix` starts the title.
pub fn poincare_plot(prefix: &str, section: &PoincareSection, degrees: bool) -> CliResult<String> {
    let (k, a, r) = if degrees {
        (180.0 / std::f64::consts::PI, "deg", "deg/s")
    } else {
        (1.0, "rad", "rad/s")
    };
    let theta2: Vec<f64> = section.points.iter().map(|p| k * p.theta2_rad).collect();
    let omega2: Vec<f64> = section
        .points
        .iter()
        .map(|p| k * p.omega2_rad_per_s)
        .collect();
    let x = &section.initial_state;
    line_plot(
        &format!(
            "{prefix}Poincare section theta1 = 0, omega1 > 0 ({} s, {} points)",
            section.t_end_s,
            section.points.len()
        ),
        &format!("theta2 [{a}]"),
        &format!("omega2 [{r}]"),
        &[Series {
            label: &format!(
                "from theta = ({:.4}, {:.4}) {a}, omega = ({}, {}) {r}",
                k * x[0],
                k * x[1],
                k * x[2],
                k * x[3]
            ),
            x: &theta2,
            y: &omega2,
        }],
        true,
    )
}

/// A progress bar of the sweep's angles on stderr (see [`crate::progress`]).
fn sweep_progress(steps: usize) -> Option<impl Fn(usize, usize) + Sync> {
    if !crate::progress::enabled() {
        return None;
    }
    let bar = crate::progress::Bar::new(steps as u64, "chaos sweep", "angles");
    Some(move |done: usize, total: usize| {
        bar.set(done as u64);
        if done == total {
            bar.finish();
        }
    })
}

/// lambda_max against the initial angle: parse the range, compute, draw, print the table.
fn run_sweep<M: Dynamics + Sync>(
    args: &ChaosArgs,
    inputs: &Inputs<M>,
    spec: &str,
    inertia: &str,
) -> CliResult {
    let sweep = sweep_options(args, inputs, spec)?;
    let started = Instant::now();
    let report = compute_sweep(&inputs.setup.leg, &sweep)?;
    let wall_s = started.elapsed().as_secs_f64();
    if let Some(path) = &args.plot {
        write_atomic(path, sweep_plot(&inputs.label, &report)?.as_bytes())?;
    }
    let meta = chaos_meta(inputs, inertia);
    if let Some(out) = &args.out {
        let comments = (!args.no_csv_meta).then(|| meta.csv_comments());
        write_atomic_with(out, |w| {
            write_sweep_csv(w, &report, comments.as_deref(), args.degrees)
        })?;
    }
    if args.json {
        return print_stdout(&json_with_meta(
            &SweepJson {
                report: &report,
                leg: &inputs.label,
                inertia,
            },
            &meta,
            CHAOS_UNITS,
        )?);
    }
    let mut s = render_sweep_heading(&inputs.label, inputs.free, inertia, &report);
    s.push_str(&render_sweep_table(&report));
    s.push_str(&render_sweep_summary(&report, args.plot.as_deref(), wall_s));
    print_stdout(&s)
}

/// The sweep of `theta=FROM..TO` in --steps angles, each run with the single-run options.
fn sweep_options<M>(args: &ChaosArgs, inputs: &Inputs<M>, spec: &str) -> CliResult<SweepOptions> {
    let (from, to) = parse_sweep(spec)?;
    let steps = args.steps.unwrap_or(DEFAULT_STEPS);
    if steps == 0 {
        return Err(CliError::input("--steps must be at least 1"));
    }
    Ok(SweepOptions {
        theta_start_rad: from,
        theta_end_rad: to,
        steps,
        // omega_1(0), the first rate of the state.
        omega_rad_per_s: inputs.setup.x0[inputs.setup.x0.len() / 2],
        lyapunov: options(inputs),
    })
}

/// Runs the sweep, with a progress bar when stderr is a terminal.
fn compute_sweep<M: Dynamics + Sync>(leg: &M, sweep: &SweepOptions) -> CliResult<SweepReport> {
    match sweep_progress(sweep.steps) {
        Some(p) => lyapunov_sweep(leg, sweep, p),
        None => lyapunov_sweep(leg, sweep, |_, _| {}),
    }
    .map_err(|e| chaos_error("the sweep", e))
}

/// The leg, the swept initial states, the integration and the rule of a sweep.
fn render_sweep_heading(label: &str, free: &str, inertia: &str, report: &SweepReport) -> String {
    format!(
        "Maximal Lyapunov exponent against the initial angle: {label}, inertia {inertia}, {free}\ntheta1(0) = theta2(0) = theta, omega1(0) = omega2(0) = {} rad/s; {} s per angle, {}, renormalised every {} s\nclassification: {} (threshold {:.4e} 1/s at t_end = {} s)\n\n",
        report.omega_rad_per_s,
        report.t_end_s,
        method_text(&report.method),
        report.renormalisation_interval_s,
        report.rule,
        report.threshold_per_s,
        report.t_end_s
    )
}

/// One row per angle: theta (deg, rad), lambda_max (1/s), class, spread (1/s), energy drift.
fn render_sweep_table(report: &SweepReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "  {:>10} {:>10} {:>16} {:>10} {:>14} {:>12}",
        "theta[deg]", "theta[rad]", "lambda_max[1/s]", "class", "spread[1/s]", "energy drift"
    );
    for row in &report.sweep {
        let _ = writeln!(
            s,
            "  {:>10.3} {:>10.6} {:>16.6e} {:>10} {:>14.3e} {:>12.2e}",
            row.theta_rad.to_degrees(),
            row.theta_rad,
            row.lyapunov_max_per_s,
            row.classification.as_str(),
            row.spread_per_s,
            row.energy_drift
        );
    }
    s
}

/// How many angles are chaotic, where the plot went, the wall time and the work.
fn render_sweep_summary(report: &SweepReport, plot: Option<&Path>, wall_s: f64) -> String {
    let chaotic = report
        .sweep
        .iter()
        .filter(|r| r.classification == Classification::Chaotic)
        .count();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\n{chaotic} of {} angles chaotic; spread = max - min of lambda(t) over the last 20 % of each run.",
        report.sweep.len()
    );
    if let Some(path) = plot {
        let _ = writeln!(s, "lambda_max against theta drawn to {}.", path.display());
    }
    let _ = writeln!(
        s,
        "({:.2} s wall time, {} right-hand-side evaluations)",
        wall_s, report.stats.rhs_evaluations
    );
    s
}

/// The sweep's rows as CSV, after the meta's `#` lines when given; the angle in
/// degrees (column `theta_deg`) when `degrees`. Numbers are printed as the shortest
/// decimals that read back to the same f64.
fn write_sweep_csv(
    w: &mut dyn std::io::Write,
    r: &SweepReport,
    comments: Option<&str>,
    degrees: bool,
) -> std::io::Result<()> {
    if let Some(c) = comments {
        w.write_all(c.as_bytes())?;
    }
    let (column, k) = if degrees {
        ("theta_deg", 180.0 / std::f64::consts::PI)
    } else {
        ("theta_rad", 1.0)
    };
    writeln!(
        w,
        "{column},lambda_max_per_s,threshold_per_s,classification,spread_per_s,energy_drift"
    )?;
    for row in &r.sweep {
        writeln!(
            w,
            "{},{},{},{},{},{}",
            k * row.theta_rad,
            row.lyapunov_max_per_s,
            r.threshold_per_s,
            row.classification.as_str(),
            row.spread_per_s,
            row.energy_drift
        )?;
    }
    Ok(())
}

/// lambda_max against theta in degrees, with the threshold.
fn sweep_plot(label: &str, r: &SweepReport) -> CliResult<String> {
    let theta: Vec<f64> = r
        .sweep
        .iter()
        .map(|row| row.theta_rad.to_degrees())
        .collect();
    let lambda: Vec<f64> = r.sweep.iter().map(|row| row.lyapunov_max_per_s).collect();
    let threshold = vec![r.threshold_per_s; theta.len()];
    line_plot(
        &format!(
            "{}lambda_max against the initial angle ({} s per angle)",
            title_prefix(label),
            r.t_end_s
        ),
        "theta [deg]",
        "lambda_max [1/s]",
        &[
            Series {
                label: "lambda_max(t_end)",
                x: &theta,
                y: &lambda,
            },
            Series {
                label: &format!("threshold at t_end ({:.4} 1/s)", r.threshold_per_s),
                x: &theta,
                y: &threshold,
            },
        ],
        r.sweep.len() < 2,
    )
}

/// True if `path` has the .svg extension.
fn is_svg(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()) == Some("svg")
}
