//! The body for inverse dynamics: each segment's mass, centre of mass and radius of
//! gyration from a body-segment table, for segment lengths measured from the markers.
//!
//! Thigh (hip to knee) and shank (knee to ankle) are the tables' rows in `fixtures/bsp/`
//! ([`crate::data::bsp`]): mass fraction, centre of mass as a fraction of the length from
//! the proximal joint, and the radius about the medio-lateral axis through it.
//!
//! The foot (ankle to toe marker) is not in those fixtures; its row is:
//! - Winter (2009) Table 4.1, foot, "lateral malleolus / head metatarsal II": mass
//!   0.0145 of body mass, centre of mass 0.50 of the length from the ankle, radius of
//!   gyration about the centre of gravity 0.475 of the length;
//! - de Leva (1996) Table 4, male foot (heel to toe tip, 258.1 mm for the 1741 mm
//!   reference subject): mass 0.0137 of body mass, transverse radius of gyration 0.245
//!   of that length (scaled by body height / 1.741 m). de Leva measures the centre of
//!   mass from the heel, which the ankle-to-toe segment does not contain, so limb puts
//!   it halfway from ankle to toe as Winter's definition does. de Leva's female foot is
//!   not in limb's data: `--bsp de-leva` with a female body is refused.

use crate::analysis::inverse_dynamics::newton_euler::Link;
use crate::data::bsp::{individual_report, BspError, BspTable, Individual, Sex};

/// One segment's table row, for a length found later.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SegmentRow {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass, fraction of the length from the proximal joint.
    pub com_fraction: f64,
    /// Radius of gyration about the medio-lateral axis through the centre of mass, as a
    /// fraction of the length; or, with `radius_m`, unused.
    pub radius_fraction: f64,
    /// A radius of gyration fixed in metres (de Leva's foot, measured on a heel-to-toe
    /// length that the markers do not give), overriding `radius_fraction`.
    pub radius_m: Option<f64>,
}

impl SegmentRow {
    /// The link of length `length_m` (m).
    pub fn link(&self, length_m: f64) -> Link {
        let r = self.radius_m.unwrap_or(self.radius_fraction * length_m);
        Link {
            length_m,
            mass_kg: self.mass_kg,
            com_m: self.com_fraction * length_m,
            inertia_cm_kgm2: self.mass_kg * r * r,
        }
    }
}

/// Why a body could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BodyError {
    /// From the body-segment tables.
    #[error(transparent)]
    Bsp(#[from] BspError),
    /// de Leva's female foot is not in limb's data.
    #[error("--bsp de-leva has no female foot row in limb's data; use --bsp winter or --sex male")]
    FemaleFoot,
}

/// Thigh, shank and foot rows of `individual` by `table`, and the table's segment
/// lengths from body height (m) for thigh and shank.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BodyRows {
    /// Thigh, shank, foot.
    pub rows: [SegmentRow; 3],
    /// Thigh and shank lengths the table gives for the body height (m).
    pub table_lengths_m: [f64; 2],
    /// The table's name.
    pub table: BspTable,
    /// Body mass (kg).
    pub mass_kg: f64,
}

/// Winter (2009) Table 4.1, foot: mass fraction, centre of mass from the ankle, radius
/// about the centre of gravity (fractions of the ankle-to-metatarsal length).
pub const WINTER_FOOT: (f64, f64, f64) = (0.0145, 0.50, 0.475);
/// de Leva (1996) Table 4, male foot: mass fraction, transverse radius of gyration as a
/// fraction of the foot length, the foot length of the reference subject (m), the
/// reference stature (m).
pub const DE_LEVA_MALE_FOOT: (f64, f64, f64, f64) = (0.0137, 0.245, 0.2581, 1.741);

/// The body's rows for `table`.
pub fn body_rows(individual: &Individual, table: BspTable) -> Result<BodyRows, BodyError> {
    let report = individual_report(individual, table)?;
    let row = |i: usize| {
        let s = &report.segments[i];
        SegmentRow {
            mass_kg: s.mass,
            com_fraction: s.com_fraction,
            radius_fraction: s.swing_radius,
            radius_m: None,
        }
    };
    let foot = match table {
        BspTable::Winter => SegmentRow {
            mass_kg: WINTER_FOOT.0 * individual.mass_kg,
            com_fraction: WINTER_FOOT.1,
            radius_fraction: WINTER_FOOT.2,
            radius_m: None,
        },
        BspTable::DeLeva => {
            if individual.sex == Sex::Female {
                return Err(BodyError::FemaleFoot);
            }
            let (m, r, len, stature) = DE_LEVA_MALE_FOOT;
            SegmentRow {
                mass_kg: m * individual.mass_kg,
                com_fraction: 0.5,
                radius_fraction: f64::NAN,
                radius_m: Some(r * len * individual.height_m / stature),
            }
        }
    };
    Ok(BodyRows {
        rows: [row(0), row(1), foot],
        table_lengths_m: [report.segments[0].length, report.segments[1].length],
        table,
        mass_kg: individual.mass_kg,
    })
}
