//! Differentiation, substitution and numerical evaluation of expressions.

use crate::algebra::expr::{Expr, Node, Symbol};
use crate::algebra::num::Num;
use std::collections::HashMap;
use std::ops::Mul;

/// d e / d x, canonical. Memoised over shared subtrees within one call.
pub fn diff(e: &Expr, x: &Symbol) -> Expr {
    let mut memo = HashMap::new();
    diff_memo(e, x, &mut memo)
}

fn diff_memo(e: &Expr, x: &Symbol, memo: &mut HashMap<Expr, Expr>) -> Expr {
    if !e.contains(x) {
        return Expr::zero();
    }
    if let Some(d) = memo.get(e) {
        return d.clone();
    }
    let d = match e.node() {
        Node::Num(_) => Expr::zero(),
        Node::Sym(s) => {
            if s == x {
                Expr::one()
            } else {
                Expr::zero()
            }
        }
        Node::Add(_, ts) => Expr::add_all(ts.iter().map(|(t, c)| diff_memo(t, x, memo).scale(*c))),
        Node::Mul(c, fs) => {
            // Product rule: sum over factors of (d base^k) * (the other factors).
            let mut parts = Vec::new();
            for (i, (base, k)) in fs.iter().enumerate() {
                let db = diff_memo(base, x, memo);
                if db.is_zero() {
                    continue;
                }
                let others = fs
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, (b, kk))| b.powi(*kk));
                let factor = Expr::mul_all(
                    others
                        .chain([base.powi(k - 1), db])
                        .chain(std::iter::once(Expr::num(Num::int(*k as i64).mul(*c)))),
                );
                parts.push(factor);
            }
            Expr::add_all(parts)
        }
        Node::Sin(a) => &a.cos() * &diff_memo(a, x, memo),
        Node::Cos(a) => (&a.sin() * &diff_memo(a, x, memo)).neg(),
    };
    memo.insert(e.clone(), d.clone());
    d
}

/// Replaces symbols by expressions, rebuilding the canonical form.
pub fn substitute(e: &Expr, map: &HashMap<Symbol, Expr>) -> Expr {
    let mut memo = HashMap::new();
    subs_memo(e, map, &mut memo)
}

fn subs_memo(e: &Expr, map: &HashMap<Symbol, Expr>, memo: &mut HashMap<Expr, Expr>) -> Expr {
    if !e.any_symbol(&mut |s| map.contains_key(s)) {
        return e.clone();
    }
    if let Some(r) = memo.get(e) {
        return r.clone();
    }
    let r = match e.node() {
        Node::Num(_) => e.clone(),
        Node::Sym(s) => map.get(s).cloned().unwrap_or_else(|| e.clone()),
        Node::Add(c, ts) => Expr::add_all(
            std::iter::once(Expr::num(*c))
                .chain(ts.iter().map(|(t, k)| subs_memo(t, map, memo).scale(*k))),
        ),
        Node::Mul(c, fs) => Expr::mul_all(
            std::iter::once(Expr::num(*c))
                .chain(fs.iter().map(|(b, k)| subs_memo(b, map, memo).powi(*k))),
        ),
        Node::Sin(a) => subs_memo(a, map, memo).sin(),
        Node::Cos(a) => subs_memo(a, map, memo).cos(),
    };
    memo.insert(e.clone(), r.clone());
    r
}

/// Numerical value with each symbol's value from `value` (which returns None for an
/// unbound symbol, reported as the error).
pub fn evaluate(e: &Expr, value: &dyn Fn(&Symbol) -> Option<f64>) -> Result<f64, Symbol> {
    Ok(match e.node() {
        Node::Num(n) => n.to_f64(),
        Node::Sym(s) => value(s).ok_or_else(|| s.clone())?,
        Node::Add(c, ts) => {
            let mut acc = c.to_f64();
            for (t, k) in ts {
                acc += k.to_f64() * evaluate(t, value)?;
            }
            acc
        }
        Node::Mul(c, fs) => {
            let mut acc = c.to_f64();
            for (b, k) in fs {
                acc *= evaluate(b, value)?.powi(*k);
            }
            acc
        }
        Node::Sin(a) => evaluate(a, value)?.sin(),
        Node::Cos(a) => evaluate(a, value)?.cos(),
    })
}

/// The coefficients of a polynomial of degree <= 2 in `vars` without cross terms:
/// e = c0 + sum_j c_j v_j^2 (+ linear terms, returned separately). Used to split the
/// explicit accelerations into the paper's a_i0 + sum_j a_ij w_j^2 form.
pub struct QuadraticSplit {
    /// e with all `vars` set to zero.
    pub constant: Expr,
    /// Coefficient of v_j (should be zero for mechanics without damping).
    pub linear: Vec<Expr>,
    /// Coefficient of v_j^2.
    pub square: Vec<Expr>,
    /// Coefficient of v_i v_j, i < j (should be zero for planar chains).
    pub cross: Vec<(usize, usize, Expr)>,
}

/// Splits e into constant, linear, square and cross parts in `vars` (exact when e is a
/// polynomial of degree <= 2 in them, which the caller can check with `degree_ok`).
pub fn split_quadratic(e: &Expr, vars: &[Symbol]) -> QuadraticSplit {
    let zero: HashMap<Symbol, Expr> = vars.iter().map(|v| (v.clone(), Expr::zero())).collect();
    let constant = substitute(e, &zero);
    let first: Vec<Expr> = vars.iter().map(|v| diff(e, v)).collect();
    let linear = first.iter().map(|d| substitute(d, &zero)).collect();
    let square = vars
        .iter()
        .zip(&first)
        .map(|(v, d)| substitute(&diff(d, v), &zero).scale(Num::rat(1, 2)))
        .collect();
    let mut cross = Vec::new();
    for (i, d) in first.iter().enumerate() {
        for (j, v) in vars.iter().enumerate().skip(i + 1) {
            let c = substitute(&diff(d, v), &zero);
            if !c.is_zero() {
                cross.push((i, j, c));
            }
        }
    }
    QuadraticSplit {
        constant,
        linear,
        square,
        cross,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algebra::expr::SymbolKind;

    #[test]
    fn derivatives_of_products_and_trig() {
        let x = Symbol::new("theta1", SymbolKind::Coordinate, 0);
        let a = Expr::sym(Symbol::param("a"));
        let xe = Expr::sym(x.clone());
        // d/dx (a x^2 sin x) = 2 a x sin x + a x^2 cos x
        let e = Expr::mul_all([a.clone(), xe.powi(2), xe.sin()]);
        let expected = Expr::add_all([
            Expr::mul_all([Expr::int(2), a.clone(), xe.clone(), xe.sin()]),
            Expr::mul_all([a.clone(), xe.powi(2), xe.cos()]),
        ]);
        assert_eq!(diff(&e, &x), expected);
        // d/dx 1/(a + x) = -1/(a + x)^2
        let inv = (&a + &xe).powi(-1);
        assert_eq!(diff(&inv, &x), (&a + &xe).powi(-2).neg());
    }

    #[test]
    fn evaluation_matches_closed_form() {
        let x = Symbol::new("theta1", SymbolKind::Coordinate, 0);
        let xe = Expr::sym(x.clone());
        let e = &xe.sin().powi(2) + &xe.cos().powi(2);
        let v = evaluate(&e, &|_| Some(0.7)).unwrap();
        assert!((v - 1.0).abs() < 1e-15);
    }
}
