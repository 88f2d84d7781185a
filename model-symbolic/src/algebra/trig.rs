//! Sine and cosine for the generated dynamics: faster than the platform's libm on the
//! angles a limb takes, and accurate to under one unit in the last place (0.77 ulp at
//! worst in the tests below, against glibc's 0.51).
//!
//! Trigonometry was about 60 % of a bare DOP853 run of the paper leg, since every
//! right-hand side takes the sines and cosines of its angles and their differences.
//! The platform's `sin`, `cos` and `sin_cos` are general (any argument, up to 1e308)
//! and are called through the dynamic linker; these are inlined, with a short path
//! for the arguments a joint angle takes.
//!
//! The method is fdlibm's (Sun Microsystems, 1993; the FreeBSD msun versions of
//! `k_sin.c`, `k_cos.c` and `e_rem_pio2.c`), whose polynomial coefficients are used
//! here:
//!
//! - |x| ≤ π/4: the kernel polynomials directly, sin to degree 13 and cos to degree
//!   14 (each within 2^-58 of the function on that interval);
//! - |x| below about 2^20 π/2: a Cody-Waite reduction x = n π/2 + r with π/2 split in 33-bit
//!   parts (each product n·part exact), carrying r as a head and a tail; a second
//!   round when the first cancels more than 16 bits and a third past 49 (x close to a
//!   multiple of π/2); then the kernels of r and a quadrant swap;
//! - anything else (larger, infinite or NaN): the platform's functions.
//!
//! No fused multiply-adds are used, so the results are the same on every x86-64 and
//! ARM build. They are not always the platform's bits (each is within an ulp of the
//! true value, as is glibc's), so the tests compare against the platform's values to
//! an ulp, and against exact identities.

/// sin x.
#[inline]
pub fn sin(x: f64) -> f64 {
    sin_cos(x).0
}

/// cos x.
#[inline]
pub fn cos(x: f64) -> f64 {
    sin_cos(x).1
}

/// (sin x, cos x), from one argument reduction.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax <= FRAC_PI_4 {
        if ax < TINY {
            // sin x = x and cos x = 1 to the last bit; also keeps the sign of -0.
            return (x, 1.0);
        }
        return (kernel_sin_exact(x), kernel_cos(x, 0.0));
    }
    if ax < MEDIUM {
        let (n, y0, y1) = reduce(x);
        let (s, c) = (kernel_sin(y0, y1), kernel_cos(y0, y1));
        return match n & 3 {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        };
    }
    x.sin_cos()
}

const FRAC_PI_4: f64 = std::f64::consts::FRAC_PI_4;
/// Below 2^-27, x³/6 is under half an ulp of x.
const TINY: f64 = 7.450580596923828e-09;
/// A hair above 2^20 π/2, inside fdlibm's medium case (high word up to 0x413921fb):
/// below it n <= 2^20, so each n·(33-bit part) product is exact (n = 2^20 being a
/// power of two).
const MEDIUM: f64 = 1647099.3612463754;

/// 2/π.
const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
/// π/2 = PIO2_1 + PIO2_1T, PIO2_1 its first 33 bits.
const PIO2_1: f64 = 1.5707963267341256;
const PIO2_1T: f64 = 6.077100506506192e-11;
/// PIO2_1T = PIO2_2 + PIO2_2T, PIO2_2 the next 33 bits.
const PIO2_2: f64 = 6.077100506303966e-11;
const PIO2_2T: f64 = 2.0222662487959506e-21;
/// PIO2_2T = PIO2_3 + PIO2_3T, PIO2_3 the next 33 bits.
const PIO2_3: f64 = 2.0222662487111665e-21;
const PIO2_3T: f64 = 8.4784276603689e-32;

/// x = n π/2 + (y0 + y1), |y0 + y1| ≤ π/4 (a hair over at the rounding of n), for
/// π/4 < |x| < 2^20 π/2.
#[inline]
fn reduce(x: f64) -> (i64, f64, f64) {
    // Round to nearest (ties away); the halfway case only picks the other quadrant
    // of an argument at exactly π/4 from both, which the kernels cover.
    let f = (x * INV_PIO2).round();
    let n = f as i64;
    let mut r = x - f * PIO2_1;
    let mut w = f * PIO2_1T;
    let mut y0 = r - w;
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i64;
    let e = exponent(x);
    // A further round subtracts the next 33 bits of π/2 (`part`, with what is left of
    // π/2 after it, `tail`) when the last one cancelled more than `bits` bits.
    for (bits, part, tail) in [(16, PIO2_2, PIO2_2T), (49, PIO2_3, PIO2_3T)] {
        if e - exponent(y0) <= bits {
            break;
        }
        let t = r;
        w = f * part;
        r = t - w;
        w = f * tail - ((t - r) - w);
        y0 = r - w;
    }
    let y1 = (r - y0) - w;
    (n, y0, y1)
}

// fdlibm's k_sin.c: sin x ≈ x + S1 x³ + ... + S6 x¹³ on [-π/4, π/4].
const S1: f64 = -0.16666666666666632;
const S2: f64 = 0.00833333333332249;
const S3: f64 = -0.0001984126982985795;
const S4: f64 = 2.7557313707070068e-06;
const S5: f64 = -2.5050760253406863e-08;
const S6: f64 = 1.58969099521155e-10;

/// sin(x + y) for |x| ≤ π/4 (a hair over), y a tail below half an ulp of x.
#[inline(always)]
fn kernel_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    // The tail y enters at first order: sin(x + y) = sin x + y cos x, cos x = 1 - z/2.
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// sin x for |x| ≤ π/4: [`kernel_sin`] without a tail.
#[inline(always)]
fn kernel_sin_exact(x: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    x + z * x * (S1 + z * r)
}

/// cos(x + y) for |x| ≤ π/4 (a hair over), y a tail below half an ulp of x.
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    const C1: f64 = 0.0416666666666666;
    const C2: f64 = -0.001388888888887411;
    const C3: f64 = 2.480158728947673e-05;
    const C4: f64 = -2.7557314351390663e-07;
    const C5: f64 = 2.087572321298175e-09;
    const C6: f64 = -1.1359647557788195e-11;
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    // 1 - hz rounded, and what the rounding lost, added back with the polynomial.
    one_minus + (((1.0 - one_minus) - hz) + (z * r - x * y))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance of two finite values in units in the last place.
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        // Ordered keys: the bit patterns of negative values reversed below zero.
        let key = |v: f64| {
            let bits = v.to_bits() as i64;
            if bits < 0 {
                i64::MIN - bits
            } else {
                bits
            }
        };
        key(a).abs_diff(key(b))
    }

    /// xorshift64 arguments uniform on [-range, range].
    fn arguments(seed: u64, range: f64, count: usize) -> impl Iterator<Item = f64> {
        let mut state = seed;
        (0..count).map(move |_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            (2.0 * u - 1.0) * range
        })
    }

    /// A double-double (hi + lo, |lo| <= ulp(hi)/2): about 106 bits, enough for a
    /// reference sine and cosine that owes nothing to any libm.
    #[derive(Clone, Copy)]
    struct Dd(f64, f64);

    impl Dd {
        fn two_sum(a: f64, b: f64) -> Dd {
            let s = a + b;
            let v = s - a;
            Dd(s, (a - (s - v)) + (b - v))
        }
        /// a * b exactly, by Dekker's split (no fused multiply-add needed).
        fn two_prod(a: f64, b: f64) -> Dd {
            let split = |x: f64| {
                let t = 134_217_729.0 * x;
                let hi = t - (t - x);
                (hi, x - hi)
            };
            let p = a * b;
            let ((ah, al), (bh, bl)) = (split(a), split(b));
            Dd(p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
        }
        fn add(self, o: Dd) -> Dd {
            let s = Dd::two_sum(self.0, o.0);
            let t = s.1 + self.1 + o.1;
            Dd::two_sum(s.0, t)
        }
        fn mul(self, o: Dd) -> Dd {
            let p = Dd::two_prod(self.0, o.0);
            let t = p.1 + self.0 * o.1 + self.1 * o.0;
            Dd::two_sum(p.0, t)
        }
        fn div_f64(self, d: f64) -> Dd {
            let q = self.0 / d;
            let r = self.add(Dd::two_prod(q, d).neg());
            Dd::two_sum(q, r.0 / d)
        }
        fn neg(self) -> Dd {
            Dd(-self.0, -self.1)
        }
    }

    /// π/2 to 106 bits (its double and the double nearest the remainder).
    const PIO2_DD: Dd = Dd(std::f64::consts::FRAC_PI_2, 6.123_233_995_736_766e-17);

    /// (sin x, cos x) in double-double: x - n π/2 in double-double, then the Taylor
    /// series of the remainder (|r| <= π/4, 30 terms: the last below 2^-120).
    fn reference(x: f64) -> (Dd, Dd) {
        let n = (x / std::f64::consts::FRAC_PI_2).round();
        let r = Dd(x, 0.0).add(PIO2_DD.mul(Dd(n, 0.0)).neg());
        let r2 = r.mul(r);
        let (mut sin, mut cos) = (Dd(0.0, 0.0), Dd(0.0, 0.0));
        let (mut term_s, mut term_c) = (r, Dd(1.0, 0.0));
        for k in 0..30 {
            sin = sin.add(term_s);
            cos = cos.add(term_c);
            let (ks, kc) = ((2 * k + 2) as f64, (2 * k + 1) as f64);
            term_s = term_s.mul(r2).neg().div_f64(ks * (ks + 1.0));
            term_c = term_c.mul(r2).neg().div_f64(kc * (kc + 1.0));
        }
        match (n as i64).rem_euclid(4) {
            0 => (sin, cos),
            1 => (cos, sin.neg()),
            2 => (sin.neg(), cos.neg()),
            _ => (cos.neg(), sin),
        }
    }

    /// |approx - exact| in ulps of the exact value (fractional).
    fn error_ulps(approx: f64, exact: Dd) -> f64 {
        let e = exact.0;
        let ulp = f64::from_bits(e.abs().to_bits() + 1) - e.abs();
        ((approx - e) - exact.1).abs() / ulp
    }

    #[test]
    fn under_one_ulp_against_an_independent_double_double_reference() {
        // Every branch: the direct kernels, the reduction (one quadrant and many).
        for (seed, range) in [(1, FRAC_PI_4), (2, 3.2), (3, 40.0), (4, 2.0e4)] {
            let (mut worst, mut platform): (f64, f64) = (0.0, 0.0);
            for x in arguments(seed, range, 200_000) {
                let (s, c) = sin_cos(x);
                let (rs, rc) = reference(x);
                worst = worst.max(error_ulps(s, rs)).max(error_ulps(c, rc));
                let (ps, pc) = x.sin_cos();
                platform = platform.max(error_ulps(ps, rs)).max(error_ulps(pc, rc));
            }
            // (The platform's worst is printed for comparison, not asserted: it is
            // not ours.)
            println!("|x| <= {range}: worst {worst:.3} ulp, the platform's {platform:.3} ulp");
            assert!(worst < 1.0, "|x| <= {range}: worst error {worst} ulp");
        }
    }

    /// The doubles just above and below a positive finite x.
    fn above(x: f64) -> f64 {
        f64::from_bits(x.to_bits() + 1)
    }
    fn below(x: f64) -> f64 {
        f64::from_bits(x.to_bits() - 1)
    }

    fn assert_within_an_ulp_of_the_platform(x: f64) {
        let (s, c) = sin_cos(x);
        assert!(
            ulps(s, x.sin()) <= 1,
            "sin {x:?}: {s:?} against {:?}",
            x.sin()
        );
        assert!(
            ulps(c, x.cos()) <= 1,
            "cos {x:?}: {c:?} against {:?}",
            x.cos()
        );
    }

    #[test]
    fn within_an_ulp_of_the_platform() {
        for (seed, range) in [(5, 1.0), (6, 10.0), (7, 1.0e3), (8, 1.0e6)] {
            for x in arguments(seed, range, 200_000) {
                assert_within_an_ulp_of_the_platform(x);
            }
        }
    }

    #[test]
    fn near_multiples_of_a_right_angle_the_reduction_keeps_every_bit() {
        // Where x - n π/2 cancels most of x's bits (the second and third rounds of the
        // reduction): the doubles at and next to n π/2.
        for n in 1..100_000i64 {
            let x0 = n as f64 * std::f64::consts::FRAC_PI_2;
            for x in [x0, above(x0), below(x0)] {
                assert_within_an_ulp_of_the_platform(x);
            }
        }
    }

    #[test]
    fn symmetric_exactly_and_on_the_unit_circle() {
        for x in arguments(9, 50.0, 100_000) {
            let (s, c) = sin_cos(x);
            let (sn, cn) = sin_cos(-x);
            assert_eq!(sn.to_bits(), (-s).to_bits(), "sin is odd at {x:?}");
            assert_eq!(cn.to_bits(), c.to_bits(), "cos is even at {x:?}");
            assert!((s * s + c * c - 1.0).abs() <= 3.0 * f64::EPSILON, "{x:?}");
            assert_eq!((sin(x), cos(x)), (s, c));
        }
    }

    #[test]
    fn special_values() {
        assert_eq!(sin_cos(0.0).0.to_bits(), 0.0f64.to_bits());
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
        assert_eq!(sin_cos(0.0).1, 1.0);
        let tiny = 1.0e-300;
        assert_eq!(sin_cos(tiny), (tiny, 1.0));
        assert_eq!(sin_cos(f64::MIN_POSITIVE / 4.0).0, f64::MIN_POSITIVE / 4.0);
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
        }
        // Beyond the reduction's range: the platform's functions, bit for bit.
        for x in [MEDIUM, 1.0e7, -3.0e15, 1.0e300] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        // Both sides of every branch boundary.
        for b in [TINY, FRAC_PI_4, MEDIUM] {
            for x in [below(b), b, above(b)] {
                assert_within_an_ulp_of_the_platform(x);
            }
        }
    }
}
