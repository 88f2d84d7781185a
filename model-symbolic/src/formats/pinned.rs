//! The pinned form of a model's derived equations: a canonical JSON text of every
//! printed equation (its canonical text and the terms of its sum) together with the
//! parameter values, so that a user can commit it and have their CI notice any change
//! of the model, the way this project's snapshot tests pin its own derivation. A
//! changed number is a changed model: the values are part of the pin.
//!
//! [`Pinned::new`] builds it from the mechanics, [`Pinned::to_json`] writes it (fields
//! in a fixed order, parameters in first-use order, equations in derivation order),
//! [`Pinned::from_json`] reads it back with every field checked, and [`diff`] compares
//! two: per equation the terms added and removed, the parameters whose values changed,
//! and the equations and parameters added or removed.

use crate::algebra::expr::{Expr, Symbol};
use crate::mechanics::equations::printed_equations;
use crate::mechanics::{ChainSpec, Mechanics};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::fmt::Write as _;

/// The `format` field of a pinned file, naming this layout and its version.
pub const FORMAT: &str = "limb-pinned-equations/1";

/// A model's derived equations and parameter values, as pinned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pinned {
    /// Always [`FORMAT`].
    pub format: String,
    /// The model's name.
    pub model: String,
    /// Every parameter with its value (SI), in first-use order.
    pub parameters: Vec<PinnedParameter>,
    /// Every printed equation, in derivation order.
    pub equations: Vec<PinnedEquation>,
}

/// One parameter and its value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PinnedParameter {
    /// The symbol, e.g. `m2`.
    pub name: String,
    /// Its value in `unit`.
    pub value: f64,
    /// The SI unit of the value, e.g. `kg`.
    pub unit: String,
}

/// One printed equation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PinnedEquation {
    /// Left-hand side, e.g. `EL1`, `M[1][2]`.
    pub name: String,
    /// Its group, e.g. `euler_lagrange`.
    pub group: String,
    /// Canonical text of the right-hand side.
    pub text: String,
    /// The terms of the right-hand side as a sum, each with its sign.
    pub terms: Vec<String>,
}

/// Why a pinned text cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum PinnedError {
    /// Not JSON, or not this layout.
    #[error("not a pinned-equations file: {0}")]
    Json(#[from] serde_json::Error),
    /// A `format` other than [`FORMAT`].
    #[error("unknown format `{found}`: expected `{FORMAT}` (write it with `limb equations --model FILE --format json`)")]
    Format {
        /// The format found.
        found: String,
    },
    /// A name given twice.
    #[error("the {what} `{name}` is pinned twice")]
    Duplicate {
        /// `parameter` or `equation`.
        what: &'static str,
        /// The repeated name.
        name: String,
    },
}

impl Pinned {
    /// The pinned form of `mech` (named `model`) with the parameter `values` (SI), in
    /// the order given.
    pub fn new(model: &str, mech: &Mechanics, values: &[(String, f64)]) -> Pinned {
        Pinned {
            format: FORMAT.to_string(),
            model: model.to_string(),
            parameters: values
                .iter()
                .map(|(name, value)| PinnedParameter {
                    name: name.clone(),
                    value: *value,
                    unit: parameter_unit(&mech.spec, name).to_string(),
                })
                .collect(),
            equations: printed_equations(mech)
                .into_iter()
                .map(|e| PinnedEquation {
                    name: e.name,
                    group: e.group.to_string(),
                    text: e.text,
                    terms: e.terms,
                })
                .collect(),
        }
    }

    /// The canonical JSON text: pretty-printed, fields in declaration order, a final
    /// newline. Numbers are written in their shortest exact form, so reading it back
    /// gives the same values to the bit.
    pub fn to_json(&self) -> String {
        // Serialising plain strings and finite numbers cannot fail; a non-finite value
        // (which no valid model has) would be written as null and refused on reading.
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// Reads a pinned text, checking its format and that no name repeats.
    pub fn from_json(text: &str) -> Result<Pinned, PinnedError> {
        let pinned: Pinned = serde_json::from_str(text)?;
        if pinned.format != FORMAT {
            return Err(PinnedError::Format {
                found: pinned.format,
            });
        }
        let mut seen = std::collections::HashSet::new();
        for p in &pinned.parameters {
            if !seen.insert(("parameter", p.name.as_str())) {
                return Err(PinnedError::Duplicate {
                    what: "parameter",
                    name: p.name.clone(),
                });
            }
        }
        let mut seen_equations = std::collections::HashSet::new();
        for e in &pinned.equations {
            if !seen_equations.insert((e.group.as_str(), e.name.as_str())) {
                return Err(PinnedError::Duplicate {
                    what: "equation",
                    name: e.name.clone(),
                });
            }
        }
        Ok(pinned)
    }
}

/// The SI unit of parameter `name` from the quantity it fills in `spec` (the first one
/// if several); empty if it fills none.
pub(crate) fn parameter_unit(spec: &ChainSpec, name: &str) -> &'static str {
    let is = |e: &Expr| e.as_sym().is_some_and(|s: &Symbol| &*s.name == name);
    if is(&spec.gravity) {
        return "m/s^2";
    }
    for s in &spec.segments {
        if is(&s.length) || is(&s.com) || is(&s.com_offset) {
            return "m";
        }
        if is(&s.mass) {
            return "kg";
        }
        if is(&s.inertia) {
            return "kg m^2";
        }
    }
    for j in &spec.joints {
        let is_opt = |e: &Option<Expr>| e.as_ref().is_some_and(is);
        if is_opt(&j.damping) {
            return "N m s/rad";
        }
        if is_opt(&j.stiffness) {
            return "N m/rad";
        }
        if is_opt(&j.rest) {
            return "rad";
        }
    }
    ""
}

/// A parameter whose value differs.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterChange {
    /// The symbol.
    pub name: String,
    /// Pinned value.
    pub old: f64,
    /// Current value.
    pub new: f64,
    /// Its unit (the current one).
    pub unit: String,
    /// The current equations whose text names the parameter.
    pub used_in: Vec<String>,
}

/// An equation whose right-hand side differs.
#[derive(Clone, Debug, PartialEq)]
pub struct EquationChange {
    /// Left-hand side.
    pub name: String,
    /// Its group.
    pub group: String,
    /// Terms of the pinned sum that the current one lacks (with multiplicity).
    pub removed: Vec<String>,
    /// Terms of the current sum that the pinned one lacks (with multiplicity).
    pub added: Vec<String>,
    /// The pinned and the current text, when the terms alone do not show the change
    /// (the same terms, written differently).
    pub texts: Option<(String, String)>,
}

/// The differences between a pinned model and the current one.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PinnedDiff {
    /// (pinned, current) model names, when they differ.
    pub renamed: Option<(String, String)>,
    /// Parameters in both, with different values.
    pub parameters_changed: Vec<ParameterChange>,
    /// Parameters only in the current model, with their values and units.
    pub parameters_added: Vec<PinnedParameter>,
    /// Parameters only in the pinned model.
    pub parameters_removed: Vec<PinnedParameter>,
    /// Equations in both, with different right-hand sides, in the current order.
    pub equations_changed: Vec<EquationChange>,
    /// Equations only in the current model.
    pub equations_added: Vec<PinnedEquation>,
    /// Equations only in the pinned model.
    pub equations_removed: Vec<PinnedEquation>,
}

impl PinnedDiff {
    /// True when the models agree in every equation, parameter and value.
    pub fn is_empty(&self) -> bool {
        self.renamed.is_none()
            && self.parameters_changed.is_empty()
            && self.parameters_added.is_empty()
            && self.parameters_removed.is_empty()
            && self.equations_changed.is_empty()
            && self.equations_added.is_empty()
            && self.equations_removed.is_empty()
    }

    /// The diff for a reader, in the spirit of a snapshot review: the terms `removed`
    /// from the pinned sum and `added` to it, each with its sign.
    pub fn render(&self) -> String {
        let mut s = String::new();
        if let Some((old, new)) = &self.renamed {
            let _ = writeln!(s, "model renamed: `{old}` -> `{new}`");
        }
        for p in &self.parameters_changed {
            let _ = writeln!(
                s,
                "parameter {}: {} -> {} {} (appears in {})",
                p.name,
                p.old,
                p.new,
                p.unit,
                if p.used_in.is_empty() {
                    "no equation".to_string()
                } else {
                    p.used_in.join(", ")
                }
            );
        }
        for p in &self.parameters_added {
            let _ = writeln!(s, "parameter {} added: {} {}", p.name, p.value, p.unit);
        }
        for p in &self.parameters_removed {
            let _ = writeln!(
                s,
                "parameter {} removed (was {} {})",
                p.name, p.value, p.unit
            );
        }
        for e in &self.equations_changed {
            let _ = writeln!(
                s,
                "equation {} ({}) changed: {} term{} removed, {} added",
                e.name,
                e.group,
                e.removed.len(),
                if e.removed.len() == 1 { "" } else { "s" },
                e.added.len()
            );
            for t in &e.removed {
                let _ = writeln!(s, "    removed  {}", signed(t));
            }
            for t in &e.added {
                let _ = writeln!(s, "    added    {}", signed(t));
            }
            if let Some((old, new)) = &e.texts {
                let _ = writeln!(s, "    was      {old}\n    now      {new}");
            }
        }
        for e in &self.equations_added {
            let _ = writeln!(
                s,
                "equation {} ({}) added:\n    + {}",
                e.name, e.group, e.text
            );
        }
        for e in &self.equations_removed {
            let _ = writeln!(
                s,
                "equation {} ({}) removed:\n    was      {}",
                e.name, e.group, e.text
            );
        }
        s
    }

    /// One line: how many equations and parameters differ.
    pub fn summary(&self) -> String {
        let n_eq = self.equations_changed.len()
            + self.equations_added.len()
            + self.equations_removed.len();
        let n_par = self.parameters_changed.len()
            + self.parameters_added.len()
            + self.parameters_removed.len();
        format!(
            "{n_eq} equation{} and {n_par} parameter{} differ from the pinned model",
            if n_eq == 1 { "" } else { "s" },
            if n_par == 1 { "" } else { "s" }
        )
    }
}

/// A term with an explicit leading sign: `+ x` or `- x`.
fn signed(term: &str) -> String {
    match term.strip_prefix('-') {
        Some(rest) => format!("-{rest}"),
        None => format!("+{term}"),
    }
}

/// The items of `a` not matched by an equal item of `b`, each match used once (a
/// multiset difference), in the order of `a`.
fn multiset_minus(a: &[String], b: &[String]) -> Vec<String> {
    let mut left: HashMap<&str, usize> = HashMap::new();
    for t in b {
        *left.entry(t.as_str()).or_default() += 1;
    }
    a.iter()
        .filter(|t| match left.get_mut(t.as_str()) {
            Some(n) if *n > 0 => {
                *n -= 1;
                false
            }
            _ => true,
        })
        .cloned()
        .collect()
}

/// Whether `text` names the identifier `name` as a whole token.
fn names(text: &str, name: &str) -> bool {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .any(|token| token == name)
}

/// The differences from the `pinned` model to the `current` one.
pub fn diff(pinned: &Pinned, current: &Pinned) -> PinnedDiff {
    let mut d = PinnedDiff::default();
    if pinned.model != current.model {
        d.renamed = Some((pinned.model.clone(), current.model.clone()));
    }
    let old_params: HashMap<&str, &PinnedParameter> = pinned
        .parameters
        .iter()
        .map(|p| (p.name.as_str(), p))
        .collect();
    for p in &current.parameters {
        match old_params.get(p.name.as_str()) {
            // Compared to the bit: the pin is exact, and a changed number is a change.
            Some(old) if old.value.to_bits() == p.value.to_bits() => {}
            Some(old) => d.parameters_changed.push(ParameterChange {
                name: p.name.clone(),
                old: old.value,
                new: p.value,
                unit: p.unit.clone(),
                used_in: current.equations.iter().fold(Vec::new(), |mut v, e| {
                    if names(&e.text, &p.name) && !v.contains(&e.name) {
                        v.push(e.name.clone());
                    }
                    v
                }),
            }),
            None => d.parameters_added.push(p.clone()),
        }
    }
    d.parameters_removed = pinned
        .parameters
        .iter()
        .filter(|p| !current.parameters.iter().any(|c| c.name == p.name))
        .cloned()
        .collect();
    // An equation is known by its group and name (`theta1''` is both an explicit
    // acceleration and the paper's form of it).
    let key = |e: &PinnedEquation| (e.group.clone(), e.name.clone());
    let old_eqs: HashMap<(String, String), &PinnedEquation> =
        pinned.equations.iter().map(|e| (key(e), e)).collect();
    for e in &current.equations {
        match old_eqs.get(&key(e)) {
            Some(old) if old.text == e.text && old.terms == e.terms => {}
            Some(old) => {
                let removed = multiset_minus(&old.terms, &e.terms);
                let added = multiset_minus(&e.terms, &old.terms);
                let texts = (removed.is_empty() && added.is_empty())
                    .then(|| (old.text.clone(), e.text.clone()));
                d.equations_changed.push(EquationChange {
                    name: e.name.clone(),
                    group: e.group.clone(),
                    removed,
                    added,
                    texts,
                });
            }
            None => d.equations_added.push(e.clone()),
        }
    }
    d.equations_removed = pinned
        .equations
        .iter()
        .filter(|e| !current.equations.iter().any(|c| key(c) == key(e)))
        .cloned()
        .collect();
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::{derive, ChainSpec, JointSpec};
    use crate::{Expr, Symbol};

    fn values(spec: &ChainSpec, pairs: &[(&str, f64)]) -> Vec<(String, f64)> {
        let mech = derive(spec);
        mech.parameters()
            .iter()
            .map(|s| {
                let v = pairs
                    .iter()
                    .find(|(n, _)| *n == &*s.name)
                    .map_or(1.0, |(_, v)| *v);
                (s.name.to_string(), v)
            })
            .collect()
    }

    fn pin(spec: &ChainSpec, pairs: &[(&str, f64)]) -> Pinned {
        Pinned::new(&spec.name, &derive(spec), &values(spec, pairs))
    }

    #[test]
    fn the_json_reads_back_to_the_same_pin_to_the_bit() {
        let spec = ChainSpec::generic(2);
        let p = pin(&spec, &[("m1", 0.1 + 0.2), ("g", 9.80665)]);
        let back = Pinned::from_json(&p.to_json()).unwrap();
        assert_eq!(back, p);
        assert!(diff(&p, &back).is_empty());
        let m1 = back.parameters.iter().find(|q| q.name == "m1").unwrap();
        assert_eq!(m1.value.to_bits(), (0.1f64 + 0.2).to_bits());
        assert_eq!(m1.unit, "kg");
    }

    #[test]
    fn terms_add_up_to_the_text_of_an_unfactored_sum() {
        let p = pin(&ChainSpec::generic(1), &[]);
        let v = p.equations.iter().find(|e| e.name == "V").unwrap();
        // V = -g*C1*m1*cos(theta1): one term.
        assert_eq!(v.terms.len(), 1, "{v:?}");
        let k = p.equations.iter().find(|e| e.name == "E").unwrap();
        assert_eq!(k.terms.len(), 2, "{k:?}");
    }

    #[test]
    fn a_changed_value_names_the_parameter_and_its_equations() {
        let spec = ChainSpec::generic(2);
        let old = pin(&spec, &[("m2", 1.0)]);
        let new = pin(&spec, &[("m2", 1.5)]);
        let d = diff(&old, &new);
        assert_eq!(d.parameters_changed.len(), 1);
        let c = &d.parameters_changed[0];
        assert_eq!((c.name.as_str(), c.old, c.new), ("m2", 1.0, 1.5));
        assert!(c.used_in.iter().any(|e| e == "K"), "{:?}", c.used_in);
        // M[2][2] = I2 has no m2 in it.
        assert!(!c.used_in.iter().any(|e| e == "M[2][2]"), "{:?}", c.used_in);
        assert!(d.equations_changed.is_empty());
        let text = d.render();
        assert!(text.contains("parameter m2: 1 -> 1.5 kg"), "{text}");
    }

    #[test]
    fn a_damper_adds_terms_and_equations() {
        let plain = ChainSpec::generic(2);
        let mut damped = plain.clone();
        damped.joints.push(JointSpec {
            name: "knee".into(),
            segment: 1,
            torque: false,
            damping: Some(Expr::sym(Symbol::param("c_knee"))),
            stiffness: None,
            rest: None,
        });
        let d = diff(&pin(&plain, &[]), &pin(&damped, &[]));
        assert_eq!(d.parameters_added.len(), 1);
        assert_eq!(d.parameters_added[0].name, "c_knee");
        assert_eq!(d.parameters_added[0].unit, "N m s/rad");
        assert!(d.equations_added.iter().any(|e| e.name == "tau_knee"));
        // The knee damper enters f1 and f2 as new terms, and removes none of the old.
        let f2 = d.equations_changed.iter().find(|e| e.name == "f2").unwrap();
        assert!(f2.removed.is_empty(), "{f2:?}");
        assert!(f2.added.iter().any(|t| t.contains("c_knee")), "{f2:?}");
        let text = d.render();
        assert!(
            text.contains("equation f2 (forces) changed: 0 terms removed"),
            "{text}"
        );
        assert!(text.contains("    added    +c_knee*omega1"), "{text}");
    }

    #[test]
    fn a_removed_segment_removes_equations_and_parameters() {
        let d = diff(
            &pin(&ChainSpec::generic(2), &[]),
            &pin(&ChainSpec::generic(1), &[]),
        );
        assert!(d.equations_removed.iter().any(|e| e.name == "EL2"));
        assert!(d.parameters_removed.iter().any(|p| p.name == "L2"));
        assert!(d.renamed.is_some());
        assert!(!d.is_empty());
    }

    #[test]
    fn multisets_count_repeated_terms() {
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        assert_eq!(
            multiset_minus(&s(&["a", "a", "b"]), &s(&["a"])),
            s(&["a", "b"])
        );
        assert_eq!(multiset_minus(&s(&["a"]), &s(&["a", "a"])), s(&[]));
    }

    #[test]
    fn malformed_pins_are_refused_with_a_reason() {
        let p = pin(&ChainSpec::generic(1), &[]);
        let json = p.to_json();
        assert!(matches!(Pinned::from_json("{"), Err(PinnedError::Json(_))));
        let other = json.replace(FORMAT, "something-else/9");
        assert!(matches!(
            Pinned::from_json(&other),
            Err(PinnedError::Format { .. })
        ));
        let unknown = json.replacen("\"model\"", "\"extra\": 1,\n  \"model\"", 1);
        assert!(Pinned::from_json(&unknown).is_err());
        let mut twice = p.clone();
        twice.parameters.push(twice.parameters[0].clone());
        assert!(matches!(
            Pinned::from_json(&twice.to_json()),
            Err(PinnedError::Duplicate { .. })
        ));
    }
}
