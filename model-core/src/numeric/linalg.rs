//! Small fixed-size dense linear algebra for generated code: the Cholesky solve of the
//! mass matrix M(q) q'' = f for chains of three or more segments.

/// Cholesky factor L of a symmetric positive-definite N x N matrix, M = L L^T.
///
/// A matrix that is not positive definite (impossible for a physical chain) yields NaN
/// entries, which the integrators report as a non-finite state rather than panicking.
#[derive(Clone, Copy, Debug)]
pub struct Cholesky<const N: usize> {
    l: [[f64; N]; N],
}

impl<const N: usize> Cholesky<N> {
    /// Factors `m` (only its lower triangle is read).
    #[inline]
    pub fn factor(m: &[[f64; N]; N]) -> Self {
        let mut l = [[0.0; N]; N];
        for j in 0..N {
            let mut d = m[j][j];
            for k in 0..j {
                d -= l[j][k] * l[j][k];
            }
            let d = d.sqrt();
            l[j][j] = d;
            for i in j + 1..N {
                let mut s = m[i][j];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                l[i][j] = s / d;
            }
        }
        Cholesky { l }
    }

    /// Solves M x = b.
    #[inline]
    pub fn solve(&self, b: &[f64; N]) -> [f64; N] {
        let l = &self.l;
        let mut y = [0.0; N];
        for i in 0..N {
            let mut s = b[i];
            for k in 0..i {
                s -= l[i][k] * y[k];
            }
            y[i] = s / l[i][i];
        }
        let mut x = [0.0; N];
        for i in (0..N).rev() {
            let mut s = y[i];
            for k in i + 1..N {
                s -= l[k][i] * x[k];
            }
            x[i] = s / l[i][i];
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_spd_system() {
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let x = [1.0, -2.0, 0.5];
        let b: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| m[i][j] * x[j]).sum());
        let got = Cholesky::factor(&m).solve(&b);
        for i in 0..3 {
            assert!((got[i] - x[i]).abs() < 1e-14);
        }
    }
}
