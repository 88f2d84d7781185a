//! The numeric functions a kneed walker's stride runs on, as lists of expressions: the
//! one definition that the run-time walker (compiled to register machines) and
//! `limb_model!` (compiled to Rust) both evaluate, so that the two serve the same
//! stride code (`model_core::walk::kneed`).
//!
//! Each function takes the coordinates q (and for the phases the rates w) of the phase
//! it belongs to and returns a flat vector; [`KneedFunction::outputs`] gives its length
//! and the doc of each variant its layout. Matrices are row-major; a derivative in q_k
//! of a matrix A is the block `[k][i][j]`.

use std::collections::HashMap;

use crate::algebra::calculus::diff;
use crate::algebra::expr::{Expr, Symbol};
use crate::codegen::lower::Lowering;
use crate::codegen::program::Function;
use crate::mechanics::kneed::{KneedImpact, KneedPhase, KneedWalker};

/// One of a kneed walker's numeric functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum KneedFunction {
    /// The unlocked phase (q, w of 3): M (3 x 3), then f (3).
    UnlockedEquations,
    /// The unlocked phase: M, f, df/dq (`[i][k]`), df/dw (`[i][k]`), dM/dq (`[k][i][j]`).
    UnlockedParts,
    /// The unlocked phase: K, V (J).
    UnlockedEnergies,
    /// The locked phase (q, w of 2): M (2 x 2), then f (2).
    LockedEquations,
    /// The locked phase: M, f, df/dq, df/dw, dM/dq, as [`Self::UnlockedParts`].
    LockedParts,
    /// The locked phase: K, V (J).
    LockedEnergies,
    /// The knee lock's system at the unlocked q (3): A (2 x 2), B (2 x 3), then
    /// dA/dq_k, dB/dq_k for each k; K = A^-1 B (w+ = K w-), see
    /// [`KneedImpact::system_matrix`].
    KneeLock,
    /// The heel strike's system at the locked q (2): A (2 x 2), B (2 x 2), then
    /// dA/dq_k, dB/dq_k; G = E A^-1 B with the rows E = (v2, v1, v1) (the exchange).
    HeelStrike,
}

impl KneedFunction {
    /// Every function, in the order of their indices.
    pub const ALL: [KneedFunction; 8] = [
        KneedFunction::UnlockedEquations,
        KneedFunction::UnlockedParts,
        KneedFunction::UnlockedEnergies,
        KneedFunction::LockedEquations,
        KneedFunction::LockedParts,
        KneedFunction::LockedEnergies,
        KneedFunction::KneeLock,
        KneedFunction::HeelStrike,
    ];

    /// A name for the function (a Rust identifier).
    pub fn name(self) -> &'static str {
        match self {
            KneedFunction::UnlockedEquations => "unlocked_equations",
            KneedFunction::UnlockedParts => "unlocked_parts",
            KneedFunction::UnlockedEnergies => "unlocked_energies",
            KneedFunction::LockedEquations => "locked_equations",
            KneedFunction::LockedParts => "locked_parts",
            KneedFunction::LockedEnergies => "locked_energies",
            KneedFunction::KneeLock => "knee_lock_system",
            KneedFunction::HeelStrike => "heel_strike_system",
        }
    }

    /// The number of coordinates it takes: 3 for the unlocked machine, 2 for the locked.
    pub fn dof(self) -> usize {
        match self {
            KneedFunction::UnlockedEquations
            | KneedFunction::UnlockedParts
            | KneedFunction::UnlockedEnergies
            | KneedFunction::KneeLock => 3,
            _ => 2,
        }
    }

    /// True when it reads the rates w as well as q.
    pub fn takes_rates(self) -> bool {
        !matches!(self, KneedFunction::KneeLock | KneedFunction::HeelStrike)
    }

    /// The length of its output.
    pub fn outputs(self) -> usize {
        let n = self.dof();
        match self {
            KneedFunction::UnlockedEquations | KneedFunction::LockedEquations => n * n + n,
            KneedFunction::UnlockedParts | KneedFunction::LockedParts => {
                n * n + n + 2 * n * n + n * n * n
            }
            KneedFunction::UnlockedEnergies | KneedFunction::LockedEnergies => 2,
            // A (2 x 2) and B (2 x n), and their derivatives in each of n coordinates.
            KneedFunction::KneeLock | KneedFunction::HeelStrike => (4 + 2 * n) * (1 + n),
        }
    }

    /// Its outputs for the walker `w`, each passed through `sub` first (a substitution
    /// of parameter values, or the identity).
    pub fn expressions(self, w: &KneedWalker, sub: &dyn Fn(&Expr) -> Expr) -> Vec<Expr> {
        let out = match self {
            KneedFunction::UnlockedEquations => phase_parts(&w.unlocked, sub).0,
            KneedFunction::UnlockedParts => phase_parts(&w.unlocked, sub).1,
            KneedFunction::UnlockedEnergies => {
                vec![sub(&w.unlocked.kinetic), sub(&w.unlocked.potential)]
            }
            KneedFunction::LockedEquations => phase_parts(&w.locked, sub).0,
            KneedFunction::LockedParts => phase_parts(&w.locked, sub).1,
            KneedFunction::LockedEnergies => {
                vec![sub(&w.locked.kinetic), sub(&w.locked.potential)]
            }
            KneedFunction::KneeLock => impact_outputs(&w.knee_lock, &w.unlocked.coordinates, sub),
            KneedFunction::HeelStrike => impact_outputs(&w.heel_strike, &w.locked.coordinates, sub),
        };
        debug_assert_eq!(out.len(), self.outputs(), "{}", self.name());
        out
    }
}

/// Every function of `w` (each expression through `sub`) lowered against `lowering`'s
/// one prelude, in the order of [`KneedFunction::ALL`].
pub fn lower_all(
    w: &KneedWalker,
    sub: &dyn Fn(&Expr) -> Expr,
    lowering: &mut Lowering,
) -> Vec<(KneedFunction, Function)> {
    let definitions = HashMap::new();
    KneedFunction::ALL
        .iter()
        .map(|f| {
            let mut builder = lowering.function(f.name(), &definitions);
            for e in f.expressions(w, sub) {
                builder.output(&e);
            }
            (*f, builder.finish())
        })
        .collect()
}

fn flatten(m: &[Vec<Expr>]) -> Vec<Expr> {
    m.iter().flatten().cloned().collect()
}

/// (M and f; M, f, df/dq, df/dw, dM/dq) of a phase.
fn phase_parts(p: &KneedPhase, sub: &dyn Fn(&Expr) -> Expr) -> (Vec<Expr>, Vec<Expr>) {
    let m: Vec<Vec<Expr>> = p
        .mass_matrix
        .iter()
        .map(|r| r.iter().map(sub).collect())
        .collect();
    let f: Vec<Expr> = p.forces.iter().map(sub).collect();
    let mut equations = flatten(&m);
    equations.extend(f.iter().cloned());
    let mut parts = equations.clone();
    for fi in &f {
        parts.extend(p.coordinates.iter().map(|q| diff(fi, q)));
    }
    for fi in &f {
        parts.extend(p.velocities.iter().map(|w| diff(fi, w)));
    }
    for q in &p.coordinates {
        for row in &m {
            parts.extend(row.iter().map(|e| diff(e, q)));
        }
    }
    (equations, parts)
}

/// An impact's system [A, B], then its derivative in each of `q`.
fn impact_outputs(i: &KneedImpact, q: &[Symbol], sub: &dyn Fn(&Expr) -> Expr) -> Vec<Expr> {
    let mut map: Vec<Expr> = flatten(&i.system_matrix).iter().map(sub).collect();
    map.extend(flatten(&i.system_rhs).iter().map(sub));
    let mut out = map.clone();
    for s in q {
        out.extend(map.iter().map(|e| diff(e, s)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::kneed::derive_kneed_walker;
    use crate::mechanics::walker::WalkerSpec;

    #[test]
    fn every_function_has_the_length_it_announces() {
        let w = derive_kneed_walker(&WalkerSpec::kneed("k")).unwrap();
        let id = |e: &Expr| e.clone();
        for f in KneedFunction::ALL {
            assert_eq!(f.expressions(&w, &id).len(), f.outputs(), "{}", f.name());
        }
        assert_eq!(KneedFunction::UnlockedParts.outputs(), 57);
        assert_eq!(KneedFunction::LockedParts.outputs(), 22);
        assert_eq!(KneedFunction::KneeLock.outputs(), 40);
        assert_eq!(KneedFunction::HeelStrike.outputs(), 24);
    }

    #[test]
    fn each_function_is_its_index_in_all() {
        for (i, f) in KneedFunction::ALL.iter().enumerate() {
            assert_eq!(*f as usize, i, "{}", f.name());
        }
    }

    #[test]
    fn the_impact_functions_read_no_rates() {
        let w = derive_kneed_walker(&WalkerSpec::kneed("k")).unwrap();
        let id = |e: &Expr| e.clone();
        for f in [KneedFunction::KneeLock, KneedFunction::HeelStrike] {
            assert!(!f.takes_rates());
            for e in f.expressions(&w, &id) {
                for s in w.unlocked.velocities.iter() {
                    assert!(diff(&e, s).is_zero(), "{} reads {s:?}", f.name());
                }
            }
        }
    }
}

#[cfg(test)]
mod system_tests {
    use super::*;
    use crate::algebra::calculus::evaluate;
    use crate::mechanics::kneed::derive_kneed_walker;
    use crate::mechanics::walker::WalkerSpec;

    /// Numbers for every parameter and coordinate of the symbolic kneed walker.
    fn value(s: &Symbol) -> Option<f64> {
        let params = [
            ("g", 9.81),
            ("gamma", 0.04),
            ("m_hip", 3.0),
            ("m_foot", 0.2),
            ("L_t", 0.45),
            ("m_t", 2.0),
            ("C_t", 0.2),
            ("I_t", 0.03),
            ("L_s", 0.5),
            ("m_s", 1.2),
            ("C_s", 0.22),
            ("I_s", 0.02),
        ];
        if let Some((_, v)) = params.iter().find(|(n, _)| *n == s.name.as_ref()) {
            return Some(*v);
        }
        Some(match s.name.as_ref() {
            "theta1" => 0.21,
            "theta2" => -0.33,
            "theta3" => -0.52,
            _ => return None,
        })
    }

    /// E A^-1 B, solved numerically from the system's entries, is the symbolic
    /// velocity map the printouts show.
    #[test]
    fn each_impact_system_solves_to_its_velocity_map() {
        let w = derive_kneed_walker(&WalkerSpec::kneed("k")).unwrap();
        let num = |e: &Expr| evaluate(e, &value).unwrap();
        for impact in [&w.knee_lock, &w.heel_strike] {
            let a: Vec<Vec<f64>> = impact
                .system_matrix
                .iter()
                .map(|r| r.iter().map(num).collect())
                .collect();
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            assert!((a[0][1] - a[1][0]).abs() < 1e-12 && det > 0.0);
            for (i, row) in impact.velocity_map.iter().enumerate() {
                for (j, k) in row.iter().enumerate() {
                    let b0 = num(&impact.system_rhs[0][j]);
                    let b1 = num(&impact.system_rhs[1][j]);
                    let v = [
                        (a[1][1] * b0 - a[0][1] * b1) / det,
                        (a[0][0] * b1 - a[1][0] * b0) / det,
                    ];
                    let expected = num(k);
                    let got = v[impact.rates_after[i]];
                    assert!(
                        (got - expected).abs() < 1e-12,
                        "K[{i}][{j}]: {got} vs {expected}"
                    );
                }
            }
        }
    }

    /// The code the macro emits for a walker with symbolic parameters stays small: the
    /// parameter-only prelude of all eight functions is a few hundred operations (399, and
    /// 346 in the bodies, when this was written; the
    /// impacts' symbolic maps, with their divisions by det A differentiated, made it
    /// 96,000 and the generated crate too large to compile).
    #[test]
    fn the_functions_lower_to_a_small_prelude() {
        let w = derive_kneed_walker(&WalkerSpec::kneed("k")).unwrap();
        let identity = |e: &Expr| e.clone();
        let mut lowering = Lowering::new();
        let body: usize = lower_all(&w, &identity, &mut lowering)
            .iter()
            .map(|(_, f)| f.body.len())
            .sum();
        let prelude = lowering.into_prelude().len();
        assert!(
            prelude < 2_000 && body < 2_000,
            "prelude {prelude}, bodies {body}"
        );
    }
}
