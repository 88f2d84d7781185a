//! Bracketing root finding, the one root finder of the crate: Brent's method (R. P.
//! Brent, *Algorithms for Minimization without Derivatives*, Prentice-Hall 1973,
//! Chapter 4): inverse quadratic interpolation and secant steps, with bisection
//! whenever they do not shrink the bracket fast enough, so it never does worse than
//! bisection.
//!
//! Every entry point takes the function and the bracket in one order, `(g, a, g(a), b,
//! g(b), ...)`: [`brent`] itself; [`locate_crossing`] for event location on dense
//! output (the end of the final bracket past the crossing, to a time tolerance);
//! [`bracketed_root`] for a zero to machine precision (the gait numbers' interpolants).

/// A bracket [`near`, `far`] (in either order) around a zero, at most about `2 tol`
/// wide on return, with `g(near)` and `g(far)` of opposite signs or one of them zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bracket {
    /// The end with the smaller |g| (Brent's best estimate).
    pub best: f64,
    /// g(best).
    pub g_best: f64,
    /// The other end.
    pub other: f64,
    /// g(other).
    pub g_other: f64,
}

/// Brent's method on [a, b], given g(a) = `ga` and g(b) = `gb` of opposite signs (or
/// one zero). Stops when the bracket is narrower than 4 eps |t| + `tol` (so the zero
/// is within that of either end) or an exact zero is hit. `max_evaluations` bounds the
/// work (60 is far more than needed for tol = 1e-12 over a step: bisection alone
/// takes about 40).
pub fn brent<F: FnMut(f64) -> f64>(
    mut g: F,
    mut a: f64,
    mut ga: f64,
    mut b: f64,
    mut gb: f64,
    tol: f64,
    max_evaluations: usize,
) -> Bracket {
    let mut c = a;
    let mut gc = ga;
    let mut d = b - a;
    let mut e = d;
    let mut evaluations = 0;
    loop {
        if (gb > 0.0 && gc > 0.0) || (gb < 0.0 && gc < 0.0) {
            c = a;
            gc = ga;
            d = b - a;
            e = d;
        }
        if gc.abs() < gb.abs() {
            a = b;
            b = c;
            c = a;
            ga = gb;
            gb = gc;
            gc = ga;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || gb == 0.0 || evaluations >= max_evaluations {
            return Bracket {
                best: b,
                g_best: gb,
                other: c,
                g_other: gc,
            };
        }
        if e.abs() >= tol1 && ga.abs() > gb.abs() {
            let s = gb / ga;
            let (mut p, mut q);
            if a == c {
                // Secant step.
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                // Inverse quadratic interpolation through a, b, c.
                let qa = ga / gc;
                let r = gb / gc;
                p = s * (2.0 * xm * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        ga = gb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        gb = g(b);
        evaluations += 1;
    }
}

/// Locates a sign change of g on [t0, t1] (with g(t0) = `g0` != 0 and g(t1) = `g1` of
/// the other sign or zero) and returns the end of the final bracket on the far side of
/// the crossing: a time within `tol` (plus a few ulps of t) after the zero at which g
/// has already changed sign, or is exactly zero. Restarting an integration from there
/// does not see the same crossing again.
pub fn locate_crossing<F: FnMut(f64) -> f64>(
    g: F,
    t0: f64,
    g0: f64,
    t1: f64,
    g1: f64,
    tol: f64,
) -> f64 {
    if g1 == 0.0 {
        return t1;
    }
    let br = brent(g, t0, g0, t1, g1, 0.5 * tol, 200);
    let after = |v: f64| v == 0.0 || (v > 0.0) == (g1 > 0.0);
    if !after(br.g_best) && after(br.g_other) {
        br.other
    } else {
        // `best` is past the crossing (or exactly on the zero); with a valid bracket one
        // of the two ends always is.
        br.best
    }
}

/// The zero of g on [a, b], given g(a) = `ga` and g(b) = `gb` of opposite signs (or one
/// of them zero), to machine precision: Brent's method until the bracket is a few ulps
/// of the root wide (at most 200 evaluations), returning the end with the smaller |g|.
pub fn bracketed_root<F: FnMut(f64) -> f64>(g: F, a: f64, ga: f64, b: f64, gb: f64) -> f64 {
    // The smallest normal number as the absolute tolerance: zero for all practical
    // purposes, but never a step of exactly zero near a root at 0.
    brent(g, a, ga, b, gb, f64::MIN_POSITIVE, 200).best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_cos_zero_after_the_crossing() {
        let root = std::f64::consts::FRAC_PI_2;
        let t = locate_crossing(f64::cos, 1.0, 1.0f64.cos(), 2.0, 2.0f64.cos(), 1e-12);
        assert!((t - root).abs() <= 1e-12, "{t}");
        assert!(t.cos() <= 0.0);
    }

    #[test]
    fn handles_a_flat_then_steep_function() {
        // g = t^9 - 1e-9 has its zero at t = 0.1; nearly flat near the zero.
        let g = |t: f64| t.powi(9) - 1e-9;
        let t = locate_crossing(g, 0.0, g(0.0), 1.0, g(1.0), 1e-12);
        assert!((t - 0.1).abs() <= 1e-12, "{t}");
    }

    #[test]
    fn bracketed_root_reaches_machine_precision() {
        // cos has its zero at pi/2; the bracket may be given in either order.
        let root = std::f64::consts::FRAC_PI_2;
        let t = bracketed_root(f64::cos, 1.0, 1.0f64.cos(), 2.0, 2.0f64.cos());
        assert!((t - root).abs() <= 4.0 * f64::EPSILON * root, "{t}");
        let t = bracketed_root(f64::cos, 2.0, 2.0f64.cos(), 1.0, 1.0f64.cos());
        assert!((t - root).abs() <= 4.0 * f64::EPSILON * root, "{t}");
        // An exact zero at an end is returned as it is.
        assert_eq!(bracketed_root(|x| x - 1.0, 1.0, 0.0, 3.0, 2.0), 1.0);
        assert_eq!(bracketed_root(|x| x - 3.0, 1.0, -2.0, 3.0, 0.0), 3.0);
        // A root at zero, where a relative tolerance alone would ask for no width.
        let t = bracketed_root(|x: f64| x * (1.0 + x * x), -1.0, -2.0, 0.5, 0.625);
        assert!(t.abs() < 1e-300, "{t}");
    }
}
