//! A derived walker with numbers for its parameters, evaluated for a state.
//!
//! State x = (theta1, theta2, omega1, omega2) (rad, rad/s) in the coordinates of
//! [`model_symbolic::walker`]: theta_i from the slope normal, positive with the foot
//! downhill of the hip; leg 1 is the stance leg.

use model_symbolic::calculus::{diff, evaluate, substitute};
use model_symbolic::interpret::eval_prelude_ops;
use model_symbolic::lower::Lowering;
use model_symbolic::machine::{InputLayout, Machine};
use model_symbolic::program::Op;
use model_symbolic::walker::{derive_walker, Walker, WalkerError, WalkerSpec};
use model_symbolic::{Expr, Symbol};
use std::collections::HashMap;

use crate::model::dynamics::{Dynamics, Linearisation};
use crate::model::runtime::with_scratch;

use super::section::StraightWalker;

/// Why a walker cannot be built at run time.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RuntimeWalkerError {
    /// The symbolic derivation refused the specification.
    #[error(transparent)]
    Derive(#[from] WalkerError),
    /// A parameter of the specification has no value.
    #[error("walker `{walker}`: parameter `{name}` has no value")]
    MissingValue {
        /// The walker.
        walker: String,
        /// The parameter.
        name: String,
    },
}

/// One derived walker with the parameter values substituted, its functions translated
/// to register machines (`model_symbolic::machine`): the same straight-line programs
/// the `limb_model!` macro would emit, evaluated without a compiler.
#[derive(Clone, Debug)]
pub struct RuntimeWalker {
    walker: Walker,
    /// theta1'', theta2''.
    accelerations: Machine,
    /// d(theta1'', theta2'')/d(theta1, theta2, omega1, omega2), row-major 2 x 4.
    acceleration_jacobian: Machine,
    /// M (row-major 2 x 2), then f.
    mass_forces: Machine,
    /// K, then V.
    energies: Machine,
    /// G(q-) (row-major, omega+ = G omega-, legs exchanged), then dG/dtheta_k as
    /// `[k][i][j]`.
    strike: Machine,
    /// d^2V/dq^2 at q = 0 (row-major 2 x 2).
    stiffness: [f64; 4],
    leg_length: f64,
    gravity: f64,
    total_mass: f64,
    slope: f64,
    dimensionless: bool,
}

/// Evaluates a prelude of constants (the parameters are substituted before lowering, so
/// a parameter left in it has no value: an error naming it).
pub(super) fn constant_prelude(ops: &[Op], walker: &str) -> Result<Vec<f64>, RuntimeWalkerError> {
    if let Some(Op::Param(p)) = ops.iter().find(|op| matches!(op, Op::Param(_))) {
        return Err(RuntimeWalkerError::MissingValue {
            walker: walker.into(),
            name: p.clone(),
        });
    }
    Ok(eval_prelude_ops(ops, &|_| f64::NAN))
}

/// Translates the expressions `outputs` (in theta_i, omega_i and numbers) to one
/// machine; a parameter without a value is an error.
fn compile(walker: &str, name: &str, outputs: &[Expr]) -> Result<Machine, RuntimeWalkerError> {
    let definitions = HashMap::new();
    let mut lowering = Lowering::new();
    let mut builder = lowering.function(name, &definitions);
    for e in outputs {
        builder.output(e);
    }
    let function = builder.finish();
    let prelude = constant_prelude(&lowering.into_prelude(), walker)?;
    Ok(
        Machine::new(&function, &prelude, InputLayout { dof: 2, inputs: 0 })
            .expect("a walker's function uses the state of two legs only"),
    )
}

/// Runs `machine` at (q, w) and hands its outputs to `f`; the registers come from
/// [`with_scratch`] (on the stack for small machines, no allocation).
#[inline]
pub(super) fn run<R>(
    machine: &Machine,
    q: &[f64],
    w: Option<&[f64]>,
    f: impl FnOnce(&[f64]) -> R,
) -> R {
    with_scratch(machine.registers() + machine.outputs(), |scratch| {
        let (registers, out) = scratch.split_at_mut(machine.registers());
        machine.layout().load(registers, q, w, None);
        machine.run(registers, out);
        f(out)
    })
}

fn number(e: &Expr, walker: &str) -> Result<f64, RuntimeWalkerError> {
    evaluate(e, &|_| None).map_err(|s| RuntimeWalkerError::MissingValue {
        walker: walker.into(),
        name: s.name.to_string(),
    })
}

impl RuntimeWalker {
    /// Derives `spec` and substitutes `values` (parameter name, SI value) into every
    /// expression. A parameter without a value is an error.
    pub fn new(
        spec: &WalkerSpec,
        values: &[(&str, f64)],
    ) -> Result<RuntimeWalker, RuntimeWalkerError> {
        let walker = derive_walker(spec)?;
        let mut bind: HashMap<Symbol, Expr> = values
            .iter()
            .map(|(n, v)| (Symbol::param(n), Expr::float(*v)))
            .collect();
        for s in walker.full_coordinates[..2]
            .iter()
            .chain(&walker.full_velocities[..2])
        {
            bind.insert(s.clone(), Expr::zero());
        }
        let sub = |e: &Expr| substitute(e, &bind);
        let name = spec.name.clone();
        let constant = |e: &Expr| number(&sub(e), &name);
        let [leg_length, gravity, slope, total_mass] = spec.constants();
        let leg_length = constant(&leg_length)?;
        let gravity = constant(&gravity)?;
        let slope = constant(&slope)?;
        let total_mass = constant(&total_mass)?;
        let state: Vec<Symbol> = walker
            .coordinates
            .iter()
            .chain(&walker.velocities)
            .cloned()
            .collect();
        let accelerations = [
            sub(&walker.explicit_accelerations[0]),
            sub(&walker.explicit_accelerations[1]),
        ];
        let acceleration_jacobian: Vec<Expr> = (0..8)
            .map(|k| diff(&accelerations[k / 4], &state[k % 4]))
            .collect();
        let m2 = |m: &[Vec<Expr>]| -> Vec<Expr> { (0..4).map(|k| sub(&m[k / 2][k % 2])).collect() };
        let mut mass_forces = m2(&walker.mass_matrix);
        mass_forces.extend(walker.forces.iter().map(sub));
        let velocity_map = m2(&walker.strike.velocity_map);
        let mut strike = velocity_map.clone();
        for k in 0..2 {
            for e in &velocity_map {
                strike.push(diff(e, &walker.coordinates[k]));
            }
        }
        let potential = sub(&walker.potential);
        let at_rest: HashMap<Symbol, Expr> = walker
            .coordinates
            .iter()
            .map(|c| (c.clone(), Expr::zero()))
            .collect();
        let mut stiffness = [0.0; 4];
        for k in 0..4 {
            let d2 = diff(
                &diff(&potential, &walker.coordinates[k / 2]),
                &walker.coordinates[k % 2],
            );
            stiffness[k] = constant(&substitute(&d2, &at_rest))?;
        }
        Ok(RuntimeWalker {
            accelerations: compile(&name, "accelerations", &accelerations)?,
            acceleration_jacobian: compile(&name, "acceleration_jacobian", &acceleration_jacobian)?,
            mass_forces: compile(&name, "mass_forces", &mass_forces)?,
            energies: compile(&name, "energies", &[sub(&walker.kinetic), potential])?,
            strike: compile(&name, "strike", &strike)?,
            stiffness,
            leg_length,
            gravity,
            total_mass,
            slope,
            dimensionless: false,
            walker,
        })
    }

    /// The same walker, marked dimensionless (times in sqrt(L/g), lengths in L).
    pub fn into_dimensionless(mut self) -> RuntimeWalker {
        self.dimensionless = true;
        self
    }

    /// The symbolic walker (for printing its equations and maps).
    pub fn symbolic(&self) -> &Walker {
        &self.walker
    }
}

impl StraightWalker for RuntimeWalker {
    fn name(&self) -> &str {
        &self.walker.spec.name
    }

    fn slope(&self) -> f64 {
        self.slope
    }

    fn leg_length(&self) -> f64 {
        self.leg_length
    }

    fn total_mass(&self) -> f64 {
        self.total_mass
    }

    fn dimensionless(&self) -> bool {
        self.dimensionless
    }

    fn velocity_map(&self, q: &[f64]) -> [[f64; 2]; 2] {
        run(&self.strike, q, None, |o| [[o[0], o[1]], [o[2], o[3]]])
    }

    fn velocity_map_derivative(&self, q: &[f64]) -> [[[f64; 2]; 2]; 2] {
        run(&self.strike, q, None, |o| {
            [0, 1].map(|k| [0, 1].map(|i| [0, 1].map(|j| o[4 + 4 * k + 2 * i + j])))
        })
    }
}

impl Dynamics for RuntimeWalker {
    fn dof(&self) -> usize {
        2
    }

    #[inline]
    fn accelerations(&self, q: &[f64], w: &[f64], acc: &mut [f64]) {
        run(&self.accelerations, q, Some(w), |o| {
            acc[..2].copy_from_slice(o)
        });
    }

    /// Row-major 4 x 4 Jacobian of (w, q'') in (q, w).
    fn state_jacobian(&self, q: &[f64], w: &[f64], jac: &mut [f64]) {
        jac[..8].fill(0.0);
        jac[2] = 1.0;
        jac[4 + 3] = 1.0;
        run(&self.acceleration_jacobian, q, Some(w), |o| {
            jac[8..16].copy_from_slice(o)
        });
    }

    fn mass_matrix(&self, q: &[f64], mass: &mut [f64]) {
        run(&self.mass_forces, q, Some(&[0.0, 0.0]), |o| {
            mass[..4].copy_from_slice(&o[..4])
        });
    }

    fn forces(&self, q: &[f64], w: &[f64], forces: &mut [f64]) {
        run(&self.mass_forces, q, Some(w), |o| {
            forces[..2].copy_from_slice(&o[4..6])
        });
    }

    fn kinetic_energy(&self, q: &[f64], w: &[f64]) -> f64 {
        run(&self.energies, q, Some(w), |o| o[0])
    }

    /// V on the slope, zero at the stance foot's height (J).
    fn potential_energy(&self, q: &[f64]) -> f64 {
        run(&self.energies, q, None, |o| o[1])
    }

    fn segment_lengths(&self, lengths: &mut [f64]) {
        lengths[0] = self.leg_length;
        lengths[1] = self.leg_length;
    }

    /// M and d^2V/dq^2 at q = 0 (both legs along the slope normal).
    fn linearisation(&self) -> Linearisation {
        let mut mass = vec![0.0; 4];
        self.mass_matrix(&[0.0, 0.0], &mut mass);
        Linearisation {
            dof: 2,
            mass,
            stiffness: self.stiffness.to_vec(),
        }
    }

    fn gravity(&self) -> f64 {
        self.gravity
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walk::builtin::compass;

    /// A parameter the equations use but no value is given for (here the leg's centre
    /// `C`, which only the derived expressions need) is an error naming it, not a panic.
    #[test]
    fn a_parameter_without_a_value_is_an_error() {
        let spec = model_symbolic::walker::WalkerSpec::straight_legged("w");
        let values = [
            ("g", 9.81),
            ("gamma", 0.05),
            ("m_hip", 10.0),
            ("m_foot", 0.0),
            ("L", 1.0),
            ("m", 5.0),
            ("I", 0.0),
        ];
        match RuntimeWalker::new(&spec, &values) {
            Err(RuntimeWalkerError::MissingValue { name, .. }) => assert_eq!(name, "C"),
            other => panic!("{other:?}"),
        }
    }

    /// The machines compute what the derived expressions say: each output against the
    /// tree walk of the same expression, at scattered states.
    #[test]
    fn machines_agree_with_the_expressions() {
        let w = compass(0.05).unwrap();
        let sym = w.symbolic().clone();
        let state: Vec<Symbol> = sym
            .coordinates
            .iter()
            .chain(&sym.velocities)
            .cloned()
            .collect();
        let pin: Vec<&Symbol> = sym.full_coordinates[..2]
            .iter()
            .chain(&sym.full_velocities[..2])
            .collect();
        for (k, x) in [
            [0.3, -0.2, -1.1, 0.4],
            [-0.1, 0.25, 0.7, -2.0],
            [0.0, 0.0, 0.0, 0.0],
        ]
        .iter()
        .enumerate()
        {
            let value = |e: &Expr| {
                evaluate(e, &|s| {
                    if let Some(i) = state.iter().position(|t| t == s) {
                        Some(x[i])
                    } else if pin.contains(&s) {
                        Some(0.0)
                    } else {
                        None
                    }
                })
                .unwrap()
            };
            let mut acc = [0.0; 2];
            w.accelerations(&x[..2], &x[2..], &mut acc);
            for i in 0..2 {
                let e = value(&sym.explicit_accelerations[i]);
                assert!((acc[i] - e).abs() < 1e-13 * e.abs().max(1.0), "{k} {i}");
            }
            let g = w.velocity_map(&x[..2]);
            for i in 0..2 {
                for j in 0..2 {
                    let e = value(&sym.strike.velocity_map[i][j]);
                    assert!(
                        (g[i][j] - e).abs() < 1e-13 * e.abs().max(1.0),
                        "{k} G{i}{j}"
                    );
                }
            }
            let h = value(&sym.energy);
            assert!((w.energy(&x[..2], &x[2..]) - h).abs() < 1e-12 * h.abs().max(1.0));
        }
    }
}
