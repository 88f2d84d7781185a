//! A model derived at run time: a chain known only when the program runs (a model file,
//! `limb equations --segments N`), evaluated without a compiler.
//!
//! [`RuntimeModel::new`] derives the mechanics with `model_symbolic::derive`, lowers
//! them to the straight-line programs the `limb_model!` macro would emit
//! (`model_symbolic::compile::build_programs`), evaluates the prelude once for the given
//! parameter values, and translates each function into a register machine
//! (`model_symbolic::machine`). Every method then computes what the generated code of
//! the same chain computes (`model-macros-core/src/emit/dynamics.rs`), operation for
//! operation: the explicit accelerations and Jacobian for N <= 2, a Cholesky solve of
//! M(q) theta'' = f for N >= 3 with the Jacobian from its parts,
//! d theta''/d x = M^-1 (df/dx - dM/dx theta''), and the input Jacobian M^-1 df/du.
//!
//! Evaluation allocates nothing: the registers and the linear algebra's buffers are a
//! small array on the stack, or, for a model too large for it, one scratch vector per
//! thread, grown once to the largest model the thread has run; either way parallel runs
//! sharing `&RuntimeModel` never contend.

use crate::model::chain::{
    check_chain, check_joints, ChainParameters, JointParameters, ParameterError, SegmentParameters,
};
use crate::model::driven::Driven;
use crate::model::dynamics::{Dynamics, Linearisation};
use crate::numeric::linalg::Cholesky;
use model_symbolic::calculus::evaluate;
use model_symbolic::compile::build_programs;
use model_symbolic::machine::{InputLayout, Machine, MachineError};
use model_symbolic::program::{
    ExplicitJacobianLayout, InputMatrixLayout, JacobianPartsLayout, MassForcesLayout, ModelPrograms,
};
use model_symbolic::{derive, ChainSpec, Expr, Mechanics, SymbolKind};
use std::cell::RefCell;
use std::sync::Arc;

/// Why a chain and its parameter values do not make a runtime model.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RuntimeModelError {
    /// The chain has no segments.
    #[error("model `{model}` has no segments; a chain needs at least one")]
    NoSegments {
        /// The model's name.
        model: String,
    },
    /// A parameter the chain uses has no value.
    #[error("model `{model}` uses parameter `{name}` but no value is given for it")]
    Missing {
        /// The model's name.
        model: String,
        /// The parameter's name.
        name: String,
    },
    /// A value for a parameter the chain does not use.
    #[error("a value is given for `{name}`, which model `{model}` does not use (its parameters: {known})")]
    Unknown {
        /// The model's name.
        model: String,
        /// The name given.
        name: String,
        /// The parameters the model uses, comma-separated.
        known: String,
    },
    /// A parameter given twice.
    #[error("parameter `{name}` is given twice")]
    Duplicate {
        /// The parameter's name.
        name: String,
    },
    /// A value that is not a finite number.
    #[error("parameter `{name}` = {value} is not a finite number")]
    NotFinite {
        /// The parameter's name.
        name: String,
        /// The value given.
        value: f64,
    },
    /// A segment's or joint's quantity outside its physical range (the checks of the
    /// generated models' `from_chain`).
    #[error(transparent)]
    OutOfRange(#[from] ParameterError),
    /// A program that does not fit its model (a defect of the derivation, not of the
    /// input).
    #[error("function `{function}` cannot be evaluated: {reason}")]
    Program {
        /// The function's name.
        function: String,
        /// Why.
        reason: String,
    },
}

/// A chain derived and evaluated at run time (see the module docs); `Send + Sync`, so
/// parallel runs share it by reference.
#[derive(Clone)]
pub struct RuntimeModel {
    mechanics: Arc<Mechanics>,
    values: Vec<(String, f64)>,
    machines: Arc<Machines>,
    /// For joint j, its declared name.
    joint_names: Arc<[Option<String>]>,
    lengths: Vec<f64>,
    gravity: f64,
    linearisation: Linearisation,
}

/// The translated functions and the positions of their outputs.
struct Machines {
    dof: usize,
    inputs: usize,
    input_joints: Vec<usize>,
    /// Explicit accelerations, Jacobian and input Jacobian (N <= 2).
    explicit: Option<[Machine; 3]>,
    mass_forces: Machine,
    jacobian_parts: Machine,
    kinetic_energy: Machine,
    potential_energy: Machine,
    dforces_du: Machine,
    joint_torques: Machine,
    /// The scratch each evaluation needs.
    scratch: ScratchLengths,
}

/// The scratch (values) each evaluation needs: registers and outputs, and for N >= 3
/// the Cholesky factor (N x N) and vectors of N.
#[derive(Clone, Copy, Debug, Default)]
struct ScratchLengths {
    accelerations: usize,
    state_jacobian: usize,
    input_jacobian: usize,
}

/// The registers and outputs of one machine.
fn need(machine: &Machine) -> usize {
    machine.registers() + machine.outputs()
}

impl std::fmt::Debug for RuntimeModel {
    /// The name, size, parameter values and program sizes; the derived expressions are
    /// printed through [`RuntimeModel::mechanics`] instead.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let m = &self.machines;
        let mut instructions: Vec<(&str, usize)> = Vec::new();
        for machine in m.explicit.iter().flatten().chain([
            &m.mass_forces,
            &m.jacobian_parts,
            &m.kinetic_energy,
            &m.potential_energy,
            &m.dforces_du,
            &m.joint_torques,
        ]) {
            instructions.push((machine.name(), machine.instructions()));
        }
        f.debug_struct("RuntimeModel")
            .field("name", &self.name())
            .field("dof", &m.dof)
            .field("inputs", &m.inputs)
            .field("values", &self.values)
            .field("instructions", &instructions)
            .field("scratch", &m.scratch)
            .finish()
    }
}

impl RuntimeModel {
    /// Derives `spec` and evaluates its parameter-only part for `values` (name, SI
    /// value). Every parameter symbol the chain uses needs exactly one finite value, and
    /// every value must name one of them; the segments and joints must be physical
    /// (g, L, m > 0, 0 <= C <= L, I >= m C^2 about the proximal joint, damping and
    /// stiffness >= 0).
    pub fn new(
        spec: &ChainSpec,
        values: &[(String, f64)],
    ) -> Result<RuntimeModel, RuntimeModelError> {
        if spec.segments.is_empty() {
            return Err(RuntimeModelError::NoSegments {
                model: spec.name.clone(),
            });
        }
        let mechanics = derive(spec);
        check_values(&mechanics, values)?;
        check_physical(&mechanics, values)?;
        let programs = build_programs(&mechanics);
        let prelude = programs.eval_prelude(&|p| value_of(values, p).unwrap_or(f64::NAN));
        let machines = Machines::new(&mechanics, &programs, &prelude)?;
        let constant = |function: &model_symbolic::program::Function| {
            let machine = Machine::new(function, &prelude, machines.layout())
                .map_err(|e| program_error(function.name.as_str(), e))?;
            let mut registers = vec![0.0; machine.registers()];
            let mut out = vec![0.0; machine.outputs()];
            machine.run(&mut registers, &mut out);
            Ok::<_, RuntimeModelError>(out)
        };
        let lengths = constant(&programs.lengths.function)?;
        let gravity = constant(&programs.gravity.function)?[programs.gravity.layout.value()];
        let lin = &programs.linearisation;
        let lin_out = constant(&lin.function)?;
        let n = mechanics.dof;
        let square = || (0..n).flat_map(|i| (0..n).map(move |j| (i, j)));
        let linearisation = Linearisation {
            dof: n,
            mass: square()
                .map(|(i, j)| lin_out[lin.layout.mass(i, j)])
                .collect(),
            stiffness: square()
                .map(|(i, j)| lin_out[lin.layout.stiffness(i, j)])
                .collect(),
        };
        let mut joint_names = vec![None; n];
        for joint in &mechanics.spec.joints {
            joint_names[joint.segment] = Some(joint.name.clone());
        }
        Ok(RuntimeModel {
            mechanics: Arc::new(mechanics),
            values: values.to_vec(),
            machines: Arc::new(machines),
            joint_names: joint_names.into(),
            lengths,
            gravity,
            linearisation,
        })
    }

    /// The model's name (the spec's).
    pub fn name(&self) -> &str {
        &self.mechanics.spec.name
    }

    /// The derived mechanics, for printing the equations.
    pub fn mechanics(&self) -> &Mechanics {
        &self.mechanics
    }

    /// The segments' names, proximal first.
    pub fn segment_names(&self) -> Vec<String> {
        self.mechanics
            .spec
            .segments
            .iter()
            .map(|s| s.name.clone())
            .collect()
    }

    /// The parameter values the model was built with (name, SI value), as given.
    pub fn values(&self) -> &[(String, f64)] {
        &self.values
    }
}

fn value_of(values: &[(String, f64)], name: &str) -> Option<f64> {
    values.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
}

fn program_error(function: &str, e: MachineError) -> RuntimeModelError {
    RuntimeModelError::Program {
        function: function.to_string(),
        reason: e.to_string(),
    }
}

/// Each parameter of the chain has one finite value; each value names a parameter.
fn check_values(mech: &Mechanics, values: &[(String, f64)]) -> Result<(), RuntimeModelError> {
    let model = &mech.spec.name;
    let parameters: Vec<String> = mech
        .parameters()
        .iter()
        .map(|s| s.name.to_string())
        .collect();
    for (k, (name, value)) in values.iter().enumerate() {
        if values[..k].iter().any(|(n, _)| n == name) {
            return Err(RuntimeModelError::Duplicate { name: name.clone() });
        }
        if !parameters.contains(name) {
            return Err(RuntimeModelError::Unknown {
                model: model.clone(),
                name: name.clone(),
                known: if parameters.is_empty() {
                    "none".into()
                } else {
                    parameters.join(", ")
                },
            });
        }
        if !value.is_finite() {
            return Err(RuntimeModelError::NotFinite {
                name: name.clone(),
                value: *value,
            });
        }
    }
    if let Some(name) = parameters.iter().find(|p| value_of(values, p).is_none()) {
        return Err(RuntimeModelError::Missing {
            model: model.clone(),
            name: name.clone(),
        });
    }
    Ok(())
}

/// The segments and joints evaluated at the values, through the checks the generated
/// models apply to their data (`check_chain`, `check_joints`); the moment of inertia is
/// taken about the proximal joint, whatever the spec declared it about.
fn check_physical(mech: &Mechanics, values: &[(String, f64)]) -> Result<(), RuntimeModelError> {
    let eval = |e: &Expr| {
        evaluate(e, &|s| match s.kind {
            SymbolKind::Param => value_of(values, &s.name),
            _ => None,
        })
        .unwrap_or(f64::NAN)
    };
    let spec = &mech.spec;
    let chain = ChainParameters {
        gravity: eval(&spec.gravity),
        segments: spec
            .segments
            .iter()
            .zip(&mech.joint_inertia)
            .map(|(s, inertia)| SegmentParameters {
                name: s.name.clone(),
                length: eval(&s.length),
                mass: eval(&s.mass),
                com: eval(&s.com),
                inertia: eval(inertia),
            })
            .collect(),
    };
    check_chain(&chain, spec.segments.len())?;
    let joints: Vec<JointParameters> = spec
        .joints
        .iter()
        .map(|j| {
            let or_zero = |e: &Option<Expr>| e.as_ref().map_or(0.0, eval);
            JointParameters {
                name: j.name.clone(),
                damping: or_zero(&j.damping),
                stiffness: or_zero(&j.stiffness),
                rest: or_zero(&j.rest),
            }
        })
        .collect();
    let known: Vec<&str> = spec.joints.iter().map(|j| j.name.as_str()).collect();
    check_joints(&joints, &known)?;
    Ok(())
}

impl Machines {
    fn new(
        mech: &Mechanics,
        programs: &ModelPrograms,
        prelude: &[f64],
    ) -> Result<Machines, RuntimeModelError> {
        let layout = InputLayout {
            dof: mech.dof,
            inputs: programs.inputs,
        };
        let machine = |f: &model_symbolic::program::Function| {
            Machine::new(f, prelude, layout).map_err(|e| program_error(&f.name, e))
        };
        let explicit = match &programs.explicit {
            Some(e) => Some([
                machine(&e.accelerations.function)?,
                machine(&e.jacobian.function)?,
                machine(&e.input_jacobian.function)?,
            ]),
            None => None,
        };
        let mut machines = Machines {
            dof: mech.dof,
            inputs: programs.inputs,
            input_joints: mech.input_joints.clone(),
            explicit,
            mass_forces: machine(&programs.mass_forces.function)?,
            jacobian_parts: machine(&programs.jacobian_parts.function)?,
            kinetic_energy: machine(&programs.kinetic_energy.function)?,
            potential_energy: machine(&programs.potential_energy.function)?,
            dforces_du: machine(&programs.dforces_du.function)?,
            joint_torques: machine(&programs.joint_torques.function)?,
            scratch: ScratchLengths::default(),
        };
        let n = mech.dof;
        machines.scratch = match &machines.explicit {
            Some([accelerations, jacobian, input_jacobian]) => ScratchLengths {
                accelerations: need(accelerations),
                state_jacobian: need(jacobian),
                input_jacobian: need(input_jacobian),
            },
            None => ScratchLengths {
                accelerations: need(&machines.mass_forces) + n * n + n,
                state_jacobian: need(&machines.jacobian_parts) + n * n + 4 * n,
                input_jacobian: need(&machines.mass_forces).max(need(&machines.dforces_du))
                    + n * n
                    + 2 * n,
            },
        };
        Ok(machines)
    }

    fn layout(&self) -> InputLayout {
        InputLayout {
            dof: self.dof,
            inputs: self.inputs,
        }
    }

    /// Runs `machine` at (q, w, u) (u = `None`: every input at zero), its outputs in
    /// the returned slice of `scratch` (at least [`need`] long); the rest of `scratch`
    /// is returned for the caller.
    #[inline]
    fn run<'s>(
        &self,
        machine: &Machine,
        scratch: &'s mut [f64],
        q: &[f64],
        w: Option<&[f64]>,
        u: Option<&[f64]>,
    ) -> (&'s [f64], &'s mut [f64]) {
        let (registers, rest) = scratch.split_at_mut(machine.registers());
        let (out, rest) = rest.split_at_mut(machine.outputs());
        machine.layout().load(registers, q, w, u);
        machine.run(registers, out);
        (out, rest)
    }

    /// theta'' at (q, w, u): the explicit formulas, or M theta'' = f solved by Cholesky.
    #[inline]
    fn accelerations(&self, q: &[f64], w: &[f64], u: Option<&[f64]>, acc: &mut [f64]) {
        let n = self.dof;
        match &self.explicit {
            // The outputs are theta'' in order (`PerSegmentLayout`), straight into `acc`.
            Some([accelerations, ..]) => with_scratch(accelerations.registers(), |registers| {
                accelerations.layout().load(registers, q, Some(w), u);
                accelerations.run(registers, acc);
            }),
            None => with_scratch(self.scratch.accelerations, |scratch| {
                let (out, rest) = self.run(&self.mass_forces, scratch, q, Some(w), u);
                accelerations_from_parts(n, out, rest, acc);
            }),
        }
    }

    /// The 2N x 2N state Jacobian at (q, w, u), row-major.
    fn state_jacobian(&self, q: &[f64], w: &[f64], u: Option<&[f64]>, jac: &mut [f64]) {
        let n = self.dof;
        let jac = &mut jac[..4 * n * n];
        jac.fill(0.0);
        for i in 0..n {
            jac[i * 2 * n + n + i] = 1.0;
        }
        with_scratch(self.scratch.state_jacobian, |scratch| {
            match &self.explicit {
                Some([_, jacobian, _]) => {
                    let (out, _) = self.run(jacobian, scratch, q, Some(w), u);
                    let layout = ExplicitJacobianLayout { dof: n };
                    for i in 0..n {
                        for k in 0..2 * n {
                            jac[(n + i) * 2 * n + k] = out[layout.entry(i, k)];
                        }
                    }
                }
                None => {
                    let (out, rest) = self.run(&self.jacobian_parts, scratch, q, Some(w), u);
                    jacobian_from_parts(n, out, rest, jac);
                }
            }
        })
    }

    /// The 2N x m input Jacobian at (q, w, u), row-major: the explicit d theta''/d u, or
    /// M^-1 df/du column by column.
    fn input_jacobian(&self, q: &[f64], w: &[f64], u: &[f64], jac_u: &mut [f64]) {
        let (n, m) = (self.dof, self.inputs);
        let jac_u = &mut jac_u[..2 * n * m];
        jac_u.fill(0.0);
        if m == 0 {
            return;
        }
        let layout = InputMatrixLayout { dof: n, inputs: m };
        with_scratch(self.scratch.input_jacobian, |scratch| {
            match &self.explicit {
                Some([_, _, input_jacobian]) => {
                    let (out, _) = self.run(input_jacobian, scratch, q, Some(w), Some(u));
                    for i in 0..n {
                        for k in 0..m {
                            jac_u[(n + i) * m + k] = out[layout.entry(i, k)];
                        }
                    }
                }
                None => {
                    let (registers_and_out, rest) =
                        scratch.split_at_mut(need(&self.mass_forces).max(need(&self.dforces_du)));
                    let (l, rest) = rest.split_at_mut(n * n);
                    let (y, rest) = rest.split_at_mut(n);
                    let (column, _) = rest.split_at_mut(n);
                    {
                        let (out, _) =
                            self.run(&self.mass_forces, registers_and_out, q, Some(w), Some(u));
                        let mass = MassForcesLayout { dof: n };
                        cholesky_factor(n, |i, j| out[mass.mass(i, j)], l);
                    }
                    let (out, _) =
                        self.run(&self.dforces_du, registers_and_out, q, Some(w), Some(u));
                    for k in 0..m {
                        cholesky_solve(n, l, |i| out[layout.entry(i, k)], y, column);
                        for i in 0..n {
                            jac_u[(n + i) * m + k] = column[i];
                        }
                    }
                }
            }
        })
    }

    /// The outputs of `machine` at (q, w, u) copied into `into` (at most its length).
    fn outputs_of(
        &self,
        machine: &Machine,
        q: &[f64],
        w: Option<&[f64]>,
        u: Option<&[f64]>,
        into: &mut dyn FnMut(&[f64]),
    ) {
        with_scratch(need(machine), |scratch| {
            let (out, _) = self.run(machine, scratch, q, w, u);
            into(out)
        })
    }
}

thread_local! {
    /// Each thread's scratch for evaluating runtime models (see the module docs).
    static SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` on `len` values of scratch: a stack array of the next size up if it is
/// small (zeroing a few values costs less than reaching the thread-local), else this
/// thread's scratch, grown if the thread has not yet run a model this large; re-entered
/// (`f` evaluating a model itself), on a fresh vector instead.
#[inline]
pub(crate) fn with_scratch<R>(len: usize, f: impl FnOnce(&mut [f64]) -> R) -> R {
    if len <= 16 {
        return f(&mut [0.0; 16][..len]);
    }
    if len <= 32 {
        return f(&mut [0.0; 32][..len]);
    }
    if len <= 64 {
        return f(&mut [0.0; 64][..len]);
    }
    if len <= 128 {
        return f(&mut [0.0; 128][..len]);
    }
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut scratch) => {
            if scratch.len() < len {
                scratch.resize(len, 0.0);
            }
            f(&mut scratch[..len])
        }
        Err(_) => f(&mut vec![0.0; len]),
    })
}

/// theta'' (`acc`, N) from M theta'' = f, the outputs `out` of the mass-and-forces
/// program ([`MassForcesLayout`]); `scratch` holds at least N (N + 1) numbers. Chains of
/// 3 to 6 segments take a fixed-size copy of the same solve.
#[inline]
fn accelerations_from_parts(n: usize, out: &[f64], scratch: &mut [f64], acc: &mut [f64]) {
    let layout = MassForcesLayout { dof: n };
    match n {
        3 => accelerations_fixed::<3>(out, layout, acc),
        4 => accelerations_fixed::<4>(out, layout, acc),
        5 => accelerations_fixed::<5>(out, layout, acc),
        6 => accelerations_fixed::<6>(out, layout, acc),
        _ => accelerations_any(n, out, layout, scratch, acc),
    }
}

/// [`accelerations_from_parts`] for any N, the factor and the intermediate in `scratch`.
#[inline]
fn accelerations_any(
    n: usize,
    out: &[f64],
    layout: MassForcesLayout,
    scratch: &mut [f64],
    acc: &mut [f64],
) {
    let (l, rest) = scratch.split_at_mut(n * n);
    let (y, _) = rest.split_at_mut(n);
    cholesky_factor(n, |i, j| out[layout.mass(i, j)], l);
    cholesky_solve(n, l, |i| out[layout.force(i)], y, &mut acc[..n]);
}

/// [`accelerations_any`] with N known at compile time: the generated models' own
/// [`Cholesky`] on arrays, whose loops unroll and need no bounds checks. The same
/// operations in the same order as [`cholesky_factor`] and [`cholesky_solve`], so the
/// same bits (a test below holds them to it); for the 3-segment leg with a foot the
/// right-hand side took 72 instead of 85 ns.
#[inline]
fn accelerations_fixed<const N: usize>(out: &[f64], layout: MassForcesLayout, acc: &mut [f64]) {
    let (m, f) = mass_and_forces::<N>(|i, j| out[layout.mass(i, j)], |i| out[layout.force(i)]);
    acc[..N].copy_from_slice(&Cholesky::factor(&m).solve(&f));
}

/// M's lower triangle (the rest zero) and f as arrays, from their entries `mass(i, j)`
/// (j <= i) and `force(i)`.
#[inline(always)]
fn mass_and_forces<const N: usize>(
    mass: impl Fn(usize, usize) -> f64,
    force: impl Fn(usize) -> f64,
) -> ([[f64; N]; N], [f64; N]) {
    let mut m = [[0.0; N]; N];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, entry) in row[..=i].iter_mut().enumerate() {
            *entry = mass(i, j);
        }
    }
    (m, std::array::from_fn(force))
}

/// The lower half of the 2N x 2N state Jacobian (`jac`, row-major, its upper half
/// already set) from the outputs `out` of the Jacobian-parts program
/// ([`JacobianPartsLayout`]): d theta''/d theta_k = M^-1 (df/dtheta_k - dM/dtheta_k
/// theta''), d theta''/d omega_k = M^-1 df/domega_k, one factorisation for all.
/// `scratch` holds at least N (N + 4) numbers. Chains of 3 to 6 segments take a
/// fixed-size copy of the same algebra.
#[inline]
fn jacobian_from_parts(n: usize, out: &[f64], scratch: &mut [f64], jac: &mut [f64]) {
    let layout = JacobianPartsLayout { dof: n };
    match n {
        3 => jacobian_fixed::<3>(out, layout, jac),
        4 => jacobian_fixed::<4>(out, layout, jac),
        5 => jacobian_fixed::<5>(out, layout, jac),
        6 => jacobian_fixed::<6>(out, layout, jac),
        _ => jacobian_any(n, out, layout, scratch, jac),
    }
}

/// [`jacobian_from_parts`] for any N, its vectors in `scratch`.
fn jacobian_any(
    n: usize,
    out: &[f64],
    layout: JacobianPartsLayout,
    scratch: &mut [f64],
    jac: &mut [f64],
) {
    let (l, rest) = scratch.split_at_mut(n * n);
    let (y, rest) = rest.split_at_mut(n);
    let (a, rest) = rest.split_at_mut(n);
    let (rhs, rest) = rest.split_at_mut(n);
    let (column, _) = rest.split_at_mut(n);
    cholesky_factor(n, |i, j| out[layout.mass(i, j)], l);
    cholesky_solve(n, l, |i| out[layout.force(i)], y, a);
    for k in 0..n {
        for i in 0..n {
            let mut s = out[layout.dforce_dq(i, k)];
            for j in 0..n {
                s -= out[layout.dmass_dq(k, i, j)] * a[j];
            }
            rhs[i] = s;
        }
        cholesky_solve(n, l, |i| rhs[i], y, column);
        for i in 0..n {
            jac[(n + i) * 2 * n + k] = column[i];
        }
        cholesky_solve(n, l, |i| out[layout.dforce_dw(i, k)], y, column);
        for i in 0..n {
            jac[(n + i) * 2 * n + n + k] = column[i];
        }
    }
}

/// [`jacobian_any`] with N known at compile time, as [`accelerations_fixed`] is to
/// [`accelerations_any`]: the same operations in the same order (the 3-segment leg's
/// state Jacobian took 253 instead of 310 ns).
#[inline]
fn jacobian_fixed<const N: usize>(out: &[f64], layout: JacobianPartsLayout, jac: &mut [f64]) {
    let (m, f) = mass_and_forces::<N>(|i, j| out[layout.mass(i, j)], |i| out[layout.force(i)]);
    let cholesky = Cholesky::factor(&m);
    let a = cholesky.solve(&f);
    for k in 0..N {
        let mut rhs = [0.0; N];
        for i in 0..N {
            let mut s = out[layout.dforce_dq(i, k)];
            for j in 0..N {
                s -= out[layout.dmass_dq(k, i, j)] * a[j];
            }
            rhs[i] = s;
        }
        let dq = cholesky.solve(&rhs);
        let dw = cholesky.solve(&std::array::from_fn(|i| out[layout.dforce_dw(i, k)]));
        for i in 0..N {
            jac[(N + i) * 2 * N + k] = dq[i];
            jac[(N + i) * 2 * N + N + k] = dw[i];
        }
    }
}

/// The Cholesky factor L (row-major N x N, lower triangle) of the symmetric matrix
/// whose lower-triangle entries `m(i, j)` gives, M = L L^T. The same operations in the
/// same order as the generated models' fixed-size factorisation
/// (`model-core/src/numeric/linalg.rs`), so the two agree bit for bit; a matrix that is
/// not positive definite gives NaN, which the integrators report.
#[inline]
fn cholesky_factor(n: usize, m: impl Fn(usize, usize) -> f64, l: &mut [f64]) {
    l[..n * n].fill(0.0);
    for j in 0..n {
        let mut d = m(j, j);
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        let d = d.sqrt();
        l[j * n + j] = d;
        for i in j + 1..n {
            let mut s = m(i, j);
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s / d;
        }
    }
}

/// Solves L L^T x = b for the factor of [`cholesky_factor`], `y` the intermediate.
#[inline]
fn cholesky_solve(n: usize, l: &[f64], b: impl Fn(usize) -> f64, y: &mut [f64], x: &mut [f64]) {
    for i in 0..n {
        let mut s = b(i);
        for k in 0..i {
            s -= l[i * n + k] * y[k];
        }
        y[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = y[i];
        for k in i + 1..n {
            s -= l[k * n + i] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
}

impl Dynamics for RuntimeModel {
    fn dof(&self) -> usize {
        self.machines.dof
    }

    #[inline]
    fn accelerations(&self, q: &[f64], w: &[f64], acc: &mut [f64]) {
        self.machines.accelerations(q, w, None, acc)
    }

    fn state_jacobian(&self, q: &[f64], w: &[f64], jac: &mut [f64]) {
        self.machines.state_jacobian(q, w, None, jac)
    }

    fn mass_matrix(&self, q: &[f64], mass: &mut [f64]) {
        let m = &self.machines;
        let n = m.dof;
        let layout = MassForcesLayout { dof: n };
        m.outputs_of(&m.mass_forces, q, None, None, &mut |out| {
            for i in 0..n {
                for j in 0..n {
                    mass[i * n + j] = out[layout.mass(i, j)];
                }
            }
        })
    }

    fn forces(&self, q: &[f64], w: &[f64], forces: &mut [f64]) {
        let m = &self.machines;
        let layout = MassForcesLayout { dof: m.dof };
        m.outputs_of(&m.mass_forces, q, Some(w), None, &mut |out| {
            for (i, f) in forces[..layout.dof].iter_mut().enumerate() {
                *f = out[layout.force(i)];
            }
        })
    }

    fn kinetic_energy(&self, q: &[f64], w: &[f64]) -> f64 {
        let m = &self.machines;
        let mut value = f64::NAN;
        m.outputs_of(&m.kinetic_energy, q, Some(w), None, &mut |out| {
            value = out[0]
        });
        value
    }

    fn potential_energy(&self, q: &[f64]) -> f64 {
        let m = &self.machines;
        let mut value = f64::NAN;
        m.outputs_of(&m.potential_energy, q, None, None, &mut |out| {
            value = out[0]
        });
        value
    }

    fn segment_lengths(&self, lengths: &mut [f64]) {
        lengths[..self.lengths.len()].copy_from_slice(&self.lengths);
    }

    fn linearisation(&self) -> Linearisation {
        self.linearisation.clone()
    }

    fn gravity(&self) -> f64 {
        self.gravity
    }
}

impl Driven for RuntimeModel {
    fn inputs(&self) -> usize {
        self.machines.inputs
    }

    fn input_joint(&self, k: usize) -> usize {
        self.machines.input_joints[k]
    }

    fn joint_name(&self, j: usize) -> Option<&str> {
        self.joint_names[j].as_deref()
    }

    #[inline]
    fn driven_accelerations(&self, q: &[f64], w: &[f64], u: &[f64], acc: &mut [f64]) {
        self.machines.accelerations(q, w, Some(u), acc)
    }

    fn driven_jacobians(
        &self,
        q: &[f64],
        w: &[f64],
        u: &[f64],
        jac_x: &mut [f64],
        jac_u: &mut [f64],
    ) {
        self.machines.state_jacobian(q, w, Some(u), jac_x);
        self.machines.input_jacobian(q, w, u, jac_u);
    }

    fn joint_torques(&self, q: &[f64], w: &[f64], u: &[f64], tau: &mut [f64]) {
        let m = &self.machines;
        let n = m.dof;
        m.outputs_of(&m.joint_torques, q, Some(w), Some(u), &mut |out| {
            tau[..n].copy_from_slice(&out[..n])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform numbers in [-1, 1) from a fixed seed (xorshift64).
    struct Numbers(u64);

    impl Numbers {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// `len` outputs of a mass-and-forces or Jacobian-parts program: every entry
    /// random, then M (N x N at offset 0 in both layouts) replaced by A A^T + N I, which
    /// is positive definite as a mass matrix is.
    fn outputs(n: usize, len: usize, numbers: &mut Numbers) -> Vec<f64> {
        let mut out: Vec<f64> = (0..len).map(|_| 10.0 * numbers.next()).collect();
        let a: Vec<f64> = (0..n * n).map(|_| numbers.next()).collect();
        for i in 0..n {
            for j in 0..n {
                let aat: f64 = (0..n).map(|k| a[i * n + k] * a[j * n + k]).sum();
                out[i * n + j] = aat + if i == j { n as f64 } else { 0.0 };
            }
        }
        out
    }

    #[test]
    fn fixed_size_solves_are_the_general_ones_bit_for_bit() {
        let mut numbers = Numbers(0x9e37_79b9_7f4a_7c15);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for n in 3..=6 {
            for _ in 0..50 {
                let mut scratch = vec![0.0; n * (n + 4)];

                let out = outputs(n, MassForcesLayout { dof: n }.len(), &mut numbers);
                let (mut fixed, mut any) = (vec![f64::NAN; n], vec![f64::NAN; n]);
                accelerations_from_parts(n, &out, &mut scratch, &mut fixed);
                accelerations_any(n, &out, MassForcesLayout { dof: n }, &mut scratch, &mut any);
                assert!(fixed.iter().all(|x| x.is_finite()), "N = {n}: {fixed:?}");
                assert_eq!(bits(&fixed), bits(&any), "accelerations, N = {n}");

                let layout = JacobianPartsLayout { dof: n };
                let out = outputs(n, layout.len(), &mut numbers);
                let (mut fixed, mut any) = (vec![f64::NAN; 4 * n * n], vec![f64::NAN; 4 * n * n]);
                jacobian_from_parts(n, &out, &mut scratch, &mut fixed);
                jacobian_any(n, &out, layout, &mut scratch, &mut any);
                let lower = 2 * n * n..;
                assert!(
                    fixed[lower.clone()].iter().all(|x| x.is_finite()),
                    "N = {n}"
                );
                assert_eq!(
                    bits(&fixed[lower.clone()]),
                    bits(&any[lower]),
                    "Jacobian, N = {n}"
                );
            }
        }
    }
}
