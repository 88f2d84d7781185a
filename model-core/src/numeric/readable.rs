//! A number in an error message: the shortest decimal that reads back as the same
//! `f64`, in scientific notation when it is very large or very small (1e300 rather
//! than 301 digits, 1e-20 rather than twenty zeros).

use std::fmt;

/// Displays its `f64` as described in the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Readable(pub f64);

impl fmt::Display for Readable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x != 0.0 && x.is_finite() && !(1e-5..1e16).contains(&x.abs()) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Readable;

    #[test]
    fn extremes_are_scientific_and_the_rest_plain() {
        let shown = |x: f64| Readable(x).to_string();
        assert_eq!(shown(1e300), "1e300");
        assert_eq!(shown(1e-20), "1e-20");
        assert_eq!(shown(-2.5e-300), "-2.5e-300");
        assert_eq!(shown(0.5), "0.5");
        assert_eq!(shown(-1.0), "-1");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(123456.75), "123456.75");
        assert_eq!(shown(f64::NAN), "NaN");
        assert_eq!(shown(f64::INFINITY), "inf");
        for x in [1e300, 1e-20, 3.0e-7, 0.1 + 0.2] {
            assert_eq!(shown(x).parse::<f64>().expect("a number"), x);
        }
    }
}
