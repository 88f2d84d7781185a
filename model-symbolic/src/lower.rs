//! Lowering expressions to straight-line programs with shared subexpressions.
//!
//! A [`ModelProgram`] has one *prelude*, the values that depend on parameters only
//! (computed once when a model is built), and several *functions* (accelerations,
//! Jacobian, energy, ...) whose bodies compute each distinct subexpression once: equal
//! operations on equal operands are numbered once (value numbering), so for example
//! `sin(theta1)` is evaluated a single time however many terms use it. The macro turns
//! a program into Rust code; [`ModelProgram::eval`] interprets it at runtime.

use crate::expr::{Expr, Node, Symbol, SymbolKind};
use std::collections::{BTreeMap, HashMap};

/// A value: computed in the prelude, or in the current function's body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Value {
    /// Index into the prelude.
    Pre(usize),
    /// Index into the function body.
    Local(usize),
}

/// An input of a function body.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Input {
    /// theta_i.
    Coordinate(usize),
    /// omega_i.
    Velocity(usize),
    /// p_i.
    Momentum(usize),
    /// theta_i''.
    Acceleration(usize),
}

/// One operation.
#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    /// A constant.
    Const(f64),
    /// A model parameter (prelude only).
    Param(String),
    /// A state input (bodies only).
    Input(Input),
    /// a + b.
    Add(Value, Value),
    /// a - b.
    Sub(Value, Value),
    /// a * b.
    Mul(Value, Value),
    /// a / b.
    Div(Value, Value),
    /// -a.
    Neg(Value),
    /// sin a.
    Sin(Value),
    /// cos a.
    Cos(Value),
}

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

/// A function: a body of operations and its named outputs.
#[derive(Clone, Debug, Default)]
pub struct Function {
    /// Name (e.g. `accelerations`).
    pub name: String,
    /// Operations, in order; operands refer to the prelude or earlier body entries.
    pub body: Vec<Op>,
    /// Output values, in order.
    pub outputs: Vec<Value>,
}

impl Function {
    /// Number of sine and cosine evaluations in the body.
    pub fn trig_count(&self) -> usize {
        self.body
            .iter()
            .filter(|op| matches!(op, Op::Sin(_) | Op::Cos(_)))
            .count()
    }
}

/// A model's prelude and functions.
#[derive(Clone, Debug, Default)]
pub struct ModelProgram {
    /// Parameter-only values, computed once per parameter set.
    pub prelude: Vec<Op>,
    /// The functions.
    pub functions: Vec<Function>,
    prelude_keys: HashMap<OpKey, usize>,
}

/// Builds one function body against the shared prelude.
pub struct FunctionBuilder<'a> {
    program: &'a mut ModelProgram,
    definitions: &'a HashMap<Symbol, Expr>,
    function: Function,
    keys: HashMap<OpKey, usize>,
    memo: HashMap<Expr, Value>,
}

impl ModelProgram {
    /// An empty program.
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
            program: self,
            definitions,
            function: Function {
                name: name.to_string(),
                ..Function::default()
            },
            keys: HashMap::new(),
            memo: HashMap::new(),
        }
    }

    /// The function called `name`.
    pub fn get(&self, name: &str) -> Option<&Function> {
        self.functions.iter().find(|f| f.name == name)
    }

    /// Evaluates the prelude for the given parameter values (by name).
    pub fn eval_prelude(&self, param: &dyn Fn(&str) -> f64) -> Vec<f64> {
        let mut vals: Vec<f64> = Vec::with_capacity(self.prelude.len());
        for op in &self.prelude {
            let v = eval_op(
                op,
                &vals,
                &[],
                &|i| unreachable!("the prelude has no state inputs: {i:?}"),
                param,
            );
            vals.push(v);
        }
        vals
    }

    /// Interprets function `name` with a prelude from [`ModelProgram::eval_prelude`]
    /// and the state inputs; returns its outputs.
    pub fn eval(
        &self,
        name: &str,
        prelude: &[f64],
        input: &dyn Fn(&Input) -> f64,
    ) -> Option<Vec<f64>> {
        let f = self.get(name)?;
        let mut vals: Vec<f64> = Vec::with_capacity(f.body.len());
        for op in &f.body {
            let v = eval_op(op, prelude, &vals, input, &|p| {
                panic!("parameter {p} outside the prelude")
            });
            vals.push(v);
        }
        Some(
            f.outputs
                .iter()
                .map(|v| match v {
                    Value::Pre(i) => prelude[*i],
                    Value::Local(i) => vals[*i],
                })
                .collect(),
        )
    }
}

fn eval_op(
    op: &Op,
    pre: &[f64],
    local: &[f64],
    input: &dyn Fn(&Input) -> f64,
    param: &dyn Fn(&str) -> f64,
) -> f64 {
    let get = |v: &Value| match v {
        Value::Pre(i) => pre[*i],
        Value::Local(i) => local[*i],
    };
    match op {
        Op::Const(x) => *x,
        Op::Param(p) => param(p),
        Op::Input(i) => input(i),
        Op::Add(a, b) => get(a) + get(b),
        Op::Sub(a, b) => get(a) - get(b),
        Op::Mul(a, b) => get(a) * get(b),
        Op::Div(a, b) => get(a) / get(b),
        Op::Neg(a) => -get(a),
        Op::Sin(a) => get(a).sin(),
        Op::Cos(a) => get(a).cos(),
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
            if let Some(&i) = self.program.prelude_keys.get(&key) {
                return Value::Pre(i);
            }
            self.program.prelude.push(op);
            let i = self.program.prelude.len() - 1;
            self.program.prelude_keys.insert(key, i);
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
            (Some(a), _) if a == 1.0 => q,
            (_, Some(b)) if b == 1.0 => p,
            _ => self.push(Op::Mul(p, q)),
        }
    }

    fn const_value(&self, v: Value) -> Option<f64> {
        match v {
            Value::Pre(i) => match self.program.prelude[i] {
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
            (Some(l), Some(x)) if x == 1.0 => l,
            (Some(l), Some(x)) if x == -1.0 => self.push(Op::Neg(l)),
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
            _ if k % 2 == 0 => {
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

    /// Finishes the function and adds it to the program.
    pub fn finish(self) {
        self.program.functions.push(self.function);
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
