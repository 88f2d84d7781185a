//! `limb asymmetry`: left/right phase differences and step-length asymmetry (paper
//! Section 7.2), on two model legs or on measured joint angles (C3D or CSV), by the
//! paper's three measures, each per stride and as mean and SD.

use crate::data::DataArgs;
use crate::error::{CliError, CliResult};
use crate::meta::Meta;
use crate::output::print_stdout;
use crate::render;
use clap::{Args, ValueEnum};
use model_core::analysis::asymmetry::{
    analyse, parse_heel_strikes, AsymmetryOptions, AsymmetryReport, JointPhase, MeasuredGait,
    PdClass, PdInterpretation, StepLengthAsymmetry,
};
use model_core::analysis::bilateral::{bilateral_gait, BilateralOptions, Timing};
use model_core::data::c3d::C3d;
use model_core::data::population::{InertiaConvention, PopulationTable};
use model_core::data::units;
use model_core::model::leg::PaperLeg;
use model_core::simulate::SimulationOptions;
use std::path::PathBuf;

/// The right leg's clock in a model walk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TimingName {
    /// Section 7.2: the same angular frequency for both legs.
    SameFrequency,
    /// Each leg swings at its own frequency.
    OwnFrequency,
}

/// Arguments of `limb asymmetry`.
#[derive(Args, Debug)]
pub struct AsymmetryArgs {
    /// Measured joint angles: a C3D file (Plug-in-Gait L/RHipAngles, L/RKneeAngles and
    /// its Foot Strike events) or a CSV with columns
    /// time_s,left_hip_deg,left_knee_deg,right_hip_deg,right_knee_deg.
    #[arg(long, value_name = "FILE")]
    pub measured: Option<PathBuf>,
    /// Heel strikes for a CSV: columns side,time_s (side = left|right). Without it they
    /// are taken at the peaks of hip flexion.
    #[arg(long, value_name = "FILE")]
    pub heel_strikes: Option<PathBuf>,
    /// Model walk: the left leg's population.
    #[arg(long, default_value = "bulgarian")]
    pub left: String,
    /// Model walk: the right leg's population (default: the left's).
    #[arg(long)]
    pub right: Option<String>,
    /// Model walk: scale all lengths of the right leg by this factor (masses kept).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub right_scale: f64,
    /// Population file for the right leg (default: the --data file or Table 1).
    #[arg(long, value_name = "FILE")]
    pub right_data: Option<PathBuf>,
    #[command(flatten)]
    pub data: DataArgs,
    /// Initial angles (both legs), with unit.
    #[arg(long, default_value = "9deg", allow_hyphen_values = true)]
    pub theta1: String,
    #[arg(long, default_value = "9deg", allow_hyphen_values = true)]
    pub theta2: String,
    /// Initial angular velocities (both legs), with unit.
    #[arg(long, default_value = "0.1rad/s", allow_hyphen_values = true)]
    pub omega1: String,
    #[arg(long, default_value = "0.1rad/s", allow_hyphen_values = true)]
    pub omega2: String,
    /// Duration of the model walk, with unit.
    #[arg(long, default_value = "20s")]
    pub t_end: String,
    /// The right leg's clock in a model walk.
    #[arg(long, value_enum, default_value = "same-frequency")]
    pub timing: TimingName,
    /// Harmonics of the Fourier series (measure 3).
    #[arg(long, default_value_t = 5)]
    pub harmonics: usize,
    /// Print JSON instead of a report.
    #[arg(long)]
    pub json: bool,
}

/// Where the gait of `limb asymmetry` comes from, in words for the report and for the
/// JSON's `source` (which keeps the timing's Debug name: the contract).
struct Source {
    text: String,
    json: String,
    /// The run's meta: the legs or the trial, and for a walk its start and integrator.
    meta: Meta,
}

/// The two model legs of a walk, and the right one's population name.
struct ModelLegs {
    left: PaperLeg,
    right: PaperLeg,
    right_name: String,
}

/// A model walk: build both legs, walk them (Section 7.2), and say what was walked.
fn model_walk(args: &AsymmetryArgs) -> CliResult<(MeasuredGait, StepLengthAsymmetry, Source)> {
    let legs = model_legs(args)?;
    let x0 = crate::cmd::run::parse_state(&args.theta1, &args.theta2, &args.omega1, &args.omega2)?;
    let options = bilateral_options(args)?;
    let walk = bilateral_gait(&legs.left, &legs.right, &x0, &options)
        .map_err(|e| CliError::failure(e.to_string()))?;
    let describe = |timing: &str| {
        format!(
            "model walk: left {}, right {} (lengths x {}), inertia {}, right clock x {:.4} ({timing}), right leg starts {:.2} s later",
            args.left, legs.right_name, args.right_scale, args.data.inertia.as_str(), walk.right_clock_scale, walk.right_delay_s
        )
    };
    let meta = Meta::new()
        .with(
            "model",
            serde_json::json!({
                "name": format!("left {}, right {}", args.left, legs.right_name),
                "source": "a model walk of two legs (Section 7.2)",
                "left": args.left,
                "right": legs.right_name,
                "right_length_scale": args.right_scale,
                "inertia": args.data.inertia.as_str(),
            }),
        )
        .initial_state(&x0)
        .integrator(&options.simulation.method, options.simulation.knee.as_str())
        .with("t_end_s", serde_json::json!(options.t_end));
    let source = Source {
        text: describe(render::timing(options.timing)),
        json: describe(&format!("{:?}", options.timing)),
        meta,
    };
    Ok((walk.gait, walk.step_lengths, source))
}

/// The left leg of --left and the right leg of --right (from --right-data if given) with
/// its lengths scaled by --right-scale, masses kept.
fn model_legs(args: &AsymmetryArgs) -> CliResult<ModelLegs> {
    if !(args.right_scale.is_finite() && args.right_scale > 0.0) {
        return Err(CliError::input(format!(
            "--right-scale must be a positive number, got {}",
            args.right_scale
        )));
    }
    let left_table = args.data.table()?;
    let right_table = match &args.right_data {
        Some(p) => PopulationTable::from_path(p)?,
        None => args.data.table()?,
    };
    let conv: InertiaConvention = args.data.inertia;
    let right_name = args.right.clone().unwrap_or_else(|| args.left.clone());
    let left_chain = left_table.get(&args.left)?.chain_parameters(conv);
    let right_chain = right_table
        .get(&right_name)?
        .chain_parameters(conv)
        .with_lengths_scaled(args.right_scale);
    Ok(ModelLegs {
        left: PaperLeg::from_chain(&left_chain)?,
        right: PaperLeg::from_chain(&right_chain)?,
        right_name,
    })
}

/// The walk's duration (--t-end, s, positive) and the right leg's clock (--timing).
// `!(t > 0)` on purpose: NaN is refused too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn bilateral_options(args: &AsymmetryArgs) -> CliResult<BilateralOptions> {
    let t_end =
        units::parse_time(&args.t_end).map_err(|e| CliError::input(format!("--t-end: {e}")))?;
    if !(t_end > 0.0) {
        return Err(CliError::input(format!(
            "--t-end must be positive, got {}",
            args.t_end
        )));
    }
    Ok(BilateralOptions {
        t_end,
        timing: match args.timing {
            TimingName::SameFrequency => Timing::SameFrequency,
            TimingName::OwnFrequency => Timing::OwnFrequency,
        },
        simulation: SimulationOptions::default(),
        ..BilateralOptions::default()
    })
}

fn measured(path: &PathBuf, heel_strikes: &Option<PathBuf>) -> CliResult<(MeasuredGait, String)> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("c3d") => {
            let c3d =
                C3d::read(path).map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
            let gait = MeasuredGait::from_c3d(&c3d)
                .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
            Ok((gait, format!("measured: {} (C3D; hip and knee flexion = X of L/RHipAngles, L/RKneeAngles; heel strikes = EVENT Foot Strike)", path.display())))
        }
        Some("csv") => {
            let read = |p: &PathBuf| {
                std::fs::read_to_string(p)
                    .map_err(|e| CliError::input(format!("cannot read {}: {e}", p.display())))
            };
            let angles = read(path)?;
            let hs = heel_strikes.as_ref().map(read).transpose()?;
            // Its own errors name its own file.
            if let (Some(p), Some(text)) = (heel_strikes, &hs) {
                parse_heel_strikes(text)
                    .map_err(|e| CliError::input(format!("{}: {e}", p.display())))?;
            }
            let gait = MeasuredGait::from_csv_str(&angles, hs.as_deref())
                .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
            let events = if heel_strikes.is_some() {
                "heel strikes from the events file"
            } else {
                "heel strikes at peaks of hip flexion"
            };
            Ok((
                gait,
                format!("measured: {} (CSV; {events})", path.display()),
            ))
        }
        _ => Err(CliError::input(format!(
            "--measured {}: expected a .c3d or .csv file",
            path.display()
        ))),
    }
}

fn reading(r: &PdInterpretation) -> String {
    if r.class == PdClass::NotDistinguishable {
        // No limb is said to lead where the mean cannot be told from 0.5.
        return format!(
            "{} (PD - 0.5 = {:+.4})",
            render::pd_class(r.class),
            r.deviation
        );
    }
    format!(
        "{}, {} (PD - 0.5 = {:+.4})",
        render::pd_class(r.class),
        render::lead(r.lead),
        r.deviation
    )
}

fn joint_text(name: &str, j: &JointPhase) -> String {
    let mut s = format!(
        "  {name}:\n    PD by cross-correlation   {:.4} +- {:.4}  -> {}\n    PD from delta phi1         {:.4} +- {:.4}\n",
        j.pd_xcorr.mean,
        j.pd_xcorr.sd,
        reading(&j.pd_xcorr_reading),
        j.pd_harmonic.mean,
        j.pd_harmonic.sd
    );
    for h in &j.delta_phi {
        s.push_str(&format!(
            "    delta phi{} = {:.4} +- {:.4} rad (amplitudes left {:.2} deg, right {:.2} deg)\n",
            h.k, h.mean_rad, h.sd_rad, h.left_amplitude_deg, h.right_amplitude_deg
        ));
    }
    s.push_str(&format!(
        "    delta phi1 - pi = {:+.4} rad\n",
        j.delta_phi1_reading.deviation_from_pi_rad
    ));
    s
}

fn report_text(source: &str, r: &AsymmetryReport, steps: Option<&StepLengthAsymmetry>) -> String {
    let mut s = format!("Left/right asymmetry (paper Section 7.2)\n{source}\nstrides: {} ({})\nstride time: {:.4} +- {:.4} s\nstatistics: {}\n\n", r.strides, r.stride_segmentation, r.stride_time_s.mean, r.stride_time_s.sd, r.statistics);
    if !r.skipped.is_empty() {
        s.push_str(&format!("skipped strides: {}\n", r.skipped.len()));
        for k in &r.skipped {
            s.push_str(&format!(
                "  {:.3} s to {:.3} s: {}\n",
                k.start_s, k.end_s, k.reason
            ));
        }
        s.push('\n');
    }
    s.push_str(&format!(
        "PD from heel-strike timing (t_HS,R - t_HS,L)/T_stride: {:.4} +- {:.4}  -> {}\n",
        r.pd_heel_strike.mean,
        r.pd_heel_strike.sd,
        reading(&r.pd_heel_strike_reading)
    ));
    s.push_str(&joint_text("hip", &r.hip));
    s.push_str(&joint_text("knee", &r.knee));
    if let Some(st) = steps {
        s.push_str(&format!("\nstep lengths (L1 + L2) sin(2 theta1,max): left {:.4} m, right {:.4} m; symmetry index 2|L - R|/(L + R) = {:.4}\n", st.left_m, st.right_m, st.symmetry_index));
    }
    s.push_str("\nRanges (Section 7.2.2): PD = 0.5 perfect anti-phase; healthy within +-0.02; pathological gait often 0.45-0.60; PD > 0.5: the right limb lags. Healthy delta phi1 is near pi.\n");
    s
}

/// Refuses flags of the other source: --heel-strikes needs --measured, and the model
/// walk's legs, start, length and clock do not apply to a measured trial.
fn check_flags(args: &AsymmetryArgs) -> CliResult {
    if args.measured.is_none() && args.heel_strikes.is_some() {
        return Err(CliError::input(
            "--heel-strikes needs --measured: a model walk finds its own heel strikes",
        ));
    }
    // The model walk's legs are populations (--left, --right): an individual's segments
    // would not be used.
    if let Some(id) = ["height", "mass", "sex", "bsp"]
        .iter()
        .find(|id| crate::given::was_given(id))
    {
        return Err(CliError::input(format!(
            "--{id} does not apply to asymmetry: its legs are the populations of --left and --right (or a --measured trial)"
        )));
    }
    if args.measured.is_some() {
        let walk_only = [
            "left",
            "right",
            "right_scale",
            "right_data",
            "theta1",
            "theta2",
            "omega1",
            "omega2",
            "t_end",
            "timing",
            "data",
            "inertia",
        ];
        if let Some(id) = walk_only.iter().find(|id| crate::given::was_given(id)) {
            return Err(CliError::input(format!(
                "--{} describes a model walk and does not apply to --measured",
                id.replace('_', "-")
            )));
        }
    }
    Ok(())
}

/// Runs the command: the gait (measured or walked), its analysis, the report.
pub fn run(args: &AsymmetryArgs) -> CliResult {
    check_flags(args)?;
    let options = AsymmetryOptions {
        harmonics: args.harmonics,
        ..AsymmetryOptions::default()
    };
    // Before the walk or the reading of a trial, and by the flag's name.
    options
        .validate()
        .map_err(|e| CliError::input(format!("--harmonics {}: {e}", args.harmonics)))?;
    let (gait, steps, source) = gait_of(args)?;
    let report = analyse(&gait, &options)
        .map_err(|e| CliError::failure(format!("the asymmetry analysis failed: {e}")))?;
    if args.json {
        return print_stdout(&report_json(
            &report,
            steps.as_ref(),
            source.json,
            &source.meta,
        )?);
    }
    print_stdout(&report_text(&source.text, &report, steps.as_ref()))
}

/// The gait of --measured, or else of a model walk with its step lengths.
fn gait_of(args: &AsymmetryArgs) -> CliResult<(MeasuredGait, Option<StepLengthAsymmetry>, Source)> {
    match &args.measured {
        Some(path) => {
            let (g, src) = measured(path, &args.heel_strikes)?;
            let meta = Meta::new().with(
                "model",
                serde_json::json!({
                    "name": path.display().to_string(),
                    "source": "a measured trial",
                }),
            );
            let source = Source {
                text: src.clone(),
                json: src,
                meta,
            };
            Ok((g, None, source))
        }
        None => {
            let (g, st, src) = model_walk(args)?;
            Ok((g, Some(st), src))
        }
    }
}

/// Units of the asymmetry JSON's keys whose names do not say them. A phase difference
/// PD (paper Section 7.2.2) is a time difference over the stride time, a fraction of
/// the stride; its readings' `deviation` is PD - 0.5, and a PD's `mean` and `sd` (as
/// `pd_xcorr.mean`, ...) take its unit. The correlation peak is a correlation
/// coefficient; the harmonic number `k` and the options are counts.
const ASYMMETRY_UNITS: &[(&str, &str)] = &[
    ("pd", "1 (fraction of the stride time)"),
    ("equivalent_pd", "1 (fraction of the stride time)"),
    ("deviation", "1 (fraction of the stride time)"),
    ("pd_xcorr", "1 (fraction of the stride time)"),
    ("pd_harmonic", "1 (fraction of the stride time)"),
    ("pd_heel_strike", "1 (fraction of the stride time)"),
    ("hip_pd_xcorr", "1 (fraction of the stride time)"),
    ("knee_pd_xcorr", "1 (fraction of the stride time)"),
    ("peak_correlation", "1 (correlation coefficient)"),
    ("k", "1 (harmonic number)"),
    ("strides", "1"),
    ("harmonics", "1"),
    ("points_per_cycle", "1"),
    ("right_length_scale", "1"),
];

/// The report's JSON with `step_length_m` (m; nulls for a measured gait), `source`,
/// the run's `meta` and the `units` of every number.
fn report_json(
    report: &AsymmetryReport,
    steps: Option<&StepLengthAsymmetry>,
    source: String,
    meta: &Meta,
) -> CliResult<String> {
    let mut v = serde_json::to_value(report).map_err(|e| CliError::failure(e.to_string()))?;
    v["step_length_m"] = match steps {
        Some(st) => {
            serde_json::json!({"left": st.left_m, "right": st.right_m, "symmetry_index": st.symmetry_index})
        }
        None => serde_json::json!({"left": null, "right": null}),
    };
    v["source"] = serde_json::Value::String(source);
    crate::meta::json_with_meta(&v, meta, ASYMMETRY_UNITS)
}
