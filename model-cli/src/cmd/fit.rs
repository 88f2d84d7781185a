//! `limb fit`: the initial state of the swing that produces a target step length and
//! cadence (paper Section 6's gait numbers, `limb gait --swings N`'s definitions), with
//! Clarabel, or the statement that the passive leg cannot reach it and what stops it.
//! Any chain of 1 to 6 segments (issue 22): the unknowns are its 2N initial angles and
//! rates, the target a step length through the step point or the amplitude and period
//! of theta1, the output in the model's segment and joint names.

use crate::cmd::gait::{HalfPeriodName, StepName};
use crate::cmd::run::initial_state_for;
use crate::data::DataArgs;
use crate::error::{CliError, CliResult, EXIT_UNREACHABLE};
use crate::joints::{parse_range, Joints};
use crate::meta::{json_with_meta, Meta};
use crate::model_source::{load, refuse_population_flags, ModelArgs, MODEL_FILE_INERTIA};
use crate::output::print_stdout;
use crate::render::stop_reason;
use crate::state_json::StateJson;
use crate::targets::{self, AmplitudePeriod};
use clap::Args;
use model_core::data::units;
use model_core::gait::fit::{
    fit_chain_with_progress, unknown_names, ChainFitBounds, ChainFitOptions, FitOutcome, FitStatus,
    GaitTarget, Interval, JointRow, JointSense, MAX_SEGMENTS,
};
use model_core::gait::sensitivity::GaitDefinitions;
use model_core::gait::{HalfPeriodDefinition, StepDefinition};
use model_core::Dynamics;
use serde::Serialize;

/// Arguments of `limb fit`.
#[derive(Args, Debug)]
pub struct FitArgs {
    /// Target step length, with unit (e.g. 0.30m, 30cm), measured at the step point;
    /// with --cadence, or give --amplitude and --period instead.
    #[arg(long, allow_hyphen_values = true)]
    pub step_length: Option<String>,
    /// Target cadence, with unit (e.g. 84/min, 5040/h).
    #[arg(long, allow_hyphen_values = true)]
    pub cadence: Option<String>,
    /// Target amplitude A of theta1, with unit (e.g. 20deg), above 0 and below 45 deg:
    /// the generic target, with --period, instead of --step-length and --cadence (the
    /// paper's step L_leg sin(2A)).
    #[arg(long, allow_hyphen_values = true)]
    pub amplitude: Option<String>,
    /// Target period T of the stride (two steps), with unit (e.g. 1.1s), with --amplitude.
    #[arg(long, allow_hyphen_values = true)]
    pub period: Option<String>,
    /// The joint that ends the leg of a step (L_leg is the summed length of the
    /// segments above it; the chord and ankle steps follow it); overrides the model's
    /// `step_point`; default the distal end of the last segment.
    #[arg(long, value_name = "JOINT")]
    pub step_point: Option<String>,
    /// Population of Table 1 (or of --data).
    #[arg(long, default_value = "bulgarian")]
    pub population: String,
    #[command(flatten)]
    pub data: DataArgs,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Start (and, for unknowns not in --free, the fixed value) of theta1, with unit.
    #[arg(long, default_value = "15deg", allow_hyphen_values = true)]
    pub theta1: String,
    /// Start of theta2 (absolute angle of the shank), with unit.
    #[arg(long, default_value = "10deg", allow_hyphen_values = true)]
    pub theta2: String,
    /// Start of omega1, with unit.
    #[arg(long, default_value = "0rad/s", allow_hyphen_values = true)]
    pub omega1: String,
    /// Start of omega2, with unit.
    #[arg(long, default_value = "0rad/s", allow_hyphen_values = true)]
    pub omega2: String,
    /// Start of every segment's angle as a list, proximal first, e.g. 15deg,10deg, or
    /// 15deg,10deg,0deg for a three-segment --model (instead of --theta1/--theta2;
    /// default every segment at 15deg on a chain of other than two).
    #[arg(long, value_name = "ANGLES", allow_hyphen_values = true, conflicts_with_all = ["theta1", "theta2"])]
    pub theta: Option<String>,
    /// Start of every segment's rate as a list, e.g. 0rad/s,0rad/s (instead of
    /// --omega1/--omega2; default 0 rad/s each).
    #[arg(long, value_name = "RATES", allow_hyphen_values = true, conflicts_with_all = ["omega1", "omega2"])]
    pub omega: Option<String>,
    /// Override a bound: NAME=LOW..HIGH with units, NAME one of theta1..thetaN,
    /// omega1..omegaN (N the model's segments) or knee (the flexion theta1 - theta2 of
    /// the joint named knee). Repeatable. Defaults (Table 2): theta1 -20deg..30deg,
    /// theta2 -90deg..30deg (on a chain whose second joint is the knee), any other
    /// theta -90deg..90deg, omega -5rad/s..5rad/s, knee 0deg..70deg.
    #[arg(long, value_name = "NAME=LOW..HIGH", allow_hyphen_values = true)]
    pub bound: Vec<String>,
    /// Range of a joint's relative angle theta_j - theta_(j-1) at the start, by the
    /// model's joint name, e.g. ankle=60deg..120deg; repeatable; overrides the model
    /// file's `range` (and, on the knee, the default knee bound).
    #[arg(long, value_name = "JOINT=LOW..HIGH", allow_hyphen_values = true)]
    pub range: Vec<String>,
    /// Unknowns to fit, comma-separated, from theta1..thetaN and omega1..omegaN (default
    /// all 2N); the others keep their start values.
    #[arg(long, value_delimiter = ',')]
    pub free: Option<Vec<String>>,
    /// Reached when both relative residuals are below this.
    #[arg(long, default_value_t = 1e-6)]
    pub tol: f64,
    /// Average the gait numbers over the first N complete swings.
    #[arg(long, default_value_t = 4)]
    pub swings: usize,
    /// Number of starts: the given start plus a deterministic spread over the box, run on all cores.
    #[arg(long, default_value_t = 8)]
    pub starts: usize,
    /// Knee policy of the motion, as in `limb simulate` (`ignore` has exact gradients;
    /// `stop` and `lock` use central differences of the simulated gait numbers).
    #[arg(long, value_enum, default_value = "ignore")]
    pub knee: crate::cmd::run::KneeName,
    /// Step-length definition.
    #[arg(long, value_enum, default_value = "paper")]
    pub step_definition: StepName,
    /// Definition of T1/2.
    #[arg(long, value_enum, default_value = "swings")]
    pub half_period: HalfPeriodName,
    /// Print JSON instead of a report.
    #[arg(long)]
    pub json: bool,
}

/// The chain a fit runs on, in the model's words.
struct Chain<'a> {
    /// The joints (one per segment, proximal first), their declared ranges and the
    /// step point.
    joints: &'a Joints,
    /// The segments' names, proximal first.
    segments: &'a [String],
    /// The segments' lengths (m).
    lengths: Vec<f64>,
}

impl Chain<'_> {
    fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The joint that the Table 2 knee bound and `--bound knee=` act on: the joint
    /// named `knee`, or the second joint of a two-segment chain.
    fn knee(&self) -> Option<usize> {
        self.joints
            .labels
            .iter()
            .position(|l| l == "knee")
            .or((self.dof() == 2).then_some(1))
    }

    /// `theta3 (foot)`: an unknown's name with its segment's, on a chain of other than
    /// two segments (the two-segment report keeps its words).
    fn unknown_label(&self, name: &str) -> String {
        let segment = name
            .trim_start_matches(|c: char| c.is_ascii_alphabetic())
            .parse::<usize>()
            .ok()
            .and_then(|i| self.segments.get(i.wrapping_sub(1)));
        match segment {
            Some(seg) if self.dof() != 2 => format!("{name} ({seg})"),
            _ => name.to_string(),
        }
    }
}

// `!(lo < hi)` on purpose: NaN bounds are refused too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn parse_bound(spec: &str, bounds: &mut ChainFitBounds, chain: &Chain<'_>) -> CliResult {
    let names = unknown_names(chain.dof());
    let allowed = format!("{}, knee", names.join(", "));
    let (name, range) = spec.split_once('=').ok_or_else(|| {
        CliError::input(format!(
            "--bound {spec}: expected NAME=LOW..HIGH, e.g. theta1=-10deg..25deg"
        ))
    })?;
    let (lo, hi) = range.split_once("..").ok_or_else(|| {
        CliError::input(format!(
            "--bound {spec}: expected LOW..HIGH, e.g. -10deg..25deg"
        ))
    })?;
    let parse = |s: &str| -> CliResult<f64> {
        if name.starts_with("omega") {
            units::parse_angular_velocity(s)
        } else {
            units::parse_angle(s)
        }
        .map_err(|e| CliError::input(format!("--bound {spec}: {e}")))
    };
    let interval = Interval {
        lower: parse(lo)?,
        upper: parse(hi)?,
    };
    if !(interval.lower < interval.upper) {
        return Err(CliError::input(format!(
            "--bound {spec}: the range is empty or inverted (LOW must be below HIGH)"
        )));
    }
    match name {
        "knee" => match chain.knee() {
            Some(joint) => bounds.set_row(JointRow {
                name: "knee".to_string(),
                joint,
                sense: JointSense::Flexion,
                range: interval,
            }),
            None => {
                return Err(CliError::input(format!(
                    "--bound {spec}: this model has no joint named `knee` (its joints are {}); bound a joint's relative angle with --range JOINT=LOW..HIGH; allowed names: {}",
                    chain.joints.names_text(),
                    names.join(", ")
                )))
            }
        },
        _ => match names.iter().position(|u| u == name) {
            Some(i) => bounds.unknowns[i] = interval,
            None => {
                return Err(CliError::input(format!(
                    "--bound {spec}: unknown name `{name}`; allowed: {allowed}"
                )))
            }
        },
    }
    Ok(())
}

/// The bounds of a fit on `chain`: Table 2's defaults, the model's joint ranges, each
/// `--range`, then each `--bound`.
fn parse_bounds(args: &FitArgs, chain: &Chain<'_>) -> CliResult<ChainFitBounds> {
    let mut bounds = ChainFitBounds::table2(chain.dof(), chain.knee());
    let relative = |joint: usize, (lower, upper): (f64, f64)| JointRow {
        name: chain.joints.labels[joint].clone(),
        joint,
        sense: JointSense::Relative,
        range: Interval { lower, upper },
    };
    for (joint, range) in chain.joints.ranges.iter().enumerate() {
        if let (Some(range), true) = (range, joint > 0) {
            bounds.set_row(relative(joint, *range));
        }
    }
    for spec in &args.range {
        let (joint, range) = parse_range(spec, chain.joints)?;
        if joint == 0 {
            return Err(CliError::input(format!(
                "--range {spec}: the first joint's angle is theta1 itself; bound it with --bound theta1=LOW..HIGH"
            )));
        }
        bounds.set_row(relative(joint, range));
    }
    for b in &args.bound {
        parse_bound(b, &mut bounds, chain)?;
    }
    Ok(bounds)
}

/// The JSON of `limb fit --json`: the contract's fields, then the rest.
#[derive(Serialize)]
struct FitJson<'a> {
    status: FitStatus,
    initial_state: StateJson,
    achieved: Achieved,
    residuals: Residuals,
    iterations: usize,
    solve_ms: f64,
    target: &'a GaitTarget,
    trajectory_integrations: usize,
    total_iterations: usize,
    starts: usize,
    starts_reached: usize,
    termination: String,
    blocking: &'a [model_core::gait::fit::Blocking],
    hyperextension_fraction: f64,
    warnings: &'a [String],
    population: &'a str,
    inertia: &'a str,
    swings: usize,
    /// The fitted state by the model's segment names.
    segments: Vec<SegmentState>,
    /// The leg length of a step (m) and the joint that ends it (`null`: the distal end).
    leg_length_m: f64,
    step_point: Option<String>,
    /// The amplitude and period asked for, when the target was given so.
    #[serde(skip_serializing_if = "Option::is_none")]
    target_amplitude: Option<AmplitudeJson>,
    /// The rows on joint angles the fit kept within their ranges (rad).
    joint_rows: Vec<RowJson<'a>>,
}

#[derive(Serialize)]
struct SegmentState {
    name: String,
    joint: String,
    theta_rad: f64,
    omega_rad_s: f64,
}

#[derive(Serialize)]
struct AmplitudeJson {
    amplitude_rad: f64,
    period_s: f64,
}

#[derive(Serialize)]
struct RowJson<'a> {
    name: &'a str,
    joint: &'a str,
    sense: JointSense,
    lower_rad: f64,
    upper_rad: f64,
}

#[derive(Serialize)]
struct Achieved {
    step_length_m: f64,
    cadence_steps_per_min: f64,
    half_period_s: f64,
    speed_m_s: f64,
    /// The amplitude A of theta1 (rad) and the period 2 T1/2 (s).
    theta1_max_rad: f64,
    period_s: f64,
}

#[derive(Serialize)]
struct Residuals {
    step_length: f64,
    cadence: f64,
}

/// What a fit was asked for, in the user's words.
struct Asked {
    target: GaitTarget,
    /// `--amplitude --period`, if the target was given so.
    amplitude: Option<AmplitudePeriod>,
    /// The step point's segment (`None`: the distal end) and L_leg (m).
    leg_segments: Option<usize>,
    leg_m: f64,
}

/// Runs the command; returns the exit code (0 reached, 3 unreachable).
pub fn run(args: &FitArgs) -> CliResult<i32> {
    match &args.model.model {
        None => {
            let leg = args.data.leg_for(&args.population)?;
            let population = if args.data.height.is_some() {
                "individual".to_string()
            } else {
                args.population.clone()
            };
            let joints = Joints::paper_leg();
            let segments = ["thigh".to_string(), "shank".to_string()];
            fit_on(
                args,
                &leg,
                &joints,
                &segments,
                &population,
                args.data.inertia.as_str(),
            )
        }
        Some(model) => {
            refuse_population_flags()?;
            let loaded = load(model)?;
            let d = &loaded.description;
            if !(1..=MAX_SEGMENTS).contains(&d.dof()) {
                return Err(CliError::input(format!(
                    "limb fit takes a chain of 1 to {MAX_SEGMENTS} segments; model `{}` ({}) has {}",
                    d.name,
                    d.origin,
                    d.dof()
                )));
            }
            fit_on(
                args,
                &loaded.model,
                &d.joints(),
                &d.segment_names,
                &d.name,
                MODEL_FILE_INERTIA,
            )
        }
    }
}

/// The fit on one chain, from the arguments to the report.
fn fit_on<D: Dynamics + Sync>(
    args: &FitArgs,
    model: &D,
    joints: &Joints,
    segments: &[String],
    population: &str,
    inertia: &str,
) -> CliResult<i32> {
    let mut lengths = vec![0.0; model.dof()];
    model.segment_lengths(&mut lengths);
    let chain = Chain {
        joints,
        segments,
        lengths,
    };
    let dof = chain.dof();
    let asked = parse_target(args, &chain)?;
    let bounds = parse_bounds(args, &chain)?;
    let free = parse_free(args.free.as_deref(), dof)?;
    if dof != 2 && args.knee.policy() != model_core::simulate::KneePolicy::Ignore {
        return Err(CliError::input(format!(
            "--knee {}: a knee stop or lock in limb fit needs a chain of two segments; this model has {dof}, so its fit runs with the joints free (--knee ignore)",
            args.knee.policy().as_str()
        )));
    }
    let start = initial_state_for(
        dof,
        args.theta.as_deref(),
        args.omega.as_deref(),
        [&args.theta1, &args.theta2, &args.omega1, &args.omega2],
    )?;
    let options = fit_options(args, free, asked.leg_segments);
    let outcome = fit_of(model, &asked.target, &start, &bounds, &options, dof)?;
    if args.json {
        let json = FitJson::new(
            &outcome,
            &asked,
            &bounds,
            &chain,
            population,
            inertia,
            args.swings,
        );
        let meta = Meta::new()
            .with(
                "model",
                serde_json::json!({"name": population, "inertia": inertia}),
            )
            .with(
                "start",
                serde_json::json!({"theta_rad": &start[..dof], "omega_rad_s": &start[dof..]}),
            )
            .with(
                "solver",
                serde_json::json!({
                    "method": "trust region",
                    "tolerance": options.tolerance,
                    "starts": options.starts,
                    "max_iterations": options.max_iterations,
                    "swings": options.swings,
                    "knee": options.knee.as_str(),
                }),
            );
        let meta = if dof == 2 && asked.leg_segments.is_none() {
            meta
        } else {
            meta.with(
                "chain",
                serde_json::json!({
                    "segments": chain.segments,
                    "joints": chain.joints.labels,
                    "step_point": asked.leg_segments.map(|k| &chain.joints.labels[k]),
                }),
            )
        };
        print_stdout(&json_with_meta(&json, &meta, &[])?)?;
    } else {
        print_stdout(&render(
            population, inertia, &asked, &chain, &options, &outcome,
        ))?;
    }
    Ok(match outcome.status {
        FitStatus::Reached => 0,
        FitStatus::Unreachable => EXIT_UNREACHABLE,
    })
}

/// The fit of `leg`, its errors as bad input (exit 2) or a failure (exit 1).
fn fit_of<D: Dynamics + Sync>(
    leg: &D,
    target: &GaitTarget,
    start: &[f64],
    bounds: &ChainFitBounds,
    options: &ChainFitOptions,
    dof: usize,
) -> CliResult<FitOutcome<Vec<f64>>> {
    let bar = start_progress(options.starts);
    let fit = fit_chain_with_progress(leg, target, start, bounds, options, |done, _| {
        bar.set(done as u64)
    });
    bar.finish();
    fit.map_err(|e| match &e {
        model_core::gait::fit::FitError::InvalidInput { field, .. } => match flag_of(field, dof) {
            Some(flag) => CliError::input(format!("{flag}: {e}")),
            None => CliError::input(e.to_string()),
        },
        other => CliError::failure(other.to_string()),
    })
}

/// A progress bar of the fit's starts on stderr (see [`crate::progress`]); none for a
/// single start, which has no count to show, nor for a count the fit refuses.
fn start_progress(starts: usize) -> crate::progress::Bar {
    if !(2..=model_core::gait::fit::MAX_STARTS).contains(&starts) {
        return crate::progress::Bar::none();
    }
    crate::progress::Bar::new(starts as u64, "fitting the swing", "starts")
}

/// The flag behind a field the fit names in its errors, if it has one, on a chain of
/// `dof` segments (`--theta1` on the two-segment leg, `--theta` on another).
fn flag_of(field: &str, dof: usize) -> Option<String> {
    Some(
        match field {
            "step length (m)" => "--step-length",
            "cadence (steps/min)" => "--cadence",
            "swings" => "--swings",
            "starts" => "--starts",
            "tol" => "--tol",
            "free" => "--free",
            "step point" => "--step-point",
            "knee policy" => "--knee",
            f if f.starts_with("bound ") => "--bound",
            f if f.ends_with(" (fixed)") => {
                let name = f.trim_end_matches(" (fixed)");
                return Some(if dof == 2 {
                    format!("--{name}")
                } else if name.starts_with("omega") {
                    "--omega".to_string()
                } else {
                    "--theta".to_string()
                });
            }
            _ => return None,
        }
        .to_string(),
    )
}

/// The target of `--step-length` (m) and `--cadence` (steps/min), or of `--amplitude`
/// and `--period` through the paper's step L_leg sin(2A), with the step point.
fn parse_target(args: &FitArgs, chain: &Chain<'_>) -> CliResult<Asked> {
    let leg_segments = chain
        .joints
        .step_point_segment(args.step_point.as_deref())?;
    let leg_m = targets::leg_length(&chain.lengths, leg_segments);
    let amplitude = targets::parse_amplitude_period(
        args.amplitude.as_deref(),
        args.period.as_deref(),
        &[
            ("--step-length", args.step_length.is_some()),
            ("--cadence", args.cadence.is_some()),
        ],
    )?;
    let target = match (&amplitude, &args.step_length, &args.cadence) {
        (Some(ap), _, _) => {
            if ap.amplitude_rad >= std::f64::consts::FRAC_PI_4 {
                return Err(CliError::input(format!(
                    "--amplitude {}: limb fit reaches the amplitude through the paper's step L_leg sin(2A), which turns back at 45 deg; allowed: above 0 and below 45 deg",
                    args.amplitude.as_deref().unwrap_or_default()
                )));
            }
            if crate::given::was_given("step_definition") && args.step_definition != StepName::Paper {
                return Err(CliError::input(
                    "--step-definition cannot be given with --amplitude and --period: the amplitude is fitted through the paper's step L_leg sin(2A)",
                ));
            }
            ap.gait_target(leg_m)
        }
        (None, Some(step), Some(cadence)) => GaitTarget {
            step_length_m: units::parse_length(step)
                .map_err(|e| CliError::input(format!("--step-length: {e}")))?,
            cadence_steps_per_min: units::per_s_to_per_min(
                units::parse_cadence(cadence)
                    .map_err(|e| CliError::input(format!("--cadence: {e}")))?,
            ),
        },
        (None, _, _) => {
            return Err(CliError::input(
                "limb fit needs a target: --step-length and --cadence (e.g. --step-length 0.6m --cadence 100/min), or --amplitude and --period (e.g. --amplitude 20deg --period 1.1s)",
            ))
        }
    };
    Ok(Asked {
        target,
        amplitude,
        leg_segments,
        leg_m,
    })
}

/// The free flags of `--free` (names theta1..thetaN, omega1..omegaN of a chain of
/// `dof` segments); all 2N when it is absent.
fn parse_free(names: Option<&[String]>, dof: usize) -> CliResult<Vec<bool>> {
    let Some(names) = names else {
        return Ok(vec![true; 2 * dof]);
    };
    let unknowns = unknown_names(dof);
    let mut free = vec![false; 2 * dof];
    for n in names {
        let i = unknowns.iter().position(|u| u == n).ok_or_else(|| {
            CliError::input(format!(
                "--free: unknown name `{n}`; allowed: {}",
                unknowns.join(", ")
            ))
        })?;
        if free[i] {
            return Err(CliError::input(format!("--free: `{n}` is named twice")));
        }
        free[i] = true;
    }
    Ok(free)
}

/// The fit's options from the arguments: swings, definitions, tolerance, starts, knee,
/// the step point.
fn fit_options(args: &FitArgs, free: Vec<bool>, leg_segments: Option<usize>) -> ChainFitOptions {
    let defaults = ChainFitOptions::for_chain(free.len() / 2);
    ChainFitOptions {
        swings: args.swings,
        definitions: GaitDefinitions {
            half_period: match args.half_period {
                HalfPeriodName::Swings => HalfPeriodDefinition::Swings,
                HalfPeriodName::ZeroCrossings => HalfPeriodDefinition::ZeroCrossings,
            },
            step: match args.step_definition {
                StepName::Paper => StepDefinition::Paper,
                StepName::Chord => StepDefinition::Chord,
                StepName::Ankle => StepDefinition::Ankle,
            },
        },
        leg_segments,
        free,
        tolerance: args.tol,
        starts: args.starts,
        knee: args.knee.policy(),
        ..defaults
    }
}

impl<'a> FitJson<'a> {
    /// The JSON of an outcome on `chain`, for `population` and `inertia`, averaged over
    /// `swings`.
    fn new(
        outcome: &'a FitOutcome<Vec<f64>>,
        asked: &'a Asked,
        bounds: &'a ChainFitBounds,
        chain: &'a Chain<'a>,
        population: &'a str,
        inertia: &'a str,
        swings: usize,
    ) -> Self {
        let x = &outcome.initial_state;
        let dof = chain.dof();
        FitJson {
            status: outcome.status,
            initial_state: StateJson::of(x),
            achieved: Achieved {
                step_length_m: outcome.achieved.step_length_m,
                cadence_steps_per_min: outcome.achieved.cadence_steps_per_min,
                half_period_s: outcome.achieved.half_period_s,
                speed_m_s: outcome.achieved.speed_m_s,
                theta1_max_rad: outcome.achieved.theta1_max_rad,
                period_s: 2.0 * outcome.achieved.half_period_s,
            },
            residuals: Residuals {
                step_length: outcome.residual_step_length,
                cadence: outcome.residual_cadence,
            },
            iterations: outcome.iterations,
            solve_ms: outcome.solve_ms,
            target: &asked.target,
            trajectory_integrations: outcome.integrations,
            total_iterations: outcome.total_iterations,
            starts: outcome.starts,
            starts_reached: outcome.starts_reached,
            // The JSON contract keeps the variant's Debug name (e.g. `Converged`).
            termination: format!("{:?}", outcome.termination),
            blocking: &outcome.blocking,
            hyperextension_fraction: outcome.hyperextension_fraction,
            warnings: &outcome.warnings,
            population,
            inertia,
            swings,
            segments: (0..dof)
                .map(|i| SegmentState {
                    name: chain.segments[i].clone(),
                    joint: chain.joints.labels[i].clone(),
                    theta_rad: x[i],
                    omega_rad_s: x[dof + i],
                })
                .collect(),
            leg_length_m: asked.leg_m,
            step_point: asked.leg_segments.map(|k| chain.joints.labels[k].clone()),
            target_amplitude: asked.amplitude.map(|a| AmplitudeJson {
                amplitude_rad: a.amplitude_rad,
                period_s: a.period_s,
            }),
            joint_rows: bounds
                .rows
                .iter()
                .map(|r| RowJson {
                    name: &r.name,
                    joint: &chain.joints.labels[r.joint],
                    sense: r.sense,
                    lower_rad: r.range.lower,
                    upper_rad: r.range.upper,
                })
                .collect(),
        }
    }
}

/// The target line: the step and cadence, and the amplitude and period when asked so;
/// on a chain of other than two segments (or with a step point) the leg of a step.
fn target_text(asked: &Asked, chain: &Chain<'_>) -> String {
    let t = &asked.target;
    let mut s = match &asked.amplitude {
        Some(a) => format!(
            "target: amplitude A {:.3} deg, period T {:.4} s: step length {:.4} m (L_leg sin 2A), cadence {:.3} steps/min ({:.0} steps/h)",
            a.amplitude_rad.to_degrees(),
            a.period_s,
            t.step_length_m,
            t.cadence_steps_per_min,
            units::per_min_to_per_h(t.cadence_steps_per_min)
        ),
        None => format!(
            "target: step length {:.4} m, cadence {:.3} steps/min ({:.0} steps/h)",
            t.step_length_m,
            t.cadence_steps_per_min,
            units::per_min_to_per_h(t.cadence_steps_per_min)
        ),
    };
    if chain.dof() != 2 || asked.leg_segments.is_some() {
        let k = asked.leg_segments.unwrap_or(chain.dof());
        let end = match asked.leg_segments {
            Some(k) => format!("the {}", chain.joints.labels[k]),
            None => format!("the distal end of the {}", chain.segments[chain.dof() - 1]),
        };
        s.push_str(&format!(
            "\nleg of a step: {} to {end}, L_leg = {:.4} m",
            chain.segments[..k].join(", "),
            asked.leg_m
        ));
    }
    s
}

/// The initial-state line: the two-segment leg's as it always was, a longer or shorter
/// chain's by segment name.
fn state_text(x: &[f64], chain: &Chain<'_>) -> String {
    use crate::render::fixed;
    let dof = chain.dof();
    if dof == 2 {
        return format!(
            "initial state: theta1 = {} rad ({} deg), theta2 = {} rad ({} deg), omega1 = {} rad/s, omega2 = {} rad/s\n",
            fixed(x[0], 6),
            fixed(x[0].to_degrees(), 3),
            fixed(x[1], 6),
            fixed(x[1].to_degrees(), 3),
            fixed(x[2], 6),
            fixed(x[3], 6)
        );
    }
    let mut s = "initial state:\n".to_string();
    for i in 0..dof {
        s.push_str(&format!(
            "  {}: theta{} = {} rad ({} deg), omega{} = {} rad/s\n",
            chain.segments[i],
            i + 1,
            fixed(x[i], 6),
            fixed(x[i].to_degrees(), 3),
            i + 1,
            fixed(x[dof + i], 6)
        ));
    }
    s
}

fn render(
    population: &str,
    inertia: &str,
    asked: &Asked,
    chain: &Chain<'_>,
    options: &ChainFitOptions,
    o: &FitOutcome<Vec<f64>>,
) -> String {
    let a = &o.achieved;
    let mut s = format!(
        "Fit of the swing's initial state: {population}, inertia {inertia}, gait over the first {} swings\n{}\n\n",
        options.swings,
        target_text(asked, chain)
    );
    match o.status {
        FitStatus::Reached => s.push_str(&format!("status: reached (both relative residuals below {:e})\n", options.tolerance)),
        FitStatus::Unreachable => s.push_str(&format!("status: unreachable: the passive leg does not make this gait within the bounds; the closest gait found is below ({})\n", stop_reason(&o.termination))),
    }
    s.push_str(&state_text(&o.initial_state, chain));
    s.push_str(&format!(
        "achieved: step length {:.6} m (relative residual {:+.2e}), cadence {:.4} steps/min (relative residual {:+.2e}), T1/2 {:.5} s, speed {:.4} m/s ({:.3} km/h)\n",
        a.step_length_m, o.residual_step_length, a.cadence_steps_per_min, o.residual_cadence, a.half_period_s, a.speed_m_s, a.speed_km_h
    ));
    if asked.amplitude.is_some() {
        s.push_str(&format!(
            "achieved: amplitude A {:.3} deg, period T {:.5} s\n",
            a.theta1_max_rad.to_degrees(),
            2.0 * a.half_period_s
        ));
    }
    if o.status == FitStatus::Unreachable {
        if o.blocking.is_empty() {
            s.push_str("blocked by: no bound or knee row is active; the fit stops at a local minimum of the mismatch (or a jump of the gait numbers where swings merge differently)\n");
        } else {
            for b in &o.blocking {
                let (v, unit) = if b.name.starts_with("omega") {
                    (b.value, "rad/s")
                } else {
                    (b.value.to_degrees(), "deg")
                };
                s.push_str(&format!(
                    "blocked by: {} at its {} bound {:.3} {unit} (multiplier {:.2e})\n",
                    chain.unknown_label(&b.name),
                    b.side,
                    v,
                    b.multiplier
                ));
            }
        }
    }
    s.push_str(&format!(
        "work: {} iterations (best start), {} over {} starts ({} reached), {} trajectory integrations, {:.1} ms\n",
        o.iterations,
        o.total_iterations,
        o.starts,
        o.starts_reached,
        o.integrations,
        o.solve_ms,
    ));
    // theta2 > theta1 is the knee's hyperextension only where joint 1 is the knee.
    if chain.knee() == Some(1) {
        s.push_str(&format!(
            "knee hyperextended (theta2 > theta1) {:.1} % of the fitted motion\n",
            100.0 * o.hyperextension_fraction
        ));
    }
    for w in &o.warnings {
        s.push_str(&format!("warning: {w}\n"));
    }
    s
}
