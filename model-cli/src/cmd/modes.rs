//! `limb modes`: the exact linearised normal modes of the leg (generalised eigenproblem
//! K v = omega^2 M v of Eq. 33-34), the paper's approximation (Eq. 36-37) and the values
//! it printed (Eq. 38), with their relative differences.

use crate::data::{leg, select, DataArgs};
use crate::error::{CliError, CliResult};
use crate::meta::{json_with_meta, Meta};
use crate::model_source::{
    load, refuse_population_flags, LoadedModel, ModelArgs, ModelDescription, MODEL_FILE_INERTIA,
};
use crate::output::print_stdout;
use crate::render::{percent, quantity};
use clap::Args;
use model_core::analysis::modes::{normal_modes, residual, NormalMode, PaperComparison};
use model_core::data::bsp::{individual_report, BspTable, Individual, SAGITTAL_SWING_RADIUS};
use model_core::data::population::{InertiaConvention, PaperResults};
use model_core::model::leg::PaperLeg;
use model_core::study::verdict::modes_reproduced;
use model_core::Dynamics;
use serde::Serialize;

/// Arguments of `limb modes`.
#[derive(Args, Debug)]
pub struct ModesArgs {
    /// Population of Table 1 (bulgarian, russian, german, us-american) or `all`.
    #[arg(long, default_value = "all")]
    pub population: String,
    #[command(flatten)]
    pub data: DataArgs,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct JsonMode {
    omega_rad_s: f64,
    period_s: f64,
    half_period_s: f64,
    /// r = A2/A1; absent for a one-segment model.
    #[serde(skip_serializing_if = "Option::is_none")]
    amplitude_ratio: Option<f64>,
    /// max |K v - omega^2 M v| / (|K v| + |omega^2 M v|).
    residual: f64,
    /// With --model: the amplitudes of theta_1..theta_N relative to segment 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    shape: Option<Vec<f64>>,
}

#[derive(Serialize)]
struct OmegaR {
    omega_rad_s: f64,
    amplitude_ratio: f64,
}

#[derive(Serialize)]
struct Differences {
    /// (paper approximation - exact slow) / exact slow.
    approximation_vs_exact: OmegaR,
    /// (paper approximation - printed) / printed.
    approximation_vs_printed: Option<OmegaR>,
    /// (exact slow - printed) / printed.
    exact_vs_printed: Option<OmegaR>,
}

#[derive(Serialize)]
struct JsonPopulation {
    name: String,
    inertia: &'static str,
    gravity_m_s2: f64,
    /// With --model: the segments' declared names, proximal first, in the order of
    /// each mode's `shape`.
    #[serde(skip_serializing_if = "Option::is_none")]
    segments: Option<Vec<String>>,
    modes: Vec<JsonMode>,
    /// Eq. 36-37; absent for a model of other than two segments.
    #[serde(skip_serializing_if = "Option::is_none")]
    paper_approximation: Option<OmegaR>,
    paper_printed: Option<OmegaR>,
    #[serde(skip_serializing_if = "Option::is_none")]
    relative_differences: Option<Differences>,
    /// True when Eq. 36-37 with Table 1 reproduce the printed Eq. 38 to 0.1 %.
    printed_reproduced: Option<bool>,
}

#[derive(Serialize)]
struct JsonModes {
    populations: Vec<JsonPopulation>,
    /// For an individual: the body-segment table and which radius of gyration defines
    /// the moment for a swing in the sagittal plane, and why.
    #[serde(skip_serializing_if = "Option::is_none")]
    individual: Option<JsonIndividual>,
}

#[derive(Serialize)]
struct JsonIndividual {
    height_m: f64,
    mass_kg: f64,
    sex: String,
    bsp: &'static str,
    citation: String,
    sagittal_swing_radius: &'static str,
}

fn omega_r(omega: f64, r: f64) -> OmegaR {
    OmegaR {
        omega_rad_s: omega,
        amplitude_ratio: r,
    }
}

/// Per population: the comparison with the paper, gravity (m/s^2) and the residuals of
/// the slow and fast modes.
type Comparisons = (Vec<PaperComparison>, Vec<f64>, Vec<[f64; 2]>);

/// Computes the comparison for the selected populations.
fn compute(args: &ModesArgs) -> CliResult<Comparisons> {
    if let Some(chain) = args.data.individual_chain()? {
        let model = PaperLeg::from_chain(&chain)?;
        let lin = model.linearisation();
        let cmp = PaperComparison::new("individual", args.data.inertia, &chain, &lin, None)?;
        let residuals = vec![[residual(&lin, &cmp.slow), residual(&lin, &cmp.fast)]];
        return Ok((vec![cmp], vec![model.gravity()], residuals));
    }
    let table = args.data.table()?;
    let printed = PaperResults::embedded()?;
    let mut out = Vec::new();
    let mut gravity = Vec::new();
    let mut residuals = Vec::new();
    for population in select(&table, &args.population)? {
        let model = leg(population, args.data.inertia)?;
        let lin = model.linearisation();
        let cmp = PaperComparison::for_population(population, args.data.inertia, &lin, &printed)?;
        residuals.push([residual(&lin, &cmp.slow), residual(&lin, &cmp.fast)]);
        gravity.push(model.gravity());
        out.push(cmp);
    }
    Ok((out, gravity, residuals))
}

/// Runs the command: compute the modes, then print them as JSON or as a table.
pub fn run(args: &ModesArgs) -> CliResult {
    if let Some(model) = &args.model.model {
        refuse_population_flags()?;
        return run_model(args, &load(model)?);
    }
    let (cmps, gravity, residuals) = compute(args)?;
    let individual = args.data.individual()?;
    if args.json {
        let populations = cmps
            .iter()
            .zip(&gravity)
            .zip(&residuals)
            .map(|((c, g), res)| json_population(c, *g, res))
            .collect();
        let individual = individual
            .map(|(ind, t)| json_individual(&ind, t))
            .transpose()?;
        return print_stdout(&json_with_meta(
            &JsonModes {
                populations,
                individual,
            },
            &Meta::new(),
            &[],
        )?);
    }
    let mut text = table(&cmps, &gravity, args.data.inertia);
    if let Some((ind, t)) = individual {
        text.push_str(&individual_note(&ind, t)?);
    }
    print_stdout(&text)
}

/// The modes of a model file's chain: all N exact modes, slow first, with their shapes
/// relative to segment 1, and for two segments the paper's approximation beside them.
struct ModelModes {
    name: String,
    gravity: f64,
    modes: Vec<NormalMode>,
    residuals: Vec<f64>,
    /// Two segments only.
    comparison: Option<PaperComparison>,
}

fn model_modes<M: Dynamics>(loaded: &LoadedModel<M>) -> CliResult<ModelModes> {
    let d = &loaded.description;
    let lin = loaded.model.linearisation();
    let modes = normal_modes(&lin)?;
    let residuals = modes.iter().map(|m| residual(&lin, m)).collect();
    let comparison = if d.dof() == 2 {
        Some(PaperComparison::new(
            &d.name,
            InertiaConvention::Paper,
            &d.chain_parameters()?,
            &lin,
            None,
        )?)
    } else {
        None
    };
    Ok(ModelModes {
        name: d.name.clone(),
        gravity: loaded.model.gravity(),
        modes,
        residuals,
        comparison,
    })
}

/// `limb modes --model`: the modes of the model file, as JSON (today's contract, one
/// entry named after the model) or a table.
fn run_model<M: Dynamics>(args: &ModesArgs, loaded: &LoadedModel<M>) -> CliResult {
    let m = model_modes(loaded)?;
    if args.json {
        let mut entry = match &m.comparison {
            Some(c) => json_population(c, m.gravity, &[m.residuals[0], m.residuals[1]]),
            None => JsonPopulation {
                name: m.name.clone(),
                inertia: MODEL_FILE_INERTIA,
                gravity_m_s2: m.gravity,
                segments: None,
                modes: Vec::new(),
                paper_approximation: None,
                paper_printed: None,
                relative_differences: None,
                printed_reproduced: None,
            },
        };
        entry.inertia = MODEL_FILE_INERTIA;
        entry.segments = Some(loaded.description.segment_names.clone());
        entry.modes = m
            .modes
            .iter()
            .zip(&m.residuals)
            .map(|(mode, r)| JsonMode {
                omega_rad_s: mode.omega,
                period_s: mode.period,
                half_period_s: mode.half_period,
                amplitude_ratio: mode.ratio(),
                residual: *r,
                shape: Some(mode.shape.clone()),
            })
            .collect();
        return print_stdout(&json_with_meta(
            &JsonModes {
                populations: vec![entry],
                individual: None,
            },
            &Meta::new().with(
                "model",
                serde_json::json!({
                    "name": m.name,
                    "origin": loaded.description.origin,
                    "segments": loaded.description.segment_names,
                }),
            ),
            &[],
        )?);
    }
    print_stdout(&model_table(&loaded.description, &m))
}

/// The table of a model file's modes: omega, period, half period and the shape.
fn model_table(d: &ModelDescription, m: &ModelModes) -> String {
    let mut s = format!(
        "Linearised normal modes of {} (K v = omega^2 M v, Eq. 33-34)\nmodel {}: {}, g = {} m/s^2\n\n",
        m.name,
        d.origin,
        d.segments_text(),
        m.gravity
    );
    s.push_str(&format!(
        "  mode   omega [rad/s]  period [s]  half period [s]  shape (theta_i / theta_1 of {})\n",
        d.segment_names.join(", ")
    ));
    for (k, mode) in m.modes.iter().enumerate() {
        let shape: Vec<String> = mode.shape.iter().map(|a| format!("{a:.4}")).collect();
        s.push_str(&format!(
            "  {:<6} {:>13.4} {:>11.4} {:>16.4}  ({})\n",
            k + 1,
            mode.omega,
            mode.period,
            mode.half_period,
            shape.join(", ")
        ));
    }
    if let Some(c) = &m.comparison {
        let a = &c.approximation;
        s.push_str(&format!(
            "\n  paper's approximation (36-37): omega {:.4} rad/s, r = A2/A1 {:.4}\n",
            a.omega, a.r
        ));
        s.push_str(&difference_lines(c));
    }
    s
}

/// The JSON of one population: both exact modes with their residuals (`res`, slow then
/// fast), the paper's approximation and printed values, and the relative differences.
fn json_population(c: &PaperComparison, gravity: f64, res: &[f64; 2]) -> JsonPopulation {
    JsonPopulation {
        name: c.population.clone(),
        inertia: c.convention.as_str(),
        gravity_m_s2: gravity,
        segments: None,
        modes: [&c.slow, &c.fast]
            .iter()
            .zip(res)
            .map(|(m, r)| JsonMode {
                omega_rad_s: m.omega,
                period_s: m.period,
                half_period_s: m.half_period,
                amplitude_ratio: Some(m.shape[1]),
                residual: *r,
                shape: None,
            })
            .collect(),
        paper_approximation: Some(omega_r(c.approximation.omega, c.approximation.r)),
        paper_printed: c.printed.as_ref().map(|p| omega_r(p.omega, p.r)),
        relative_differences: Some(Differences {
            approximation_vs_exact: omega_r(
                c.approximation_vs_exact.omega,
                c.approximation_vs_exact.r,
            ),
            approximation_vs_printed: c
                .approximation_vs_printed
                .as_ref()
                .map(|d| omega_r(d.omega, d.r)),
            exact_vs_printed: c.exact_vs_printed.as_ref().map(|d| omega_r(d.omega, d.r)),
        }),
        printed_reproduced: c.approximation_vs_printed.as_ref().map(modes_reproduced),
    }
}

/// The body-segment table of an individual (cited) and the sagittal swing radius.
fn json_individual(ind: &Individual, t: BspTable) -> CliResult<JsonIndividual> {
    Ok(JsonIndividual {
        height_m: ind.height_m,
        mass_kg: ind.mass_kg,
        sex: ind.sex.to_string(),
        bsp: t.as_str(),
        citation: bsp_citation(ind, t)?,
        sagittal_swing_radius: SAGITTAL_SWING_RADIUS,
    })
}

/// The lines under the table that say whose leg it is (m, kg) and where its segments come from.
fn individual_note(ind: &Individual, t: BspTable) -> CliResult<String> {
    Ok(format!(
        "\nindividual: height {} m, mass {} kg, {}, body-segment parameters from {} ({}).\n{}\n",
        quantity(ind.height_m, 4),
        quantity(ind.mass_kg, 3),
        ind.sex,
        t.as_str(),
        bsp_citation(ind, t)?,
        SAGITTAL_SWING_RADIUS
    ))
}

/// The citation of the body-segment table used for `ind`.
fn bsp_citation(ind: &Individual, t: BspTable) -> CliResult<String> {
    individual_report(ind, t)
        .map(|report| report.citation)
        .map_err(|e| CliError::input(e.to_string()))
}

/// The human-readable table.
pub fn table(cmps: &[PaperComparison], gravity: &[f64], convention: InertiaConvention) -> String {
    let mut s = format!(
        "Linearised normal modes of the swing leg (K v = omega^2 M v, Eq. 33-34)\ninertia convention {}: {}\n",
        convention.as_str(),
        convention.formula()
    );
    for (c, g) in cmps.iter().zip(gravity) {
        s.push_str(&format!("\n{}  (g = {} m/s^2)\n", c.population, g));
        s.push_str(&mode_rows(c));
        s.push_str(&difference_lines(c));
    }
    s.push_str("\nThe paper's Eq. 36-37 set A2 = A1 inside the linear equations; the exact modes solve det(K - omega^2 M) = 0.\n");
    s
}

/// omega (rad/s), period and half period (s) and r = A2/A1 of the exact modes, the
/// paper's approximation and the values it printed, under a header line.
fn mode_rows(c: &PaperComparison) -> String {
    let row = |label: &str, omega: f64, period: f64, half: f64, r: f64| {
        format!("  {label:<30} {omega:>12.4} {period:>11.4} {half:>16.4} {r:>10.4}\n")
    };
    let mode =
        |label: &str, m: &NormalMode| row(label, m.omega, m.period, m.half_period, m.shape[1]);
    let a = &c.approximation;
    let mut s = String::from(
        "                                 omega [rad/s]  period [s]  half period [s]  r = A2/A1\n",
    );
    s.push_str(&mode("exact, slow mode", &c.slow));
    s.push_str(&mode("exact, fast mode", &c.fast));
    s.push_str(&row(
        "paper's approximation (36-37)",
        a.omega,
        a.period,
        a.half_period,
        a.r,
    ));
    match &c.printed {
        Some(p) => s.push_str(&format!(
            "  {:<30} {:>12.3} {:>11} {:>16} {:>10.3}\n",
            "paper printed (Eq. 38)", p.omega, "", "", p.r
        )),
        None => s.push_str("  paper printed (Eq. 38)         none for this population\n"),
    }
    s
}

/// The relative differences (%) approximation vs exact, approximation vs printed (with
/// the verdict of Eq. 38) and exact vs printed.
fn difference_lines(c: &PaperComparison) -> String {
    let d = &c.approximation_vs_exact;
    let mut s = format!(
        "  approximation vs exact slow:   omega {}, r {}\n",
        percent(d.omega),
        percent(d.r)
    );
    if let Some(d) = &c.approximation_vs_printed {
        let verdict = if modes_reproduced(d) {
            "reproduced to 0.1 %"
        } else {
            "NOT reproduced from Table 1 (see docs/paper-notes.md item 2); nothing is tuned"
        };
        s.push_str(&format!(
            "  approximation vs printed:      omega {}, r {}  -> {verdict}\n",
            percent(d.omega),
            percent(d.r)
        ));
    }
    if let Some(d) = &c.exact_vs_printed {
        s.push_str(&format!(
            "  exact slow vs printed:         omega {}, r {}\n",
            percent(d.omega),
            percent(d.r)
        ));
    }
    s
}
