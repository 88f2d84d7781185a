//! Running straight-line programs without compiling them, operation by operation: the
//! slow, obviously correct reference that the generated code and the register machines
//! of [`crate::codegen::machine`] (the fast way to evaluate a model known only at run time) are
//! checked against.

use crate::codegen::program::{Function, Input, ModelPrograms, Op, Value};

impl ModelPrograms {
    /// Evaluates the prelude for the given parameter values (by name).
    pub fn eval_prelude(&self, param: &dyn Fn(&str) -> f64) -> Vec<f64> {
        eval_prelude_ops(&self.prelude, param)
    }
}

/// Evaluates a prelude (the parameter-only operations of [`crate::codegen::lower::Lowering`]) for
/// the given parameter values (by name).
pub fn eval_prelude_ops(prelude: &[Op], param: &dyn Fn(&str) -> f64) -> Vec<f64> {
    let mut vals: Vec<f64> = Vec::with_capacity(prelude.len());
    for op in prelude {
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

impl Function {
    /// Interprets the function with a prelude from [`ModelPrograms::eval_prelude`] and
    /// the state inputs; returns its outputs, at the positions of its layout.
    pub fn eval(&self, prelude: &[f64], input: &dyn Fn(&Input) -> f64) -> Vec<f64> {
        let mut vals: Vec<f64> = Vec::with_capacity(self.body.len());
        for op in &self.body {
            let v = eval_op(op, prelude, &vals, input, &|p| {
                panic!("parameter {p} outside the prelude")
            });
            vals.push(v);
        }
        self.outputs
            .iter()
            .map(|v| match v {
                Value::Pre(i) => prelude[*i],
                Value::Local(i) => vals[*i],
            })
            .collect()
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
        Op::Sin(a) => crate::algebra::trig::sin(get(a)),
        Op::Cos(a) => crate::algebra::trig::cos(get(a)),
    }
}
