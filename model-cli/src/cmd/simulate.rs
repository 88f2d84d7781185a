//! `limb simulate`: integrate the leg and write the trajectory (t, theta1, theta2,
//! omega1, omega2, energy) as CSV or JSON, sampled from the dense output, and optionally
//! the paper's kind of figure. With joint elements (`--torque`, `--damping`,
//! `--stiffness`, `--rest`) the trajectory adds each joint's torque and work.

use crate::animate::{self, AnimateArgs};
use crate::cmd::elements::{driven_setup, model_schedule, ElementArgs};
use crate::cmd::run::{hook, terminal_progress, Chain, RunArgs, RunSetup};
use crate::csv_pipe::stream_csv;
use crate::error::{CliError, CliResult};
use crate::meta::{self, chain_model, write_json_with_meta, Meta};
use crate::model_source::{load, refuse_population_flags, LoadedModel, ModelDescription};
use crate::output::{check_writable, write_atomic_with};
use crate::plot::{chain_figure, SegmentCurves};
use clap::{Args, ValueEnum};
use model_core::data::units;
use model_core::model::leg::DrivenLeg;
use model_core::simulate::{
    column_names, csv_header_with_joints, joint_column_names, RunEnd, SampleRow, SampleSink,
    SampledTrajectory, Simulation, SinkError,
};
use model_core::{Driven, Dynamics};
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The paper's leg's segments, proximal first.
const LEG_SEGMENTS: [&str; 2] = ["thigh", "shank"];

/// Trajectory file formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TrajectoryFormat {
    /// Comma-separated values with a header naming each column and its unit.
    Csv,
    /// `{"t": [...], "theta1": [...], ...}` in SI units.
    Json,
}

/// Arguments of `limb simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub elements: ElementArgs,
    /// Where to write the trajectory: a file (format from its extension, .csv or .json)
    /// or `-` for stdout.
    #[arg(long, default_value = "-")]
    pub out: String,
    /// Trajectory format (overrides the extension; stdout defaults to CSV).
    #[arg(long, value_enum)]
    pub format: Option<TrajectoryFormat>,
    /// Sampling interval of the written trajectory, with unit (from the dense output).
    #[arg(long, default_value = "10ms", allow_hyphen_values = true)]
    pub sample: String,
    /// Also draw theta(t) and the phase portrait to this SVG file.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub animate: AnimateArgs,
    /// Angles in degrees (and rates in deg/s) in the CSV and the plot: the CSV columns
    /// end in `_deg` and `_deg_s` instead of `_rad` and `_rad_s`. JSON stays in SI.
    #[arg(long)]
    pub degrees: bool,
    /// No `#` metadata lines above the header of a CSV file (for tools that cannot
    /// skip comments).
    #[arg(long)]
    pub no_csv_meta: bool,
    /// Rerun the run a JSON file of limb records (its meta), writing the same results;
    /// only output options (--out, --format, --plot, --degrees, ...) may be added.
    #[arg(long, value_name = "FILE.json")]
    pub from_meta: Option<PathBuf>,
}

fn format_of(args: &SimulateArgs) -> CliResult<TrajectoryFormat> {
    if let Some(f) = args.format {
        return Ok(f);
    }
    if args.out == "-" {
        return Ok(TrajectoryFormat::Csv);
    }
    match Path::new(&args.out).extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()) {
        Some(e) if e == "csv" => Ok(TrajectoryFormat::Csv),
        Some(e) if e == "json" => Ok(TrajectoryFormat::Json),
        _ => Err(CliError::input(format!("cannot tell the format of --out {} from its extension: use .csv or .json, or give --format", args.out))),
    }
}

fn write_json(w: &mut dyn Write, s: &SampledTrajectory, meta: &Meta) -> std::io::Result<()> {
    let mut keys = column_names(s.dof());
    keys.extend(joint_column_names(&s.joints));
    write_json_with_meta(w, s, &keys, meta)
}

/// The CSV header of `chain`'s trajectory, in degrees (`_deg`, `_deg_s`) if asked.
fn csv_header(dof: usize, joints: &[String], degrees: bool) -> String {
    let header = csv_header_with_joints(dof, joints);
    if !degrees {
        return header;
    }
    let columns: Vec<String> = header
        .trim_end()
        .split(',')
        .map(
            |c| match (c.strip_suffix("_rad_s"), c.strip_suffix("_rad")) {
                (Some(base), _) => format!("{base}_deg_s"),
                (None, Some(base)) => format!("{base}_deg"),
                _ => c.to_string(),
            },
        )
        .collect();
    columns.join(",") + "\n"
}

/// Runs the simulation of `chain` with the CSV rows streamed to `w` (bounded memory;
/// formatted and written on a second thread, see [`crate::csv_pipe`]) and, when a
/// plot or JSON is wanted, the samples kept.
fn run_streaming<M, P: Dynamics + ?Sized, D: Driven + ?Sized>(
    args: &SimulateArgs,
    setup: &RunSetup<M>,
    chain: &Chain<'_, P, D>,
    dt: f64,
    w: &mut (dyn Write + Send),
    format: TrajectoryFormat,
    meta: &Meta,
) -> CliResult<Outcome> {
    let options = setup.options.clone().sample_every(dt);
    let keep =
        format == TrajectoryFormat::Json || args.plot.is_some() || args.animate.animate.is_some();
    let joints = chain.joints();
    let mut kept = SampledTrajectory::with_joints(chain.dof(), &joints);
    let mut progress = terminal_progress();
    if format != TrajectoryFormat::Csv {
        let run = chain.simulate(
            &setup.x0,
            setup.t_end,
            &options,
            Some(&mut kept),
            hook(&mut progress),
        )?;
        return Ok((run, Some(kept)));
    }
    let mut head = String::new();
    if args.out != "-" && !args.no_csv_meta {
        head.push_str(&meta.csv_comments());
    }
    head.push_str(&csv_header(chain.dof(), &joints, args.degrees));
    w.write_all(head.as_bytes())
        .map_err(|e| CliError::failure(format!("cannot write the trajectory: {e}")))?;
    let (mut q_deg, mut w_deg) = (Vec::new(), Vec::new());
    let (run, written) = stream_csv(w, |rows| {
        let mut sink = |row: &SampleRow<'_>| -> Result<(), SinkError> {
            if keep {
                kept.sample(row)?;
            }
            if !args.degrees {
                return rows.sample(row);
            }
            q_deg.clear();
            q_deg.extend(row.q.iter().map(|x| x.to_degrees()));
            w_deg.clear();
            w_deg.extend(row.w.iter().map(|x| x.to_degrees()));
            rows.sample(&SampleRow {
                q: &q_deg,
                w: &w_deg,
                ..*row
            })
        };
        chain.simulate(
            &setup.x0,
            setup.t_end,
            &options,
            Some(&mut sink),
            hook(&mut progress),
        )
    });
    // A failed write is why the run stopped, if it did: say so rather than "sink".
    written.map_err(|e| CliError::failure(format!("cannot write the trajectory: {e}")))?;
    Ok((run?, keep.then_some(kept)))
}

/// The run and, when kept, its samples.
type Outcome = (Simulation, Option<SampledTrajectory>);

/// Runs the command: validate, simulate into --out, draw --plot, report on stderr.
pub fn run(args: &SimulateArgs) -> CliResult {
    let format = format_of(args)?;
    check_plot_path(args)?;
    args.animate.request()?;
    if let Some(model) = &args.run.model.model {
        return run_model(args, &load(model)?, format);
    }
    // Validate everything before creating any file: a bad argument leaves nothing behind.
    let setup = args.run.setup()?;
    check_animation(args, setup.t_end)?;
    let dt = sample_interval(args)?;
    let elements = args.elements.parse(setup.t_end)?;
    let driven = elements
        .as_ref()
        .map(|e| driven_setup(&args.run, e))
        .transpose()?;
    let chain: Chain<'_, _, DrivenLeg> = match &driven {
        None => Chain::Passive(&setup.leg),
        Some(d) => Chain::Driven {
            model: &d.leg,
            schedule: &d.schedule,
        },
    };
    let chain_parameters = args.run.data.chain_for(&args.run.population)?;
    let joints = match &elements {
        None => json!([]),
        Some(e) => json!({"elements": e.joints, "torques": args.elements.torque}),
    };
    let model = chain_model(
        population_name(&args.run),
        &population_source(&args.run),
        &chain_parameters,
        joints,
        None,
    );
    let meta = run_meta(&setup, dt, model);
    let (run, samples) = simulate_into_out(args, &setup, &chain, dt, format, &meta)?;
    if let (Some(plot), Some(samples)) = (&args.plot, &samples) {
        write_plot(
            plot,
            &args.run.population,
            &run,
            samples,
            &LEG_SEGMENTS.map(String::from),
            args.degrees,
        )?;
    }
    if let Some(samples) = &samples {
        let names = ["thigh".to_string(), "shank".to_string()];
        write_animation(
            args,
            &args.run.population,
            &setup.leg,
            &names,
            &run,
            samples,
        )?;
    }
    eprintln!("{}", summary(&run, true));
    let table = crate::cmd::stops::default_for(run.segment_lengths_m.len());
    for line in crate::cmd::stops::event_lines(&run, &table) {
        eprintln!("{line}");
    }
    warn_on_drift(&run);
    Ok(())
}

/// [`run`] for the model of `--model`: passive when it declares no joint elements,
/// else under the torques of `--torque` (zero where none is given).
pub fn run_model<M: Driven>(
    args: &SimulateArgs,
    loaded: &LoadedModel<M>,
    format: TrajectoryFormat,
) -> CliResult {
    refuse_population_flags()?;
    let table = loaded.description.joints();
    let setup = args.run.setup_for(&loaded.model, &table)?;
    check_animation(args, setup.t_end)?;
    let dt = sample_interval(args)?;
    let schedule = model_schedule(loaded, &args.elements, setup.t_end)?;
    let chain: Chain<'_, M, M> = match &schedule {
        None => Chain::Passive(&loaded.model),
        Some(schedule) => Chain::Driven {
            model: &loaded.model,
            schedule,
        },
    };
    let d = &loaded.description;
    let model_arg = args.run.model.model.as_deref().unwrap_or_default();
    let file = meta::file_text(model_arg).map(|text| (model_arg, text));
    let model = chain_model(
        &d.name,
        &d.origin,
        &d.chain_parameters()?,
        model_joints(d)?,
        file,
    );
    let meta = run_meta(&setup, dt, model);
    let (run, samples) = simulate_into_out(args, &setup, &chain, dt, format, &meta)?;
    if let (Some(plot), Some(samples)) = (&args.plot, &samples) {
        write_plot(plot, &d.name, &run, samples, &d.segment_names, args.degrees)?;
    }
    if let Some(samples) = &samples {
        let names = &loaded.description.segment_names;
        write_animation(
            args,
            &loaded.description.name,
            &loaded.model,
            names,
            &run,
            samples,
        )?;
    }
    eprintln!("{}", summary(&run, table.second_is_knee()));
    for line in crate::cmd::stops::event_lines(&run, &table) {
        eprintln!("{line}");
    }
    warn_on_drift(&run);
    Ok(())
}

/// Refuses a --plot that does not name an .svg file, and a --plot or --out that cannot
/// be written, before the run: so the trajectory is not written when its plot cannot be.
fn check_plot_path(args: &SimulateArgs) -> CliResult {
    if let Some(plot) = &args.plot {
        crate::plot::check_svg_path("--plot", plot)?;
    }
    if args.out != "-" {
        check_writable(Path::new(&args.out)).map_err(|e| CliError::input(format!("--out: {e}")))?;
    }
    Ok(())
}

/// The sampling interval of --sample, s, positive and finite.
fn sample_interval(args: &SimulateArgs) -> CliResult<f64> {
    let dt =
        units::parse_time(&args.sample).map_err(|e| CliError::input(format!("--sample: {e}")))?;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(CliError::input(format!(
            "--sample must be positive, got {}",
            args.sample
        )));
    }
    Ok(dt)
}

/// Runs the simulation inside the writer of --out (stdout for `-`, else a file written
/// atomically), so the CSV streams while the leg is integrated.
fn simulate_into_out<M, P: Dynamics + ?Sized, D: Driven + ?Sized>(
    args: &SimulateArgs,
    setup: &RunSetup<M>,
    chain: &Chain<'_, P, D>,
    dt: f64,
    format: TrajectoryFormat,
    meta: &Meta,
) -> CliResult<Outcome> {
    // None until the run has happened inside the writer.
    let mut outcome: Option<CliResult<Outcome>> = None;
    let mut write = |w: &mut (dyn Write + Send)| -> std::io::Result<()> {
        let result = run_streaming(args, setup, chain, dt, w, format, meta);
        let io = match &result {
            Ok((_, Some(samples))) if format == TrajectoryFormat::Json => {
                write_json(w, samples, meta)
            }
            Ok(_) => Ok(()),
            Err(e) => Err(std::io::Error::other(e.message.clone())),
        };
        outcome = Some(result);
        io
    };
    let written = if args.out == "-" {
        let mut out = stdout_writer();
        write(&mut out)
            .and_then(|_| out.flush())
            .map_err(|e| CliError::failure(format!("cannot write to stdout: {e}")))
    } else {
        write_atomic_with(Path::new(&args.out), &mut write)
    };
    // The run's own error explains more than the I/O error it caused.
    match (outcome, written) {
        (Some(Err(e)), _) => Err(e),
        (_, Err(e)) => Err(e),
        (Some(Ok(result)), Ok(())) => Ok(result),
        (None, Ok(())) => Err(CliError::failure("the simulation did not run")),
    }
}

/// Standard output as a writer another thread may own: on Unix a second handle on
/// file descriptor 1, which also bypasses std's line buffering (it scans every block
/// for newlines), behind a buffer for the JSON writer's many small writes (the CSV
/// pipe's large blocks pass through it); elsewhere, or if the descriptor cannot be
/// duplicated, std's stdout.
fn stdout_writer() -> Box<dyn Write + Send> {
    #[cfg(unix)]
    {
        use std::os::fd::AsFd;
        if let Ok(fd) = std::io::stdout().as_fd().try_clone_to_owned() {
            let file = std::fs::File::from(fd);
            return Box::new(std::io::BufWriter::with_capacity(1 << 16, file));
        }
    }
    Box::new(std::io::BufWriter::new(std::io::stdout()))
}

/// Refuses, before the run, an --animate GIF of `t_end` s with too many frames.
fn check_animation(args: &SimulateArgs, t_end: f64) -> CliResult {
    match args.animate.request()? {
        Some(request) => request.check_duration(t_end),
        None => Ok(()),
    }
}

/// Writes --animate (when given) of the samples: the chain of `model` named `names`.
fn write_animation<M: Dynamics + ?Sized>(
    args: &SimulateArgs,
    label: &str,
    model: &M,
    names: &[String],
    run: &Simulation,
    s: &SampledTrajectory,
) -> CliResult {
    let Some(request) = args.animate.request()? else {
        return Ok(());
    };
    let mut lengths = vec![0.0; model.dof()];
    model.segment_lengths(&mut lengths);
    let motion = animate::chain::motion(&animate::chain::ChainRun {
        title: format!(
            "limb simulate: {label}, {} s, {}",
            run.t_end_s,
            run.method.name()
        ),
        lengths: &lengths,
        segments: names,
        t: &s.t,
        theta: &s.theta,
        joints: &s.joints,
        torque: &s.torque,
        looped: false,
    });
    animate::write(&request, &motion)
}

/// The meta of a run: the model, the initial state, the integrator, the duration and
/// the sampling interval.
fn run_meta<M>(setup: &RunSetup<M>, dt: f64, model: serde_json::Value) -> Meta {
    Meta::new()
        .with("model", model)
        .initial_state(&setup.x0)
        .integrator(&setup.options.method, setup.options.knee.as_str())
        .with("t_end_s", json!(setup.t_end))
        .with("sample_interval_s", json!(dt))
}

/// The leg's name in the meta: the population, or `individual` for --height.
fn population_name(run: &RunArgs) -> &str {
    if run.data.height.is_some() {
        "individual"
    } else {
        &run.population
    }
}

/// Where the leg's numbers come from, in words, for the meta.
fn population_source(run: &RunArgs) -> String {
    let table = match &run.data.data {
        Some(path) => format!("the population file {}", path.display()),
        None => "Table 1 of the paper".to_string(),
    };
    if run.data.height.is_some() {
        format!(
            "an individual by body-segment tables (--bsp {}), inertia {}",
            run.data.bsp,
            run.data.inertia.as_str()
        )
    } else {
        format!(
            "population {} of {table}, inertia {}",
            run.population,
            run.data.inertia.as_str()
        )
    }
}

/// A model file's joints and their elements (SI values) for the meta.
fn model_joints(d: &ModelDescription) -> CliResult<serde_json::Value> {
    let value = |e: &Option<model_symbolic::Expr>| e.as_ref().map(|e| d.value_of(e)).transpose();
    d.spec
        .joints
        .iter()
        .map(|j| {
            Ok(json!({
                "name": j.name,
                "segment": d.segment_names.get(j.segment),
                "torque_input": j.torque,
                "damping_nm_s_per_rad": value(&j.damping)?,
                "stiffness_nm_per_rad": value(&j.stiffness)?,
                "rest_rad": value(&j.rest)?,
            }))
        })
        .collect::<CliResult<Vec<_>>>()
        .map(serde_json::Value::from)
}

/// Draws theta(t) and the phase portrait of the samples to `plot`.
fn write_plot(
    plot: &Path,
    population: &str,
    run: &Simulation,
    s: &SampledTrajectory,
    names: &[String],
    degrees: bool,
) -> CliResult {
    let n = run.initial_state.len() / 2;
    let x = &run.initial_state;
    let title = if n == 2 {
        format!(
            "{}: theta1(0) = {:.4} rad, theta2(0) = {:.4} rad, omega = ({:.3}, {:.3}) rad/s, {}",
            population,
            x[0],
            x[1],
            x[2],
            x[3],
            run.method.name()
        )
    } else {
        let list = |v: &[f64]| {
            v.iter()
                .map(|a| format!("{a:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        format!(
            "{}: theta(0) = ({}) rad, omega(0) = ({}) rad/s, {}",
            population,
            list(&x[..n]),
            list(&x[n..]),
            run.method.name()
        )
    };
    // Every segment, in degrees if asked.
    let scale = |v: &[f64]| -> Vec<f64> {
        if degrees {
            v.iter().map(|x| x.to_degrees()).collect()
        } else {
            v.to_vec()
        }
    };
    let theta: Vec<Vec<f64>> = s.theta.iter().map(|c| scale(c)).collect();
    let omega: Vec<Vec<f64>> = s.omega.iter().map(|c| scale(c)).collect();
    let fallback: Vec<String> = (1..=s.dof()).map(|i| format!("segment {i}")).collect();
    let segments: Vec<SegmentCurves> = (0..s.dof())
        .map(|i| SegmentCurves {
            name: names.get(i).map_or(fallback[i].as_str(), String::as_str),
            theta: &theta[i],
            omega: &omega[i],
        })
        .collect();
    let svg = chain_figure(&title, &s.t, &segments, degrees)?;
    crate::output::write_atomic(plot, svg.as_bytes())
}

/// The one-line report on stderr: time (s), method, work, energy drift, the knee's
/// hyperextension (%) when the second joint is a `knee`, and with joint elements each
/// joint's work over the run (J).
fn summary(run: &Simulation, knee: bool) -> String {
    let mut line = passive_summary(run, knee);
    if let Some(joints) = &run.joints {
        let work: Vec<String> = joints
            .names
            .iter()
            .zip(&joints.work_j)
            .map(|(name, w)| format!("{name} {w:.6} J"))
            .collect();
        line.push_str(&format!(
            "; joint work {} (energy balance H - H0 = W checked)",
            work.join(", ")
        ));
    }
    line
}

/// A relative energy drift (of H0 - V_min) above which a run is flagged as
/// inaccurate: the default DOP853 tolerances keep it near 1e-9 over 1000 s.
const DRIFT_WARNING: f64 = 1e-3;

/// Warns on stderr when the energy balance says the integration went wrong.
fn warn_on_drift(run: &Simulation) {
    let drift = run.energy.max_drift;
    if drift.is_nan() || drift > DRIFT_WARNING {
        eprintln!(
            "limb: warning: the energy drifted by {drift:.2e} of the energy scale (over {DRIFT_WARNING:.0e}): the trajectory is not accurate; a smaller --step or a tighter --rtol and --atol resolve it better"
        );
    }
}

/// The summary of [`summary`] without the joints.
fn passive_summary(run: &Simulation, knee: bool) -> String {
    let end = match run.end {
        RunEnd::Completed => String::new(),
        RunEnd::KneeStop { t_s } => format!(
            " (of {} s asked: --knee stop ended it at t = {t_s} s, where the knee began to hyperextend, theta2 > theta1; the final state there is theta = {:?} rad, omega = {:?} rad/s)",
            run.t_end_requested_s,
            &run.final_state[..run.final_state.len() / 2],
            &run.final_state[run.final_state.len() / 2..]
        ),
        // The joint and the state there follow on a line of their own.
        RunEnd::JointStop { t_s, .. } => format!(
            " (of {} s asked: --stop ended it at t = {t_s} s)",
            run.t_end_requested_s
        ),
    };
    let hyperextension = if knee {
        format!(
            "; knee hyperextended {:.1} % of the time",
            100.0 * run.hyperextension_fraction
        )
    } else {
        String::new()
    };
    format!(
        "limb: {} s simulated{end} with {} ({} steps, {} right-hand-side evaluations); max relative energy drift {:.2e}{hyperextension}",
        run.t_end_s,
        run.method.name(),
        run.stats.accepted_steps,
        run.stats.rhs_evaluations,
        run.energy.max_drift,
    )
}
