//! Straight-line programs as Rust statements: one `let` per operation (the prelude into
//! the model's constant array `c`), a sine and a cosine of one argument fused into one
//! `sin_cos` call.

use model_symbolic::program::{Function, Input, Op, Value};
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

/// A parameter as the generated code reads it: a field of the parameter struct `p`.
fn param_field(name: &str) -> TokenStream {
    let id = format_ident!("{}", name);
    quote!(p.#id)
}

/// The right-hand side of one operation; the prelude reads parameters (each as
/// `param` writes it), bodies read the state.
fn op_rhs(op: &Op, param: &dyn Fn(&str) -> TokenStream) -> TokenStream {
    let bin = |a: &Value, b: &Value, f: fn(TokenStream, TokenStream) -> TokenStream| {
        f(value_ref(a), value_ref(b))
    };
    match op {
        Op::Const(x) => {
            let l = lit(*x);
            quote!(#l)
        }
        Op::Param(name) => param(name),
        Op::Input(Input::Coordinate(k)) => quote!(q[#k]),
        Op::Input(Input::Velocity(k)) => quote!(w[#k]),
        Op::Input(Input::Control(k)) => quote!(u[#k]),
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
            quote!(::model_core::__private::trig::sin(#a))
        }
        Op::Cos(a) => {
            let a = value_ref(a);
            quote!(::model_core::__private::trig::cos(#a))
        }
    }
}

/// The statements of a function body and the expressions of its outputs.
///
/// A sine and a cosine of the same argument are computed by one `sin_cos` call, at the
/// first of the two.
pub fn body(f: &Function) -> (TokenStream, Vec<TokenStream>) {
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
            stmts.extend(quote!(let (#sin_id, #cos_id): (f64, f64) = ::model_core::__private::trig::sin_cos(#a);));
            fused.push(j);
            continue;
        }
        let rhs = op_rhs(op, &param_field);
        stmts.extend(quote!(let #id: f64 = #rhs;));
    }
    (stmts, f.outputs.iter().map(value_ref).collect())
}

/// The prelude: parameter-only values into the model's constant array `c`.
pub fn prelude(prelude: &[Op]) -> TokenStream {
    prelude_with(prelude, &param_field)
}

/// The prelude, each parameter read as `param` writes it (a walker reads its slope
/// from the constructor's argument, not from its parameter struct).
pub fn prelude_with(prelude: &[Op], param: &dyn Fn(&str) -> TokenStream) -> TokenStream {
    let mut stmts = TokenStream::new();
    for (i, op) in prelude.iter().enumerate() {
        let rhs = op_rhs(op, param);
        stmts.extend(quote!(c[#i] = #rhs;));
    }
    stmts
}
