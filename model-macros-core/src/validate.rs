//! Meaning checks of a declaration, producing the model specification for
//! `model-symbolic`. The rules and their messages are `model_symbolic::declaration`'s,
//! shared with the model file: this module converts the syn tree into that
//! span-generic declaration (each name and value with its span) and every error back
//! into a `syn::Error` at the offending token, all of them combined in the order of the
//! checks.

use crate::ast::{ModelDecl, Value};
use model_symbolic::declaration::{self, Declaration, Diagnostic, Notation, WalkerDeclaration};
use model_symbolic::walker::WalkerSpec;
use model_symbolic::ChainSpec;
use proc_macro2::Span;
use syn::Ident;

pub use model_symbolic::declaration::{Role, JOINT_ELEMENTS, SEGMENT_KEYS};

/// A validated model.
pub struct Validated {
    pub spec: ChainSpec,
    /// Parameter names in first-use order, each with its roles.
    pub params: Vec<(Ident, Vec<Role>)>,
    pub segment_names: Vec<Ident>,
    /// The declared joints' names, proximal first (the order of `spec.joints`).
    pub joint_names: Vec<Ident>,
}

/// Checks the declaration and builds the specification (see
/// `model_symbolic::declaration::validate` for the rules). Every error is collected, in
/// the order of the checks, and reported together.
pub fn validate(decl: &ModelDecl) -> syn::Result<Validated> {
    let defaults = defaults_in_chain(decl);
    match declaration::validate(&declaration_of(decl)) {
        Ok(_) if !defaults.is_empty() => Err(combined(defaults)),
        Err(more) if !defaults.is_empty() => Err(combined(defaults.into_iter().chain(more))),
        Ok(v) => Ok(Validated {
            spec: v.spec,
            params: v
                .params
                .iter()
                .map(|(name, roles)| (parameter_ident(decl, &name.text), roles.clone()))
                .collect(),
            segment_names: decl.segments.iter().map(|s| s.name.clone()).collect(),
            // The joints with elements (a named free hinge is not in `spec.joints`).
            joint_names: decl
                .segments
                .iter()
                .filter_map(|s| s.joints.first().map(|j| j.name.clone()))
                .filter(|j| v.joint_names.iter().any(|n| *j == n.text))
                .collect(),
        }),
        Err(diagnostics) => Err(combined(diagnostics)),
    }
}

/// Every diagnostic as one `syn::Error`, in order.
fn combined(diagnostics: impl IntoIterator<Item = Diagnostic<Span>>) -> syn::Error {
    let mut errors = diagnostics
        .into_iter()
        .map(|d| syn::Error::new(d.at, d.message));
    let mut all = errors.next().expect("a failed validation has an error");
    for e in errors {
        all.combine(e);
    }
    all
}

/// Defaults (`m1 = 5.0`) are a walker's: a chain's parameters are given at run time
/// through `from_chain`.
fn defaults_in_chain(decl: &ModelDecl) -> Vec<Diagnostic<Span>> {
    all_values(decl)
        .filter_map(|v| match v {
            Value::SymbolWithDefault(id, _, span) => Some(Diagnostic {
                at: *span,
                message: format!("a default value for `{id}` is allowed only in a walker (`pub walker NAME {{ .. }}`); a chain's parameters come from `from_chain`: write `{id}`"),
            }),
            _ => None,
        })
        .collect()
}

/// Every value of the declaration, in order: gravity, the walker's items, then each
/// segment's fields and its joints' elements.
fn all_values(decl: &ModelDecl) -> impl Iterator<Item = &Value> {
    let gravity = decl.gravity.iter().map(|(_, v)| v);
    let items = decl.items.iter().map(|(_, v)| v);
    let fields = decl.segments.iter().flat_map(|s| {
        s.fields.iter().map(|f| &f.value).chain(
            s.joints
                .iter()
                .flat_map(|j| j.elements.iter().filter_map(|e| e.value.as_ref())),
        )
    });
    gravity.chain(items).chain(fields)
}

/// A validated walker.
pub struct ValidatedWalker {
    /// The walker, its slope the parameter `gamma`.
    pub spec: WalkerSpec,
    /// Parameter names in first-use order, each with its roles.
    pub params: Vec<(Ident, Vec<Role>)>,
    /// The declared defaults (SI) by parameter name.
    pub defaults: Vec<(String, f64)>,
    /// The leg's segment names, from the hip down.
    pub segment_names: Vec<Ident>,
    /// True when times are in units of sqrt(L/g) and lengths of L.
    pub dimensionless: bool,
}

/// Checks a walker declaration (`pub walker Name { .. }`) and builds its
/// specification (see `model_symbolic::declaration::validate_walker`).
pub fn validate_walker(decl: &ModelDecl) -> syn::Result<ValidatedWalker> {
    match declaration::validate_walker(&walker_declaration_of(decl)) {
        Ok(v) => Ok(ValidatedWalker {
            spec: v.spec,
            params: v
                .params
                .iter()
                .map(|(name, roles)| (parameter_ident(decl, &name.text), roles.clone()))
                .collect(),
            defaults: v.values,
            segment_names: decl.segments.iter().map(|s| s.name.clone()).collect(),
            dimensionless: v.dimensionless,
        }),
        Err(diagnostics) => Err(combined(diagnostics)),
    }
}

/// The span-generic walker declaration of the syn tree.
pub fn walker_declaration_of(decl: &ModelDecl) -> WalkerDeclaration<Span> {
    let chain = declaration_of(decl);
    WalkerDeclaration {
        notation: Notation::Macro,
        name: chain.name,
        keyword: decl.walker.as_ref().map_or(decl.name.span(), |k| k.span()),
        gravity: chain.gravity,
        fields: decl
            .items
            .iter()
            .map(|(key, v)| declaration::Field {
                key: declaration::Name::new(key.to_string(), key.span()),
                value: value_of(v),
            })
            .collect(),
        dimensionless: decl.flags.iter().map(|f| f.span()).collect(),
        segments: chain.segments,
    }
}

/// A value of the syn tree as the shared declaration's: a default becomes a named
/// number (range-checked, its value reported).
fn value_of(v: &Value) -> declaration::Value<Span> {
    match v {
        Value::Symbol(id) => {
            declaration::Value::Parameter(declaration::Name::new(id.to_string(), id.span()))
        }
        Value::SymbolWithDefault(id, x, span) => declaration::Value::NamedNumber {
            name: id.to_string(),
            value: *x,
            at: *span,
        },
        Value::Literal(x, span) => declaration::Value::Number(*x, *span),
    }
}

/// The span-generic declaration of the syn tree: every name and value with its span.
pub fn declaration_of(decl: &ModelDecl) -> Declaration<Span> {
    let name = |id: &Ident| declaration::Name::new(id.to_string(), id.span());
    let value = value_of;
    Declaration {
        notation: Notation::Macro,
        name: name(&decl.name),
        gravity: decl
            .gravity
            .iter()
            .map(|(keyword, v)| declaration::Gravity {
                keyword: keyword.span(),
                value: value(v),
            })
            .collect(),
        segments: decl
            .segments
            .iter()
            .map(|seg| declaration::Segment {
                name: name(&seg.name),
                fields: seg
                    .fields
                    .iter()
                    .map(|f| declaration::Field {
                        key: name(&f.key),
                        value: value(&f.value),
                    })
                    .collect(),
                joints: seg
                    .joints
                    .iter()
                    .map(|j| declaration::Joint {
                        keyword: j.keyword.span(),
                        name: name(&j.name),
                        elements: j
                            .elements
                            .iter()
                            .map(|e| declaration::Element {
                                key: name(&e.key),
                                value: e.value.as_ref().map(value),
                            })
                            .collect(),
                        // The macro declares no ranges (a model file does).
                        range: Vec::new(),
                    })
                    .collect(),
            })
            .collect(),
        step_point: None,
    }
}

/// The identifier of parameter `name` as first written in the declaration, so that the
/// generated field keeps the user's token (and its span).
fn parameter_ident(decl: &ModelDecl, name: &str) -> Ident {
    all_values(decl)
        .find_map(|v| match v {
            Value::Symbol(id) | Value::SymbolWithDefault(id, _, _) if *id == name => {
                Some(id.clone())
            }
            _ => None,
        })
        .expect("every parameter is a symbol of the declaration")
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_symbolic::InertiaReference;

    /// The messages of every error of a declaration, in order.
    fn errors(src: &str) -> Vec<String> {
        let decl: ModelDecl = syn::parse_str(src).expect("the declaration parses");
        match validate(&decl) {
            Ok(_) => Vec::new(),
            Err(e) => e.into_iter().map(|e| e.to_string()).collect(),
        }
    }

    fn leg(thigh: &str) -> String {
        format!("pub Leg {{ gravity: g; segment thigh {{ {thigh} }} }}")
    }

    /// `com_offset` is a parameter like the others, recorded after `com`; left out it is
    /// zero; a walker refuses it.
    #[test]
    fn a_centre_of_mass_offset_is_declared_after_com() {
        let decl: ModelDecl = syn::parse_str(
            "pub Leg { gravity: g; segment thigh { length: l, mass: m, com: c, com_offset: d, inertia_cm: i } segment shank { length: l, mass: 2.0, com: 0.1, inertia: j } }",
        )
        .unwrap();
        let v = validate(&decl).expect("valid");
        let names: Vec<String> = v.params.iter().map(|(p, _)| p.to_string()).collect();
        assert_eq!(names, ["g", "l", "m", "c", "d", "i", "j"]);
        assert_eq!(v.params[4].1, [Role::ComOffset(0)]);
        assert_eq!(
            v.spec.segments[0].com_offset,
            model_symbolic::Expr::sym(model_symbolic::Symbol::param("d"))
        );
        assert!(v.spec.segments[1].com_offset.is_zero());
        assert_eq!(
            errors(&leg("length: l, mass: m, com: c, com_offset: 1e400, inertia: i")).len(),
            1
        );
    }

    #[test]
    fn a_correct_declaration_has_no_errors_and_its_parameters_in_first_use_order() {
        let decl: ModelDecl = syn::parse_str(
            "pub Leg { gravity: g; segment thigh { length: l, mass: m, com: c, inertia: i } segment shank { length: l, mass: 2.0, com: 0.1, inertia_cm: j } }",
        )
        .unwrap();
        let v = validate(&decl).expect("valid");
        let names: Vec<String> = v.params.iter().map(|(p, _)| p.to_string()).collect();
        assert_eq!(names, ["g", "l", "m", "c", "i", "j"]);
        let (_, l_roles) = &v.params[1];
        assert_eq!(l_roles, &[Role::Length(0), Role::Length(1)]);
        assert_eq!(v.params[5].1, [Role::InertiaCm(1)]);
        assert_eq!(
            v.spec.segments[1].inertia_reference,
            InertiaReference::CentreOfMass
        );
    }

    #[test]
    fn missing_items_are_named() {
        assert_eq!(
            errors("pub Leg { segment s { length: l, mass: m, com: c, inertia: i } }"),
            ["model `Leg` has no gravity: add `gravity: g;` (a parameter) or `gravity: 9.81;` (m/s^2)"]
        );
        assert_eq!(
            errors("pub Leg { gravity: g; }"),
            ["model `Leg` has no segments: add at least one `segment NAME { length: .., mass: .., com: .., inertia: .. }`"]
        );
        assert_eq!(
            errors(&leg("length: l, com: c, inertia: i")),
            ["segment `thigh` is missing `mass`"]
        );
        assert_eq!(
            errors(&leg("length: l, mass: m, com: c")),
            ["segment `thigh` is missing `inertia` (about the proximal joint) or `inertia_cm` (about the centre of mass)"]
        );
    }

    #[test]
    fn repeated_and_unknown_keys_are_refused() {
        assert_eq!(
            errors(&leg("length: l, length: l, mass: m, com: c, inertia: i")),
            ["`length` is given twice in segment `thigh`"]
        );
        assert_eq!(
            errors(&leg("length: l, mass: m, com: c, inertia: i, inertia_cm: j")),
            ["`inertia_cm` conflicts with `inertia`: give the moment of inertia once, about the proximal joint (`inertia`) or about the centre of mass (`inertia_cm`) in segment `thigh`"]
        );
        assert_eq!(
            errors(&leg("length: l, mass: m, com: c, inertia: i, stiffness: k")),
            ["unknown key `stiffness` in segment `thigh`; allowed keys: length, mass, com, com_offset (m off the axis, positive forward; optional), inertia (about the proximal joint) or inertia_cm (about the centre of mass)"]
        );
        assert_eq!(
            errors("pub Leg { gravity: g; gravity: 9.81; segment s { length: l, mass: m, com: c, inertia: i } }"),
            ["`gravity` is given more than once"]
        );
        let twice = errors(
            "pub Leg { gravity: g; segment s { length: l, mass: m, com: c, inertia: i } segment s { length: l, mass: m, com: c, inertia: i } }",
        );
        assert_eq!(
            twice,
            [
                "segment name `s` is used twice; segment names must be unique",
                "first used here"
            ]
        );
    }

    #[test]
    fn literals_outside_their_physical_range_are_refused() {
        assert_eq!(
            errors(&leg("length: -0.4, mass: m, com: c, inertia: i")),
            ["the length (m) of segment `thigh` must be positive, got -0.4"]
        );
        assert_eq!(
            errors(&leg("length: l, mass: 0, com: c, inertia: i")),
            ["the mass (kg) of segment `thigh` must be positive, got 0"]
        );
        assert_eq!(
            errors(&leg("length: l, mass: m, com: c, inertia: 0")),
            ["the moment of inertia (kg m^2) of segment `thigh` must be positive, got 0"]
        );
        assert_eq!(
            errors(&leg("length: l, mass: m, com: c, inertia_cm: 0")),
            Vec::<String>::new()
        );
        assert_eq!(
            errors(&leg("length: l, mass: m, com: c, inertia_cm: -1")),
            ["the moment of inertia (kg m^2) of segment `thigh` must be non-negative, got -1"]
        );
        assert_eq!(
            errors(&leg("length: 0.4, mass: m, com: 0.5, inertia: i")),
            ["the centre of mass of segment `thigh` lies outside the segment: `com` is measured from the proximal joint and must be between 0 and the segment's length 0.4 m, got 0.5"]
        );
        assert_eq!(
            errors(
                "pub Leg { gravity: -9.81; segment s { length: l, mass: m, com: c, inertia: i } }"
            ),
            ["gravity must be positive (m/s^2), got -9.81"]
        );
    }

    #[test]
    fn reserved_names_are_refused_and_all_errors_reported_together() {
        assert_eq!(
            errors(&leg("length: theta1, mass: m, com: c, inertia: Delta0")),
            [
                "`theta1` is reserved for the generated coordinates, velocities, momenta and Delta0; choose another parameter name",
                "`Delta0` is reserved for the generated coordinates, velocities, momenta and Delta0; choose another parameter name"
            ]
        );
        assert_eq!(
            errors(&leg("length: p, mass: m, com: c, inertia: omega")),
            Vec::<String>::new()
        );
        assert_eq!(errors(&leg("com: c")).len(), 3);
    }
}
