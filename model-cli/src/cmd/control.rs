//! `limb control`: the minimum-effort periodic swing for a target step length and
//! cadence (issue 9; `docs/conventions.md` "Control"): the joint torques of least
//! int (tau_h^2 + tau_k^2) dt over a stride, with their peaks, RMS and work, and the
//! defect of re-simulating them.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::data::DataArgs;
use crate::error::{CliError, CliResult, EXIT_FAILURE, EXIT_OK, EXIT_UNREACHABLE};
use crate::joints::{parse_actuate, Joints};
use crate::model_source::{
    load_description, refuse_population_flags, ModelArgs, RuntimeModel, MODEL_FILE_INERTIA,
};
use crate::output::{check_writable, json_text, print_stdout, write_atomic, write_atomic_with};
use crate::plot::{line_plot, side_by_side, Series};
use clap::{Args, ValueEnum};
use model_core::control::sweep::{
    sweep_swing, SweepPoint, SweepResult, SweepSpec, SweepVariable, FIT_ABOVE_PASSIVE,
};
use model_core::control::{
    solve_swing, Actuation, AmplitudeDefinition, ControlError, ControlOptions, ControlStatus,
    ControlTarget, KneeRange, SwingSolution, DEFAULT_NODES,
};
use model_core::data::units;
use model_core::model::leg::DrivenLeg;
use model_core::ChainParameters;
use model_core::Driven;
use serde::Serialize;

/// The knee's allowed flexion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum KneeName {
    /// theta1 - theta2 within [-90 deg, 90 deg], like the paper's free leg.
    Free,
    /// theta1 - theta2 within [0, 90 deg].
    NoHyperextension,
}

/// How the step length gives the amplitude.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AmplitudeName {
    /// (L1 + L2) sin(2A) (the paper's Section 6).
    Paper,
    /// 2 (L1 + L2) sin(A).
    Chord,
}

/// Arguments of `limb control`.
#[derive(Args, Debug)]
pub struct ControlArgs {
    /// Target step length, with unit (e.g. 0.70m, 70cm); not with --sweep step-length=...
    #[arg(long)]
    pub step_length: Option<String>,
    /// Target cadence, with unit (e.g. 110/min, 6600/h); the stride lasts 2 steps; not
    /// with --sweep cadence=...
    #[arg(long)]
    pub cadence: Option<String>,
    /// Sweep one target: cadence=LOW..HIGH or step-length=LOW..HIGH, with units (e.g.
    /// cadence=80/min..130/min); the other target is fixed.
    #[arg(long, value_name = "NAME=LOW..HIGH")]
    pub sweep: Option<String>,
    /// Number of values of --sweep, ends included.
    #[arg(long, default_value_t = 11)]
    pub steps: usize,
    /// Actuated joints: `hip` or `hip,knee` (the others carry no torque).
    #[arg(long, default_value = "hip")]
    pub actuate: String,
    /// Allowed knee flexion theta1 - theta2.
    #[arg(long, value_enum, default_value = "free")]
    pub knee: KneeName,
    /// Amplitude from the step length: `paper` (L1 + L2) sin(2A) or `chord` 2 (L1 + L2) sin(A).
    #[arg(long, value_enum, default_value = "paper")]
    pub step_definition: AmplitudeName,
    /// Collocation intervals per stride (even).
    #[arg(long, default_value_t = DEFAULT_NODES)]
    pub nodes: usize,
    /// Population of Table 1 (or of --data).
    #[arg(long, default_value = "bulgarian")]
    pub population: String,
    #[command(flatten)]
    pub data: DataArgs,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON instead of a report.
    #[arg(long)]
    pub json: bool,
    /// Write the stride's samples (nodes and midpoints) as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Draw the torques against time as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
}

/// The actuation named by `--actuate`, the names resolved against the model's joints.
fn parse_actuation(spec: &str, joints: &Joints) -> CliResult<Actuation> {
    match parse_actuate(spec, joints)?.as_slice() {
        [true, false] => Ok(Actuation::Hip),
        [true, true] => Ok(Actuation::HipKnee),
        _ => Err(CliError::input(format!(
            "--actuate {spec}: allowed values are `{0}` and `{0},{1}`",
            joints.labels[0], joints.labels[1]
        ))),
    }
}

/// A step length with unit (m), for `flag`.
fn parse_step(flag: &str, s: &str) -> CliResult<f64> {
    units::parse_length(s).map_err(|e| CliError::input(format!("{flag}: {e}")))
}

/// A cadence with unit (steps/min), for `flag`.
fn parse_cadence(flag: &str, s: &str) -> CliResult<f64> {
    units::parse_cadence(s)
        .map(units::per_s_to_per_min)
        .map_err(|e| CliError::input(format!("{flag}: {e}")))
}

/// `--sweep NAME=LOW..HIGH` with `--steps`.
fn parse_sweep(spec: &str, steps: usize) -> CliResult<SweepSpec> {
    let bad = || {
        CliError::input(format!(
            "--sweep {spec}: expected cadence=LOW..HIGH or step-length=LOW..HIGH with units, e.g. cadence=80/min..130/min"
        ))
    };
    let (name, range) = spec.split_once('=').ok_or_else(bad)?;
    let (lo, hi) = range.split_once("..").ok_or_else(bad)?;
    let flag = format!("--sweep {spec}");
    let (variable, from, to) = match name {
        "cadence" => (
            SweepVariable::Cadence,
            parse_cadence(&flag, lo)?,
            parse_cadence(&flag, hi)?,
        ),
        "step-length" => (
            SweepVariable::StepLength,
            parse_step(&flag, lo)?,
            parse_step(&flag, hi)?,
        ),
        _ => return Err(bad()),
    };
    if from.partial_cmp(&to) != Some(std::cmp::Ordering::Less) {
        return Err(CliError::input(format!(
            "{flag}: the range is empty or inverted (LOW must be below HIGH)"
        )));
    }
    if !(2..=1000).contains(&steps) {
        return Err(CliError::input(format!(
            "--steps {steps} is out of range: it must be in [2, 1000]"
        )));
    }
    Ok(SweepSpec {
        variable,
        from,
        to,
        steps,
    })
}

/// The target of `--step-length`, `--cadence` and `--step-definition`; with a sweep,
/// the swept one must be absent and stands at the sweep's start.
fn parse_target(args: &ControlArgs, sweep: Option<&SweepSpec>) -> CliResult<ControlTarget> {
    let swept = sweep.map(|s| s.variable);
    let value = |flag: &str,
                 given: &Option<String>,
                 this: SweepVariable,
                 parse: fn(&str, &str) -> CliResult<f64>| match (given, swept) {
        (Some(_), Some(v)) if v == this => Err(CliError::input(format!(
            "{flag} cannot be given with --sweep {}=...",
            this.name()
        ))),
        (None, Some(v)) if v == this => Ok(sweep.map(|s| s.from).unwrap_or(f64::NAN)),
        (Some(s), _) => parse(flag, s),
        (None, _) => Err(CliError::input(format!("{flag} is required"))),
    };
    let step = value(
        "--step-length",
        &args.step_length,
        SweepVariable::StepLength,
        parse_step,
    )?;
    let cadence = value(
        "--cadence",
        &args.cadence,
        SweepVariable::Cadence,
        parse_cadence,
    )?;
    Ok(ControlTarget {
        step_length_m: step,
        cadence_steps_per_min: cadence,
        definition: match args.step_definition {
            AmplitudeName::Paper => AmplitudeDefinition::Paper,
            AmplitudeName::Chord => AmplitudeDefinition::Chord,
        },
    })
}

/// The solver's options from the flags.
fn parse_options(args: &ControlArgs, joints: &Joints) -> CliResult<ControlOptions> {
    Ok(ControlOptions {
        actuation: parse_actuation(&args.actuate, joints)?,
        knee: match args.knee {
            KneeName::Free => KneeRange::FREE,
            KneeName::NoHyperextension => KneeRange::NO_HYPEREXTENSION,
        },
        nodes: args.nodes,
        ..ControlOptions::default()
    })
}

/// Refuses output paths with the wrong extension before any work.
fn check_paths(args: &ControlArgs) -> CliResult {
    let has = |p: &Path, ext: &str| p.extension().and_then(|e| e.to_str()) == Some(ext);
    if let Some(out) = &args.out {
        if !has(out, "csv") {
            return Err(CliError::input(format!(
                "--out {} must name a .csv file",
                out.display()
            )));
        }
    }
    if let Some(plot) = &args.plot {
        if !has(plot, "svg") {
            return Err(CliError::input(format!(
                "--plot {} must name an .svg file",
                plot.display()
            )));
        }
    }
    // Both paths before the solve: neither is written when the other cannot be (a
    // write that fails after the checks can still leave the first file).
    for (flag, path) in [("--out", &args.out), ("--plot", &args.plot)] {
        if let Some(p) = path {
            check_writable(p).map_err(|e| CliError::input(format!("{flag}: {e}")))?;
        }
    }
    Ok(())
}

/// The chain of the individual (--height) or of the population.
fn chain(args: &ControlArgs) -> CliResult<ChainParameters> {
    if let Some(chain) = args.data.individual_chain()? {
        return Ok(chain);
    }
    let table = args.data.table()?;
    Ok(table
        .get(&args.population)?
        .chain_parameters(args.data.inertia))
}

/// The core's errors: bad input (exit 2) unless the start could not be computed.
fn control_error(e: ControlError) -> CliError {
    match e {
        ControlError::Modes(_) => CliError::failure(e.to_string()),
        other => CliError::input(other.to_string()),
    }
}

/// A re-simulation defect (rad) above which the collocated stride is reported as
/// under-resolved: about 0.6 deg, thirty times the defect of `limb reproduce`'s
/// strides at the default 40 nodes.
const DEFECT_WARNING_RAD: f64 = 0.01;

/// Runs the command; returns the exit code (0 optimal, 3 infeasible, 1 failed).
pub fn run(args: &ControlArgs) -> CliResult<i32> {
    check_paths(args)?;
    let sweep = args
        .sweep
        .as_deref()
        .map(|s| parse_sweep(s, args.steps))
        .transpose()?;
    let target = parse_target(args, sweep.as_ref())?;
    if let Some(model) = &args.model.model {
        refuse_population_flags()?;
        let description = load_description(model)?;
        // The report's columns are the hip's and the knee's of a two-segment leg.
        description.require_segments(2, "limb control")?;
        let options = parse_options(args, &description.joints())?;
        let spec = description
            .spec
            .clone()
            .with_torque_inputs_at(options.actuation.joints());
        let leg = RuntimeModel::new(&spec, &description.values).map_err(|e| {
            CliError::input(format!(
                "model `{}` ({}): {e}",
                description.name, description.origin
            ))
        })?;
        let labels = (description.name.as_str(), MODEL_FILE_INERTIA);
        return solve(args, &leg, labels, &target, sweep.as_ref(), &options);
    }
    let options = parse_options(args, &Joints::paper_leg())?;
    let leg = DrivenLeg::from_chain(&chain(args)?)?;
    let labels = (population_label(args), args.data.inertia.as_str());
    solve(args, &leg, labels, &target, sweep.as_ref(), &options)
}

/// Solves for `leg` (the stride, or the sweep when `sweep` is given) and reports it
/// under `labels` (the leg's name and its inertia convention).
fn solve<M: Driven>(
    args: &ControlArgs,
    leg: &M,
    labels: (&str, &str),
    target: &ControlTarget,
    sweep: Option<&SweepSpec>,
    options: &ControlOptions,
) -> CliResult<i32> {
    let (population, inertia) = labels;
    if let Some(spec) = sweep {
        return run_sweep(args, leg, labels, target, spec, options);
    }
    let solution = solve_swing(leg, target, options).map_err(control_error)?;
    let context = Context {
        population,
        inertia,
        target,
    };
    // A stride that is not the optimum is no result to keep: its files are not written.
    let optimal = solution.status == ControlStatus::Optimal;
    if optimal {
        if let Some(out) = &args.out {
            write_atomic_with(out, |w| write_csv(w, &solution))?;
        }
        if let Some(plot) = &args.plot {
            write_plot(plot, &context, &solution)?;
        }
    } else if args.out.is_some() || args.plot.is_some() {
        eprintln!(
            "limb: --out and --plot not written: the solve ended {}",
            solution.status.name()
        );
    }
    if optimal && solution.defect_rad > DEFECT_WARNING_RAD {
        eprintln!(
            "limb: warning: the torque re-simulated from the initial state departs from the optimised angles by {:.3} rad (over {DEFECT_WARNING_RAD} rad): the collocation is too coarse for this stride; more --nodes resolve it better",
            solution.defect_rad
        );
    }
    if args.json {
        print_stdout(&json_text(&ControlJson::new(&solution, &context))?)?;
    } else {
        print_stdout(&render(&context, &solution))?;
    }
    Ok(match solution.status {
        ControlStatus::Optimal => EXIT_OK,
        ControlStatus::Infeasible { .. } => EXIT_UNREACHABLE,
        ControlStatus::Failed { .. } => EXIT_FAILURE,
    })
}

/// What the report says the solution is of.
struct Context<'a> {
    population: &'a str,
    inertia: &'a str,
    target: &'a ControlTarget,
}

/// The stride's samples as columns.
struct Columns {
    t: Vec<f64>,
    theta1: Vec<f64>,
    theta2: Vec<f64>,
    omega1: Vec<f64>,
    omega2: Vec<f64>,
    hip: Vec<f64>,
    knee: Vec<f64>,
}

impl Columns {
    fn of(s: &SwingSolution) -> Self {
        let col = |f: &dyn Fn(&model_core::control::SwingSample) -> f64| {
            s.samples.iter().map(f).collect::<Vec<f64>>()
        };
        Columns {
            t: col(&|x| x.t_s),
            theta1: col(&|x| x.state[0]),
            theta2: col(&|x| x.state[1]),
            omega1: col(&|x| x.state[2]),
            omega2: col(&|x| x.state[3]),
            hip: col(&|x| x.torques_nm[0]),
            knee: col(&|x| x.torques_nm[1]),
        }
    }
}

fn write_csv(w: &mut dyn Write, s: &SwingSolution) -> std::io::Result<()> {
    writeln!(
        w,
        "t_s,theta1_rad,theta2_rad,omega1_rad_s,omega2_rad_s,hip_nm,knee_nm"
    )?;
    for x in &s.samples {
        writeln!(
            w,
            "{},{},{},{},{},{},{}",
            x.t_s, x.state[0], x.state[1], x.state[2], x.state[3], x.torques_nm[0], x.torques_nm[1]
        )?;
    }
    Ok(())
}

fn write_plot(plot: &Path, c: &Context<'_>, s: &SwingSolution) -> CliResult {
    let cols = Columns::of(s);
    let mut series = vec![Series {
        label: "hip torque",
        x: &cols.t,
        y: &cols.hip,
    }];
    if s.joint("knee").is_some() {
        series.push(Series {
            label: "knee torque",
            x: &cols.t,
            y: &cols.knee,
        });
    }
    let title = format!(
        "Minimum-effort swing ({}): {:.2} m at {:.0} steps/min, {}",
        c.population,
        c.target.step_length_m,
        c.target.cadence_steps_per_min,
        s.status.name()
    );
    let svg = line_plot(&title, "t [s]", "torque [N m]", &series, false)?;
    write_atomic(plot, svg.as_bytes())
}

/// The JSON of `limb control --json`: the contract's fields, then the rest.
#[derive(Serialize)]
struct ControlJson<'a> {
    status: &'static str,
    period_s: f64,
    amplitude_rad: f64,
    effort_n2m2s: f64,
    peak_hip_nm: f64,
    rms_hip_nm: f64,
    peak_knee_nm: f64,
    hip_positive_work_j: f64,
    knee_positive_work_j: f64,
    initial_state: State,
    samples: Samples,
    defect_rad: f64,
    solve_ms: f64,
    iterations: usize,
    /// Why it is infeasible (the blocking constraint) or failed (the solver's reason).
    reason: Option<&'a str>,
    rms_knee_nm: f64,
    hip_negative_work_j: f64,
    knee_negative_work_j: f64,
    hip_effort_n2m2s: f64,
    knee_effort_n2m2s: f64,
    qp_iterations: u32,
    max_collocation_residual: f64,
    nodes: usize,
    discretisation: &'static str,
    actuate: &'static str,
    knee_flexion_range_rad: [f64; 2],
    step_length_m: f64,
    cadence_steps_per_min: f64,
    step_definition: &'static str,
    population: &'a str,
    inertia: &'a str,
}

#[derive(Serialize)]
struct State {
    theta1_rad: f64,
    theta2_rad: f64,
    omega1_rad_s: f64,
    omega2_rad_s: f64,
}

#[derive(Serialize)]
struct Samples {
    t_s: Vec<f64>,
    theta1_rad: Vec<f64>,
    theta2_rad: Vec<f64>,
    omega1_rad_s: Vec<f64>,
    omega2_rad_s: Vec<f64>,
    hip_nm: Vec<f64>,
    knee_nm: Vec<f64>,
}

/// The blocking constraint or the failure's reason.
fn reason(status: &ControlStatus) -> Option<&str> {
    match status {
        ControlStatus::Optimal => None,
        ControlStatus::Infeasible { constraint } => Some(constraint),
        ControlStatus::Failed { reason } => Some(reason),
    }
}

impl<'a> ControlJson<'a> {
    fn new(s: &'a SwingSolution, c: &Context<'a>) -> Self {
        let hip = s.joint("hip");
        let knee = s.joint("knee");
        let get = |j: Option<&model_core::control::JointEffort>,
                   f: fn(&model_core::control::JointEffort) -> f64| {
            j.map(f).unwrap_or(0.0)
        };
        let x = &s.initial_state;
        let cols = Columns::of(s);
        ControlJson {
            status: s.status.name(),
            period_s: s.period_s,
            amplitude_rad: s.amplitude_rad,
            effort_n2m2s: s.effort_n2m2s,
            peak_hip_nm: get(hip, |j| j.peak_nm),
            rms_hip_nm: get(hip, |j| j.rms_nm),
            peak_knee_nm: get(knee, |j| j.peak_nm),
            hip_positive_work_j: get(hip, |j| j.positive_work_j),
            knee_positive_work_j: get(knee, |j| j.positive_work_j),
            initial_state: State {
                theta1_rad: x[0],
                theta2_rad: x[1],
                omega1_rad_s: x[2],
                omega2_rad_s: x[3],
            },
            samples: Samples {
                t_s: cols.t,
                theta1_rad: cols.theta1,
                theta2_rad: cols.theta2,
                omega1_rad_s: cols.omega1,
                omega2_rad_s: cols.omega2,
                hip_nm: cols.hip,
                knee_nm: cols.knee,
            },
            defect_rad: s.defect_rad,
            solve_ms: s.solve_ms,
            iterations: s.iterations,
            reason: reason(&s.status),
            rms_knee_nm: get(knee, |j| j.rms_nm),
            hip_negative_work_j: get(hip, |j| j.negative_work_j),
            knee_negative_work_j: get(knee, |j| j.negative_work_j),
            hip_effort_n2m2s: get(hip, |j| j.effort_n2m2s),
            knee_effort_n2m2s: get(knee, |j| j.effort_n2m2s),
            qp_iterations: s.qp_iterations,
            max_collocation_residual: s.max_collocation_residual,
            nodes: s.nodes,
            discretisation: s.discretisation,
            actuate: s.actuation.name(),
            knee_flexion_range_rad: [s.knee.lower_rad, s.knee.upper_rad],
            step_length_m: c.target.step_length_m,
            cadence_steps_per_min: c.target.cadence_steps_per_min,
            step_definition: c.target.definition.name(),
            population: c.population,
            inertia: c.inertia,
        }
    }
}

fn render(c: &Context<'_>, s: &SwingSolution) -> String {
    let mut out = format!(
        "Minimum-effort periodic swing: {}, inertia {}, actuated {}, knee flexion within [{:.0} deg, {:.0} deg]\n",
        c.population,
        c.inertia,
        s.actuation.name(),
        s.knee.lower_rad.to_degrees(),
        s.knee.upper_rad.to_degrees()
    );
    out.push_str(&format!(
        "target: step length {:.4} m ({} definition), cadence {:.3} steps/min\n\n",
        c.target.step_length_m,
        c.target.definition.name(),
        c.target.cadence_steps_per_min
    ));
    out.push_str(&match &s.status {
        ControlStatus::Optimal => "status: optimal\n".to_string(),
        ControlStatus::Infeasible { constraint } => {
            format!(
                "status: infeasible: no stride meets the constraints; blocked by {constraint}\n"
            )
        }
        ControlStatus::Failed { reason } => format!("status: failed: {reason}\n"),
    });
    out.push_str(&format!(
        "period T = {:.6} s (a step T/2 = {:.6} s), amplitude A = {:.6} rad ({:.3} deg)\n",
        s.period_s,
        0.5 * s.period_s,
        s.amplitude_rad,
        s.amplitude_rad.to_degrees()
    ));
    out.push_str(&format!(
        "effort J = int (tau_h^2 + tau_k^2) dt = {:.6} N^2 m^2 s\n",
        s.effort_n2m2s
    ));
    for j in &s.joints {
        out.push_str(&format!(
            "{}: effort {:.6} N^2 m^2 s, peak {:.4} N m, RMS {:.4} N m, work +{:.5} J / {:.5} J\n",
            j.name, j.effort_n2m2s, j.peak_nm, j.rms_nm, j.positive_work_j, j.negative_work_j
        ));
    }
    let x = &s.initial_state;
    out.push_str(&format!(
        "initial state: theta1 = {} rad, theta2 = {} rad, omega1 = {} rad/s, omega2 = {} rad/s\n",
        crate::render::fixed(x[0], 6),
        crate::render::fixed(x[1], 6),
        crate::render::fixed(x[2], 6),
        crate::render::fixed(x[3], 6)
    ));
    out.push_str(&format!(
        "defect: the torque re-simulated with DOP853 from the initial state departs from the optimised angles by at most {:.3e} rad\n",
        s.defect_rad
    ));
    out.push_str(&format!(
        "solve: {} SQP iterations ({} Clarabel iterations), {:.1} ms; {}, {} intervals\n",
        s.iterations, s.qp_iterations, s.solve_ms, s.discretisation, s.nodes
    ));
    out
}

/// The population's label for reports.
fn population_label(args: &ControlArgs) -> &str {
    if args.data.height.is_some() {
        "individual"
    } else {
        args.population.as_str()
    }
}

/// `--sweep`: solve along the range, then table (or JSON), CSV and SVG. Exit 0 when
/// every point is optimal, else 3.
fn run_sweep<M: Driven>(
    args: &ControlArgs,
    leg: &M,
    (population, inertia): (&str, &str),
    base: &ControlTarget,
    spec: &SweepSpec,
    options: &ControlOptions,
) -> CliResult<i32> {
    let result = sweep_swing(leg, base, spec, options).map_err(control_error)?;
    let context = Context {
        population,
        inertia,
        target: base,
    };
    if let Some(out) = &args.out {
        write_atomic_with(out, |w| write_sweep_csv(w, &result))?;
    }
    if let Some(plot) = &args.plot {
        write_sweep_plot(plot, &context, &result)?;
    }
    if args.json {
        print_stdout(&json_text(&SweepJson::new(&result, &context, options))?)?;
    } else {
        print_stdout(&render_sweep(&context, options, &result))?;
    }
    let all_optimal = result
        .points
        .iter()
        .all(|p| p.status == ControlStatus::Optimal);
    Ok(if all_optimal {
        EXIT_OK
    } else {
        EXIT_UNREACHABLE
    })
}

/// The peak torque of the joint named `name` at a point (0 if not actuated).
fn peak_of(p: &SweepPoint, name: &str) -> f64 {
    p.joints
        .iter()
        .position(|j| j == name)
        .map(|k| p.peak_nm[k])
        .unwrap_or(0.0)
}

fn write_sweep_csv(w: &mut dyn Write, r: &SweepResult) -> std::io::Result<()> {
    let v = r.spec.variable;
    let unit = if v == SweepVariable::Cadence {
        "steps_per_min"
    } else {
        "m"
    };
    writeln!(
        w,
        "{}_{unit},status,effort_n2m2s,peak_hip_nm,peak_knee_nm,positive_work_j,work_rate_w,iterations,defect_rad",
        v.name().replace('-', "_")
    )?;
    for p in &r.points {
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{}",
            p.value,
            p.status.name(),
            p.effort_n2m2s,
            peak_of(p, "hip"),
            peak_of(p, "knee"),
            p.positive_work_j,
            p.work_rate_w,
            p.iterations,
            p.defect_rad
        )?;
    }
    Ok(())
}

fn write_sweep_plot(plot: &Path, c: &Context<'_>, r: &SweepResult) -> CliResult {
    let v = r.spec.variable;
    let x: Vec<f64> = r.points.iter().map(|p| p.value).collect();
    let effort: Vec<f64> = r.points.iter().map(|p| p.effort_n2m2s).collect();
    let hip: Vec<f64> = r.points.iter().map(|p| peak_of(p, "hip")).collect();
    let knee: Vec<f64> = r.points.iter().map(|p| peak_of(p, "knee")).collect();
    let x_desc = format!("{} [{}]", v.name(), v.unit());
    let mut peaks = vec![Series {
        label: "peak hip torque",
        x: &x,
        y: &hip,
    }];
    if r.points
        .iter()
        .any(|p| p.joints.iter().any(|j| j == "knee"))
    {
        peaks.push(Series {
            label: "peak knee torque",
            x: &x,
            y: &knee,
        });
    }
    let title = format!(
        "Minimum-effort swing ({}) against {}",
        c.population,
        v.name()
    );
    let svg = side_by_side(
        &title,
        (
            "(a) effort",
            &x_desc,
            "effort [N^2 m^2 s]",
            &[Series {
                label: "effort",
                x: &x,
                y: &effort,
            }],
        ),
        ("(b) peak torque", &x_desc, "torque [N m]", &peaks),
    )?;
    write_atomic(plot, svg.as_bytes())
}

/// The JSON of `limb control --sweep ... --json`.
#[derive(Serialize)]
struct SweepJson<'a> {
    variable: &'static str,
    unit: &'static str,
    fixed_step_length_m: Option<f64>,
    fixed_cadence_steps_per_min: Option<f64>,
    points: Vec<SweepPointJson<'a>>,
    passive: Option<&'a model_core::control::sweep::PassivePoint>,
    torque_exponent: Option<f64>,
    work_rate_exponent: Option<f64>,
    fit_above_passive_frequency: f64,
    fit_frequency_range_hz: Option<[f64; 2]>,
    solve_ms: f64,
    actuate: &'static str,
    knee_flexion_range_rad: [f64; 2],
    nodes: usize,
    population: &'a str,
    inertia: &'a str,
}

#[derive(Serialize)]
struct SweepPointJson<'a> {
    value: f64,
    status: &'static str,
    reason: Option<&'a str>,
    frequency_hz: f64,
    effort_n2m2s: f64,
    peak_hip_nm: f64,
    peak_knee_nm: f64,
    positive_work_j: f64,
    work_rate_w: f64,
    iterations: usize,
    defect_rad: f64,
}

impl<'a> SweepJson<'a> {
    fn new(r: &'a SweepResult, c: &Context<'a>, o: &ControlOptions) -> Self {
        let v = r.spec.variable;
        SweepJson {
            variable: v.name(),
            unit: v.unit(),
            fixed_step_length_m: (v == SweepVariable::Cadence).then_some(c.target.step_length_m),
            fixed_cadence_steps_per_min: (v == SweepVariable::StepLength)
                .then_some(c.target.cadence_steps_per_min),
            points: r
                .points
                .iter()
                .map(|p| SweepPointJson {
                    value: p.value,
                    status: p.status.name(),
                    reason: reason(&p.status),
                    frequency_hz: p.frequency_hz,
                    effort_n2m2s: p.effort_n2m2s,
                    peak_hip_nm: peak_of(p, "hip"),
                    peak_knee_nm: peak_of(p, "knee"),
                    positive_work_j: p.positive_work_j,
                    work_rate_w: p.work_rate_w,
                    iterations: p.iterations,
                    defect_rad: p.defect_rad,
                })
                .collect(),
            passive: r.passive.as_ref(),
            torque_exponent: r.torque_law.map(|l| l.exponent),
            work_rate_exponent: r.work_rate_law.map(|l| l.exponent),
            fit_above_passive_frequency: FIT_ABOVE_PASSIVE,
            fit_frequency_range_hz: r.torque_law.map(|l| l.frequency_range_hz),
            solve_ms: r.solve_ms,
            actuate: o.actuation.name(),
            knee_flexion_range_rad: [o.knee.lower_rad, o.knee.upper_rad],
            nodes: o.nodes,
            population: c.population,
            inertia: c.inertia,
        }
    }
}

fn render_sweep(c: &Context<'_>, o: &ControlOptions, r: &SweepResult) -> String {
    let v = r.spec.variable;
    let fixed = match v {
        SweepVariable::Cadence => format!("step length {:.4} m", c.target.step_length_m),
        SweepVariable::StepLength => {
            format!("cadence {:.3} steps/min", c.target.cadence_steps_per_min)
        }
    };
    let mut out = format!(
        "Minimum-effort swing, {} from {} to {} {} in {} values at {fixed} ({} definition): {}, inertia {}, actuated {}, knee flexion within [{:.0} deg, {:.0} deg]\n\n",
        v.name(),
        r.spec.from,
        r.spec.to,
        v.unit(),
        r.spec.steps,
        c.target.definition.name(),
        c.population,
        c.inertia,
        o.actuation.name(),
        o.knee.lower_rad.to_degrees(),
        o.knee.upper_rad.to_degrees()
    );
    out.push_str(&format!(
        "{:>14}  {:>10}  {:>18}  {:>14}  {:>15}  {:>17}  {:>13}  {:>10}\n",
        format!("{} [{}]", v.name(), v.unit()),
        "status",
        "effort [N^2 m^2 s]",
        "peak hip [N m]",
        "peak knee [N m]",
        "positive work [J]",
        "work rate [W]",
        "iterations"
    ));
    for p in &r.points {
        out.push_str(&format!(
            "{:>14.4}  {:>10}  {:>18.6}  {:>14.4}  {:>15.4}  {:>17.5}  {:>13.5}  {:>10}\n",
            p.value,
            p.status.name(),
            p.effort_n2m2s,
            peak_of(p, "hip"),
            peak_of(p, "knee"),
            p.positive_work_j,
            p.work_rate_w,
            p.iterations
        ));
    }
    out.push('\n');
    match &r.passive {
        Some(p) => out.push_str(&format!(
            "passive leg: next to no torque at {} {:.4} {} (stride frequency {:.4} Hz): effort {:.3e} N^2 m^2 s there, against {:.3e} at the best point of the grid\n",
            v.name(),
            p.value,
            v.unit(),
            p.frequency_hz,
            p.effort_n2m2s,
            p.sweep_minimum_n2m2s
        )),
        None => out.push_str("passive leg: the least effort is at an end of the sweep; the free swing lies outside it\n"),
    }
    match (r.torque_law, r.work_rate_law) {
        (Some(t), Some(w)) => out.push_str(&format!(
            "growth above {FIT_ABOVE_PASSIVE} x the passive frequency ({} points, f from {:.3} to {:.3} Hz): peak torque ~ f^{:.2}, work rate ~ f^{:.2}; Doke, Donelan & Kuo (J Exp Biol 2005) measured about f^2 and f^3 for leg swinging\n",
            t.points, t.frequency_range_hz[0], t.frequency_range_hz[1], t.exponent, w.exponent
        )),
        _ => out.push_str("growth with frequency: not fitted (a cadence sweep with a passive point and three optimal points above it is needed)\n"),
    }
    out.push_str(&format!("solve: {:.1} ms over the sweep\n", r.solve_ms));
    out
}
