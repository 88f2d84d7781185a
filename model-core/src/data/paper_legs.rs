//! The paper's legs, ready built: the Bulgarian leg of Table 1 under the paper's inertia
//! convention (Eq. 32), the leg of Figures 4 and 5 and of Section 8. Examples, benches
//! and tests all start from it, so it is said once here.
//!
//! The constructors live in `data`, not beside the models in `model`, because they read
//! the embedded Table 1, and `model` comes before `data` in the layers.

use crate::data::population::{InertiaConvention, PopulationTable};
use crate::model::chain::ChainParameters;
use crate::model::leg::{DrivenLeg, PaperLeg};

/// The chain of the Bulgarian population of the embedded Table 1 (Nikolova and Toshev),
/// each moment of inertia by the paper's Eq. 32.
fn bulgarian_chain() -> ChainParameters {
    // The embedded table is parsed and validated by the suite
    // (model-core/tests/suite/population.rs);
    // it is not user input, so a failure here is a build defect.
    PopulationTable::embedded_chain("bulgarian", InertiaConvention::Paper)
        .expect("the embedded Table 1 holds a valid Bulgarian population")
}

impl PaperLeg {
    /// The paper's Bulgarian leg: Table 1's Bulgarian population, inertia by Eq. 32,
    /// and the table's gravity. The leg of the paper's Figures 4 and 5.
    ///
    /// ```
    /// use model_core::model::dynamics::Dynamics;
    /// use model_core::model::leg::PaperLeg;
    ///
    /// let leg = PaperLeg::bulgarian();
    /// assert_eq!(leg.dof(), 2);
    /// // Hanging at rest, the leg does not move.
    /// let mut acc = [1.0; 2];
    /// leg.accelerations(&[0.0, 0.0], &[0.0, 0.0], &mut acc);
    /// assert!(acc.iter().all(|a| a.abs() < 1e-12));
    /// ```
    pub fn bulgarian() -> PaperLeg {
        PaperLeg::from_chain(&bulgarian_chain())
            .expect("Table 1's Bulgarian chain is a valid two-segment leg")
    }
}

impl DrivenLeg {
    /// [`PaperLeg::bulgarian`] with its hip and knee inputs, dampers and springs, every
    /// element at zero: a torque-driven leg for `control`.
    pub fn bulgarian() -> DrivenLeg {
        DrivenLeg::from_chain(&bulgarian_chain())
            .expect("Table 1's Bulgarian chain is a valid two-segment leg")
    }
}
