//! Normal modes of a chain about its hanging equilibrium, and the paper's
//! approximation to them (Eq. 36-37).
//!
//! The linearisation M0 q'' + K0 q = 0 (paper Eq. 33-34 for two segments; any N
//! here) has solutions q = v cos(omega t) with K0 v = omega^2 M0 v, a generalised
//! symmetric eigenproblem: M0 (kg m^2) is symmetric positive definite and K0
//! (N m/rad) symmetric. [`normal_modes`] solves it through the Cholesky factor
//! M0 = L L^T and the symmetric eigenproblem of L^-1 K0 L^-T, and returns all N modes,
//! slow first.
//!
//! The paper reports a single omega and amplitude ratio r = A2/A1 (Eq. 36-38), from a
//! shortcut described at [`paper_approximation`]; the two-segment leg has in fact a
//! slow mode near the paper's omega and a fast mode the paper does not mention
//! (`docs/paper-notes.md`, item 1). [`PaperComparison`] puts the exact modes,
//! the approximation and the printed Eq. 38 side by side.
//!
//! ```
//! use model_core::analysis::modes::{normal_modes, residual};
//! use model_core::model::leg::PaperLeg;
//! use model_core::Dynamics;
//!
//! let lin = PaperLeg::bulgarian().linearisation();
//! let modes = normal_modes(&lin)?;
//! assert_eq!(modes.len(), 2);
//! assert!(modes[0].omega < modes[1].omega);
//! // Each mode solves K0 v = omega^2 M0 v, and for a 2 x 2 problem the product of the
//! // two omega^2 is det K0 / det M0.
//! assert!(modes.iter().all(|m| residual(&lin, m) < 1e-12));
//! let det = |a: &[f64]| a[0] * a[3] - a[1] * a[2];
//! let product = modes[0].omega_squared * modes[1].omega_squared;
//! assert!((product / (det(&lin.stiffness) / det(&lin.mass)) - 1.0).abs() < 1e-12);
//! # Ok::<(), model_core::analysis::modes::ModesError>(())
//! ```

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::data::population::{InertiaConvention, PaperResults, Population, PrintedModes};
use crate::model::chain::{ChainParameters, ParameterError, SegmentParameters};
use crate::model::dynamics::Linearisation;

/// Why normal modes could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModesError {
    /// Zero degrees of freedom.
    #[error("the linearisation has no degrees of freedom")]
    Empty,
    /// Matrix sizes that do not match `dof`.
    #[error("a linearisation with {dof} degrees of freedom needs {}-element mass and stiffness matrices, found {mass} and {stiffness}", dof * dof)]
    Dimension {
        dof: usize,
        mass: usize,
        stiffness: usize,
    },
    /// A NaN or infinite entry.
    #[error("the {matrix} matrix has a non-finite entry at ({row}, {col})")]
    NotFinite {
        matrix: &'static str,
        row: usize,
        col: usize,
    },
    /// An asymmetric matrix (beyond rounding).
    #[error("the {matrix} matrix is not symmetric: entry ({row}, {col}) = {upper} but ({col}, {row}) = {lower}")]
    NotSymmetric {
        matrix: &'static str,
        row: usize,
        col: usize,
        upper: f64,
        lower: f64,
    },
    /// The mass matrix has no Cholesky factor: it is not positive definite, so the
    /// kinetic energy is not positive for every motion (a massless or inertia-free
    /// segment, or wrong data).
    #[error("the mass matrix is not positive definite (is a mass or moment of inertia zero or negative?)")]
    NotPositiveDefinite,
    /// K0 v = omega^2 M0 v with omega^2 < 0: the equilibrium is unstable (an inverted
    /// chain, or negative stiffness), so there is no oscillation.
    #[error("the equilibrium is unstable: generalised eigenvalue omega^2 = {omega_squared} rad^2/s^2 < 0 (negative stiffness)")]
    Unstable { omega_squared: f64 },
    /// The chain's parameters do not fit the computation.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
}

/// One normal mode q(t) = shape cos(omega t).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NormalMode {
    /// omega^2 (rad^2/s^2), the generalised eigenvalue.
    pub omega_squared: f64,
    /// Angular frequency omega (rad/s).
    pub omega: f64,
    /// Period T = 2 pi/omega (s); infinite for a neutral (omega = 0) mode.
    pub period: f64,
    /// Half period T/2 = pi/omega (s): one swing of the linear motion.
    pub half_period: f64,
    /// Mode shape, amplitudes of theta_1..theta_N (rad per rad of the reference
    /// coordinate), scaled so that `shape[reference] == 1`.
    pub shape: Vec<f64>,
    /// The coordinate the shape is scaled to: 0 (the proximal segment), unless the
    /// mode does not move it (|v_0| <= 1e-12 max |v_i|), then the largest component.
    pub reference: usize,
}

impl NormalMode {
    /// The amplitude ratio r = A2/A1 = `shape[1]` (paper Eq. 35), if the chain has at
    /// least two segments and the mode moves the first one.
    pub fn ratio(&self) -> Option<f64> {
        (self.reference == 0 && self.shape.len() >= 2).then(|| self.shape[1])
    }
}

/// A checked (finite, symmetric to 1e-10 relative) and symmetrised N x N matrix.
fn checked_matrix(
    matrix: &'static str,
    data: &[f64],
    n: usize,
) -> Result<DMatrix<f64>, ModesError> {
    let a = DMatrix::from_row_slice(n, n, data);
    for row in 0..n {
        for col in 0..n {
            if !a[(row, col)].is_finite() {
                return Err(ModesError::NotFinite { matrix, row, col });
            }
        }
    }
    let scale = a.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    for row in 0..n {
        for col in row + 1..n {
            let (upper, lower) = (a[(row, col)], a[(col, row)]);
            if (upper - lower).abs() > 1e-10 * scale {
                return Err(ModesError::NotSymmetric {
                    matrix,
                    row,
                    col,
                    upper,
                    lower,
                });
            }
        }
    }
    Ok((&a + a.transpose()) * 0.5)
}

/// Checks sizes and entries; returns (M0, K0).
fn check_linearisation(lin: &Linearisation) -> Result<(DMatrix<f64>, DMatrix<f64>), ModesError> {
    let n = lin.dof;
    if n == 0 {
        return Err(ModesError::Empty);
    }
    if lin.mass.len() != n * n || lin.stiffness.len() != n * n {
        return Err(ModesError::Dimension {
            dof: n,
            mass: lin.mass.len(),
            stiffness: lin.stiffness.len(),
        });
    }
    Ok((
        checked_matrix("mass", &lin.mass, n)?,
        checked_matrix("stiffness", &lin.stiffness, n)?,
    ))
}

/// The normal modes of `lin`, slow first: the solutions of K0 v = omega^2 M0 v
/// (paper Eq. 33-35 for N = 2, without the paper's shortcut of Eq. 36).
///
/// Method: Cholesky M0 = L L^T, symmetric eigen-decomposition of
/// A = L^-1 K0 L^-T (A y = omega^2 y), v = L^-T y; each omega^2 is then re-evaluated
/// as the Rayleigh quotient v^T K0 v / v^T M0 v. Both matrices must be symmetric to
/// 1e-10 relative. Eigenvalues in [-1e-12 max|omega^2|, 0) are rounding and taken as 0
/// (a neutral mode, infinite period); below that the equilibrium is unstable
/// ([`ModesError::Unstable`]).
pub fn normal_modes(lin: &Linearisation) -> Result<Vec<NormalMode>, ModesError> {
    let (m, k) = check_linearisation(lin)?;
    let n = lin.dof;
    let chol = m
        .clone()
        .cholesky()
        .ok_or(ModesError::NotPositiveDefinite)?;
    let l = chol.l();
    // X = L^-1 K, then A = L^-1 X^T = L^-1 K L^-T (K symmetric).
    let x = l
        .solve_lower_triangular(&k)
        .ok_or(ModesError::NotPositiveDefinite)?;
    let a = l
        .solve_lower_triangular(&x.transpose())
        .ok_or(ModesError::NotPositiveDefinite)?;
    let a = (&a + a.transpose()) * 0.5;
    let eigen = a.symmetric_eigen();
    let lt = l.transpose();

    let scale = eigen.eigenvalues.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    let mut modes = Vec::with_capacity(n);
    for i in 0..n {
        let y: DVector<f64> = eigen.eigenvectors.column(i).into_owned();
        let v = lt
            .solve_upper_triangular(&y)
            .ok_or(ModesError::NotPositiveDefinite)?;
        let vmv = v.dot(&(&m * &v));
        let vkv = v.dot(&(&k * &v));
        let mut omega_squared = vkv / vmv;
        if omega_squared < 0.0 {
            if omega_squared < -1e-12 * scale.max(f64::MIN_POSITIVE) {
                return Err(ModesError::Unstable { omega_squared });
            }
            omega_squared = 0.0;
        }
        let vmax = v.iter().fold(0.0f64, |s, x| s.max(x.abs()));
        let reference = if v[0].abs() > 1e-12 * vmax {
            0
        } else {
            v.iamax()
        };
        let shape: Vec<f64> = (&v / v[reference]).iter().copied().collect();
        let omega = omega_squared.sqrt();
        modes.push(NormalMode {
            omega_squared,
            omega,
            period: 2.0 * PI / omega,
            half_period: PI / omega,
            shape,
            reference,
        });
    }
    modes.sort_by(|a, b| a.omega_squared.total_cmp(&b.omega_squared));
    Ok(modes)
}

/// Relative residual of a mode, ||K0 v - omega^2 M0 v|| / (||K0 v|| + omega^2 ||M0 v||)
/// (Euclidean norms; 0 if both terms vanish). Around 1e-16 for a well-conditioned
/// problem; the tests require <= 1e-12. Matrices of the wrong size give `NaN`.
pub fn residual(lin: &Linearisation, mode: &NormalMode) -> f64 {
    let n = lin.dof;
    if lin.mass.len() != n * n || lin.stiffness.len() != n * n || mode.shape.len() != n {
        return f64::NAN;
    }
    let m = DMatrix::from_row_slice(n, n, &lin.mass);
    let k = DMatrix::from_row_slice(n, n, &lin.stiffness);
    let v = DVector::from_column_slice(&mode.shape);
    let kv = &k * &v;
    let mv = &m * &v * mode.omega_squared;
    let denominator = kv.norm() + mv.norm();
    if denominator == 0.0 {
        0.0
    } else {
        (kv - mv).norm() / denominator
    }
}

// ---------------------------------------------------------------------------------
// The paper's approximation, Eq. 36-37

/// The paper's single-frequency approximation (Eq. 36-37) for a two-segment chain.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperApproximation {
    /// omega of Eq. 36 (rad/s).
    pub omega: f64,
    /// 2 pi/omega (s), the paper's T (Section 6).
    pub period: f64,
    /// pi/omega (s), the paper's T1/2 (Section 6).
    pub half_period: f64,
    /// r = A2/A1 of Eq. 37.
    pub r: f64,
}

fn require_positive(
    segment: &SegmentParameters,
    field: &str,
    value: f64,
    allowed: &'static str,
) -> Result<(), ParameterError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParameterError::OutOfRange {
            field: format!("{}.{field}", segment.name),
            value,
            allowed,
        })
    }
}

/// Checks a two-segment chain's numbers and returns (g, thigh, shank).
fn two_segments(
    chain: &ChainParameters,
) -> Result<(f64, &SegmentParameters, &SegmentParameters), ParameterError> {
    if chain.segments.len() != 2 {
        return Err(ParameterError::SegmentCount {
            expected: 2,
            found: chain.segments.len(),
        });
    }
    let g = chain.gravity;
    if !(g.is_finite() && g > 0.0) {
        return Err(ParameterError::OutOfRange {
            field: "gravity".into(),
            value: g,
            allowed: "must be > 0 m/s^2",
        });
    }
    for s in &chain.segments {
        require_positive(s, "length", s.length, "must be > 0 m")?;
        require_positive(s, "mass", s.mass, "must be > 0 kg")?;
        require_positive(s, "inertia", s.inertia, "must be > 0 kg m^2")?;
        if !(s.com.is_finite() && s.com > 0.0 && s.com <= s.length) {
            return Err(ParameterError::OutOfRange {
                field: format!("{}.com", s.name),
                value: s.com,
                allowed: "must be in (0, length] m from the proximal joint",
            });
        }
    }
    Ok((g, &chain.segments[0], &chain.segments[1]))
}

/// The paper's Eq. 36-37: one omega and one amplitude ratio r for the two-segment
/// leg, from the segment parameters (I about the proximal joints, SI):
///
/// - Eq. 36: omega^2 = g (C1 m1 + L1 m2) / (L1 m2 (C2 + L1) + I1)
/// - Eq. 37: r = (C1 m1 + L1 m2)(C2 L1 m2 + I2) / (C2 m2 (L1 m2 (C2 + L1) + I1))
///   = omega^2/g (C2 L1 m2 + I2)/(C2 m2)
///
/// **Where they come from.** The extracted text lost the square root and the signs;
/// this reading was re-derived. Linearising Eq. 28-29 about theta = 0 gives
///
/// ```text
/// (I1 + m2 L1^2) theta1'' + m2 L1 C2 theta2'' + g (C1 m1 + L1 m2) theta1 = 0
///  m2 L1 C2      theta1'' + I2        theta2'' + g m2 C2         theta2 = 0
/// ```
///
/// and theta_i = A_i exp(i omega t) turns the accelerations into -omega^2 A_i. The
/// paper then puts A2 = A1 in the acceleration (omega^2) terms only
/// (docs/paper-notes.md item 1): the first equation becomes
/// g (C1 m1 + L1 m2) A1 = omega^2 (I1 + m2 L1^2 + m2 L1 C2) A1, which is Eq. 36; the
/// second becomes g m2 C2 A2 = omega^2 (m2 L1 C2 + I2) A1, which is Eq. 37's second
/// form, and substituting Eq. 36 gives its first form. With Table 1's Bulgarian data,
/// the `paper` inertia convention (Eq. 32) and g = 9.8 m/s^2 this gives
/// omega = 4.7107 rad/s and r = 1.6194, against the printed 4.709 and 1.618 (+0.04 %,
/// +0.09 %): this is what the paper computed.
///
/// **What it is not.** Setting A2 = A1 assumes r = 1 and then yields r ~ 1.6, so the
/// approximation is not self-consistent; the exact modes ([`normal_modes`]) are a
/// slow mode with omega lower by about 5 % and r higher by about 9 % for the Bulgarian
/// data, and a fast mode (omega ~ 11 rad/s, r ~ -4) that the paper does not mention.
/// For the other populations Eq. 38 as printed does not follow from Table 1 with this
/// formula (docs/paper-notes.md item 2); no reading is tuned to hit them.
pub fn paper_approximation(chain: &ChainParameters) -> Result<PaperApproximation, ModesError> {
    let (g, s1, s2) = two_segments(chain)?;
    let (l1, m1, c1, i1) = (s1.length, s1.mass, s1.com, s1.inertia);
    let (m2, c2, i2) = (s2.mass, s2.com, s2.inertia);
    let stiffness = c1 * m1 + l1 * m2;
    let inertia = l1 * m2 * (c2 + l1) + i1;
    let omega_squared = g * stiffness / inertia; // Eq. 36
    let r = stiffness * (c2 * l1 * m2 + i2) / (c2 * m2 * inertia); // Eq. 37
    let omega = omega_squared.sqrt();
    Ok(PaperApproximation {
        omega,
        period: 2.0 * PI / omega,
        half_period: PI / omega,
        r,
    })
}

// ---------------------------------------------------------------------------------
// Comparison for output

/// Relative differences (a - b)/b of omega and r.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RelativeDifference {
    /// (omega_a - omega_b)/omega_b.
    pub omega: f64,
    /// (r_a - r_b)/r_b.
    pub r: f64,
}

impl RelativeDifference {
    fn of(omega_a: f64, r_a: f64, omega_b: f64, r_b: f64) -> Self {
        RelativeDifference {
            omega: (omega_a - omega_b) / omega_b,
            r: (r_a - r_b) / r_b,
        }
    }
}

/// The paper's printed Eq. 38 values for one population, as plain numbers.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PrintedOmegaR {
    /// omega (rad/s).
    pub omega: f64,
    /// r = A2/A1.
    pub r: f64,
}

impl From<&PrintedModes> for PrintedOmegaR {
    fn from(p: &PrintedModes) -> Self {
        PrintedOmegaR {
            omega: p.omega.si,
            r: p.r.si,
        }
    }
}

/// Exact normal modes, the paper's approximation (Eq. 36-37) and the printed Eq. 38
/// side by side, for one two-segment leg under one inertia convention.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaperComparison {
    /// The population the numbers belong to.
    pub population: String,
    /// The inertia convention of the chain's joint inertias.
    pub convention: InertiaConvention,
    /// The exact slow mode (the one the paper's omega approximates).
    pub slow: NormalMode,
    /// The exact fast mode (not in the paper).
    pub fast: NormalMode,
    /// Eq. 36-37 from the same chain parameters.
    pub approximation: PaperApproximation,
    /// Eq. 38 as printed, if the paper printed it for this population.
    pub printed: Option<PrintedOmegaR>,
    /// (approximation - exact slow)/exact slow: the error of the paper's shortcut.
    pub approximation_vs_exact: RelativeDifference,
    /// (approximation - printed)/printed: whether Table 1 reproduces Eq. 38.
    pub approximation_vs_printed: Option<RelativeDifference>,
    /// (exact slow - printed)/printed.
    pub exact_vs_printed: Option<RelativeDifference>,
}

impl PaperComparison {
    /// Compares for a two-segment chain. `lin` must be the linearisation of the same
    /// chain (in production from the generated model, `Dynamics::linearisation`);
    /// `convention` names how `chain`'s inertias were formed.
    pub fn new(
        population: &str,
        convention: InertiaConvention,
        chain: &ChainParameters,
        lin: &Linearisation,
        printed: Option<&PrintedModes>,
    ) -> Result<Self, ModesError> {
        if lin.dof != 2 {
            return Err(ParameterError::SegmentCount {
                expected: 2,
                found: lin.dof,
            }
            .into());
        }
        let approximation = paper_approximation(chain)?;
        let mut modes = normal_modes(lin)?.into_iter();
        let (Some(slow), Some(fast)) = (modes.next(), modes.next()) else {
            return Err(ParameterError::SegmentCount {
                expected: 2,
                found: lin.dof,
            }
            .into());
        };
        let slow_r = slow.ratio().unwrap_or(f64::NAN);
        let printed = printed.map(PrintedOmegaR::from);
        let approximation_vs_exact =
            RelativeDifference::of(approximation.omega, approximation.r, slow.omega, slow_r);
        let approximation_vs_printed = printed
            .map(|p| RelativeDifference::of(approximation.omega, approximation.r, p.omega, p.r));
        let exact_vs_printed =
            printed.map(|p| RelativeDifference::of(slow.omega, slow_r, p.omega, p.r));
        Ok(PaperComparison {
            population: population.to_string(),
            convention,
            slow,
            fast,
            approximation,
            printed,
            approximation_vs_exact,
            approximation_vs_printed,
            exact_vs_printed,
        })
    }

    /// [`PaperComparison::new`] for a population of a table, with its printed Eq. 38
    /// looked up in `results` by the population's name.
    pub fn for_population(
        population: &Population,
        convention: InertiaConvention,
        lin: &Linearisation,
        results: &PaperResults,
    ) -> Result<Self, ModesError> {
        let chain = population.chain_parameters(convention);
        Self::new(
            &population.name,
            convention,
            &chain,
            lin,
            results.eq38(&population.name),
        )
    }
}

// ---------------------------------------------------------------------------------
// Reference linearisation: tests and comparison only

/// **For tests and comparison only.** Production code takes the linearisation from
/// the model generated by `limb_model!` (`Dynamics::linearisation`); this is the
/// hand-derived closed form it is checked against.
pub mod reference {
    use super::*;

    /// **For tests and comparison only** (see the [module](self) note): the closed-form
    /// linearisation of the two-segment double pendulum about the hanging equilibrium,
    /// with I1, I2 about the proximal joints (kg m^2):
    ///
    /// ```text
    /// M0 = [[I1 + m2 L1^2, m2 L1 C2],      K0 = diag(g (m1 C1 + m2 L1), g m2 C2)
    ///       [m2 L1 C2,     I2      ]]
    /// ```
    ///
    /// (the linear terms of paper Eq. 28-29; M0 in kg m^2, K0 in N m/rad).
    pub fn two_segment_linearisation(
        chain: &ChainParameters,
    ) -> Result<Linearisation, ParameterError> {
        let (g, s1, s2) = two_segments(chain)?;
        let (l1, m1, c1, i1) = (s1.length, s1.mass, s1.com, s1.inertia);
        let (m2, c2, i2) = (s2.mass, s2.com, s2.inertia);
        let coupling = m2 * l1 * c2;
        Ok(Linearisation {
            dof: 2,
            mass: vec![i1 + m2 * l1 * l1, coupling, coupling, i2],
            stiffness: vec![g * (m1 * c1 + m2 * l1), 0.0, 0.0, g * m2 * c2],
        })
    }
}
