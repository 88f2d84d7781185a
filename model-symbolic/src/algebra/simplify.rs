//! Trigonometric simplification of sums: the two identities the kinematics of a planar
//! chain needs, applied wherever their terms meet with equal coefficients.
//!
//! - c X cos(u)^2 + c X sin(u)^2 = c X
//! - c X cos(u) cos(v) + c X sin(u) sin(v) = c X cos(u - v)
//!
//! These turn the squared speed of a point on the chain, (sum_j a_j cos(theta_j) w_j)^2 +
//! (sum_j a_j sin(theta_j) w_j)^2, into sum_ij a_i a_j cos(theta_i - theta_j) w_i w_j.

use crate::algebra::expr::{factors_of, Expr, Node};
use crate::algebra::num::Num;
use std::collections::{BTreeMap, HashMap};
use std::ops::Add;

type Factors = BTreeMap<Expr, i32>;

fn to_factors(e: &Expr) -> Factors {
    factors_of(e).into_iter().collect()
}

fn from_factors(f: &Factors) -> Expr {
    Expr::mul_all(f.iter().map(|(b, k)| b.powi(*k)))
}

fn adjust(f: &Factors, base: &Expr, delta: i32) -> Option<Factors> {
    let mut g = f.clone();
    let entry = g.entry(base.clone()).or_insert(0);
    *entry += delta;
    if *entry < 0 && delta < 0 {
        return None;
    }
    if *entry == 0 {
        g.remove(base);
    }
    Some(g)
}

/// Applies the identities above to a sum until none applies. Non-sums are returned as is.
pub fn combine_trig(e: &Expr) -> Expr {
    let Node::Add(constant, terms) = e.node() else {
        return e.clone();
    };
    let mut pool: HashMap<Factors, Num> = HashMap::new();
    let mut extra = vec![Expr::num(*constant)];
    for (t, c) in terms {
        let f = to_factors(t);
        let entry = pool.entry(f).or_insert(Num::ZERO);
        *entry = entry.add(*c);
    }
    loop {
        let mut rewrite: Option<(Factors, Factors, Num, Expr)> = None;
        'search: for (f, c) in &pool {
            let trig: Vec<(&Expr, &Expr, i32)> = f
                .iter()
                .filter_map(|(b, k)| match b.node() {
                    Node::Cos(u) if *k > 0 => Some((b, u, *k)),
                    _ => None,
                })
                .collect();
            for &(cos_u, u, k) in &trig {
                // cos(u)^2 + sin(u)^2 = 1
                if k >= 2 {
                    let sin_u = u.sin();
                    if let Some(partner) = adjust(f, cos_u, -2).and_then(|g| adjust(&g, &sin_u, 2))
                    {
                        if pool.get(&partner) == Some(c) {
                            let result = adjust(f, cos_u, -2)
                                .map(|g| from_factors(&g))
                                .unwrap_or_else(Expr::one);
                            rewrite = Some((f.clone(), partner, *c, result));
                            break 'search;
                        }
                    }
                }
                // cos(u) cos(v) + sin(u) sin(v) = cos(u - v)
                for &(cos_v, v, _) in &trig {
                    if cos_v <= cos_u {
                        continue;
                    }
                    let (sin_u, sin_v) = (u.sin(), v.sin());
                    let partner = adjust(f, cos_u, -1)
                        .and_then(|g| adjust(&g, cos_v, -1))
                        .and_then(|g| adjust(&g, &sin_u, 1))
                        .and_then(|g| adjust(&g, &sin_v, 1));
                    if let Some(partner) = partner {
                        if pool.get(&partner) == Some(c) {
                            let rest = adjust(f, cos_u, -1)
                                .and_then(|g| adjust(&g, cos_v, -1))
                                .unwrap_or_default();
                            let result = &from_factors(&rest) * &(u - v).cos();
                            rewrite = Some((f.clone(), partner, *c, result));
                            break 'search;
                        }
                    }
                }
            }
        }
        match rewrite {
            Some((a, b, c, result)) => {
                pool.remove(&a);
                pool.remove(&b);
                extra.push(result.scale(c));
            }
            None => break,
        }
    }
    let rest = pool.iter().map(|(f, c)| from_factors(f).scale(*c));
    let combined = Expr::add_all(extra.into_iter().chain(rest));
    if &combined == e {
        combined
    } else {
        // New cos(u - v) terms may enable further rewrites.
        combine_trig(&combined)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algebra::expr::{Symbol, SymbolKind};

    #[test]
    fn pythagoras_and_difference_formula() {
        let x = Expr::sym(Symbol::new("theta1", SymbolKind::Coordinate, 0));
        let y = Expr::sym(Symbol::new("theta2", SymbolKind::Coordinate, 1));
        let a = Expr::sym(Symbol::param("a"));
        let vx = &(&a * &x.cos()) + &y.cos();
        let vy = &(&a * &x.sin()) + &y.sin();
        let speed2 = combine_trig(&(&vx.powi(2) + &vy.powi(2)));
        let expected = Expr::add_all([
            a.powi(2),
            Expr::one(),
            Expr::mul_all([Expr::int(2), a.clone(), (&x - &y).cos()]),
        ]);
        assert_eq!(speed2, expected);
    }
}
