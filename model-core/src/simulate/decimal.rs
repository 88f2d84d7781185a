//! Shortest round-trip decimals for CSV cells, written fast: the fewest significant
//! digits that read back to the same f64, positional (`0.15707963267948966`, `-44.06`)
//! unless scientific notation is shorter (`6.4e28`, `1.5e-7`, `1e3`, where positional
//! would spell out 29 digits, six leading zeros or three trailing ones); `0`, `-0`, `NaN`, `inf`.
//! Every form reads back with Rust's, C's and Python's float parsers.
//!
//! A 1000 s trajectory sampled every 0.01 s is 600,000 numbers; with std's formatting
//! they took about half of `limb simulate`'s time. The digits come from the zmij crate
//! (the Schubfach algorithm: the shortest digit string that reads back to the same
//! f64, the closest to the exact value when several are as short, which is what std
//! prints too); only their notation is chosen here. The digits are those of
//! `format!("{v}")` except when the exact value lies halfway between the two closest
//! shortest strings (1690060720831323.25 at a spacing of 0.25): std rounds the last
//! digit up, zmij to even. Either string reads back to the same f64. Tested on special
//! values and on a million random bit patterns.

/// Appends `v` to `out` in the shorter of positional and scientific notation (the
/// positional one when they are as long).
pub fn push_shortest(out: &mut Vec<u8>, v: f64) {
    if !v.is_finite() {
        out.extend_from_slice(if v.is_nan() {
            b"NaN"
        } else if v > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    if v == 0.0 {
        out.extend_from_slice(if v.is_sign_negative() { b"-0" } else { b"0" });
        return;
    }
    let mut buffer = zmij::Buffer::new();
    let text = buffer.format_finite(v).as_bytes();
    // Positional with a fraction and at most two zeros after the point (most numbers
    // of a trajectory): already the shortest notation. An exponent has at most three
    // digits and a sign, so its 'e' is among the last five bytes; the point of a
    // positional number is near the front, where the search stops. (`contains` was a
    // memchr call per number; a loop over every byte was a third of this function's
    // time.)
    #[allow(clippy::manual_contains)] // `contains` on bytes is the memchr call above
    let has_e = text[text.len().saturating_sub(5)..]
        .iter()
        .any(|&c| c == b'e');
    #[allow(clippy::manual_contains)]
    let has_point = || text.iter().any(|&c| c == b'.');
    let unsigned = text.strip_prefix(b"-").unwrap_or(text);
    if !has_e && !text.ends_with(b".0") && !unsigned.starts_with(b"0.00") && has_point() {
        out.extend_from_slice(text);
        return;
    }
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    // text = mantissa [e exponent]; mantissa = digits with at most one '.'.
    let (mantissa, exponent) = match text.iter().position(|&c| c == b'e') {
        Some(k) => (&text[..k], parse_exponent(&text[k + 1..])),
        None => (text, 0),
    };
    let mut digits = [0u8; 32];
    let mut n = 0;
    let mut point = None;
    for &c in mantissa {
        if c == b'.' {
            point = Some(n);
        } else {
            digits[n] = c;
            n += 1;
        }
    }
    // value = 0.d1 d2 ... dn x 10^decimal_point, after dropping leading zeros (0.001)
    // and trailing zeros (1.0, 100).
    let mut decimal_point = point.unwrap_or(n) as i32 + exponent;
    let mut start = 0;
    while start < n && digits[start] == b'0' {
        start += 1;
        decimal_point -= 1;
    }
    let mut end = n;
    while end > start && digits[end - 1] == b'0' {
        end -= 1;
    }
    let digits = &digits[start..end];
    if negative {
        out.push(b'-');
    }
    let len = digits.len() as i32;
    let positional_len = if decimal_point <= 0 {
        2 - decimal_point + len
    } else if decimal_point >= len {
        decimal_point
    } else {
        len + 1
    };
    // d[.ddd]e<exponent>, the exponent of the first digit.
    let scientific_exponent = decimal_point - 1;
    let exponent_text = scientific_exponent.to_string();
    let scientific_len = len + i32::from(len > 1) + 1 + exponent_text.len() as i32;
    if scientific_len < positional_len {
        out.push(digits[0]);
        if len > 1 {
            out.push(b'.');
            out.extend_from_slice(&digits[1..]);
        }
        out.push(b'e');
        out.extend_from_slice(exponent_text.as_bytes());
    } else if decimal_point <= 0 {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', (-decimal_point) as usize));
        out.extend_from_slice(digits);
    } else if decimal_point >= len {
        out.extend_from_slice(digits);
        out.extend(std::iter::repeat_n(b'0', (decimal_point - len) as usize));
    } else {
        let (int, frac) = digits.split_at(decimal_point as usize);
        out.extend_from_slice(int);
        out.push(b'.');
        out.extend_from_slice(frac);
    }
}

fn parse_exponent(text: &[u8]) -> i32 {
    let (sign, text) = match text.split_first() {
        Some((b'-', rest)) => (-1, rest),
        Some((b'+', rest)) => (1, rest),
        _ => (1, text),
    };
    sign * text
        .iter()
        .fold(0i32, |acc, &c| acc * 10 + i32::from(c - b'0'))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(v: f64) -> String {
        let mut out = Vec::new();
        push_shortest(&mut out, v);
        String::from_utf8(out).unwrap()
    }

    /// The reference, from std alone: the digits of `format!("{v}")` (shortest round
    /// trip) in whichever of std's positional `{}` and scientific `{:e}` is shorter,
    /// the positional one on a tie.
    fn reference(v: f64) -> String {
        if !v.is_finite() || v == 0.0 {
            return format!("{v}");
        }
        let (positional, scientific) = (format!("{v}"), format!("{v:e}"));
        if scientific.len() < positional.len() {
            scientific
        } else {
            positional
        }
    }

    #[test]
    fn special_and_round_values_are_the_shorter_notation() {
        for (v, expected) in [
            (0.0, "0"),
            (-0.0, "-0"),
            (1.0, "1"),
            (-1.0, "-1"),
            (0.1, "0.1"),
            (0.01, "0.01"),
            (0.001, "1e-3"),
            (0.0001, "1e-4"),
            (0.000123, "1.23e-4"),
            (0.00123, "0.00123"),
            (1e-5, "1e-5"),
            (1e-7, "1e-7"),
            (123456789.0, "123456789"),
            (100.0, "100"),
            (1000.0, "1e3"),
            (10000.0, "1e4"),
            (100000.0, "1e5"),
            (1e15, "1e15"),
            (1e16, "1e16"),
            (1e21, "1e21"),
            (1e22, "1e22"),
            (1e300, "1e300"),
            (f64::MAX, "1.7976931348623157e308"),
            (f64::MIN_POSITIVE, "2.2250738585072014e-308"),
            (5e-324, "5e-324"),
            (-40.428547639490446, "-40.428547639490446"),
            (0.37200000000000005, "0.37200000000000005"),
            (6.4e28, "6.4e28"),
            (-1.2e-9, "-1.2e-9"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(text(v), expected, "{v:e}");
            assert_eq!(text(v), reference(v), "{v:e}");
        }
    }

    #[test]
    fn random_bit_patterns_are_the_shorter_of_stds_notations() {
        // Uniform bit patterns cover every exponent; values near 1 cover the
        // trajectories' numbers.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let count = if cfg!(debug_assertions) {
            100_000
        } else {
            1_000_000
        };
        let mut ties = 0;
        for k in 0..count {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let v = if k % 2 == 0 {
                f64::from_bits(state)
            } else {
                (state >> 11) as f64 / (1u64 << 53) as f64 * 100.0 - 50.0
            };
            let (ours, std) = (text(v), reference(v));
            if ours != std {
                // A tie in the last digit: the same length, the same digits before it,
                // and the same f64 read back.
                ties += 1;
                assert_eq!(ours.len(), std.len(), "{ours} {std}");
                let last = |s: &str| s.find('e').unwrap_or(s.len()) - 1;
                assert_eq!(ours[..last(&ours)], std[..last(&std)], "{ours} {std}");
                assert_eq!(
                    ours[last(&ours) + 1..],
                    std[last(&std) + 1..],
                    "{ours} {std}"
                );
            }
            if !v.is_nan() {
                assert_eq!(
                    ours.parse::<f64>().unwrap().to_bits(),
                    v.to_bits(),
                    "{ours}"
                );
            }
        }
        assert!(ties * 1_000 < count, "{ties} ties in {count}");
    }
}
