//! The paper's leg written by hand, shared by the `rhs` bench (against the generated
//! code) and the peers bench (`benches/peers`, behind ode_solvers), which includes this
//! file by path.

use model_core::model::leg::PaperLegParams;
use model_core::OdeSystem;

/// The paper's leg written by hand from the Euler-Lagrange equations (Eq. 28-29, solved
/// for the accelerations as in Eq. 30-31):
///
/// ```text
/// a   = I1 + m2 L1^2,   b = m2 L1 C2,   d = I2,
/// k1  = g (m1 C1 + m2 L1),   k2 = g m2 C2,
/// c, s = cos, sin (theta1 - theta2),
/// f1  = -b s w2^2 - k1 sin theta1,
/// f2  =  b s w1^2 - k2 sin theta2,
/// det = a d - b^2 c^2,
/// theta1'' = (d f1 - b c f2) / det,   theta2'' = (a f2 - b c f1) / det.
/// ```
///
/// Three transcendental evaluations per call (sin theta1, sin theta2 and one sin_cos of
/// the difference), the constants folded once at construction, like the generated
/// model's prelude.
pub struct HandLeg {
    a: f64,
    b: f64,
    d: f64,
    k1: f64,
    k2: f64,
}

impl HandLeg {
    pub fn new(p: &PaperLegParams) -> Self {
        HandLeg {
            a: p.I1 + p.m2 * p.L1 * p.L1,
            b: p.m2 * p.L1 * p.C2,
            d: p.I2,
            k1: p.g * (p.m1 * p.C1 + p.m2 * p.L1),
            k2: p.g * p.m2 * p.C2,
        }
    }

    #[inline]
    pub fn accelerations(&self, q: &[f64; 2], w: &[f64; 2]) -> [f64; 2] {
        let (s, c) = (q[0] - q[1]).sin_cos();
        let bs = self.b * s;
        let bc = self.b * c;
        let f1 = -bs * w[1] * w[1] - self.k1 * q[0].sin();
        let f2 = bs * w[0] * w[0] - self.k2 * q[1].sin();
        let inv = 1.0 / (self.a * self.d - bc * bc);
        [(self.d * f1 - bc * f2) * inv, (self.a * f2 - bc * f1) * inv]
    }

    /// The same formulas in the shape of the generated straight-line program (printed
    /// with `model_symbolic::compile::build_programs`): sin and cos of theta1 - theta2 as
    /// two calls, the explicit accelerations expanded into 5 and 7 terms each divided by
    /// the determinant (12 divisions), and like terms left apart (a coefficient such as
    /// d k1 appears as two prelude constants, split here 1:3 so that the compiler cannot
    /// merge them). A diagnostic: if it runs as fast as the generated code, the gap to
    /// the hand-written code comes from the program's shape, not from how it is compiled.
    #[inline]
    pub fn accelerations_generated_shape(&self, q: &[f64; 2], w: &[f64; 2]) -> [f64; 2] {
        let (a, b, d, k1, k2) = (self.a, self.b, self.d, self.k1, self.k2);
        let dq = q[0] - q[1];
        let c = dq.cos();
        let det = a * d - b * b * (c * c);
        let s1 = q[0].sin();
        let t9 = (0.25 * d * k1 * s1) / det;
        let t11 = (0.75 * d * k1 * s1) / det;
        let s2 = q[1].sin();
        let t15 = (b * k2 * c * s2) / det;
        let s = dq.sin();
        let w2 = w[1] * w[1];
        let t21 = (d * b * s * w2) / det;
        let w1 = w[0] * w[0];
        let bcs = b * b * c * s;
        let t27 = (bcs * w1) / det;
        let acc1 = -t9 - t11 + t15 - t21 - t27;
        let t34 = (0.25 * a * k2 * s2) / det;
        let t36 = (0.75 * a * k2 * s2) / det;
        let t39 = (0.25 * b * k1 * c * s1) / det;
        let t42 = (0.75 * b * k1 * c * s1) / det;
        let t45 = (0.25 * a * b * s * w1) / det;
        let t48 = (0.75 * a * b * s * w1) / det;
        let t50 = (bcs * w2) / det;
        let acc2 = -t34 - t36 + t39 + t42 + t45 + t48 + t50;
        [acc1, acc2]
    }
}

impl OdeSystem for HandLeg {
    fn dim(&self) -> usize {
        4
    }
    #[inline]
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let acc = self.accelerations(&[x[0], x[1]], &[x[2], x[3]]);
        dx[0] = x[2];
        dx[1] = x[3];
        dx[2] = acc[0];
        dx[3] = acc[1];
    }
}
