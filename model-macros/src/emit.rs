//! Code generation: Rust tokens for a validated model, from the straight-line
//! programs of `model-symbolic`.

use crate::validate::{Role, Validated};
use model_symbolic::codegen::{build_program, MAX_EXPLICIT_DOF};
use model_symbolic::equations::printed_equations;
use model_symbolic::lower::{Function, Input, ModelProgram, Op, Value};
use model_symbolic::Mechanics;
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

fn lit(x: f64) -> Literal {
    Literal::f64_suffixed(if x.is_finite() { x } else { f64::NAN })
}

fn value_ref(v: &Value) -> TokenStream {
    match v {
        Value::Pre(i) => quote!(c[#i]),
        Value::Local(i) => {
            let id = format_ident!("v{}", *i);
            quote!(#id)
        }
    }
}

/// The right-hand side of one operation; the prelude reads parameters, bodies read
/// the state.
fn op_rhs(op: &Op) -> TokenStream {
    let bin = |a: &Value, b: &Value, f: fn(TokenStream, TokenStream) -> TokenStream| {
        f(value_ref(a), value_ref(b))
    };
    match op {
        Op::Const(x) => {
            let l = lit(*x);
            quote!(#l)
        }
        Op::Param(name) => {
            let id = format_ident!("{}", name);
            quote!(p.#id)
        }
        Op::Input(Input::Coordinate(k)) => quote!(q[#k]),
        Op::Input(Input::Velocity(k)) => quote!(w[#k]),
        Op::Input(other) => unreachable!("generated functions take no {other:?}"),
        Op::Add(a, b) => bin(a, b, |a, b| quote!(#a + #b)),
        Op::Sub(a, b) => bin(a, b, |a, b| quote!(#a - #b)),
        Op::Mul(a, b) => bin(a, b, |a, b| quote!(#a * #b)),
        Op::Div(a, b) => bin(a, b, |a, b| quote!(#a / #b)),
        Op::Neg(a) => {
            let a = value_ref(a);
            quote!(-#a)
        }
        Op::Sin(a) => {
            let a = value_ref(a);
            quote!(#a.sin())
        }
        Op::Cos(a) => {
            let a = value_ref(a);
            quote!(#a.cos())
        }
    }
}

/// The statements of a function body and the expressions of its outputs.
///
/// A sine and a cosine of the same argument are computed by one `sin_cos` call, at the
/// first of the two.
fn body(f: &Function) -> (TokenStream, Vec<TokenStream>) {
    let mut stmts = TokenStream::new();
    let partner = |i: usize, want_cos: bool, arg: &Value| {
        f.body
            .iter()
            .enumerate()
            .skip(i + 1)
            .find_map(|(j, op)| match op {
                Op::Cos(a) if want_cos && a == arg => Some(j),
                Op::Sin(a) if !want_cos && a == arg => Some(j),
                _ => None,
            })
    };
    let mut fused: Vec<usize> = Vec::new();
    for (i, op) in f.body.iter().enumerate() {
        if fused.contains(&i) {
            continue;
        }
        let id = format_ident!("v{}", i);
        let pair = match op {
            Op::Sin(a) => partner(i, true, a).map(|j| (a, id.clone(), format_ident!("v{}", j), j)),
            Op::Cos(a) => partner(i, false, a).map(|j| (a, format_ident!("v{}", j), id.clone(), j)),
            _ => None,
        };
        if let Some((arg, sin_id, cos_id, j)) = pair {
            let a = value_ref(arg);
            stmts.extend(quote!(let (#sin_id, #cos_id): (f64, f64) = #a.sin_cos();));
            fused.push(j);
            continue;
        }
        let rhs = op_rhs(op);
        stmts.extend(quote!(let #id: f64 = #rhs;));
    }
    (stmts, f.outputs.iter().map(value_ref).collect())
}

/// The prelude: parameter-only values into the model's constant array `c`.
fn prelude(program: &ModelProgram) -> TokenStream {
    let mut stmts = TokenStream::new();
    for (i, op) in program.prelude.iter().enumerate() {
        let rhs = op_rhs(op);
        stmts.extend(quote!(c[#i] = #rhs;));
    }
    stmts
}

/// The whole expansion.
pub fn expand(
    v: &Validated,
    decl_attrs: &[syn::Attribute],
    vis: &syn::Visibility,
    name: &syn::Ident,
) -> TokenStream {
    let mech: Mechanics = model_symbolic::derive(&v.spec);
    let program = build_program(&mech);
    let n = mech.dof;
    let n_prelude = program.prelude.len().max(1);
    let params_name = format_ident!("{}Params", name);
    let get = |fname: &str| {
        program
            .get(fname)
            .unwrap_or_else(|| panic!("program has no function {fname}"))
    };

    // Parameter struct.
    let seg_names: Vec<String> = v.segment_names.iter().map(|s| s.to_string()).collect();
    let describe = |role: &Role| -> String {
        match role {
            Role::Gravity => "gravitational acceleration g (m/s^2)".to_string(),
            Role::Length(i) => format!("length of segment `{}` (m)", seg_names[*i]),
            Role::Mass(i) => format!("mass of segment `{}` (kg)", seg_names[*i]),
            Role::Com(i) => format!(
                "distance of the centre of mass of segment `{}` from its proximal joint (m)",
                seg_names[*i]
            ),
            Role::InertiaJoint(i) => format!(
                "moment of inertia of segment `{}` about its proximal joint (kg m^2)",
                seg_names[*i]
            ),
            Role::InertiaCm(i) => format!(
                "moment of inertia of segment `{}` about its centre of mass (kg m^2)",
                seg_names[*i]
            ),
        }
    };
    let param_fields = v.params.iter().map(|(id, roles)| {
        let doc = roles.iter().map(describe).collect::<Vec<_>>().join("; ");
        quote!(#[doc = #doc] pub #id: f64,)
    });

    // from_chain: each parameter from the quantity it stands for, checking consistency.
    let role_value = |role: &Role| -> TokenStream {
        match role {
            Role::Gravity => quote!(chain.gravity),
            Role::Length(i) => quote!(chain.segments[#i].length),
            Role::Mass(i) => quote!(chain.segments[#i].mass),
            Role::Com(i) => quote!(chain.segments[#i].com),
            Role::InertiaJoint(i) => quote!(chain.segments[#i].inertia),
            Role::InertiaCm(i) => {
                quote!((chain.segments[#i].inertia - chain.segments[#i].mass * chain.segments[#i].com * chain.segments[#i].com))
            }
        }
    };
    let from_chain_fields = v.params.iter().map(|(id, roles)| {
        let name_str = id.to_string();
        let first = role_value(&roles[0]);
        let checks = roles[1..].iter().map(|r| {
            let other = role_value(r);
            quote! {
                let other = #other;
                if (other - value).abs() > 1e-12 * value.abs().max(other.abs()) {
                    return Err(::model_core::__private::ParameterError::Conflict { symbol: #name_str, first: value, second: other });
                }
            }
        });
        quote!(#id: { let value = #first; #(#checks)* value },)
    });

    // Dynamics bodies.
    let (mf_stmts, mf_out) = body(get("mass_forces"));
    let mass_entries: Vec<TokenStream> = mf_out[..n * n].to_vec();
    let force_entries: Vec<TokenStream> = mf_out[n * n..].to_vec();
    let mass_rows: Vec<TokenStream> = (0..n)
        .map(|i| {
            let row = &mass_entries[i * n..(i + 1) * n];
            quote!([#(#row),*])
        })
        .collect();
    let idx: Vec<usize> = (0..n).collect();

    let accelerations = if n <= MAX_EXPLICIT_DOF {
        let (stmts, out) = body(get("accelerations"));
        quote! {
            #[inline]
            pub fn accelerations_fixed(&self, q: &[f64; #n], w: &[f64; #n]) -> [f64; #n] {
                let c = &self.consts;
                let _ = c;
                #stmts
                [#(#out),*]
            }
        }
    } else {
        quote! {
            #[inline]
            pub fn accelerations_fixed(&self, q: &[f64; #n], w: &[f64; #n]) -> [f64; #n] {
                let c = &self.consts;
                let _ = c;
                #mf_stmts
                let m: [[f64; #n]; #n] = [#(#mass_rows),*];
                let f: [f64; #n] = [#(#force_entries),*];
                ::model_core::__private::Cholesky::factor(&m).solve(&f)
            }
        }
    };

    let jacobian = if n <= MAX_EXPLICIT_DOF {
        let (stmts, out) = body(get("jacobian"));
        let sets = (0..n).flat_map(|i| {
            let out = &out;
            (0..2 * n).map(move |k| {
                let e = &out[i * 2 * n + k];
                let at = (n + i) * 2 * n + k;
                quote!(jac[#at] = #e;)
            })
        });
        quote! {
            let c = &self.consts;
            let _ = c;
            #stmts
            #(#sets)*
        }
    } else {
        let (stmts, out) = body(get("jacobian_parts"));
        let m_rows: Vec<TokenStream> = (0..n)
            .map(|i| {
                let row = &out[i * n..(i + 1) * n];
                quote!([#(#row),*])
            })
            .collect();
        let f = &out[n * n..n * n + n];
        let base_dq = n * n + n;
        let base_dw = base_dq + n * n;
        let base_dm = base_dw + n * n;
        let mut cols = TokenStream::new();
        for k in 0..n {
            // d a / d theta_k = M^-1 (df/dtheta_k - dM/dtheta_k a)
            let rhs = (0..n).map(|i| {
                let dfi = &out[base_dq + i * n + k];
                let terms = (0..n).map(|j| {
                    let dm = &out[base_dm + k * n * n + i * n + j];
                    quote!(- #dm * a[#j])
                });
                quote!(#dfi #(#terms)*)
            });
            let rhs_w = (0..n).map(|i| {
                let e = &out[base_dw + i * n + k];
                quote!(#e)
            });
            let col_q = format_ident!("col_q{}", k);
            let col_w = format_ident!("col_w{}", k);
            let kw = n + k;
            cols.extend(quote! {
                let #col_q = chol.solve(&[#(#rhs),*]);
                let #col_w = chol.solve(&[#(#rhs_w),*]);
                #( jac[(#n + #idx) * 2 * #n + #k] = #col_q[#idx]; )*
                #( jac[(#n + #idx) * 2 * #n + #kw] = #col_w[#idx]; )*
            });
        }
        quote! {
            let c = &self.consts;
            let _ = c;
            #stmts
            let m: [[f64; #n]; #n] = [#(#m_rows),*];
            let chol = ::model_core::__private::Cholesky::factor(&m);
            let a = chol.solve(&[#(#f),*]);
            #cols
        }
    };

    let (ke_stmts, ke_out) = body(get("kinetic_energy"));
    let ke = &ke_out[0];
    let (pe_stmts, pe_out) = body(get("potential_energy"));
    let pe = &pe_out[0];
    let (_, lin_out) = body(get("linearisation"));
    let lin_mass = &lin_out[..n * n];
    let lin_stiff = &lin_out[n * n..];
    let (_, len_out) = body(get("lengths"));
    let (_, g_out) = body(get("gravity"));
    let g_val = &g_out[0];
    let prelude_stmts = prelude(&program);

    // Equations, embedded as text.
    let eqs = printed_equations(&mech);
    let eq_items = eqs.iter().map(|e| {
        let (nm, grp, txt, ltx, lname) = (&e.name, e.group, &e.text, &e.latex, &e.latex_name);
        quote!(::model_core::__private::Equation { name: #nm, group: #grp, text: #txt, latex: #ltx, latex_name: #lname })
    });
    let mut symbols: Vec<(String, String)> = Vec::new();
    for (i, s) in seg_names.iter().enumerate() {
        symbols.push((format!("theta{}", i + 1), format!("absolute angle of segment `{s}` from the downward vertical, positive forward (rad)")));
        symbols.push((
            format!("omega{}", i + 1),
            format!("angular velocity of segment `{s}` (rad/s)"),
        ));
    }
    for (id, roles) in &v.params {
        symbols.push((
            id.to_string(),
            roles.iter().map(describe).collect::<Vec<_>>().join("; "),
        ));
    }
    if n == 2 {
        symbols.push((
            "Delta0".into(),
            "det M(q), the paper's Delta0 (kg^2 m^4)".into(),
        ));
    }
    let sym_items = symbols.iter().map(|(a, b)| quote!((#a, #b)));
    let model_name = name.to_string();
    let seg_name_strs = seg_names.iter();
    let n_eqs = eqs.len();
    let n_syms = symbols.len();
    let doc_params = format!(
        "Parameters of [`{name}`], SI units; fields are the declaration's parameter names."
    );

    quote! {
        #(#decl_attrs)*
        #[derive(Clone, Debug)]
        #vis struct #name {
            params: #params_name,
            consts: [f64; #n_prelude],
        }

        #[doc = #doc_params]
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #[allow(non_snake_case)]
        #vis struct #params_name {
            #(#param_fields)*
        }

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

            /// Fills the parameters from chain data (SI), checking the number of segments,
            /// physical ranges, and that a parameter used for several quantities gets one value.
            pub fn from_chain(chain: &::model_core::__private::ChainParameters) -> ::core::result::Result<Self, ::model_core::__private::ParameterError> {
                ::model_core::__private::check_chain(chain, #n)?;
                Ok(Self::new(#params_name { #(#from_chain_fields)* }))
            }

            /// The derived equations (canonical text and LaTeX).
            #[allow(non_snake_case)]
            pub fn equations() -> &'static ::model_core::__private::EquationSet {
                static EQUATIONS: [::model_core::__private::Equation; #n_eqs] = [#(#eq_items),*];
                static SYMBOLS: [(&str, &str); #n_syms] = [#(#sym_items),*];
                static SET: ::model_core::__private::EquationSet = ::model_core::__private::EquationSet { model: #model_name, symbols: &SYMBOLS, equations: &EQUATIONS };
                &SET
            }

            #accelerations
        }

        impl ::model_core::__private::Dynamics for #name {
            fn dof(&self) -> usize { #n }

            #[inline]
            fn accelerations(&self, q: &[f64], w: &[f64], acc: &mut [f64]) {
                let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
                let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
                acc[..#n].copy_from_slice(&self.accelerations_fixed(q, w));
            }

            fn state_jacobian(&self, q: &[f64], w: &[f64], jac: &mut [f64]) {
                let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
                let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
                let _ = (q, w);
                let jac = &mut jac[..4 * #n * #n];
                jac.fill(0.0);
                #( jac[#idx * 2 * #n + #n + #idx] = 1.0; )*
                #jacobian
            }

            fn mass_matrix(&self, q: &[f64], mass: &mut [f64]) {
                let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
                let w = [0.0f64; #n];
                let _ = (q, w);
                let c = &self.consts;
                let _ = c;
                #mf_stmts
                let entries: [f64; #n * #n] = [#(#mass_entries),*];
                mass[..#n * #n].copy_from_slice(&entries);
            }

            fn forces(&self, q: &[f64], w: &[f64], forces: &mut [f64]) {
                let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
                let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
                let c = &self.consts;
                let _ = c;
                #mf_stmts
                let entries: [f64; #n] = [#(#force_entries),*];
                forces[..#n].copy_from_slice(&entries);
            }

            fn kinetic_energy(&self, q: &[f64], w: &[f64]) -> f64 {
                let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
                let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
                let _ = (q, w);
                let c = &self.consts;
                let _ = c;
                #ke_stmts
                #ke
            }

            fn potential_energy(&self, q: &[f64]) -> f64 {
                let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
                let _ = q;
                let c = &self.consts;
                let _ = c;
                #pe_stmts
                #pe
            }

            fn segment_lengths(&self, lengths: &mut [f64]) {
                let c = &self.consts;
                let _ = c;
                lengths[..#n].copy_from_slice(&[#(#len_out),*]);
            }

            fn linearisation(&self) -> ::model_core::__private::Linearisation {
                let c = &self.consts;
                let _ = c;
                ::model_core::__private::Linearisation {
                    dof: #n,
                    mass: vec![#(#lin_mass),*],
                    stiffness: vec![#(#lin_stiff),*],
                }
            }

            fn gravity(&self) -> f64 {
                let c = &self.consts;
                let _ = c;
                #g_val
            }
        }
    }
}
