//! `limb gait`: the gait numbers of a run (docs/conventions.md "Gait numbers", paper Section 6):
//! turning points and swings of the thigh, T1/2, amplitude, cadence, step length, speed,
//! each with the swings averaged and their spread, the energy drift and the knee's
//! hyperextended time; with joint elements also each joint's work over the run.

use crate::cmd::elements::{driven_setup, model_schedule, ElementArgs};
use crate::cmd::run::{hook, terminal_progress, Chain, RunArgs, RunSetup};
use crate::error::{CliError, CliResult};
use crate::joints::Joints;
use crate::meta::{json_with_meta, Meta};
use crate::model_source::{load, refuse_population_flags, LoadedModel, MODEL_FILE_INERTIA};
use crate::output::print_stdout;
use clap::{Args, ValueEnum};
use model_core::gait::{GaitOptions, GaitReport, HalfPeriodDefinition, StepDefinition};
use model_core::model::leg::DrivenLeg;
use model_core::simulate::Simulation;
use model_core::{Driven, Dynamics};
use serde::Serialize;

/// Step-length definitions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StepName {
    /// The paper's (L1 + L2) sin(2 theta1,max) (Section 6).
    Paper,
    /// Straight-line distance between the ankle positions at the swing's turning points.
    Chord,
    /// Horizontal travel of the ankle over the swing.
    Ankle,
}

/// Half-period definitions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum HalfPeriodName {
    /// Mean duration of a swing between turning points on opposite sides (docs/conventions.md).
    Swings,
    /// Spacing of successive zero crossings of theta1 (the paper's reading).
    ZeroCrossings,
}

/// Arguments of `limb gait`.
#[derive(Args, Debug)]
pub struct GaitArgs {
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub elements: ElementArgs,
    /// Step-length definition.
    #[arg(long, value_enum, default_value = "paper")]
    pub step_definition: StepName,
    /// Definition of the half period T1/2.
    #[arg(long, value_enum, default_value = "swings")]
    pub half_period: HalfPeriodName,
    /// Average only the first N complete swings.
    #[arg(long, value_name = "N")]
    pub swings: Option<usize>,
    /// Print JSON instead of a report.
    #[arg(long)]
    pub json: bool,
}

impl GaitArgs {
    /// The gait options from the flags.
    pub fn options(&self) -> CliResult<GaitOptions> {
        if self.swings == Some(0) {
            return Err(CliError::input("--swings must be at least 1"));
        }
        Ok(GaitOptions {
            half_period: match self.half_period {
                HalfPeriodName::Swings => HalfPeriodDefinition::Swings,
                HalfPeriodName::ZeroCrossings => HalfPeriodDefinition::ZeroCrossings,
            },
            step: match self.step_definition {
                StepName::Paper => StepDefinition::Paper,
                StepName::Chord => StepDefinition::Chord,
                StepName::Ankle => StepDefinition::Ankle,
            },
            max_swings: self.swings,
        })
    }
}

/// The JSON of `limb gait --json`: the contract's fields first, then the full report.
#[derive(Serialize)]
pub struct GaitJson<'a> {
    pub half_period_s: f64,
    pub theta1_max_rad: f64,
    pub cadence_steps_per_min: f64,
    pub step_length_m: f64,
    pub speed_m_s: f64,
    pub swings: usize,
    pub turning_points_s: &'a [f64],
    pub zero_crossings_s: &'a [f64],
    pub max_energy_drift: f64,
    pub hyperextension_fraction: f64,
    /// With joint elements: the hip's work over the run (J).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hip_work_j: Option<f64>,
    /// With joint elements: the knee's work over the run (J).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub knee_work_j: Option<f64>,
    pub population: &'a str,
    pub inertia: &'a str,
    pub method: &'a str,
    pub knee: &'a str,
    pub t_end_s: f64,
    pub initial_state: &'a [f64],
    pub rhs_evaluations: u64,
    pub report: &'a GaitReport,
}

/// Simulates and computes the gait numbers.
pub fn compute(args: &GaitArgs) -> CliResult<(Simulation, GaitReport)> {
    let options = args.options()?;
    let setup = args.run.setup()?;
    let elements = args.elements.parse(setup.t_end)?;
    let driven = elements.map(|e| driven_setup(&args.run, &e)).transpose()?;
    let chain: Chain<'_, _, DrivenLeg> = match &driven {
        None => Chain::Passive(&setup.leg),
        Some(d) => Chain::Driven {
            model: &d.leg,
            schedule: &d.schedule,
        },
    };
    gait_of(&setup, &chain, &options)
}

/// [`compute`] for the model of `--model` (its gait read off segment 1).
pub fn compute_model<M: Driven>(
    args: &GaitArgs,
    loaded: &LoadedModel<M>,
) -> CliResult<(Simulation, GaitReport)> {
    refuse_population_flags()?;
    let options = args.options()?;
    let table = loaded.description.joints();
    let setup = args.run.setup_for(&loaded.model, &table)?;
    let schedule = model_schedule(loaded, &args.elements, setup.t_end)?;
    let chain: Chain<'_, M, M> = match &schedule {
        None => Chain::Passive(&loaded.model),
        Some(schedule) => Chain::Driven {
            model: &loaded.model,
            schedule,
        },
    };
    gait_of(&setup, &chain, &options)
}

/// Runs `chain` from the setup's state and reads the gait numbers off the run.
fn gait_of<M, P: Dynamics + ?Sized, D: Driven + ?Sized>(
    setup: &RunSetup<M>,
    chain: &Chain<'_, P, D>,
    options: &GaitOptions,
) -> CliResult<(Simulation, GaitReport)> {
    let mut progress = terminal_progress();
    let run = chain.simulate(
        &setup.x0,
        setup.t_end,
        &setup.options,
        None,
        hook(&mut progress),
    )?;
    let report = run
        .gait_numbers(options)
        .map_err(|e| CliError::failure(format!("no gait numbers from this run: {e}")))?;
    Ok((run, report))
}

/// Runs the command.
pub fn run(args: &GaitArgs) -> CliResult {
    let loaded = args.run.model.model.as_deref().map(load).transpose()?;
    let (run, report) = match &loaded {
        None => compute(args)?,
        Some(m) => compute_model(args, m)?,
    };
    let table = match &loaded {
        None => crate::cmd::stops::default_for(run.segment_lengths_m.len()),
        Some(m) => m.description.joints(),
    };
    for line in crate::cmd::stops::event_lines(&run, &table) {
        eprintln!("{line}");
    }
    let (population, inertia) = match &loaded {
        None => (args.run.population.as_str(), args.run.data.inertia.as_str()),
        Some(m) => (m.description.name.as_str(), MODEL_FILE_INERTIA),
    };
    let segments: Vec<String> = match &loaded {
        None => vec!["thigh".into(), "shank".into()],
        Some(m) => m.description.segment_names.clone(),
    };
    if args.json {
        let json = GaitJson {
            half_period_s: report.half_period_s,
            theta1_max_rad: report.theta1_max_rad,
            cadence_steps_per_min: report.cadence_steps_per_min,
            step_length_m: report.step_length_m,
            speed_m_s: report.speed_m_s,
            swings: report.swings,
            turning_points_s: &report.turning_points_s,
            zero_crossings_s: &report.zero_crossings_s,
            max_energy_drift: run.energy.max_drift,
            hyperextension_fraction: run.hyperextension_fraction,
            hip_work_j: run.joints.as_ref().and_then(|j| j.work_of("hip")),
            knee_work_j: run.joints.as_ref().and_then(|j| j.work_of("knee")),
            population,
            inertia,
            method: run.method.name(),
            knee: run.knee.as_str(),
            t_end_s: run.t_end_s,
            initial_state: &run.initial_state,
            rhs_evaluations: run.stats.rhs_evaluations,
            report: &report,
        };
        let meta = Meta::new()
            .with(
                "model",
                serde_json::json!({"name": population, "inertia": inertia}),
            )
            .initial_state(&run.initial_state)
            .integrator(&run.method, run.knee.as_str())
            .with("t_end_s", serde_json::json!(run.t_end_requested_s));
        return print_stdout(&json_with_meta(&json, &meta, &[("max_energy_drift", "1")])?);
    }
    let names = Names {
        segments: &segments,
        joints: &table,
    };
    print_stdout(&render(population, inertia, &run, &report, &names))
}

/// The model's own words for its parts, for the text report.
pub struct Names<'a> {
    /// Segment names, proximal first.
    pub segments: &'a [String],
    /// Joint labels and ranges, proximal first.
    pub joints: &'a Joints,
}

/// The human-readable report: the run, the turning points and swings, the table of gait
/// numbers with their spreads, then the knee, energy and work figures.
pub fn render(
    population: &str,
    inertia: &str,
    run: &Simulation,
    r: &GaitReport,
    names: &Names<'_>,
) -> String {
    let mut s = render_run(population, inertia, run, names);
    s.push_str(&render_swings(r, names));
    s.push_str(&render_numbers(r));
    s.push_str(&render_run_checks(run, names));
    s
}

/// The header: population, inertia, knee, method, duration and initial state.
fn render_run(population: &str, inertia: &str, run: &Simulation, names: &Names<'_>) -> String {
    let x = &run.initial_state;
    let knee = if names.joints.second_is_knee() {
        format!(", knee {}", run.knee.as_str())
    } else {
        String::new()
    };
    if x.len() != 4 {
        return format!(
            "Gait numbers: {population}, inertia {inertia}{knee}, {} for {} s (read off segment 1, {})\ninitial state: {}\n\n",
            run.method.name(),
            run.t_end_s,
            first_segment(names),
            state_text(x)
        );
    }
    format!(
        "Gait numbers: {population}, inertia {inertia}{knee}, {} for {} s\ninitial state: {}\n\n",
        run.method.name(),
        run.t_end_s,
        state_text(x)
    )
}

/// The state (theta_1..theta_N, omega_1..omega_N) of a chain of any N, in words:
/// `theta1 = 0.349066 rad (20.000 deg), ..., omega3 = 0 rad/s`.
pub fn state_text(x: &[f64]) -> String {
    let n = x.len() / 2;
    let angles = (0..n).map(|i| {
        format!(
            "theta{} = {} rad ({} deg)",
            i + 1,
            crate::render::fixed(x[i], 6),
            crate::render::fixed(x[i].to_degrees(), 3)
        )
    });
    let rates = (0..n).map(|i| {
        format!(
            "omega{} = {} rad/s",
            i + 1,
            crate::render::shortest(x[n + i])
        )
    });
    angles.chain(rates).collect::<Vec<_>>().join(", ")
}

/// The first segment's name, whose swing the gait numbers are read off.
fn first_segment<'a>(names: &'a Names<'_>) -> &'a str {
    names.segments.first().map_or("segment 1", String::as_str)
}

/// The first segment's turning points (s) and how many swings were averaged.
fn render_swings(r: &GaitReport, names: &Names<'_>) -> String {
    let tp: Vec<String> = r
        .turning_points_s
        .iter()
        .map(|t| format!("{t:.4}"))
        .collect();
    format!(
        "turning points of the {} [s] ({}): {}\nswings averaged: {} of {} complete\n\n",
        first_segment(names),
        tp.len(),
        tp.join(", "),
        r.swings,
        r.swings_available
    )
}

/// One line per gait number: label, value with unit, spread.
fn render_numbers(r: &GaitReport) -> String {
    let line = |label: &str, value: String, spread: String| {
        format!("  {label:<28} {value:<26} {spread}\n")
    };
    let mut s = line(
        "half period T1/2",
        format!("{:.4} s", r.half_period_s),
        format!(
            "SD {:.4} s, min {:.4}, max {:.4} (n = {})",
            r.half_period_spread_s.sd,
            r.half_period_spread_s.min,
            r.half_period_spread_s.max,
            r.half_period_spread_s.count
        ),
    );
    s.push_str(&line(
        "amplitude theta1,max",
        format!(
            "{:.4} rad ({:.2} deg)",
            r.theta1_max_rad,
            r.theta1_max_rad.to_degrees()
        ),
        format!(
            "SD {:.4} rad (n = {})",
            r.theta1_max_spread_rad.sd, r.theta1_max_spread_rad.count
        ),
    ));
    s.push_str(&line(
        "cadence",
        format!("{:.2} steps/min", r.cadence_steps_per_min),
        format!(
            "{:.0} steps/h; SD {:.2} steps/min (n = {})",
            r.cadence_steps_per_h,
            r.cadence_spread_steps_per_min.sd,
            r.cadence_spread_steps_per_min.count
        ),
    ));
    s.push_str(&line(
        "step length",
        format!("{:.4} m", r.step_length_m),
        format!(
            "SD {:.4} m (n = {})",
            r.step_length_spread_m.sd, r.step_length_spread_m.count
        ),
    ));
    s.push_str(&line(
        "speed",
        format!("{:.4} m/s", r.speed_m_s),
        format!(
            "{:.3} km/h; SD {:.4} m/s (n = {})",
            r.speed_km_h, r.speed_spread_m_s.sd, r.speed_spread_m_s.count
        ),
    ));
    s
}

/// The knee's hyperextended time, the energy drift and the right-hand-side
/// evaluations, and with joint elements each joint's work.
fn render_run_checks(run: &Simulation, names: &Names<'_>) -> String {
    let mut s = render_passive_checks(run, names);
    if let Some(joints) = &run.joints {
        for (name, w) in joints.names.iter().zip(&joints.work_j) {
            s.push_str(&format!("  work done at joint `{name}`: {w:.6} J\n"));
        }
        s.push_str("  (the energy drift is of the balance H - H0 = work done by the joints)\n");
    }
    s
}

/// [`render_run_checks`] without the joints.
fn render_passive_checks(run: &Simulation, names: &Names<'_>) -> String {
    let knee = if names.joints.second_is_knee() {
        format!(
            "  knee hyperextended (theta2 > theta1): {:.1} % of the run\n",
            100.0 * run.hyperextension_fraction
        )
    } else {
        String::new()
    };
    format!(
        "\n{knee}  max relative energy drift |H - H0| / (H0 - V_min): {:.2e}\n  right-hand-side evaluations: {}\n",
        run.energy.max_drift,
        run.stats.rhs_evaluations
    )
}
