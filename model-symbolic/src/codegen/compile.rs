//! From derived mechanics to the [`ModelPrograms`] a generated model runs.
//!
//! Each function's outputs are lowered in the order of its layout (see
//! [`crate::codegen::program`]); the functions are lowered in a fixed order (explicit
//! accelerations and Jacobian, mass and forces, Jacobian parts, energies,
//! linearisation, lengths, gravity), which fixes the numbering of the shared prelude and
//! so the generated code, operation for operation.

use crate::algebra::expr::{Expr, Symbol};
use crate::codegen::lower::Lowering;
use crate::codegen::program::{
    ExplicitJacobianLayout, ExplicitPrograms, Function, InputMatrixLayout, JacobianPartsLayout,
    LinearisationLayout, MassForcesLayout, ModelPrograms, PerSegmentLayout, Program, ScalarLayout,
};
use crate::mechanics::Mechanics;
use std::collections::HashMap;

/// The number of segments up to which accelerations are generated in explicit form.
pub const MAX_EXPLICIT_DOF: usize = 2;

/// Builds the programs of all functions of a model.
///
/// The functions are lowered one after another against one shared prelude, in this
/// order, which numbers the prelude and so fixes the generated code.
pub fn build_programs(mech: &Mechanics) -> ModelPrograms {
    let mut compiler = Compiler::new(mech);
    let explicit_parts = compiler.explicit();
    let mass_forces = compiler.mass_forces();
    let jacobian_parts = compiler.jacobian_parts();
    let kinetic_energy = compiler.scalar("kinetic_energy", &mech.kinetic);
    let potential_energy = compiler.scalar("potential_energy", &mech.potential);
    let linearisation = compiler.linearisation();
    let lengths = compiler.lengths();
    let gravity = compiler.scalar("gravity", &mech.spec.gravity);
    // Lowered last, so that a model without joint elements numbers its prelude (and so
    // its code) exactly as before they existed.
    let explicit = explicit_parts.map(|(accelerations, jacobian)| ExplicitPrograms {
        accelerations,
        jacobian,
        input_jacobian: compiler.input_matrix(
            "input_jacobian",
            mech.input_jacobian_explicit
                .as_ref()
                .expect("an explicit input Jacobian with the explicit accelerations"),
        ),
    });
    let dforces_du = compiler.input_matrix("dforces_du", &mech.dforces_du);
    let joint_torques = compiler.per_segment("joint_torques", &mech.joint_torques);
    ModelPrograms {
        dof: mech.dof,
        prelude: compiler.lowering.into_prelude(),
        explicit,
        mass_forces,
        jacobian_parts,
        kinetic_energy,
        potential_energy,
        linearisation,
        lengths,
        gravity,
        inputs: mech.inputs.len(),
        dforces_du,
        joint_torques,
    }
}

/// The lowering of one model's functions: the mechanics, the definitions of its derived
/// symbols (Delta0) and the shared prelude so far.
struct Compiler<'m> {
    mech: &'m Mechanics,
    defs: HashMap<Symbol, Expr>,
    lowering: Lowering,
}

impl<'m> Compiler<'m> {
    fn new(mech: &'m Mechanics) -> Self {
        Compiler {
            mech,
            defs: mech.definitions(),
            lowering: Lowering::new(),
        }
    }

    /// Lowers `entries` (each with its position) as the outputs of the function `name`,
    /// whose layout has `len` positions, in the order of the positions.
    fn function<'e>(
        &mut self,
        name: &str,
        len: usize,
        entries: impl IntoIterator<Item = (usize, &'e Expr)>,
    ) -> Function {
        let mut slots: Vec<Option<&Expr>> = vec![None; len];
        for (at, e) in entries {
            assert!(slots[at].is_none(), "output {at} given twice");
            slots[at] = Some(e);
        }
        let mut f = self.lowering.function(name, &self.defs);
        for (at, e) in slots.into_iter().enumerate() {
            f.output(e.unwrap_or_else(|| panic!("output {at} not given")));
        }
        f.finish()
    }

    /// theta'' and its Jacobian block in explicit form, for chains of up to
    /// [`MAX_EXPLICIT_DOF`] segments.
    fn explicit(&mut self) -> Option<(Program<PerSegmentLayout>, Program<ExplicitJacobianLayout>)> {
        let mech = self.mech;
        let n = mech.dof;
        let (Some(acc), Some(jac)) = (&mech.explicit_accelerations, &mech.jacobian_explicit) else {
            return None;
        };
        if n > MAX_EXPLICIT_DOF {
            return None;
        }
        let layout = PerSegmentLayout { dof: n };
        let function = self.function(
            "accelerations",
            layout.len(),
            (0..n).map(|i| (layout.segment(i), &acc[i])),
        );
        let accelerations = Program { function, layout };
        let layout = ExplicitJacobianLayout { dof: n };
        let function = self.function(
            "jacobian",
            layout.len(),
            (0..n).flat_map(|i| (0..2 * n).map(move |k| (layout.entry(i, k), &jac[i][k]))),
        );
        let jacobian = Program { function, layout };
        Some((accelerations, jacobian))
    }

    /// An N x m matrix with a column per input (`rows[i][k]`).
    fn input_matrix(&mut self, name: &str, rows: &[Vec<Expr>]) -> Program<InputMatrixLayout> {
        let layout = InputMatrixLayout {
            dof: self.mech.dof,
            inputs: self.mech.inputs.len(),
        };
        let function = self.function(
            name,
            layout.len(),
            (0..layout.dof)
                .flat_map(|i| (0..layout.inputs).map(move |k| (i, k)))
                .map(|(i, k)| (layout.entry(i, k), &rows[i][k])),
        );
        Program { function, layout }
    }

    /// One value per segment (or per joint).
    fn per_segment(&mut self, name: &str, values: &[Expr]) -> Program<PerSegmentLayout> {
        let layout = PerSegmentLayout { dof: self.mech.dof };
        let function = self.function(
            name,
            layout.len(),
            values
                .iter()
                .enumerate()
                .map(|(i, e)| (layout.segment(i), e)),
        );
        Program { function, layout }
    }

    /// M (row-major) and f.
    fn mass_forces(&mut self) -> Program<MassForcesLayout> {
        let mech = self.mech;
        let n = mech.dof;
        let layout = MassForcesLayout { dof: n };
        let function = self.function(
            "mass_forces",
            layout.len(),
            square(n)
                .map(|(i, j)| (layout.mass(i, j), &mech.mass_matrix[i][j]))
                .chain((0..n).map(|i| (layout.force(i), &mech.forces[i]))),
        );
        Program { function, layout }
    }

    /// M, f, df/dtheta, df/domega and dM/dtheta: what the Jacobian is solved from.
    fn jacobian_parts(&mut self) -> Program<JacobianPartsLayout> {
        let mech = self.mech;
        let n = mech.dof;
        let layout = JacobianPartsLayout { dof: n };
        let function = self.function(
            "jacobian_parts",
            layout.len(),
            square(n)
                .map(|(i, j)| (layout.mass(i, j), &mech.mass_matrix[i][j]))
                .chain((0..n).map(|i| (layout.force(i), &mech.forces[i])))
                .chain(square(n).map(|(i, k)| (layout.dforce_dq(i, k), &mech.dforces_dq[i][k])))
                .chain(square(n).map(|(i, k)| (layout.dforce_dw(i, k), &mech.dforces_dw[i][k])))
                .chain((0..n).flat_map(|k| {
                    square(n).map(move |(i, j)| (layout.dmass_dq(k, i, j), &mech.dmass_dq[k][i][j]))
                })),
        );
        Program { function, layout }
    }

    /// A function of one value.
    fn scalar(&mut self, name: &str, e: &Expr) -> Program<ScalarLayout> {
        Program {
            function: self.function(name, 1, [(ScalarLayout.value(), e)]),
            layout: ScalarLayout,
        }
    }

    /// M(0) and the stiffness at rest.
    fn linearisation(&mut self) -> Program<LinearisationLayout> {
        let mech = self.mech;
        let n = mech.dof;
        let layout = LinearisationLayout { dof: n };
        let function = self.function(
            "linearisation",
            layout.len(),
            square(n)
                .map(|(i, j)| (layout.mass(i, j), &mech.linear_mass[i][j]))
                .chain(
                    square(n).map(|(i, j)| (layout.stiffness(i, j), &mech.linear_stiffness[i][j])),
                ),
        );
        Program { function, layout }
    }

    /// The segments' lengths.
    fn lengths(&mut self) -> Program<PerSegmentLayout> {
        let mech = self.mech;
        let layout = PerSegmentLayout { dof: mech.dof };
        let function = self.function(
            "lengths",
            layout.len(),
            mech.spec
                .segments
                .iter()
                .enumerate()
                .map(|(i, s)| (layout.segment(i), &s.length)),
        );
        Program { function, layout }
    }
}

/// All (i, j) with i, j < n, row by row.
fn square(n: usize) -> impl Iterator<Item = (usize, usize)> + Clone {
    (0..n).flat_map(move |i| (0..n).map(move |j| (i, j)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algebra::calculus::evaluate;
    use crate::algebra::expr::{Symbol, SymbolKind};
    use crate::codegen::program::Input;
    use crate::mechanics::{derive, ChainSpec};

    /// Parameter values 1.1, 1.2, ... by first appearance, and a fixed state.
    struct Point {
        params: Vec<(String, f64)>,
        q: Vec<f64>,
        w: Vec<f64>,
    }

    impl Point {
        fn new(mech: &Mechanics) -> Self {
            let params = mech
                .parameters()
                .iter()
                .enumerate()
                .map(|(k, s)| (s.name.to_string(), 1.1 + 0.1 * k as f64))
                .collect();
            let n = mech.dof;
            Point {
                params,
                q: (0..n).map(|i| 0.3 - 0.2 * i as f64).collect(),
                w: (0..n).map(|i| -0.7 + 0.5 * i as f64).collect(),
            }
        }

        fn param(&self, name: &str) -> f64 {
            self.params
                .iter()
                .find(|(p, _)| p == name)
                .expect("a parameter")
                .1
        }

        /// An expression's value, straight from the symbolic tree.
        fn expr(&self, mech: &Mechanics, e: &Expr) -> f64 {
            let defs = mech.definitions();
            fn value(
                p: &Point,
                defs: &std::collections::HashMap<Symbol, Expr>,
                s: &Symbol,
            ) -> Option<f64> {
                match s.kind {
                    SymbolKind::Param => Some(p.param(&s.name)),
                    SymbolKind::Coordinate => Some(p.q[s.index]),
                    SymbolKind::Velocity => Some(p.w[s.index]),
                    SymbolKind::Derived => evaluate(defs.get(s)?, &|t| value(p, defs, t)).ok(),
                    SymbolKind::Input => Some(2.5 - 1.5 * s.index as f64),
                    _ => None,
                }
            }
            evaluate(e, &|s| value(self, &defs, s)).expect("a value")
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
    }

    /// Every named output of the interpreted programs equals the expression it stands
    /// for, evaluated from the symbolic tree: the layouts say where each quantity is.
    #[test]
    fn each_layout_position_holds_its_quantity() {
        for (n, elements) in (1..=3).flat_map(|n| [(n, false), (n, true)]) {
            let spec = ChainSpec::generic(n);
            let spec = if elements {
                spec.with_elements_at_every_joint()
            } else {
                spec
            };
            let mech = derive(&spec);
            let u: Vec<f64> = (0..mech.inputs.len())
                .map(|k| 2.5 - 1.5 * k as f64)
                .collect();
            let programs = build_programs(&mech);
            let point = Point::new(&mech);
            let prelude = programs.eval_prelude(&|p| point.param(p));
            let input = |i: &Input| match i {
                Input::Coordinate(k) => point.q[*k],
                Input::Velocity(k) => point.w[*k],
                Input::Control(k) => u[*k],
                other => panic!("unexpected input {other:?}"),
            };
            let check = |what: &str, got: f64, e: &Expr| {
                let want = point.expr(&mech, e);
                assert!(close(got, want), "N = {n}, {what}: {got} vs {want}");
            };

            assert_eq!(programs.explicit.is_some(), n <= MAX_EXPLICIT_DOF);
            if let Some(ex) = &programs.explicit {
                let acc = ex.accelerations.function.eval(&prelude, &input);
                let jac = ex.jacobian.function.eval(&prelude, &input);
                for i in 0..n {
                    let a = &mech.explicit_accelerations.as_ref().unwrap()[i];
                    check("theta''", acc[ex.accelerations.layout.segment(i)], a);
                    for k in 0..2 * n {
                        let e = &mech.jacobian_explicit.as_ref().unwrap()[i][k];
                        check("jacobian", jac[ex.jacobian.layout.entry(i, k)], e);
                    }
                }
            }
            let mf = programs.mass_forces.function.eval(&prelude, &input);
            let jp = programs.jacobian_parts.function.eval(&prelude, &input);
            let lin = programs.linearisation.function.eval(&prelude, &input);
            let (l_mf, l_jp, l_lin) = (
                programs.mass_forces.layout,
                programs.jacobian_parts.layout,
                programs.linearisation.layout,
            );
            assert_eq!(
                (mf.len(), jp.len(), lin.len()),
                (l_mf.len(), l_jp.len(), l_lin.len())
            );
            for (i, j) in square(n) {
                check("M", mf[l_mf.mass(i, j)], &mech.mass_matrix[i][j]);
                check("M (parts)", jp[l_jp.mass(i, j)], &mech.mass_matrix[i][j]);
                check("df/dq", jp[l_jp.dforce_dq(i, j)], &mech.dforces_dq[i][j]);
                check("df/dw", jp[l_jp.dforce_dw(i, j)], &mech.dforces_dw[i][j]);
                check("M(0)", lin[l_lin.mass(i, j)], &mech.linear_mass[i][j]);
                check(
                    "K",
                    lin[l_lin.stiffness(i, j)],
                    &mech.linear_stiffness[i][j],
                );
                for k in 0..n {
                    check("dM/dq", jp[l_jp.dmass_dq(k, i, j)], &mech.dmass_dq[k][i][j]);
                }
            }
            for i in 0..n {
                check("f", mf[l_mf.force(i)], &mech.forces[i]);
                check("f (parts)", jp[l_jp.force(i)], &mech.forces[i]);
            }
            let ke = programs.kinetic_energy.function.eval(&prelude, &input);
            check(
                "K",
                ke[programs.kinetic_energy.layout.value()],
                &mech.kinetic,
            );
            let pe = programs.potential_energy.function.eval(&prelude, &input);
            check(
                "V",
                pe[programs.potential_energy.layout.value()],
                &mech.potential,
            );
            let lengths = programs.lengths.function.eval(&prelude, &input);
            for (i, s) in mech.spec.segments.iter().enumerate() {
                check("L", lengths[programs.lengths.layout.segment(i)], &s.length);
            }
            let g = programs.gravity.function.eval(&prelude, &input);
            check("g", g[programs.gravity.layout.value()], &mech.spec.gravity);

            assert_eq!(programs.inputs, if elements { n } else { 0 });
            let du = programs.dforces_du.function.eval(&prelude, &input);
            let torques = programs.joint_torques.function.eval(&prelude, &input);
            for i in 0..n {
                let tau = &mech.joint_torques[i];
                check(
                    "tau",
                    torques[programs.joint_torques.layout.segment(i)],
                    tau,
                );
                for k in 0..programs.inputs {
                    let at = programs.dforces_du.layout.entry(i, k);
                    check("df/du", du[at], &mech.dforces_du[i][k]);
                    // Q_i = tau_i - tau_{i+1}: +1 for the joint's own input, -1 for the next.
                    let want = if k == i {
                        1.0
                    } else if k == i + 1 {
                        -1.0
                    } else {
                        0.0
                    };
                    assert_eq!(du[at], want, "N = {n}, df{i}/du{k}");
                }
            }
            if let Some(ex) = &programs.explicit {
                let ju = ex.input_jacobian.function.eval(&prelude, &input);
                let block = mech.input_jacobian_explicit.as_ref().unwrap();
                for i in 0..n {
                    for k in 0..programs.inputs {
                        check(
                            "dtheta''/du",
                            ju[ex.input_jacobian.layout.entry(i, k)],
                            &block[i][k],
                        );
                    }
                }
            }
        }
    }
}
