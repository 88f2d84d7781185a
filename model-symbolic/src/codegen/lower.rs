//! Lowering expressions to straight-line code with shared subexpressions.
//!
//! Functions are lowered one after another against one shared prelude ([`Lowering`]):
//! an operation whose operands depend on parameters only goes into the prelude (computed
//! once when a model is built), the others into the function's body. Equal operations on
//! equal operands are numbered once (value numbering), so for example `sin(theta1)` is
//! evaluated a single time however many terms use it, and a parameter product used by
//! several functions is computed once. The types produced are in [`crate::codegen::program`].

use crate::algebra::expr::{Expr, Node, Symbol, SymbolKind};
use crate::codegen::program::{Function, Input, Op, Value};
use std::collections::{BTreeMap, HashMap};
use std::ops::Mul;

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum OpKey {
    Const(u64),
    Param(String),
    Input(Input),
    Bin(u8, Value, Value),
    Un(u8, Value),
}

fn key_of(op: &Op) -> OpKey {
    let comm = |a: Value, b: Value| if a <= b { (a, b) } else { (b, a) };
    match op {
        Op::Const(x) => OpKey::Const(x.to_bits()),
        Op::Param(p) => OpKey::Param(p.clone()),
        Op::Input(i) => OpKey::Input(i.clone()),
        Op::Add(a, b) => {
            let (a, b) = comm(*a, *b);
            OpKey::Bin(0, a, b)
        }
        Op::Sub(a, b) => OpKey::Bin(1, *a, *b),
        Op::Mul(a, b) => {
            let (a, b) = comm(*a, *b);
            OpKey::Bin(2, a, b)
        }
        Op::Div(a, b) => OpKey::Bin(3, *a, *b),
        Op::Neg(a) => OpKey::Un(0, *a),
        Op::Sin(a) => OpKey::Un(1, *a),
        Op::Cos(a) => OpKey::Un(2, *a),
    }
}

/// The prelude shared by the functions lowered so far.
#[derive(Clone, Debug, Default)]
pub struct Lowering {
    prelude: Vec<Op>,
    prelude_keys: HashMap<OpKey, usize>,
}

/// Lowers one function body against the shared prelude.
pub struct FunctionBuilder<'a> {
    shared: &'a mut Lowering,
    definitions: &'a HashMap<Symbol, Expr>,
    function: Function,
    keys: HashMap<OpKey, usize>,
    memo: HashMap<Expr, Value>,
}

impl Lowering {
    /// An empty prelude.
    pub fn new() -> Self {
        Self::default()
    }

    /// Starts a function; derived symbols are lowered through `definitions`.
    pub fn function<'a>(
        &'a mut self,
        name: &str,
        definitions: &'a HashMap<Symbol, Expr>,
    ) -> FunctionBuilder<'a> {
        FunctionBuilder {
            shared: self,
            definitions,
            function: Function {
                name: name.to_string(),
                ..Function::default()
            },
            keys: HashMap::new(),
            memo: HashMap::new(),
        }
    }

    /// The prelude, once every function is lowered.
    pub fn into_prelude(self) -> Vec<Op> {
        self.prelude
    }
}

impl FunctionBuilder<'_> {
    fn push(&mut self, op: Op) -> Value {
        let operands_in_prelude = match &op {
            Op::Const(_) | Op::Param(_) => true,
            Op::Input(_) => false,
            Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) => {
                matches!(a, Value::Pre(_)) && matches!(b, Value::Pre(_))
            }
            Op::Neg(a) | Op::Sin(a) | Op::Cos(a) => matches!(a, Value::Pre(_)),
        };
        let key = key_of(&op);
        if operands_in_prelude {
            if let Some(&i) = self.shared.prelude_keys.get(&key) {
                return Value::Pre(i);
            }
            self.shared.prelude.push(op);
            let i = self.shared.prelude.len() - 1;
            self.shared.prelude_keys.insert(key, i);
            Value::Pre(i)
        } else {
            if let Some(&i) = self.keys.get(&key) {
                return Value::Local(i);
            }
            self.function.body.push(op);
            let i = self.function.body.len() - 1;
            self.keys.insert(key, i);
            Value::Local(i)
        }
    }

    fn constant(&mut self, x: f64) -> Value {
        self.push(Op::Const(x))
    }

    /// Lowers an expression and returns its value.
    pub fn lower(&mut self, e: &Expr) -> Value {
        if let Some(v) = self.memo.get(e) {
            return *v;
        }
        let v = match e.node() {
            Node::Num(n) => self.constant(n.to_f64()),
            Node::Sym(s) => match s.kind {
                SymbolKind::Param => self.push(Op::Param(s.name.to_string())),
                SymbolKind::Derived => {
                    let def = self
                        .definitions
                        .get(s)
                        .unwrap_or_else(|| panic!("derived symbol {} has no definition", s.name))
                        .clone();
                    self.lower(&def)
                }
                SymbolKind::Coordinate => self.push(Op::Input(Input::Coordinate(s.index))),
                SymbolKind::Velocity => self.push(Op::Input(Input::Velocity(s.index))),
                SymbolKind::Momentum => self.push(Op::Input(Input::Momentum(s.index))),
                SymbolKind::Acceleration => self.push(Op::Input(Input::Acceleration(s.index))),
                SymbolKind::Input => self.push(Op::Input(Input::Control(s.index))),
            },
            Node::Sin(a) => {
                let a = self.lower(a);
                self.push(Op::Sin(a))
            }
            Node::Cos(a) => {
                let a = self.lower(a);
                self.push(Op::Cos(a))
            }
            Node::Add(c, terms) => {
                // Collect the terms by their state-dependent part: the parameter
                // coefficients of equal state parts are summed once, in the prelude, and
                // a state factor common to every group (a denominator such as 1/Delta0)
                // is multiplied in once.
                let mut groups: BTreeMap<Vec<(Value, i32)>, Vec<Value>> = BTreeMap::new();
                if !c.is_zero() {
                    let cv = self.constant(c.to_f64());
                    groups.entry(Vec::new()).or_default().push(cv);
                }
                for (t, k) in terms {
                    let (coeff, factors) = match t.node() {
                        Node::Mul(m, f) => (m.mul(*k).to_f64(), f.clone()),
                        _ => (k.to_f64(), vec![(t.clone(), 1)]),
                    };
                    let (p, key) = self.split_term(coeff, &factors);
                    groups.entry(key).or_default().push(p);
                }
                let groups: Vec<(Vec<(Value, i32)>, Value)> = groups
                    .into_iter()
                    .map(|(key, ps)| {
                        let sum = ps
                            .into_iter()
                            .reduce(|a, b| self.push(Op::Add(a, b)))
                            .expect("a group has a term");
                        (key, sum)
                    })
                    .collect();
                let common = common_factors(groups.iter().map(|(k, _)| k.as_slice()));
                let common = if groups.len() > 1 { common } else { Vec::new() };
                let reduced: Vec<(Vec<(Value, i32)>, Value)> = groups
                    .into_iter()
                    .map(|(k, p)| (divide_key(&k, &common), p))
                    .collect();
                let mut acc: Option<Value> = None;
                for (key, p) in reduced {
                    let local = self.local_product(&key);
                    acc = Some(self.accumulate(acc, p, local));
                }
                let sum = acc.expect("a sum has terms");
                match self.local_product(&common) {
                    Some(f) => self.push(Op::Mul(sum, f)),
                    None => sum,
                }
            }
            Node::Mul(c, factors) => {
                let (p, key) = self.split_term(c.to_f64(), factors);
                let local = self.local_product(&key);
                self.combine(p, local)
            }
        };
        self.memo.insert(e.clone(), v);
        v
    }

    /// Splits c * prod(base^k) into a prelude coefficient (c times the parameter-only
    /// factors) and the state-dependent factors as sorted (value, exponent) pairs.
    fn split_term(&mut self, coeff: f64, factors: &[(Expr, i32)]) -> (Value, Vec<(Value, i32)>) {
        let mut p = self.constant(coeff);
        let mut key: Vec<(Value, i32)> = Vec::new();
        for (b, k) in factors {
            let bv = self.lower(b);
            match bv {
                Value::Pre(_) => {
                    let pw = self.power(bv, k.unsigned_abs());
                    p = if *k > 0 {
                        self.mul_pre(p, pw)
                    } else {
                        self.push(Op::Div(p, pw))
                    };
                }
                Value::Local(_) => key.push((bv, *k)),
            }
        }
        key.sort();
        (p, key)
    }

    /// p * q in the prelude, skipping a factor of one.
    fn mul_pre(&mut self, p: Value, q: Value) -> Value {
        match (self.const_value(p), self.const_value(q)) {
            (Some(1.0), _) => q,
            (_, Some(1.0)) => p,
            _ => self.push(Op::Mul(p, q)),
        }
    }

    fn const_value(&self, v: Value) -> Option<f64> {
        match v {
            Value::Pre(i) => match self.shared.prelude[i] {
                Op::Const(x) => Some(x),
                _ => None,
            },
            Value::Local(_) => None,
        }
    }

    /// The product of state factors; a negative power multiplies by the reciprocal,
    /// computed once per base.
    fn local_product(&mut self, key: &[(Value, i32)]) -> Option<Value> {
        let mut acc: Option<Value> = None;
        for &(b, k) in key {
            let base = if k > 0 {
                b
            } else {
                let one = self.constant(1.0);
                self.push(Op::Div(one, b))
            };
            let pw = self.power(base, k.unsigned_abs());
            acc = Some(match acc {
                None => pw,
                Some(a) => self.push(Op::Mul(a, pw)),
            });
        }
        acc
    }

    /// p * local (p a prelude coefficient).
    fn combine(&mut self, p: Value, local: Option<Value>) -> Value {
        match (local, self.const_value(p)) {
            (None, _) => p,
            (Some(l), Some(1.0)) => l,
            (Some(l), Some(-1.0)) => self.push(Op::Neg(l)),
            (Some(l), _) => self.push(Op::Mul(p, l)),
        }
    }

    /// acc + p * local, with a negative constant coefficient as a subtraction.
    fn accumulate(&mut self, acc: Option<Value>, p: Value, local: Option<Value>) -> Value {
        let Some(a) = acc else {
            return self.combine(p, local);
        };
        if let (Some(l), Some(x)) = (local, self.const_value(p)) {
            if x < 0.0 {
                let m = self.constant(-x);
                let term = self.combine(m, Some(l));
                return self.push(Op::Sub(a, term));
            }
        }
        let term = self.combine(p, local);
        self.push(Op::Add(a, term))
    }

    /// base^k by repeated squaring, each power numbered once.
    fn power(&mut self, base: Value, k: u32) -> Value {
        match k {
            1 => base,
            _ if k.is_multiple_of(2) => {
                let h = self.power(base, k / 2);
                self.push(Op::Mul(h, h))
            }
            _ => {
                let h = self.power(base, k - 1);
                self.push(Op::Mul(h, base))
            }
        }
    }

    /// Lowers `e` and appends it to the outputs.
    pub fn output(&mut self, e: &Expr) {
        let v = self.lower(e);
        self.function.outputs.push(v);
    }

    /// Finishes the function; its prelude values stay in the shared [`Lowering`].
    pub fn finish(self) -> Function {
        self.function
    }
}

/// Factors common to every key with the smallest exponent of equal sign.
fn common_factors<'a>(mut keys: impl Iterator<Item = &'a [(Value, i32)]>) -> Vec<(Value, i32)> {
    let Some(first) = keys.next() else {
        return Vec::new();
    };
    let mut common: Vec<(Value, i32)> = first.to_vec();
    for key in keys {
        common = common
            .into_iter()
            .filter_map(|(b, k)| {
                key.iter().find(|(b2, _)| *b2 == b).and_then(|&(_, k2)| {
                    (k.signum() == k2.signum())
                        .then(|| (b, if k > 0 { k.min(k2) } else { k.max(k2) }))
                })
            })
            .collect();
    }
    common
}

/// key / common (exponents subtracted, zeros dropped).
fn divide_key(key: &[(Value, i32)], common: &[(Value, i32)]) -> Vec<(Value, i32)> {
    key.iter()
        .filter_map(|&(b, k)| {
            let k = k - common
                .iter()
                .find(|(c, _)| *c == b)
                .map_or(0, |(_, kc)| *kc);
            (k != 0).then_some((b, k))
        })
        .collect()
}
