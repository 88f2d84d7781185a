//! What a wrong declaration expands to: its errors and a stand-in of the declared types.
//!
//! Like thiserror's fallback expansion, the stand-in lets code that names the model (its
//! struct, its `<Name>Params` with the declared parameter names, its methods and its
//! `Dynamics` impl) type-check, so the user sees the declaration's errors and no cascade
//! of follow-on errors. Every body is `unreachable!()`: with the errors, the crate never
//! compiles, so none of them can run.

use crate::ast::{ModelDecl, Value};
use proc_macro2::{TokenStream, TokenTree};
use quote::{format_ident, quote};
use syn::parse::{Parse, ParseStream};
use syn::{Attribute, Ident, Token, Visibility};

/// The shape of the declared model, as far as it could be read.
pub struct StandIn {
    /// The declaration's attributes (doc comments), kept on the struct.
    pub attrs: Vec<Attribute>,
    /// The model's visibility.
    pub vis: Visibility,
    /// The model's name.
    pub name: Ident,
    /// Segment names, proximal first (their number is the stand-in's DOF).
    pub segments: Vec<Ident>,
    /// Parameter names in first-use order, without repeats: the fields of `<Name>Params`.
    pub params: Vec<Ident>,
    /// A walker (`pub walker Name { .. }`), whose stand-in has a walker's shape.
    pub walker: bool,
}

impl StandIn {
    /// The stand-in of a declaration that parsed but did not validate.
    pub fn of_declaration(decl: &ModelDecl) -> Self {
        let values = decl
            .gravity
            .iter()
            .map(|(_, v)| v)
            .chain(decl.items.iter().map(|(_, v)| v))
            .chain(
                decl.segments
                    .iter()
                    .flat_map(|s| s.fields.iter().map(|f| &f.value)),
            );
        let mut params: Vec<Ident> = Vec::new();
        for v in values {
            if let Value::Symbol(id) | Value::SymbolWithDefault(id, _, _) = v {
                if !params.contains(id) {
                    params.push(id.clone());
                }
            }
        }
        StandIn {
            attrs: decl.attrs.clone(),
            vis: decl.vis.clone(),
            name: decl.name.clone(),
            segments: decl.segments.iter().map(|s| s.name.clone()).collect(),
            params,
            walker: decl.walker.is_some(),
        }
    }
}

/// Reads the header (`#[doc] pub Name`) of a declaration whose body does not parse, and
/// from the body's tokens whatever looks like `segment NAME` and `key: name`.
impl Parse for StandIn {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let vis: Visibility = input.parse()?;
        let _struct: Option<Token![struct]> = input.parse()?;
        let mut name: Ident = input.parse()?;
        let walker = name == "walker" && input.peek(Ident);
        if walker {
            name = input.parse()?;
        }
        let rest: TokenStream = input.parse()?;
        let mut stand_in = StandIn {
            attrs,
            vis,
            name,
            segments: Vec::new(),
            params: Vec::new(),
            walker,
        };
        stand_in.scan(rest);
        Ok(stand_in)
    }
}

impl StandIn {
    fn scan(&mut self, tokens: TokenStream) {
        let tokens: Vec<TokenTree> = tokens.into_iter().collect();
        for (i, t) in tokens.iter().enumerate() {
            match (t, tokens.get(i + 1), tokens.get(i + 2)) {
                (TokenTree::Group(g), _, _) => self.scan(g.stream()),
                (TokenTree::Ident(kw), Some(TokenTree::Ident(seg)), _) if kw == "segment" => {
                    self.segments.push(seg.clone());
                }
                (TokenTree::Ident(_), Some(TokenTree::Punct(p)), Some(TokenTree::Ident(value)))
                    if p.as_char() == ':' && !self.params.contains(value) =>
                {
                    self.params.push(value.clone());
                }
                _ => {}
            }
        }
    }
}

/// The errors, then the stand-in.
pub fn expand(stand_in: &StandIn, errors: syn::Error) -> TokenStream {
    if stand_in.walker {
        let stand_in_of = if stand_in.segments.len() == 2 {
            crate::emit::kneed_walker::stand_in_of
        } else {
            crate::emit::walker::stand_in_of
        };
        return stand_in_of(
            &stand_in.attrs,
            &stand_in.vis,
            &stand_in.name,
            &stand_in.params,
            errors,
        );
    }
    let errors = errors.to_compile_error();
    let StandIn {
        attrs,
        vis,
        name,
        segments,
        params,
        ..
    } = stand_in;
    let params_name = format_ident!("{}Params", name);
    let n = segments.len();
    let segment_names = segments.iter().map(|s| s.to_string());
    let rt = quote!(::model_core::__private);
    let stub = quote!({ ::core::unreachable!("the declaration of this model has errors") });
    quote! {
        #errors

        #(#attrs)*
        #[derive(Clone, Debug)]
        #vis struct #name {
            _declaration_has_errors: (),
        }

        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #[allow(non_snake_case)]
        #vis struct #params_name {
            #(pub #params: f64,)*
        }

        impl #name {
            pub const DOF: usize = #n;
            pub const SEGMENTS: [&'static str; #n] = [#(#segment_names),*];
            pub fn new(_: #params_name) -> Self #stub
            pub fn params(&self) -> &#params_name #stub
            pub fn from_chain(_: &#rt::ChainParameters) -> ::core::result::Result<Self, #rt::ParameterError> #stub
            pub fn from_chain_and_joints(_: &#rt::ChainParameters, _: &[#rt::JointParameters]) -> ::core::result::Result<Self, #rt::ParameterError> #stub
            pub fn equations() -> &'static #rt::EquationSet #stub
            pub fn accelerations_fixed(&self, _: &[f64; #n], _: &[f64; #n]) -> [f64; #n] #stub
            pub fn driven_accelerations_fixed(&self, _: &[f64; #n], _: &[f64; #n], _: &[f64]) -> [f64; #n] #stub
        }

        impl #rt::Dynamics for #name {
            fn dof(&self) -> usize #stub
            fn accelerations(&self, _: &[f64], _: &[f64], _: &mut [f64]) #stub
            fn state_jacobian(&self, _: &[f64], _: &[f64], _: &mut [f64]) #stub
            fn mass_matrix(&self, _: &[f64], _: &mut [f64]) #stub
            fn forces(&self, _: &[f64], _: &[f64], _: &mut [f64]) #stub
            fn kinetic_energy(&self, _: &[f64], _: &[f64]) -> f64 #stub
            fn potential_energy(&self, _: &[f64]) -> f64 #stub
            fn segment_lengths(&self, _: &mut [f64]) #stub
            fn linearisation(&self) -> #rt::Linearisation #stub
            fn gravity(&self) -> f64 #stub
        }

        impl #rt::Driven for #name {
            fn inputs(&self) -> usize #stub
            fn input_joint(&self, _: usize) -> usize #stub
            fn joint_name(&self, _: usize) -> ::core::option::Option<&str> #stub
            fn driven_accelerations(&self, _: &[f64], _: &[f64], _: &[f64], _: &mut [f64]) #stub
            fn driven_jacobians(&self, _: &[f64], _: &[f64], _: &[f64], _: &mut [f64], _: &mut [f64]) #stub
            fn joint_torques(&self, _: &[f64], _: &[f64], _: &[f64], _: &mut [f64]) #stub
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stand_in_of(src: &str) -> StandIn {
        syn::parse_str(src).expect("a header")
    }

    #[test]
    fn the_stand_in_of_an_unparsable_body_keeps_its_segments_and_parameters() {
        let s = stand_in_of(
            "/// Doc.\npub Leg { gravity: g; segment thigh { length: l1, mass: 2.0 } joint knee { stiffness: k, damping: g } }",
        );
        assert_eq!(s.name, "Leg");
        assert_eq!(s.attrs.len(), 1);
        assert_eq!(s.segments, ["thigh"]);
        assert_eq!(s.params, ["g", "l1", "k"]);
    }

    #[test]
    fn the_stand_in_of_a_parsed_declaration_lists_each_parameter_once() {
        let decl: ModelDecl = syn::parse_str(
            "pub Leg { gravity: g; segment a { length: l, mass: m, com: c, inertia: i } segment b { length: l, mass: 1.0, com: c2, inertia_cm: i } }",
        )
        .unwrap();
        let s = StandIn::of_declaration(&decl);
        assert_eq!(s.segments, ["a", "b"]);
        assert_eq!(s.params, ["g", "l", "m", "c", "i", "c2"]);
    }

    #[test]
    fn the_stand_in_names_the_runtime_only_through_private() {
        let out = expand(
            &stand_in_of("pub Leg { segment thigh { length: l1 } }"),
            syn::Error::new(proc_macro2::Span::call_site(), "boom"),
        );
        let file: syn::File = syn::parse2(out.clone()).expect("items");
        assert_eq!(file.items.len(), 6, "the error, two structs, three impls");
        let text = out.to_string().replace(' ', "");
        assert_eq!(
            text.matches("::model_core::").count(),
            text.matches("::model_core::__private::").count()
        );
        assert!(text.contains("publ1:f64"), "{text}");
    }
}
