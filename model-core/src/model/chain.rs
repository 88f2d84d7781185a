//! Numerical parameters of a planar chain, in SI units, as data (from a population
//! table, a regression, or a user's file) to fill a generated model's parameter struct.

use serde::{Deserialize, Serialize};

/// One segment's parameters, SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentParameters {
    /// Segment name, e.g. `"thigh"`.
    pub name: String,
    /// Length L from the proximal to the distal joint (m).
    pub length: f64,
    /// Mass m (kg).
    pub mass: f64,
    /// Distance C of the centre of mass from the proximal joint (m).
    pub com: f64,
    /// Moment of inertia about the proximal joint axis (kg m^2), in whatever inertia
    /// convention produced it (see [`crate::data::population::InertiaConvention`]).
    pub inertia: f64,
}

/// A chain: gravity and the segments from the pivot outwards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChainParameters {
    /// Gravitational acceleration g (m/s^2).
    pub gravity: f64,
    /// Segments, proximal first.
    pub segments: Vec<SegmentParameters>,
}

/// One joint's passive elements (SI), filling the damping, stiffness and rest-angle
/// parameters a model declares for the joint of that name (see
/// [`crate::model::driven`]). A joint the data does not list has no damper and no spring.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointParameters {
    /// Joint name, as declared (`"hip"`, `"knee"`).
    pub name: String,
    /// Viscous damping c (N m s/rad), >= 0.
    pub damping: f64,
    /// Spring stiffness k (N m/rad), >= 0.
    pub stiffness: f64,
    /// The spring's rest angle r (rad), of the joint's relative angle.
    pub rest: f64,
}

impl JointParameters {
    /// A joint with neither damper nor spring.
    pub fn none(name: &str) -> Self {
        JointParameters {
            name: name.to_string(),
            damping: 0.0,
            stiffness: 0.0,
            rest: 0.0,
        }
    }
}

/// Standard gravity (m/s^2), the CGPM value. The paper uses 9.8 m/s^2 (Section 3).
pub const STANDARD_GRAVITY: f64 = 9.806_65;

/// Why a chain's numbers could not fill a model's parameters.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParameterError {
    /// The model has a different number of segments than the data.
    #[error("the model has {expected} segments but the data has {found}")]
    SegmentCount { expected: usize, found: usize },
    /// One symbol is used for two quantities whose values differ.
    #[error("parameter `{symbol}` is used for several quantities with different values ({first} and {second})")]
    Conflict {
        symbol: &'static str,
        first: f64,
        second: f64,
    },
    /// A value outside its physical range.
    #[error("{field} = {} is out of range: {allowed}", crate::numeric::readable::Readable(*value))]
    OutOfRange {
        field: String,
        value: f64,
        allowed: &'static str,
    },
    /// Joint data for a joint the model does not declare.
    #[error("the model has no joint `{name}` with elements (its joints: {known})")]
    UnknownJoint { name: String, known: String },
}

/// Checks chain data before it fills a model with `dof` segments: the segment count,
/// g > 0, L > 0, m > 0, 0 <= C <= L, and I >= m C^2 (the moment about the proximal joint
/// is at least the point-mass part, by the parallel-axis theorem).
pub fn check_chain(chain: &ChainParameters, dof: usize) -> Result<(), ParameterError> {
    if chain.segments.len() != dof {
        return Err(ParameterError::SegmentCount {
            expected: dof,
            found: chain.segments.len(),
        });
    }
    let bad = |field: String, value: f64, allowed: &'static str| {
        Err(ParameterError::OutOfRange {
            field,
            value,
            allowed,
        })
    };
    // The upper bounds are far past any body or machine; they keep the mass matrix,
    // its determinant and the energies finite (m L^2 up to 10^20, squared 10^40).
    if !(chain.gravity > 0.0 && chain.gravity <= 1e6) {
        return bad(
            "gravity (m/s^2)".into(),
            chain.gravity,
            "a positive number up to 1e6",
        );
    }
    for s in &chain.segments {
        if !(s.length > 0.0 && s.length <= 1e6) {
            return bad(
                format!("segment `{}` length (m)", s.name),
                s.length,
                "a positive number up to 1e6",
            );
        }
        if !(s.mass > 0.0 && s.mass <= 1e8) {
            return bad(
                format!("segment `{}` mass (kg)", s.name),
                s.mass,
                "a positive number up to 1e8",
            );
        }
        if !(s.com >= 0.0 && s.com <= s.length) {
            return bad(
                format!(
                    "segment `{}` centre of mass (m from the proximal joint)",
                    s.name
                ),
                s.com,
                "between 0 and the segment length",
            );
        }
        let point_mass = s.mass * s.com * s.com;
        if !(s.inertia > 0.0 && s.inertia <= 1e21 && s.inertia >= point_mass * (1.0 - 1e-12)) {
            return bad(
                format!(
                    "segment `{}` moment of inertia about the proximal joint (kg m^2)",
                    s.name
                ),
                s.inertia,
                "positive, at least m C^2 (parallel-axis theorem) and up to 1e21",
            );
        }
    }
    Ok(())
}

/// Checks joint data against the joints a model declares (`known`, by name):
/// each name known and given once, damping >= 0 and stiffness >= 0 (N m s/rad, N m/rad)
/// and a finite rest angle (rad).
pub fn check_joints(joints: &[JointParameters], known: &[&str]) -> Result<(), ParameterError> {
    for (k, j) in joints.iter().enumerate() {
        if !known.contains(&j.name.as_str()) || joints[..k].iter().any(|o| o.name == j.name) {
            return Err(ParameterError::UnknownJoint {
                name: j.name.clone(),
                known: if known.is_empty() {
                    "none".into()
                } else {
                    known.join(", ")
                },
            });
        }
        let bad = |what: &str, value: f64, allowed: &'static str| ParameterError::OutOfRange {
            field: format!("joint `{}` {what}", j.name),
            value,
            allowed,
        };
        if !(j.damping >= 0.0 && j.damping.is_finite()) {
            return Err(bad(
                "damping (N m s/rad)",
                j.damping,
                "zero or a positive number",
            ));
        }
        if !(j.stiffness >= 0.0 && j.stiffness.is_finite()) {
            return Err(bad(
                "stiffness (N m/rad)",
                j.stiffness,
                "zero or a positive number",
            ));
        }
        if !j.rest.is_finite() {
            return Err(bad("rest angle (rad)", j.rest, "a finite angle"));
        }
    }
    Ok(())
}

impl ChainParameters {
    /// The same chain with every length scaled by `k` at unchanged masses: L and C by
    /// k, moments of inertia by k^2 (a geometrically similar limb, e.g. a longer leg).
    pub fn with_lengths_scaled(&self, k: f64) -> ChainParameters {
        ChainParameters {
            gravity: self.gravity,
            segments: self
                .segments
                .iter()
                .map(|s| SegmentParameters {
                    name: s.name.clone(),
                    length: s.length * k,
                    mass: s.mass,
                    com: s.com * k,
                    inertia: s.inertia * k * k,
                })
                .collect(),
        }
    }
}
