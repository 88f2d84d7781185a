//! Straight-line programs: the types the symbolic side hands to code generation.
//!
//! A model's programs ([`ModelPrograms`]) share one *prelude*, the values that depend on
//! parameters only (computed once when a model is built), and consist of named
//! *functions* (accelerations, Jacobian, energies, ...) whose bodies are lists of
//! operations, each operand a prelude value or an earlier body value. Each function's
//! outputs sit at positions given by its *layout* ([`MassForcesLayout`], ...), so a
//! reader of the outputs names what it wants (`layout.mass(i, j)`) instead of computing
//! offsets. [`crate::codegen::compile::build_programs`] builds them, [`crate::codegen::interpret`] runs them,
//! and the `limb_model!` macro turns them into Rust.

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
    /// Torque input u_k (N m).
    Control(usize),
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

/// A function with the layout of its outputs.
#[derive(Clone, Debug)]
pub struct Program<L> {
    /// The function's body and outputs.
    pub function: Function,
    /// Where each quantity sits among the outputs.
    pub layout: L,
}

/// One output: a scalar (an energy, g).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScalarLayout;

impl ScalarLayout {
    /// The position of the value.
    pub fn value(&self) -> usize {
        0
    }

    /// Number of outputs.
    pub fn len(&self) -> usize {
        1
    }

    /// Never empty.
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// N outputs, one per segment (theta''_i, L_i).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PerSegmentLayout {
    /// N.
    pub dof: usize,
}

impl PerSegmentLayout {
    /// The position of segment i's value (0-based).
    pub fn segment(&self, i: usize) -> usize {
        assert!(i < self.dof, "segment {i} of {}", self.dof);
        i
    }

    /// Number of outputs.
    pub fn len(&self) -> usize {
        self.dof
    }

    /// True for a chain without segments.
    pub fn is_empty(&self) -> bool {
        self.dof == 0
    }
}

/// The explicit Jacobian d theta''_i / d x_k, x = (theta_1..theta_N, omega_1..omega_N):
/// N rows of 2N entries, row-major.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExplicitJacobianLayout {
    /// N.
    pub dof: usize,
}

impl ExplicitJacobianLayout {
    /// The position of d theta''_i / d x_k (k < 2N).
    pub fn entry(&self, i: usize, k: usize) -> usize {
        let n = self.dof;
        assert!(i < n && k < 2 * n, "entry ({i}, {k}) of {n} x {}", 2 * n);
        i * 2 * n + k
    }

    /// Number of outputs, 2 N^2.
    pub fn len(&self) -> usize {
        2 * self.dof * self.dof
    }

    /// True for a chain without segments.
    pub fn is_empty(&self) -> bool {
        self.dof == 0
    }
}

/// M(q) (N x N, row-major), then f(q, omega) (N): the two sides of M theta'' = f.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MassForcesLayout {
    /// N.
    pub dof: usize,
}

impl MassForcesLayout {
    /// The position of M_ij.
    pub fn mass(&self, i: usize, j: usize) -> usize {
        let n = self.dof;
        assert!(i < n && j < n, "mass entry ({i}, {j}) of {n} x {n}");
        i * n + j
    }

    /// The position of f_i.
    pub fn force(&self, i: usize) -> usize {
        let n = self.dof;
        assert!(i < n, "force {i} of {n}");
        n * n + i
    }

    /// Number of outputs, N^2 + N.
    pub fn len(&self) -> usize {
        self.dof * self.dof + self.dof
    }

    /// True for a chain without segments.
    pub fn is_empty(&self) -> bool {
        self.dof == 0
    }
}

/// The parts of the Jacobian for any N, from which d theta'' / d x = M^-1 (df/dx - dM/dx
/// theta''): M (N x N), f (N), df_i/dtheta_k (N x N), df_i/domega_k (N x N), then
/// dM_ij/dtheta_k (N x N for each k = 1..N); all row-major.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JacobianPartsLayout {
    /// N.
    pub dof: usize,
}

impl JacobianPartsLayout {
    fn check(&self, what: &str, indices: &[usize]) {
        let n = self.dof;
        assert!(
            indices.iter().all(|&i| i < n),
            "{what} {indices:?} with N = {n}"
        );
    }

    /// The position of M_ij.
    pub fn mass(&self, i: usize, j: usize) -> usize {
        self.check("mass", &[i, j]);
        i * self.dof + j
    }

    /// The position of f_i.
    pub fn force(&self, i: usize) -> usize {
        self.check("force", &[i]);
        let n = self.dof;
        n * n + i
    }

    /// The position of d f_i / d theta_k.
    pub fn dforce_dq(&self, i: usize, k: usize) -> usize {
        self.check("dforce_dq", &[i, k]);
        let n = self.dof;
        n * n + n + i * n + k
    }

    /// The position of d f_i / d omega_k.
    pub fn dforce_dw(&self, i: usize, k: usize) -> usize {
        self.check("dforce_dw", &[i, k]);
        let n = self.dof;
        2 * n * n + n + i * n + k
    }

    /// The position of d M_ij / d theta_k.
    pub fn dmass_dq(&self, k: usize, i: usize, j: usize) -> usize {
        self.check("dmass_dq", &[k, i, j]);
        let n = self.dof;
        3 * n * n + n + k * n * n + i * n + j
    }

    /// Number of outputs, N^3 + 3 N^2 + N.
    pub fn len(&self) -> usize {
        let n = self.dof;
        n * n * n + 3 * n * n + n
    }

    /// True for a chain without segments.
    pub fn is_empty(&self) -> bool {
        self.dof == 0
    }
}

/// The linearisation about the hanging rest position (paper Eq. 33-34): M(0) (N x N)
/// then K (N x N), both row-major.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LinearisationLayout {
    /// N.
    pub dof: usize,
}

impl LinearisationLayout {
    /// The position of M(0)_ij.
    pub fn mass(&self, i: usize, j: usize) -> usize {
        let n = self.dof;
        assert!(i < n && j < n, "mass entry ({i}, {j}) of {n} x {n}");
        i * n + j
    }

    /// The position of K_ij.
    pub fn stiffness(&self, i: usize, j: usize) -> usize {
        let n = self.dof;
        assert!(i < n && j < n, "stiffness entry ({i}, {j}) of {n} x {n}");
        n * n + i * n + j
    }

    /// Number of outputs, 2 N^2.
    pub fn len(&self) -> usize {
        2 * self.dof * self.dof
    }

    /// True for a chain without segments.
    pub fn is_empty(&self) -> bool {
        self.dof == 0
    }
}

/// An N x m matrix with a column per torque input, row-major: d theta''_i / d u_k
/// (explicit) or d f_i / d u_k.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InputMatrixLayout {
    /// N.
    pub dof: usize,
    /// The number m of torque inputs.
    pub inputs: usize,
}

impl InputMatrixLayout {
    /// The position of entry (i, k): row i (segment), column k (input).
    pub fn entry(&self, i: usize, k: usize) -> usize {
        assert!(
            i < self.dof && k < self.inputs,
            "entry ({i}, {k}) of {} x {}",
            self.dof,
            self.inputs
        );
        i * self.inputs + k
    }

    /// Number of outputs, N m.
    pub fn len(&self) -> usize {
        self.dof * self.inputs
    }

    /// True without inputs.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The explicit formulas, built for chains of up to
/// [`crate::codegen::compile::MAX_EXPLICIT_DOF`] segments.
#[derive(Clone, Debug)]
pub struct ExplicitPrograms {
    /// theta''_1..N (paper Eq. 30-31 for N = 2).
    pub accelerations: Program<PerSegmentLayout>,
    /// d theta'' / d x.
    pub jacobian: Program<ExplicitJacobianLayout>,
    /// d theta'' / d u (no columns without inputs).
    pub input_jacobian: Program<InputMatrixLayout>,
}

/// Everything a generated model computes, each function under its own name.
#[derive(Clone, Debug)]
pub struct ModelPrograms {
    /// Number of segments N.
    pub dof: usize,
    /// Parameter-only values, computed once per parameter set; shared by all functions.
    pub prelude: Vec<Op>,
    /// Explicit accelerations and Jacobian; `None` for longer chains, whose
    /// accelerations solve M theta'' = f.
    pub explicit: Option<ExplicitPrograms>,
    /// M(q) and f(q, omega).
    pub mass_forces: Program<MassForcesLayout>,
    /// The parts of the Jacobian for any N.
    pub jacobian_parts: Program<JacobianPartsLayout>,
    /// K(q, omega) (J).
    pub kinetic_energy: Program<ScalarLayout>,
    /// V(q) (J).
    pub potential_energy: Program<ScalarLayout>,
    /// M(0) and K; parameter-only, so all its values are in the prelude.
    pub linearisation: Program<LinearisationLayout>,
    /// L_1..L_N (m); prelude values.
    pub lengths: Program<PerSegmentLayout>,
    /// g (m/s^2); a prelude value.
    pub gravity: Program<ScalarLayout>,
    /// The number m of torque inputs.
    pub inputs: usize,
    /// d f / d u, for any N (no columns without inputs).
    pub dforces_du: Program<InputMatrixLayout>,
    /// Each joint's total torque tau_j (N m; zero at a free hinge).
    pub joint_torques: Program<PerSegmentLayout>,
}

impl ModelPrograms {
    /// All functions, in the order they were built.
    pub fn functions(&self) -> Vec<&Function> {
        let mut all = Vec::new();
        if let Some(e) = &self.explicit {
            all.push(&e.accelerations.function);
            all.push(&e.jacobian.function);
        }
        all.extend([
            &self.mass_forces.function,
            &self.jacobian_parts.function,
            &self.kinetic_energy.function,
            &self.potential_energy.function,
            &self.linearisation.function,
            &self.lengths.function,
            &self.gravity.function,
        ]);
        if let Some(e) = &self.explicit {
            all.push(&e.input_jacobian.function);
        }
        all.extend([&self.dforces_du.function, &self.joint_torques.function]);
        all
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every position of a layout is used exactly once and lies below its length.
    fn assert_bijective(len: usize, positions: impl IntoIterator<Item = usize>) {
        let mut seen = vec![false; len];
        for p in positions {
            assert!(p < len, "position {p} beyond {len}");
            assert!(!seen[p], "position {p} used twice");
            seen[p] = true;
        }
        assert!(seen.iter().all(|s| *s), "a position is unused");
    }

    #[test]
    fn layouts_cover_their_outputs_once() {
        for n in 1..=4 {
            let mf = MassForcesLayout { dof: n };
            assert_bijective(
                mf.len(),
                (0..n)
                    .flat_map(|i| (0..n).map(move |j| mf.mass(i, j)))
                    .chain((0..n).map(|i| mf.force(i))),
            );
            let jp = JacobianPartsLayout { dof: n };
            let pairs = move || (0..n).flat_map(move |i| (0..n).map(move |k| (i, k)));
            assert_bijective(
                jp.len(),
                pairs()
                    .map(|(i, j)| jp.mass(i, j))
                    .chain((0..n).map(|i| jp.force(i)))
                    .chain(pairs().map(|(i, k)| jp.dforce_dq(i, k)))
                    .chain(pairs().map(|(i, k)| jp.dforce_dw(i, k)))
                    .chain((0..n).flat_map(|k| pairs().map(move |(i, j)| jp.dmass_dq(k, i, j)))),
            );
            let jac = ExplicitJacobianLayout { dof: n };
            assert_bijective(
                jac.len(),
                (0..n).flat_map(|i| (0..2 * n).map(move |k| jac.entry(i, k))),
            );
            let lin = LinearisationLayout { dof: n };
            assert_bijective(
                lin.len(),
                pairs()
                    .map(|(i, j)| lin.mass(i, j))
                    .chain(pairs().map(|(i, j)| lin.stiffness(i, j))),
            );
            let seg = PerSegmentLayout { dof: n };
            assert_bijective(seg.len(), (0..n).map(|i| seg.segment(i)));
            for m in 0..=n {
                let inp = InputMatrixLayout { dof: n, inputs: m };
                assert_bijective(
                    inp.len(),
                    (0..n).flat_map(|i| (0..m).map(move |k| inp.entry(i, k))),
                );
            }
        }
        assert_bijective(ScalarLayout.len(), [ScalarLayout.value()]);
    }

    #[test]
    #[should_panic(expected = "force 2 of 2")]
    fn a_position_outside_the_layout_is_refused() {
        MassForcesLayout { dof: 2 }.force(2);
    }
}
