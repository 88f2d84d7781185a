//! `limb fit`: the initial state of the swing that produces a target step length and
//! cadence (paper Section 6's gait numbers, `limb gait --swings N`'s definitions), with
//! Clarabel, or the statement that the passive leg cannot reach it and what stops it.

use crate::cmd::gait::{HalfPeriodName, StepName};
use crate::cmd::run::initial_state_for;
use crate::data::DataArgs;
use crate::error::{CliError, CliResult, EXIT_UNREACHABLE};
use crate::meta::{json_with_meta, Meta};
use crate::model_source::{load, refuse_population_flags, ModelArgs, MODEL_FILE_INERTIA};
use crate::output::print_stdout;
use crate::render::stop_reason;
use crate::state_json::StateJson;
use clap::Args;
use model_core::data::units;
use model_core::gait::fit::{
    fit_gait_with_progress, FitBounds, FitOptions, FitOutcome, FitStatus, GaitTarget, Interval,
    UNKNOWNS,
};
use model_core::gait::sensitivity::GaitDefinitions;
use model_core::gait::{HalfPeriodDefinition, StepDefinition};
use model_core::Dynamics;
use serde::Serialize;

/// Arguments of `limb fit`.
#[derive(Args, Debug)]
pub struct FitArgs {
    /// Target step length, with unit (e.g. 0.30m, 30cm).
    #[arg(long)]
    pub step_length: String,
    /// Target cadence, with unit (e.g. 84/min, 5040/h).
    #[arg(long)]
    pub cadence: String,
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
    /// Start of both angles as a list, e.g. 15deg,10deg (instead of --theta1/--theta2).
    #[arg(long, value_name = "ANGLES", allow_hyphen_values = true, conflicts_with_all = ["theta1", "theta2"])]
    pub theta: Option<String>,
    /// Start of both rates as a list, e.g. 0rad/s,0rad/s (instead of --omega1/--omega2).
    #[arg(long, value_name = "RATES", allow_hyphen_values = true, conflicts_with_all = ["omega1", "omega2"])]
    pub omega: Option<String>,
    /// Override a bound: NAME=LOW..HIGH with units, NAME one of theta1, theta2, omega1,
    /// omega2, knee (the flexion theta1 - theta2). Repeatable. Defaults (Table 2):
    /// theta1 -20deg..30deg, theta2 -90deg..30deg, omega -5rad/s..5rad/s, knee 0deg..70deg.
    #[arg(long, value_name = "NAME=LOW..HIGH", allow_hyphen_values = true)]
    pub bound: Vec<String>,
    /// Unknowns to fit, comma-separated (default all four); the others keep their start values.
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

// `!(lo < hi)` on purpose: NaN bounds are refused too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn parse_bound(spec: &str, bounds: &mut FitBounds) -> CliResult {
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
        match name {
            "omega1" | "omega2" => units::parse_angular_velocity(s),
            _ => units::parse_angle(s),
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
        "knee" => bounds.knee = interval,
        _ => match UNKNOWNS.iter().position(|u| *u == name) {
            Some(i) => bounds.unknowns[i] = interval,
            None => return Err(CliError::input(format!("--bound {spec}: unknown name `{name}`; allowed: theta1, theta2, omega1, omega2, knee"))),
        },
    }
    Ok(())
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
}

#[derive(Serialize)]
struct Achieved {
    step_length_m: f64,
    cadence_steps_per_min: f64,
    half_period_s: f64,
    speed_m_s: f64,
}

#[derive(Serialize)]
struct Residuals {
    step_length: f64,
    cadence: f64,
}

/// Runs the command; returns the exit code (0 reached, 3 unreachable).
pub fn run(args: &FitArgs) -> CliResult<i32> {
    let target = parse_target(args)?;
    let mut bounds = FitBounds::default();
    for b in &args.bound {
        parse_bound(b, &mut bounds)?;
    }
    let free = parse_free(args.free.as_deref())?;
    let start = initial_state_for(
        2,
        args.theta.as_deref(),
        args.omega.as_deref(),
        [&args.theta1, &args.theta2, &args.omega1, &args.omega2],
    )?;
    let start = [start[0], start[1], start[2], start[3]];
    let options = fit_options(args, free);
    let (outcome, population, inertia) = match &args.model.model {
        None => {
            let leg = args.data.leg_for(&args.population)?;
            let population = if args.data.height.is_some() {
                "individual".to_string()
            } else {
                args.population.clone()
            };
            let outcome = fit_of(&leg, &target, &start, &bounds, &options)?;
            (outcome, population, args.data.inertia.as_str())
        }
        Some(model) => {
            refuse_population_flags()?;
            let loaded = load(model)?;
            // The fit's unknowns and bounds are those of a two-segment leg.
            loaded.description.require_segments(2, "limb fit")?;
            let outcome = fit_of(&loaded.model, &target, &start, &bounds, &options)?;
            (outcome, loaded.description.name.clone(), MODEL_FILE_INERTIA)
        }
    };
    let population = population.as_str();
    if args.json {
        let json = FitJson::new(&outcome, &target, population, inertia, args.swings);
        let meta = Meta::new()
            .with(
                "model",
                serde_json::json!({"name": population, "inertia": inertia}),
            )
            .with(
                "start",
                serde_json::json!({"theta_rad": &start[..2], "omega_rad_s": &start[2..]}),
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
        print_stdout(&json_with_meta(&json, &meta, &[])?)?;
    } else {
        print_stdout(&render(population, inertia, &target, &options, &outcome))?;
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
    start: &[f64; 4],
    bounds: &FitBounds,
    options: &FitOptions,
) -> CliResult<FitOutcome> {
    let bar = start_progress(options.starts);
    let fit = fit_gait_with_progress(leg, target, start, bounds, options, |done, _| {
        bar.set(done as u64)
    });
    bar.finish();
    fit.map_err(|e| match &e {
        model_core::gait::fit::FitError::InvalidInput { field, .. } => match flag_of(field) {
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

/// The flag behind a field the fit names in its errors, if it has one.
fn flag_of(field: &str) -> Option<&'static str> {
    Some(match field {
        "step length (m)" => "--step-length",
        "cadence (steps/min)" => "--cadence",
        "swings" => "--swings",
        "starts" => "--starts",
        "tol" => "--tol",
        "free" => "--free",
        f if f.starts_with("bound ") => "--bound",
        "theta1 (fixed)" => "--theta1",
        "theta2 (fixed)" => "--theta2",
        "omega1 (fixed)" => "--omega1",
        "omega2 (fixed)" => "--omega2",
        _ => return None,
    })
}

/// The target of `--step-length` (m) and `--cadence` (steps/min).
fn parse_target(args: &FitArgs) -> CliResult<GaitTarget> {
    let step = units::parse_length(&args.step_length)
        .map_err(|e| CliError::input(format!("--step-length: {e}")))?;
    let cadence = units::per_s_to_per_min(
        units::parse_cadence(&args.cadence)
            .map_err(|e| CliError::input(format!("--cadence: {e}")))?,
    );
    Ok(GaitTarget {
        step_length_m: step,
        cadence_steps_per_min: cadence,
    })
}

/// The free flags of `--free` (names from [`UNKNOWNS`]); all four when it is absent.
fn parse_free(names: Option<&[String]>) -> CliResult<[bool; 4]> {
    let Some(names) = names else {
        return Ok([true; 4]);
    };
    let mut free = [false; 4];
    for n in names {
        let i = UNKNOWNS.iter().position(|u| u == n).ok_or_else(|| {
            CliError::input(format!(
                "--free: unknown name `{n}`; allowed: theta1, theta2, omega1, omega2"
            ))
        })?;
        if free[i] {
            return Err(CliError::input(format!("--free: `{n}` is named twice")));
        }
        free[i] = true;
    }
    Ok(free)
}

/// The fit's options from the arguments: swings, definitions, tolerance, starts, knee.
fn fit_options(args: &FitArgs, free: [bool; 4]) -> FitOptions {
    FitOptions {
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
        free,
        tolerance: args.tol,
        starts: args.starts,
        knee: args.knee.policy(),
        ..FitOptions::default()
    }
}

impl<'a> FitJson<'a> {
    /// The JSON of an outcome, for `population` and `inertia`, averaged over `swings`.
    fn new(
        outcome: &'a FitOutcome,
        target: &'a GaitTarget,
        population: &'a str,
        inertia: &'a str,
        swings: usize,
    ) -> Self {
        let x = outcome.initial_state;
        FitJson {
            status: outcome.status,
            initial_state: StateJson::of(&x),
            achieved: Achieved {
                step_length_m: outcome.achieved.step_length_m,
                cadence_steps_per_min: outcome.achieved.cadence_steps_per_min,
                half_period_s: outcome.achieved.half_period_s,
                speed_m_s: outcome.achieved.speed_m_s,
            },
            residuals: Residuals {
                step_length: outcome.residual_step_length,
                cadence: outcome.residual_cadence,
            },
            iterations: outcome.iterations,
            solve_ms: outcome.solve_ms,
            target,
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
        }
    }
}

fn render(
    population: &str,
    inertia: &str,
    target: &GaitTarget,
    options: &FitOptions,
    o: &FitOutcome,
) -> String {
    let x = o.initial_state;
    let a = &o.achieved;
    let mut s = format!(
        "Fit of the swing's initial state: {population}, inertia {inertia}, gait over the first {} swings\ntarget: step length {:.4} m, cadence {:.3} steps/min ({:.0} steps/h)\n\n",
        options.swings, target.step_length_m, target.cadence_steps_per_min, units::per_min_to_per_h(target.cadence_steps_per_min)
    );
    match o.status {
        FitStatus::Reached => s.push_str(&format!("status: reached (both relative residuals below {:e})\n", options.tolerance)),
        FitStatus::Unreachable => s.push_str(&format!("status: unreachable: the passive leg does not make this gait within the bounds; the closest gait found is below ({})\n", stop_reason(&o.termination))),
    }
    s.push_str(&format!(
        "initial state: theta1 = {} rad ({} deg), theta2 = {} rad ({} deg), omega1 = {} rad/s, omega2 = {} rad/s\n",
        crate::render::fixed(x[0], 6),
        crate::render::fixed(x[0].to_degrees(), 3),
        crate::render::fixed(x[1], 6),
        crate::render::fixed(x[1].to_degrees(), 3),
        crate::render::fixed(x[2], 6),
        crate::render::fixed(x[3], 6)
    ));
    s.push_str(&format!(
        "achieved: step length {:.6} m (relative residual {:+.2e}), cadence {:.4} steps/min (relative residual {:+.2e}), T1/2 {:.5} s, speed {:.4} m/s ({:.3} km/h)\n",
        a.step_length_m, o.residual_step_length, a.cadence_steps_per_min, o.residual_cadence, a.half_period_s, a.speed_m_s, a.speed_km_h
    ));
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
                    b.name, b.side, v, b.multiplier
                ));
            }
        }
    }
    s.push_str(&format!(
        "work: {} iterations (best start), {} over {} starts ({} reached), {} trajectory integrations, {:.1} ms\nknee hyperextended (theta2 > theta1) {:.1} % of the fitted motion\n",
        o.iterations,
        o.total_iterations,
        o.starts,
        o.starts_reached,
        o.integrations,
        o.solve_ms,
        100.0 * o.hyperextension_fraction
    ));
    for w in &o.warnings {
        s.push_str(&format!("warning: {w}\n"));
    }
    s
}
