//! The study's decisions, made once: whether a recomputed number reproduces the value
//! the paper printed, and what the chaos test says about the claim of Section 5.2.

use crate::analysis::chaos::Classification;
use crate::analysis::modes::RelativeDifference;
use serde::Serialize;
use std::fmt;

/// The relative tolerance within which a recomputed value counts as reproducing a
/// printed one (0.1 %).
pub const AGREES: f64 = 1e-3;

/// (computed - printed) / printed.
pub fn relative_difference(computed: f64, printed: f64) -> f64 {
    (computed - printed) / printed
}

/// Whether a recomputed number agrees with the printed one within [`AGREES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Agreement {
    /// |relative difference| <= [`AGREES`].
    Agrees,
    /// Farther off.
    Differs,
}

impl Agreement {
    /// The agreement of a relative difference.
    pub fn of(relative: f64) -> Self {
        if relative.abs() <= AGREES {
            Agreement::Agrees
        } else {
            Agreement::Differs
        }
    }

    /// "agrees" or "differs".
    pub fn as_str(self) -> &'static str {
        match self {
            Agreement::Agrees => "agrees",
            Agreement::Differs => "differs",
        }
    }
}

impl fmt::Display for Agreement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A recomputed number next to the printed one (both in the same unit).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// limb's value.
    pub computed: f64,
    /// The paper's value.
    pub printed: f64,
    /// (computed - printed) / printed.
    pub relative: f64,
    /// Within [`AGREES`] or not.
    pub agreement: Agreement,
}

impl Comparison {
    /// Compares `computed` with `printed`.
    pub fn new(computed: f64, printed: f64) -> Self {
        let relative = relative_difference(computed, printed);
        Comparison {
            computed,
            printed,
            relative,
            agreement: Agreement::of(relative),
        }
    }
}

/// True when both omega and r of a mode agree within [`AGREES`]: the criterion for
/// "Eq. 36-37 reproduce the printed Eq. 38" (docs/paper-notes.md item 2).
pub fn modes_reproduced(d: &RelativeDifference) -> bool {
    d.omega.abs() <= AGREES && d.r.abs() <= AGREES
}

/// What the chaos test says about the paper's claim that Figures 4 and 5 show chaos.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum ClaimVerdict {
    /// Both motions are regular.
    NotSupported,
    /// Both motions are chaotic.
    Supported,
    /// One regular, one chaotic.
    Mixed,
}

impl ClaimVerdict {
    /// The verdict on the claim from the classifications of the paper's runs: supported
    /// if all are chaotic, not supported if none is, mixed otherwise.
    pub fn of(classifications: &[Classification]) -> Self {
        let chaotic = classifications
            .iter()
            .filter(|c| **c == Classification::Chaotic)
            .count();
        if chaotic == 0 {
            ClaimVerdict::NotSupported
        } else if chaotic == classifications.len() {
            ClaimVerdict::Supported
        } else {
            ClaimVerdict::Mixed
        }
    }

    /// "not supported", "supported" or "mixed" (the report.json contract).
    pub fn as_str(self) -> &'static str {
        match self {
            ClaimVerdict::NotSupported => "not supported",
            ClaimVerdict::Supported => "supported",
            ClaimVerdict::Mixed => "mixed",
        }
    }
}

impl fmt::Display for ClaimVerdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::population::PaperResults;

    #[test]
    fn the_printed_half_period_of_figure5_agrees_only_within_a_tenth_of_a_percent() {
        // Figure 5's T1/2 is printed as 0.44 s (read off the plot).
        let printed = PaperResults::embedded().unwrap();
        let t = printed.figure5.half_period.si;
        assert_eq!(t, 0.44);
        assert_eq!(
            Comparison::new(t * (1.0 + 0.9e-3), t).agreement,
            Agreement::Agrees
        );
        assert_eq!(
            Comparison::new(t * (1.0 - 0.9e-3), t).agreement,
            Agreement::Agrees
        );
        assert_eq!(
            Comparison::new(t * (1.0 + 1.1e-3), t).agreement,
            Agreement::Differs
        );
        // Hand-computed: (0.45 - 0.44) / 0.44 = +2.27 %.
        let c = Comparison::new(0.45, t);
        assert!((c.relative - 0.022727272727272728).abs() < 1e-15);
        assert_eq!(c.agreement, Agreement::Differs);
    }

    #[test]
    fn the_paper_approximation_of_eq38_is_reproduced_within_a_tenth_of_a_percent() {
        // The README's numbers: approximation vs printed omega +0.04 %, r +0.09 %.
        assert!(modes_reproduced(&RelativeDifference {
            omega: 0.0004,
            r: 0.0009
        }));
        // Exact slow vs printed: omega -5.48 %, r +8.86 %.
        assert!(!modes_reproduced(&RelativeDifference {
            omega: -0.0548,
            r: 0.0886
        }));
        assert!(!modes_reproduced(&RelativeDifference {
            omega: 0.0,
            r: 1.01e-3
        }));
    }

    #[test]
    fn the_claim_needs_both_figures_chaotic() {
        use Classification::*;
        assert_eq!(
            ClaimVerdict::of(&[Regular, Regular]),
            ClaimVerdict::NotSupported
        );
        assert_eq!(
            ClaimVerdict::of(&[Chaotic, Chaotic]),
            ClaimVerdict::Supported
        );
        assert_eq!(ClaimVerdict::of(&[Regular, Chaotic]), ClaimVerdict::Mixed);
        assert_eq!(ClaimVerdict::NotSupported.as_str(), "not supported");
    }
}
