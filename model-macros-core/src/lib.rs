//! The `limb_model!` macro as a normal library: the proc-macro crate `model-macros` is a
//! shim that calls [`expand`] (the split of sqlx's `sqlx-macros-core` behind
//! `sqlx-macros`), so that parsing, validation and emission have unit tests here instead
//! of being testable only through compile-fail cases.
//!
//! The declaration is parsed into a small typed tree ([`ast`]), checked ([`validate`],
//! every mistake a `syn::Error` at the offending token), derived and compiled to
//! straight-line programs by `model-symbolic`, and emitted as Rust ([`emit`]). When the
//! declaration is wrong, the errors come with a stand-in of the declared types
//! ([`fallback`]) so that code naming the model reports nothing more.
//!
//! A walker (`pub walker Name { gravity: ..; hip_mass: ..; foot_mass: ..; segment leg
//! { .. } }`) takes the same path through its own rules
//! ([`validate::validate_walker`]) and emission ([`emit::walker`], and
//! [`emit::kneed_walker`] for a leg of thigh and shank).
//!
//! Generated code names the runtime only through `::model_core::__private`.

pub mod ast;
pub mod emit;
pub mod fallback;
pub mod validate;

use proc_macro2::TokenStream;

/// Expands a `limb_model!` invocation: the model's code, or its errors with a stand-in.
pub fn expand(input: TokenStream) -> TokenStream {
    match syn::parse2::<ast::ModelDecl>(input.clone()) {
        Ok(decl) if decl.walker.is_some() => match validate::validate_walker(&decl) {
            Ok(validated) => emit::walker::expand(&validated, &decl),
            Err(errors) => fallback::expand(&fallback::StandIn::of_declaration(&decl), errors),
        },
        Ok(decl) => match validate::validate(&decl) {
            Ok(validated) => emit::expand(&validated, &decl),
            Err(errors) => fallback::expand(&fallback::StandIn::of_declaration(&decl), errors),
        },
        Err(error) => match syn::parse2::<fallback::StandIn>(input) {
            Ok(stand_in) => fallback::expand(&stand_in, error),
            Err(_) => error.to_compile_error(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::quote;

    #[test]
    fn a_valid_declaration_expands_to_items_without_errors() {
        let out = expand(quote! {
            /// A pendulum.
            pub Pendulum { gravity: 9.81; segment rod { length: l, mass: m, com: c, inertia: i } }
        });
        let file: syn::File = syn::parse2(out.clone()).expect("the expansion parses as items");
        assert!(!out.to_string().contains("compile_error"));
        let names: Vec<String> = file
            .items
            .iter()
            .filter_map(|item| match item {
                syn::Item::Struct(s) => Some(s.ident.to_string()),
                _ => None,
            })
            .collect();
        assert_eq!(names, ["Pendulum", "PendulumParams"]);
    }

    #[test]
    fn an_invalid_declaration_expands_to_its_error_and_a_stand_in() {
        let out = expand(quote! {
            pub Leg { gravity: g; segment thigh { length: l1, com: c1, inertia: i1 } }
        });
        let text = out.to_string();
        assert_eq!(text.matches("compile_error").count(), 1, "{text}");
        assert!(text.contains("segment `thigh` is missing `mass`"), "{text}");
        syn::parse2::<syn::File>(out).expect("the stand-in parses as items");
    }

    #[test]
    fn a_syntax_error_after_the_name_still_gets_a_stand_in() {
        let out = expand(quote! { pub Leg { gravity: g; joint knee { stiffness: k } } });
        let text = out.to_string();
        assert!(
            text.contains("a joint is declared inside the segment it drives"),
            "{text}"
        );
        assert!(text.contains("struct Leg"), "{text}");
        assert!(text.contains("struct LegParams"), "{text}");
    }

    #[test]
    fn a_declaration_without_a_name_is_only_an_error() {
        let out = expand(quote! { { gravity: g; } });
        let text = out.to_string();
        assert!(text.contains("compile_error"), "{text}");
        assert!(!text.contains("struct"), "{text}");
    }

    /// The last path segment of every trait implemented in an expansion.
    fn trait_names(out: proc_macro2::TokenStream) -> Vec<String> {
        let file: syn::File = syn::parse2(out).expect("items");
        file.items
            .iter()
            .filter_map(|item| match item {
                syn::Item::Impl(i) => i.trait_.as_ref().map(|(_, p, _)| {
                    let p = quote!(#p).to_string().replace(' ', "");
                    p.rsplit("::").next().unwrap().to_string()
                }),
                _ => None,
            })
            .collect()
    }

    const WALKER: &str = "/// A compass.\npub walker Compass { gravity: g = 9.81; hip_mass: m_hip = 10.0; segment leg { length: 1.0, mass: m = 5.0, com: 0.5, inertia_cm: 0.0 } }";

    #[test]
    fn a_walker_expands_to_its_struct_parameters_and_the_walker_traits() {
        let out = expand(WALKER.parse().unwrap());
        let text = out.to_string().replace(' ', "");
        assert!(!text.contains("compile_error"), "{text}");
        let traits = trait_names(out);
        assert_eq!(traits, ["Default", "Dynamics", "StraightWalker"]);
        assert!(text.contains("pubfnat_slope(slope:f64)"), "{text}");
        // The slope is the constructor's argument, not a parameter field.
        assert!(!text.contains("pubgamma"), "{text}");
        assert_eq!(
            text.matches("model_core::").count(),
            text.matches("::model_core::__private::").count()
        );
    }

    #[test]
    fn a_walker_without_every_default_has_no_default_parameters() {
        let out = expand(
            "pub walker W { gravity: g; foot_mass: 1.0; segment leg { length: 1.0, mass: 0.0, com: 0.0, inertia_cm: 0.0 } }"
                .parse()
                .unwrap(),
        );
        let text = out.to_string().replace(' ', "");
        assert!(!text.contains("compile_error"), "{text}");
        assert!(!text.contains("Default::default()"), "{text}");
    }

    #[test]
    fn an_unparsable_walker_gets_a_walker_stand_in() {
        let out = expand(quote! { pub walker W { gravity: g; segment leg { length } } });
        let text = out.to_string().replace(' ', "");
        assert!(text.contains("compile_error"), "{text}");
        assert!(text.contains("StraightWalker"), "{text}");
        assert!(text.contains("structW"), "{text}");
    }

    const KNEED: &str = "pub walker K { gravity: 9.81; hip_mass: m_hip = 0.5; segment thigh { length: 0.5, mass: 0.5, com: 0.325, inertia_cm: 0.0 } segment shank { length: 0.5, mass: 0.05, com: 0.125, inertia_cm: 0.0 } }";

    #[test]
    fn a_kneed_walker_expands_to_its_equations_and_the_walking_interface() {
        let out = expand(KNEED.parse().unwrap());
        let text = out.to_string().replace(' ', "");
        assert!(!text.contains("compile_error"), "{text}");
        let traits = trait_names(out);
        assert_eq!(traits, ["Default", "KneedEquations"]);
        assert!(text.contains("impl_kneed_walking!(K)"), "{text}");
        for f in model_symbolic::kneed_functions::KneedFunction::ALL {
            assert!(text.contains(&format!("fn{}(", f.name())), "{}", f.name());
        }
        assert_eq!(
            text.matches("model_core::").count(),
            text.matches("::model_core::__private::").count()
        );
    }

    #[test]
    fn an_unparsable_kneed_walker_gets_a_kneed_stand_in() {
        let out = expand(quote! {
            pub walker W { gravity: g; segment thigh { length } segment shank { length } }
        });
        let text = out.to_string().replace(' ', "");
        assert!(text.contains("compile_error"), "{text}");
        assert!(text.contains("KneedEquations"), "{text}");
        assert!(!text.contains("StraightWalker"), "{text}");
    }
}
