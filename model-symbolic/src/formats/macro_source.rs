//! A chain as the `limb_model!` declaration that derives the same equations, for a user
//! moving a model file to compiled code: the segments with their parameters, the joints
//! with their elements, and the values as a literal of the generated `<Name>Params`.
//!
//! Parameters are written by their symbols (a literal where the chain has a number), so
//! that the macro's parser and validator read back the same [`ChainSpec`] and derive
//! the same equations.

use crate::algebra::expr::Expr;
use crate::formats::pinned::parameter_unit;
use crate::mechanics::{ChainSpec, InertiaReference, JointSpec};
use std::fmt::Write as _;

/// A Rust type name for a model name: its words capitalised and joined
/// (`leg with foot` -> `LegWithFoot`, `paper-leg` -> `PaperLeg`); `Model` before a
/// leading digit or for a name without letters or digits.
pub fn type_name(model: &str) -> String {
    let mut out = String::new();
    for word in model.split(|c: char| !c.is_ascii_alphanumeric()) {
        let mut chars = word.chars();
        if let Some(first) = chars.next() {
            out.push(first.to_ascii_uppercase());
            out.extend(chars);
        }
    }
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert_str(0, "Model");
    }
    out
}

/// `LegWithFoot` -> `LEG_WITH_FOOT`: the name of the constant holding the values.
fn constant_name(type_name: &str) -> String {
    let mut out = String::new();
    for (i, c) in type_name.chars().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            out.push('_');
        }
        out.push(c.to_ascii_uppercase());
    }
    out
}

/// A declared quantity: its parameter symbol, or its number as a Rust float literal.
fn value_text(e: &Expr) -> String {
    match (e.as_sym(), e.as_num()) {
        (Some(s), _) => s.name.to_string(),
        (None, Some(n)) => float_literal(n.to_f64()),
        // A chain read from a declaration or a model file has only symbols and numbers.
        (None, None) => crate::algebra::print::text(e),
    }
}

/// `x` as a Rust float literal that reads back to the same f64 (`11.0`, `1e-7`).
fn float_literal(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'E']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// The elements of a joint, as inside `joint NAME { .. }`.
fn joint_elements(j: &JointSpec) -> String {
    let mut parts = Vec::new();
    if j.torque {
        parts.push("torque".to_string());
    }
    for (key, e) in [
        ("damping", &j.damping),
        ("stiffness", &j.stiffness),
        ("rest", &j.rest),
    ] {
        if let Some(e) = e {
            parts.push(format!("{key}: {}", value_text(e)));
        }
    }
    parts.join(", ")
}

/// The tokens inside `limb_model! { .. }`: a doc line, then
/// `pub TypeName { gravity: ..; segment NAME { .. } .. }`, indented by four spaces.
pub fn macro_body(spec: &ChainSpec, type_name: &str, doc: &str) -> String {
    let mut s = String::new();
    for line in doc.lines() {
        let _ = writeln!(s, "    /// {line}");
    }
    let _ = writeln!(s, "    pub {type_name} {{");
    let _ = writeln!(s, "        gravity: {};", value_text(&spec.gravity));
    for (i, seg) in spec.segments.iter().enumerate() {
        let inertia_key = match seg.inertia_reference {
            InertiaReference::ProximalJoint => "inertia",
            InertiaReference::CentreOfMass => "inertia_cm",
        };
        let offset = if seg.com_offset.is_zero() {
            String::new()
        } else {
            format!(", com_offset: {}", value_text(&seg.com_offset))
        };
        let fields = format!(
            "length: {}, mass: {}, com: {}{offset}, {inertia_key}: {}",
            value_text(&seg.length),
            value_text(&seg.mass),
            value_text(&seg.com),
            value_text(&seg.inertia)
        );
        match spec.joints.iter().find(|j| j.segment == i) {
            None => {
                let _ = writeln!(s, "        segment {} {{ {fields} }}", seg.name);
            }
            Some(j) => {
                let _ = writeln!(
                    s,
                    "        segment {} {{\n            {fields},\n            joint {} {{ {} }}\n        }}",
                    seg.name,
                    j.name,
                    joint_elements(j)
                );
            }
        }
    }
    s.push_str("    }\n");
    s
}

/// A Rust source file: the `limb_model!` declaration of `spec` as `type_name`, and the
/// `values` (SI, every parameter symbol) as a constant `<TYPE_NAME>_PARAMS` of the
/// generated `<TypeName>Params`, each value commented with its unit. `origin` (the
/// model file) and `model` (its name) go into the comments.
pub fn rust_source(
    spec: &ChainSpec,
    type_name: &str,
    values: &[(String, f64)],
    model: &str,
    origin: &str,
) -> String {
    let constant = format!("{}_PARAMS", constant_name(type_name));
    let mut s = format!(
        "// {origin} (\"{model}\") as a `limb_model!` declaration: the same equations,\n\
         // derived at compile time. Values in SI units.\n\
         use model_core::limb_model;\n\nlimb_model! {{\n"
    );
    s.push_str(&macro_body(spec, type_name, model));
    s.push_str("}\n\n");
    let _ = writeln!(
        s,
        "/// The values of {origin}: `{type_name}::new({constant})`.\npub const {constant}: {type_name}Params = {type_name}Params {{"
    );
    for (name, value) in values {
        let unit = parameter_unit(spec, name);
        let comment = if unit.is_empty() {
            String::new()
        } else {
            format!(" // {unit}")
        };
        let _ = writeln!(s, "    {name}: {},{comment}", float_literal(*value));
    }
    s.push_str("};\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Expr, JointSpec, Symbol};

    #[test]
    fn names_become_rust_names() {
        assert_eq!(type_name("leg with foot"), "LegWithFoot");
        assert_eq!(type_name("paper-leg"), "PaperLeg");
        assert_eq!(type_name("3 link arm"), "Model3LinkArm");
        assert_eq!(type_name("--"), "Model");
        assert_eq!(constant_name("LegWithFoot"), "LEG_WITH_FOOT");
    }

    #[test]
    fn literals_read_back_exactly() {
        for x in [11.0, 0.51, 1e-7, 0.1 + 0.2, 125e3, -0.25] {
            let lit = float_literal(x);
            assert!(lit.contains(['.', 'e']), "{lit}");
            assert_eq!(lit.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{lit}");
        }
    }

    #[test]
    fn a_chain_with_a_knee_damper_is_declared_with_its_joint() {
        let mut spec = ChainSpec::generic(2);
        spec.joints.push(JointSpec {
            name: "knee".into(),
            segment: 1,
            torque: true,
            damping: Some(Expr::sym(Symbol::param("c_knee"))),
            stiffness: None,
            rest: None,
        });
        spec.segments[0].inertia_reference = InertiaReference::CentreOfMass;
        let body = macro_body(&spec, "KneeDamped", "a leg");
        assert_eq!(
            body,
            "    /// a leg\n    pub KneeDamped {\n        gravity: g;\n        segment segment1 { length: L1, mass: m1, com: C1, inertia_cm: I1 }\n        segment segment2 {\n            length: L2, mass: m2, com: C2, inertia: I2,\n            joint knee { torque, damping: c_knee }\n        }\n    }\n"
        );
        let src = rust_source(
            &spec,
            "KneeDamped",
            &[("g".into(), 9.81), ("m1".into(), 11.0)],
            "a leg",
            "leg.toml",
        );
        assert!(src.contains("pub const KNEE_DAMPED_PARAMS: KneeDampedParams = KneeDampedParams {\n    g: 9.81, // m/s^2\n    m1: 11.0, // kg\n};"), "{src}");
    }
}
