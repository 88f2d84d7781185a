//! From derived mechanics to a [`ModelProgram`]: the functions a generated model needs.
//!
//! Function names and output layouts (all matrices row-major):
//! - `accelerations` (N <= 2): theta''_1..N from the explicit formulas.
//! - `jacobian` (N <= 2): d theta''_i / d x_k, N rows of 2N entries (x = theta, omega).
//! - `mass_forces`: M (N*N) then f (N); for N >= 3 the accelerations solve M a = f.
//! - `jacobian_parts`: M (N*N), f (N), df/dq (N*N), df/dw (N*N), dM/dq_k (N*N each, k = 1..N).
//! - `kinetic_energy`, `potential_energy`: one value each.
//! - `linearisation`: M(0) (N*N) then K (N*N); parameter-only, so all in the prelude.
//! - `lengths`: L_1..L_N; `gravity`: g.

use crate::expr::Expr;
use crate::lower::ModelProgram;
use crate::mechanics::Mechanics;

/// The number of segments up to which accelerations are generated in explicit form.
pub const MAX_EXPLICIT_DOF: usize = 2;

/// Builds the program of all functions of a model.
pub fn build_program(mech: &Mechanics) -> ModelProgram {
    let defs = mech.definitions();
    let mut program = ModelProgram::new();
    let n = mech.dof;
    let flat = |m: &Vec<Vec<Expr>>| m.iter().flatten().cloned().collect::<Vec<_>>();

    if let Some(acc) = &mech.explicit_accelerations {
        let mut f = program.function("accelerations", &defs);
        for a in acc {
            f.output(a);
        }
        f.finish();
    }
    if let Some(jac) = &mech.jacobian_explicit {
        let mut f = program.function("jacobian", &defs);
        for e in jac.iter().flatten() {
            f.output(e);
        }
        f.finish();
    }
    {
        let mut f = program.function("mass_forces", &defs);
        for e in flat(&mech.mass_matrix).iter().chain(&mech.forces) {
            f.output(e);
        }
        f.finish();
    }
    {
        let mut f = program.function("jacobian_parts", &defs);
        let mut all: Vec<Expr> = flat(&mech.mass_matrix);
        all.extend(mech.forces.iter().cloned());
        all.extend(flat(&mech.dforces_dq));
        all.extend(flat(&mech.dforces_dw));
        for k in 0..n {
            all.extend(flat(&mech.dmass_dq[k]));
        }
        for e in &all {
            f.output(e);
        }
        f.finish();
    }
    for (name, e) in [
        ("kinetic_energy", &mech.kinetic),
        ("potential_energy", &mech.potential),
    ] {
        let mut f = program.function(name, &defs);
        f.output(e);
        f.finish();
    }
    {
        let mut f = program.function("linearisation", &defs);
        for e in flat(&mech.linear_mass)
            .iter()
            .chain(flat(&mech.linear_stiffness).iter())
        {
            f.output(e);
        }
        f.finish();
    }
    {
        let mut f = program.function("lengths", &defs);
        for s in &mech.spec.segments {
            f.output(&s.length);
        }
        f.finish();
    }
    {
        let mut f = program.function("gravity", &defs);
        f.output(&mech.spec.gravity);
        f.finish();
    }
    program
}
