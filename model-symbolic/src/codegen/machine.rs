//! A compact register machine for straight-line programs: how a model known only at run
//! time evaluates its functions fast, without a compiler.
//!
//! [`Machine::new`] translates one [`Function`] once, for one set of prelude values, into
//! a flat array of instructions over a small register file:
//!
//! - the state inputs sit in fixed registers ([`InputLayout`]: theta, then omega, then
//!   the torque inputs u), so an `Input` operation costs nothing;
//! - prelude values and literals become operands read from a constant pool holding only
//!   the values the function uses; an operation on constants alone is folded at
//!   translation (the same IEEE operation, so the same bits);
//! - each instruction says which of its operands is a register and which a constant
//!   (`add` register + register, register + constant, ...), so evaluation never asks;
//! - a sine and a cosine of one argument are one `sin_cos` call, as in the generated
//!   code (`model-macros-core/src/emit/code.rs`);
//! - operations nothing reads are dropped, and a register is reused once the value in
//!   it is read for the last time (the Jacobian parts of a six-segment chain with
//!   elements at every joint, 515 operations, need 135 registers);
//! - a value read only once is computed right before the operation that reads it, and
//!   the two become one instruction: a product with its coefficient (r r k), the sum it
//!   is added to (r k + r, r r k + r), two terms of a sum (r r k + r r k), a
//!   determinant and its reciprocal, the difference whose sine and cosine follow, and a
//!   whole sum of scaled registers (r k + r k + ..., a Jacobian's long sums) whose
//!   terms sit in a side table. A typical term of a sum is one instruction; the paper
//!   leg's explicit accelerations are 38 operations in 13 instructions, its state
//!   Jacobian 128 in 54.
//!
//! Dispatching an instruction costs a few cycles whatever it does, about as much as
//! the arithmetic in it, so for small models the count of instructions is the cost:
//! fusing the paper leg's 18 instructions into 13 took its right-hand side from 58 to
//! 48 ns (the generated code: 18 ns), and its Jacobian's 80 into 54 from about 300 to
//! 175 ns (generated: 41 ns).
//!
//! The operations are those of the function, each on the same operands (at most the
//! two operands of a sum or a product swapped, which IEEE arithmetic allows), so a
//! machine's outputs equal the generated code's bit for bit (neither reassociates or
//! contracts to fused multiply-adds); the one exception is a NaN, whose sign and payload
//! may depend on the order of the operands, but which is a NaN either way.
//! [`Function::eval`] stays the slow, obviously correct reference.

use crate::codegen::program::{Function, Input, Op, Value};
use std::collections::HashMap;

/// Where a function's state inputs sit in the register file: theta_1..theta_N in
/// registers 0..N, omega_1..omega_N in N..2N, the torque inputs u_1..u_m in 2N..2N+m.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InputLayout {
    /// Number of segments N.
    pub dof: usize,
    /// Number m of torque inputs.
    pub inputs: usize,
}

impl InputLayout {
    /// Number of input registers, 2N + m.
    pub fn len(&self) -> usize {
        2 * self.dof + self.inputs
    }

    /// True for a chain without segments or inputs.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes the state (rad, rad/s) and the inputs (N m) into their registers; `None`
    /// for the rates or the inputs sets them to zero.
    #[inline]
    pub fn load(&self, registers: &mut [f64], q: &[f64], w: Option<&[f64]>, u: Option<&[f64]>) {
        let (n, m) = (self.dof, self.inputs);
        let registers = &mut registers[..2 * n + m];
        registers[..n].copy_from_slice(&q[..n]);
        match w {
            Some(w) => registers[n..2 * n].copy_from_slice(&w[..n]),
            None => registers[n..2 * n].fill(0.0),
        }
        match u {
            Some(u) => registers[2 * n..].copy_from_slice(&u[..m]),
            None => registers[2 * n..].fill(0.0),
        }
    }

    /// The register of one input.
    fn register(&self, input: &Input) -> Result<usize, MachineError> {
        let (n, m) = (self.dof, self.inputs);
        match *input {
            Input::Coordinate(k) if k < n => Ok(k),
            Input::Velocity(k) if k < n => Ok(n + k),
            Input::Control(k) if k < m => Ok(2 * n + k),
            ref other => Err(MachineError::Input(format!("{other:?}"))),
        }
    }
}

/// Why a function could not be translated: it does not fit the model it is translated
/// for. [`crate::codegen::compile::build_programs`] never produces such a function.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MachineError {
    /// An input outside the [`InputLayout`] (a momentum, an acceleration, an index beyond
    /// N or m).
    Input(String),
    /// A prelude index beyond the prelude's values.
    Prelude(usize),
    /// A parameter read outside the prelude.
    Parameter(String),
    /// An operand naming a body value not computed before it.
    Local(usize),
}

impl std::fmt::Display for MachineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MachineError::Input(i) => write!(f, "input {i} is not a state or torque input"),
            MachineError::Prelude(i) => write!(f, "prelude value {i} does not exist"),
            MachineError::Parameter(p) => write!(f, "parameter {p} read outside the prelude"),
            MachineError::Local(i) => write!(f, "body value {i} read before it is computed"),
        }
    }
}

impl std::error::Error for MachineError {}

/// An operand: a register or an entry of the constant pool.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Operand {
    Register(u32),
    Constant(u32),
}

/// One instruction: the destination register(s) first, then the operands; `R` a
/// register operand, `K` a constant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Instr {
    AddRR(u32, u32, u32),
    AddRK(u32, u32, u32),
    SubRR(u32, u32, u32),
    SubRK(u32, u32, u32),
    SubKR(u32, u32, u32),
    MulRR(u32, u32, u32),
    MulRK(u32, u32, u32),
    DivRR(u32, u32, u32),
    DivRK(u32, u32, u32),
    DivKR(u32, u32, u32),
    Neg(u32, u32),
    Sin(u32, u32),
    Cos(u32, u32),
    /// (sine, cosine) of one register.
    SinCos(u32, u32, u32),
    /// (r * r) * k: a product scaled by its coefficient.
    MulRRK(u32, u32, u32, u32),
    /// r * r + r.
    MulRRAdd(u32, u32, u32, u32),
    /// r * k + r: a term added to a sum.
    MulRKAdd(u32, u32, u32, u32),
    /// (r * r) * k + r.
    MulRRKAdd(u32, u32, u32, u32, u32),
    /// (r * r) * k + k: a determinant.
    MulRRKAddK(u32, u32, u32, u32, u32),
    /// (sine, cosine) of the difference of two registers (of two angles).
    SinCosSub(u32, u32, u32, u32),
    /// k / ((r * r) * k + k): the reciprocal of a determinant, scaled.
    DivKRRKAddK(u32, u32, u32, u32, u32, u32),
    /// (r * r) * k + (r * r) * k: two terms of a sum.
    MulRRKAddRRK(u32, u32, u32, u32, u32, u32, u32),
    /// (r * r) * k + r * k: a term and a scaled value.
    MulRRKAddRK(u32, u32, u32, u32, u32, u32),
    /// (r * r) * k + (r * k + r): a term added to a sum ending in a scaled term.
    MulRRKAddRKAdd(u32, u32, u32, u32, u32, u32, u32),
    /// r * k + ((r * r) * k + r): a scaled term added to a sum.
    MulRKAddRRKAdd(u32, u32, u32, u32, u32, u32, u32),
    /// A sum of scaled registers, `len` (at least 2) terms from `start` in the machine's
    /// term table (register, constant), added in that order: the first term, then
    /// each next term plus the sum so far (a Jacobian's long sums).
    SumRK(u32, u32, u32),
    /// As `SumRK`, starting from a register: r + the terms, in order.
    SumRKFrom(u32, u32, u32, u32),
}

impl Instr {
    /// The instruction computing `self` (which writes register `p` and nothing else
    /// reads) followed by `next` (which reads `p` once), if there is one; `next`'s
    /// other operands are read unchanged, and the operations and their order are kept.
    fn fused_with(self, p: u32, next: Instr) -> Option<Instr> {
        use Instr::*;
        // The other operand of an addition reading `p` once.
        let other = |a: u32, b: u32| match (a == p, b == p) {
            (true, false) => Some(b),
            (false, true) => Some(a),
            _ => None,
        };
        match (self, next) {
            (MulRR(_, a, b), MulRK(d, x, k)) if x == p => Some(MulRRK(d, a, b, k)),
            (MulRR(_, a, b), AddRR(d, x, y)) => other(x, y).map(|c| MulRRAdd(d, a, b, c)),
            (MulRK(_, a, k), AddRR(d, x, y)) => other(x, y).map(|c| MulRKAdd(d, a, k, c)),
            (MulRRK(_, a, b, k), AddRR(d, x, y)) => other(x, y).map(|c| MulRRKAdd(d, a, b, k, c)),
            (MulRRK(_, a, b, k), AddRK(d, x, c)) if x == p => Some(MulRRKAddK(d, a, b, k, c)),
            (SubRR(_, a, b), SinCos(s, c, x)) if x == p => Some(SinCosSub(s, c, a, b)),
            (MulRRKAddK(_, a, b, k, c), DivKR(d, n, x)) if x == p => {
                Some(DivKRRKAddK(d, n, a, b, k, c))
            }
            (MulRRK(_, a, b, k), MulRRKAdd(d, x, y, k2, e)) if e == p && x != p && y != p => {
                Some(MulRRKAddRRK(d, x, y, k2, a, b, k))
            }
            (MulRK(_, a, k), MulRRKAdd(d, x, y, k2, e)) if e == p && x != p && y != p => {
                Some(MulRRKAddRK(d, x, y, k2, a, k))
            }
            (MulRKAdd(_, a, k, e), MulRRKAdd(d, x, y, k2, f)) if f == p && x != p && y != p => {
                Some(MulRRKAddRKAdd(d, x, y, k2, a, k, e))
            }
            (MulRRKAdd(_, a, b, k, e), MulRKAdd(d, x, k2, f)) if f == p && x != p => {
                Some(MulRKAddRRKAdd(d, x, k2, a, b, k, e))
            }
            _ => None,
        }
    }

    /// `fused_with` for sums of scaled registers, which append their terms to `terms`:
    /// a scaled register, or such a sum, followed by a scaled register added to it.
    fn summed_with(self, p: u32, next: Instr, terms: &mut Vec<(u32, u32)>) -> Option<Instr> {
        use Instr::*;
        let MulRKAdd(d, x, k, e) = next else {
            return None;
        };
        if e != p || x == p {
            return None;
        }
        let start = terms.len() as u32;
        match self {
            MulRK(_, a, b) => {
                terms.extend([(a, b), (x, k)]);
                Some(SumRK(d, start, 2))
            }
            MulRKAdd(_, a, b, from) => {
                terms.extend([(a, b), (x, k)]);
                Some(SumRKFrom(d, from, start, 2))
            }
            // A sum is only ever consumed by growing it, so the one before the last
            // instruction is the newest, and its terms end the table.
            SumRK(_, s, len) => {
                debug_assert_eq!(s + len, start, "the newest sum's terms end the table");
                terms.push((x, k));
                Some(SumRK(d, s, len + 1))
            }
            SumRKFrom(_, from, s, len) => {
                debug_assert_eq!(s + len, start, "the newest sum's terms end the table");
                terms.push((x, k));
                Some(SumRKFrom(d, from, s, len + 1))
            }
            _ => None,
        }
    }
}

/// One function, translated for one set of prelude values (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Machine {
    name: String,
    layout: InputLayout,
    code: Vec<Instr>,
    constants: Vec<f64>,
    /// The terms (register, constant) of the sums `SumRK` and `SumRKFrom`.
    terms: Vec<(u32, u32)>,
    outputs: Vec<Operand>,
    registers: usize,
}

/// How a body value is known while translating.
#[derive(Clone, Copy, Debug)]
enum Known {
    /// A number, known now.
    Constant(f64),
    /// An input register.
    Input(u32),
    /// Computed by an instruction (a register is assigned when it is emitted).
    Computed,
}

impl Machine {
    /// Translates `function` for the prelude values `prelude` (from
    /// [`crate::codegen::program::ModelPrograms::eval_prelude`]) and the inputs of `layout`.
    pub fn new(
        function: &Function,
        prelude: &[f64],
        layout: InputLayout,
    ) -> Result<Machine, MachineError> {
        Translation::new(function, prelude, layout)?.emit()
    }

    /// The function's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Where the inputs go.
    pub fn layout(&self) -> InputLayout {
        self.layout
    }

    /// The size of the register file [`Machine::run`] needs, inputs included.
    pub fn registers(&self) -> usize {
        self.registers
    }

    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Number of instructions (a fused sine and cosine counts once).
    pub fn instructions(&self) -> usize {
        self.code.len()
    }

    /// Runs the instructions on `registers` (at least [`Machine::registers`] long, the
    /// inputs loaded by [`InputLayout::load`]) and writes the outputs, at the positions
    /// of the function's layout, into `out` (at least [`Machine::outputs`] long).
    #[inline]
    pub fn run(&self, registers: &mut [f64], out: &mut [f64]) {
        let r = &mut registers[..self.registers];
        let k = &self.constants[..];
        let terms = &self.terms[..];
        for instr in &self.code {
            match *instr {
                Instr::AddRR(d, a, b) => r[d as usize] = r[a as usize] + r[b as usize],
                Instr::AddRK(d, a, b) => r[d as usize] = r[a as usize] + k[b as usize],
                Instr::SubRR(d, a, b) => r[d as usize] = r[a as usize] - r[b as usize],
                Instr::SubRK(d, a, b) => r[d as usize] = r[a as usize] - k[b as usize],
                Instr::SubKR(d, a, b) => r[d as usize] = k[a as usize] - r[b as usize],
                Instr::MulRR(d, a, b) => r[d as usize] = r[a as usize] * r[b as usize],
                Instr::MulRK(d, a, b) => r[d as usize] = r[a as usize] * k[b as usize],
                Instr::DivRR(d, a, b) => r[d as usize] = r[a as usize] / r[b as usize],
                Instr::DivRK(d, a, b) => r[d as usize] = r[a as usize] / k[b as usize],
                Instr::DivKR(d, a, b) => r[d as usize] = k[a as usize] / r[b as usize],
                Instr::Neg(d, a) => r[d as usize] = -r[a as usize],
                Instr::Sin(d, a) => r[d as usize] = crate::algebra::trig::sin(r[a as usize]),
                Instr::Cos(d, a) => r[d as usize] = crate::algebra::trig::cos(r[a as usize]),
                Instr::SinCos(s, c, a) => {
                    let (sin, cos) = crate::algebra::trig::sin_cos(r[a as usize]);
                    r[s as usize] = sin;
                    r[c as usize] = cos;
                }
                Instr::MulRRK(d, a, b, c) => {
                    r[d as usize] = r[a as usize] * r[b as usize] * k[c as usize]
                }
                Instr::MulRRAdd(d, a, b, c) => {
                    r[d as usize] = r[a as usize] * r[b as usize] + r[c as usize]
                }
                Instr::MulRKAdd(d, a, b, c) => {
                    r[d as usize] = r[a as usize] * k[b as usize] + r[c as usize]
                }
                Instr::MulRRKAdd(d, a, b, c, e) => {
                    r[d as usize] = r[a as usize] * r[b as usize] * k[c as usize] + r[e as usize]
                }
                Instr::MulRRKAddK(d, a, b, c, e) => {
                    r[d as usize] = r[a as usize] * r[b as usize] * k[c as usize] + k[e as usize]
                }
                Instr::SinCosSub(s, c, a, b) => {
                    let (sin, cos) = crate::algebra::trig::sin_cos(r[a as usize] - r[b as usize]);
                    r[s as usize] = sin;
                    r[c as usize] = cos;
                }
                Instr::DivKRRKAddK(d, n, a, b, c, e) => {
                    r[d as usize] = k[n as usize]
                        / (r[a as usize] * r[b as usize] * k[c as usize] + k[e as usize])
                }
                Instr::MulRRKAddRRK(d, a, b, c, e, f, g) => {
                    r[d as usize] = r[a as usize] * r[b as usize] * k[c as usize]
                        + r[e as usize] * r[f as usize] * k[g as usize]
                }
                Instr::MulRRKAddRK(d, a, b, c, e, f) => {
                    r[d as usize] = r[a as usize] * r[b as usize] * k[c as usize]
                        + r[e as usize] * k[f as usize]
                }
                Instr::MulRRKAddRKAdd(d, a, b, c, e, f, g) => {
                    r[d as usize] = r[a as usize] * r[b as usize] * k[c as usize]
                        + (r[e as usize] * k[f as usize] + r[g as usize])
                }
                Instr::MulRKAddRRKAdd(d, a, b, c, e, f, g) => {
                    r[d as usize] = r[a as usize] * k[b as usize]
                        + (r[c as usize] * r[e as usize] * k[f as usize] + r[g as usize])
                }
                Instr::SumRK(d, start, len) => {
                    let t = &terms[start as usize..(start + len) as usize];
                    let mut sum = r[t[0].0 as usize] * k[t[0].1 as usize];
                    for &(a, b) in &t[1..] {
                        sum += r[a as usize] * k[b as usize];
                    }
                    r[d as usize] = sum;
                }
                Instr::SumRKFrom(d, from, start, len) => {
                    let mut sum = r[from as usize];
                    for &(a, b) in &terms[start as usize..(start + len) as usize] {
                        sum += r[a as usize] * k[b as usize];
                    }
                    r[d as usize] = sum;
                }
            }
        }
        for (o, src) in out[..self.outputs.len()].iter_mut().zip(&self.outputs) {
            *o = match *src {
                Operand::Register(i) => r[i as usize],
                Operand::Constant(i) => k[i as usize],
            };
        }
    }
}

/// The analysis of one function before its instructions are emitted.
struct Translation<'f> {
    function: &'f Function,
    prelude: &'f [f64],
    layout: InputLayout,
    known: Vec<Known>,
    /// Whether a body value is an output or read by a needed operation.
    needed: Vec<bool>,
    /// For the first of a fused sine and cosine, the position of the other.
    partner: Vec<Option<usize>>,
    /// Whether the operation is the second of a fused pair (emitted with the first).
    fused_away: Vec<bool>,
    /// How many operands read each value (an output counts twice, so is never fused
    /// away).
    uses: Vec<usize>,
    /// An emitted operation reading each value (the last of them); the one reader of
    /// a value whose `uses` is 1, which is the only case it is asked for.
    reader: Vec<usize>,
    /// The order in which the operations are emitted (see [`Translation::schedule`]).
    order: Vec<usize>,
    /// The position in `order` of the last operation reading each value
    /// (`usize::MAX`: an output).
    last_use: Vec<usize>,
}

/// The operands of an operation.
fn operands(op: &Op) -> Vec<Value> {
    match op {
        Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) => vec![*a, *b],
        Op::Neg(a) | Op::Sin(a) | Op::Cos(a) => vec![*a],
        Op::Const(_) | Op::Param(_) | Op::Input(_) => Vec::new(),
    }
}

impl<'f> Translation<'f> {
    fn new(
        function: &'f Function,
        prelude: &'f [f64],
        layout: InputLayout,
    ) -> Result<Self, MachineError> {
        let body = &function.body;
        // What is known of each value: constants folded, inputs placed.
        let mut known: Vec<Known> = Vec::with_capacity(body.len());
        for (i, op) in body.iter().enumerate() {
            let value = |v: &Value| -> Result<Known, MachineError> {
                match *v {
                    Value::Pre(p) => prelude
                        .get(p)
                        .map(|&x| Known::Constant(x))
                        .ok_or(MachineError::Prelude(p)),
                    Value::Local(l) if l < i => Ok(known[l]),
                    Value::Local(l) => Err(MachineError::Local(l)),
                }
            };
            let constant = |v: &Value| -> Result<Option<f64>, MachineError> {
                Ok(match value(v)? {
                    Known::Constant(x) => Some(x),
                    _ => None,
                })
            };
            let both = |a: &Value, b: &Value| -> Result<Option<(f64, f64)>, MachineError> {
                Ok(constant(a)?.zip(constant(b)?))
            };
            let k = match op {
                Op::Const(x) => Known::Constant(*x),
                Op::Param(p) => return Err(MachineError::Parameter(p.clone())),
                Op::Input(input) => Known::Input(layout.register(input)? as u32),
                Op::Add(a, b) => {
                    both(a, b)?.map_or(Known::Computed, |(a, b)| Known::Constant(a + b))
                }
                Op::Sub(a, b) => {
                    both(a, b)?.map_or(Known::Computed, |(a, b)| Known::Constant(a - b))
                }
                Op::Mul(a, b) => {
                    both(a, b)?.map_or(Known::Computed, |(a, b)| Known::Constant(a * b))
                }
                Op::Div(a, b) => {
                    both(a, b)?.map_or(Known::Computed, |(a, b)| Known::Constant(a / b))
                }
                Op::Neg(a) => constant(a)?.map_or(Known::Computed, |a| Known::Constant(-a)),
                Op::Sin(a) => constant(a)?.map_or(Known::Computed, |a| {
                    Known::Constant(crate::algebra::trig::sin(a))
                }),
                Op::Cos(a) => constant(a)?.map_or(Known::Computed, |a| {
                    Known::Constant(crate::algebra::trig::cos(a))
                }),
            };
            known.push(k);
        }
        for v in &function.outputs {
            match *v {
                Value::Pre(p) if p >= prelude.len() => return Err(MachineError::Prelude(p)),
                Value::Local(l) if l >= body.len() => return Err(MachineError::Local(l)),
                _ => {}
            }
        }
        let mut t = Translation {
            function,
            prelude,
            layout,
            needed: vec![false; body.len()],
            partner: vec![None; body.len()],
            fused_away: vec![false; body.len()],
            uses: vec![0; body.len()],
            reader: vec![usize::MAX; body.len()],
            order: Vec::with_capacity(body.len()),
            last_use: vec![0; body.len()],
            known,
        };
        t.mark_needed();
        t.fuse_sin_cos();
        t.count_uses();
        t.schedule();
        t.find_last_uses();
        Ok(t)
    }

    fn computed(&self, i: usize) -> bool {
        matches!(self.known[i], Known::Computed)
    }

    /// Marks the outputs and, backwards, every computed value a needed one reads.
    fn mark_needed(&mut self) {
        for v in &self.function.outputs {
            if let Value::Local(l) = *v {
                self.needed[l] = true;
            }
        }
        for i in (0..self.function.body.len()).rev() {
            if !self.needed[i] || !self.computed(i) {
                continue;
            }
            for v in operands(&self.function.body[i]) {
                if let Value::Local(l) = v {
                    self.needed[l] = true;
                }
            }
        }
    }

    /// Pairs each needed sine with the next needed cosine of the same argument (and the
    /// other way round), to be computed together at the first of the two.
    fn fuse_sin_cos(&mut self) {
        let body = &self.function.body;
        let mut open: HashMap<(Value, bool), usize> = HashMap::new();
        for (i, op) in body.iter().enumerate() {
            if !self.needed[i] || !self.computed(i) {
                continue;
            }
            let (arg, is_sin) = match op {
                Op::Sin(a) => (*a, true),
                Op::Cos(a) => (*a, false),
                _ => continue,
            };
            if let Some(first) = open.remove(&(arg, !is_sin)) {
                self.partner[first] = Some(i);
                self.fused_away[i] = true;
            } else {
                open.entry((arg, is_sin)).or_insert(i);
            }
        }
    }

    /// Whether operation `i` is emitted: needed, computed, and not the second of a
    /// fused sine and cosine.
    fn emitted(&self, i: usize) -> bool {
        self.needed[i] && self.computed(i) && !self.fused_away[i]
    }

    /// How many emitted operations (and outputs) read each value, and for a value read
    /// once, which; a fused pair reads its argument at the first of the two.
    fn count_uses(&mut self) {
        for (i, op) in self.function.body.iter().enumerate() {
            if !self.emitted(i) {
                continue;
            }
            for v in operands(op) {
                if let Value::Local(l) = v {
                    self.uses[l] += 1;
                    self.reader[l] = i;
                }
            }
        }
        for v in &self.function.outputs {
            if let Value::Local(l) = *v {
                self.uses[l] += 2;
            }
        }
    }

    /// The emission order: the body's, except that a value read once (other than a
    /// sine or cosine) is computed just before the operation reading it, its operands in
    /// order (the first operand's own deferred values, then the second's). So a term of
    /// a sum comes right before the addition, and the two fuse into one instruction
    /// ([`Instr::fused_with`]); a sum of two deferred terms fuses through the cascade in
    /// [`Translation::emit`]. Values are never overwritten in the body, so any order that
    /// computes operands first gives the same operations on the same numbers, and the
    /// same bits.
    fn schedule(&mut self) {
        let body = &self.function.body;
        let deferred: Vec<bool> = (0..body.len())
            .map(|i| {
                self.emitted(i) && self.uses[i] == 1 && !matches!(body[i], Op::Sin(_) | Op::Cos(_))
            })
            .collect();
        let mut placed = vec![false; body.len()];
        // Depth-first, without recursion (a long sum is a long chain of values read
        // once): an operation is placed once the deferred operands it reads are.
        let roots: Vec<usize> = (0..body.len())
            .filter(|&i| self.emitted(i) && !deferred[i])
            .collect();
        let mut stack: Vec<usize> = Vec::new();
        for root in roots {
            stack.push(root);
            while let Some(&i) = stack.last() {
                let pending = operands(&body[i]).into_iter().find_map(|v| match v {
                    Value::Local(l) if deferred[l] && !placed[l] => Some(l),
                    _ => None,
                });
                match pending {
                    Some(l) => stack.push(l),
                    None => {
                        stack.pop();
                        placed[i] = true;
                        self.order.push(i);
                    }
                }
            }
        }
    }

    /// The position in the emission order of the last read of each value.
    fn find_last_uses(&mut self) {
        let body = &self.function.body;
        for (position, &i) in self.order.iter().enumerate() {
            for v in operands(&body[i]) {
                if let Value::Local(l) = v {
                    self.last_use[l] = self.last_use[l].max(position);
                }
            }
        }
        for v in &self.function.outputs {
            if let Value::Local(l) = *v {
                self.last_use[l] = usize::MAX;
            }
        }
    }

    /// What is known of an operand: a prelude value is a constant.
    fn operand(&self, v: &Value) -> Known {
        match *v {
            Value::Pre(p) => Known::Constant(self.prelude[p]),
            Value::Local(l) => self.known[l],
        }
    }

    /// Emits the instructions, assigning registers as it goes.
    fn emit(self) -> Result<Machine, MachineError> {
        let body = &self.function.body;
        let mut pool = ConstantPool::default();
        let mut register: Vec<u32> = vec![u32::MAX; body.len()];
        let mut free: Vec<u32> = Vec::new();
        let mut next = self.layout.len() as u32;
        let mut code: Vec<Instr> = Vec::new();
        // For each instruction, the value it computes (`None`: a sine and cosine, which
        // computes two), and the operations it carries out (more than one once fused).
        let mut computes: Vec<Option<usize>> = Vec::new();
        let mut terms: Vec<(u32, u32)> = Vec::new();
        let mut carries: Vec<Vec<usize>> = Vec::new();
        let mut allocate = |free: &mut Vec<u32>| {
            free.pop().unwrap_or_else(|| {
                next += 1;
                next - 1
            })
        };
        let resolve = |v: &Value, pool: &mut ConstantPool, register: &[u32]| match self.operand(v) {
            Known::Constant(x) => Operand::Constant(pool.index(x)),
            Known::Input(r) => Operand::Register(r),
            Known::Computed => match *v {
                Value::Local(l) => Operand::Register(register[l]),
                Value::Pre(_) => unreachable!("prelude values are constants"),
            },
        };
        for (position, &i) in self.order.iter().enumerate() {
            let op = &body[i];
            let ops: Vec<Operand> = operands(op)
                .iter()
                .map(|v| resolve(v, &mut pool, &register))
                .collect();
            // Registers read here for the last time are free for the result.
            let mut released: Vec<usize> = Vec::new();
            for v in operands(op) {
                if let Value::Local(l) = v {
                    if self.computed(l) && self.last_use[l] == position && !released.contains(&l) {
                        released.push(l);
                        free.push(register[l]);
                    }
                }
            }
            let d = allocate(&mut free);
            register[i] = d;
            use Operand::{Constant as K, Register as R};
            let instr = match (op, ops.as_slice()) {
                (Op::Add(..), [R(a), R(b)]) => Instr::AddRR(d, *a, *b),
                // a + b = b + a and a b = b a exactly in IEEE arithmetic.
                (Op::Add(..), [R(a), K(b)]) | (Op::Add(..), [K(b), R(a)]) => {
                    Instr::AddRK(d, *a, *b)
                }
                (Op::Sub(..), [R(a), R(b)]) => Instr::SubRR(d, *a, *b),
                (Op::Sub(..), [R(a), K(b)]) => Instr::SubRK(d, *a, *b),
                (Op::Sub(..), [K(a), R(b)]) => Instr::SubKR(d, *a, *b),
                (Op::Mul(..), [R(a), R(b)]) => Instr::MulRR(d, *a, *b),
                (Op::Mul(..), [R(a), K(b)]) | (Op::Mul(..), [K(b), R(a)]) => {
                    Instr::MulRK(d, *a, *b)
                }
                (Op::Div(..), [R(a), R(b)]) => Instr::DivRR(d, *a, *b),
                (Op::Div(..), [R(a), K(b)]) => Instr::DivRK(d, *a, *b),
                (Op::Div(..), [K(a), R(b)]) => Instr::DivKR(d, *a, *b),
                (Op::Neg(_), [R(a)]) => Instr::Neg(d, *a),
                (Op::Sin(_), [R(a)]) => match self.partner[i] {
                    Some(j) => {
                        let c = allocate(&mut free);
                        register[j] = c;
                        Instr::SinCos(d, c, *a)
                    }
                    None => Instr::Sin(d, *a),
                },
                (Op::Cos(_), [R(a)]) => match self.partner[i] {
                    Some(j) => {
                        let s = allocate(&mut free);
                        register[j] = s;
                        Instr::SinCos(s, d, *a)
                    }
                    None => Instr::Cos(d, *a),
                },
                // Operations on constants alone were folded in `Translation::new`.
                (op, ops) => unreachable!("{op:?} on {ops:?}"),
            };
            code.push(instr);
            // A sine and cosine computes two values; it fuses with what computed its
            // argument, but nothing fuses with it.
            computes.push((!matches!(instr, Instr::SinCos(..))).then_some(i));
            carries.push(vec![i]);
            // While the instruction before the last computes a value that only the last
            // reads, the value need not be stored: the two become one instruction.
            while let [.., before, last] = code[..] {
                let n = code.len();
                let Some(p) = computes[n - 2] else { break };
                if self.uses[p] != 1 || !carries[n - 1].contains(&self.reader[p]) {
                    break;
                }
                let fused = before
                    .fused_with(register[p], last)
                    .or_else(|| before.summed_with(register[p], last, &mut terms));
                let Some(fused) = fused else {
                    break;
                };
                code.pop();
                code[n - 2] = fused;
                computes[n - 2] = computes.pop().expect("one per instruction");
                let last_carries = carries.pop().expect("one per instruction");
                carries[n - 2].extend(last_carries);
            }
        }
        let outputs = self
            .function
            .outputs
            .iter()
            .map(|v| resolve(v, &mut pool, &register))
            .collect();
        Ok(Machine {
            name: self.function.name.clone(),
            layout: self.layout,
            code,
            constants: pool.values,
            terms,
            outputs,
            registers: next as usize,
        })
    }
}

/// The constants a machine reads, each distinct value (by its bits) once.
#[derive(Default)]
struct ConstantPool {
    values: Vec<f64>,
    index: HashMap<u64, u32>,
}

impl ConstantPool {
    fn index(&mut self, x: f64) -> u32 {
        let values = &mut self.values;
        *self.index.entry(x.to_bits()).or_insert_with(|| {
            values.push(x);
            (values.len() - 1) as u32
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codegen::compile::build_programs;
    use crate::mechanics::{derive, ChainSpec};

    /// Every function of chains of 1 to 4 segments, with and without joint elements,
    /// gives the reference interpreter's outputs bit for bit, at a state where no value
    /// is special (no zero angle, no zero rate).
    /// Every fused instruction is among those checked, so each of their evaluations is
    /// compared with the reference.
    #[test]
    fn machines_match_the_reference_interpreter_bit_for_bit() {
        let mut kinds = std::collections::BTreeSet::new();
        for (n, elements) in (1..=4).flat_map(|n| [(n, false), (n, true)]) {
            let spec = ChainSpec::generic(n);
            let spec = if elements {
                spec.with_elements_at_every_joint()
            } else {
                spec
            };
            let mech = derive(&spec);
            let programs = build_programs(&mech);
            let names: Vec<String> = mech
                .parameters()
                .iter()
                .map(|s| s.name.to_string())
                .collect();
            let prelude = programs.eval_prelude(&|p| {
                let k = names.iter().position(|n| n == p).expect("a parameter");
                0.9 + 0.13 * k as f64
            });
            let layout = InputLayout {
                dof: n,
                inputs: programs.inputs,
            };
            let q: Vec<f64> = (0..n).map(|i| 0.37 - 0.21 * i as f64).collect();
            let w: Vec<f64> = (0..n).map(|i| -0.73 + 0.55 * i as f64).collect();
            let u: Vec<f64> = (0..layout.inputs).map(|k| 1.7 - 0.9 * k as f64).collect();
            for f in programs.functions() {
                assert_matches_the_interpreter(f, &prelude, layout, (&q, &w, &u), &mut kinds);
            }
        }
        // What the derived chains never contain: a product of two states added to one.
        let (q0, q1, w0) = (
            Op::Input(Input::Coordinate(0)),
            Op::Input(Input::Coordinate(1)),
            Op::Input(Input::Velocity(0)),
        );
        let (l, p) = (Value::Local, Value::Pre);
        let f = Function {
            name: "product plus state".into(),
            body: vec![
                q0,
                q1,
                w0,
                Op::Mul(l(0), l(1)),
                Op::Add(l(3), l(2)),
                Op::Mul(l(4), p(0)),
            ],
            outputs: vec![l(5)],
        };
        let layout = InputLayout { dof: 2, inputs: 0 };
        let state: (&[f64], &[f64], &[f64]) = (&[0.3, -0.7], &[1.1, 0.2], &[]);
        assert_matches_the_interpreter(&f, &[1.5], layout, state, &mut kinds);
        for fused in [
            "MulRRK",
            "MulRRAdd",
            "MulRKAdd",
            "MulRRKAdd",
            "MulRRKAddK",
            "SinCosSub",
            "DivKRRKAddK",
            "MulRRKAddRRK",
            "MulRRKAddRK",
            "MulRRKAddRKAdd",
            "MulRKAddRRKAdd",
            "SumRK",
            "SumRKFrom",
        ] {
            assert!(kinds.contains(fused), "{fused} never emitted: {kinds:?}");
        }
    }

    /// Random straight-line programs, built mostly of the shapes the fusions look for
    /// (sums of scaled products, values read once or several times, sines and cosines
    /// of differences, constants on either side), give the reference interpreter's
    /// outputs bit for bit: the scheduling and fusing hold beyond the derived chains.
    #[test]
    fn random_programs_match_the_reference_interpreter_bit_for_bit() {
        // A fixed linear congruential sequence: the same programs on every run.
        let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = move |bound: usize| {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((seed >> 33) as usize) % bound
        };
        let layout = InputLayout { dof: 2, inputs: 1 };
        let prelude = [0.75, -1.25, 2.5];
        let (q, w, u) = ([0.37, -0.58], [1.3, -0.4], [0.9]);
        let mut kinds = std::collections::BTreeSet::new();
        for _ in 0..2000 {
            let mut body = vec![
                Op::Input(Input::Coordinate(0)),
                Op::Input(Input::Coordinate(1)),
                Op::Input(Input::Velocity(0)),
                Op::Input(Input::Velocity(1)),
                Op::Input(Input::Control(0)),
                Op::Const(0.5),
            ];
            let len = 6 + next(40);
            while body.len() < len {
                let n = body.len();
                // Operands mostly recent, so values are often read once.
                let pick = |next: &mut dyn FnMut(usize) -> usize| match next(8) {
                    0 => Value::Pre(next(prelude.len())),
                    1 | 2 => Value::Local(next(n)),
                    _ => Value::Local(n - 1 - next(n.min(4))),
                };
                if next(3) == 0 {
                    // A sum of terms, each a product of one or two earlier values and
                    // maybe a coefficient, as the derived functions' sums are.
                    let earlier = |next: &mut dyn FnMut(usize) -> usize| Value::Local(next(n));
                    let mut sum: Option<Value> = None;
                    for _ in 0..2 + next(5) {
                        let mut term = earlier(&mut next);
                        if next(2) == 0 {
                            body.push(Op::Mul(term, earlier(&mut next)));
                            term = Value::Local(body.len() - 1);
                        }
                        if next(3) > 0 {
                            body.push(Op::Mul(term, Value::Pre(next(prelude.len()))));
                            term = Value::Local(body.len() - 1);
                        }
                        if let Some(s) = sum {
                            let add = if next(2) == 0 {
                                Op::Add(term, s)
                            } else {
                                Op::Add(s, term)
                            };
                            body.push(add);
                            term = Value::Local(body.len() - 1);
                        }
                        sum = Some(term);
                    }
                    continue;
                }
                if next(8) == 0 {
                    // The sine and cosine of a difference of two angles.
                    body.push(Op::Sub(Value::Local(next(n)), Value::Local(next(n))));
                    body.push(Op::Sin(Value::Local(n)));
                    body.push(Op::Cos(Value::Local(n)));
                    continue;
                }
                let (a, b) = (pick(&mut next), pick(&mut next));
                body.push(match next(12) {
                    0..=2 => Op::Add(a, b),
                    3..=6 => Op::Mul(a, b),
                    7 => Op::Sub(a, b),
                    8 => Op::Div(a, b),
                    9 => Op::Neg(a),
                    10 => Op::Sin(a),
                    _ => Op::Cos(a),
                });
            }
            let outputs = (0..1 + next(3))
                .map(|_| Value::Local(body.len() - 1 - next(body.len().min(6))))
                .collect();
            let f = Function {
                name: "random".into(),
                body,
                outputs,
            };
            assert_matches_the_interpreter(&f, &prelude, layout, (&q, &w, &u), &mut kinds);
        }
        // The random programs reach the fused kinds too.
        for fused in [
            "MulRRKAdd",
            "MulRRKAddRRK",
            "SumRK",
            "SumRKFrom",
            "SinCosSub",
        ] {
            assert!(kinds.contains(fused), "{fused} never emitted: {kinds:?}");
        }
    }

    /// Translates `f` for `prelude` and `layout`, runs it twice on the same registers
    /// at (q, w, u), and asserts both runs give `Function::eval`'s outputs bit for bit
    /// (a NaN matches any NaN: its payload may follow the order of a sum's operands).
    /// Records the kinds of the instructions in `kinds`.
    fn assert_matches_the_interpreter(
        f: &Function,
        prelude: &[f64],
        layout: InputLayout,
        (q, w, u): (&[f64], &[f64], &[f64]),
        kinds: &mut std::collections::BTreeSet<String>,
    ) {
        let machine = Machine::new(f, prelude, layout).expect("a machine");
        kinds.extend(machine.code.iter().map(instruction_kind));
        let want = f.eval(prelude, &|i| match *i {
            Input::Coordinate(k) => q[k],
            Input::Velocity(k) => w[k],
            Input::Control(k) => u[k],
            ref other => panic!("{other:?}"),
        });
        let mut registers = vec![f64::NAN; machine.registers()];
        layout.load(&mut registers, q, Some(w), Some(u));
        for run in ["first", "second (no stale reads)"] {
            let mut got = vec![f64::NAN; machine.outputs()];
            machine.run(&mut registers, &mut got);
            assert_eq!(got.len(), want.len());
            for (k, (g, e)) in got.iter().zip(&want).enumerate() {
                assert!(
                    g.to_bits() == e.to_bits() || (g.is_nan() && e.is_nan()),
                    "{} output {k}, {run} run: {g} vs {e}\n{:?}\n{:#?}",
                    f.name,
                    f.body,
                    machine.code
                );
            }
        }
    }

    /// The name of an instruction's kind (`MulRRKAdd`).
    fn instruction_kind(instr: &Instr) -> String {
        let debug = format!("{instr:?}");
        debug.split('(').next().unwrap_or_default().to_string()
    }

    /// A value read once is computed next to its reader and fused with it: the paper
    /// leg's explicit accelerations, 38 operations, are 13 instructions (18 when only
    /// neighbours in the body's order were fused), and the fused program still needs no
    /// more registers than values it holds at once.
    #[test]
    fn values_read_once_are_fused_with_their_reader() {
        let mech = derive(&ChainSpec::generic(2));
        let programs = build_programs(&mech);
        let prelude = programs.eval_prelude(&|_| 1.25);
        let layout = InputLayout { dof: 2, inputs: 0 };
        let f = &programs
            .explicit
            .as_ref()
            .expect("two segments have explicit accelerations")
            .accelerations
            .function;
        let m = Machine::new(f, &prelude, layout).unwrap();
        assert_eq!(f.body.len(), 38);
        assert!(m.instructions() <= 13, "{:#?}", m.code);
        assert!(m.registers() <= 14, "{} registers", m.registers());
    }

    /// A sine and a cosine of one argument are one instruction, registers are reused,
    /// and a function of parameters only (the lengths) needs no instruction at all.
    #[test]
    fn sin_cos_is_fused_and_registers_are_reused() {
        let mech = derive(&ChainSpec::generic(3));
        let programs = build_programs(&mech);
        let prelude = programs.eval_prelude(&|_| 1.25);
        let layout = InputLayout { dof: 3, inputs: 0 };
        let f = &programs.mass_forces.function;
        let m = Machine::new(f, &prelude, layout).unwrap();
        let fused = m
            .code
            .iter()
            .filter(|i| matches!(i, Instr::SinCos(..) | Instr::SinCosSub(..)))
            .count();
        let single = m
            .code
            .iter()
            .filter(|i| matches!(i, Instr::Sin(..) | Instr::Cos(..)))
            .count();
        assert!(fused >= 1, "{:?}", m.code);
        assert_eq!(2 * fused + single, f.trig_count());
        assert!(m.registers() < f.body.len(), "{} registers", m.registers());
        let lengths = Machine::new(&programs.lengths.function, &prelude, layout).unwrap();
        assert_eq!(lengths.instructions(), 0);
        let mut out = [0.0; 3];
        lengths.run(&mut [0.0; 6], &mut out);
        assert_eq!(out, [1.25; 3]);
    }

    #[test]
    fn an_input_outside_the_layout_is_refused() {
        let f = Function {
            name: "f".into(),
            body: vec![Op::Input(Input::Momentum(0))],
            outputs: vec![Value::Local(0)],
        };
        let err = Machine::new(&f, &[], InputLayout { dof: 1, inputs: 0 }).unwrap_err();
        assert_eq!(err, MachineError::Input("Momentum(0)".into()));
        let f = Function {
            name: "f".into(),
            body: vec![Op::Input(Input::Control(0))],
            outputs: vec![Value::Pre(3)],
        };
        let err = Machine::new(&f, &[], InputLayout { dof: 1, inputs: 1 }).unwrap_err();
        assert_eq!(err, MachineError::Prelude(3));
    }
}
