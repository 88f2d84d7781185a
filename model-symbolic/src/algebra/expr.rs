//! Expressions in canonical form.
//!
//! An [`Expr`] is an immutable, reference-counted node whose children are shared, not
//! copied: equal subtrees built once are one allocation, and the straight-line lowering
//! ([`crate::codegen::lower`]) merges any that were built twice. Every constructor returns the
//! canonical form, so two expressions are mathematically equal *as polynomials in their
//! atoms* exactly when they are structurally equal:
//!
//! - sums are flat, with like terms collected, numeric coefficients separated and terms
//!   in a fixed order ([`term_order`]);
//! - products are flat, with powers of equal bases merged, factors in a fixed order
//!   ([`Ord`] for `Expr`), and products of sums expanded (distributed);
//! - `sin` and `cos` take a canonical argument: an argument whose leading coefficient is
//!   negative is negated (sin(-x) = -sin x, cos(-x) = cos x).
//!
//! Trigonometric identities beyond that are applied on request ([`crate::algebra::simplify`]).

use crate::algebra::num::Num;
use std::cmp::Ordering;
use std::collections::hash_map::DefaultHasher;
use std::collections::BTreeMap;
use std::fmt;
use std::hash::{Hash, Hasher};
use std::ops::{Add, Mul};
use std::sync::Arc;

/// What a symbol stands for; also its place in the canonical order of factors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SymbolKind {
    /// A model parameter (length, mass, ...), set at runtime.
    Param,
    /// A named intermediate quantity with its own definition (e.g. Delta0).
    Derived,
    /// Generalised coordinate theta_i (rad).
    Coordinate,
    /// Generalised velocity omega_i = theta_i' (rad/s).
    Velocity,
    /// Generalised acceleration theta_i'' (rad/s^2).
    Acceleration,
    /// Generalised momentum p_i (kg m^2/s).
    Momentum,
    /// A torque input u_k at a joint (N m), a control: a function of time given at run
    /// time; `index` is the input's position among the model's inputs.
    Input,
}

/// A named variable. State symbols carry their segment index (0-based).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Symbol {
    /// Display name, e.g. `l1`, `theta2`.
    pub name: Arc<str>,
    /// What it stands for.
    pub kind: SymbolKind,
    /// Segment index for state symbols, 0 otherwise.
    pub index: usize,
}

impl Symbol {
    /// A parameter symbol.
    pub fn param(name: &str) -> Symbol {
        Symbol {
            name: name.into(),
            kind: SymbolKind::Param,
            index: 0,
        }
    }
    /// A symbol of the given kind and index.
    pub fn new(name: &str, kind: SymbolKind, index: usize) -> Symbol {
        Symbol {
            name: name.into(),
            kind,
            index,
        }
    }
}

impl PartialOrd for Symbol {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Symbol {
    fn cmp(&self, other: &Self) -> Ordering {
        self.kind
            .cmp(&other.kind)
            .then(self.index.cmp(&other.index))
            .then_with(|| self.name.to_lowercase().cmp(&other.name.to_lowercase()))
            .then_with(|| self.name.cmp(&other.name))
    }
}

/// The node of an expression.
#[derive(Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A number.
    Num(Num),
    /// A symbol.
    Sym(Symbol),
    /// constant + sum of coefficient * term; terms are non-numeric, not sums, and not
    /// products with a coefficient other than one.
    Add(Num, Vec<(Expr, Num)>),
    /// coefficient * product of base^exponent; bases are not numbers or products, and
    /// a sum appears as a base only with a negative exponent.
    Mul(Num, Vec<(Expr, i32)>),
    /// Sine of a canonical argument.
    Sin(Expr),
    /// Cosine of a canonical argument.
    Cos(Expr),
}

struct Inner {
    node: Node,
    hash: u64,
    /// Whether any symbol below is a coordinate, velocity, acceleration or momentum:
    /// made once here, since the order of a sum's terms asks it of every factor at
    /// every comparison (a walk of the whole subtree each time was half of a kneed
    /// walker's derivation).
    state: bool,
}

/// A canonical expression (cheap to clone: a reference-counted pointer). The count is
/// atomic so that derived mechanics can be shared between threads (a model derived at
/// run time is evaluated by parallel runs).
#[derive(Clone)]
pub struct Expr(Arc<Inner>);

impl PartialEq for Expr {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
            || (self.0.hash == other.0.hash && self.0.node == other.0.node)
    }
}
impl Eq for Expr {}

impl Hash for Expr {
    fn hash<H: Hasher>(&self, state: &mut H) {
        state.write_u64(self.0.hash)
    }
}

impl fmt::Debug for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", crate::algebra::print::text(self))
    }
}

/// Rank of a node in the order of factors within a product: numbers, parameters,
/// derived quantities and sums (denominators), trigonometric functions, then the state
/// variables, so that `C2*L1*m2*cos(theta1 - theta2)*omega1*omega2` reads as in the paper.
fn factor_rank(e: &Expr) -> u8 {
    match e.node() {
        Node::Num(_) => 0,
        Node::Sym(s) => match s.kind {
            SymbolKind::Param => 1,
            SymbolKind::Derived => 2,
            SymbolKind::Coordinate => 5,
            SymbolKind::Velocity => 6,
            SymbolKind::Acceleration => 7,
            SymbolKind::Momentum => 8,
            SymbolKind::Input => 10,
        },
        Node::Add(..) => 3,
        Node::Sin(_) | Node::Cos(_) => 4,
        Node::Mul(..) => 9,
    }
}

impl PartialOrd for Expr {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The canonical order of factors (see `factor_rank`); a total order consistent with
/// equality.
impl Ord for Expr {
    fn cmp(&self, other: &Self) -> Ordering {
        if self == other {
            return Ordering::Equal;
        }
        let by_rank = factor_rank(self).cmp(&factor_rank(other));
        if by_rank != Ordering::Equal {
            return by_rank;
        }
        match (self.node(), other.node()) {
            (Node::Num(a), Node::Num(b)) => a.cmp(b),
            (Node::Sym(a), Node::Sym(b)) => a.cmp(b),
            (Node::Sin(a), Node::Sin(b)) | (Node::Cos(a), Node::Cos(b)) => a.cmp(b),
            (Node::Sin(a), Node::Cos(b)) => a.cmp(b).then(Ordering::Greater),
            (Node::Cos(a), Node::Sin(b)) => a.cmp(b).then(Ordering::Less),
            (Node::Add(c1, t1), Node::Add(c2, t2)) => cmp_terms(t1, t2).then(c1.cmp(c2)),
            (Node::Mul(c1, f1), Node::Mul(c2, f2)) => cmp_factor_lists(f1, f2).then(c1.cmp(c2)),
            _ => unreachable!("equal ranks imply equal node kinds"),
        }
    }
}

fn cmp_factor_lists(a: &[(Expr, i32)], b: &[(Expr, i32)]) -> Ordering {
    for ((ea, ka), (eb, kb)) in a.iter().zip(b) {
        let o = ea.cmp(eb).then(ka.cmp(kb));
        if o != Ordering::Equal {
            return o;
        }
    }
    a.len().cmp(&b.len())
}

fn cmp_terms(a: &[(Expr, Num)], b: &[(Expr, Num)]) -> Ordering {
    for ((ea, ca), (eb, cb)) in a.iter().zip(b) {
        let o = term_order(ea, eb).then(ca.cmp(cb));
        if o != Ordering::Equal {
            return o;
        }
    }
    a.len().cmp(&b.len())
}

/// The factors of a term as (base, exponent) pairs (an atom is one factor).
pub fn factors_of(e: &Expr) -> Vec<(Expr, i32)> {
    match e.node() {
        Node::Mul(_, f) => f.clone(),
        Node::Num(_) => Vec::new(),
        _ => vec![(e.clone(), 1)],
    }
}

/// True for a coordinate, velocity, acceleration or momentum symbol (anything but a
/// parameter or a quantity derived from parameters).
fn is_state_symbol(s: &Symbol) -> bool {
    !matches!(s.kind, SymbolKind::Param | SymbolKind::Derived)
}

/// True for factors that depend on no state variable (parameters, numbers, and
/// derived or compound quantities of those).
fn is_parametric_factor(e: &Expr) -> bool {
    factor_rank(e) <= 2 || (matches!(e.node(), Node::Add(..)) && !e.depends_on_state())
}

/// The order of terms within a sum: terms are grouped by their state-dependent factors
/// (so `C1*g*m1*sin(theta1) + g*L1*m2*sin(theta1)` stay together), fewer such factors
/// first, then ordered by their parameter factors.
pub fn term_order(a: &Expr, b: &Expr) -> Ordering {
    if a == b {
        return Ordering::Equal;
    }
    // Borrowed factors, no vectors: a sum's canonical form compares its terms this way
    // at every insertion.
    state_factors(a)
        .count()
        .cmp(&state_factors(b).count())
        .then_with(|| cmp_factor_seqs(state_factors(a), state_factors(b)))
        .then_with(|| {
            parametric_factors(a)
                .count()
                .cmp(&parametric_factors(b).count())
        })
        .then_with(|| cmp_factor_seqs(parametric_factors(a), parametric_factors(b)))
        .then_with(|| a.cmp(b))
}

/// The factors of a term as borrowed (base, exponent) pairs, as [`factors_of`].
fn factor_seq(e: &Expr) -> impl Iterator<Item = (&Expr, i32)> {
    let (many, one): (&[(Expr, i32)], Option<&Expr>) = match e.node() {
        Node::Mul(_, f) => (f, None),
        Node::Num(_) => (&[], None),
        _ => (&[], Some(e)),
    };
    many.iter().map(|(f, k)| (f, *k)).chain(one.map(|f| (f, 1)))
}

fn state_factors(e: &Expr) -> impl Iterator<Item = (&Expr, i32)> {
    factor_seq(e).filter(|(f, _)| !is_parametric_factor(f))
}

fn parametric_factors(e: &Expr) -> impl Iterator<Item = (&Expr, i32)> {
    factor_seq(e).filter(|(f, _)| is_parametric_factor(f))
}

/// [`cmp_factor_lists`] of two sequences: pair by pair, then the shorter first.
fn cmp_factor_seqs<'a>(
    mut a: impl Iterator<Item = (&'a Expr, i32)>,
    mut b: impl Iterator<Item = (&'a Expr, i32)>,
) -> Ordering {
    loop {
        match (a.next(), b.next()) {
            (Some((ea, ka)), Some((eb, kb))) => {
                let o = ea.cmp(eb).then(ka.cmp(&kb));
                if o != Ordering::Equal {
                    return o;
                }
            }
            (None, None) => return Ordering::Equal,
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
        }
    }
}

#[derive(Clone)]
struct TermKey(Expr);
impl PartialEq for TermKey {
    fn eq(&self, other: &Self) -> bool {
        self.0 == other.0
    }
}
impl Eq for TermKey {}
impl PartialOrd for TermKey {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for TermKey {
    fn cmp(&self, other: &Self) -> Ordering {
        term_order(&self.0, &other.0)
    }
}

impl Expr {
    fn make(node: Node) -> Expr {
        let mut h = DefaultHasher::new();
        node.hash(&mut h);
        let state = match &node {
            Node::Num(_) => false,
            Node::Sym(s) => is_state_symbol(s),
            Node::Add(_, ts) => ts.iter().any(|(t, _)| t.0.state),
            Node::Mul(_, fs) => fs.iter().any(|(b, _)| b.0.state),
            Node::Sin(a) | Node::Cos(a) => a.0.state,
        };
        Expr(Arc::new(Inner {
            node,
            hash: h.finish(),
            state,
        }))
    }

    /// The node.
    pub fn node(&self) -> &Node {
        &self.0.node
    }

    /// A number.
    pub fn num(n: Num) -> Expr {
        Expr::make(Node::Num(n))
    }
    /// An integer.
    pub fn int(n: i64) -> Expr {
        Expr::num(Num::int(n))
    }
    /// A floating-point literal.
    pub fn float(x: f64) -> Expr {
        Expr::num(Num::Float(x))
    }
    /// A rational p/q.
    pub fn rat(p: i64, q: i64) -> Expr {
        Expr::num(Num::rat(p, q))
    }
    /// A symbol.
    pub fn sym(s: Symbol) -> Expr {
        Expr::make(Node::Sym(s))
    }
    /// Zero.
    pub fn zero() -> Expr {
        Expr::num(Num::ZERO)
    }
    /// One.
    pub fn one() -> Expr {
        Expr::num(Num::ONE)
    }

    /// The numeric value, if this is a number.
    pub fn as_num(&self) -> Option<Num> {
        match self.node() {
            Node::Num(n) => Some(*n),
            _ => None,
        }
    }
    /// True if this is the number zero.
    pub fn is_zero(&self) -> bool {
        self.as_num().is_some_and(|n| n.is_zero())
    }
    /// The symbol, if this is one.
    pub fn as_sym(&self) -> Option<&Symbol> {
        match self.node() {
            Node::Sym(s) => Some(s),
            _ => None,
        }
    }

    /// Splits off the numeric coefficient: self = c * rest.
    pub fn split_coeff(&self) -> (Num, Expr) {
        match self.node() {
            Node::Num(n) => (*n, Expr::one()),
            Node::Mul(c, f) if !c.is_one() => (*c, Expr::make_mul(Num::ONE, f.clone())),
            _ => (Num::ONE, self.clone()),
        }
    }

    fn make_mul(c: Num, factors: Vec<(Expr, i32)>) -> Expr {
        if c.is_zero() {
            return Expr::zero();
        }
        if factors.is_empty() {
            return Expr::num(c);
        }
        if c.is_one() && factors.len() == 1 && factors[0].1 == 1 {
            return factors[0].0.clone();
        }
        Expr::make(Node::Mul(c, factors))
    }

    /// The sum of `items`, canonical.
    pub fn add_all<I: IntoIterator<Item = Expr>>(items: I) -> Expr {
        let mut constant = Num::ZERO;
        let mut terms: BTreeMap<TermKey, Num> = BTreeMap::new();
        let push = |term: Expr, c: Num, terms: &mut BTreeMap<TermKey, Num>| {
            let entry = terms.entry(TermKey(term)).or_insert(Num::ZERO);
            *entry = entry.add(c);
        };
        for item in items {
            match item.node() {
                Node::Num(n) => constant = constant.add(*n),
                Node::Add(c, ts) => {
                    constant = constant.add(*c);
                    for (t, k) in ts {
                        push(t.clone(), *k, &mut terms);
                    }
                }
                _ => {
                    let (c, rest) = item.split_coeff();
                    push(rest, c, &mut terms);
                }
            }
        }
        let terms: Vec<(Expr, Num)> = terms
            .into_iter()
            .filter(|(_, c)| !c.is_zero())
            .map(|(k, c)| (k.0, c))
            .collect();
        match (terms.len(), constant.is_zero()) {
            (0, _) => Expr::num(constant),
            (1, true) => {
                let (t, c) = &terms[0];
                t.scale(*c)
            }
            _ => Expr::make(Node::Add(constant, terms)),
        }
    }

    /// c * self.
    pub fn scale(&self, c: Num) -> Expr {
        if c.is_zero() {
            return Expr::zero();
        }
        if c.is_one() {
            return self.clone();
        }
        match self.node() {
            Node::Num(n) => Expr::num(n.mul(c)),
            Node::Mul(k, f) => Expr::make_mul(k.mul(c), f.clone()),
            Node::Add(k, ts) => {
                let ts: Vec<_> = ts.iter().map(|(t, x)| (t.clone(), x.mul(c))).collect();
                Expr::make(Node::Add(k.mul(c), ts))
            }
            _ => Expr::make_mul(c, vec![(self.clone(), 1)]),
        }
    }

    /// The product of `items`, canonical (sums are distributed).
    pub fn mul_all<I: IntoIterator<Item = Expr>>(items: I) -> Expr {
        let mut coeff = Num::ONE;
        let mut factors: BTreeMap<Expr, i32> = BTreeMap::new();
        let mut sums: Vec<Expr> = Vec::new();
        for item in items {
            match item.node() {
                Node::Num(n) => coeff = coeff.mul(*n),
                Node::Mul(c, fs) => {
                    coeff = coeff.mul(*c);
                    for (b, k) in fs {
                        *factors.entry(b.clone()).or_insert(0) += k;
                    }
                }
                Node::Add(..) => sums.push(item.clone()),
                _ => *factors.entry(item.clone()).or_insert(0) += 1,
            }
        }
        if coeff.is_zero() {
            return Expr::zero();
        }
        let factors: Vec<(Expr, i32)> = factors.into_iter().filter(|(_, k)| *k != 0).collect();
        let monomial = Expr::make_mul(coeff, factors);
        sums.into_iter().fold(monomial, |acc, s| acc.distribute(&s))
    }

    /// self * sum, distributing over the sum's terms.
    fn distribute(&self, sum: &Expr) -> Expr {
        let Node::Add(c, ts) = sum.node() else {
            return Expr::mul_all([self.clone(), sum.clone()]);
        };
        let mut parts = Vec::with_capacity(ts.len() + 1);
        if !c.is_zero() {
            parts.push(self.scale(*c));
        }
        for (t, k) in ts {
            parts.push(Expr::mul_all([self.clone(), t.clone()]).scale(*k));
        }
        Expr::add_all(parts)
    }

    /// self^k for an integer k; positive powers of sums are expanded.
    pub fn powi(&self, k: i32) -> Expr {
        if k == 0 {
            return Expr::one();
        }
        if k == 1 {
            return self.clone();
        }
        match self.node() {
            Node::Num(n) => match n.powi(k) {
                Some(v) => Expr::num(v),
                None => Expr::float(f64::INFINITY),
            },
            Node::Mul(c, fs) => {
                let c = c.powi(k).unwrap_or(Num::Float(f64::INFINITY));
                let mut factors: Vec<(Expr, i32)> = Vec::new();
                let mut sums = Vec::new();
                for (b, e) in fs {
                    let e = e * k;
                    if matches!(b.node(), Node::Add(..)) && e > 0 {
                        sums.push(b.powi(e));
                    } else {
                        factors.push((b.clone(), e));
                    }
                }
                let base = Expr::make_mul(c, factors);
                Expr::mul_all(std::iter::once(base).chain(sums))
            }
            Node::Add(..) if k > 0 => {
                let mut acc = self.clone();
                for _ in 1..k {
                    acc = Expr::mul_all([acc, self.clone()]);
                }
                acc
            }
            _ => Expr::make_mul(Num::ONE, vec![(self.clone(), k)]),
        }
    }

    /// sin(self), with a canonical argument.
    pub fn sin(&self) -> Expr {
        if let Some(n) = self.as_num() {
            return if n.is_zero() {
                Expr::zero()
            } else {
                Expr::float(crate::algebra::trig::sin(n.to_f64()))
            };
        }
        if self.has_negative_lead() {
            return Expr::make(Node::Sin(self.neg())).scale(Num::MINUS_ONE);
        }
        Expr::make(Node::Sin(self.clone()))
    }

    /// cos(self), with a canonical argument.
    pub fn cos(&self) -> Expr {
        if let Some(n) = self.as_num() {
            return if n.is_zero() {
                Expr::one()
            } else {
                Expr::float(crate::algebra::trig::cos(n.to_f64()))
            };
        }
        if self.has_negative_lead() {
            return Expr::make(Node::Cos(self.neg()));
        }
        Expr::make(Node::Cos(self.clone()))
    }

    /// True if the leading coefficient is negative (used to canonicalise trig arguments).
    pub fn has_negative_lead(&self) -> bool {
        match self.node() {
            Node::Num(n) => n.is_negative(),
            Node::Mul(c, _) => c.is_negative(),
            Node::Add(c, ts) => ts.first().map_or(c.is_negative(), |(_, k)| k.is_negative()),
            _ => false,
        }
    }

    /// -self.
    pub fn neg(&self) -> Expr {
        self.scale(Num::MINUS_ONE)
    }

    /// True if the expression contains the symbol.
    pub fn contains(&self, s: &Symbol) -> bool {
        self.any_symbol(&mut |x| x == s)
    }

    /// True if the expression contains any coordinate, velocity, acceleration or
    /// momentum symbol.
    pub fn depends_on_state(&self) -> bool {
        self.0.state
    }

    /// True if any symbol satisfies `pred`.
    pub fn any_symbol(&self, pred: &mut dyn FnMut(&Symbol) -> bool) -> bool {
        match self.node() {
            Node::Num(_) => false,
            Node::Sym(s) => pred(s),
            Node::Add(_, ts) => ts.iter().any(|(t, _)| t.any_symbol(pred)),
            Node::Mul(_, fs) => fs.iter().any(|(b, _)| b.any_symbol(pred)),
            Node::Sin(a) | Node::Cos(a) => a.any_symbol(pred),
        }
    }

    /// The children of this node (terms, factor bases, or the trig argument).
    pub fn children(&self) -> Vec<Expr> {
        match self.node() {
            Node::Num(_) | Node::Sym(_) => Vec::new(),
            Node::Add(_, ts) => ts.iter().map(|(t, _)| t.clone()).collect(),
            Node::Mul(_, fs) => fs.iter().map(|(b, _)| b.clone()).collect(),
            Node::Sin(a) | Node::Cos(a) => vec![a.clone()],
        }
    }
}

impl std::ops::Add for Expr {
    type Output = Expr;
    fn add(self, rhs: Expr) -> Expr {
        Expr::add_all([self, rhs])
    }
}
impl std::ops::Sub for Expr {
    type Output = Expr;
    fn sub(self, rhs: Expr) -> Expr {
        Expr::add_all([self, rhs.neg()])
    }
}
impl std::ops::Mul for Expr {
    type Output = Expr;
    fn mul(self, rhs: Expr) -> Expr {
        Expr::mul_all([self, rhs])
    }
}
impl std::ops::Neg for Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        Expr::neg(&self)
    }
}
impl std::ops::Add for &Expr {
    type Output = Expr;
    fn add(self, rhs: &Expr) -> Expr {
        Expr::add_all([self.clone(), rhs.clone()])
    }
}
impl std::ops::Sub for &Expr {
    type Output = Expr;
    fn sub(self, rhs: &Expr) -> Expr {
        Expr::add_all([self.clone(), rhs.neg()])
    }
}
impl std::ops::Mul for &Expr {
    type Output = Expr;
    fn mul(self, rhs: &Expr) -> Expr {
        Expr::mul_all([self.clone(), rhs.clone()])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(name: &str) -> Expr {
        Expr::sym(Symbol::param(name))
    }

    #[test]
    fn like_terms_collect_and_cancel() {
        let (a, b) = (p("a"), p("b"));
        let e = &(&a + &b) - &a;
        assert_eq!(e, b);
        let twice = &a + &a;
        assert_eq!(twice, a.scale(Num::int(2)));
        assert!((&twice - &a.scale(Num::int(2))).is_zero());
    }

    #[test]
    fn products_expand_and_merge_powers() {
        let (a, b) = (p("a"), p("b"));
        let sq = (&a + &b).powi(2);
        let expected = Expr::add_all([a.powi(2), (&a * &b).scale(Num::int(2)), b.powi(2)]);
        assert_eq!(sq, expected);
        assert_eq!(&(&a * &b) * &a.powi(-1), b);
    }

    #[test]
    fn order_is_independent_of_construction() {
        let (a, b, c) = (p("a"), p("b"), p("c"));
        let e1 = &(&a * &b) + &c;
        let e2 = &c + &(&b * &a);
        assert_eq!(e1, e2);
    }

    #[test]
    fn trig_arguments_are_canonical() {
        let x = Expr::sym(Symbol::new("theta1", SymbolKind::Coordinate, 0));
        let y = Expr::sym(Symbol::new("theta2", SymbolKind::Coordinate, 1));
        assert_eq!((&y - &x).sin(), (&x - &y).sin().neg());
        assert_eq!((&y - &x).cos(), (&x - &y).cos());
        assert!(Expr::zero().sin().is_zero());
    }
}
