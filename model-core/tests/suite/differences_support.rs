//! Finite differences for the sensitivity tests (`fit_core.rs`, `fit_error_norm.rs`):
//! a Richardson-extrapolated central difference, the infinity norm, and an entry-by-entry
//! comparison that names the failing entry.

/// Richardson-extrapolated central difference of a vector function along x0_j:
/// (4 D(h/2) - D(h)) / 3 with D(h) = (f(x + h) - f(x - h)) / 2h, error O(h^4).
pub fn richardson<F: FnMut(&[f64]) -> Vec<f64>>(
    mut f: F,
    x0: &[f64],
    j: usize,
    h: f64,
) -> Vec<f64> {
    let mut central = |h: f64| {
        let (mut xp, mut xm) = (x0.to_vec(), x0.to_vec());
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (f(&xp), f(&xm));
        fp.iter()
            .zip(&fm)
            .map(|(a, b)| (a - b) / (2.0 * h))
            .collect::<Vec<_>>()
    };
    let (d1, d2) = (central(h), central(0.5 * h));
    d1.iter()
        .zip(&d2)
        .map(|(a, b)| (4.0 * b - a) / 3.0)
        .collect()
}

/// max_i |v_i|.
pub fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// |a - b| <= rel |b| + floor, entry by entry, with a message naming the entry.
/// Returns the largest |a - b| / (|b| + floor / rel), the relative error achieved.
pub fn assert_close(what: &str, analytic: &[f64], fd: &[f64], rel: f64, floor: f64) -> f64 {
    assert_eq!(analytic.len(), fd.len());
    let mut worst = 0.0f64;
    for (j, (a, b)) in analytic.iter().zip(fd).enumerate() {
        assert!(
            (a - b).abs() <= rel * b.abs() + floor,
            "{what}[{j}]: analytic {a:e}, finite differences {b:e} (diff {:e})",
            (a - b).abs()
        );
        worst = worst.max((a - b).abs() / (b.abs() + floor / rel));
    }
    worst
}
