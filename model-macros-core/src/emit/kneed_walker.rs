//! Code generation for a walker with knees (a leg of two segments, thigh and shank):
//! derived at compile time by `model_symbolic::kneed::derive_kneed_walker`, the eight
//! functions of `model_symbolic::kneed_functions` lowered against one prelude (the
//! parameters and the slope) and emitted as straight-line code implementing
//! `KneedEquations`, the interface the run-time kneed walker implements with register
//! machines, so that both walk through the same stride map (`model_core::walk::kneed`),
//! which also gives the generated type `Walking`.

use super::code::body;
use super::walker::header;
use crate::ast::ModelDecl;
use crate::validate::ValidatedWalker;
use model_symbolic::kneed::derive_kneed_walker;
use model_symbolic::kneed_functions::{lower_all, KneedFunction};
use model_symbolic::lower::Lowering;
use model_symbolic::Expr;
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use std::collections::HashMap;

/// The expansion of a valid kneed walker declaration, or the derivation's refusal
/// (at the walker's name).
pub fn expand(v: &ValidatedWalker, decl: &ModelDecl) -> syn::Result<TokenStream> {
    let walker = derive_kneed_walker(&v.spec)
        .map_err(|e| syn::Error::new(decl.name.span(), e.to_string()))?;
    let identity = |e: &Expr| e.clone();
    let mut lowering = Lowering::new();
    let functions = lower_all(&walker, &identity, &mut lowering);
    let definitions = HashMap::new();
    // The slope is the constructor's argument, kept in the struct.
    let [leg_length, gravity, _, total_mass] = v.spec.constants();
    let mut constants = lowering.function("constants", &definitions);
    for e in [leg_length, gravity, total_mass] {
        constants.output(&e);
    }
    let constants = constants.finish();
    let prelude = lowering.into_prelude();

    let name = &decl.name;
    let name_str = name.to_string();
    let rt = quote!(::model_core::__private);
    let dimensionless = v.dimensionless;
    let header = header(v, decl, &prelude);
    let (_, const_out) = body(&constants);
    let methods = functions.iter().map(|(f, function)| {
        let (stmts, out) = body(function);
        let (method, rates, len) = signature(*f);
        let n = Literal::usize_unsuffixed(f.dof());
        let unused = if f.takes_rates() {
            quote!(let _ = (q, w);)
        } else {
            quote!(let _ = q;)
        };
        quote! {
            // Never inlined: the stride calls these through `dyn KneedEquations`, and
            // inlined into the trait's provided methods their long bodies made
            // model-core's opt-level-1 build 110 s instead of 38 s.
            #[inline(never)]
            fn #method(&self, q: &[f64; #n] #rates) -> [f64; #len] {
                #unused
                let c = &self.consts;
                let _ = c;
                #stmts
                [#(#out),*]
            }
        }
    });
    Ok(quote! {
        #header

        impl #rt::KneedEquations for #name {
            fn walker_name(&self) -> &str { #name_str }

            fn constants(&self) -> #rt::KneedConstants {
                let c = &self.consts;
                let _ = c;
                let [leg_length, gravity, total_mass]: [f64; 3] = [#(#const_out),*];
                #rt::KneedConstants {
                    leg_length,
                    gravity,
                    slope: self.slope,
                    total_mass,
                    dimensionless: #dimensionless,
                }
            }

            #(#methods)*
        }

        #rt::impl_kneed_walking!(#name);
    })
}

/// The method name of `f`, its rate argument (if it takes the rates) and its output
/// length.
fn signature(f: KneedFunction) -> (syn::Ident, TokenStream, Literal) {
    let n = Literal::usize_unsuffixed(f.dof());
    let rates = if f.takes_rates() {
        quote!(, w: &[f64; #n])
    } else {
        TokenStream::new()
    };
    (
        format_ident!("{}", f.name()),
        rates,
        Literal::usize_unsuffixed(f.outputs()),
    )
}

/// The error and a stand-in of a kneed walker's types, so that code naming the walker
/// reports nothing more (see [`crate::fallback`]).
pub fn stand_in_of(
    attrs: &[syn::Attribute],
    vis: &syn::Visibility,
    name: &syn::Ident,
    params: &[syn::Ident],
    error: syn::Error,
) -> TokenStream {
    let rt = quote!(::model_core::__private);
    let stub = quote!({ ::core::unreachable!("the declaration of this walker has errors") });
    let stubs = KneedFunction::ALL.iter().map(|f| {
        let (method, rates, len) = signature(*f);
        let n = Literal::usize_unsuffixed(f.dof());
        quote!(#[allow(unused_variables)] fn #method(&self, q: &[f64; #n] #rates) -> [f64; #len] #stub)
    });
    let header = super::walker::stand_in_header(attrs, vis, name, params, 2, error);
    quote! {
        #header

        impl #rt::KneedEquations for #name {
            fn walker_name(&self) -> &str #stub
            fn constants(&self) -> #rt::KneedConstants #stub
            #(#stubs)*
        }

        #rt::impl_kneed_walking!(#name);
    }
}
