//! `limb reproduce`: the paper's study end to end, for all four populations and both
//! inertia conventions, as a self-contained Markdown report with SVG figures and a JSON
//! file of every number in it. The computed numbers stand next to the values the paper
//! printed, each difference stated; nothing is tuned to match (docs/paper-notes.md).

use crate::cmd::chaos::{method_text, poincare_plot};
use crate::error::{CliError, CliResult};
use crate::output::{json_text, percent, write_atomic};
use crate::plot::trajectory_figure;
use clap::Args;
use model_core::analysis::chaos::{
    lyapunov_max, poincare_section, Classification, LyapunovOptions, LyapunovReport,
    PoincareOptions, PoincareSection,
};
use model_core::analysis::modes::PaperComparison;
use model_core::data::population::{
    FigureResults, InertiaConvention, PaperResults, Population, PopulationTable, PrintedValue,
};
use model_core::gait::{GaitOptions, GaitReport, HalfPeriodDefinition};
use model_core::model::leg::PaperLeg;
use model_core::simulate::{simulate, KneePolicy, Simulation, SimulationOptions};
use model_core::Dynamics;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `limb reproduce`.
#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Directory for the report (created if missing): report.md, report.json, figures/.
    #[arg(long, default_value = "report")]
    pub out_dir: PathBuf,
}

/// The tolerance within which a recomputed value counts as reproducing a printed one.
const AGREES: f64 = 1e-3;

/// Amplitude of the small-angle run of Figure 3 (rad): the paper gives none.
const FIGURE3_AMPLITUDE: f64 = 1.0 * std::f64::consts::PI / 180.0;

/// One run of the paper's Section 5.2 / 6 and its gait numbers.
#[derive(Serialize, Clone)]
pub struct FigureRun {
    /// `figure3`, `figure4`, `figure5`.
    pub figure: &'static str,
    pub population: String,
    pub inertia: &'static str,
    pub knee: &'static str,
    /// (theta1, theta2, omega1, omega2) at t = 0 (rad, rad/s).
    pub initial_state: [f64; 4],
    pub t_end_s: f64,
    /// T1/2 from swings (docs/conventions.md), s.
    pub half_period_swings_s: f64,
    /// T1/2 from zero crossings of theta1 (the paper's reading), s.
    pub half_period_zero_crossings_s: f64,
    pub theta1_max_rad: f64,
    pub cadence_steps_per_min: f64,
    pub cadence_steps_per_h: f64,
    /// (L1 + L2) sin(2 theta1,max), m.
    pub step_length_m: f64,
    pub speed_m_s: f64,
    pub speed_km_h: f64,
    pub swings: usize,
    pub max_energy_drift: f64,
    pub hyperextension_fraction: f64,
    pub rhs_evaluations: u64,
}

/// Modes of one population under one convention.
#[derive(Serialize, Clone)]
pub struct ModesRow {
    pub population: String,
    pub inertia: &'static str,
    pub slow_omega_rad_s: f64,
    pub slow_ratio: f64,
    pub fast_omega_rad_s: f64,
    pub fast_ratio: f64,
    pub approximation_omega_rad_s: f64,
    pub approximation_ratio: f64,
    pub printed_omega_rad_s: Option<f64>,
    pub printed_ratio: Option<f64>,
}

/// Integration time of the chaos test (s): the threshold there is 0.069 /s.
const CHAOS_T_END: f64 = 1000.0;

/// Release angle (rad) of the chaos test's positive control: the same leg from rest
/// at 150 deg, far above the paper's states, where the motion is known to be chaotic.
const CHAOS_CONTROL_ANGLE: f64 = 150.0 * std::f64::consts::PI / 180.0;

/// lambda_max of one run of the chaos test (Section 5.2, docs/paper-notes.md item 5).
#[derive(Serialize, Clone)]
pub struct ChaosRow {
    /// `figure4`, `figure5`, or `control` (the positive control).
    pub run: &'static str,
    /// (theta1, theta2, omega1, omega2) at t = 0 (rad, rad/s).
    pub initial_state: [f64; 4],
    pub t_end_s: f64,
    pub renormalisation_interval_s: f64,
    pub lyapunov_max_per_s: f64,
    /// The threshold lambda_max was compared with, at t_end (1/s).
    pub threshold_per_s: f64,
    /// `regular` or `chaotic`.
    pub classification: &'static str,
    /// lambda(t_end) / lambda(t_end / 2): about 1 if converged, near 1/2 if regular.
    pub half_time_ratio: f64,
    /// ln |v(t_end)| / |v(0)|.
    pub log_growth: f64,
    /// max - min of lambda(t) over the last 20 % (1/s).
    pub spread_per_s: f64,
    pub energy_drift: f64,
    pub rhs_evaluations: u64,
}

/// The chaos test of the paper's claim for its Figures 4 and 5.
#[derive(Serialize)]
pub struct ChaosData {
    pub population: &'static str,
    pub inertia: &'static str,
    pub method: String,
    /// The classification rule in words.
    pub rule: String,
    pub runs: Vec<ChaosRow>,
    /// The Poincare section of the Figure 5 run: its SVG and number of crossings.
    pub poincare_figure5_file: String,
    pub poincare_figure5_crossings: usize,
    /// `not supported` (both regular), `supported` (both chaotic) or `mixed`.
    pub verdict: &'static str,
}

/// Everything the report states, as numbers.
#[derive(Serialize)]
pub struct ReportData {
    pub modes: Vec<ModesRow>,
    pub runs: Vec<FigureRun>,
    pub chaos: Option<ChaosData>,
}

fn run_figure(
    figure: &'static str,
    leg: &PaperLeg,
    population: &str,
    convention: InertiaConvention,
    knee: KneePolicy,
    x0: [f64; 4],
    t_end: f64,
    sample: bool,
) -> CliResult<(FigureRun, Simulation)> {
    let mut options = SimulationOptions::default().with_knee(knee);
    if sample {
        options = options.sample_every(0.01);
    }
    let run = simulate(leg, &x0, t_end, &options).map_err(|e| {
        CliError::failure(format!(
            "{figure} ({population}, {}): the simulation failed: {e}",
            convention.as_str()
        ))
    })?;
    let gait = |definition| -> CliResult<GaitReport> {
        run.gait_numbers(&GaitOptions {
            half_period: definition,
            ..GaitOptions::default()
        })
        .map_err(|e| CliError::failure(format!("{figure} ({population}): no gait numbers: {e}")))
    };
    let by_swings = gait(HalfPeriodDefinition::Swings)?;
    let by_zeros = gait(HalfPeriodDefinition::ZeroCrossings)?;
    let row = FigureRun {
        figure,
        population: population.to_string(),
        inertia: convention.as_str(),
        knee: knee.as_str(),
        initial_state: x0,
        t_end_s: run.t_end_s,
        half_period_swings_s: by_swings.half_period_s,
        half_period_zero_crossings_s: by_zeros.half_period_s,
        theta1_max_rad: by_swings.theta1_max_rad,
        cadence_steps_per_min: by_swings.cadence_steps_per_min,
        cadence_steps_per_h: by_swings.cadence_steps_per_h,
        step_length_m: by_swings.step_length_m,
        speed_m_s: by_swings.speed_m_s,
        speed_km_h: by_swings.speed_km_h,
        swings: by_swings.swings,
        max_energy_drift: run.energy.max_drift,
        hyperextension_fraction: run.hyperextension_fraction,
        rhs_evaluations: run.stats.rhs_evaluations,
    };
    Ok((row, run))
}

fn figure_state(f: &FigureResults) -> [f64; 4] {
    [f.theta1_0.si, f.theta2_0.si, f.omega1_0.si, f.omega2_0.si]
}

fn rel(computed: f64, printed: f64) -> f64 {
    (computed - printed) / printed
}

fn verdict(computed: f64, printed: f64) -> &'static str {
    if rel(computed, printed).abs() <= AGREES {
        "agrees"
    } else {
        "differs"
    }
}

fn printed_cell(p: &PrintedValue) -> String {
    format!("{} {}", p.value, p.unit)
}

/// Builds the report in memory: (markdown, data, figures as (file name, svg)).
pub fn build() -> CliResult<(String, ReportData, Vec<(String, String)>)> {
    let table = PopulationTable::embedded()?;
    let printed = PaperResults::embedded()?;
    let populations: Vec<&Population> = table
        .names()
        .into_iter()
        .map(|n| table.get(n))
        .collect::<Result<_, _>>()?;
    let conventions = [InertiaConvention::Paper, InertiaConvention::Rigid];
    let mut md = String::new();
    let mut figures = Vec::new();
    let mut data = ReportData {
        modes: Vec::new(),
        runs: Vec::new(),
        chaos: None,
    };

    let _ = writeln!(md, "# Reproduction of Dantchev, Nikolov & Nikolova, *Mathematical Model of Human Walking* (Biomechanics 2026, 6(2), 42)\n");
    let _ = writeln!(md, "Generated by `limb reproduce` (limb {}). Every number below is computed by limb from Table 1; the values the paper printed stand beside them with the relative difference (computed - printed)/printed. \"agrees\" means within {} %. Nothing is tuned to match (see `docs/paper-notes.md` for where the paper is inconsistent).\n", env!("CARGO_PKG_VERSION"), AGREES * 100.0);
    let _ = writeln!(md, "Conventions: SI units; angles absolute from the downward vertical, positive forward; g = {} m/s^2 (the paper's value). Two inertia conventions: `paper`, I = (Ixx + Iyy - Izz)/2 + m C^2 (Eq. 32), and `rigid`, I = (Ixx + Iyy)/2 + m C^2. Runs use DOP853 at rtol = atol = 1e-10 with events located to 1e-12 s.\n", populations[0].gravity);

    // Table 1.
    let _ = writeln!(md, "## 1. Table 1: the data\n");
    let _ = writeln!(md, "| population | study | segment | L [cm] | m [kg] | c [%] | Ixx, Iyy, Izz [kg cm^2] | C [m] | I_joint paper [kg m^2] | I_joint rigid [kg m^2] |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for p in &populations {
        for s in &p.segments {
            let pr = &s.printed;
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {}, {}, {} | {:.4} | {:.5} | {:.5} |",
                p.name,
                p.study.as_deref().unwrap_or(""),
                s.name,
                pr.length,
                pr.mass,
                pr.com,
                pr.moments.xx,
                pr.moments.yy,
                pr.moments.zz,
                s.com_distance(),
                s.joint_inertia(InertiaConvention::Paper),
                s.joint_inertia(InertiaConvention::Rigid)
            );
        }
    }
    for w in table.warnings() {
        let _ = writeln!(md, "\n> Note: {w}");
    }

    // Equations.
    let _ = writeln!(md, "\n## 2. The derived equations\n");
    let _ = writeln!(md, "Derived at compile time by `limb_model!` from the declaration of the two-segment leg (the paper's Eq. 16, 21-31 and 33-34, with the signs the extraction lost re-derived). Full list, including the Jacobian: `limb equations`.\n");
    let set = PaperLeg::equations();
    let _ = writeln!(md, "```text");
    for name in [
        "K", "V", "L", "H", "EL1", "EL2", "Delta0", "a1", "a2", "a3", "a4", "a5", "a6", "M0[1][1]",
        "M0[1][2]", "M0[2][2]", "K0[1][1]", "K0[2][2]",
    ] {
        if let Some(e) = set.get(name) {
            let _ = writeln!(md, "{name} = {}", e.text);
        }
    }
    let _ = writeln!(md, "theta1'' = a1 - a2*omega1^2 - a3*omega2^2\ntheta2'' = a4 + a5*omega1^2 + a6*omega2^2\n```\n");

    // Modes.
    let _ = writeln!(md, "## 3. Normal modes (Section 5.1, Eq. 36-38)\n");
    let _ = writeln!(md, "Exact: the two modes of the linearised system M theta'' + K theta = 0 (det(K - omega^2 M) = 0). Approximation: the paper's Eq. 36-37 (which set A2 = A1 inside the linear equations, docs/paper-notes.md item 1). Printed: Eq. 38.\n");
    let mut comparisons = Vec::new();
    for conv in conventions {
        let _ = writeln!(md, "### Inertia convention `{}`\n", conv.as_str());
        let _ = writeln!(md, "| population | exact slow omega [rad/s] | r | exact fast omega [rad/s] | r | Eq. 36-37 omega [rad/s] | r | printed omega | printed r | Eq. 36-37 vs printed (omega, r) | exact slow vs printed (omega, r) |");
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
        for p in &populations {
            let leg = PaperLeg::from_chain(&p.chain_parameters(conv))?;
            let cmp = PaperComparison::for_population(p, conv, &leg.linearisation(), &printed)?;
            let (pw, pr) = match &cmp.printed {
                Some(x) => (format!("{}", x.omega), format!("{}", x.r)),
                None => ("-".into(), "-".into()),
            };
            let fmt_d = |d: &Option<model_core::analysis::modes::RelativeDifference>| match d {
                Some(d) => {
                    let v = if d.omega.abs() <= AGREES && d.r.abs() <= AGREES {
                        "reproduced"
                    } else {
                        "not reproduced"
                    };
                    format!("{}, {} ({v})", percent(d.omega), percent(d.r))
                }
                None => "-".into(),
            };
            let _ = writeln!(
                md,
                "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {pw} | {pr} | {} | {} |",
                p.name,
                cmp.slow.omega,
                cmp.slow.shape[1],
                cmp.fast.omega,
                cmp.fast.shape[1],
                cmp.approximation.omega,
                cmp.approximation.r,
                fmt_d(&cmp.approximation_vs_printed),
                fmt_d(&cmp.exact_vs_printed)
            );
            data.modes.push(ModesRow {
                population: p.name.clone(),
                inertia: conv.as_str(),
                slow_omega_rad_s: cmp.slow.omega,
                slow_ratio: cmp.slow.shape[1],
                fast_omega_rad_s: cmp.fast.omega,
                fast_ratio: cmp.fast.shape[1],
                approximation_omega_rad_s: cmp.approximation.omega,
                approximation_ratio: cmp.approximation.r,
                printed_omega_rad_s: cmp.printed.as_ref().map(|x| x.omega),
                printed_ratio: cmp.printed.as_ref().map(|x| x.r),
            });
            comparisons.push((p.name.clone(), conv, cmp));
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(md, "Eq. 36-37 reproduce the printed Eq. 38 for the Bulgarian data; for the other populations Table 1 does not give the printed numbers (docs/paper-notes.md item 2). The slow exact mode has r = A2/A1 > 1: whenever it swings the thigh forward it hyperextends the knee (docs/paper-notes.md item 6). The paper does not mention the fast mode.\n");

    // Figures.
    let _ = writeln!(
        md,
        "## 4. Figures 3-5 recomputed (Bulgarian data, as in the paper)\n"
    );
    let bulgarian = table.get("bulgarian")?;
    for conv in conventions {
        let leg = PaperLeg::from_chain(&bulgarian.chain_parameters(conv))?;
        let cmp = &comparisons
            .iter()
            .find(|(n, c, _)| n == "bulgarian" && *c == conv)
            .expect("computed above")
            .2;
        let r = cmp.slow.shape[1];
        let fig3 = [FIGURE3_AMPLITUDE, r * FIGURE3_AMPLITUDE, 0.0, 0.0];
        for (figure, x0, caption) in [
            ("figure3", fig3, format!("released from rest on the exact slow mode shape, theta1(0) = 1 deg, theta2(0) = r theta1(0) with r = {r:.4} (the paper plots its small-angle solution with omega = 4.709 rad/s, r = 1.618 and gives no amplitude)")),
            ("figure4", figure_state(&printed.figure4), "theta1(0) = theta2(0) = 5 pi/100 rad (9 deg), omega1(0) = omega2(0) = 0.1 rad/s".to_string()),
            ("figure5", figure_state(&printed.figure5), "theta1(0) = theta2(0) = 5 pi/36 rad (25 deg), omega1(0) = omega2(0) = 0.1 rad/s".to_string()),
        ] {
            let (row, run) = run_figure(figure, &leg, "bulgarian", conv, KneePolicy::Ignore, x0, 20.0, true)?;
            let samples = run.samples.as_ref().ok_or_else(|| CliError::failure("the figure run kept no samples"))?;
            let file = format!("figures/{figure}_bulgarian_{}.svg", conv.as_str());
            let title = format!("{figure} recomputed: Bulgarian, inertia {}, 20 s", conv.as_str());
            figures.push((file.clone(), trajectory_figure(&title, &samples.t, &samples.theta[0], &samples.theta[1], &samples.omega[0], &samples.omega[1])?));
            let _ = writeln!(md, "### {} (inertia `{}`)\n\n{caption}.\n\n![{figure}]({file})\n", figure.replace("figure", "Figure "), conv.as_str());
            let _ = writeln!(md, "T1/2 = {:.4} s (swings), {:.4} s (zero crossings); theta1,max = {:.2} deg; knee hyperextended {:.1} % of the run; max relative energy drift {:.1e}.\n", row.half_period_swings_s, row.half_period_zero_crossings_s, row.theta1_max_rad.to_degrees(), 100.0 * row.hyperextension_fraction, row.max_energy_drift);
            data.runs.push(row);
        }
    }

    // Section 6 for every population.
    let _ = writeln!(md, "## 5. Section 6: gait numbers recomputed\n");
    let sa = &printed.small_angle;
    let _ = writeln!(md, "### Small angles (Section 6, paragraph 3)\n");
    let _ = writeln!(md, "| population | inertia | T = 2 pi/omega, Eq. 36 [s] | T1/2 [s] | exact slow T1/2 [s] | steps/h = 3600/T1/2 | speed at the assumed 0.6 m step [km/h] |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for (name, conv, cmp) in &comparisons {
        let a = &cmp.approximation;
        let steps_h = 3600.0 / a.half_period;
        let speed = sa.assumed_step_length.si / a.half_period * 3.6;
        let _ = writeln!(
            md,
            "| {name} | {} | {:.3} | {:.3} | {:.3} | {:.0} | {:.2} |",
            conv.as_str(),
            a.period,
            a.half_period,
            cmp.slow.half_period,
            steps_h,
            speed
        );
    }
    let bg = &comparisons[0].2.approximation;
    let _ = writeln!(
        md,
        "\nPrinted: T = {} ({}), T1/2 = {} ({}), cadence {} and speed {} (at the assumed step {}). Recomputed (Bulgarian, paper): T {} ({}), T1/2 {} ({}). The printed cadence {} is not 3600/T1/2 = {:.0} steps/h ({}); the printed speed {} follows from the printed cadence times 0.6 m, not from T1/2 (docs/paper-notes.md item 3).\n",
        printed_cell(&sa.period),
        sa.period.location,
        printed_cell(&sa.half_period),
        sa.half_period.location,
        printed_cell(&sa.cadence),
        printed_cell(&sa.speed),
        printed_cell(&sa.assumed_step_length),
        percent(rel(bg.period, sa.period.si)),
        verdict(bg.period, sa.period.si),
        percent(rel(bg.half_period, sa.half_period.si)),
        verdict(bg.half_period, sa.half_period.si),
        printed_cell(&sa.cadence),
        3600.0 / bg.half_period,
        percent(rel(3600.0 / bg.half_period, sa.cadence.value)),
        printed_cell(&sa.speed),
    );

    for (figure, f) in [("figure4", &printed.figure4), ("figure5", &printed.figure5)] {
        let _ = writeln!(
            md,
            "### {} initial state (Section 6, paragraph 4)\n",
            figure.replace("figure", "Figure ")
        );
        let _ = writeln!(md, "| population | inertia | knee | T1/2 swings [s] | T1/2 zero crossings [s] | theta1,max [deg] | cadence [steps/min] | step length [m] | speed [km/h] | hyperextended |");
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
        for conv in conventions {
            for p in &populations {
                let leg = PaperLeg::from_chain(&p.chain_parameters(conv))?;
                for knee in [KneePolicy::Ignore, KneePolicy::Lock] {
                    // Section 4 already ran the Bulgarian free-knee figures.
                    let done = data.runs.iter().find(|r| {
                        r.figure == figure
                            && r.population == p.name
                            && r.inertia == conv.as_str()
                            && r.knee == knee.as_str()
                    });
                    let (row, new) = match done {
                        Some(r) => (r.clone(), false),
                        None => {
                            let (row, _) = run_figure(
                                figure,
                                &leg,
                                &p.name,
                                conv,
                                knee,
                                figure_state(f),
                                f.duration.si,
                                false,
                            )?;
                            (row, true)
                        }
                    };
                    let _ = writeln!(
                        md,
                        "| {} | {} | {} | {:.4} | {:.4} | {:.2} | {:.1} | {:.4} | {:.3} | {:.1} % |",
                        p.name,
                        conv.as_str(),
                        knee.as_str(),
                        row.half_period_swings_s,
                        row.half_period_zero_crossings_s,
                        row.theta1_max_rad.to_degrees(),
                        row.cadence_steps_per_min,
                        row.step_length_m,
                        row.speed_km_h,
                        100.0 * row.hyperextension_fraction
                    );
                    if new {
                        data.runs.push(row);
                    }
                }
            }
        }
        let bg = data
            .runs
            .iter()
            .find(|r| {
                r.figure == figure
                    && r.population == "bulgarian"
                    && r.inertia == "paper"
                    && r.knee == "ignore"
            })
            .cloned()
            .expect("the Bulgarian figure run");
        let speed_paper_step = f.step_length.si / f.half_period.si * 3.6;
        let _ = writeln!(
            md,
            "\nPrinted ({}): T1/2 = {} (read off the plot), step length {} ((L1 + L2) sin({})), speed {}. Recomputed (Bulgarian, paper, free knee): T1/2 = {:.4} s by swings ({} {}), {:.4} s by zero crossings ({} {}); step length {:.4} m ({} {}); speed {:.3} km/h ({} {}). The printed step length over the printed T1/2 would be {:.2} km/h. On the printed speed: {}.\n",
            f.half_period.location,
            printed_cell(&f.half_period),
            printed_cell(&f.step_length),
            printed_cell(&f.step_angle),
            printed_cell(&f.speed),
            bg.half_period_swings_s,
            percent(rel(bg.half_period_swings_s, f.half_period.si)),
            verdict(bg.half_period_swings_s, f.half_period.si),
            bg.half_period_zero_crossings_s,
            percent(rel(bg.half_period_zero_crossings_s, f.half_period.si)),
            verdict(bg.half_period_zero_crossings_s, f.half_period.si),
            bg.step_length_m,
            percent(rel(bg.step_length_m, f.step_length.si)),
            verdict(bg.step_length_m, f.step_length.si),
            bg.speed_km_h,
            percent(rel(bg.speed_km_h, f.speed.value)),
            verdict(bg.speed_km_h, f.speed.value),
            speed_paper_step,
            f.speed.note.as_deref().unwrap_or("no note"),
        );
    }
    let fig5 = data
        .runs
        .iter()
        .find(|r| {
            r.figure == "figure5"
                && r.population == "bulgarian"
                && r.inertia == "paper"
                && r.knee == "ignore"
        })
        .cloned()
        .expect("the Bulgarian Figure 5 run");
    let c = &printed.conclusion;
    let _ = writeln!(
        md,
        "### Section 8: the maximal passive speed\n\nPrinted: {} at theta1 about {} ({}). Recomputed from the Figure 5 run: {:.3} km/h ({} {}).\n",
        printed_cell(&c.max_speed),
        printed_cell(&c.amplitude),
        c.max_speed.location,
        fig5.speed_km_h,
        percent(rel(fig5.speed_km_h, c.max_speed.value)),
        verdict(fig5.speed_km_h, c.max_speed.value)
    );
    chaos_section(&mut md, &mut data, &mut figures, &printed, &table)?;
    let _ = writeln!(md, "## 7. Notes\n\n- Gait numbers follow docs/conventions.md: a swing runs between turning points of the thigh (zeros of omega1) on opposite sides of the vertical, same-side wiggles merged; T1/2 is the mean swing duration; the step length is the paper's (L1 + L2) sin(2 theta1,max); speed = step length / T1/2; cadence = 1/T1/2.\n- The `lock` rows put an inelastic knee stop on the leg (theta2 <= theta1, after Eq. 29), which the paper states but does not impose.\n- `report.json` holds every number in this report.");
    Ok((md, data, figures))
}

/// Runs the command.
pub fn run(args: &ReproduceArgs) -> CliResult {
    let started = std::time::Instant::now();
    let (md, data, figures) = build()?;
    let dir = &args.out_dir;
    std::fs::create_dir_all(dir.join("figures")).map_err(|e| {
        CliError::input(format!(
            "cannot create the report directory {}: {e}",
            dir.display()
        ))
    })?;
    for (name, svg) in &figures {
        write_atomic(&dir.join(name), svg.as_bytes())?;
    }
    write_atomic(&dir.join("report.json"), json_text(&data)?.as_bytes())?;
    let report = dir.join("report.md");
    write_atomic(&report, md.as_bytes())?;
    println!(
        "limb: wrote {} ({} figures, report.json) in {:.2} s",
        report.display(),
        figures.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn chaos_row(run: &'static str, r: &LyapunovReport) -> ChaosRow {
    let mut x0 = [0.0; 4];
    x0.copy_from_slice(&r.initial_state);
    ChaosRow {
        run,
        initial_state: x0,
        t_end_s: r.t_end_s,
        renormalisation_interval_s: r.renormalisation_interval_s,
        lyapunov_max_per_s: r.lyapunov_max_per_s,
        threshold_per_s: r.threshold_per_s,
        classification: r.classification.as_str(),
        half_time_ratio: r.convergence.half_time_ratio,
        log_growth: r.convergence.log_growth,
        spread_per_s: r.convergence.spread_per_s,
        energy_drift: r.energy_drift,
        rhs_evaluations: r.stats.rhs_evaluations,
    }
}

/// Section 6: lambda_max over 1000 s for the Figure 4 and 5 states (and a positive
/// control), the verdict that follows, and the Poincare section of Figure 5.
fn chaos_section(
    md: &mut String,
    data: &mut ReportData,
    figures: &mut Vec<(String, String)>,
    printed: &PaperResults,
    table: &PopulationTable,
) -> CliResult {
    let convention = InertiaConvention::Paper;
    let leg = PaperLeg::from_chain(&table.get("bulgarian")?.chain_parameters(convention))?;
    let options = LyapunovOptions::default().until(CHAOS_T_END);
    let fig4 = figure_state(&printed.figure4);
    let fig5 = figure_state(&printed.figure5);
    let a = CHAOS_CONTROL_ANGLE;
    let control = [a, a, 0.0, 0.0];
    let poincare_options = PoincareOptions {
        t_end_s: CHAOS_T_END,
        method: options.method,
        ..PoincareOptions::default()
    };
    // Four independent integrations: side by side.
    let (runs, section) = std::thread::scope(|s| {
        let handles: Vec<_> = [("figure4", fig4), ("figure5", fig5), ("control", control)]
            .into_iter()
            .map(|(name, x0)| {
                let (leg, options) = (&leg, &options);
                s.spawn(move || (name, lyapunov_max(leg, &x0, options)))
            })
            .collect();
        let section = poincare_section(&leg, &fig5, &poincare_options);
        let runs: Vec<_> = handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect();
        (runs, section)
    });
    let mut reports: Vec<(&'static str, LyapunovReport)> = Vec::new();
    for (name, r) in runs {
        let r = r.map_err(|e| CliError::failure(format!("chaos test, {name}: {e}")))?;
        reports.push((name, r));
    }
    let section: PoincareSection =
        section.map_err(|e| CliError::failure(format!("chaos test, Poincare section: {e}")))?;
    let criterion = &reports[0].1.criterion;
    let threshold = criterion.threshold_per_s;

    let _ = writeln!(md, "## 6. Chaos: the claim of Section 5.2 tested\n");
    let _ = writeln!(md, "Section 5.2 takes the phase curves of Figures 4 and 5, which do not close, as an element of chaos. A quasi-periodic motion, two modes of incommensurate frequencies superposed, does not close either (docs/paper-notes.md item 5). The test that tells them apart is the maximal Lyapunov exponent lambda_max, the mean exponential rate at which neighbouring trajectories separate: `limb chaos` (Benettin's method on the variational equations of the exact Jacobian, one tangent vector renormalised every {} s) over {} s with {}, Bulgarian data, inertia `paper`, free knee. The rule: {}; at t_end = {} s the threshold is {:.4} 1/s, and exponents below it cannot be told from a regular orbit's ln(t)/t decay in that time. As a positive control the same leg is released from rest at {:.0} deg.\n",
        options.renormalisation_interval_s, CHAOS_T_END, method_text(&options.method), criterion.rule, CHAOS_T_END, threshold, CHAOS_CONTROL_ANGLE.to_degrees());
    let _ = writeln!(md, "| run | theta1(0) = theta2(0) | omega1(0) = omega2(0) [rad/s] | lambda_max({} s) [1/s] | threshold [1/s] | lambda_max / threshold | lambda(t_end) / lambda(t_end/2) | ln growth | spread, last 20 % [1/s] | energy drift | classification |", CHAOS_T_END);
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, r) in &reports {
        let x = &r.initial_state;
        let label = match *name {
            "figure4" => "Figure 4",
            "figure5" => "Figure 5",
            _ => "control",
        };
        let _ = writeln!(
            md,
            "| {label} | {:.4} rad ({:.0} deg) | {} | {:.4e} | {:.4e} | {:.3} | {:.3} | {:.2} | {:.3e} | {:.1e} | **{}** |",
            x[0],
            x[0].to_degrees(),
            x[2],
            r.lyapunov_max_per_s,
            r.threshold_per_s,
            r.lyapunov_max_per_s / r.threshold_per_s,
            r.convergence.half_time_ratio,
            r.convergence.log_growth,
            r.convergence.spread_per_s,
            r.energy_drift,
            r.classification
        );
    }
    let paper: Vec<&LyapunovReport> = reports[..2].iter().map(|(_, r)| r).collect();
    let chaotic = paper
        .iter()
        .filter(|r| r.classification == Classification::Chaotic)
        .count();
    let control = &reports[2].1;
    let control_text = format!(
        "The control from {:.0} deg gives lambda_max = {:.3} 1/s, {:.1} times the threshold, with lambda(t_end)/lambda(t_end/2) = {:.2}: {}.",
        CHAOS_CONTROL_ANGLE.to_degrees(),
        control.lyapunov_max_per_s,
        control.lyapunov_max_per_s / control.threshold_per_s,
        control.convergence.half_time_ratio,
        if control.classification == Classification::Chaotic {
            "the test detects chaos in this leg where there is chaos"
        } else {
            "the test did not detect chaos even there, so its negative verdicts above carry less weight"
        }
    );
    let verdict = match chaotic {
        0 => {
            let _ = writeln!(md, "\n**Verdict: the claim is not supported.** Over {} s both motions are regular: lambda_max is {:.3} (Figure 4) and {:.3} (Figure 5) times the threshold, and it still falls like ln(t)/t (lambda(t_end)/lambda(t_end/2) = {:.2} and {:.2}, against about 1 for a converged positive exponent); the total log growth ln|v(t_end)|/|v(0)| of {:.1} and {:.1} means neighbouring trajectories separate about linearly in time, not exponentially. The phase curves do not close because the motion is quasi-periodic, not because it is chaotic. A finite run cannot exclude an exponent below {:.3} 1/s; it shows that nothing distinguishes these motions from regular ones over {} s. {control_text} The paper's two states lie in the leg's regular region.\n",
                CHAOS_T_END,
                paper[0].lyapunov_max_per_s / paper[0].threshold_per_s,
                paper[1].lyapunov_max_per_s / paper[1].threshold_per_s,
                paper[0].convergence.half_time_ratio,
                paper[1].convergence.half_time_ratio,
                paper[0].convergence.log_growth,
                paper[1].convergence.log_growth,
                threshold,
                CHAOS_T_END);
            "not supported"
        }
        2 => {
            let _ = writeln!(md, "\n**Verdict: the claim is supported.** Over {} s both motions are chaotic: lambda_max = {:.4} 1/s (Figure 4) and {:.4} 1/s (Figure 5), above the threshold {:.4} 1/s. {control_text}\n",
                CHAOS_T_END, paper[0].lyapunov_max_per_s, paper[1].lyapunov_max_per_s, threshold);
            "supported"
        }
        _ => {
            let _ = writeln!(md, "\n**Verdict: the claim holds for one figure only.** Over {} s Figure 4 is {} (lambda_max = {:.4} 1/s) and Figure 5 is {} (lambda_max = {:.4} 1/s), against the threshold {:.4} 1/s. {control_text}\n",
                CHAOS_T_END, paper[0].classification, paper[0].lyapunov_max_per_s, paper[1].classification, paper[1].lyapunov_max_per_s, threshold);
            "mixed"
        }
    };

    let file = "figures/poincare_figure5_bulgarian_paper.svg".to_string();
    figures.push((file.clone(), poincare_plot("Figure 5: ", &section)?));
    let _ = writeln!(md, "### Poincare section of the Figure 5 run\n\nThe crossings of theta1 = 0 with omega1 > 0 over {} s ({} points), theta2 against omega2. A regular (quasi-periodic) orbit draws a closed curve here, a chaotic one scatters its points over an area. Reproduce any of this, or map lambda_max against the initial angle: `limb chaos --theta1 25deg --theta2 25deg --poincare section.svg`, `limb chaos --sweep theta=5deg..90deg --steps 18 --plot sweep.svg`.\n\n![Poincare section, Figure 5]({file})\n",
        section.t_end_s, section.points.len());

    data.chaos = Some(ChaosData {
        population: "bulgarian",
        inertia: convention.as_str(),
        method: method_text(&options.method),
        rule: criterion.rule.clone(),
        runs: reports.iter().map(|(n, r)| chaos_row(n, r)).collect(),
        poincare_figure5_file: file,
        poincare_figure5_crossings: section.points.len(),
        verdict,
    });
    Ok(())
}
