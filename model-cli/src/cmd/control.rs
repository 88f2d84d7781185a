//! `limb control`: the minimum-effort periodic swing for a target step length and
//! cadence (issue 9; `docs/conventions.md` "Control"): the joint torques of least
//! int (tau_h^2 + tau_k^2) dt over a stride, with their peaks, RMS and work, and the
//! defect of re-simulating them.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::animate::{self, AnimateArgs};
use crate::data::DataArgs;
use crate::error::{CliError, CliResult, EXIT_FAILURE, EXIT_OK, EXIT_UNREACHABLE};
use crate::joints::{parse_actuate, parse_range, Joints};
use crate::meta::{self, chain_model, json_with_meta, Meta};
use crate::model_source::{
    load_description, refuse_population_flags, ModelArgs, RuntimeModel, MODEL_FILE_INERTIA,
};
use crate::output::{check_writable, print_stdout, write_atomic, write_atomic_with};
use crate::plot::{side_by_side, stacked, Series};
use crate::state_json::StateJson;
use crate::targets;
use clap::{Args, ValueEnum};
use model_core::control::sweep::{
    sweep_swing_with_progress, SweepPoint, SweepResult, SweepSpec, SweepVariable, FIT_ABOVE_PASSIVE,
};
use model_core::control::{
    solve_swing, Actuation, AmplitudeDefinition, ControlError, ControlOptions, ControlStatus,
    ControlTarget, KneeRange, SwingSolution, DEFAULT_NODES, MAX_SEGMENTS,
};
use model_core::data::units;
use model_core::model::leg::DrivenLeg;
use model_core::ChainParameters;
use model_core::Driven;
use serde::Serialize;
use serde_json::json;

/// The unit of the largest collocation residual: the defects of the angles and of the
/// rates together.
const COLLOCATION_RESIDUAL_UNIT: &str = "rad, rad/s (of each state component)";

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
    /// Target amplitude A of theta1, with unit (e.g. 20deg): the generic target, with
    /// --period, instead of --step-length and --cadence.
    #[arg(long)]
    pub amplitude: Option<String>,
    /// Target period of the stride, with unit (e.g. 1.1s), with --amplitude.
    #[arg(long)]
    pub period: Option<String>,
    /// The joint that ends the leg of a step (L_leg is the summed length of the
    /// segments above it); overrides the model's `step_point`; default the distal end.
    #[arg(long, value_name = "JOINT")]
    pub step_point: Option<String>,
    /// Actuated joints by the model's names: `hip`, `hip,knee`, `hip,knee,ankle`, or
    /// `all` (the others carry no torque). Unnamed joints are `<segment>_joint`.
    #[arg(long, default_value = "hip")]
    pub actuate: String,
    /// Allowed knee flexion theta1 - theta2, for the joint named `knee` (the second
    /// joint of a two-segment chain): `free` is knee in [-90 deg, 90 deg] of
    /// theta2 - theta1, `no-hyperextension` theta2 - theta1 in [-90 deg, 0].
    #[arg(long, value_enum, default_value = "free")]
    pub knee: KneeName,
    /// Range of a joint's relative angle theta_j - theta_(j-1), any joint, actuated or
    /// not (a path constraint), e.g. knee=-90deg..0deg or ankle=60deg..120deg;
    /// repeatable; overrides the model file's `range` and --knee.
    #[arg(long, value_name = "JOINT=LOW..HIGH", allow_hyphen_values = true)]
    pub range: Vec<String>,
    /// Starts of the solver: the slow mode, then with the knee flexed by 20 deg more
    /// each; the lowest optimal effort is kept (local minima). In [1, 10].
    #[arg(long, default_value_t = 2)]
    pub starts: usize,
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
    /// Draw the stride as SVG: the angles over the torques, on a shared time axis (with
    /// --sweep, the effort and peak torques against the swept target).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub animate: AnimateArgs,
    /// Angles in degrees (rates in deg/s) in the CSV and the plot: the CSV columns end
    /// in `_deg` and `_deg_s` instead of `_rad` and `_rad_s`. JSON stays in SI.
    #[arg(long)]
    pub degrees: bool,
    /// No `#` metadata lines above the header of the CSV file (for tools that cannot
    /// skip comments).
    #[arg(long)]
    pub no_csv_meta: bool,
    /// Rerun the solve a JSON file of limb records (its meta); only output options
    /// (--out, --plot, --json, --degrees, ...) may be added.
    #[arg(long, value_name = "FILE.json")]
    pub from_meta: Option<PathBuf>,
}

/// The joints `--actuate` names, by index, proximal first, and the legacy actuation
/// of a two-segment leg (the hip, or the hip and the knee) that reports show.
fn parse_actuation(spec: &str, joints: &Joints) -> CliResult<(Vec<usize>, Actuation)> {
    let flags = parse_actuate(spec, joints)?;
    let actuation = match flags.as_slice() {
        [true, true] => Actuation::HipKnee,
        _ => Actuation::Hip,
    };
    Ok((
        flags
            .iter()
            .enumerate()
            .filter(|(_, a)| **a)
            .map(|(j, _)| j)
            .collect(),
        actuation,
    ))
}

/// The ranges of the joints' relative angles: the model's, then `--knee` for the joint
/// named `knee` (the second of a two-segment chain; `free` by default only where the
/// model declares none), then each `--range`.
fn parse_ranges(args: &ControlArgs, joints: &Joints) -> CliResult<Vec<Option<(f64, f64)>>> {
    let mut ranges = joints.ranges.clone();
    let knee = joints
        .labels
        .iter()
        .position(|l| l == "knee")
        .or((joints.len() == 2).then_some(1));
    let knee_given = crate::given::was_given("knee");
    let flexion = match args.knee {
        KneeName::Free => KneeRange::FREE,
        KneeName::NoHyperextension => KneeRange::NO_HYPEREXTENSION,
    };
    match knee {
        Some(k) if knee_given || ranges[k].is_none() => {
            ranges[k] = Some((-flexion.upper_rad + 0.0, -flexion.lower_rad + 0.0));
        }
        Some(_) => {}
        None if knee_given => {
            return Err(CliError::input(format!(
                "--knee applies to a joint named `knee`; this model's joints are {}: give the range with --range JOINT=LOW..HIGH",
                joints.names_text()
            )))
        }
        None => {}
    }
    for spec in &args.range {
        let (k, range) = parse_range(spec, joints)?;
        ranges[k] = Some(range);
    }
    Ok(ranges)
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
    let (actuated, actuation) = parse_actuation(&args.actuate, joints)?;
    let ranges = parse_ranges(args, joints)?;
    if !(1..=10).contains(&args.starts) {
        return Err(CliError::input(format!(
            "--starts {} is out of range: it must be a whole number in [1, 10]",
            args.starts
        )));
    }
    Ok(ControlOptions {
        actuation,
        nodes: args.nodes,
        actuated_joints: Some(actuated),
        leg_segments: joints.step_point_segment(args.step_point.as_deref())?,
        starts: args.starts,
        ..ControlOptions::default()
    }
    .with_joint_ranges(&ranges))
}

/// `--amplitude A --period T` as the step length and cadence of the same stride for a
/// leg of `leg_m` (m): cadence 2 * 60 s / T, step L sin(2A) (the paper's definition,
/// A <= 45 deg) or 2 L sin(A) (chord, A up to 90 deg).
fn amplitude_target(args: &ControlArgs, leg_m: f64) -> CliResult<Option<ControlTarget>> {
    let Some(ap) = targets::parse_amplitude_period(
        args.amplitude.as_deref(),
        args.period.as_deref(),
        &[
            ("--step-length", args.step_length.is_some()),
            ("--cadence", args.cadence.is_some()),
            ("--sweep", args.sweep.is_some()),
        ],
    )?
    else {
        return Ok(None);
    };
    Ok(Some(ControlTarget::from_amplitude_period(&ap, leg_m)))
}

/// The leg length of a step: the summed length of the segments above the step point.
fn leg_length(chain: &ChainParameters, options: &ControlOptions) -> f64 {
    let lengths: Vec<f64> = chain.segments.iter().map(|s| s.length).collect();
    targets::leg_length(&lengths, options.leg_segments)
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
    if args.sweep.is_some() && args.animate.animate.is_some() {
        return Err(CliError::input(
            "--animate applies to one stride, not to --sweep",
        ));
    }
    args.animate.request()?;
    let sweep = args
        .sweep
        .as_deref()
        .map(|s| parse_sweep(s, args.steps))
        .transpose()?;
    if let Some(model) = &args.model.model {
        refuse_population_flags()?;
        let description = load_description(model)?;
        let joints = description.joints();
        if !(1..=MAX_SEGMENTS).contains(&joints.len()) {
            return Err(CliError::input(format!(
                "limb control takes a chain of 1 to {MAX_SEGMENTS} segments; model `{}` has {}",
                description.name,
                joints.len()
            )));
        }
        let options = parse_options(args, &joints)?;
        let leg_m = leg_length(&description.chain_parameters()?, &options);
        let target = match amplitude_target(args, leg_m)? {
            Some(t) => t,
            None => parse_target(args, sweep.as_ref())?,
        };
        let mut spec = description
            .spec
            .clone()
            .with_torque_inputs_at(&options.actuated());
        // The inputs carry the model's joint names (a declared joint keeps its own).
        for joint in &mut spec.joints {
            joint.name = joints.labels[joint.segment].clone();
        }
        let leg = RuntimeModel::new(&spec, &description.values).map_err(|e| {
            CliError::input(format!(
                "model `{}` ({}): {e}",
                description.name, description.origin
            ))
        })?;
        let labels = (description.name.as_str(), MODEL_FILE_INERTIA);
        let file = meta::file_text(model).map(|text| (model.as_str(), text));
        let model = chain_model(
            &description.name,
            &description.origin,
            &description.chain_parameters()?,
            actuated(&options, &joints),
            file,
        );
        let meta = control_meta(model, &options);
        return solve(
            args,
            &leg,
            labels,
            &target,
            sweep.as_ref(),
            &options,
            &meta,
            &joints,
        );
    }
    let joints = Joints::paper_leg();
    let options = parse_options(args, &joints)?;
    let chain = chain(args)?;
    let target = match amplitude_target(args, leg_length(&chain, &options))? {
        Some(t) => t,
        None => parse_target(args, sweep.as_ref())?,
    };
    let leg = DrivenLeg::from_chain(&chain)?;
    let labels = (population_label(args), args.data.inertia.as_str());
    let source = match (&args.data.data, args.data.height.is_some()) {
        (_, true) => format!(
            "an individual by body-segment tables (--bsp {})",
            args.data.bsp
        ),
        (Some(path), false) => format!(
            "population {} of the file {}",
            args.population,
            path.display()
        ),
        (None, false) => format!("population {} of Table 1 of the paper", args.population),
    };
    let model = chain_model(
        labels.0,
        &format!("{source}, inertia {}", labels.1),
        &chain,
        actuated(&options, &joints),
        None,
    );
    let meta = control_meta(model, &options);
    solve(
        args,
        &leg,
        labels,
        &target,
        sweep.as_ref(),
        &options,
        &meta,
        &joints,
    )
}

/// The joints, by the model's names, with whether each has a torque input, for the
/// meta.
fn actuated(options: &ControlOptions, joints: &Joints) -> serde_json::Value {
    let driven = options.actuated();
    json!(joints
        .labels
        .iter()
        .enumerate()
        .map(|(k, j)| json!({"name": j, "torque_input": driven.contains(&k)}))
        .collect::<Vec<_>>())
}

/// The meta of a solve: the model and the method (collocation nodes, knee range).
fn control_meta(model: serde_json::Value, options: &ControlOptions) -> Meta {
    Meta::new().with("model", model).with(
        "integrator",
        json!({
            "method": model_core::control::DISCRETISATION,
            "nodes": options.nodes,
            "actuate": options.actuation.name(),
            "knee_flexion_range_rad": [options.knee.lower_rad, options.knee.upper_rad],
            "defect_check": "DOP853 re-simulation from the initial state",
        }),
    )
}

/// Solves for `leg` (the stride, or the sweep when `sweep` is given) and reports it
/// under `labels` (the leg's name and its inertia convention).
#[allow(clippy::too_many_arguments)] // the solve's context, each a different kind
fn solve<M: Driven>(
    args: &ControlArgs,
    leg: &M,
    labels: (&str, &str),
    target: &ControlTarget,
    sweep: Option<&SweepSpec>,
    options: &ControlOptions,
    meta: &Meta,
    joints: &Joints,
) -> CliResult<i32> {
    let (population, inertia) = labels;
    if let Some(spec) = sweep {
        return run_sweep(args, leg, labels, target, spec, options, meta, joints);
    }
    let solution = solve_swing(leg, target, options).map_err(control_error)?;
    let meta = &meta.clone().initial_state(&solution.initial_state);
    let context = Context {
        population,
        inertia,
        target,
        joints,
        options,
    };
    if solution.status == ControlStatus::Optimal {
        warn_hyperextension(&solution, joints, options);
    }
    // A stride that is not the optimum is no result to keep: its files are not written.
    let optimal = solution.status == ControlStatus::Optimal;
    if optimal {
        if let Some(out) = &args.out {
            let comments = (!args.no_csv_meta).then(|| meta.csv_comments());
            write_atomic_with(out, |w| {
                write_csv(w, &solution, joints, comments.as_deref(), args.degrees)
            })?;
        }
        if let Some(plot) = &args.plot {
            write_plot(plot, &context, &solution, args.degrees)?;
        }
        if let Some(request) = args.animate.request()? {
            write_animation(&request, leg, &context, &solution)?;
        }
    } else if args.out.is_some() || args.plot.is_some() || args.animate.animate.is_some() {
        eprintln!(
            "limb: --out, --plot and --animate not written: the solve ended {}",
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
        print_stdout(&json_with_meta(
            &ControlJson::new(&solution, &context),
            meta,
            &[("max_collocation_residual", COLLOCATION_RESIDUAL_UNIT)],
        )?)?;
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
    joints: &'a Joints,
    options: &'a ControlOptions,
}

/// How far past straight a free knee may go before the report warns (rad): 10 deg.
const HYPEREXTENSION_WARNING_RAD: f64 = 0.174_532_925_199_432_95;

/// Warns on stderr when the joint named `knee` (the second of a two-segment chain),
/// allowed to hyperextend, does so by more than 10 deg in the optimum: the least
/// effort of a pendulum-like leg swings the shank past straight, which a human knee
/// cannot (its extension stops at about 0 deg).
fn warn_hyperextension(s: &SwingSolution, joints: &Joints, options: &ControlOptions) {
    let Some(k) = joints
        .labels
        .iter()
        .position(|l| l == "knee")
        .or((joints.len() == 2).then_some(1))
    else {
        return;
    };
    let allowed = options
        .ranges(joints.len())
        .iter()
        .find(|r| r.joint == k)
        .map_or(f64::INFINITY, |r| r.upper_rad);
    let worst = s
        .samples
        .iter()
        .map(|x| x.state[k] - x.state[k - 1])
        .fold(f64::NEG_INFINITY, f64::max);
    if allowed > HYPEREXTENSION_WARNING_RAD && worst > HYPEREXTENSION_WARNING_RAD {
        eprintln!(
            "limb: warning: this optimum hyperextends the knee by up to {:.1} deg (theta2 - theta1 above 0): no human knee straightens past about 0 deg, so this stride is not human; --knee no-hyperextension forbids it",
            worst.to_degrees()
        );
    }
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
        // Any chain: the first two segments' (zero where the chain has one).
        let dof = s.initial_state.len() / 2;
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
        Columns {
            t: col(&|x| x.t_s),
            theta1: col(&|x| x.state[0]),
            theta2: col(&|x| if dof > 1 { x.state[1] } else { 0.0 }),
            omega1: col(&|x| x.state[dof]),
            omega2: col(&|x| if dof > 1 { x.state[dof + 1] } else { 0.0 }),
            hip: col(&|x| at(&x.torques_nm, 0)),
            knee: col(&|x| at(&x.torques_nm, 1)),
        }
    }
}

/// The torque columns' names: `hip_nm`, `knee_nm` on a two-segment chain (as before
/// joints had names), else `<joint>_nm`.
fn torque_columns(joints: &Joints) -> Vec<String> {
    if joints.len() == 2 {
        return vec!["hip_nm".into(), "knee_nm".into()];
    }
    joints.labels.iter().map(|l| format!("{l}_nm")).collect()
}

/// The stride's samples as CSV, after the meta's `#` lines when given; angles in
/// degrees (columns `_deg`, `_deg_s`) when `degrees`.
fn write_csv(
    w: &mut dyn Write,
    s: &SwingSolution,
    joints: &Joints,
    comments: Option<&str>,
    degrees: bool,
) -> std::io::Result<()> {
    if let Some(c) = comments {
        w.write_all(c.as_bytes())?;
    }
    let (a, r) = if degrees {
        ("deg", "deg_s")
    } else {
        ("rad", "rad_s")
    };
    let dof = joints.len();
    let mut header = vec!["t_s".to_string()];
    header.extend((1..=dof).map(|i| format!("theta{i}_{a}")));
    header.extend((1..=dof).map(|i| format!("omega{i}_{r}")));
    header.extend(torque_columns(joints));
    writeln!(w, "{}", header.join(","))?;
    let angle = |x: f64| if degrees { x.to_degrees() } else { x };
    for x in &s.samples {
        let mut row = vec![x.t_s.to_string()];
        row.extend(x.state.iter().map(|v| angle(*v).to_string()));
        row.extend(x.torques_nm.iter().map(f64::to_string));
        writeln!(w, "{}", row.join(","))?;
    }
    Ok(())
}

/// The stride: (a) the angles over (b) the torques that produce them, one time axis.
fn write_plot(plot: &Path, c: &Context<'_>, s: &SwingSolution, degrees: bool) -> CliResult {
    let cols = Columns::of(s);
    let scale = |v: f64| if degrees { v.to_degrees() } else { v };
    // Every segment's angle: the leg's thigh and shank by name, else theta_i with the
    // joint it hangs from.
    let dof = c.joints.len();
    let angle_curves: Vec<(String, Vec<f64>)> = (0..dof)
        .map(|i| {
            let label = match (dof, i) {
                (2, 0) if c.joints.labels[0] == "hip" => "theta1 (thigh)".to_string(),
                (2, 1) if c.joints.labels[1] == "knee" => "theta2 (shank)".to_string(),
                _ => format!("theta{} (from {})", i + 1, c.joints.labels[i]),
            };
            (label, s.samples.iter().map(|p| scale(p.state[i])).collect())
        })
        .collect();
    let angles: Vec<Series> = angle_curves
        .iter()
        .map(|(label, y)| Series {
            label,
            x: &cols.t,
            y,
        })
        .collect();
    // One curve per actuated joint, by the model's name (`hip torque`, `ankle torque`).
    let curves: Vec<(String, Vec<f64>)> = s
        .joints
        .iter()
        .map(|j| {
            (
                format!("{} torque", c.joints.labels[j.joint]),
                s.samples.iter().map(|p| p.torques_nm[j.joint]).collect(),
            )
        })
        .collect();
    let series: Vec<Series> = curves
        .iter()
        .map(|(label, y)| Series {
            label,
            x: &cols.t,
            y,
        })
        .collect();
    let title = format!(
        "Minimum-effort swing ({}): {:.2} m at {:.0} steps/min, {}",
        c.population,
        c.target.step_length_m,
        c.target.cadence_steps_per_min,
        s.status.name()
    );
    let angle_desc = if degrees {
        "angle [deg]"
    } else {
        "angle [rad]"
    };
    let svg = stacked(
        &title,
        "t [s]",
        ("(a) angles", angle_desc, &angles),
        ("(b) joint torques", "torque [N m]", &series),
    )?;
    write_atomic(plot, svg.as_bytes())
}

/// Writes --animate: the stride looped, with the torque arrows.
fn write_animation<M: Driven>(
    request: &animate::Request,
    leg: &M,
    c: &Context<'_>,
    s: &SwingSolution,
) -> CliResult {
    let mut lengths = vec![0.0; leg.dof()];
    leg.segment_lengths(&mut lengths);
    let names: Vec<String> = match lengths.len() {
        2 => vec!["thigh".into(), "shank".into()],
        n => (1..=n).map(|i| format!("segment{i}")).collect(),
    };
    let title = format!(
        "limb control ({}): minimum-effort stride, {:.2} m at {:.0} steps/min, period {:.4} s",
        c.population, c.target.step_length_m, c.target.cadence_steps_per_min, s.period_s
    );
    animate::write(
        request,
        &animate::control::motion(s, &lengths, &names, title),
    )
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
    initial_state: StateJson,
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
    actuate: String,
    knee_flexion_range_rad: [f64; 2],
    /// Every joint, actuated or not, in the model's words.
    joints: Vec<JointJson>,
    /// The ranges imposed on the joints' relative angles theta_j - theta_(j-1).
    joint_ranges: Vec<RangeJson>,
    /// The leg length of a step (m) and the joint that ends it (`null`: the distal end).
    leg_length_m: f64,
    step_point: Option<String>,
    /// Starts of the solver, and how many distinct optima they reached.
    starts: usize,
    distinct_optima: usize,
    step_length_m: f64,
    cadence_steps_per_min: f64,
    step_definition: &'static str,
    population: &'a str,
    inertia: &'a str,
}

#[derive(Serialize)]
struct JointJson {
    name: String,
    actuated: bool,
    effort_n2m2s: f64,
    peak_nm: f64,
    rms_nm: f64,
    positive_work_j: f64,
    negative_work_j: f64,
}

#[derive(Serialize)]
struct RangeJson {
    name: String,
    lower_rad: f64,
    upper_rad: f64,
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
    /// Each joint's torque by its name (N m).
    torque_nm: BTreeMap<String, Vec<f64>>,
    /// theta3_rad, omega3_rad_s, .. of a longer chain.
    #[serde(flatten)]
    more: BTreeMap<String, Vec<f64>>,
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
        let dof = x.len() / 2;
        let cols = Columns::of(s);
        let labels = &c.joints.labels;
        let mut more_samples = BTreeMap::new();
        for i in 2..dof {
            more_samples.insert(
                format!("theta{}_rad", i + 1),
                s.samples.iter().map(|p| p.state[i]).collect(),
            );
            more_samples.insert(
                format!("omega{}_rad_s", i + 1),
                s.samples.iter().map(|p| p.state[dof + i]).collect(),
            );
        }
        let torque_nm = labels
            .iter()
            .enumerate()
            .map(|(j, l)| {
                (
                    l.clone(),
                    s.samples.iter().map(|p| p.torques_nm[j]).collect(),
                )
            })
            .collect();
        let joints = labels
            .iter()
            .enumerate()
            .map(|(j, l)| {
                let e = s.joints.iter().find(|e| e.joint == j);
                let g = |f: fn(&model_core::control::JointEffort) -> f64| e.map(f).unwrap_or(0.0);
                JointJson {
                    name: l.clone(),
                    actuated: e.is_some(),
                    effort_n2m2s: g(|e| e.effort_n2m2s),
                    peak_nm: g(|e| e.peak_nm),
                    rms_nm: g(|e| e.rms_nm),
                    positive_work_j: g(|e| e.positive_work_j),
                    negative_work_j: g(|e| e.negative_work_j),
                }
            })
            .collect();
        let joint_ranges = c
            .options
            .ranges(dof)
            .iter()
            .map(|r| RangeJson {
                name: labels[r.joint].clone(),
                lower_rad: r.lower_rad,
                upper_rad: r.upper_rad,
            })
            .collect();
        let step_point = c.options.leg_segments.map(|k| labels[k].clone());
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
            initial_state: StateJson::of(x),
            samples: Samples {
                t_s: cols.t,
                theta1_rad: cols.theta1,
                theta2_rad: cols.theta2,
                omega1_rad_s: cols.omega1,
                omega2_rad_s: cols.omega2,
                hip_nm: cols.hip,
                knee_nm: cols.knee,
                torque_nm,
                more: more_samples,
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
            actuate: actuated_names(s, c.joints),
            knee_flexion_range_rad: [s.knee.lower_rad, s.knee.upper_rad],
            step_length_m: c.target.step_length_m,
            cadence_steps_per_min: c.target.cadence_steps_per_min,
            step_definition: c.target.definition.name(),
            population: c.population,
            inertia: c.inertia,
            joints,
            joint_ranges,
            leg_length_m: s.leg_length_m,
            step_point,
            starts: s.starts,
            distinct_optima: s.distinct_optima,
        }
    }
}

/// The actuated joints' names, comma-separated: `hip`, `hip,knee`, `hip,knee,ankle`.
fn actuated_names(s: &SwingSolution, joints: &Joints) -> String {
    s.joints
        .iter()
        .map(|j| joints.labels[j.joint].as_str())
        .collect::<Vec<_>>()
        .join(",")
}

/// The ranges in words: `knee flexion within [0 deg, 90 deg]` for the knee of a
/// two-segment leg (as before), else `knee in [-90 deg, 0 deg], ankle in [60 deg,
/// 120 deg]` of theta_j - theta_(j-1).
fn ranges_text(c: &Context<'_>, s: &SwingSolution) -> String {
    let dof = c.joints.len();
    let ranges = c.options.ranges(dof);
    if dof == 2 && ranges.len() == 1 && ranges[0].joint == 1 {
        return format!(
            "knee flexion within [{:.0} deg, {:.0} deg]",
            s.knee.lower_rad.to_degrees(),
            s.knee.upper_rad.to_degrees()
        );
    }
    if ranges.is_empty() {
        return "no joint ranges".to_string();
    }
    let each: Vec<String> = ranges
        .iter()
        .map(|r| {
            format!(
                "{} in [{:.0} deg, {:.0} deg]",
                c.joints.labels[r.joint],
                r.lower_rad.to_degrees() + 0.0,
                r.upper_rad.to_degrees() + 0.0
            )
        })
        .collect();
    format!("joint ranges (theta_j - theta_(j-1)) {}", each.join(", "))
}

fn render(c: &Context<'_>, s: &SwingSolution) -> String {
    let mut out = format!(
        "Minimum-effort periodic swing: {}, inertia {}, actuated {}, {}\n",
        c.population,
        c.inertia,
        actuated_names(s, c.joints),
        ranges_text(c, s)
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
    let sum = if c.joints.len() == 2 {
        "tau_h^2 + tau_k^2"
    } else {
        "sum_j u_j^2"
    };
    out.push_str(&format!(
        "effort J = int ({sum}) dt = {:.6} N^2 m^2 s\n",
        s.effort_n2m2s
    ));
    for j in &s.joints {
        out.push_str(&format!(
            "{}: effort {:.6} N^2 m^2 s, peak {:.4} N m, RMS {:.4} N m, work +{:.5} J / {:.5} J\n",
            j.name, j.effort_n2m2s, j.peak_nm, j.rms_nm, j.positive_work_j, j.negative_work_j
        ));
    }
    let x = &s.initial_state;
    let dof = x.len() / 2;
    let state: Vec<String> = (0..dof)
        .map(|i| format!("theta{} = {} rad", i + 1, crate::render::fixed(x[i], 6)))
        .chain((0..dof).map(|i| {
            format!(
                "omega{} = {} rad/s",
                i + 1,
                crate::render::fixed(x[dof + i], 6)
            )
        }))
        .collect();
    out.push_str(&format!("initial state: {}\n", state.join(", ")));
    out.push_str(&format!(
        "defect: the torque re-simulated with DOP853 from the initial state departs from the optimised angles by at most {:.3e} rad\n",
        s.defect_rad
    ));
    out.push_str(&format!(
        "solve: {} SQP iterations ({} Clarabel iterations), {:.1} ms; {}, {} intervals\n",
        s.iterations, s.qp_iterations, s.solve_ms, s.discretisation, s.nodes
    ));
    out.push_str(&format!(
        "starts: {} ({} distinct optim{}; the lowest effort kept)\n",
        s.starts,
        s.distinct_optima,
        if s.distinct_optima == 1 { "um" } else { "a" }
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
#[allow(clippy::too_many_arguments)] // the solve's context, each a different kind
fn run_sweep<M: Driven>(
    args: &ControlArgs,
    leg: &M,
    (population, inertia): (&str, &str),
    base: &ControlTarget,
    spec: &SweepSpec,
    options: &ControlOptions,
    meta: &Meta,
    joints: &Joints,
) -> CliResult<i32> {
    let bar = crate::progress::Bar::new(spec.steps as u64, "control sweep", "targets");
    let result = sweep_swing_with_progress(leg, base, spec, options, &mut |done, _| {
        bar.set(done as u64)
    })
    .map_err(control_error)?;
    bar.finish();
    let context = Context {
        population,
        inertia,
        target: base,
        joints,
        options,
    };
    if let Some(out) = &args.out {
        let comments = (!args.no_csv_meta).then(|| meta.csv_comments());
        write_atomic_with(out, |w| {
            if let Some(c) = &comments {
                w.write_all(c.as_bytes())?;
            }
            write_sweep_csv(w, &result)
        })?;
    }
    if let Some(plot) = &args.plot {
        write_sweep_plot(plot, &context, &result)?;
    }
    if args.json {
        let unit = spec.variable.unit();
        print_stdout(&json_with_meta(
            &SweepJson::new(&result, &context, options),
            meta,
            &[
                ("value", unit),
                ("fit_above_passive_frequency", "1"),
                ("sweep_minimum_n2m2s", "N^2 m^2 s"),
            ],
        )?)?;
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
