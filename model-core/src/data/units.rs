//! Units: conversion factors to SI, and a parser for quantities written with a unit.
//!
//! limb computes in SI (m, kg, kg m^2, s, rad). Table 1 of the paper is in cm, kg,
//! % and kg cm^2, and people type angles in degrees and cadences in steps per minute;
//! this module is the one place where such numbers become SI, and where the gait
//! numbers' cadence and speed are converted back to steps/min, steps/h and km/h.
//!
//! The parser ([`parse_quantity`] and the `parse_*` shorthands) insists on a unit:
//! a bare `9` is rejected, because it could equally be 9 rad or 9 degrees, and the
//! error lists the units that are accepted for the quantity.
//!
//! ```
//! use model_core::data::units::{parse_angle, parse_cadence};
//! let theta = parse_angle("9deg").unwrap();
//! assert!((theta - 9f64.to_radians()).abs() < 1e-15);
//! let cadence = parse_cadence("84/min").unwrap(); // steps per second
//! assert!((cadence - 1.4).abs() < 1e-12);
//! assert!(parse_angle("9").is_err());
//! ```

use std::fmt;

/// Metres per centimetre.
pub const M_PER_CM: f64 = 0.01;
/// Metres per millimetre.
pub const M_PER_MM: f64 = 0.001;
/// kg m^2 per kg cm^2 (1 cm^2 = 1e-4 m^2).
pub const KG_M2_PER_KG_CM2: f64 = 1e-4;
/// Seconds per minute.
pub const S_PER_MIN: f64 = 60.0;
/// Seconds per hour.
pub const S_PER_H: f64 = 3600.0;
/// m/s per km/h.
pub const M_PER_S_PER_KM_PER_H: f64 = 1000.0 / 3600.0;
/// km/h per m/s (exactly the double nearest 3.6, so that a speed in km/h is the same
/// number whether written `3.6 * v` or converted here).
pub const KM_PER_H_PER_M_PER_S: f64 = 3.6;

/// Rate (a cadence): per second to per minute (steps/s to steps/min).
pub fn per_s_to_per_min(per_s: f64) -> f64 {
    per_s * S_PER_MIN
}

/// Rate (a cadence): per second to per hour (steps/s to steps/h).
pub fn per_s_to_per_h(per_s: f64) -> f64 {
    per_s * S_PER_H
}

/// Speed: m/s to km/h.
pub fn m_per_s_to_km_per_h(m_per_s: f64) -> f64 {
    m_per_s * KM_PER_H_PER_M_PER_S
}

/// The kind of a quantity, which fixes its SI unit and the units accepted for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QuantityKind {
    /// Angle; SI rad.
    Angle,
    /// Angular velocity; SI rad/s.
    AngularVelocity,
    /// Time or duration; SI s.
    Time,
    /// Length; SI m.
    Length,
    /// Mass; SI kg.
    Mass,
    /// Cadence, steps per unit time; SI 1/s (steps per second).
    Cadence,
    /// Speed; SI m/s.
    Speed,
    /// Acceleration (gravity); SI m/s^2.
    Acceleration,
    /// Moment of inertia; SI kg m^2.
    MomentOfInertia,
    /// Mass density; SI kg/m^3.
    Density,
    /// Torque (a moment about a joint); SI N m.
    Torque,
    /// Rotational viscous damping (torque per angular velocity); SI N m s/rad.
    RotationalDamping,
    /// Rotational stiffness (torque per angle); SI N m/rad.
    RotationalStiffness,
}

impl QuantityKind {
    /// Human name of the kind, for messages.
    pub fn name(self) -> &'static str {
        match self {
            QuantityKind::Angle => "angle",
            QuantityKind::AngularVelocity => "angular velocity",
            QuantityKind::Time => "time",
            QuantityKind::Length => "length",
            QuantityKind::Mass => "mass",
            QuantityKind::Cadence => "cadence",
            QuantityKind::Speed => "speed",
            QuantityKind::Acceleration => "acceleration",
            QuantityKind::MomentOfInertia => "moment of inertia",
            QuantityKind::Density => "density",
            QuantityKind::Torque => "torque",
            QuantityKind::RotationalDamping => "rotational damping",
            QuantityKind::RotationalStiffness => "rotational stiffness",
        }
    }

    /// The name with its indefinite article, for messages: "an angle", "a time".
    pub fn with_article(self) -> String {
        let name = self.name();
        let article = if name.starts_with(['a', 'e', 'i', 'o', 'u']) {
            "an"
        } else {
            "a"
        };
        format!("{article} {name}")
    }

    /// The SI unit values of this kind are returned in.
    pub fn si_unit(self) -> &'static str {
        match self {
            QuantityKind::Angle => "rad",
            QuantityKind::AngularVelocity => "rad/s",
            QuantityKind::Time => "s",
            QuantityKind::Length => "m",
            QuantityKind::Mass => "kg",
            QuantityKind::Cadence => "1/s",
            QuantityKind::Speed => "m/s",
            QuantityKind::Acceleration => "m/s^2",
            QuantityKind::MomentOfInertia => "kg m^2",
            QuantityKind::Density => "kg/m^3",
            QuantityKind::Torque => "N m",
            QuantityKind::RotationalDamping => "N m s/rad",
            QuantityKind::RotationalStiffness => "N m/rad",
        }
    }

    /// Accepted units and their factor to SI (value_SI = value * factor).
    fn table(self) -> &'static [(&'static str, f64)] {
        use std::f64::consts::PI;
        const DEG: f64 = PI / 180.0;
        match self {
            QuantityKind::Angle => &[("rad", 1.0), ("deg", DEG), ("°", DEG)],
            QuantityKind::AngularVelocity => &[("rad/s", 1.0), ("deg/s", DEG), ("°/s", DEG)],
            QuantityKind::Time => &[("s", 1.0), ("ms", 1e-3), ("min", S_PER_MIN), ("h", S_PER_H)],
            QuantityKind::Length => &[("m", 1.0), ("cm", M_PER_CM), ("mm", M_PER_MM)],
            QuantityKind::Mass => &[("kg", 1.0), ("g", 1e-3)],
            QuantityKind::Cadence => &[
                ("/s", 1.0),
                ("/min", 1.0 / S_PER_MIN),
                ("/h", 1.0 / S_PER_H),
                ("1/s", 1.0),
                ("1/min", 1.0 / S_PER_MIN),
                ("1/h", 1.0 / S_PER_H),
                ("steps/s", 1.0),
                ("steps/min", 1.0 / S_PER_MIN),
                ("steps/h", 1.0 / S_PER_H),
            ],
            QuantityKind::Speed => &[("m/s", 1.0), ("km/h", M_PER_S_PER_KM_PER_H)],
            QuantityKind::Acceleration => &[
                ("m/s^2", 1.0),
                ("m/s2", 1.0),
                ("m s^-2", 1.0),
                ("cm/s^2", M_PER_CM),
            ],
            QuantityKind::MomentOfInertia => &[
                ("kg m^2", 1.0),
                ("kg cm^2", KG_M2_PER_KG_CM2),
                ("kg mm^2", 1e-6),
                ("kg*m^2", 1.0),
                ("kg*cm^2", KG_M2_PER_KG_CM2),
                ("kgm^2", 1.0),
                ("kgcm^2", KG_M2_PER_KG_CM2),
            ],
            QuantityKind::Density => &[("kg/m^3", 1.0), ("g/cm^3", 1000.0)],
            QuantityKind::Torque => &[("Nm", 1.0), ("N m", 1.0), ("N*m", 1.0)],
            QuantityKind::RotationalDamping => &[
                ("Nms/rad", 1.0),
                ("N m s/rad", 1.0),
                ("N*m*s/rad", 1.0),
                ("Nms/deg", 1.0 / DEG),
                ("N m s/deg", 1.0 / DEG),
            ],
            QuantityKind::RotationalStiffness => &[
                ("Nm/rad", 1.0),
                ("N m/rad", 1.0),
                ("N*m/rad", 1.0),
                ("Nm/deg", 1.0 / DEG),
                ("N m/deg", 1.0 / DEG),
            ],
        }
    }

    /// The units accepted for this kind, in the order they are documented.
    pub fn accepted_units(self) -> Vec<&'static str> {
        self.table().iter().map(|(unit, _)| *unit).collect()
    }

    /// Whether a negative value is meaningful (angles, angular velocities and torques
    /// can point backwards; durations, lengths, masses, cadences, speeds, dampings and
    /// stiffnesses cannot).
    pub fn allows_negative(self) -> bool {
        matches!(
            self,
            QuantityKind::Angle | QuantityKind::AngularVelocity | QuantityKind::Torque
        )
    }

    /// Factor from `unit` to SI, so that value_SI = value * factor. Spaces around the
    /// unit are ignored; the match is exact otherwise (units are case-sensitive:
    /// `ms` is not `Ms`).
    pub fn factor(self, unit: &str) -> Result<f64, UnitError> {
        let unit = unit.trim();
        self.table()
            .iter()
            .find(|(name, _)| *name == unit)
            .map(|(_, factor)| *factor)
            .ok_or_else(|| UnitError::UnknownUnit {
                input: unit.to_string(),
                unit: unit.to_string(),
                kind: self,
            })
    }

    /// Converts `value` given in `unit` to SI.
    pub fn to_si(self, value: f64, unit: &str) -> Result<f64, UnitError> {
        Ok(value * self.factor(unit)?)
    }
}

impl fmt::Display for QuantityKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Lists accepted units for messages: "`rad`, `deg`, `°`".
fn accepted_list(kind: QuantityKind) -> String {
    kind.accepted_units()
        .iter()
        .map(|u| format!("`{u}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why a quantity could not be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UnitError {
    /// Nothing to parse.
    #[error("empty {kind}: expected a number with a unit ({})", accepted_list(*kind))]
    Empty { kind: QuantityKind },
    /// The text does not start with a number.
    #[error("`{input}` is not {}: expected a number followed by a unit ({})", kind.with_article(), accepted_list(*kind))]
    InvalidNumber { input: String, kind: QuantityKind },
    /// A number without a unit.
    #[error("`{input}` has no unit; {} needs one of {}, e.g. `{input}{}`", kind.with_article(), accepted_list(*kind), kind.accepted_units()[0])]
    MissingUnit { input: String, kind: QuantityKind },
    /// A unit that is not accepted for this kind.
    #[error("`{input}`: unknown {kind} unit `{unit}`; accepted: {}", accepted_list(*kind))]
    UnknownUnit {
        input: String,
        unit: String,
        kind: QuantityKind,
    },
    /// The number overflowed or is not finite.
    #[error("`{input}`: the {kind} is not a finite number")]
    NotFinite { input: String, kind: QuantityKind },
    /// A negative value where only non-negative ones make sense.
    #[error("`{input}`: {} cannot be negative", kind.with_article())]
    Negative { input: String, kind: QuantityKind },
}

/// Splits `s` into its leading decimal number (sign, digits, point, exponent) and
/// the rest. Returns `None` if there is no number at the start.
fn split_number(s: &str) -> Option<(&str, &str)> {
    let bytes = s.as_bytes();
    let mut i = 0;
    if i < bytes.len() && (bytes[i] == b'+' || bytes[i] == b'-') {
        i += 1;
    }
    let digits_start = i;
    while i < bytes.len() && bytes[i].is_ascii_digit() {
        i += 1;
    }
    let mut mantissa_digits = i - digits_start;
    if i < bytes.len() && bytes[i] == b'.' {
        i += 1;
        let frac_start = i;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
        mantissa_digits += i - frac_start;
    }
    if mantissa_digits == 0 {
        return None;
    }
    // An exponent only if digits follow: `1e-3rad`, but the `e` of a unit is not
    // swallowed (no unit here starts with `e`, but stay safe).
    if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
        let mut j = i + 1;
        if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
            j += 1;
        }
        let exp_start = j;
        while j < bytes.len() && bytes[j].is_ascii_digit() {
            j += 1;
        }
        if j > exp_start {
            i = j;
        }
    }
    Some(s.split_at(i))
}

/// Parses a quantity such as `9deg`, `0.1 rad/s`, `500ms` or `84/min` and returns
/// its value in the SI unit of `kind` ([`QuantityKind::si_unit`]). Whitespace
/// between number and unit is allowed. A bare number is an error
/// ([`UnitError::MissingUnit`]) naming the accepted units.
pub fn parse_quantity(input: &str, kind: QuantityKind) -> Result<f64, UnitError> {
    let si = parse_quantity_any_sign(input, kind)?;
    if si < 0.0 && !kind.allows_negative() {
        return Err(UnitError::Negative {
            input: input.trim().to_string(),
            kind,
        });
    }
    Ok(si)
}

/// [`parse_quantity`] without the sign check: a negative length or mass is returned as
/// it is, for callers that report the allowed range themselves (the model file, whose
/// messages are the declaration's: "the mass (kg) of segment `thigh` must be positive,
/// got -11").
pub fn parse_quantity_any_sign(input: &str, kind: QuantityKind) -> Result<f64, UnitError> {
    let text = input.trim();
    if text.is_empty() {
        return Err(UnitError::Empty { kind });
    }
    let (number, unit) = split_number(text).ok_or_else(|| UnitError::InvalidNumber {
        input: text.to_string(),
        kind,
    })?;
    let unit = unit.trim();
    let value: f64 = number.parse().map_err(|_| UnitError::InvalidNumber {
        input: text.to_string(),
        kind,
    })?;
    if unit.is_empty() {
        return Err(UnitError::MissingUnit {
            input: text.to_string(),
            kind,
        });
    }
    let factor = kind.factor(unit).map_err(|_| UnitError::UnknownUnit {
        input: text.to_string(),
        unit: unit.to_string(),
        kind,
    })?;
    let si = match rational_factor(kind, unit) {
        Some(ratio) => decimal_times_ratio(number, ratio).unwrap_or(value * factor),
        None => value * factor,
    };
    if !si.is_finite() {
        return Err(UnitError::NotFinite {
            input: text.to_string(),
            kind,
        });
    }
    Ok(si)
}

/// The factor to SI of `unit` as an exact ratio p/q of integers, for every unit whose
/// factor is rational (all but those in degrees); None for the irrational ones.
///
/// With it a typed quantity is converted on its decimal digits ([`decimal_times_ratio`]):
/// `37.2 cm` is 372/1000 m, the double nearest 0.372, where 37.2 * 0.01 in doubles is
/// 0.37200000000000005. The tests check that p/q is the table's factor.
fn rational_factor(kind: QuantityKind, unit: &str) -> Option<(u128, u128)> {
    use QuantityKind as K;
    Some(match (kind, unit) {
        (K::Time, "ms") | (K::Length, "mm") | (K::Mass, "g") => (1, 1000),
        (K::Time, "min") => (60, 1),
        (K::Time, "h") => (3600, 1),
        (K::Length, "cm") | (K::Acceleration, "cm/s^2") => (1, 100),
        (K::Cadence, "/min" | "1/min" | "steps/min") => (1, 60),
        (K::Cadence, "/h" | "1/h" | "steps/h") => (1, 3600),
        (K::Speed, "km/h") => (5, 18),
        (K::MomentOfInertia, "kg cm^2" | "kg*cm^2" | "kgcm^2") => (1, 10_000),
        (K::MomentOfInertia, "kg mm^2") => (1, 1_000_000),
        (K::Density, "g/cm^3") => (1000, 1),
        _ => return None,
    })
}

/// The double nearest `number` (a decimal as [`split_number`] finds it: sign, digits,
/// point, exponent) times p/q, computed on the decimal digits: the digits times p are
/// an exact integer, divided by q by long division to 40 significant digits with a
/// sticky last digit for a non-zero remainder, and the decimal string is then rounded
/// once by the standard library's correctly rounded parser. None when the number has
/// more digits than a u128 holds or its exponent overflows (the caller then
/// multiplies in doubles).
fn decimal_times_ratio(number: &str, (p, q): (u128, u128)) -> Option<f64> {
    let (sign, rest) = match number.as_bytes().first() {
        Some(b'-') => ("-", &number[1..]),
        Some(b'+') => ("", &number[1..]),
        _ => ("", number),
    };
    let (mantissa, exponent) = match rest.find(['e', 'E']) {
        Some(i) => (&rest[..i], rest[i + 1..].parse::<i64>().ok()?),
        None => (rest, 0),
    };
    let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    let digits = format!("{int}{frac}");
    let digits = digits.trim_start_matches('0');
    if digits.len() > 30 {
        return None;
    }
    let d: u128 = if digits.is_empty() {
        0
    } else {
        digits.parse().ok()?
    };
    let exponent = exponent.checked_sub(i64::try_from(frac.len()).ok()?)?;
    let numerator = d.checked_mul(p)?;
    // numerator / q as decimal digits with the position of the point shifted by
    // `scale` further places.
    let mut text = (numerator / q).to_string();
    let mut remainder = numerator % q;
    let mut scale: i64 = 0;
    let significant = |t: &str| t.trim_start_matches('0').len();
    while remainder != 0 && significant(&text) < 40 {
        remainder *= 10;
        text.push(char::from(b'0' + (remainder / q) as u8));
        remainder %= q;
        scale += 1;
    }
    if remainder != 0 {
        // Sticky: strictly between the truncation and the next decimal, as the
        // exact value is, so the one rounding below goes the same way.
        text.push('1');
        scale += 1;
    }
    let exponent = exponent.checked_sub(scale)?;
    format!("{sign}{text}e{exponent}").parse().ok()
}

/// An angle (`9deg`, `0.157rad`, `9°`) in rad.
pub fn parse_angle(input: &str) -> Result<f64, UnitError> {
    parse_quantity(input, QuantityKind::Angle)
}

/// An angular velocity (`0.1rad/s`, `5deg/s`) in rad/s.
pub fn parse_angular_velocity(input: &str) -> Result<f64, UnitError> {
    parse_quantity(input, QuantityKind::AngularVelocity)
}

/// A non-negative time (`20s`, `500ms`, `2min`, `1h`) in s.
pub fn parse_time(input: &str) -> Result<f64, UnitError> {
    parse_quantity(input, QuantityKind::Time)
}

/// A non-negative length (`0.30m`, `30cm`, `300mm`) in m.
pub fn parse_length(input: &str) -> Result<f64, UnitError> {
    parse_quantity(input, QuantityKind::Length)
}

/// A non-negative mass (`78kg`, `3300g`) in kg.
pub fn parse_mass(input: &str) -> Result<f64, UnitError> {
    parse_quantity(input, QuantityKind::Mass)
}

/// A non-negative cadence (`84/min`, `5040/h`, `1.4/s`, also `steps/min` or
/// `1/min`) in steps per second (1/s).
pub fn parse_cadence(input: &str) -> Result<f64, UnitError> {
    parse_quantity(input, QuantityKind::Cadence)
}

/// A non-negative speed (`1.2m/s`, `4.3km/h`) in m/s.
pub fn parse_speed(input: &str) -> Result<f64, UnitError> {
    parse_quantity(input, QuantityKind::Speed)
}

/// A torque (`5Nm`, `5 N m`, `0.5N*m`, negative backwards) in N m.
pub fn parse_torque(input: &str) -> Result<f64, UnitError> {
    parse_quantity(input, QuantityKind::Torque)
}

/// A non-negative rotational damping (`0.05Nms/rad`, `0.05 N m s/rad`) in N m s/rad.
pub fn parse_rotational_damping(input: &str) -> Result<f64, UnitError> {
    parse_quantity(input, QuantityKind::RotationalDamping)
}

/// A non-negative rotational stiffness (`2Nm/rad`, `2 N m/rad`, `0.05Nm/deg`) in N m/rad.
pub fn parse_rotational_stiffness(input: &str) -> Result<f64, UnitError> {
    parse_quantity(input, QuantityKind::RotationalStiffness)
}

/// Rate: per minute to per hour (84/min -> 5040/h).
pub fn per_min_to_per_h(per_min: f64) -> f64 {
    per_min * (S_PER_H / S_PER_MIN)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_use_the_right_article() {
        let e = parse_quantity("9", QuantityKind::Angle)
            .unwrap_err()
            .to_string();
        assert!(e.contains("; an angle needs one of"), "{e}");
        let e = parse_quantity("9", QuantityKind::Time)
            .unwrap_err()
            .to_string();
        assert!(e.contains("; a time needs one of"), "{e}");
    }

    #[test]
    fn quantities_convert_on_their_decimal_digits() {
        // The double nearest the decimal, which a multiplication in doubles misses.
        assert_eq!(parse_length("37.2 cm"), Ok(0.372));
        assert_ne!(37.2 * M_PER_CM, 0.372);
        assert_eq!(
            parse_length("37.2cm"),
            Ok("0.372".parse().unwrap_or(f64::NAN))
        );
        assert_eq!(parse_length("1.5e1 mm"), Ok(0.015));
        assert_eq!(parse_time("0.7 min"), Ok(42.0));
        assert_eq!(parse_mass("70.3g"), Ok(0.0703));
        assert_eq!(parse_cadence("110/min"), Ok(110.0 / 60.0));
        assert_eq!(parse_cadence("84/min"), Ok(1.4));
        assert_eq!(parse_speed("4.5km/h"), Ok(1.25));
        assert_eq!(
            parse_quantity_any_sign("-37.2 cm/s^2", QuantityKind::Acceleration),
            Ok(-0.372)
        );
        assert_eq!(
            parse_quantity("1.23 kg cm^2", QuantityKind::MomentOfInertia),
            Ok(0.000123)
        );
        assert_eq!(parse_length("0cm"), Ok(0.0));
        // An inexact quotient: 1/3 m/s is 1.2 km/h, the double nearest 1/3.
        assert_eq!(parse_speed("1.2km/h"), Ok(1.0 / 3.0));
        // Beyond a u128 of digits the multiplication in doubles stands in.
        let long = format!("{}cm", "1".repeat(40));
        assert!(close(
            parse_length(&long).unwrap_or(f64::NAN),
            1.111_111_111_111_111e37
        ));
    }

    #[test]
    fn every_rational_factor_is_its_units_factor() {
        let kinds = [
            QuantityKind::Angle,
            QuantityKind::AngularVelocity,
            QuantityKind::Time,
            QuantityKind::Length,
            QuantityKind::Mass,
            QuantityKind::Cadence,
            QuantityKind::Speed,
            QuantityKind::Acceleration,
            QuantityKind::MomentOfInertia,
            QuantityKind::Density,
            QuantityKind::Torque,
            QuantityKind::RotationalDamping,
            QuantityKind::RotationalStiffness,
        ];
        for kind in kinds {
            for &(unit, factor) in kind.table() {
                match rational_factor(kind, unit) {
                    Some((p, q)) => {
                        assert_eq!(p as f64 / q as f64, factor, "{kind} {unit}")
                    }
                    // Only degrees (and SI units, factor 1) have no ratio.
                    None => assert!(
                        factor == 1.0 || unit.contains("deg") || unit.contains('°'),
                        "{kind} {unit} has no exact ratio"
                    ),
                }
            }
        }
    }

    #[test]
    fn splits_numbers() {
        assert_eq!(split_number("9deg"), Some(("9", "deg")));
        assert_eq!(split_number("-1.5e-3 rad"), Some(("-1.5e-3", " rad")));
        assert_eq!(split_number(".5s"), Some((".5", "s")));
        assert_eq!(split_number("deg"), None);
        assert_eq!(split_number("-."), None);
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-14 * b.abs().max(1.0)
    }

    #[test]
    fn accepts_the_documented_forms() {
        let deg = std::f64::consts::PI / 180.0;
        let cases: &[(&str, QuantityKind, f64)] = &[
            ("9deg", QuantityKind::Angle, 9.0 * deg),
            ("0.157rad", QuantityKind::Angle, 0.157),
            ("-5 deg", QuantityKind::Angle, -5.0 * deg),
            ("25°", QuantityKind::Angle, 25.0 * deg),
            ("0.1rad/s", QuantityKind::AngularVelocity, 0.1),
            ("5deg/s", QuantityKind::AngularVelocity, 5.0 * deg),
            ("-0.1 rad/s", QuantityKind::AngularVelocity, -0.1),
            ("20s", QuantityKind::Time, 20.0),
            ("500ms", QuantityKind::Time, 0.5),
            ("2min", QuantityKind::Time, 120.0),
            ("0.30m", QuantityKind::Length, 0.30),
            ("30cm", QuantityKind::Length, 0.30),
            ("300mm", QuantityKind::Length, 0.30),
            (" 1e-1 m ", QuantityKind::Length, 0.1),
            ("78kg", QuantityKind::Mass, 78.0),
            ("3300g", QuantityKind::Mass, 3.3),
            ("84/min", QuantityKind::Cadence, 1.4),
            ("5040/h", QuantityKind::Cadence, 1.4),
            ("1.4/s", QuantityKind::Cadence, 1.4),
            ("84 steps/min", QuantityKind::Cadence, 1.4),
            ("1.44km/h", QuantityKind::Speed, 0.4),
            ("0.5m/s", QuantityKind::Speed, 0.5),
        ];
        for (text, kind, si) in cases {
            let v = parse_quantity(text, *kind).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert!(close(v, *si), "{text}: {v} vs {si}");
        }
        assert!(close(parse_angle("9deg").unwrap_or(f64::NAN), 9.0 * deg));
        assert!(close(
            parse_angular_velocity("5deg/s").unwrap_or(f64::NAN),
            5.0 * deg
        ));
        assert!(close(parse_time("500ms").unwrap_or(f64::NAN), 0.5));
        assert!(close(parse_length("30cm").unwrap_or(f64::NAN), 0.3));
        assert!(close(parse_mass("78kg").unwrap_or(f64::NAN), 78.0));
        assert!(close(parse_cadence("5040/h").unwrap_or(f64::NAN), 1.4));
        assert!(close(parse_speed("3.6km/h").unwrap_or(f64::NAN), 1.0));
    }

    #[test]
    fn rejects_bare_numbers_naming_the_accepted_units() {
        let err = parse_angle("9").unwrap_err();
        assert_eq!(
            err,
            UnitError::MissingUnit {
                input: "9".into(),
                kind: QuantityKind::Angle
            }
        );
        let msg = err.to_string();
        assert!(msg.contains("`rad`") && msg.contains("`deg`"), "{msg}");
        let msg = parse_cadence("84").unwrap_err().to_string();
        assert!(
            msg.contains("`/min`") && msg.contains("`/h`") && msg.contains("`/s`"),
            "{msg}"
        );
        let msg = parse_length("0.3").unwrap_err().to_string();
        assert!(
            msg.contains("`m`") && msg.contains("`cm`") && msg.contains("`mm`"),
            "{msg}"
        );
    }

    #[test]
    fn rejects_unknown_units_and_bad_input() {
        let err = parse_angle("9grad").unwrap_err();
        assert!(matches!(&err, UnitError::UnknownUnit { unit, .. } if unit == "grad"));
        assert!(err.to_string().contains("`deg`"));
        assert!(matches!(
            parse_time("20 sec"),
            Err(UnitError::UnknownUnit { .. })
        ));
        assert!(matches!(
            parse_length("30 CM"),
            Err(UnitError::UnknownUnit { .. })
        ));
        assert!(matches!(
            parse_angle("9rad/s"),
            Err(UnitError::UnknownUnit { .. })
        ));
        assert!(matches!(parse_angle(""), Err(UnitError::Empty { .. })));
        assert!(matches!(
            parse_angle("deg"),
            Err(UnitError::InvalidNumber { .. })
        ));
        assert!(matches!(
            parse_angle("nan deg"),
            Err(UnitError::InvalidNumber { .. })
        ));
        assert!(matches!(
            parse_length("1e400m"),
            Err(UnitError::NotFinite { .. })
        ));
        assert!(matches!(parse_time("-1s"), Err(UnitError::Negative { .. })));
        assert!(matches!(
            parse_mass("-78kg"),
            Err(UnitError::Negative { .. })
        ));
        assert!(matches!(
            parse_cadence("-84/min"),
            Err(UnitError::Negative { .. })
        ));
    }

    #[test]
    fn conversions() {
        use std::f64::consts::PI;
        assert!(close(51.0 * M_PER_CM, 0.51));
        assert!(close(0.51 / M_PER_CM, 51.0));
        assert!(close(1564.0 * KG_M2_PER_KG_CM2, 0.1564));
        assert!(close(0.1564 / KG_M2_PER_KG_CM2, 1564.0));
        let deg = QuantityKind::Angle.factor("deg").unwrap_or(f64::NAN);
        assert!(close(180.0 * deg, PI));
        assert!(close(PI / deg, 180.0));
        assert!(close(
            QuantityKind::Speed.to_si(3.6, "km/h").unwrap_or(f64::NAN),
            1.0
        ));
        assert!(close(m_per_s_to_km_per_h(1.0), 3.6));
        assert_eq!(m_per_s_to_km_per_h(0.7), 3.6 * 0.7);
        assert!(close(M_PER_S_PER_KM_PER_H * KM_PER_H_PER_M_PER_S, 1.0));
        // 1.4 steps/s = 84 steps/min = 5040 steps/h, and back through the parser.
        assert!(close(per_s_to_per_min(1.4), 84.0));
        assert!(close(per_s_to_per_h(1.4), 5040.0));
        assert!(close(
            parse_cadence("5040/h").unwrap_or(f64::NAN),
            per_s_to_per_h(1.4) / S_PER_H
        ));
    }

    #[test]
    fn a_unit_belongs_to_one_kind() {
        use QuantityKind::*;
        let kinds = [
            Angle,
            AngularVelocity,
            Time,
            Length,
            Mass,
            Cadence,
            Speed,
            Acceleration,
            MomentOfInertia,
            Density,
            Torque,
            RotationalDamping,
            RotationalStiffness,
        ];
        for a in kinds {
            for b in kinds {
                if a != b {
                    for u in a.accepted_units() {
                        assert!(b.factor(u).is_err(), "`{u}` is both a {a} and a {b} unit");
                    }
                }
            }
        }
    }

    #[test]
    fn joint_quantities_in_their_spellings() {
        for text in ["5Nm", "5 N m", "5N m", "5 N*m"] {
            assert_eq!(parse_torque(text), Ok(5.0), "{text}");
        }
        assert_eq!(parse_torque("-0.5Nm"), Ok(-0.5));
        assert_eq!(parse_rotational_damping("0.05Nms/rad"), Ok(0.05));
        assert_eq!(parse_rotational_damping("0.05 N m s/rad"), Ok(0.05));
        assert_eq!(parse_rotational_stiffness("2Nm/rad"), Ok(2.0));
        // 1 N m per degree is 180/pi N m per radian.
        let per_deg = parse_rotational_stiffness("1Nm/deg").unwrap();
        assert!(close(per_deg, 180.0 / std::f64::consts::PI));
        assert!(matches!(
            parse_rotational_damping("-1Nms/rad"),
            Err(UnitError::Negative { .. })
        ));
        assert!(matches!(
            parse_torque("5"),
            Err(UnitError::MissingUnit { .. })
        ));
        assert!(matches!(
            parse_rotational_stiffness("2Nm"),
            Err(UnitError::UnknownUnit { .. })
        ));
    }

    #[test]
    fn rates_per_second_minute_and_hour() {
        assert_eq!(per_s_to_per_min(1.4), 1.4 * 60.0);
        assert!(close(per_min_to_per_h(84.0), 5040.0));
        assert!(close(
            per_s_to_per_min(parse_cadence("5040/h").unwrap()),
            84.0
        ));
    }
}
