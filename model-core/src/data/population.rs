//! Population data: Table 1 of the paper (and users' files of the same format), its
//! validation, conversion to SI [`ChainParameters`], and the paper's printed results.
//!
//! The defaults are embedded in the binary with `include_str!` from
//! `fixtures/populations.toml` and `fixtures/paper_results.toml`, so limb works from
//! any directory. A user's file of the same format is read with
//! [`PopulationTable::from_path`] or [`PopulationTable::from_toml_str`].
//!
//! Table 1 (Dantchev, Nikolov, Nikolova, Biomechanics 2026, 6(2), 42) gives per
//! segment the length L (cm), mass m (kg), centre of mass c (% of L from the proximal
//! joint) and the principal moments Ixx, Iyy, Izz (kg cm^2) about the segment's
//! centre of mass, z along the segment. The model needs the moment I about the
//! proximal joint axis; two conventions are offered ([`InertiaConvention`]):
//!
//! - `paper`, Eq. 32: I = (Ixx + Iyy - Izz)/2 + m C^2, the second moment of mass
//!   along the segment axis (the paper's Section 2 treats each cross-section as a point
//!   on the axis);
//! - `rigid`: I = (Ixx + Iyy)/2 + m C^2, the rigid-body moment about a transverse axis
//!   through the joint (the transverse moment about the centre of mass taken as the
//!   mean of Ixx and Iyy), larger than `paper` by Izz/2.
//!
//! with C = c/100 L the distance of the centre of mass from the joint.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::data::keyword::keyword_enum;
use crate::data::units::{QuantityKind, UnitError};
use crate::model::chain::{ChainParameters, SegmentParameters};

/// `fixtures/populations.toml`, embedded: Table 1 of the paper.
pub const EMBEDDED_POPULATIONS: &str = include_str!("../../fixtures/populations.toml");
/// `fixtures/paper_results.toml`, embedded: the values the paper printed.
pub const EMBEDDED_PAPER_RESULTS: &str = include_str!("../../fixtures/paper_results.toml");

// ---------------------------------------------------------------------------------
// Inertia convention

keyword_enum! {
    /// How the moment of inertia about the proximal joint is formed from the principal
    /// moments about the centre of mass (see the module documentation).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum InertiaConvention;
    error(PopulationError) = |s| PopulationError::UnknownConvention { input: s.to_string() };
    {
        /// Paper Eq. 32: I = (Ixx + Iyy - Izz)/2 + m C^2.
        Paper => "paper",
        /// Rigid body about a transverse joint axis: I = (Ixx + Iyy)/2 + m C^2.
        Rigid => "rigid",
    }
}

impl InertiaConvention {
    /// The formula, for output: `"I = (Ixx + Iyy - Izz)/2 + m C^2 (paper Eq. 32)"`.
    pub fn formula(self) -> &'static str {
        match self {
            InertiaConvention::Paper => "I = (Ixx + Iyy - Izz)/2 + m C^2 (paper Eq. 32)",
            InertiaConvention::Rigid => "I = (Ixx + Iyy)/2 + m C^2 (rigid body, transverse axis)",
        }
    }

    /// The moment about an axis through the centre of mass that this convention adds
    /// to m C^2, from principal moments (any one unit, returned in the same unit).
    pub fn central_moment(self, moments: PrincipalMoments) -> f64 {
        match self {
            InertiaConvention::Paper => (moments.xx + moments.yy - moments.zz) / 2.0,
            InertiaConvention::Rigid => (moments.xx + moments.yy) / 2.0,
        }
    }
}

// ---------------------------------------------------------------------------------
// Errors

/// Why population data or the paper's results could not be loaded or used.
///
/// Validation errors name the population, the segment, the field (its key in the
/// file), the value with its unit, and the allowed range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PopulationError {
    /// The file could not be read.
    #[error("cannot read `{}`: {message}", path.display())]
    Io { path: PathBuf, message: String },
    /// An error in a file, with its path.
    #[error("{}: {source}", path.display())]
    File {
        path: PathBuf,
        source: Box<PopulationError>,
    },
    /// Not valid TOML, or not the expected structure (missing or unknown keys).
    #[error("invalid {what}: {message}")]
    Toml { what: &'static str, message: String },
    /// A unit in the `[units]` table that is not accepted for that key.
    #[error("units.{key} = `{unit}` is not accepted; accepted: {accepted}")]
    UnknownUnit {
        key: &'static str,
        unit: String,
        accepted: String,
    },
    /// A value outside its allowed range.
    #[error("{context}: {field} = {value}{unit} is out of range: {allowed}")]
    OutOfRange {
        /// Where: `population `german`, segment `shank``, or `file`.
        context: String,
        /// The key in the file, e.g. `mass`.
        field: String,
        value: f64,
        /// The unit as the file states it, with a leading space (or empty).
        unit: String,
        allowed: String,
    },
    /// Principal moments that violate a triangle inequality.
    #[error(
        "{context}: principal moments ixx = {}, iyy = {}, izz = {} {unit} violate {inequality}: {consequence}",
        moments[0], moments[1], moments[2]
    )]
    TriangleInequality {
        /// Where: `population `german`, segment `shank``.
        context: String,
        /// The violated inequality, e.g. `Iyy + Izz >= Ixx`.
        inequality: &'static str,
        /// Ixx, Iyy, Izz as the file gives them.
        moments: [f64; 3],
        /// Their unit as the file states it.
        unit: String,
        /// What it means and whether it can be waived.
        consequence: &'static str,
    },
    /// A list that must not be empty is empty.
    #[error("{what} is empty")]
    Empty { what: String },
    /// Two entries with the same name.
    #[error("{what} `{name}` appears more than once")]
    Duplicate { what: String, name: String },
    /// A name that is empty or contains whitespace.
    #[error("{what} name `{name}` is invalid: {reason}")]
    InvalidName {
        what: String,
        name: String,
        reason: &'static str,
    },
    /// A population name that the table does not have.
    #[error("unknown population `{name}`; known populations: {}", known.join(", "))]
    UnknownPopulation { name: String, known: Vec<String> },
    /// An inertia convention other than `paper` or `rigid`.
    #[error("unknown inertia convention `{input}`; known: paper, rigid")]
    UnknownConvention { input: String },
    /// A printed result whose unit does not fit its quantity.
    #[error("paper results: {field}: {message}")]
    PrintedUnit { field: String, message: String },
}

impl PopulationError {
    /// The error without its file wrapper.
    pub fn root(&self) -> &PopulationError {
        match self {
            PopulationError::File { source, .. } => source.root(),
            other => other,
        }
    }
}

// ---------------------------------------------------------------------------------
// Public data types

/// Where a table comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Source {
    /// Full citation.
    pub citation: String,
    /// DOI without the resolver prefix.
    #[serde(default)]
    pub doi: Option<String>,
    /// Which table of the source.
    #[serde(default)]
    pub table: Option<String>,
    /// Anything a reader must know about the data.
    #[serde(default)]
    pub note: Option<String>,
}

/// The units a population file states, as written in its `[units]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableUnits {
    /// Segment lengths and body height: `cm`, `m` or `mm`.
    pub length: String,
    /// Segment masses and body mass: `kg` or `g`.
    pub mass: String,
    /// Centre of mass from the proximal joint: `%` (of L) or `fraction` (of L).
    pub centre_of_mass: String,
    /// Principal moments about the centre of mass: `kg cm^2`, `kg m^2` or `kg mm^2`.
    pub principal_moments: String,
    /// Gravity: `m/s^2` or `cm/s^2`.
    pub gravity: String,
    /// Densities: `kg/m^3` or `g/cm^3` (required if a `[density]` table is given).
    #[serde(default)]
    pub density: Option<String>,
    /// Ages: `years` (required if any population gives an age).
    #[serde(default)]
    pub age: Option<String>,
}

/// The age of a study's subjects (years).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Age {
    /// A single (mean) age.
    Mean(f64),
    /// A range, printed e.g. as "30–40".
    Range([f64; 2]),
}

impl fmt::Display for Age {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Age::Mean(a) => write!(f, "{a} years"),
            Age::Range([a, b]) => write!(f, "{a}–{b} years"),
        }
    }
}

/// Principal moments of inertia about a segment's centre of mass, z along the
/// segment. In kg m^2 in [`Segment::moments`], in the file's unit in
/// [`PrintedSegment`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PrincipalMoments {
    /// Ixx, across the segment.
    pub xx: f64,
    /// Iyy, across the segment.
    pub yy: f64,
    /// Izz, about the segment's long axis.
    pub zz: f64,
}

/// A segment's numbers exactly as the file gives them, in the file's units
/// ([`PopulationTable::units`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PrintedSegment {
    /// L, in `units.length`.
    pub length: f64,
    /// m, in `units.mass`.
    pub mass: f64,
    /// c, in `units.centre_of_mass`.
    pub com: f64,
    /// Ixx, Iyy, Izz, in `units.principal_moments`.
    pub moments: PrincipalMoments,
}

/// One segment of a population, in SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// E.g. `"thigh"`.
    pub name: String,
    /// Length L (m).
    pub length: f64,
    /// Mass m (kg).
    pub mass: f64,
    /// Centre of mass as a fraction of L from the proximal joint (c/100).
    pub com_fraction: f64,
    /// Principal moments about the centre of mass (kg m^2).
    pub moments: PrincipalMoments,
    /// The stated reason if the file waives the rigid-body triangle inequalities
    /// (Iyy + Izz >= Ixx, Ixx + Izz >= Iyy) for this segment.
    pub triangle_waiver: Option<String>,
    /// The numbers as the file gives them.
    pub printed: PrintedSegment,
}

impl Segment {
    /// Distance C = c L of the centre of mass from the proximal joint (m).
    pub fn com_distance(&self) -> f64 {
        self.com_fraction * self.length
    }

    /// Moment of inertia about the proximal joint axis (kg m^2) in `convention`:
    /// the convention's central moment plus m C^2 (Steiner; paper Eq. 32).
    pub fn joint_inertia(&self, convention: InertiaConvention) -> f64 {
        let c = self.com_distance();
        convention.central_moment(self.moments) + self.mass * c * c
    }

    /// The SI parameters the chain models take.
    pub fn parameters(&self, convention: InertiaConvention) -> SegmentParameters {
        SegmentParameters {
            name: self.name.clone(),
            length: self.length,
            mass: self.mass,
            com: self.com_distance(),
            inertia: self.joint_inertia(convention),
        }
    }
}

/// One population of a table, in SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Population {
    /// Lookup name, e.g. `"bulgarian"`.
    pub name: String,
    /// Display label, e.g. `"Bulgarian males"`.
    pub label: Option<String>,
    /// The study, e.g. `"Nikolova and Toshev"`.
    pub study: Option<String>,
    /// The source's reference number for the study, e.g. `"[6]"`.
    pub reference: Option<String>,
    /// Anything a reader must know about this population's data.
    pub note: Option<String>,
    /// Number of subjects.
    pub n: Option<u32>,
    /// Age of the subjects (years).
    pub age: Option<Age>,
    /// Body height (m).
    pub body_height: Option<f64>,
    /// Body mass (kg).
    pub body_mass: Option<f64>,
    /// Gravitational acceleration of the table (m/s^2).
    pub gravity: f64,
    /// Segments, proximal first (thigh, shank).
    pub segments: Vec<Segment>,
}

impl Population {
    /// The label if given, else the name.
    pub fn display_name(&self) -> &str {
        self.label.as_deref().unwrap_or(&self.name)
    }

    /// SI chain parameters with joint inertias in `convention` and the table's gravity.
    pub fn chain_parameters(&self, convention: InertiaConvention) -> ChainParameters {
        ChainParameters {
            gravity: self.gravity,
            segments: self
                .segments
                .iter()
                .map(|s| s.parameters(convention))
                .collect(),
        }
    }

    /// Waived checks, as sentences for output (empty if none).
    pub fn warnings(&self) -> Vec<String> {
        self.segments
            .iter()
            .filter_map(|s| {
                s.triangle_waiver.as_ref().map(|why| {
                    format!(
                        "population `{}`, segment `{}`: triangle inequality of the principal moments waived: {why}",
                        self.name, s.name
                    )
                })
            })
            .collect()
    }
}

/// A validated table of populations (Table 1 or a user's file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PopulationTable {
    /// Where the data come from.
    pub source: Option<Source>,
    /// The units the file states (the printed numbers are in these).
    pub units: TableUnits,
    /// Gravitational acceleration (m/s^2).
    pub gravity: f64,
    /// Segment densities by segment name (kg/m^3); information only.
    pub densities: BTreeMap<String, f64>,
    /// The populations, in file order.
    pub populations: Vec<Population>,
}

// ---------------------------------------------------------------------------------
// The file format (private mirror, deserialised then validated)

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTable {
    gravity: f64,
    #[serde(default)]
    source: Option<Source>,
    units: TableUnits,
    #[serde(default)]
    density: BTreeMap<String, f64>,
    #[serde(default)]
    population: Vec<RawPopulation>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPopulation {
    name: String,
    #[serde(default)]
    label: Option<String>,
    #[serde(default)]
    study: Option<String>,
    #[serde(default)]
    reference: Option<String>,
    #[serde(default)]
    note: Option<String>,
    #[serde(default)]
    n: Option<u32>,
    #[serde(default)]
    age: Option<Age>,
    #[serde(default)]
    body_height: Option<f64>,
    #[serde(default)]
    body_mass: Option<f64>,
    #[serde(default)]
    segment: Vec<RawSegment>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    name: String,
    length: f64,
    mass: f64,
    com: f64,
    ixx: f64,
    iyy: f64,
    izz: f64,
    #[serde(default)]
    waive_triangle_inequality: Option<String>,
}

/// Conversion factors of a table to SI, from its `[units]`.
struct Factors {
    length: f64,
    mass: f64,
    /// To a fraction of L.
    com: f64,
    /// Upper bound of c in the file's unit (100 for %, 1 for fraction).
    com_max: f64,
    moments: f64,
    gravity: f64,
    density: f64,
}

fn unit_factor(key: &'static str, unit: &str, kind: QuantityKind) -> Result<f64, PopulationError> {
    kind.factor(unit).map_err(|_| PopulationError::UnknownUnit {
        key,
        unit: unit.to_string(),
        accepted: kind.accepted_units().join(", "),
    })
}

impl Factors {
    fn new(units: &TableUnits) -> Result<Self, PopulationError> {
        let (com, com_max) = match units.centre_of_mass.trim() {
            "%" => (0.01, 100.0),
            "fraction" => (1.0, 1.0),
            other => {
                return Err(PopulationError::UnknownUnit {
                    key: "centre_of_mass",
                    unit: other.to_string(),
                    accepted: "% (of the segment length), fraction (of the segment length)"
                        .to_string(),
                })
            }
        };
        if let Some(age) = &units.age {
            if age.trim() != "years" {
                return Err(PopulationError::UnknownUnit {
                    key: "age",
                    unit: age.clone(),
                    accepted: "years".to_string(),
                });
            }
        }
        let density = match &units.density {
            Some(d) => unit_factor("density", d, QuantityKind::Density)?,
            None => f64::NAN,
        };
        Ok(Factors {
            length: unit_factor("length", &units.length, QuantityKind::Length)?,
            mass: unit_factor("mass", &units.mass, QuantityKind::Mass)?,
            com,
            com_max,
            moments: unit_factor(
                "principal_moments",
                &units.principal_moments,
                QuantityKind::MomentOfInertia,
            )?,
            gravity: unit_factor("gravity", &units.gravity, QuantityKind::Acceleration)?,
            density,
        })
    }
}

/// Checks a number: finite and inside the range described by `ok`/`allowed`.
fn check(
    context: &str,
    field: &str,
    value: f64,
    unit: &str,
    ok: impl Fn(f64) -> bool,
    allowed: &str,
) -> Result<(), PopulationError> {
    if value.is_finite() && ok(value) {
        return Ok(());
    }
    let allowed = if value.is_finite() {
        allowed.to_string()
    } else {
        format!("must be a finite number ({allowed})")
    };
    Err(PopulationError::OutOfRange {
        context: context.to_string(),
        field: field.to_string(),
        value,
        unit: if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        },
        allowed,
    })
}

fn check_name(what: &str, name: &str) -> Result<(), PopulationError> {
    let reason = if name.is_empty() {
        Some("it is empty")
    } else if name.chars().any(char::is_whitespace) {
        Some("it contains whitespace (use `-` or `_`)")
    } else {
        None
    };
    match reason {
        Some(reason) => Err(PopulationError::InvalidName {
            what: what.to_string(),
            name: name.to_string(),
            reason,
        }),
        None => Ok(()),
    }
}

/// Relative slack for the triangle inequalities, so that moments that satisfy them
/// with equality (a thin rod: Izz = 0, Ixx = Iyy) are not rejected by rounding.
const TRIANGLE_SLACK: f64 = 1e-9;

fn check_moments(
    population: &str,
    segment: &RawSegment,
    unit: &str,
) -> Result<(), PopulationError> {
    let (ixx, iyy, izz) = (segment.ixx, segment.iyy, segment.izz);
    let slack = TRIANGLE_SLACK * (ixx + iyy + izz);
    let violation = |inequality, consequence| PopulationError::TriangleInequality {
        context: format!("population `{population}`, segment `{}`", segment.name),
        inequality,
        moments: [ixx, iyy, izz],
        unit: unit.to_string(),
        consequence,
    };
    // Needed by Eq. 32 itself: (Ixx + Iyy - Izz)/2 is the second moment of mass along
    // the axis, which cannot be negative. Not waivable.
    if ixx + iyy + slack < izz {
        return Err(violation(
            "Ixx + Iyy >= Izz",
            "the axial second moment (Ixx + Iyy - Izz)/2 of paper Eq. 32 would be negative; this cannot be waived",
        ));
    }
    if segment.waive_triangle_inequality.is_none() {
        const RIGID: &str = "no rigid body has such principal moments; to keep data as printed, set waive_triangle_inequality = \"<reason>\" on the segment";
        if iyy + izz + slack < ixx {
            return Err(violation("Iyy + Izz >= Ixx", RIGID));
        }
        if ixx + izz + slack < iyy {
            return Err(violation("Ixx + Izz >= Iyy", RIGID));
        }
    }
    Ok(())
}

/// The table's gravity in m/s^2, checked > 0 in the file's unit.
fn gravity_si(gravity: f64, units: &TableUnits, f: &Factors) -> Result<f64, PopulationError> {
    check(
        "file",
        "gravity",
        gravity,
        &units.gravity,
        |v| v > 0.0,
        "must be > 0",
    )?;
    Ok(gravity * f.gravity)
}

/// The `[density]` table in kg/m^3, each checked > 0; it needs `units.density`.
fn densities_si(
    density: &BTreeMap<String, f64>,
    units: &TableUnits,
    f: &Factors,
) -> Result<BTreeMap<String, f64>, PopulationError> {
    if !density.is_empty() && units.density.is_none() {
        return Err(PopulationError::UnknownUnit {
            key: "density",
            unit: String::new(),
            accepted: "kg/m^3, g/cm^3 (units.density is required with a [density] table)"
                .to_string(),
        });
    }
    let mut densities = BTreeMap::new();
    for (name, &rho) in density {
        let unit = units.density.as_deref().unwrap_or("");
        check("density", name, rho, unit, |v| v > 0.0, "must be > 0")?;
        densities.insert(name.clone(), rho * f.density);
    }
    Ok(densities)
}

/// The populations in SI, in file order: at least one, names valid and unique.
fn populations_si(
    raw: Vec<RawPopulation>,
    units: &TableUnits,
    f: &Factors,
    gravity: f64,
) -> Result<Vec<Population>, PopulationError> {
    if raw.is_empty() {
        return Err(PopulationError::Empty {
            what: "the list of populations ([[population]])".into(),
        });
    }
    let mut populations: Vec<Population> = Vec::with_capacity(raw.len());
    for p in raw {
        check_name("population", &p.name)?;
        if populations.iter().any(|q| q.name == p.name) {
            return Err(PopulationError::Duplicate {
                what: "population".into(),
                name: p.name,
            });
        }
        populations.push(population_si(p, units, f, gravity)?);
    }
    Ok(populations)
}

/// One population in SI: its description checked, then its segments.
fn population_si(
    p: RawPopulation,
    units: &TableUnits,
    f: &Factors,
    gravity: f64,
) -> Result<Population, PopulationError> {
    let ctx = format!("population `{}`", p.name);
    check_description(&ctx, &p, units)?;
    let segments = segments_si(&ctx, &p, units, f)?;
    Ok(Population {
        name: p.name,
        label: p.label,
        study: p.study,
        reference: p.reference,
        note: p.note,
        n: p.n,
        age: p.age,
        body_height: p.body_height.map(|h| h * f.length),
        body_mass: p.body_mass.map(|m| m * f.mass),
        gravity,
        segments,
    })
}

/// n >= 1, ages > 0 (a range ordered; `units.age` required), body height and body mass
/// > 0, where given.
fn check_description(
    ctx: &str,
    p: &RawPopulation,
    units: &TableUnits,
) -> Result<(), PopulationError> {
    if let Some(n) = p.n {
        check(ctx, "n", f64::from(n), "", |v| v >= 1.0, "must be >= 1")?;
    }
    if let Some(age) = p.age {
        if units.age.is_none() {
            return Err(PopulationError::UnknownUnit {
                key: "age",
                unit: String::new(),
                accepted: "years (units.age is required when an age is given)".into(),
            });
        }
        match age {
            Age::Mean(a) => check(ctx, "age", a, "years", |v| v > 0.0, "must be > 0")?,
            Age::Range([a, b]) => {
                check(ctx, "age[0]", a, "years", |v| v > 0.0, "must be > 0")?;
                check(ctx, "age[1]", b, "years", |v| v >= a, "must be >= age[0]")?;
            }
        }
    }
    if let Some(h) = p.body_height {
        check(
            ctx,
            "body_height",
            h,
            &units.length,
            |v| v > 0.0,
            "must be > 0",
        )?;
    }
    if let Some(m) = p.body_mass {
        check(ctx, "body_mass", m, &units.mass, |v| v > 0.0, "must be > 0")?;
    }
    Ok(())
}

/// The segments of population `p` in SI, in file order: at least one, names valid and
/// unique.
fn segments_si(
    ctx: &str,
    p: &RawPopulation,
    units: &TableUnits,
    f: &Factors,
) -> Result<Vec<Segment>, PopulationError> {
    if p.segment.is_empty() {
        return Err(PopulationError::Empty {
            what: format!("{ctx}: the list of segments ([[population.segment]])"),
        });
    }
    let mut segments: Vec<Segment> = Vec::with_capacity(p.segment.len());
    for s in &p.segment {
        check_name(&format!("{ctx}: segment"), &s.name)?;
        if segments.iter().any(|t| t.name == s.name) {
            return Err(PopulationError::Duplicate {
                what: format!("{ctx}: segment"),
                name: s.name.clone(),
            });
        }
        let sctx = format!("{ctx}, segment `{}`", s.name);
        check_segment(&sctx, &p.name, s, units, f)?;
        segments.push(segment_si(s, f));
    }
    Ok(segments)
}

/// Length and mass > 0, centre of mass within the segment, principal moments >= 0 and
/// obeying the triangle inequalities (see [`check_moments`]), a waiver with its reason.
fn check_segment(
    sctx: &str,
    population: &str,
    s: &RawSegment,
    units: &TableUnits,
    f: &Factors,
) -> Result<(), PopulationError> {
    check(
        sctx,
        "length",
        s.length,
        &units.length,
        |v| v > 0.0,
        "must be > 0",
    )?;
    check(
        sctx,
        "mass",
        s.mass,
        &units.mass,
        |v| v > 0.0,
        "must be > 0",
    )?;
    let com_unit = units.centre_of_mass.trim();
    let com_allowed = format!(
        "must be in [0, {}] {com_unit} of the segment length from the proximal joint",
        f.com_max
    );
    check(
        sctx,
        "com",
        s.com,
        com_unit,
        |v| (0.0..=f.com_max).contains(&v),
        &com_allowed,
    )?;
    let mu = &units.principal_moments;
    for (field, v) in [("ixx", s.ixx), ("iyy", s.iyy), ("izz", s.izz)] {
        check(sctx, field, v, mu, |v| v >= 0.0, "must be >= 0")?;
    }
    check_moments(population, s, mu)?;
    if let Some(why) = &s.waive_triangle_inequality {
        if why.trim().is_empty() {
            return Err(PopulationError::InvalidName {
                what: format!("{sctx}: waive_triangle_inequality"),
                name: why.clone(),
                reason: "the waiver must state its reason",
            });
        }
    }
    Ok(())
}

/// A checked segment in SI, keeping the values as printed.
fn segment_si(s: &RawSegment, f: &Factors) -> Segment {
    Segment {
        name: s.name.clone(),
        length: s.length * f.length,
        mass: s.mass * f.mass,
        com_fraction: s.com * f.com,
        moments: PrincipalMoments {
            xx: s.ixx * f.moments,
            yy: s.iyy * f.moments,
            zz: s.izz * f.moments,
        },
        triangle_waiver: s.waive_triangle_inequality.clone(),
        printed: PrintedSegment {
            length: s.length,
            mass: s.mass,
            com: s.com,
            moments: PrincipalMoments {
                xx: s.ixx,
                yy: s.iyy,
                zz: s.izz,
            },
        },
    }
}

impl PopulationTable {
    /// Table 1 of the paper, embedded from `fixtures/populations.toml`.
    pub fn embedded() -> Result<Self, PopulationError> {
        Self::from_toml_str(EMBEDDED_POPULATIONS)
    }

    /// The chain of population `name` of the embedded Table 1 under `convention`: what
    /// a model's `from_chain` takes to be the paper's leg of that population (Figures 4
    /// and 5 use `bulgarian` with [`InertiaConvention::Paper`]).
    pub fn embedded_chain(
        name: &str,
        convention: InertiaConvention,
    ) -> Result<ChainParameters, PopulationError> {
        Ok(Self::embedded()?.get(name)?.chain_parameters(convention))
    }

    /// Reads and validates a population file (the format of
    /// `fixtures/populations.toml`). Errors carry the path.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, PopulationError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| PopulationError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text).map_err(|e| PopulationError::File {
            path: path.to_path_buf(),
            source: Box::new(e),
        })
    }

    /// Parses and validates a population table from TOML text.
    ///
    /// Checks: units accepted ([`TableUnits`]); gravity > 0; at least one population,
    /// names non-empty without whitespace and unique; per population at least one
    /// segment with unique names; n >= 1, ages, body height and body mass > 0 where
    /// given; per segment length > 0, mass > 0, centre of mass in [0, 100] % (or
    /// [0, 1] as a fraction), principal moments >= 0 and obeying the triangle
    /// inequalities Ixx + Iyy >= Izz, Iyy + Izz >= Ixx, Ixx + Izz >= Iyy (the last two
    /// waivable per segment with `waive_triangle_inequality = "<reason>"`, which
    /// [`Population::warnings`] reports); densities > 0.
    pub fn from_toml_str(text: &str) -> Result<Self, PopulationError> {
        let raw: RawTable = toml::from_str(text).map_err(|e| PopulationError::Toml {
            what: "population table",
            message: e.to_string(),
        })?;
        let RawTable {
            gravity,
            source,
            units,
            density,
            population,
        } = raw;
        let f = Factors::new(&units)?;
        let gravity = gravity_si(gravity, &units, &f)?;
        let densities = densities_si(&density, &units, &f)?;
        let populations = populations_si(population, &units, &f, gravity)?;
        Ok(PopulationTable {
            source,
            units,
            gravity,
            densities,
            populations,
        })
    }

    /// The population names, in file order.
    pub fn names(&self) -> Vec<&str> {
        self.populations.iter().map(|p| p.name.as_str()).collect()
    }

    /// Looks a population up by name (exact, else ASCII case-insensitive); the error
    /// lists the known names.
    pub fn get(&self, name: &str) -> Result<&Population, PopulationError> {
        let wanted = name.trim();
        self.populations
            .iter()
            .find(|p| p.name == wanted)
            .or_else(|| {
                self.populations
                    .iter()
                    .find(|p| p.name.eq_ignore_ascii_case(wanted))
            })
            .ok_or_else(|| PopulationError::UnknownPopulation {
                name: name.to_string(),
                known: self.names().into_iter().map(String::from).collect(),
            })
    }

    /// All waived checks of all populations, as sentences for output.
    pub fn warnings(&self) -> Vec<String> {
        self.populations
            .iter()
            .flat_map(Population::warnings)
            .collect()
    }
}

// ---------------------------------------------------------------------------------
// The paper's printed results

/// One number as the paper prints it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawPrinted")]
pub struct PrintedValue {
    /// The printed number, in `unit`.
    pub value: f64,
    /// Its unit (`"1"` for a dimensionless number).
    pub unit: String,
    /// The same value in SI (rad, rad/s, s, m, m/s, 1/s); equal to `value` for `"1"`.
    pub si: f64,
    /// The quantity kind the unit belongs to (`None` for dimensionless).
    pub kind: Option<QuantityKind>,
    /// Where it is printed, e.g. `"Eq. (38), Section 5.1"`.
    pub location: String,
    /// The printed words.
    pub quote: String,
    /// The printed expression if the paper gives one (`"5π/100"`).
    pub expression: Option<String>,
    /// limb's remark on the value (missing unit, inconsistency).
    pub note: Option<String>,
}

impl fmt::Display for PrintedValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.unit == "1" {
            write!(f, "{}", self.value)
        } else {
            write!(f, "{} {}", self.value, self.unit)
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPrinted {
    value: f64,
    unit: String,
    location: String,
    quote: String,
    #[serde(default)]
    expression: Option<String>,
    #[serde(default)]
    note: Option<String>,
}

/// Every kind whose unit tables are searched to classify a printed unit.
const ALL_KINDS: [QuantityKind; 10] = [
    QuantityKind::Angle,
    QuantityKind::AngularVelocity,
    QuantityKind::Time,
    QuantityKind::Length,
    QuantityKind::Mass,
    QuantityKind::Cadence,
    QuantityKind::Speed,
    QuantityKind::Acceleration,
    QuantityKind::MomentOfInertia,
    QuantityKind::Density,
];

impl TryFrom<RawPrinted> for PrintedValue {
    type Error = String;
    fn try_from(raw: RawPrinted) -> Result<Self, String> {
        if !raw.value.is_finite() {
            return Err(format!("value {} is not finite", raw.value));
        }
        let (kind, si) = if raw.unit == "1" {
            (None, raw.value)
        } else {
            let kind = ALL_KINDS
                .into_iter()
                .find(|k| k.factor(&raw.unit).is_ok())
                .ok_or_else(|| format!("unknown unit `{}`", raw.unit))?;
            let si = kind
                .to_si(raw.value, &raw.unit)
                .map_err(|e: UnitError| e.to_string())?;
            (Some(kind), si)
        };
        Ok(PrintedValue {
            value: raw.value,
            unit: raw.unit,
            si,
            kind,
            location: raw.location,
            quote: raw.quote,
            expression: raw.expression,
            note: raw.note,
        })
    }
}

/// Eq. 38 for one population: the paper's omega (rad/s) and r = A2/A1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrintedModes {
    /// The paper's label, e.g. `"Bulgarians"`.
    pub label: String,
    /// omega (rad/s).
    pub omega: PrintedValue,
    /// r = A2/A1 (dimensionless).
    pub r: PrintedValue,
}

/// Section 6, paragraph 3: the small-angle motion (Bulgarian, Eq. 36).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmallAngleResults {
    /// T = 2 pi/omega (s).
    pub period: PrintedValue,
    /// T1/2 (s).
    pub half_period: PrintedValue,
    /// "about 2400 steps/h".
    pub cadence: PrintedValue,
    /// The assumed step length, 0.6 m.
    pub assumed_step_length: PrintedValue,
    /// 1.44 km/h.
    pub speed: PrintedValue,
}

/// A numerical run of Figure 4 or 5: initial conditions and Section 6's gait numbers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureResults {
    /// theta1(0) (rad).
    pub theta1_0: PrintedValue,
    /// theta2(0) (rad).
    pub theta2_0: PrintedValue,
    /// omega1(0) (rad/s; the paper prints no unit).
    pub omega1_0: PrintedValue,
    /// omega2(0) (rad/s; the paper prints no unit).
    pub omega2_0: PrintedValue,
    /// The plotted time span t in [0, 20] (s).
    pub duration: PrintedValue,
    /// T1/2 read from the plot (s).
    pub half_period: PrintedValue,
    /// The printed speed (km/h).
    pub speed: PrintedValue,
    /// The angle inside the step-length sine (deg).
    pub step_angle: PrintedValue,
    /// The printed step length (m).
    pub step_length: PrintedValue,
}

/// Section 8: the largest amplitude and the "maximum possible" speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConclusionResults {
    /// theta1 ~ 25 deg.
    pub amplitude: PrintedValue,
    /// About 3.0 km/h.
    pub max_speed: PrintedValue,
}

/// A literature gait the paper compares with (not a model result).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiteratureGait {
    /// T1/2 (s).
    pub half_period: PrintedValue,
    /// Speed (m/s).
    pub speed: PrintedValue,
    /// Step length (m).
    pub step_length: PrintedValue,
}

/// The literature values of Section 6 (Refs. 29 and 77 of the paper).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiteratureResults {
    /// Slow walk.
    pub slow_walk: LiteratureGait,
    /// Fast walk.
    pub fast_walk: LiteratureGait,
}

/// Everything the paper printed that limb reproduces, from
/// `fixtures/paper_results.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperResults {
    /// The paper.
    pub source: Source,
    /// Eq. 38, by population name (`bulgarian`, `russian`, `german`, `us-american`).
    pub eq38: BTreeMap<String, PrintedModes>,
    /// Section 6, paragraph 3.
    pub small_angle: SmallAngleResults,
    /// Figure 4 (from 5 pi/100 = 9 deg).
    pub figure4: FigureResults,
    /// Figure 5 (from 5 pi/36 = 25 deg).
    pub figure5: FigureResults,
    /// Section 8.
    pub conclusion: ConclusionResults,
    /// Literature values cited in Section 6.
    pub literature: LiteratureResults,
}

fn expect_kind(
    field: &str,
    value: &PrintedValue,
    kind: Option<QuantityKind>,
) -> Result<(), PopulationError> {
    if value.kind == kind {
        return Ok(());
    }
    let expected = kind.map_or("dimensionless (unit \"1\")".to_string(), |k| {
        format!("a {k} ({})", k.accepted_units().join(", "))
    });
    Err(PopulationError::PrintedUnit {
        field: field.to_string(),
        message: format!("unit `{}` does not fit: expected {expected}", value.unit),
    })
}

impl PaperResults {
    /// The paper's printed results, embedded from `fixtures/paper_results.toml`.
    pub fn embedded() -> Result<Self, PopulationError> {
        Self::from_toml_str(EMBEDDED_PAPER_RESULTS)
    }

    /// Parses results in the format of `fixtures/paper_results.toml` and checks that
    /// each value's unit fits its quantity (omega an angular velocity, r
    /// dimensionless, half periods times, ...).
    pub fn from_toml_str(text: &str) -> Result<Self, PopulationError> {
        let results: PaperResults = toml::from_str(text).map_err(|e| PopulationError::Toml {
            what: "paper results",
            message: e.to_string(),
        })?;
        use QuantityKind::*;
        for (name, m) in &results.eq38 {
            expect_kind(
                &format!("eq38.{name}.omega"),
                &m.omega,
                Some(AngularVelocity),
            )?;
            expect_kind(&format!("eq38.{name}.r"), &m.r, None)?;
        }
        let s = &results.small_angle;
        expect_kind("small_angle.period", &s.period, Some(Time))?;
        expect_kind("small_angle.half_period", &s.half_period, Some(Time))?;
        expect_kind("small_angle.cadence", &s.cadence, Some(Cadence))?;
        expect_kind(
            "small_angle.assumed_step_length",
            &s.assumed_step_length,
            Some(Length),
        )?;
        expect_kind("small_angle.speed", &s.speed, Some(Speed))?;
        for (fig, r) in [("figure4", &results.figure4), ("figure5", &results.figure5)] {
            expect_kind(&format!("{fig}.theta1_0"), &r.theta1_0, Some(Angle))?;
            expect_kind(&format!("{fig}.theta2_0"), &r.theta2_0, Some(Angle))?;
            expect_kind(
                &format!("{fig}.omega1_0"),
                &r.omega1_0,
                Some(AngularVelocity),
            )?;
            expect_kind(
                &format!("{fig}.omega2_0"),
                &r.omega2_0,
                Some(AngularVelocity),
            )?;
            expect_kind(&format!("{fig}.duration"), &r.duration, Some(Time))?;
            expect_kind(&format!("{fig}.half_period"), &r.half_period, Some(Time))?;
            expect_kind(&format!("{fig}.speed"), &r.speed, Some(Speed))?;
            expect_kind(&format!("{fig}.step_angle"), &r.step_angle, Some(Angle))?;
            expect_kind(&format!("{fig}.step_length"), &r.step_length, Some(Length))?;
        }
        expect_kind(
            "conclusion.amplitude",
            &results.conclusion.amplitude,
            Some(Angle),
        )?;
        expect_kind(
            "conclusion.max_speed",
            &results.conclusion.max_speed,
            Some(Speed),
        )?;
        for (walk, g) in [
            ("slow_walk", &results.literature.slow_walk),
            ("fast_walk", &results.literature.fast_walk),
        ] {
            expect_kind(
                &format!("literature.{walk}.half_period"),
                &g.half_period,
                Some(Time),
            )?;
            expect_kind(&format!("literature.{walk}.speed"), &g.speed, Some(Speed))?;
            expect_kind(
                &format!("literature.{walk}.step_length"),
                &g.step_length,
                Some(Length),
            )?;
        }
        Ok(results)
    }

    /// Eq. 38 for a population name, if the paper printed it.
    pub fn eq38(&self, population: &str) -> Option<&PrintedModes> {
        self.eq38.get(population)
    }
}
