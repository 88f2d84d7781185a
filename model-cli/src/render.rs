//! Text for a reader: how the CLI writes numbers, methods, classifications and the
//! core's enums in its reports, in one place (never `Debug`). JSON output does not go
//! through here; its contract is the serde names.

use model_core::analysis::asymmetry::{Lead, PdClass};
use model_core::analysis::bilateral::Timing;
use model_core::data::population::PrintedValue;
use model_core::integrate::Method;
use model_core::numeric::trust_region::{Stall, StopReason};

/// Relative difference as a signed percentage, e.g. `+0.04 %`.
pub fn percent(x: f64) -> String {
    format!("{:+.2} %", 100.0 * x)
}

/// `text` of a number without its minus sign when every digit is zero: `-0.000000`
/// (a value that rounds to zero at the printed precision, or -0) reads `0.000000`.
pub fn unsigned_zero(text: String) -> String {
    match text.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => text,
    }
}

/// `x` with `decimals` decimals, as `{x:.decimals$}` prints it but never `-0.000`:
/// a value that rounds to zero is printed without a sign.
pub fn fixed(x: f64, decimals: usize) -> String {
    unsigned_zero(format!("{x:.decimals$}"))
}

/// A number as `{x}` prints it (shortest round trip), but `0` for -0.
pub fn shortest(x: f64) -> String {
    unsigned_zero(format!("{x}"))
}

/// A printed value with its unit, e.g. `0.44 s`.
pub fn printed_cell(p: &PrintedValue) -> String {
    format!("{} {}", p.value, p.unit)
}

/// A measured quantity given by the user, to at most `decimals` decimals and without
/// trailing zeros: 1.6500000000000001 m -> `1.65`, 78 kg -> `78`.
pub fn quantity(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The tolerances or step of a method, for the tables.
pub fn method_text(m: &Method) -> String {
    match m {
        Method::Dopri5 { rtol, atol } | Method::Dop853 { rtol, atol } => {
            format!("{} at rtol {rtol:e}, atol {atol:e}", m.name())
        }
        Method::Rk4 { step }
        | Method::Gauss2 { step }
        | Method::Gauss3 { step }
        | Method::Dopri5Fixed { step }
        | Method::Dop853Fixed { step } => format!("{} with step {step} s", m.name()),
    }
}

/// Why the trust-region solver stopped, in words.
pub fn stop_reason(r: &StopReason) -> &'static str {
    match r {
        StopReason::Converged => "converged",
        StopReason::MaxIterations => "iteration limit reached",
        StopReason::Stalled(Stall::NoPredictedReduction) => {
            "stalled: no reduction predicted within the bounds"
        }
        StopReason::Stalled(Stall::StepBelowTolerance) => "stalled: the step became negligible",
        StopReason::Stalled(Stall::RadiusBelowFloor) => {
            "stalled: the trust radius fell below its floor"
        }
        StopReason::Stalled(Stall::NoProgress) => "stalled: no progress over the last iterations",
    }
}

/// The range a PD falls in (Section 7.2.2), in words.
pub fn pd_class(c: PdClass) -> &'static str {
    match c {
        PdClass::HealthyVariability => "healthy variability",
        PdClass::PathologicalRange => "pathological range",
        PdClass::OutsideStatedRanges => "outside the stated ranges",
        PdClass::NotDistinguishable => {
            "not distinguishable from anti-phase (0.5 within 2 standard errors of the strides' mean)"
        }
    }
}

/// Which limb leads, in words.
pub fn lead(l: Lead) -> &'static str {
    match l {
        Lead::RightLeads => "right limb leads",
        Lead::AntiPhase => "anti-phase",
        Lead::RightLags => "right limb lags",
    }
}

/// The right leg's clock in a model walk, in words.
pub fn timing(t: Timing) -> &'static str {
    match t {
        Timing::SameFrequency => "same frequency",
        Timing::OwnFrequency => "own frequency",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantities_lose_their_binary_noise() {
        assert_eq!(quantity(1.6500000000000001, 4), "1.65");
        assert_eq!(quantity(78.0, 4), "78");
        assert_eq!(quantity(0.1 + 0.2, 6), "0.3");
    }

    #[test]
    fn a_number_that_rounds_to_zero_has_no_sign() {
        assert_eq!(fixed(-1e-9, 6), "0.000000");
        assert_eq!(fixed(-0.0, 3), "0.000");
        assert_eq!(fixed(-0.0000006, 6), "-0.000001");
        assert_eq!(fixed(-1.25, 2), "-1.25");
        assert_eq!(shortest(-0.0), "0");
        assert_eq!(shortest(-0.5), "-0.5");
        assert_eq!(unsigned_zero("-0".into()), "0");
        assert_eq!(unsigned_zero("-inf".into()), "-inf");
    }
}
