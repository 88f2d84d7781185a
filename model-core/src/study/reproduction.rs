//! The paper's study end to end (Dantchev, Nikolov & Nikolova 2026), for all four
//! populations of Table 1 and both inertia conventions: the normal modes against
//! Eq. 36-38 (Section 5.1), Figures 3-5 recomputed, Section 6's gait numbers, Section
//! 8's maximal passive speed and the chaos test of Section 5.2. The computed numbers
//! stand next to the values the paper printed, each difference and verdict stated as
//! data; nothing is tuned to match (docs/paper-notes.md).
//!
//! [`reproduce`] runs the named steps in order: [`modes_study`], [`figure_runs`],
//! [`small_angle_study`], [`gait_tables`], [`max_speed`] and
//! [`chaos_test`].

use crate::analysis::chaos::ChaosError;
use crate::analysis::modes::{ModesError, PaperComparison};
use crate::data::population::{
    InertiaConvention, PaperResults, Population, PopulationError, PopulationTable,
};
use crate::data::units;
use crate::gait::{GaitError, GaitOptions, GaitReport, HalfPeriodDefinition};
use crate::model::chain::ParameterError;
use crate::model::dynamics::Dynamics;
use crate::model::leg::PaperLeg;
use crate::simulate::{simulate, KneePolicy, SampledTrajectory, SimulateError, SimulationOptions};
use crate::study::chaos_test::{chaos_test, figure_state, ChaosTest};
use crate::study::section8::{section8, Section8, Section8Error};
use crate::study::verdict::{modes_reproduced, Comparison};
use crate::study::walking::{walking_study, WalkingError, WalkingStudy};
use serde::Serialize;

/// The population of the paper's figures (the Bulgarian data of Table 1).
pub const FIGURE_POPULATION: &str = "bulgarian";

/// The two inertia conventions, in report order.
pub const CONVENTIONS: [InertiaConvention; 2] =
    [InertiaConvention::Paper, InertiaConvention::Rigid];

/// The knee policies of Section 6's tables: the paper's free knee and an inelastic stop.
pub const KNEES: [KneePolicy; 2] = [KneePolicy::Ignore, KneePolicy::Lock];

/// Amplitude of the small-angle run of Figure 3 (rad): the paper gives none.
pub const FIGURE3_AMPLITUDE_RAD: f64 = 1.0 * std::f64::consts::PI / 180.0;

/// Length of the figure runs (s), the paper's plotted span.
pub const FIGURE_DURATION_S: f64 = 20.0;

/// Sampling interval of the figure runs (s).
pub const FIGURE_SAMPLE_S: f64 = 0.01;

/// Why the study could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The embedded Table 1 or printed results could not be read.
    #[error(transparent)]
    Population(#[from] PopulationError),
    /// A chain of Table 1 is not a valid leg.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// The normal modes failed.
    #[error(transparent)]
    Modes(#[from] ModesError),
    /// A figure run failed.
    #[error("{figure} ({population}, {inertia}): the simulation failed: {source}")]
    Simulation {
        figure: &'static str,
        population: String,
        inertia: &'static str,
        source: SimulateError,
    },
    /// A figure run gave no gait numbers.
    #[error("{figure} ({population}): no gait numbers: {source}")]
    Gait {
        figure: &'static str,
        population: String,
        source: GaitError,
    },
    /// A figure run that should have kept its samples did not.
    #[error("the figure run kept no samples")]
    NoSamples,
    /// A run of the chaos test failed.
    #[error("chaos test, {what}: {source}")]
    Chaos {
        what: &'static str,
        source: ChaosError,
    },
    /// The Section 8 study failed.
    #[error("Section 8 (the least torque to walk at 4.5 km/h): {0}")]
    Section8(#[from] Section8Error),
    /// The walking-machine study failed.
    #[error("is walking chaotic? {0}")]
    Walking(#[from] WalkingError),
}

/// The paper's figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Figure {
    /// The small-angle motion (Section 5.1).
    Figure3,
    /// From 5 pi/100 rad (9 deg).
    Figure4,
    /// From 5 pi/36 rad (25 deg).
    Figure5,
}

impl Figure {
    /// `figure3`, `figure4`, `figure5` (the report.json contract).
    pub fn as_str(self) -> &'static str {
        match self {
            Figure::Figure3 => "figure3",
            Figure::Figure4 => "figure4",
            Figure::Figure5 => "figure5",
        }
    }

    /// `Figure 3`, ..., for a reader.
    pub fn title(self) -> &'static str {
        match self {
            Figure::Figure3 => "Figure 3",
            Figure::Figure4 => "Figure 4",
            Figure::Figure5 => "Figure 5",
        }
    }
}

/// One run of the paper's Section 5.2 / 6 and its gait numbers (a report.json row).
#[derive(Serialize, Clone, Debug, PartialEq)]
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

/// The modes of one population under one convention against Eq. 36-38.
#[derive(Clone, Debug)]
pub struct ModesStudy {
    /// The population's name in Table 1.
    pub population: String,
    /// The inertia convention.
    pub convention: InertiaConvention,
    /// Exact modes, the paper's approximation and the printed values.
    pub comparison: PaperComparison,
}

impl ModesStudy {
    /// Whether Eq. 36-37 reproduce the printed Eq. 38 (`None`: nothing printed).
    pub fn approximation_reproduced(&self) -> Option<bool> {
        self.comparison
            .approximation_vs_printed
            .as_ref()
            .map(modes_reproduced)
    }

    /// Whether the exact slow mode reproduces the printed Eq. 38.
    pub fn exact_reproduced(&self) -> Option<bool> {
        self.comparison
            .exact_vs_printed
            .as_ref()
            .map(modes_reproduced)
    }
}

/// A run of Section 4 (Figures 3-5 recomputed, Bulgarian, free knee) with its samples.
#[derive(Clone, Debug)]
pub struct FigureTrace {
    /// Which figure.
    pub figure: Figure,
    /// The inertia convention.
    pub convention: InertiaConvention,
    /// r = A2/A1 of the exact slow mode (Figure 3's initial shape).
    pub slow_ratio: f64,
    /// The run's numbers.
    pub run: FigureRun,
    /// theta and omega every [`FIGURE_SAMPLE_S`].
    pub samples: SampledTrajectory,
}

/// One row of Section 6, paragraph 3: the small-angle gait of the paper's approximation.
#[derive(Clone, Debug)]
pub struct SmallAngleRow {
    pub population: String,
    pub convention: InertiaConvention,
    /// T = 2 pi/omega of Eq. 36 (s).
    pub period_s: f64,
    /// T1/2 = pi/omega of Eq. 36 (s).
    pub half_period_s: f64,
    /// T1/2 of the exact slow mode (s).
    pub exact_slow_half_period_s: f64,
    /// One step per T1/2 (steps/h).
    pub steps_per_h: f64,
    /// The assumed step length over T1/2 (km/h).
    pub speed_at_assumed_step_km_h: f64,
}

/// Section 6, paragraph 3 recomputed.
#[derive(Clone, Debug)]
pub struct SmallAngleStudy {
    /// Every population under both conventions.
    pub rows: Vec<SmallAngleRow>,
    /// Bulgarian, paper: T of Eq. 36 against the printed T (s).
    pub period: Comparison,
    /// Bulgarian, paper: T1/2 against the printed T1/2 (s).
    pub half_period: Comparison,
    /// Bulgarian, paper: steps/h from T1/2 against the printed cadence (steps/h).
    pub cadence: Comparison,
}

/// Section 6, paragraph 4 for the initial state of one figure.
#[derive(Clone, Debug)]
pub struct GaitTable {
    /// Figure 4 or 5.
    pub figure: Figure,
    /// Convention x population x knee, in that nesting.
    pub rows: Vec<FigureRun>,
    /// Bulgarian, paper, free knee: T1/2 by swings against the printed T1/2 (s).
    pub half_period_swings: Comparison,
    /// The same by zero crossings (s).
    pub half_period_zero_crossings: Comparison,
    /// Step length against the printed one (m).
    pub step_length: Comparison,
    /// Speed against the printed one (km/h).
    pub speed: Comparison,
    /// The printed step length over the printed T1/2 (km/h).
    pub speed_from_printed_km_h: f64,
}

/// Everything the report states.
#[derive(Clone, Debug)]
pub struct Reproduction {
    /// Table 1.
    pub table: PopulationTable,
    /// The values the paper printed.
    pub printed: PaperResults,
    /// Modes: convention x population.
    pub modes: Vec<ModesStudy>,
    /// Figures 3-5: convention x figure.
    pub figures: Vec<FigureTrace>,
    /// Section 6, paragraph 3.
    pub small_angle: SmallAngleStudy,
    /// Section 6, paragraph 4: Figure 4, Figure 5.
    pub gait_tables: Vec<GaitTable>,
    /// Section 8: the Figure 5 run's speed against the printed maximal speed (km/h).
    pub max_speed: Comparison,
    /// Section 5.2's claim tested.
    pub chaos: ChaosTest,
    /// Section 8's open question: the least torque and work to walk at 4.5 km/h.
    pub section8: Section8,
    /// The passive walkers: is walking chaotic?
    pub walking: WalkingStudy,
    /// Every figure run once, in the order first computed: the runs of Figures 3-5, then
    /// the other rows of Section 6.
    pub runs: Vec<FigureRun>,
}

impl Reproduction {
    /// The populations of Table 1, in table order.
    pub fn populations(&self) -> Vec<&Population> {
        populations(&self.table)
    }
}

/// Runs the whole study on the embedded Table 1 and printed results.
pub fn reproduce() -> Result<Reproduction, StudyError> {
    reproduce_with_progress(&mut |_, _, _| {})
}

/// The sections of the study in the order [`reproduce_with_progress`] runs them.
pub const SECTIONS: [&str; 8] = [
    "modes (Section 5.1)",
    "figure runs (Figures 3-5)",
    "small-angle study",
    "gait tables (Section 6)",
    "maximum speed",
    "chaos test (Section 5.2)",
    "least torque (Section 8)",
    "walkers (Section 8)",
];

/// [`reproduce`], calling `progress(section, done, total)` before each section of
/// [`SECTIONS`] starts (`done` sections finished of `total`), and once at the end with
/// `done == total` (for a progress display; the result does not depend on it).
pub fn reproduce_with_progress(
    progress: &mut dyn FnMut(&str, usize, usize),
) -> Result<Reproduction, StudyError> {
    let total = SECTIONS.len();
    let mut step = |k: usize| progress(SECTIONS.get(k).copied().unwrap_or("done"), k, total);
    let table = PopulationTable::embedded()?;
    let printed = PaperResults::embedded()?;
    step(0);
    let modes = modes_study(&table, &printed)?;
    step(1);
    let figures = figure_runs(&table, &printed, &modes)?;
    step(2);
    let small_angle = small_angle_study(&modes, &printed);
    let mut runs: Vec<FigureRun> = figures.iter().map(|f| f.run.clone()).collect();
    step(3);
    let gait_tables = gait_tables(&table, &printed, &figures, &mut runs)?;
    step(4);
    let max_speed = max_speed(&figures, &printed);
    step(5);
    let chaos = chaos_test(&table, &printed)?;
    step(6);
    let section8 = section8(&table)?;
    step(7);
    let walking = walking_study()?;
    step(total);
    Ok(Reproduction {
        table,
        printed,
        modes,
        figures,
        small_angle,
        gait_tables,
        max_speed,
        chaos,
        section8,
        walking,
        runs,
    })
}

fn populations(table: &PopulationTable) -> Vec<&Population> {
    table
        .names()
        .into_iter()
        .filter_map(|n| table.get(n).ok())
        .collect()
}

fn leg(population: &Population, convention: InertiaConvention) -> Result<PaperLeg, StudyError> {
    Ok(PaperLeg::from_chain(
        &population.chain_parameters(convention),
    )?)
}

/// Section 5.1: the modes of every population under both conventions (Eq. 33-38).
pub fn modes_study(
    table: &PopulationTable,
    printed: &PaperResults,
) -> Result<Vec<ModesStudy>, StudyError> {
    let mut out = Vec::new();
    for convention in CONVENTIONS {
        for p in populations(table) {
            let lin = leg(p, convention)?.linearisation();
            out.push(ModesStudy {
                population: p.name.clone(),
                convention,
                comparison: PaperComparison::for_population(p, convention, &lin, printed)?,
            });
        }
    }
    Ok(out)
}

fn bulgarian(modes: &[ModesStudy], convention: InertiaConvention) -> &ModesStudy {
    modes
        .iter()
        .find(|m| m.population == FIGURE_POPULATION && m.convention == convention)
        .expect("modes_study covers the Bulgarian data under every convention")
}

/// One run of the leg and its gait numbers under both half-period definitions.
#[allow(clippy::too_many_arguments)]
fn run_figure(
    figure: Figure,
    leg: &PaperLeg,
    population: &str,
    convention: InertiaConvention,
    knee: KneePolicy,
    x0: [f64; 4],
    t_end: f64,
    sample: bool,
) -> Result<(FigureRun, Option<SampledTrajectory>), StudyError> {
    let mut options = SimulationOptions::default().with_knee(knee);
    if sample {
        options = options.sample_every(FIGURE_SAMPLE_S);
    }
    let run = simulate(leg, &x0, t_end, &options).map_err(|source| StudyError::Simulation {
        figure: figure.as_str(),
        population: population.to_string(),
        inertia: convention.as_str(),
        source,
    })?;
    let gait = |definition| -> Result<GaitReport, StudyError> {
        run.gait_numbers(&GaitOptions {
            half_period: definition,
            ..GaitOptions::default()
        })
        .map_err(|source| StudyError::Gait {
            figure: figure.as_str(),
            population: population.to_string(),
            source,
        })
    };
    let by_swings = gait(HalfPeriodDefinition::Swings)?;
    let by_zeros = gait(HalfPeriodDefinition::ZeroCrossings)?;
    let row = FigureRun {
        figure: figure.as_str(),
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
    Ok((row, run.samples))
}

/// Figures 3-5 recomputed (Bulgarian data, free knee, 20 s, sampled), under both
/// conventions. Figure 3 starts from rest on the exact slow mode shape with
/// theta1(0) = [`FIGURE3_AMPLITUDE_RAD`]; Figures 4 and 5 from the printed states.
pub fn figure_runs(
    table: &PopulationTable,
    printed: &PaperResults,
    modes: &[ModesStudy],
) -> Result<Vec<FigureTrace>, StudyError> {
    let population = table.get(FIGURE_POPULATION)?;
    let mut out = Vec::new();
    for convention in CONVENTIONS {
        let leg = leg(population, convention)?;
        let r = bulgarian(modes, convention).comparison.slow.shape[1];
        let a = FIGURE3_AMPLITUDE_RAD;
        for (figure, x0) in [
            (Figure::Figure3, [a, r * a, 0.0, 0.0]),
            (Figure::Figure4, figure_state(&printed.figure4)),
            (Figure::Figure5, figure_state(&printed.figure5)),
        ] {
            let (run, samples) = run_figure(
                figure,
                &leg,
                FIGURE_POPULATION,
                convention,
                KneePolicy::Ignore,
                x0,
                FIGURE_DURATION_S,
                true,
            )?;
            out.push(FigureTrace {
                figure,
                convention,
                slow_ratio: r,
                run,
                samples: samples.ok_or(StudyError::NoSamples)?,
            });
        }
    }
    Ok(out)
}

/// Section 6, paragraph 3: T, T1/2, the cadence and the speed of the small-angle
/// approximation, against the printed values (docs/paper-notes.md item 3).
pub fn small_angle_study(modes: &[ModesStudy], printed: &PaperResults) -> SmallAngleStudy {
    let sa = &printed.small_angle;
    let rows = modes
        .iter()
        .map(|m| {
            let a = &m.comparison.approximation;
            SmallAngleRow {
                population: m.population.clone(),
                convention: m.convention,
                period_s: a.period,
                half_period_s: a.half_period,
                exact_slow_half_period_s: m.comparison.slow.half_period,
                steps_per_h: units::S_PER_H / a.half_period,
                speed_at_assumed_step_km_h: units::m_per_s_to_km_per_h(
                    sa.assumed_step_length.si / a.half_period,
                ),
            }
        })
        .collect();
    let bg = &bulgarian(modes, InertiaConvention::Paper)
        .comparison
        .approximation;
    SmallAngleStudy {
        rows,
        period: Comparison::new(bg.period, sa.period.si),
        half_period: Comparison::new(bg.half_period, sa.half_period.si),
        cadence: Comparison::new(units::S_PER_H / bg.half_period, sa.cadence.value),
    }
}

/// Section 6, paragraph 4: the gait numbers from the Figure 4 and 5 states for every
/// population, convention and knee policy. The Bulgarian free-knee rows are the
/// figure runs; the other runs are appended to `runs`.
pub fn gait_tables(
    table: &PopulationTable,
    printed: &PaperResults,
    figures: &[FigureTrace],
    runs: &mut Vec<FigureRun>,
) -> Result<Vec<GaitTable>, StudyError> {
    let mut out = Vec::new();
    for (figure, f) in [
        (Figure::Figure4, &printed.figure4),
        (Figure::Figure5, &printed.figure5),
    ] {
        let mut rows = Vec::new();
        for convention in CONVENTIONS {
            for p in populations(table) {
                let leg = leg(p, convention)?;
                for knee in KNEES {
                    let done = figure_trace(figures, figure, convention)
                        .filter(|_| p.name == FIGURE_POPULATION && knee == KneePolicy::Ignore);
                    let row = match done {
                        Some(trace) => trace.run.clone(),
                        None => {
                            let (row, _) = run_figure(
                                figure,
                                &leg,
                                &p.name,
                                convention,
                                knee,
                                figure_state(f),
                                f.duration.si,
                                false,
                            )?;
                            runs.push(row.clone());
                            row
                        }
                    };
                    rows.push(row);
                }
            }
        }
        let bg = &figure_trace(figures, figure, InertiaConvention::Paper)
            .expect("figure_runs covers Figures 4 and 5")
            .run;
        out.push(GaitTable {
            figure,
            rows,
            half_period_swings: Comparison::new(bg.half_period_swings_s, f.half_period.si),
            half_period_zero_crossings: Comparison::new(
                bg.half_period_zero_crossings_s,
                f.half_period.si,
            ),
            step_length: Comparison::new(bg.step_length_m, f.step_length.si),
            speed: Comparison::new(bg.speed_km_h, f.speed.value),
            speed_from_printed_km_h: units::m_per_s_to_km_per_h(
                f.step_length.si / f.half_period.si,
            ),
        });
    }
    Ok(out)
}

fn figure_trace(
    figures: &[FigureTrace],
    figure: Figure,
    convention: InertiaConvention,
) -> Option<&FigureTrace> {
    figures
        .iter()
        .find(|t| t.figure == figure && t.convention == convention)
}

/// Section 8: the speed of the Figure 5 run (Bulgarian, paper, free knee) against the
/// printed "maximum possible" speed (km/h).
pub fn max_speed(figures: &[FigureTrace], printed: &PaperResults) -> Comparison {
    let fig5 = &figure_trace(figures, Figure::Figure5, InertiaConvention::Paper)
        .expect("figure_runs covers Figure 5")
        .run;
    Comparison::new(fig5.speed_km_h, printed.conclusion.max_speed.value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::modes::normal_modes;

    /// The study's numbers are the library's own, computed here through its API.
    #[test]
    fn the_study_agrees_with_the_library_and_the_printed_numbers() {
        let table = PopulationTable::embedded().unwrap();
        let printed = PaperResults::embedded().unwrap();
        let modes = modes_study(&table, &printed).unwrap();
        assert_eq!(modes.len(), CONVENTIONS.len() * table.names().len());
        for m in &modes {
            let leg = leg(table.get(&m.population).unwrap(), m.convention).unwrap();
            let exact = normal_modes(&leg.linearisation()).unwrap();
            assert_eq!(m.comparison.slow.omega, exact[0].omega);
            assert_eq!(m.comparison.fast.omega, exact[1].omega);
        }
        // Eq. 36-37 reproduce the printed Eq. 38 for the Bulgarian data (README: omega
        // +0.04 %, r +0.09 %); the exact slow mode does not (-5.48 %, +8.86 %).
        let bg = bulgarian(&modes, InertiaConvention::Paper);
        assert_eq!(bg.approximation_reproduced(), Some(true));
        assert_eq!(bg.exact_reproduced(), Some(false));

        let figures = figure_runs(&table, &printed, &modes).unwrap();
        assert_eq!(figures.len(), 6);
        let fig5 = figure_trace(&figures, Figure::Figure5, InertiaConvention::Paper).unwrap();
        let run = simulate(
            &leg(
                table.get(FIGURE_POPULATION).unwrap(),
                InertiaConvention::Paper,
            )
            .unwrap(),
            &figure_state(&printed.figure5),
            printed.figure5.duration.si,
            &SimulationOptions::default(),
        )
        .unwrap();
        let gait = run.gait_numbers(&GaitOptions::default()).unwrap();
        assert_eq!(fig5.run.half_period_swings_s, gait.half_period_s);
        assert_eq!(fig5.run.speed_km_h, gait.speed_km_h);
        // Section 8: the Figure 5 speed against the printed 3.0 km/h.
        let m = max_speed(&figures, &printed);
        assert_eq!(m.computed, gait.speed_km_h);
        assert_eq!(m.printed, printed.conclusion.max_speed.value);

        // Section 6, paragraph 3: one step per T1/2 is 3600/T1/2 steps/h, far from the
        // printed 2400 (docs/paper-notes.md item 3).
        let sa = small_angle_study(&modes, &printed);
        let t = bg.comparison.approximation.half_period;
        assert!((sa.cadence.computed - 3600.0 / t).abs() < 1e-9);
        assert_eq!(sa.cadence.printed, 2400.0);
        assert_eq!(
            sa.cadence.agreement,
            crate::study::verdict::Agreement::Differs
        );
    }
}
