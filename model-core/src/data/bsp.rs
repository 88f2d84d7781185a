//! Body-segment parameters of an individual, from body height, body mass and sex, by
//! published proportion tables: de Leva (1996, adjusting Zatsiorsky-Seluyanov) and
//! Winter's Table 4.1 (after Dempster), for the thigh and the shank of the
//! two-segment leg.
//!
//! The tables are fixtures, `fixtures/bsp/de_leva_1996.toml` and
//! `fixtures/bsp/winter_2009.toml`, embedded with `include_str!`; each number there
//! carries its unit and the table and column it comes from. [`individual_report`]
//! derives every number (lengths, masses, centres of mass, radii, moments about the
//! centre of mass and about the proximal joint); [`individual_chain`] gives the SI
//! [`ChainParameters`] a model such as `PaperLeg` takes.
//!
//! ```
//! use model_core::data::bsp::{individual_chain, BspTable, Individual, Sex};
//! use model_core::data::population::InertiaConvention;
//! let me = Individual::parse("180cm", "78kg", "male").unwrap();
//! let chain = individual_chain(&me, BspTable::DeLeva, InertiaConvention::Rigid).unwrap();
//! assert_eq!(chain.segments.len(), 2);
//! assert!((chain.segments[0].mass - 0.1416 * 78.0).abs() < 1e-12);
//! ```
//!
//! # Scaling
//!
//! Both tables are proportions, not regression equations. Masses are fractions of
//! body mass. de Leva's Table 4 gives the mean segment lengths of his reference
//! subjects (male 1741 mm, 73.0 kg; female 1735 mm, 61.9 kg); an individual's
//! lengths are those scaled by height / reference stature. Winter's Fig. 4.1 gives
//! lengths as fractions of body height. So at fixed sex and table, all lengths are
//! proportional to height and all masses to body mass, and the leg's normal-mode
//! frequencies go as 1/sqrt(height) and do not depend on body mass.
//!
//! # The moment of inertia for a swing in the sagittal plane
//!
//! See [`SAGITTAL_SWING_RADIUS`]: de Leva's *transverse* radius (about the
//! medio-lateral axis) defines it; Winter's single radius about the centre of
//! gravity does.
//!
//! # Inertia conventions (docs/conventions.md "Inertia"; `docs/paper-notes.md` item 7)
//!
//! With L the segment length, m its mass, C = c L the distance of its centre of mass
//! from the proximal joint and r the radii of gyration as fractions of L:
//!
//! - [`InertiaConvention::Rigid`]: I = m (r_swing L)^2 + m C^2, the rigid-body
//!   moment about the medio-lateral axis through the joint, with r_swing the radius
//!   for the sagittal swing. docs/conventions.md's `rigid` takes the transverse moment as the
//!   mean of Ixx and Iyy because Table 1 of the paper does not say which transverse
//!   axis is the joint axis; de Leva does, so the medio-lateral moment is used as is
//!   (for the male thigh the two are equal; for the male shank the mean is 2.4 %
//!   larger in the central moment, 0.6 % in I).
//! - [`InertiaConvention::Paper`] (Eq. 32): I = (Ixx + Iyy - Izz)/2 + m C^2 with the
//!   principal moments about the centre of mass Ixx = m (r_sag L)^2,
//!   Iyy = m (r_trans L)^2, Izz = m (r_long L)^2. See [`PAPER_CONVENTION_MEANING`].
//!   Winter's table has no longitudinal moment, so `paper` with `winter` is the
//!   typed error [`BspError::MissingLongitudinalMoment`]; see
//!   [`WINTER_PAPER_CONVENTION`] for why limb does not invent Izz from a cylinder.
//!
//! Gravity is the standard 9.80665 m/s^2 ([`STANDARD_GRAVITY`]); the paper's Table 1
//! uses 9.8 m/s^2.

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::data::keyword::keyword_enum;
use crate::data::population::{InertiaConvention, PrincipalMoments, Source};
use crate::data::units::{parse_length, parse_mass, QuantityKind, UnitError};
use crate::model::chain::{ChainParameters, SegmentParameters, STANDARD_GRAVITY};

/// `fixtures/bsp/de_leva_1996.toml`, embedded: de Leva (1996) Table 4, thigh and shank.
pub const EMBEDDED_DE_LEVA: &str = include_str!("../../fixtures/bsp/de_leva_1996.toml");
/// `fixtures/bsp/winter_2009.toml`, embedded: Winter (2009) Table 4.1 and Fig. 4.1,
/// thigh and leg.
pub const EMBEDDED_WINTER: &str = include_str!("../../fixtures/bsp/winter_2009.toml");

/// Accepted body heights (m), inclusive.
pub const HEIGHT_RANGE_M: (f64, f64) = (0.5, 2.5);
/// Accepted body masses (kg), inclusive.
pub const MASS_RANGE_KG: (f64, f64) = (10.0, 300.0);

/// Which of the tables' radii of gyration defines the moment of inertia for a swing
/// in the sagittal plane, and why (for output).
pub const SAGITTAL_SWING_RADIUS: &str = "A leg swinging in the sagittal plane (flexion and extension at hip and knee) rotates about the medio-lateral axis, the axis perpendicular to the sagittal plane. de Leva (1996) Table 4 heads its radii of gyration Sagittal, Transverse and Longitudinal after the axis of rotation: in anatomical usage the sagittal axis is the antero-posterior one (rotation about it is ab-/adduction, in the frontal plane), the transverse (frontal) axis is the medio-lateral one, and the longitudinal axis is the segment's long axis. limb therefore takes de Leva's TRANSVERSE radius r_trans for the sagittal swing: I_cm = m (r_trans L)^2. The table's own numbers agree with this reading: the head, deeper than wide, has the larger radius in the Transverse column (male, vertex to C7: 31.5 % against 30.3 % Sagittal), the trunk, wider than deep, in the Sagittal column. For the thigh and shank the choice matters little (male thigh 32.9 % both; male shank 24.9 % transverse, 25.5 % sagittal; female thigh 36.4 / 36.9 %, shank 26.7 / 27.1 %), and under the paper's Eq. 32 both transverse radii enter symmetrically, so there it does not matter at all. Winter's Table 4.1 (after Dempster) gives a single radius about the centre of gravity, for rotation about a transverse axis, which limb uses for the sagittal swing.";

/// What the `paper` convention (Eq. 32) means for radii of gyration (for output).
pub const PAPER_CONVENTION_MEANING: &str = "Under the paper's Eq. 32, I = (Ixx + Iyy - Izz)/2 + m C^2 with Ixx = m (r_sag L)^2, Iyy = m (r_trans L)^2, Izz = m (r_long L)^2 about the centre of mass. (Ixx + Iyy - Izz)/2 is the second moment of the mass along the segment axis, the integral of z^2 dm: the moment of a thin rod with the segment's axial mass distribution, each cross-section shrunk to a point on the axis (the paper's Section 2 treats segments so). It leaves out the cross-section's own contribution, so it is smaller than the rigid moment m (r_trans L)^2 + m C^2 by (Izz + Iyy - Ixx)/2, about Izz/2.";

/// Why `paper` with Winter's table is an error rather than a number (for output).
pub const WINTER_PAPER_CONVENTION: &str = "Winter's Table 4.1 gives one radius of gyration about the centre of gravity and no longitudinal moment Izz, which the paper's Eq. 32 needs. limb does not derive Izz from a uniform cylinder of the segment's mass, length and density: that is a shape assumption outside the table, and a poor one (for a 1.80 m, 78 kg male it gives Izz = 0.021 kg m^2 for the thigh and 0.0043 kg m^2 for the shank, against 0.047 and 0.0072 kg m^2 from de Leva's measured longitudinal radii for the same person), so it would be an invented number presented as Winter's. Use the rigid convention with Winter, or de Leva's table for the paper's convention.";

// ---------------------------------------------------------------------------------
// Errors

/// Why an individual's segment parameters could not be derived.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BspError {
    /// A body height or mass outside the accepted range (or not finite).
    #[error("{field} = {value} {unit} is out of range: the {what} must be between {min} {unit} and {max} {unit}")]
    OutOfRange {
        /// `height` or `mass`.
        field: &'static str,
        /// What the field is, e.g. `body height`.
        what: &'static str,
        value: f64,
        /// `m` or `kg`.
        unit: &'static str,
        min: f64,
        max: f64,
    },
    /// A height or mass that does not parse (`180cm`, `78kg`).
    #[error("{field}: {source}")]
    Unit {
        /// `height` or `mass`.
        field: &'static str,
        source: UnitError,
    },
    /// A sex other than `male` or `female`.
    #[error("sex: unknown value `{input}`; known: male, female")]
    UnknownSex { input: String },
    /// A table other than `de-leva` or `winter`.
    #[error("unknown body-segment table `{input}`; known: de-leva, winter")]
    UnknownTable { input: String },
    /// The `paper` convention with a table that has no longitudinal moment.
    #[error("the `paper` inertia convention (Eq. 32) needs the longitudinal moment Izz, which the {table} table does not give; use the `rigid` convention or the de-leva table")]
    MissingLongitudinalMoment { table: BspTable },
    /// An embedded table that does not load (a bug in the fixture).
    #[error("body-segment table `{file}`: {message}")]
    Fixture { file: &'static str, message: String },
    /// The population file could not be written as TOML (a bug: its fields are plain).
    #[error("writing the population file: {message}")]
    Write { message: String },
}

// ---------------------------------------------------------------------------------
// Sex, table, individual

keyword_enum! {
    /// The sex whose columns of a table are used.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum Sex;
    error(BspError) = |s| BspError::UnknownSex { input: s.to_string() };
    {
        Male => "male",
        Female => "female",
    }
}

keyword_enum! {
    /// A published body-segment parameter table.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
    pub enum BspTable;
    error(BspError) = |s| BspError::UnknownTable { input: s.to_string() };
    {
        /// de Leva (1996) Table 4, male and female.
        #[serde(rename = "de-leva")]
        DeLeva => "de-leva",
        /// Winter (2009) Table 4.1 (after Dempster 1955) with Fig. 4.1; not by sex.
        #[serde(rename = "winter")]
        Winter => "winter",
    }
}

impl BspTable {
    /// Whether the table gives a longitudinal moment, so that the `paper`
    /// convention (Eq. 32) can be formed.
    pub fn has_longitudinal_moment(self) -> bool {
        matches!(self, BspTable::DeLeva)
    }

    /// The table's source (citation, DOI, table, note) from its fixture.
    pub fn source(self) -> Result<Source, BspError> {
        Ok(tables()?.get(self).source.clone())
    }
}

/// A person: body height, body mass, sex.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    /// Body height (stature), m.
    pub height_m: f64,
    /// Body mass, kg.
    pub mass_kg: f64,
    pub sex: Sex,
}

fn check_range(
    field: &'static str,
    what: &'static str,
    value: f64,
    unit: &'static str,
    (min, max): (f64, f64),
) -> Result<(), BspError> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(BspError::OutOfRange {
            field,
            what,
            value,
            unit,
            min,
            max,
        })
    }
}

impl Individual {
    /// A validated individual ([`Individual::validate`]).
    pub fn new(height_m: f64, mass_kg: f64, sex: Sex) -> Result<Self, BspError> {
        let individual = Individual {
            height_m,
            mass_kg,
            sex,
        };
        individual.validate()?;
        Ok(individual)
    }

    /// From text with units, as the CLI takes them: `("180cm", "78kg", "male")`.
    pub fn parse(height: &str, mass: &str, sex: &str) -> Result<Self, BspError> {
        let height_m = parse_length(height).map_err(|source| BspError::Unit {
            field: "height",
            source,
        })?;
        let mass_kg = parse_mass(mass).map_err(|source| BspError::Unit {
            field: "mass",
            source,
        })?;
        Self::new(height_m, mass_kg, sex.parse()?)
    }

    /// Height in [`HEIGHT_RANGE_M`], mass in [`MASS_RANGE_KG`], both finite. The
    /// error names the field and the range.
    pub fn validate(&self) -> Result<(), BspError> {
        check_range("height", "body height", self.height_m, "m", HEIGHT_RANGE_M)?;
        check_range("mass", "body mass", self.mass_kg, "kg", MASS_RANGE_KG)
    }
}

// ---------------------------------------------------------------------------------
// The derived numbers

/// The radii of gyration a table gives for a segment, as fractions of its length.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "table")]
pub enum SegmentRadii {
    /// de Leva Table 4: about the sagittal (antero-posterior), transverse
    /// (medio-lateral) and longitudinal axes through the centre of mass.
    #[serde(rename = "de-leva")]
    DeLeva {
        sagittal: f64,
        transverse: f64,
        longitudinal: f64,
    },
    /// Winter Table 4.1: about a transverse axis through the centre of gravity, and
    /// the same moment about the proximal and the distal end.
    #[serde(rename = "winter")]
    Winter {
        centre_of_gravity: f64,
        proximal: f64,
        distal: f64,
    },
}

/// One segment of an individual, SI, with every number derived on the way.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BspSegment {
    /// `"thigh"` or `"shank"`.
    pub name: String,
    /// The landmarks the table measures the segment between.
    pub endpoints: String,
    /// Length L (m).
    pub length: f64,
    /// How L was obtained, e.g. `"422.2 mm x 1.8 m / 1.741 m"`.
    pub length_rule: String,
    /// Mass as a fraction of body mass.
    pub mass_fraction: f64,
    /// Mass m (kg).
    pub mass: f64,
    /// Centre of mass as a fraction of L from the proximal joint.
    pub com_fraction: f64,
    /// Distance C of the centre of mass from the proximal joint (m).
    pub com: f64,
    /// The table's radii of gyration (fractions of L).
    pub radii: SegmentRadii,
    /// The radius (fraction of L) about the medio-lateral axis through the centre of
    /// mass, which defines the moment for a swing in the sagittal plane.
    pub swing_radius: f64,
    /// The table column `swing_radius` comes from.
    pub swing_radius_column: &'static str,
    /// m (r_swing L)^2, the moment about the medio-lateral axis through the centre
    /// of mass (kg m^2).
    pub moment_cm: f64,
    /// Principal moments about the centre of mass (kg m^2), if the table gives all
    /// three: xx from de Leva's Sagittal column (antero-posterior axis), yy from the
    /// Transverse column (medio-lateral axis), zz from the Longitudinal column.
    pub principal_moments: Option<PrincipalMoments>,
    /// Moment about the proximal joint, rigid convention (kg m^2):
    /// `moment_cm + m C^2`.
    pub joint_inertia_rigid: f64,
    /// Moment about the proximal joint, paper Eq. 32 (kg m^2), if the table gives
    /// the longitudinal moment.
    pub joint_inertia_paper: Option<f64>,
    /// Winter only: m (r_proximal L)^2 from the table's radius about the proximal
    /// end (kg m^2), which equals `joint_inertia_rigid` to the table's rounding.
    pub joint_inertia_from_proximal_radius: Option<f64>,
}

impl BspSegment {
    /// The moment about the proximal joint in `convention` (kg m^2).
    pub fn joint_inertia(
        &self,
        table: BspTable,
        convention: InertiaConvention,
    ) -> Result<f64, BspError> {
        match convention {
            InertiaConvention::Rigid => Ok(self.joint_inertia_rigid),
            InertiaConvention::Paper => self
                .joint_inertia_paper
                .ok_or(BspError::MissingLongitudinalMoment { table }),
        }
    }
}

/// An individual's thigh and shank by one table, with the numbers derived on the
/// way and the explanations output should carry.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BspReport {
    pub individual: Individual,
    pub table: BspTable,
    /// The table's full citation.
    pub citation: String,
    /// Which table of the source, e.g. `"Table 4"`.
    pub source_table: String,
    /// Gravitational acceleration of the chain (m/s^2): [`STANDARD_GRAVITY`].
    pub gravity: f64,
    /// Thigh, then shank.
    pub segments: Vec<BspSegment>,
    /// [`SAGITTAL_SWING_RADIUS`].
    pub sagittal_swing_radius: &'static str,
    /// What the scaling assumes, and table-specific remarks, as sentences.
    pub notes: Vec<String>,
}

impl BspReport {
    /// The SI chain (thigh, shank) with joint inertias in `convention`.
    pub fn chain(&self, convention: InertiaConvention) -> Result<ChainParameters, BspError> {
        let segments = self
            .segments
            .iter()
            .map(|s| {
                Ok(SegmentParameters {
                    name: s.name.clone(),
                    length: s.length,
                    mass: s.mass,
                    com: s.com,
                    inertia: s.joint_inertia(self.table, convention)?,
                })
            })
            .collect::<Result<Vec<_>, BspError>>()?;
        Ok(ChainParameters {
            gravity: self.gravity,
            segments,
        })
    }

    /// The individual as a population file (the format of
    /// `fixtures/populations.toml`, read by
    /// [`crate::data::population::PopulationTable::from_toml_str`]), SI units, with one
    /// population named `name`.
    ///
    /// Only for tables with all three principal moments (de Leva); Winter gives
    /// [`BspError::MissingLongitudinalMoment`]. The file's `paper` convention
    /// reproduces [`BspReport::chain`] exactly; its `rigid` convention takes the mean
    /// of Ixx and Iyy (population.rs, for Table 1), which exceeds this module's
    /// medio-lateral moment by (Ixx - Iyy)/2; the file's note says by how much.
    pub fn population_toml(&self, name: &str) -> Result<String, BspError> {
        let mut moments = Vec::with_capacity(self.segments.len());
        for s in &self.segments {
            moments.push(
                s.principal_moments
                    .ok_or(BspError::MissingLongitudinalMoment { table: self.table })?,
            );
        }
        let ind = &self.individual;
        let differences: Vec<String> = self
            .segments
            .iter()
            .zip(&moments)
            .map(|(s, m)| format!("{} {:.3e} kg m^2", s.name, (m.xx - m.yy) / 2.0))
            .collect();
        let file = PopulationFile {
            gravity: self.gravity,
            source: FileSource {
                citation: &self.citation,
                table: &self.source_table,
                note: format!(
                    "Derived by scaling the table to body height and mass. Under the rigid convention this file gives (Ixx + Iyy)/2 + m C^2, which exceeds model_core::data::bsp's medio-lateral rigid moment by (Ixx - Iyy)/2: {}.",
                    differences.join(", ")
                ),
            },
            units: FileUnits::SI,
            population: [FilePopulation {
                name,
                label: format!(
                    "{} m, {} kg, {} ({})",
                    ind.height_m, ind.mass_kg, ind.sex, self.table
                ),
                body_height: ind.height_m,
                body_mass: ind.mass_kg,
                segment: self
                    .segments
                    .iter()
                    .zip(&moments)
                    .map(|(s, m)| FileSegment {
                        name: &s.name,
                        length: s.length,
                        mass: s.mass,
                        com: s.com_fraction,
                        ixx: m.xx,
                        iyy: m.yy,
                        izz: m.zz,
                    })
                    .collect(),
            }],
        };
        let body = toml::to_string(&file).map_err(|e| BspError::Write {
            message: e.to_string(),
        })?;
        let header = format!(
            "# An individual by limb's body-segment module: {} m, {} kg, {}, table {}.\n\
             # ixx: about the antero-posterior axis (de Leva's Sagittal radius), iyy: about\n\
             # the medio-lateral axis (Transverse radius), izz: about the long axis.\n",
            ind.height_m, ind.mass_kg, ind.sex, self.table
        );
        Ok(header + &body)
    }
}

/// A population file (the format `fixtures/populations.toml` documents and
/// [`crate::data::population::PopulationTable::from_toml_str`] reads) of one individual,
/// as [`BspReport::population_toml`] writes it.
#[derive(Serialize)]
struct PopulationFile<'a> {
    /// m/s^2.
    gravity: f64,
    source: FileSource<'a>,
    units: FileUnits,
    population: [FilePopulation<'a>; 1],
}

/// The file's `[source]`.
#[derive(Serialize)]
struct FileSource<'a> {
    citation: &'a str,
    table: &'a str,
    note: String,
}

/// The file's `[units]`.
#[derive(Serialize)]
struct FileUnits {
    length: &'static str,
    mass: &'static str,
    centre_of_mass: &'static str,
    principal_moments: &'static str,
    gravity: &'static str,
}

impl FileUnits {
    /// SI throughout, the centre of mass as a fraction of the segment length.
    const SI: FileUnits = FileUnits {
        length: "m",
        mass: "kg",
        centre_of_mass: "fraction",
        principal_moments: "kg m^2",
        gravity: "m/s^2",
    };
}

/// The file's `[[population]]`.
#[derive(Serialize)]
struct FilePopulation<'a> {
    name: &'a str,
    label: String,
    /// m.
    body_height: f64,
    /// kg.
    body_mass: f64,
    segment: Vec<FileSegment<'a>>,
}

/// The file's `[[population.segment]]`: m, kg, fraction of the length, kg m^2.
#[derive(Serialize)]
struct FileSegment<'a> {
    name: &'a str,
    length: f64,
    mass: f64,
    com: f64,
    ixx: f64,
    iyy: f64,
    izz: f64,
}

/// The thigh and shank of `individual` by `table`, with every derived number.
pub fn individual_report(individual: &Individual, table: BspTable) -> Result<BspReport, BspError> {
    individual.validate()?;
    let tables = tables()?;
    let data = tables.get(table);
    let set = data.set(individual.sex);
    let mut segments = Vec::with_capacity(set.segments.len());
    for s in &set.segments {
        segments.push(scaled_segment(
            s,
            set.reference,
            individual.height_m,
            individual.mass_kg,
        ));
    }
    Ok(BspReport {
        individual: *individual,
        table,
        citation: data.source.citation.clone(),
        source_table: data.source.table.clone().unwrap_or_default(),
        gravity: STANDARD_GRAVITY,
        segments,
        sagittal_swing_radius: SAGITTAL_SWING_RADIUS,
        notes: report_notes(individual, table, set.reference),
    })
}

/// One segment of the table scaled to body height `h` (m) and mass `body` (kg): length,
/// mass, centre of mass, the swing's radius of gyration and the moments and joint
/// inertias it gives.
fn scaled_segment(s: &SegmentData, reference: Option<Reference>, h: f64, body: f64) -> BspSegment {
    let (length, length_rule) = scaled_length(s, reference, h);
    let mass = s.mass_fraction * body;
    let com = s.com_fraction * length;
    let point = mass * com * com;
    let moment = |r: f64| mass * (r * length) * (r * length);
    let (swing_radius, swing_radius_column, principal_moments, from_proximal) = match s.radii {
        SegmentRadii::DeLeva {
            sagittal,
            transverse,
            longitudinal,
        } => (
            transverse,
            "de Leva (1996) Table 4, Radii of gyration, Transverse (medio-lateral axis)",
            Some(PrincipalMoments {
                xx: moment(sagittal),
                yy: moment(transverse),
                zz: moment(longitudinal),
            }),
            None,
        ),
        SegmentRadii::Winter {
            centre_of_gravity,
            proximal,
            ..
        } => (
            centre_of_gravity,
            "Winter (2009) Table 4.1, Radius of Gyration/Segment Length, C of G",
            None,
            Some(moment(proximal)),
        ),
    };
    let moment_cm = moment(swing_radius);
    BspSegment {
        name: s.name.clone(),
        endpoints: s.endpoints.clone(),
        length,
        length_rule,
        mass_fraction: s.mass_fraction,
        mass,
        com_fraction: s.com_fraction,
        com,
        radii: s.radii,
        swing_radius,
        swing_radius_column,
        moment_cm,
        principal_moments,
        joint_inertia_rigid: moment_cm + point,
        joint_inertia_paper: principal_moments
            .map(|p| InertiaConvention::Paper.central_moment(p) + point),
        joint_inertia_from_proximal_radius: from_proximal,
    }
}

/// The segment's length (m) at body height `h` (m), and the rule that gave it: de
/// Leva's reference length scaled by height / reference stature, or Winter's fraction
/// of body height.
fn scaled_length(s: &SegmentData, reference: Option<Reference>, h: f64) -> (f64, String) {
    match reference {
        Some(reference) => (
            s.length * (h / reference.stature),
            format!(
                "{} mm x {h} m / {} m (de Leva's reference length scaled by height / reference stature)",
                s.length_printed, reference.stature
            ),
        ),
        None => (
            s.length * h,
            format!("{} x {h} m (fraction of body height)", s.length_printed),
        ),
    }
}

/// The report's notes: the scaling, the gravity, and what the table's segments are and
/// how its paper convention reads.
fn report_notes(
    individual: &Individual,
    table: BspTable,
    reference: Option<Reference>,
) -> Vec<String> {
    let mut notes = vec![
        "Proportions, not regressions: lengths scale with body height and masses with body mass, the table's proportions held fixed.".to_string(),
        format!("Gravity: standard gravity {STANDARD_GRAVITY} m/s^2 (the paper's Table 1 uses 9.8 m/s^2)."),
    ];
    match table {
        BspTable::DeLeva => {
            if let Some(r) = reference {
                notes.push(format!(
                    "de Leva's {} reference subjects: stature {} m, body mass {} kg; the shank ends at the lateral malleolus and excludes the foot.",
                    individual.sex, r.stature, r.mass
                ));
            }
            notes.push(PAPER_CONVENTION_MEANING.to_string());
        }
        BspTable::Winter => {
            if individual.sex == Sex::Female {
                notes.push("Winter's Table 4.1 is not by sex (Dempster's eight male cadavers); it is applied unchanged to a female individual.".to_string());
            }
            notes.push("Winter's thigh starts at the greater trochanter (standing in for the hip joint centre); the leg ends at the medial malleolus and excludes the foot.".to_string());
            notes.push(WINTER_PAPER_CONVENTION.to_string());
        }
    }
    notes
}

/// The SI chain (thigh, shank) of `individual` by `table`, joint inertias in
/// `convention`, gravity [`STANDARD_GRAVITY`]. `paper` with `winter` is
/// [`BspError::MissingLongitudinalMoment`].
pub fn individual_chain(
    individual: &Individual,
    table: BspTable,
    convention: InertiaConvention,
) -> Result<ChainParameters, BspError> {
    individual_report(individual, table)?.chain(convention)
}

// ---------------------------------------------------------------------------------
// Loading the fixtures

/// A reference subject: stature (m) and body mass (kg).
#[derive(Clone, Copy, Debug)]
struct Reference {
    stature: f64,
    mass: f64,
}

#[derive(Clone, Debug)]
struct SegmentData {
    name: String,
    endpoints: String,
    /// de Leva: the reference length (m); Winter: the fraction of body height.
    length: f64,
    /// As printed: mm (de Leva) or the fraction of height (Winter).
    length_printed: f64,
    mass_fraction: f64,
    com_fraction: f64,
    radii: SegmentRadii,
}

#[derive(Clone, Debug)]
struct SexData {
    reference: Option<Reference>,
    segments: Vec<SegmentData>,
}

#[derive(Clone, Debug)]
struct TableData {
    source: Source,
    male: SexData,
    /// `None` when the table is not by sex (Winter): the male set is used.
    female: Option<SexData>,
}

impl TableData {
    fn set(&self, sex: Sex) -> &SexData {
        match sex {
            Sex::Male => &self.male,
            Sex::Female => self.female.as_ref().unwrap_or(&self.male),
        }
    }
}

struct Tables {
    de_leva: TableData,
    winter: TableData,
}

impl Tables {
    fn get(&self, table: BspTable) -> &TableData {
        match table {
            BspTable::DeLeva => &self.de_leva,
            BspTable::Winter => &self.winter,
        }
    }
}

fn tables() -> Result<&'static Tables, BspError> {
    static TABLES: OnceLock<Result<Tables, BspError>> = OnceLock::new();
    TABLES
        .get_or_init(|| {
            Ok(Tables {
                de_leva: load_de_leva(EMBEDDED_DE_LEVA)?,
                winter: load_winter(EMBEDDED_WINTER)?,
            })
        })
        .as_ref()
        .map_err(Clone::clone)
}

/// One number of a fixture: value, unit, and the table/column it is read from.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Quantity {
    value: f64,
    unit: String,
    from: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDeLeva {
    table: String,
    source: Source,
    sex: Vec<RawDeLevaSex>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDeLevaSex {
    name: String,
    stature: Quantity,
    body_mass: Quantity,
    segment: Vec<RawDeLevaSegment>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDeLevaSegment {
    name: String,
    endpoints: String,
    length: Quantity,
    mass: Quantity,
    com: Quantity,
    r_sagittal: Quantity,
    r_transverse: Quantity,
    r_longitudinal: Quantity,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWinter {
    table: String,
    source: Source,
    segment: Vec<RawWinterSegment>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWinterSegment {
    name: String,
    endpoints: String,
    length: Quantity,
    mass: Quantity,
    com: Quantity,
    com_distal: Quantity,
    r_cg: Quantity,
    r_proximal: Quantity,
    r_distal: Quantity,
    density: Quantity,
}

/// Checks a fixture value: finite, non-empty `from`, unit one of `accepted` (with
/// their factors), value in `range` once converted. Returns the converted value.
struct Checker {
    file: &'static str,
}

impl Checker {
    fn fail(&self, message: String) -> BspError {
        BspError::Fixture {
            file: self.file,
            message,
        }
    }

    fn value(
        &self,
        context: &str,
        key: &str,
        q: &Quantity,
        accepted: &[(&str, Conversion)],
        range: (f64, f64),
    ) -> Result<f64, BspError> {
        if q.from.trim().is_empty() {
            return Err(self.fail(format!(
                "{context}: {key}: `from` must name the table and column"
            )));
        }
        let Some((_, conversion)) = accepted.iter().find(|(u, _)| *u == q.unit.trim()) else {
            let names: Vec<&str> = accepted.iter().map(|(u, _)| *u).collect();
            return Err(self.fail(format!(
                "{context}: {key}: unit `{}` is not accepted; accepted: {}",
                q.unit,
                names.join(", ")
            )));
        };
        let v = conversion.apply(q.value);
        if !(v.is_finite() && v > range.0 && v < range.1) {
            return Err(self.fail(format!(
                "{context}: {key} = {} {} is out of range: must be in ({}, {}) after conversion",
                q.value, q.unit, range.0, range.1
            )));
        }
        Ok(v)
    }

    fn name(&self, context: &str, found: &str, expected: &str) -> Result<(), BspError> {
        if found == expected {
            Ok(())
        } else {
            Err(self.fail(format!(
                "{context}: expected segment `{expected}`, found `{found}` (segments: thigh, then shank)"
            )))
        }
    }
}

/// A conversion to the internal unit: divide (exact for the reference subject's
/// height ratio: 1741 mm / 1000 is the nearest double to 1.741) or multiply.
#[derive(Clone, Copy)]
enum Conversion {
    Divide(f64),
    Multiply(f64),
}

impl Conversion {
    fn apply(self, v: f64) -> f64 {
        match self {
            Conversion::Divide(d) => v / d,
            Conversion::Multiply(f) => v * f,
        }
    }
}

const LENGTH_UNITS: &[(&str, Conversion)] = &[
    ("mm", Conversion::Divide(1000.0)),
    ("cm", Conversion::Divide(100.0)),
    ("m", Conversion::Multiply(1.0)),
];
const MASS_UNITS: &[(&str, Conversion)] = &[("kg", Conversion::Multiply(1.0))];
const OF_BODY_MASS: &[(&str, Conversion)] = &[
    ("% of body mass", Conversion::Divide(100.0)),
    ("fraction of body mass", Conversion::Multiply(1.0)),
];
const OF_SEGMENT_LENGTH: &[(&str, Conversion)] = &[
    ("% of segment length", Conversion::Divide(100.0)),
    ("fraction of segment length", Conversion::Multiply(1.0)),
];
const OF_BODY_HEIGHT: &[(&str, Conversion)] = &[
    ("% of body height", Conversion::Divide(100.0)),
    ("fraction of body height", Conversion::Multiply(1.0)),
];

const SEGMENTS: [&str; 2] = ["thigh", "shank"];

fn load_de_leva(text: &str) -> Result<TableData, BspError> {
    let c = Checker {
        file: "fixtures/bsp/de_leva_1996.toml",
    };
    let raw: RawDeLeva = toml::from_str(text).map_err(|e| c.fail(e.to_string()))?;
    if raw.table != BspTable::DeLeva.as_str() {
        return Err(c.fail(format!("table = `{}`, expected `de-leva`", raw.table)));
    }
    let mut male = None;
    let mut female = None;
    for set in &raw.sex {
        let sex: Sex = set
            .name
            .parse()
            .map_err(|e: BspError| c.fail(e.to_string()))?;
        let ctx = format!("sex `{sex}`");
        let stature = c.value(&ctx, "stature", &set.stature, LENGTH_UNITS, (0.5, 2.5))?;
        let mass = c.value(&ctx, "body_mass", &set.body_mass, MASS_UNITS, (10.0, 300.0))?;
        if set.segment.len() != SEGMENTS.len() {
            return Err(c.fail(format!("{ctx}: expected the segments thigh and shank")));
        }
        let mut segments = Vec::new();
        for (s, expected) in set.segment.iter().zip(SEGMENTS) {
            c.name(&ctx, &s.name, expected)?;
            let sctx = format!("{ctx}, segment `{}`", s.name);
            let length = c.value(&sctx, "length", &s.length, LENGTH_UNITS, (0.0, stature))?;
            let unit = (0.0, 1.0);
            let mass_fraction = c.value(&sctx, "mass", &s.mass, OF_BODY_MASS, unit)?;
            let com_fraction = c.value(&sctx, "com", &s.com, OF_SEGMENT_LENGTH, unit)?;
            let sagittal = c.value(&sctx, "r_sagittal", &s.r_sagittal, OF_SEGMENT_LENGTH, unit)?;
            let transverse = c.value(
                &sctx,
                "r_transverse",
                &s.r_transverse,
                OF_SEGMENT_LENGTH,
                unit,
            )?;
            let longitudinal = c.value(
                &sctx,
                "r_longitudinal",
                &s.r_longitudinal,
                OF_SEGMENT_LENGTH,
                unit,
            )?;
            // Principal moments of a rigid body obey the triangle inequalities.
            let (x, y, z) = (sagittal.powi(2), transverse.powi(2), longitudinal.powi(2));
            if x + y < z || y + z < x || x + z < y {
                return Err(c.fail(format!(
                    "{sctx}: the radii {sagittal}, {transverse}, {longitudinal} violate the triangle inequalities of principal moments"
                )));
            }
            segments.push(SegmentData {
                name: s.name.clone(),
                endpoints: s.endpoints.clone(),
                length,
                length_printed: s.length.value,
                mass_fraction,
                com_fraction,
                radii: SegmentRadii::DeLeva {
                    sagittal,
                    transverse,
                    longitudinal,
                },
            });
        }
        let data = SexData {
            reference: Some(Reference { stature, mass }),
            segments,
        };
        let slot = match sex {
            Sex::Male => &mut male,
            Sex::Female => &mut female,
        };
        if slot.replace(data).is_some() {
            return Err(c.fail(format!("{ctx} appears more than once")));
        }
    }
    let (Some(male), Some(female)) = (male, female) else {
        return Err(c.fail("both sexes, male and female, are required".to_string()));
    };
    Ok(TableData {
        source: raw.source,
        male,
        female: Some(female),
    })
}

/// Rounding slack for Winter's radii about the ends, printed to 3 decimals.
const WINTER_RADIUS_SLACK: f64 = 1.5e-3;

fn load_winter(text: &str) -> Result<TableData, BspError> {
    let c = Checker {
        file: "fixtures/bsp/winter_2009.toml",
    };
    let raw: RawWinter = toml::from_str(text).map_err(|e| c.fail(e.to_string()))?;
    if raw.table != BspTable::Winter.as_str() {
        return Err(c.fail(format!("table = `{}`, expected `winter`", raw.table)));
    }
    if raw.segment.len() != SEGMENTS.len() {
        return Err(c.fail("expected the segments thigh and shank".to_string()));
    }
    let density_units: Vec<(&str, Conversion)> = QuantityKind::Density
        .accepted_units()
        .into_iter()
        .filter_map(|u| {
            QuantityKind::Density
                .factor(u)
                .ok()
                .map(|f| (u, Conversion::Multiply(f)))
        })
        .collect();
    let mut segments = Vec::new();
    for (s, expected) in raw.segment.iter().zip(SEGMENTS) {
        c.name("file", &s.name, expected)?;
        let ctx = format!("segment `{}`", s.name);
        let unit = (0.0, 1.0);
        let length = c.value(&ctx, "length", &s.length, OF_BODY_HEIGHT, unit)?;
        let mass_fraction = c.value(&ctx, "mass", &s.mass, OF_BODY_MASS, unit)?;
        let com_fraction = c.value(&ctx, "com", &s.com, OF_SEGMENT_LENGTH, unit)?;
        let com_distal = c.value(&ctx, "com_distal", &s.com_distal, OF_SEGMENT_LENGTH, unit)?;
        let cg = c.value(&ctx, "r_cg", &s.r_cg, OF_SEGMENT_LENGTH, unit)?;
        let proximal = c.value(&ctx, "r_proximal", &s.r_proximal, OF_SEGMENT_LENGTH, unit)?;
        let distal = c.value(&ctx, "r_distal", &s.r_distal, OF_SEGMENT_LENGTH, unit)?;
        c.value(&ctx, "density", &s.density, &density_units, (500.0, 2000.0))?;
        if (com_fraction + com_distal - 1.0).abs() > 1e-9 {
            return Err(c.fail(format!(
                "{ctx}: com + com_distal = {} must be 1",
                com_fraction + com_distal
            )));
        }
        // Parallel-axis theorem: the radii about the ends follow from r_cg and c.
        for (key, printed, arm) in [
            ("r_proximal", proximal, com_fraction),
            ("r_distal", distal, com_distal),
        ] {
            let steiner = (cg * cg + arm * arm).sqrt();
            if (printed - steiner).abs() > WINTER_RADIUS_SLACK {
                return Err(c.fail(format!(
                    "{ctx}: {key} = {printed} but sqrt(r_cg^2 + {arm}^2) = {steiner:.4} (parallel-axis theorem)"
                )));
            }
        }
        segments.push(SegmentData {
            name: s.name.clone(),
            endpoints: s.endpoints.clone(),
            length,
            length_printed: s.length.value,
            mass_fraction,
            com_fraction,
            radii: SegmentRadii::Winter {
                centre_of_gravity: cg,
                proximal,
                distal,
            },
        });
    }
    Ok(TableData {
        source: raw.source,
        male: SexData {
            reference: None,
            segments,
        },
        female: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_tables_load() {
        let t = tables().expect("embedded tables");
        assert_eq!(t.de_leva.male.segments.len(), 2);
        assert_eq!(t.winter.male.segments.len(), 2);
    }

    #[test]
    fn fixture_errors_name_the_key() {
        let bad = EMBEDDED_WINTER.replacen(
            "r_proximal = { value = 0.540",
            "r_proximal = { value = 0.560",
            1,
        );
        let e = load_winter(&bad).unwrap_err().to_string();
        assert!(
            e.contains("r_proximal") && e.contains("parallel-axis"),
            "{e}"
        );
        let bad = EMBEDDED_DE_LEVA.replacen("unit = \"% of body mass\"", "unit = \"%\"", 1);
        let e = load_de_leva(&bad).unwrap_err().to_string();
        assert!(e.contains("mass") && e.contains("% of body mass"), "{e}");
    }
}
