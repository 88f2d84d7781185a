//! Dormand-Prince 5(4) (DOPRI5), 7 stages, first-same-as-last.
//!
//! Coefficients from J. R. Dormand and P. J. Prince, "A family of embedded Runge-Kutta
//! formulae", J. Comput. Appl. Math. 6 (1980) 19-26, as tabulated in Hairer, Norsett &
//! Wanner, *Solving Ordinary Differential Equations I* (2nd ed., 1993), Table II.5.2.
//! The propagated solution is the 5th-order one (local extrapolation); the last row of
//! A equals b, so stage 7 is f(t + h, x1) and is reused as the next step's stage 1.
//!
//! The dense output is Shampine's 4th-order continuous extension, "Interpolation for
//! Runge-Kutta methods", SIAM J. Numer. Anal. 22 (1985) 1014-1027, in the form of
//! Hairer, Norsett & Wanner, Section II.6 (their code's `D1..D7`).

/// Nodes c_i (fractions of the step).
pub const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];

/// Lower-triangular A, row i holds a_{i,0..i}.
pub const A: [&[f64]; 7] = [
    &[],
    &[1.0 / 5.0],
    &[3.0 / 40.0, 9.0 / 40.0],
    &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
    &[
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
    ],
    &[
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ],
    &[
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];

/// Weights b of the 5th-order solution (= the last row of A, and 0 for stage 7).
pub const B: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];

/// Error weights e = b - b_hat (5th minus 4th order), over the 7 stages.
pub const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Shampine's dense-output weights d over the 7 stages (stage 2 has weight 0).
pub const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];
