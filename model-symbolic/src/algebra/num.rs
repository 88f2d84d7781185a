//! Exact rational numbers with a floating-point fallback, the coefficients of
//! expressions. Rationals keep derived coefficients such as 1/2 exact; a declaration's
//! decimal literals (and any rational that would overflow) become floats.

use std::cmp::Ordering;
use std::fmt;
use std::hash::{Hash, Hasher};

/// A numeric coefficient: an exact rational p/q (q > 0, lowest terms) or a float.
#[derive(Clone, Copy, Debug)]
pub enum Num {
    /// p/q in lowest terms with q > 0.
    Rat(i64, i64),
    /// A floating-point value (from a literal or an overflow).
    Float(f64),
}

fn gcd(mut a: i64, mut b: i64) -> i64 {
    a = a.abs();
    b = b.abs();
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a
}

impl Num {
    /// Zero.
    pub const ZERO: Num = Num::Rat(0, 1);
    /// One.
    pub const ONE: Num = Num::Rat(1, 1);
    /// Minus one.
    pub const MINUS_ONE: Num = Num::Rat(-1, 1);

    /// The rational p/q, normalised. Panics if q is zero (a programming error).
    pub fn rat(p: i64, q: i64) -> Num {
        assert!(q != 0, "rational with zero denominator");
        let g = gcd(p, q).max(1);
        let (p, q) = (p / g, q / g);
        if q < 0 {
            Num::Rat(-p, -q)
        } else {
            Num::Rat(p, q)
        }
    }

    /// An integer.
    pub fn int(n: i64) -> Num {
        Num::Rat(n, 1)
    }

    /// The value as f64.
    pub fn to_f64(self) -> f64 {
        match self {
            Num::Rat(p, q) => p as f64 / q as f64,
            Num::Float(x) => x,
        }
    }

    /// True for exact or floating zero.
    pub fn is_zero(self) -> bool {
        self.to_f64() == 0.0
    }

    /// True for exactly one (rational or float).
    pub fn is_one(self) -> bool {
        self.to_f64() == 1.0
    }

    /// True if strictly negative.
    pub fn is_negative(self) -> bool {
        self.to_f64() < 0.0
    }

    /// Integer power; None for 0 to a negative power.
    pub fn powi(self, k: i32) -> Option<Num> {
        if k < 0 && self.is_zero() {
            return None;
        }
        match self {
            Num::Rat(p, q) => {
                let (base_p, base_q) = if k < 0 { (q, p) } else { (p, q) };
                let mut num: i128 = 1;
                let mut den: i128 = 1;
                for _ in 0..k.unsigned_abs() {
                    num = num.checked_mul(base_p as i128)?;
                    den = den.checked_mul(base_q as i128)?;
                    if num.abs() > i64::MAX as i128 || den.abs() > i64::MAX as i128 {
                        return Some(Num::Float(self.to_f64().powi(k)));
                    }
                }
                Some(Self::from_i128(num, den))
            }
            Num::Float(x) => Some(Num::Float(x.powi(k))),
        }
    }

    fn from_i128(num: i128, den: i128) -> Num {
        let mut a = num.abs();
        let mut b = den.abs();
        while b != 0 {
            let t = a % b;
            a = b;
            b = t;
        }
        let g = a.max(1);
        let (mut p, mut q) = (num / g, den / g);
        if q < 0 {
            p = -p;
            q = -q;
        }
        if p.abs() <= i64::MAX as i128 && q <= i64::MAX as i128 {
            Num::Rat(p as i64, q as i64)
        } else {
            Num::Float(num as f64 / den as f64)
        }
    }
}

impl PartialEq for Num {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Num {}

impl Hash for Num {
    fn hash<H: Hasher>(&self, state: &mut H) {
        match *self {
            Num::Rat(p, q) => {
                0u8.hash(state);
                p.hash(state);
                q.hash(state);
            }
            Num::Float(x) => {
                1u8.hash(state);
                x.to_bits().hash(state);
            }
        }
    }
}

impl PartialOrd for Num {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A total order: by value, then rationals before floats of equal value.
impl Ord for Num {
    fn cmp(&self, other: &Self) -> Ordering {
        match (*self, *other) {
            (Num::Rat(a, b), Num::Rat(c, d)) => {
                ((a as i128) * (d as i128)).cmp(&((c as i128) * (b as i128)))
            }
            (Num::Float(x), Num::Float(y)) => x.total_cmp(&y),
            (Num::Rat(..), Num::Float(_)) => self
                .to_f64()
                .total_cmp(&other.to_f64())
                .then(Ordering::Less),
            (Num::Float(_), Num::Rat(..)) => self
                .to_f64()
                .total_cmp(&other.to_f64())
                .then(Ordering::Greater),
        }
    }
}

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Num::Rat(p, 1) => write!(f, "{p}"),
            Num::Rat(p, q) => write!(f, "{p}/{q}"),
            Num::Float(x) => {
                if x == x.trunc() && x.abs() < 1e15 {
                    write!(f, "{x:.1}")
                } else {
                    write!(f, "{x}")
                }
            }
        }
    }
}

/// Sum: exact for two rationals (unless the result overflows `i64`), else in f64.
impl std::ops::Add for Num {
    type Output = Num;
    fn add(self, other: Num) -> Num {
        match (self, other) {
            (Num::Rat(a, b), Num::Rat(c, d)) => {
                let num = (a as i128) * (d as i128) + (c as i128) * (b as i128);
                let den = (b as i128) * (d as i128);
                Num::from_i128(num, den)
            }
            _ => Num::Float(self.to_f64() + other.to_f64()),
        }
    }
}

/// Product: exact for two rationals (unless the result overflows `i64`), else in f64.
impl std::ops::Mul for Num {
    type Output = Num;
    fn mul(self, other: Num) -> Num {
        match (self, other) {
            (Num::Rat(a, b), Num::Rat(c, d)) => {
                Num::from_i128((a as i128) * (c as i128), (b as i128) * (d as i128))
            }
            _ => Num::Float(self.to_f64() * other.to_f64()),
        }
    }
}

/// Negation.
impl std::ops::Neg for Num {
    type Output = Num;
    fn neg(self) -> Num {
        match self {
            Num::Rat(p, q) => Num::Rat(-p, q),
            Num::Float(x) => Num::Float(-x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rationals_are_exact_and_normalised() {
        assert_eq!(Num::rat(2, -4), Num::Rat(-1, 2));
        assert_eq!(Num::rat(1, 2) + Num::rat(1, 3), Num::Rat(5, 6));
        assert_eq!(Num::rat(2, 3) * Num::rat(3, 4), Num::Rat(1, 2));
        assert_eq!(Num::rat(2, 3).powi(-2), Some(Num::Rat(9, 4)));
        assert_eq!(Num::ZERO.powi(-1), None);
    }

    #[test]
    fn floats_absorb_rationals() {
        assert_eq!((Num::Float(0.5) + Num::rat(1, 2)).to_f64(), 1.0);
        assert!(matches!(Num::Float(0.5) * Num::ONE, Num::Float(_)));
    }
}
