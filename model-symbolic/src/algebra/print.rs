//! Canonical plain-text and LaTeX printing.
//!
//! The text form is deterministic (it is what the snapshot tests pin) and readable next
//! to the paper: `C2*L1*m2*cos(theta1 - theta2)*omega1*omega2`, powers as `^`,
//! denominators after `/`, and a sum whose terms share factors (a parameter, a sine,
//! a denominator) printed with those factored out, as in `g*(...)/Delta0`.

use crate::algebra::expr::{Expr, Node, Symbol, SymbolKind};
use crate::algebra::num::Num;
use std::collections::BTreeMap;
use std::ops::Neg;

#[derive(Clone, Copy, PartialEq)]
enum Style {
    Text,
    Latex,
}

/// Canonical plain text.
pub fn text(e: &Expr) -> String {
    render(e, Style::Text)
}

/// LaTeX (math mode, without delimiters).
pub fn latex(e: &Expr) -> String {
    render(e, Style::Latex)
}

/// A symbol's plain-text name.
pub fn symbol_text(s: &Symbol) -> String {
    match s.kind {
        SymbolKind::Acceleration => format!("{}''", s.name),
        _ => s.name.to_string(),
    }
}

/// A symbol's LaTeX form: trailing digits become a subscript, Greek names become letters.
pub fn symbol_latex(s: &Symbol) -> String {
    let name: &str = &s.name;
    // `tau_hip`, `c_knee`: a stem with a named subscript.
    if let Some((stem, sub)) = name.split_once('_') {
        let stem = Symbol::new(stem, SymbolKind::Param, 0);
        return format!("{}_{{\\mathrm{{{sub}}}}}", symbol_latex(&stem));
    }
    let split = name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    let (stem, digits) = name.split_at(split);
    let stem = match s.kind {
        SymbolKind::Velocity | SymbolKind::Acceleration => "theta",
        _ => stem,
    };
    let greek = [
        "alpha", "beta", "gamma", "delta", "epsilon", "theta", "lambda", "mu", "rho", "sigma",
        "tau", "phi", "omega", "Delta", "Gamma", "Theta", "Lambda", "Omega",
    ];
    let mut base = if greek.contains(&stem) {
        format!("\\{stem}")
    } else {
        stem.to_string()
    };
    match s.kind {
        SymbolKind::Velocity => base = format!("\\dot{{{base}}}"),
        SymbolKind::Acceleration => base = format!("\\ddot{{{base}}}"),
        _ => {}
    }
    if digits.is_empty() {
        base
    } else {
        format!("{base}_{{{digits}}}")
    }
}

fn render(e: &Expr, style: Style) -> String {
    match e.node() {
        Node::Add(..) => render_sum(e, style),
        _ => {
            let (c, rest) = e.split_coeff();
            render_term(c, &factor_list(&rest), style)
        }
    }
}

fn factor_list(e: &Expr) -> Vec<(Expr, i32)> {
    match e.node() {
        Node::Num(n) if n.is_one() => Vec::new(),
        Node::Mul(_, f) => f.clone(),
        _ => vec![(e.clone(), 1)],
    }
}

/// Factors common to every term of a sum, with the smallest exponent of equal sign.
fn common_factors(terms: &[(Expr, Num)]) -> BTreeMap<Expr, i32> {
    let mut common: Option<BTreeMap<Expr, i32>> = None;
    for (t, _) in terms {
        let f: BTreeMap<Expr, i32> = factor_list(t).into_iter().collect();
        common = Some(match common {
            None => f,
            Some(c) => c
                .into_iter()
                .filter_map(|(b, k)| {
                    f.get(&b).and_then(|&k2| {
                        if k.signum() == k2.signum() {
                            Some((b, if k > 0 { k.min(k2) } else { k.max(k2) }))
                        } else {
                            None
                        }
                    })
                })
                .collect(),
        });
    }
    common.unwrap_or_default()
}

fn render_sum(e: &Expr, style: Style) -> String {
    let Node::Add(constant, terms) = e.node() else {
        unreachable!()
    };
    let common = if constant.is_zero() && terms.len() > 1 {
        common_factors(terms)
    } else {
        BTreeMap::new()
    };
    let mut inner_terms: Vec<(Num, Vec<(Expr, i32)>)> = terms
        .iter()
        .map(|(t, c)| {
            let f = factor_list(t)
                .into_iter()
                .filter_map(|(b, k)| {
                    let k = k - common.get(&b).copied().unwrap_or(0);
                    (k != 0).then_some((b, k))
                })
                .collect();
            (*c, f)
        })
        .collect();
    if !common.is_empty() {
        // Re-order what is left inside the brackets as a sum of its own.
        let as_expr = |f: &Vec<(Expr, i32)>| Expr::mul_all(f.iter().map(|(b, k)| b.powi(*k)));
        inner_terms
            .sort_by(|a, b| crate::algebra::expr::term_order(&as_expr(&a.1), &as_expr(&b.1)));
    }
    // Pull a common sign out when every term is negative.
    let all_negative = !inner_terms.is_empty()
        && inner_terms.iter().all(|(c, _)| c.is_negative())
        && !common.is_empty();
    let mut body = String::new();
    if !constant.is_zero() {
        body.push_str(&render_num(*constant, style));
    }
    for (c, f) in &inner_terms {
        let c = if all_negative { c.neg() } else { *c };
        let piece = render_term(c, f, style);
        if body.is_empty() {
            body.push_str(&piece);
        } else if let Some(stripped) = piece.strip_prefix('-') {
            body.push_str(" - ");
            body.push_str(stripped);
        } else {
            body.push_str(" + ");
            body.push_str(&piece);
        }
    }
    if common.is_empty() {
        return body;
    }
    let common: Vec<(Expr, i32)> = common.into_iter().collect();
    let outer_coeff = if all_negative {
        Num::MINUS_ONE
    } else {
        Num::ONE
    };
    let grouped = match style {
        Style::Text => format!("({body})"),
        Style::Latex => format!("\\left({body}\\right)"),
    };
    render_term_with(outer_coeff, &common, Some(grouped), style)
}

fn render_num(n: Num, style: Style) -> String {
    match (n, style) {
        (Num::Rat(p, q), Style::Latex) if q != 1 => {
            let sign = if p < 0 { "-" } else { "" };
            format!("{sign}\\frac{{{}}}{{{q}}}", p.abs())
        }
        _ => n.to_string(),
    }
}

fn render_term(c: Num, factors: &[(Expr, i32)], style: Style) -> String {
    render_term_with(c, factors, None, style)
}

/// Renders c * factors (* group), with negative powers as a denominator.
fn render_term_with(
    c: Num,
    factors: &[(Expr, i32)],
    group: Option<String>,
    style: Style,
) -> String {
    let (num_coeff, den_coeff, negative) = match c {
        Num::Rat(p, q) => (Num::Rat(p.abs(), 1), Num::Rat(q, 1), p < 0),
        Num::Float(x) => (Num::Float(x.abs()), Num::ONE, x < 0.0),
    };
    let mut numer: Vec<String> = Vec::new();
    let mut denom: Vec<String> = Vec::new();
    if !num_coeff.is_one() {
        numer.push(num_coeff.to_string());
    }
    if !den_coeff.is_one() {
        denom.push(den_coeff.to_string());
    }
    for (b, k) in factors {
        let piece = render_power(b, k.abs(), style);
        if *k > 0 {
            numer.push(piece);
        } else {
            denom.push(piece);
        }
    }
    if let Some(g) = group {
        numer.push(g);
    }
    let sep = if style == Style::Text { "*" } else { " " };
    let numer_s = if numer.is_empty() {
        "1".to_string()
    } else {
        numer.join(sep)
    };
    let body = if denom.is_empty() {
        numer_s
    } else {
        match style {
            Style::Text => {
                let d = denom.join("*");
                if denom.len() > 1 {
                    format!("{numer_s}/({d})")
                } else {
                    format!("{numer_s}/{d}")
                }
            }
            Style::Latex => format!("\\frac{{{numer_s}}}{{{}}}", denom.join(" ")),
        }
    };
    if negative {
        format!("-{body}")
    } else {
        body
    }
}

fn render_power(b: &Expr, k: i32, style: Style) -> String {
    let base = render_atom(b, style);
    if k == 1 {
        base
    } else {
        match style {
            Style::Text => format!("{base}^{k}"),
            Style::Latex => format!("{base}^{{{k}}}"),
        }
    }
}

fn render_atom(b: &Expr, style: Style) -> String {
    match b.node() {
        Node::Sym(s) => match style {
            Style::Text => symbol_text(s),
            Style::Latex => symbol_latex(s),
        },
        Node::Sin(a) | Node::Cos(a) => {
            let f = if matches!(b.node(), Node::Sin(_)) {
                "sin"
            } else {
                "cos"
            };
            match style {
                Style::Text => format!("{f}({})", render(a, style)),
                Style::Latex => format!("\\{f}\\left({}\\right)", render(a, style)),
            }
        }
        Node::Num(n) => render_num(*n, style),
        Node::Add(..) | Node::Mul(..) => match style {
            Style::Text => format!("({})", render(b, style)),
            Style::Latex => format!("\\left({}\\right)", render(b, style)),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prints_like_the_paper() {
        let c2 = Expr::sym(Symbol::param("C2"));
        let l1 = Expr::sym(Symbol::param("L1"));
        let m2 = Expr::sym(Symbol::param("m2"));
        let t1 = Expr::sym(Symbol::new("theta1", SymbolKind::Coordinate, 0));
        let t2 = Expr::sym(Symbol::new("theta2", SymbolKind::Coordinate, 1));
        let w1 = Expr::sym(Symbol::new("omega1", SymbolKind::Velocity, 0));
        let e = Expr::mul_all([m2, l1, c2, (&t2 - &t1).cos(), w1.powi(2), Expr::rat(-1, 2)]);
        assert_eq!(text(&e), "-C2*L1*m2*cos(theta1 - theta2)*omega1^2/2");
        assert_eq!(latex(&e), "-\\frac{C_{2} L_{1} m_{2} \\cos\\left(\\theta_{1} - \\theta_{2}\\right) \\dot{\\theta}_{1}^{2}}{2}");
    }

    #[test]
    fn sums_factor_common_denominators() {
        let a = Expr::sym(Symbol::param("a"));
        let d = Expr::sym(Symbol::new("Delta0", SymbolKind::Derived, 0));
        let t1 = Expr::sym(Symbol::new("theta1", SymbolKind::Coordinate, 0));
        let e = &(&a * &t1.sin()) * &d.powi(-1) + &d.powi(-1) * &t1.cos();
        assert_eq!(text(&e), "(cos(theta1) + a*sin(theta1))/Delta0");
    }
}
