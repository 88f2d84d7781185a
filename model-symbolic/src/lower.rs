//! Lowering expressions to straight-line programs with shared subexpressions.
//!
//! A [`ModelProgram`] has one *prelude*, the values that depend on parameters only
//! (computed once when a model is built), and several *functions* (accelerations,
//! Jacobian, energy, ...) whose bodies compute each distinct subexpression once: equal
//! operations on equal operands are numbered once (value numbering), so for example
//! `sin(theta1)` is evaluated a single time however many terms use it. The macro turns
//! a program into Rust code; [`ModelProgram::eval`] interprets it at runtime.

use crate::expr::{Expr, Node, Symbol, SymbolKind};
use std::collections::HashMap;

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
                &|i| match i {
                    _ => unreachable!("the prelude has no state inputs: {i:?}"),
                },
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
                // Parameter-only terms first, so that their partial sum lands in the prelude.
                let mut parts: Vec<(bool, Value, f64)> = terms
                    .iter()
                    .map(|(t, k)| (t.depends_on_state(), self.lower(t), k.to_f64()))
                    .collect();
                parts.sort_by_key(|(state, _, _)| *state);
                let mut acc: Option<Value> = if c.is_zero() {
                    None
                } else {
                    Some(self.constant(c.to_f64()))
                };
                for (_, v, k) in parts {
                    let magnitude = if k.abs() == 1.0 {
                        v
                    } else {
                        let kv = self.constant(k.abs());
                        self.push(Op::Mul(kv, v))
                    };
                    acc = Some(match acc {
                        None if k < 0.0 => self.push(Op::Neg(magnitude)),
                        None => magnitude,
                        Some(a) if k < 0.0 => self.push(Op::Sub(a, magnitude)),
                        Some(a) => self.push(Op::Add(a, magnitude)),
                    });
                }
                acc.expect("a sum has terms")
            }
            Node::Mul(c, factors) => {
                let mut numer: Vec<(bool, Value)> = Vec::new();
                let mut denom: Vec<(bool, Value)> = Vec::new();
                for (b, k) in factors {
                    let state = b.depends_on_state();
                    let bv = self.lower(b);
                    let pv = self.power(bv, k.unsigned_abs());
                    if *k > 0 {
                        numer.push((state, pv));
                    } else {
                        denom.push((state, pv));
                    }
                }
                numer.sort_by_key(|(s, _)| *s);
                denom.sort_by_key(|(s, _)| *s);
                let coeff = c.to_f64();
                let mut acc: Option<Value> = if coeff.abs() == 1.0 {
                    None
                } else {
                    Some(self.constant(coeff.abs()))
                };
                for (_, v) in numer {
                    acc = Some(match acc {
                        None => v,
                        Some(a) => self.push(Op::Mul(a, v)),
                    });
                }
                let mut den: Option<Value> = None;
                for (_, v) in denom {
                    den = Some(match den {
                        None => v,
                        Some(a) => self.push(Op::Mul(a, v)),
                    });
                }
                let mut value = match (acc, den) {
                    (Some(a), Some(d)) => self.push(Op::Div(a, d)),
                    (Some(a), None) => a,
                    (None, Some(d)) => {
                        let one = self.constant(1.0);
                        self.push(Op::Div(one, d))
                    }
                    (None, None) => self.constant(1.0),
                };
                if coeff < 0.0 {
                    value = self.push(Op::Neg(value));
                }
                value
            }
        };
        self.memo.insert(e.clone(), v);
        v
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
