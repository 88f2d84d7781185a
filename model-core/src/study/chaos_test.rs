//! The test the paper's Section 5.2 does not make (docs/paper-notes.md item 5): the
//! maximal Lyapunov exponent over 1000 s of the Figure 4 and 5 states (Bulgarian data,
//! inertia `paper`, free knee), a positive control far above them, the verdict on the
//! claim that the figures show chaos, and the Poincare section of the Figure 5 run.

use crate::analysis::chaos::{
    lyapunov_max, poincare_section, Classification, LyapunovOptions, LyapunovReport,
    PoincareOptions, PoincareSection,
};
use crate::data::population::{FigureResults, InertiaConvention, PaperResults, PopulationTable};
use crate::model::leg::PaperLeg;
use crate::study::reproduction::{StudyError, FIGURE_POPULATION};
use crate::study::verdict::ClaimVerdict;
use rayon::prelude::*;

/// Integration time of the chaos test (s): the threshold there is 0.069 /s.
pub const CHAOS_T_END_S: f64 = 1000.0;

/// Release angle (rad) of the positive control: the same leg from rest at 150 deg, far
/// above the paper's states, where the motion is known to be chaotic.
pub const CONTROL_ANGLE_RAD: f64 = 150.0 * std::f64::consts::PI / 180.0;

/// The inertia convention of the test (the paper's, Eq. 32).
pub const CHAOS_CONVENTION: InertiaConvention = InertiaConvention::Paper;

/// One run of the test.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChaosRun {
    /// The paper's Figure 4 state.
    Figure4,
    /// The paper's Figure 5 state.
    Figure5,
    /// The positive control from rest at [`CONTROL_ANGLE_RAD`].
    Control,
}

impl ChaosRun {
    /// `figure4`, `figure5` or `control` (the report.json contract).
    pub fn as_str(self) -> &'static str {
        match self {
            ChaosRun::Figure4 => "figure4",
            ChaosRun::Figure5 => "figure5",
            ChaosRun::Control => "control",
        }
    }

    /// `Figure 4`, `Figure 5` or `control`, for a reader.
    pub fn label(self) -> &'static str {
        match self {
            ChaosRun::Figure4 => "Figure 4",
            ChaosRun::Figure5 => "Figure 5",
            ChaosRun::Control => "control",
        }
    }
}

/// The results of the test.
#[derive(Clone, Debug)]
pub struct ChaosTest {
    /// The Lyapunov options of every run (t_end = [`CHAOS_T_END_S`]).
    pub options: LyapunovOptions,
    /// Figure 4, Figure 5 and the control, in that order.
    pub runs: Vec<(ChaosRun, LyapunovReport)>,
    /// The Poincare section theta1 = 0, omega1 > 0 of the Figure 5 run.
    pub section: PoincareSection,
    /// The verdict on the claim, from the classifications of Figures 4 and 5.
    pub verdict: ClaimVerdict,
}

impl ChaosTest {
    /// The reports of the paper's two states (Figure 4, Figure 5).
    pub fn paper_runs(&self) -> [&LyapunovReport; 2] {
        [&self.runs[0].1, &self.runs[1].1]
    }

    /// The positive control's report.
    pub fn control(&self) -> &LyapunovReport {
        &self.runs[2].1
    }

    /// True when the control is classified chaotic: the test finds chaos where there is.
    pub fn control_detects_chaos(&self) -> bool {
        self.control().classification == Classification::Chaotic
    }

    /// The threshold (1/s) every run was compared with (the same t_end for all).
    pub fn threshold_per_s(&self) -> f64 {
        self.runs[0].1.threshold_per_s
    }
}

/// (theta1, theta2, omega1, omega2) at t = 0 of a printed figure (rad, rad/s).
pub fn figure_state(f: &FigureResults) -> [f64; 4] {
    [f.theta1_0.si, f.theta2_0.si, f.omega1_0.si, f.omega2_0.si]
}

/// Runs the test: the three exponents and the section, all independent, in parallel.
pub fn chaos_test(
    table: &PopulationTable,
    printed: &PaperResults,
) -> Result<ChaosTest, StudyError> {
    let leg = PaperLeg::from_chain(
        &table
            .get(FIGURE_POPULATION)?
            .chain_parameters(CHAOS_CONVENTION),
    )?;
    let options = LyapunovOptions::default().until(CHAOS_T_END_S);
    let fig5 = figure_state(&printed.figure5);
    let a = CONTROL_ANGLE_RAD;
    let starts = [
        (ChaosRun::Figure4, figure_state(&printed.figure4)),
        (ChaosRun::Figure5, fig5),
        (ChaosRun::Control, [a, a, 0.0, 0.0]),
    ];
    let poincare_options = PoincareOptions {
        t_end_s: CHAOS_T_END_S,
        method: options.method,
        ..PoincareOptions::default()
    };
    let (runs, section) = rayon::join(
        || {
            starts
                .par_iter()
                .map(|(run, x0)| (*run, lyapunov_max(&leg, x0, &options)))
                .collect::<Vec<_>>()
        },
        || poincare_section(&leg, &fig5, &poincare_options),
    );
    let runs = runs
        .into_iter()
        .map(|(run, r)| {
            r.map(|r| (run, r)).map_err(|source| StudyError::Chaos {
                what: run.as_str(),
                source,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let section = section.map_err(|source| StudyError::Chaos {
        what: "Poincare section",
        source,
    })?;
    let verdict = ClaimVerdict::of(&[runs[0].1.classification, runs[1].1.classification]);
    Ok(ChaosTest {
        options,
        runs,
        section,
        verdict,
    })
}
