//! Butcher tableaux: the coefficients of the methods, as published, kept apart from
//! the code that steps with them.

pub mod dop853;
pub mod dopri5;
pub mod gauss;

#[cfg(test)]
mod tests {
    //! Order conditions that catch a mistyped coefficient.
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-13 * (1.0 + b.abs())
    }

    #[test]
    fn dopri5_conditions() {
        use dopri5::*;
        for (i, row) in A.iter().enumerate() {
            assert!(close(row.iter().sum(), C[i]), "row {i}");
        }
        for q in 0..5 {
            let s: f64 = B.iter().zip(C).map(|(b, c)| b * c.powi(q)).sum();
            assert!(close(s, 1.0 / f64::from(q + 1)), "b.c^{q} = {s}");
        }
        assert!(close(E.iter().sum(), 0.0));
        assert!(close(D.iter().sum(), 0.0));
    }

    #[test]
    fn dop853_conditions() {
        use dop853::*;
        for (i, row) in A.iter().enumerate().skip(1) {
            let s: f64 = row.iter().map(|&(_, a)| a).sum();
            assert!(close(s, C[i]), "row {i}: {s} vs {}", C[i]);
            assert!(row.iter().all(|&(j, _)| j < i));
        }
        for q in 0..8 {
            let s: f64 = B.iter().map(|&(j, b)| b * C[j].powi(q)).sum();
            assert!(close(s, 1.0 / f64::from(q + 1)), "b.c^{q} = {s}");
        }
        // b.(A c^6) = 1/56 (one of the order-8 conditions using A).
        let ac6 = |i: usize| A[i].iter().map(|&(j, a)| a * C[j].powi(6)).sum::<f64>();
        let s: f64 = B.iter().map(|&(i, b)| b * ac6(i)).sum();
        assert!(close(s, 1.0 / 56.0), "b.A c^6 = {s}");
        assert!(close(E5.iter().map(|&(_, e)| e).sum(), 0.0));
        assert!(close(BHH.iter().map(|&(_, e)| e).sum(), 1.0));
        for row in D {
            assert!(close(row.iter().sum(), 0.0));
        }
    }

    #[test]
    fn gauss_collocation_conditions() {
        fn check<const S: usize>(t: gauss::Collocation<S>) {
            assert!(close(t.b.iter().sum(), 1.0));
            for q in 0..2 * S as i32 {
                let s: f64 = t.b.iter().zip(t.c).map(|(b, c)| b * c.powi(q)).sum();
                assert!(close(s, 1.0 / f64::from(q + 1)), "b.c^{q}");
            }
            for i in 0..S {
                for q in 0..S as i32 {
                    let s: f64 = (0..S).map(|j| t.a[i][j] * t.c[j].powi(q)).sum();
                    assert!(
                        close(s, t.c[i].powi(q + 1) / f64::from(q + 1)),
                        "C({q}) row {i}"
                    );
                }
            }
        }
        check(gauss::GAUSS2);
        check(gauss::GAUSS3);
    }
}
