//! Code generation: Rust for a validated model, from the straight-line programs of
//! `model-symbolic`, in named steps: the model struct and its inherent impl (here), the
//! parameter struct and `from_chain` ([`params`]), the equations listing
//! ([`equations`]), the right-hand side and the `Dynamics` impl ([`dynamics`]), each from
//! the statements of [`code`]; a walker's whole expansion is [`walker`]'s (with a knee,
//! [`kneed_walker`]'s). Everything
//! generated names the runtime only through `::model_core::__private`.

pub mod code;
pub mod dynamics;
pub mod equations;
pub mod kneed_walker;
pub mod params;
pub mod walker;

use crate::ast::ModelDecl;
use crate::validate::Validated;
use model_symbolic::compile::build_programs;
use model_symbolic::program::ModelPrograms;
use model_symbolic::Mechanics;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use syn::{Attribute, Ident, Visibility};

/// What every step of the emission reads.
pub struct Model<'a> {
    /// The declaration's attributes (doc comments), put on the model struct.
    pub attrs: &'a [Attribute],
    pub vis: &'a Visibility,
    /// The model's name, and `<Name>Params`.
    pub name: &'a Ident,
    pub params_name: Ident,
    pub validated: &'a Validated,
    pub segment_names: Vec<String>,
    /// The declared joints' names, proximal first.
    pub joint_names: Vec<String>,
    pub mech: &'a Mechanics,
    pub programs: &'a ModelPrograms,
    /// Number of segments N.
    pub n: usize,
}

/// The whole expansion of a valid declaration.
pub fn expand(validated: &Validated, decl: &ModelDecl) -> TokenStream {
    let mech = model_symbolic::derive(&validated.spec);
    let programs = build_programs(&mech);
    let model = Model {
        attrs: &decl.attrs,
        vis: &decl.vis,
        name: &decl.name,
        params_name: format_ident!("{}Params", decl.name),
        validated,
        segment_names: validated
            .segment_names
            .iter()
            .map(|s| s.to_string())
            .collect(),
        joint_names: validated
            .joint_names
            .iter()
            .map(|s| s.to_string())
            .collect(),
        mech: &mech,
        programs: &programs,
        n: mech.dof,
    };
    let model_struct = model_struct(&model);
    let params_struct = params::params_struct(&model);
    let inherent = inherent_impl(&model);
    let dynamics = dynamics::dynamics_impl(&model);
    let driven = dynamics::driven_impl(&model);
    quote! {
        #model_struct
        #params_struct
        #inherent
        #dynamics
        #driven
    }
}

/// `struct <Name> { params, consts }`: the parameters and the prelude's values.
fn model_struct(model: &Model) -> TokenStream {
    let Model {
        attrs,
        vis,
        name,
        params_name,
        ..
    } = model;
    let n_prelude = model.programs.prelude.len().max(1);
    quote! {
        #(#attrs)*
        #[derive(Clone, Debug)]
        #vis struct #name {
            params: #params_name,
            consts: [f64; #n_prelude],
        }
    }
}

/// `impl <Name>`: DOF, SEGMENTS, `new` (which computes the prelude), `params`,
/// `from_chain`, `equations` and `accelerations_fixed`.
fn inherent_impl(model: &Model) -> TokenStream {
    let Model {
        name,
        params_name,
        n,
        ..
    } = model;
    let n_prelude = model.programs.prelude.len().max(1);
    let prelude_stmts = code::prelude(&model.programs.prelude);
    let seg_name_strs = model.segment_names.iter();
    let joint_name_strs = model.joint_names.iter();
    let n_joints = model.joint_names.len();
    let from_chain_fields = params::from_chain_fields(model);
    let equations = equations::equations_method(model);
    let accelerations = dynamics::accelerations_method(model);
    quote! {
        impl #name {
            /// Number of segments (degrees of freedom).
            pub const DOF: usize = #n;
            /// Segment names, proximal first.
            pub const SEGMENTS: [&'static str; #n] = [#(#seg_name_strs),*];

            /// A model with the given parameters (SI units).
            pub fn new(params: #params_name) -> Self {
                let mut c = [0.0f64; #n_prelude];
                let p = &params;
                let _ = p;
                #prelude_stmts
                Self { params, consts: c }
            }

            /// The parameters.
            pub fn params(&self) -> &#params_name {
                &self.params
            }

            /// The declared joints' names, proximal first.
            pub const JOINTS: [&'static str; #n_joints] = [#(#joint_name_strs),*];

            /// Fills the parameters from chain data (SI), checking the number of segments,
            /// physical ranges, and that a parameter used for several quantities gets one
            /// value; joint elements given by a parameter are zero (no damper, no spring).
            pub fn from_chain(chain: &::model_core::__private::ChainParameters) -> ::core::result::Result<Self, ::model_core::__private::ParameterError> {
                Self::from_chain_and_joints(chain, &[])
            }

            /// Fills the parameters from chain data and joint data (SI), checked as in
            /// `from_chain`, and each joint named once, declared, with damping and
            /// stiffness not negative; a joint the data leaves out has its parametric
            /// elements at zero.
            pub fn from_chain_and_joints(chain: &::model_core::__private::ChainParameters, joints: &[::model_core::__private::JointParameters]) -> ::core::result::Result<Self, ::model_core::__private::ParameterError> {
                ::model_core::__private::check_chain(chain, #n)?;
                ::model_core::__private::check_joints(joints, &Self::JOINTS)?;
                let _ = joints;
                Ok(Self::new(#params_name { #from_chain_fields }))
            }

            #equations

            #accelerations
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validate::validate;

    fn expansion(src: &str) -> TokenStream {
        let decl: ModelDecl = syn::parse_str(src).expect("parses");
        let validated = validate(&decl).expect("validates");
        expand(&validated, &decl)
    }

    fn items(out: TokenStream) -> Vec<syn::Item> {
        syn::parse2::<syn::File>(out).expect("items").items
    }

    const LEG: &str = "/// A leg.\npub Leg { gravity: g; segment thigh { length: l1, mass: m1, com: c1, inertia: i1 } segment shank { length: l2, mass: m2, com: c2, inertia: i2 } }";
    const DRIVEN: &str = "pub Leg { gravity: g; segment thigh { length: l1, mass: m1, com: c1, inertia: i1, joint hip { torque, damping: c } } segment shank { length: l2, mass: m2, com: c2, inertia: i2, joint knee { stiffness: 2.0, rest: r } } }";
    const CHAIN3: &str = "pub Chain { gravity: 9.81; segment a { length: 0.4, mass: m, com: 0.2, inertia: i } segment b { length: 0.4, mass: m, com: 0.2, inertia: i } segment c { length: 0.3, mass: 1.0, com: 0.1, inertia_cm: 0.01 } }";

    #[test]
    fn a_model_is_two_structs_and_three_impls() {
        for src in [LEG, CHAIN3, DRIVEN] {
            let items = items(expansion(src));
            assert_eq!(items.len(), 5);
            assert!(
                matches!(&items[0], syn::Item::Struct(s) if s.attrs.iter().any(|a| a.path().is_ident("doc")) || src != LEG)
            );
            assert!(
                matches!(&items[1], syn::Item::Struct(s) if s.ident.to_string().ends_with("Params"))
            );
            assert!(matches!(&items[2], syn::Item::Impl(i) if i.trait_.is_none()));
            let syn::Item::Impl(dynamics) = &items[3] else {
                panic!("the Dynamics impl")
            };
            let path = &dynamics.trait_.as_ref().expect("a trait impl").1;
            let path = quote!(#path).to_string().replace(' ', "");
            assert_eq!(path, "::model_core::__private::Dynamics");
            let methods: Vec<String> = dynamics
                .items
                .iter()
                .filter_map(|i| match i {
                    syn::ImplItem::Fn(f) => Some(f.sig.ident.to_string()),
                    _ => None,
                })
                .collect();
            assert_eq!(
                methods,
                [
                    "dof",
                    "accelerations",
                    "state_jacobian",
                    "mass_matrix",
                    "forces",
                    "kinetic_energy",
                    "potential_energy",
                    "energy",
                    "segment_lengths",
                    "linearisation",
                    "gravity"
                ]
            );
            let syn::Item::Impl(driven) = &items[4] else {
                panic!("the Driven impl")
            };
            let path = &driven.trait_.as_ref().expect("a trait impl").1;
            let path = quote!(#path).to_string().replace(' ', "");
            assert_eq!(path, "::model_core::__private::Driven");
        }
    }

    /// A model without inputs never reads `u` in its computations; one with inputs does.
    #[test]
    fn only_a_model_with_inputs_reads_them() {
        let reads_inputs = |src: &str| {
            expansion(src)
                .to_string()
                .replace(' ', "")
                .contains("u[0usize]")
        };
        assert!(!reads_inputs(LEG));
        assert!(!reads_inputs(CHAIN3));
        assert!(reads_inputs(DRIVEN));
    }

    #[test]
    fn the_parameter_struct_has_one_field_per_parameter_in_first_use_order() {
        let items = items(expansion(CHAIN3));
        let syn::Item::Struct(params) = &items[1] else {
            panic!("the parameter struct")
        };
        let fields: Vec<String> = params
            .fields
            .iter()
            .map(|f| f.ident.as_ref().unwrap().to_string())
            .collect();
        assert_eq!(fields, ["m", "i"]);
    }

    #[test]
    fn generated_code_names_the_runtime_only_through_private() {
        for src in [LEG, CHAIN3, DRIVEN] {
            let text = expansion(src).to_string().replace(' ', "");
            let all = text.matches("model_core::").count();
            let private = text.matches("::model_core::__private::").count();
            assert!(private > 0);
            assert_eq!(all, private, "a path outside model_core::__private");
        }
    }

    #[test]
    fn explicit_formulas_for_two_segments_a_cholesky_solve_for_three() {
        let leg = expansion(LEG).to_string();
        let chain = expansion(CHAIN3).to_string();
        assert!(!leg.contains("Cholesky"));
        assert!(chain.contains("Cholesky"));
        // sin and cos of theta1 - theta2 fused in the two-segment accelerations.
        assert!(leg.contains("sin_cos"));
    }
}
