//! Code generation for a walker (`pub walker Name { .. }`): derived at compile time by
//! `model_symbolic::walker::derive_walker`, lowered to straight-line code against one
//! prelude (the parameters and the slope), and emitted as a struct with its parameter
//! struct, `Dynamics` (the swing between strikes, stance foot pinned) and
//! `StraightWalker` (the heel strike's velocity map G and its derivative), so that the
//! walker walks through `model_core::walk`'s `Walking`, as a walker derived at run time
//! does. A leg of two segments (a knee) is [`super::kneed_walker`]'s. Everything
//! generated names the runtime only through `::model_core::__private`.

use super::code::{body, prelude_with};
use super::params::describe_all;
use crate::ast::ModelDecl;
use crate::validate::ValidatedWalker;
use model_symbolic::calculus::{diff, substitute};
use model_symbolic::declaration::SLOPE_PARAMETER;
use model_symbolic::lower::Lowering;
use model_symbolic::program::{Function, Op};
use model_symbolic::walker::{derive_walker, Walker};
use model_symbolic::{Expr, Symbol};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use std::collections::HashMap;

/// The expansion of a valid walker declaration.
pub fn expand(v: &ValidatedWalker, decl: &ModelDecl) -> TokenStream {
    let ids: Vec<_> = v.params.iter().map(|(id, _)| id.clone()).collect();
    if v.segment_names.len() == 2 {
        return match super::kneed_walker::expand(v, decl) {
            Ok(tokens) => tokens,
            Err(error) => {
                super::kneed_walker::stand_in_of(&decl.attrs, &decl.vis, &decl.name, &ids, error)
            }
        };
    }
    let walker = match derive_walker(&v.spec) {
        Ok(w) => w,
        Err(e) => {
            return stand_in(decl, &ids, syn::Error::new(decl.name.span(), e.to_string()));
        }
    };
    let programs = WalkerPrograms::new(&walker);
    emit(v, decl, &programs)
}

/// The walker's functions, lowered against one prelude.
struct WalkerPrograms {
    prelude: Vec<model_symbolic::program::Op>,
    accelerations: Function,
    acceleration_jacobian: Function,
    mass_matrix: Function,
    forces: Function,
    kinetic: Function,
    potential: Function,
    velocity_map: Function,
    velocity_map_derivative: Function,
    linearisation: Function,
    constants: Function,
}

impl WalkerPrograms {
    fn new(w: &Walker) -> WalkerPrograms {
        // The pinned machine: the stance foot's full coordinates and rates at zero.
        let pin: HashMap<Symbol, Expr> = w.full_coordinates[..2]
            .iter()
            .chain(&w.full_velocities[..2])
            .map(|s| (s.clone(), Expr::zero()))
            .collect();
        let sub = |e: &Expr| substitute(e, &pin);
        let state: Vec<Symbol> = w.coordinates.iter().chain(&w.velocities).cloned().collect();
        let acc: Vec<Expr> = w.explicit_accelerations.iter().map(sub).collect();
        let jac: Vec<Expr> = acc
            .iter()
            .flat_map(|a| state.iter().map(move |s| diff(a, s)))
            .collect();
        let flat = |m: &[Vec<Expr>]| -> Vec<Expr> { m.iter().flatten().map(sub).collect() };
        let g = flat(&w.strike.velocity_map);
        // dG/dtheta_k, [k][i][j].
        let dg: Vec<Expr> = w
            .coordinates
            .iter()
            .flat_map(|q| g.iter().map(move |e| diff(e, q)))
            .collect();
        let potential = sub(&w.potential);
        let rest: HashMap<Symbol, Expr> = w
            .coordinates
            .iter()
            .map(|s| (s.clone(), Expr::zero()))
            .collect();
        let at_rest = |e: &Expr| substitute(e, &rest);
        let mass = flat(&w.mass_matrix);
        let mut linearisation: Vec<Expr> = mass.iter().map(at_rest).collect();
        for qi in &w.coordinates {
            for qj in &w.coordinates {
                linearisation.push(at_rest(&diff(&diff(&potential, qi), qj)));
            }
        }
        let [leg_length, gravity, _, total_mass] = w.spec.constants();
        let constants = vec![leg_length, gravity, total_mass];

        let definitions = HashMap::new();
        let mut lowering = Lowering::new();
        let mut function = |name: &str, outputs: &[Expr]| -> Function {
            let mut f = lowering.function(name, &definitions);
            for e in outputs {
                f.output(e);
            }
            f.finish()
        };
        let accelerations = function("accelerations", &acc);
        let acceleration_jacobian = function("acceleration_jacobian", &jac);
        let mass_matrix = function("mass_matrix", &mass);
        let forces = function("forces", &w.forces.iter().map(sub).collect::<Vec<_>>());
        let kinetic = function("kinetic_energy", &[sub(&w.kinetic)]);
        let potential = function("potential_energy", &[potential]);
        let velocity_map = function("velocity_map", &g);
        let velocity_map_derivative = function("velocity_map_derivative", &dg);
        let linearisation = function("linearisation", &linearisation);
        let constants = function("constants", &constants);
        WalkerPrograms {
            prelude: lowering.into_prelude(),
            accelerations,
            acceleration_jacobian,
            mass_matrix,
            forces,
            kinetic,
            potential,
            velocity_map,
            velocity_map_derivative,
            linearisation,
            constants,
        }
    }
}

/// The statements of a function and its outputs as one array expression.
pub(super) fn array(f: &Function) -> (TokenStream, TokenStream) {
    let (stmts, out) = body(f);
    (stmts, quote!([#(#out),*]))
}

/// What every generated walker has: the struct (parameters, slope, the prelude's
/// constants `consts`), its parameter struct with `Default` when every parameter has a
/// value, `new`, `at_slope`, `params`, `SEGMENTS` and `DIMENSIONLESS`.
pub fn header(v: &ValidatedWalker, decl: &ModelDecl, prelude_ops: &[Op]) -> TokenStream {
    let ModelDecl {
        attrs, vis, name, ..
    } = decl;
    let params_name = format_ident!("{}Params", name);
    let n_prelude = prelude_ops.len().max(1);
    let prelude = prelude_with(prelude_ops, &|param: &str| {
        if param == SLOPE_PARAMETER {
            quote!(slope)
        } else {
            let id = format_ident!("{}", param);
            quote!(p.#id)
        }
    });
    let segment_names: Vec<String> = v.segment_names.iter().map(|s| s.to_string()).collect();
    let n_segments = segment_names.len();
    let dimensionless = v.dimensionless;

    let fields = v.params.iter().map(|(id, roles)| {
        let doc = describe_all(roles, &segment_names, &[]);
        quote!(#[doc = #doc] pub #id: f64,)
    });
    let default_of = |id: &syn::Ident| {
        v.defaults
            .iter()
            .find(|(n, _)| *id == n)
            .map(|(_, x)| proc_macro2::Literal::f64_suffixed(*x))
    };
    let defaults: Option<Vec<TokenStream>> = v
        .params
        .iter()
        .map(|(id, _)| default_of(id).map(|x| quote!(#id: #x,)))
        .collect();
    let params_doc = format!(
        "Parameters of the walker [`{name}`], SI units; fields are the declaration's parameter names (the slope is the constructor's)."
    );
    let (default_impl, at_slope) = match defaults {
        Some(defaults) => (
            quote! {
                /// The values declared with the parameters.
                impl ::core::default::Default for #params_name {
                    fn default() -> Self {
                        Self { #(#defaults)* }
                    }
                }
            },
            quote! {
                /// The walker with the declared parameter values on a slope of `slope` rad.
                pub fn at_slope(slope: f64) -> Self {
                    Self::new(slope, ::core::default::Default::default())
                }
            },
        ),
        None => (TokenStream::new(), TokenStream::new()),
    };

    quote! {
        #(#attrs)*
        #[derive(Clone, Debug)]
        #vis struct #name {
            params: #params_name,
            slope: f64,
            consts: [f64; #n_prelude],
        }

        #[doc = #params_doc]
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[allow(non_snake_case)]
        #vis struct #params_name {
            #(#fields)*
        }

        #default_impl

        impl #name {
            /// The leg's segment names, from the hip down.
            pub const SEGMENTS: [&'static str; #n_segments] = [#(#segment_names),*];
            /// True when times are in units of sqrt(L/g) and lengths of L.
            pub const DIMENSIONLESS: bool = #dimensionless;

            /// The walker on a slope of `slope` rad (downhill in the direction of
            /// walking) with the given parameters (SI units, not checked).
            pub fn new(slope: f64, params: #params_name) -> Self {
                let mut c = [0.0f64; #n_prelude];
                let p = &params;
                let _ = (p, slope);
                #prelude
                Self { params, slope, consts: c }
            }

            #at_slope

            /// The parameters.
            pub fn params(&self) -> &#params_name {
                &self.params
            }
        }
    }
}

fn emit(v: &ValidatedWalker, decl: &ModelDecl, p: &WalkerPrograms) -> TokenStream {
    let name = &decl.name;
    let rt = quote!(::model_core::__private);
    let name_str = name.to_string();
    let dimensionless = v.dimensionless;
    let header = header(v, decl, &p.prelude);

    let (acc_stmts, acc_out) = array(&p.accelerations);
    let (jac_stmts, jac_out) = array(&p.acceleration_jacobian);
    let (m_stmts, m_out) = array(&p.mass_matrix);
    let (f_stmts, f_out) = array(&p.forces);
    let (k_stmts, k_out) = array(&p.kinetic);
    let (v_stmts, v_out) = array(&p.potential);
    let (g_stmts, g_out) = array(&p.velocity_map);
    let (dg_stmts, dg_out) = array(&p.velocity_map_derivative);
    let (_, lin_out) = array(&p.linearisation);
    let (_, const_out) = array(&p.constants);
    let setup = quote! {
        let c = &self.consts;
        let _ = c;
    };

    quote! {
        #header

        impl #name {
            /// (leg length (m), g (m/s^2), total mass (kg)).
            fn constants(&self) -> [f64; 3] {
                #setup
                #const_out
            }

            /// theta'' (rad/s^2) at (q, w), the stance foot pinned.
            #[inline]
            pub fn accelerations_fixed(&self, q: &[f64; 2], w: &[f64; 2]) -> [f64; 2] {
                #setup
                #acc_stmts
                #acc_out
            }
        }

        impl #rt::Dynamics for #name {
            fn dof(&self) -> usize { 2 }

            #[inline]
            fn accelerations(&self, q: &[f64], w: &[f64], acc: &mut [f64]) {
                let q: &[f64; 2] = q.try_into().expect("q has 2 entries");
                let w: &[f64; 2] = w.try_into().expect("w has 2 entries");
                acc[..2].copy_from_slice(&self.accelerations_fixed(q, w));
            }

            /// Row-major 4 x 4 Jacobian of (w, q'') in (q, w).
            fn state_jacobian(&self, q: &[f64], w: &[f64], jac: &mut [f64]) {
                let _ = (q, w);
                #setup
                #jac_stmts
                let rows: [f64; 8] = #jac_out;
                let jac = &mut jac[..16];
                jac.fill(0.0);
                jac[2] = 1.0;
                jac[7] = 1.0;
                jac[8..16].copy_from_slice(&rows);
            }

            fn mass_matrix(&self, q: &[f64], mass: &mut [f64]) {
                let _ = q;
                #setup
                #m_stmts
                let entries: [f64; 4] = #m_out;
                mass[..4].copy_from_slice(&entries);
            }

            fn forces(&self, q: &[f64], w: &[f64], forces: &mut [f64]) {
                let _ = (q, w);
                #setup
                #f_stmts
                let entries: [f64; 2] = #f_out;
                forces[..2].copy_from_slice(&entries);
            }

            fn kinetic_energy(&self, q: &[f64], w: &[f64]) -> f64 {
                let _ = (q, w);
                #setup
                #k_stmts
                let [k]: [f64; 1] = #k_out;
                k
            }

            /// V on the slope, zero at the stance foot's height (J).
            fn potential_energy(&self, q: &[f64]) -> f64 {
                let _ = q;
                #setup
                #v_stmts
                let [v]: [f64; 1] = #v_out;
                v
            }

            fn segment_lengths(&self, lengths: &mut [f64]) {
                let [leg, _, _] = self.constants();
                lengths[0] = leg;
                lengths[1] = leg;
            }

            /// M and d^2V/dq^2 at q = 0 (both legs along the slope normal).
            fn linearisation(&self) -> #rt::Linearisation {
                #setup
                let entries: [f64; 8] = #lin_out;
                #rt::Linearisation {
                    dof: 2,
                    mass: entries[..4].to_vec(),
                    stiffness: entries[4..].to_vec(),
                }
            }

            fn gravity(&self) -> f64 {
                self.constants()[1]
            }
        }

        impl #rt::StraightWalker for #name {
            fn name(&self) -> &str { #name_str }

            fn slope(&self) -> f64 { self.slope }

            fn leg_length(&self) -> f64 { self.constants()[0] }

            fn total_mass(&self) -> f64 { self.constants()[2] }

            fn dimensionless(&self) -> bool { #dimensionless }

            fn velocity_map(&self, q: &[f64]) -> [[f64; 2]; 2] {
                let _ = q;
                #setup
                #g_stmts
                let g: [f64; 4] = #g_out;
                [[g[0], g[1]], [g[2], g[3]]]
            }

            fn velocity_map_derivative(&self, q: &[f64]) -> [[[f64; 2]; 2]; 2] {
                let _ = q;
                #setup
                #dg_stmts
                let d: [f64; 8] = #dg_out;
                [
                    [[d[0], d[1]], [d[2], d[3]]],
                    [[d[4], d[5]], [d[6], d[7]]],
                ]
            }
        }
    }
}

/// The error and a stand-in of the walker's types, so that code naming the walker
/// reports nothing more (see [`crate::fallback`]).
pub fn stand_in(decl: &ModelDecl, params: &[syn::Ident], error: syn::Error) -> TokenStream {
    stand_in_of(&decl.attrs, &decl.vis, &decl.name, params, error)
}

/// The error, then what every walker's stand-in has: the struct, the parameter struct
/// with the declared parameter names, and the inherent items of [`header`] (`new`,
/// `at_slope`, `params`, `SEGMENTS` with `n_segments` entries, `DIMENSIONLESS`).
pub fn stand_in_header(
    attrs: &[syn::Attribute],
    vis: &syn::Visibility,
    name: &syn::Ident,
    params: &[syn::Ident],
    n_segments: usize,
    error: syn::Error,
) -> TokenStream {
    let errors = error.to_compile_error();
    let params_name = format_ident!("{}Params", name);
    let stub = quote!({ ::core::unreachable!("the declaration of this walker has errors") });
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
            pub const SEGMENTS: [&'static str; #n_segments] = [""; #n_segments];
            pub const DIMENSIONLESS: bool = false;
            pub fn new(_: f64, _: #params_name) -> Self #stub
            pub fn at_slope(_: f64) -> Self #stub
            pub fn params(&self) -> &#params_name #stub
        }
    }
}

/// The stand-in of a walker from its header and parameter names.
pub fn stand_in_of(
    attrs: &[syn::Attribute],
    vis: &syn::Visibility,
    name: &syn::Ident,
    params: &[syn::Ident],
    error: syn::Error,
) -> TokenStream {
    let rt = quote!(::model_core::__private);
    let stub = quote!({ ::core::unreachable!("the declaration of this walker has errors") });
    let header = stand_in_header(attrs, vis, name, params, 1, error);
    quote! {
        #header

        impl #name {
            pub fn accelerations_fixed(&self, _: &[f64; 2], _: &[f64; 2]) -> [f64; 2] #stub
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

        impl #rt::StraightWalker for #name {
            fn name(&self) -> &str #stub
            fn slope(&self) -> f64 #stub
            fn leg_length(&self) -> f64 #stub
            fn total_mass(&self) -> f64 #stub
            fn dimensionless(&self) -> bool #stub
            fn velocity_map(&self, _: &[f64]) -> [[f64; 2]; 2] #stub
            fn velocity_map_derivative(&self, _: &[f64]) -> [[[f64; 2]; 2]; 2] #stub
        }
    }
}
