//! A chain as plain numbers (SI), the common ground of the model formats limb reads and
//! writes: its own TOML model files, biorbd's `.bioMod` ([`super::biomod`]) and
//! OpenSim's `.osim` ([`super::osim`]). A reader fills a [`ModelNumbers`]; a writer
//! takes one. A chain from any source becomes a limb model through the TOML text of
//! [`ModelNumbers::to_toml`], read back by [`super::model_file`], so every format is
//! checked by the same rules as a file written by hand.

use super::model_file::ModelFile;
use crate::model::chain::ChainParameters;
use model_symbolic::declaration::default_joint_label;
use model_symbolic::{Expr, InertiaReference};
use std::fmt::Write as _;

/// The version of limb that writes a file, for the comment each written file starts with.
pub const LIMB_VERSION: &str = env!("CARGO_PKG_VERSION");

/// One segment, SI.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentNumbers {
    /// Name, an identifier (`thigh`).
    pub name: String,
    /// Length L from the proximal to the distal joint (m).
    pub length: f64,
    /// Mass m (kg).
    pub mass: f64,
    /// Distance C of the centre of mass from the proximal joint along the axis (m).
    pub com: f64,
    /// Offset D of the centre of mass from the axis, perpendicular to it in the plane,
    /// positive forward (m).
    pub com_offset: f64,
    /// Moment of inertia about the transverse axis of the plane of motion (kg m^2),
    /// taken about `inertia_about`.
    pub inertia: f64,
    /// Where `inertia` is taken about.
    pub inertia_about: InertiaReference,
}

impl SegmentNumbers {
    /// The moment about the centre of mass (kg m^2).
    pub fn inertia_cm(&self) -> f64 {
        match self.inertia_about {
            InertiaReference::CentreOfMass => self.inertia,
            InertiaReference::ProximalJoint => {
                self.inertia - self.mass * (self.com * self.com + self.com_offset * self.com_offset)
            }
        }
    }
}

/// The elements and range of one joint, at the proximal joint of segment `segment`.
#[derive(Clone, Debug, PartialEq)]
pub struct JointNumbers {
    /// Name, an identifier (`knee`).
    pub name: String,
    /// The segment it drives (0-based).
    pub segment: usize,
    /// A torque input.
    pub torque: bool,
    /// Viscous damping (N m s/rad).
    pub damping: Option<f64>,
    /// Spring stiffness (N m/rad).
    pub stiffness: Option<f64>,
    /// The spring's rest angle (rad).
    pub rest: Option<f64>,
    /// The range [low, high] of the relative angle theta_j - theta_{j-1} (rad).
    pub range: Option<(f64, f64)>,
}

/// A chain hanging from a fixed pivot, SI, angles absolute as in limb.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelNumbers {
    /// The model's name.
    pub name: String,
    /// Gravitational acceleration g (m/s^2), positive.
    pub gravity: f64,
    /// Segments, proximal first.
    pub segments: Vec<SegmentNumbers>,
    /// Joints with elements, a range or a name of their own, proximal first, at most one
    /// per segment; a segment's joint not listed is called `<segment>_joint`.
    pub joints: Vec<JointNumbers>,
}

/// Why a model cannot be given as numbers.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum NumbersError {
    /// A quantity is a parameter with no value (a macro's symbolic model).
    #[error("model `{model}`: `{what}` is the parameter `{name}` without a value")]
    Unvalued {
        model: String,
        what: String,
        name: String,
    },
}

impl ModelNumbers {
    /// The numbers of a model file (its parameters' values substituted).
    pub fn from_model_file(file: &ModelFile) -> Result<ModelNumbers, NumbersError> {
        let value = |e: &Expr, what: &str| -> Result<f64, NumbersError> {
            if let Some(n) = e.as_num() {
                return Ok(n.to_f64());
            }
            let name = e.as_sym().map(|s| s.name.to_string()).unwrap_or_default();
            file.value(&name).ok_or_else(|| NumbersError::Unvalued {
                model: file.name.clone(),
                what: what.to_string(),
                name,
            })
        };
        let spec = &file.spec;
        let segments = spec
            .segments
            .iter()
            .map(|s| {
                let at = |k: &str| format!("{k} of segment {}", s.name);
                Ok(SegmentNumbers {
                    name: s.name.clone(),
                    length: value(&s.length, &at("length"))?,
                    mass: value(&s.mass, &at("mass"))?,
                    com: value(&s.com, &at("com"))?,
                    com_offset: value(&s.com_offset, &at("com_offset"))?,
                    inertia: value(&s.inertia, &at("inertia"))?,
                    inertia_about: s.inertia_reference,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        // One entry per segment whose joint has elements, a range or a declared name
        // (a label other than the default `<segment>_joint`).
        let mut joints = Vec::new();
        for (i, seg) in spec.segments.iter().enumerate() {
            let label = file
                .joint_labels
                .get(i)
                .cloned()
                .unwrap_or_else(|| default_joint_label(&seg.name));
            let range = file.joint_ranges.get(i).copied().flatten();
            let mut numbers = JointNumbers {
                name: label,
                segment: i,
                torque: false,
                damping: None,
                stiffness: None,
                rest: None,
                range,
            };
            let elements = spec.joints.iter().find(|j| j.segment == i);
            if let Some(j) = elements {
                let opt = |e: &Option<Expr>, k: &str| {
                    e.as_ref()
                        .map(|e| value(e, &format!("{k} of joint {}", j.name)))
                        .transpose()
                };
                numbers.torque = j.torque;
                numbers.damping = opt(&j.damping, "damping")?;
                numbers.stiffness = opt(&j.stiffness, "stiffness")?;
                numbers.rest = opt(&j.rest, "rest")?;
            }
            if elements.is_some()
                || range.is_some()
                || numbers.name != default_joint_label(&seg.name)
            {
                joints.push(numbers);
            }
        }
        Ok(ModelNumbers {
            name: file.name.clone(),
            gravity: value(&spec.gravity, "gravity")?,
            segments,
            joints,
        })
    }

    /// The numbers of a chain from data (a population or an individual): moments about
    /// the proximal joints, centres of mass on the axes, no joint elements. The joints
    /// take the names limb's commands give such a chain: `hip` and `knee` for the
    /// paper's two segments, `joint1`, `joint2`, ... for any other count.
    pub fn from_chain(name: &str, chain: &ChainParameters) -> ModelNumbers {
        let n = chain.segments.len();
        let joint = |i: usize| match (n, i) {
            (2, 0) => "hip".to_string(),
            (2, _) => "knee".to_string(),
            _ => format!("joint{}", i + 1),
        };
        ModelNumbers {
            name: name.to_string(),
            gravity: chain.gravity,
            segments: chain
                .segments
                .iter()
                .map(|s| SegmentNumbers {
                    name: s.name.clone(),
                    length: s.length,
                    mass: s.mass,
                    com: s.com,
                    com_offset: 0.0,
                    inertia: s.inertia,
                    inertia_about: InertiaReference::ProximalJoint,
                })
                .collect(),
            joints: (0..n)
                .map(|i| JointNumbers {
                    name: joint(i),
                    segment: i,
                    torque: false,
                    damping: None,
                    stiffness: None,
                    rest: None,
                    range: None,
                })
                .collect(),
        }
    }

    /// The name of the joint at the proximal end of segment `i`: the declared one, or
    /// `<segment>_joint` ([`default_joint_label`]), the name a model file gives a joint
    /// it does not name.
    pub fn joint_name(&self, i: usize) -> String {
        match self.joints.iter().find(|j| j.segment == i) {
            Some(j) => j.name.clone(),
            None => default_joint_label(self.segments.get(i).map_or("", |s| s.name.as_str())),
        }
    }

    /// The chain as a limb model file (TOML), after `header` (each line written as a
    /// `#` comment). Numbers are SI, in the shortest digits that read back to the same
    /// double.
    pub fn to_toml(&self, header: &str) -> String {
        let mut s = String::new();
        for line in header.lines() {
            let _ = writeln!(s, "# {line}");
        }
        let _ = writeln!(s, "name = {}", toml_string(&self.name));
        let _ = writeln!(s, "gravity = {}  # m/s^2", float(self.gravity));
        for (i, seg) in self.segments.iter().enumerate() {
            let _ = writeln!(s, "\n[[segment]]");
            let _ = writeln!(s, "name = {}", toml_string(&seg.name));
            let _ = writeln!(s, "length = {}  # m", float(seg.length));
            let _ = writeln!(s, "mass = {}  # kg", float(seg.mass));
            let _ = writeln!(
                s,
                "com = {}  # m from the proximal joint, along the axis",
                float(seg.com)
            );
            if seg.com_offset != 0.0 {
                let _ = writeln!(
                    s,
                    "com_offset = {}  # m off the axis, positive forward",
                    float(seg.com_offset)
                );
            }
            match seg.inertia_about {
                InertiaReference::CentreOfMass => {
                    let _ = writeln!(
                        s,
                        "inertia_cm = {}  # kg m^2 about the centre of mass",
                        float(seg.inertia)
                    );
                }
                InertiaReference::ProximalJoint => {
                    let _ = writeln!(
                        s,
                        "inertia = {}  # kg m^2 about the proximal joint",
                        float(seg.inertia)
                    );
                }
            }
            if let Some(j) = self.joints.iter().find(|j| j.segment == i) {
                let elements =
                    j.torque || j.damping.is_some() || j.stiffness.is_some() || j.rest.is_some();
                let named = j.name != default_joint_label(&seg.name);
                if elements || named || j.range.is_some() {
                    let _ = writeln!(s, "\n[segment.joint]");
                    let _ = writeln!(s, "name = {}", toml_string(&j.name));
                    if let Some((lo, hi)) = j.range {
                        let _ = writeln!(
                            s,
                            "range = [{}, {}]  # rad, theta_j - theta_(j-1)",
                            float(lo),
                            float(hi)
                        );
                    }
                    if j.torque {
                        let _ = writeln!(s, "torque = true");
                    }
                    if let Some(c) = j.damping {
                        let _ = writeln!(s, "damping = {}  # N m s/rad", float(c));
                    }
                    if let Some(k) = j.stiffness {
                        let _ = writeln!(s, "stiffness = {}  # N m/rad", float(k));
                    }
                    if let Some(r) = j.rest {
                        let _ = writeln!(s, "rest = {}  # rad", float(r));
                    }
                }
            }
        }
        s
    }
}

/// `x` as a TOML float that reads back to the same double: Rust's shortest
/// round-trip digits (`0.372`, `11.0`, `1e-7`).
pub(crate) fn float(x: f64) -> String {
    format!("{x:?}")
}

/// A TOML basic string with `"` and `\` escaped, control characters as `\uXXXX`.
fn toml_string(text: &str) -> String {
    let mut s = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(s, "\\u{:04X}", c as u32);
            }
            c => s.push(c),
        }
    }
    s.push('"');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_read_back_to_the_same_double() {
        for x in [0.372, 11.0, 1e-7, -0.0005, 9.80665, 0.1 + 0.2] {
            assert_eq!(float(x).parse::<f64>().unwrap(), x);
        }
        assert_eq!(toml_string("a \"b\"\\"), "\"a \\\"b\\\"\\\\\"");
    }
}
