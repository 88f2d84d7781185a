//! `limb modes`: the exact linearised normal modes of the leg (generalised eigenproblem
//! K v = omega^2 M v of Eq. 33-34), the paper's approximation (Eq. 36-37) and the values
//! it printed (Eq. 38), with their relative differences.

use crate::data::{leg, select, DataArgs};
use crate::error::CliResult;
use crate::output::{json_text, print_stdout};
use crate::render::{percent, quantity};
use clap::Args;
use model_core::analysis::modes::{residual, PaperComparison};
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
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct JsonMode {
    omega_rad_s: f64,
    period_s: f64,
    half_period_s: f64,
    amplitude_ratio: f64,
    /// max |K v - omega^2 M v| / (|K v| + |omega^2 M v|).
    residual: f64,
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
    modes: Vec<JsonMode>,
    paper_approximation: OmegaR,
    paper_printed: Option<OmegaR>,
    relative_differences: Differences,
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

/// Computes the comparison for the selected populations.
fn compute(args: &ModesArgs) -> CliResult<(Vec<PaperComparison>, Vec<f64>, Vec<[f64; 2]>)> {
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

/// Runs the command.
pub fn run(args: &ModesArgs) -> CliResult {
    let (cmps, gravity, residuals) = compute(args)?;
    if args.json {
        let populations = cmps
            .iter()
            .zip(&gravity)
            .zip(&residuals)
            .map(|((c, g), res)| JsonPopulation {
                name: c.population.clone(),
                inertia: c.convention.as_str(),
                gravity_m_s2: *g,
                modes: [&c.slow, &c.fast]
                    .iter()
                    .zip(res)
                    .map(|(m, r)| JsonMode {
                        omega_rad_s: m.omega,
                        period_s: m.period,
                        half_period_s: m.half_period,
                        amplitude_ratio: m.shape[1],
                        residual: *r,
                    })
                    .collect(),
                paper_approximation: omega_r(c.approximation.omega, c.approximation.r),
                paper_printed: c.printed.as_ref().map(|p| omega_r(p.omega, p.r)),
                relative_differences: Differences {
                    approximation_vs_exact: omega_r(
                        c.approximation_vs_exact.omega,
                        c.approximation_vs_exact.r,
                    ),
                    approximation_vs_printed: c
                        .approximation_vs_printed
                        .as_ref()
                        .map(|d| omega_r(d.omega, d.r)),
                    exact_vs_printed: c.exact_vs_printed.as_ref().map(|d| omega_r(d.omega, d.r)),
                },
                printed_reproduced: c.approximation_vs_printed.as_ref().map(modes_reproduced),
            })
            .collect();
        let individual = match args.data.individual()? {
            Some((ind, t)) => {
                let report = model_core::data::bsp::individual_report(&ind, t)
                    .map_err(|e| crate::error::CliError::input(e.to_string()))?;
                Some(JsonIndividual {
                    height_m: ind.height_m,
                    mass_kg: ind.mass_kg,
                    sex: ind.sex.to_string(),
                    bsp: t.as_str(),
                    citation: report.citation.clone(),
                    sagittal_swing_radius: model_core::data::bsp::SAGITTAL_SWING_RADIUS,
                })
            }
            None => None,
        };
        return print_stdout(&json_text(&JsonModes {
            populations,
            individual,
        })?);
    }
    let mut text = table(&cmps, &gravity, args.data.inertia);
    if let Some((ind, t)) = args.data.individual()? {
        text.push_str(&format!(
            "\nindividual: height {} m, mass {} kg, {}, body-segment parameters from {} ({}).\n{}\n",
            quantity(ind.height_m, 4),
            quantity(ind.mass_kg, 3),
            ind.sex,
            t.as_str(),
            model_core::data::bsp::individual_report(&ind, t).map_err(|e| crate::error::CliError::input(e.to_string()))?.citation,
            model_core::data::bsp::SAGITTAL_SWING_RADIUS
        ));
    }
    print_stdout(&text)
}

/// The human-readable table.
pub fn table(cmps: &[PaperComparison], gravity: &[f64], convention: InertiaConvention) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "Linearised normal modes of the swing leg (K v = omega^2 M v, Eq. 33-34)\ninertia convention {}: {}\n",
        convention.as_str(),
        convention.formula()
    ));
    for (c, g) in cmps.iter().zip(gravity) {
        s.push_str(&format!("\n{}  (g = {} m/s^2)\n", c.population, g));
        s.push_str("                                 omega [rad/s]  period [s]  half period [s]  r = A2/A1\n");
        let row = |label: &str, omega: f64, period: f64, half: f64, r: f64| {
            format!("  {label:<30} {omega:>12.4} {period:>11.4} {half:>16.4} {r:>10.4}\n")
        };
        s.push_str(&row(
            "exact, slow mode",
            c.slow.omega,
            c.slow.period,
            c.slow.half_period,
            c.slow.shape[1],
        ));
        s.push_str(&row(
            "exact, fast mode",
            c.fast.omega,
            c.fast.period,
            c.fast.half_period,
            c.fast.shape[1],
        ));
        let a = &c.approximation;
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
        let d = &c.approximation_vs_exact;
        s.push_str(&format!(
            "  approximation vs exact slow:   omega {}, r {}\n",
            percent(d.omega),
            percent(d.r)
        ));
        if let Some(d) = &c.approximation_vs_printed {
            let verdict = if modes_reproduced(d) {
                "reproduced to 0.1 %".to_string()
            } else {
                "NOT reproduced from Table 1 (see docs/paper-notes.md item 2); nothing is tuned"
                    .to_string()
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
    }
    s.push_str("\nThe paper's Eq. 36-37 set A2 = A1 inside the linear equations; the exact modes solve det(K - omega^2 M) = 0.\n");
    s
}
