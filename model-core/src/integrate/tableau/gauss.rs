//! Gauss-Legendre collocation methods: s stages at the zeros of the shifted Legendre
//! polynomial P_s(2c - 1), order 2s, A-stable and symplectic.
//!
//! Coefficients from Hairer, Norsett & Wanner, *Solving Ordinary Differential
//! Equations I* (2nd ed., 1993), Section II.7, Table 7.4 (s = 2) and Table 7.5
//! (s = 3) (originally Butcher 1964, Kuntzmann 1961); the surds are written out to
//! 40 digits and rounded to f64.
#![allow(clippy::excessive_precision)]

/// An s-stage collocation tableau.
#[derive(Clone, Copy, Debug)]
pub struct Collocation<const S: usize> {
    /// Nodes c_i in (0, 1).
    pub c: [f64; S],
    /// Runge-Kutta matrix a_ij = integral from 0 to c_i of the j-th Lagrange basis.
    pub a: [[f64; S]; S],
    /// Weights b_j.
    pub b: [f64; S],
}

const SQRT3_6: f64 = 0.2886751345948128822545743902509787278238;
const SQRT15_10: f64 = 0.3872983346207416885179265399782399610833;
const SQRT15_15: f64 = 0.2581988897471611256786176933188266407222;
const SQRT15_30: f64 = 0.1290994448735805628393088466594133203611;
const SQRT15_24: f64 = 0.1613743060919757035491360583242666504514;

/// 2-stage Gauss-Legendre, order 4. c = 1/2 -+ sqrt(3)/6.
pub const GAUSS2: Collocation<2> = Collocation {
    c: [0.5 - SQRT3_6, 0.5 + SQRT3_6],
    a: [[0.25, 0.25 - SQRT3_6], [0.25 + SQRT3_6, 0.25]],
    b: [0.5, 0.5],
};

/// 3-stage Gauss-Legendre, order 6. c = 1/2 - sqrt(15)/10, 1/2, 1/2 + sqrt(15)/10.
pub const GAUSS3: Collocation<3> = Collocation {
    c: [0.5 - SQRT15_10, 0.5, 0.5 + SQRT15_10],
    a: [
        [5.0 / 36.0, 2.0 / 9.0 - SQRT15_15, 5.0 / 36.0 - SQRT15_30],
        [5.0 / 36.0 + SQRT15_24, 2.0 / 9.0, 5.0 / 36.0 - SQRT15_24],
        [5.0 / 36.0 + SQRT15_30, 2.0 / 9.0 + SQRT15_15, 5.0 / 36.0],
    ],
    b: [5.0 / 18.0, 4.0 / 9.0, 5.0 / 18.0],
};
