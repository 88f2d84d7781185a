//! The gait targets `limb fit` and `limb control` share (issue 22): the generic target,
//! the amplitude A and period T of theta1 (`--amplitude 20deg --period 1.1s`), and the
//! leg of a step that turns it into a step length through the step point
//! (docs/conventions.md "Gait numbers" and "Joint names").

use crate::error::{CliError, CliResult};
use model_core::data::units;

use model_core::gait::stride_target::AmplitudePeriodError;
pub use model_core::gait::stride_target::{leg_length, AmplitudePeriod};

/// `--amplitude A --period T`: both or neither (`None`), and none of the flags in
/// `conflicts` (name, given) with them, since those state the same target in other
/// words. A in (0, 90 deg), T > 0 s, each with its unit.
pub fn parse_amplitude_period(
    amplitude: Option<&str>,
    period: Option<&str>,
    conflicts: &[(&str, bool)],
) -> CliResult<Option<AmplitudePeriod>> {
    let (a, t) = match (amplitude, period) {
        (None, None) => return Ok(None),
        (Some(a), Some(t)) => (a, t),
        _ => {
            return Err(CliError::input(
                "--amplitude and --period go together (the amplitude of theta1 and the stride's period)",
            ))
        }
    };
    for (flag, given) in conflicts {
        if *given {
            return Err(CliError::input(format!(
                "{flag} cannot be given with --amplitude and --period (the same target in other words)"
            )));
        }
    }
    let amplitude =
        units::parse_angle(a).map_err(|e| CliError::input(format!("--amplitude: {e}")))?;
    let period = units::parse_time(t).map_err(|e| CliError::input(format!("--period: {e}")))?;
    AmplitudePeriod::new(amplitude, period)
        .map(Some)
        .map_err(|e| {
            CliError::input(match e {
                AmplitudePeriodError::Amplitude => {
                    format!("--amplitude {a} is out of range: it must be above 0 and below 90 deg")
                }
                AmplitudePeriodError::Period => {
                    format!("--period {t} is out of range: it must be above 0 s")
                }
            })
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_amplitude_and_period_flags_read_their_units_and_ranges() {
        let ap = parse_amplitude_period(Some("15deg"), Some("1.2s"), &[("--cadence", false)])
            .unwrap()
            .unwrap();
        // The units are read: 15 deg and 1.2 s.
        assert_eq!(ap, AmplitudePeriod::new(15f64.to_radians(), 1.2).unwrap());
        assert_eq!(parse_amplitude_period(None, None, &[]).unwrap(), None);
        for (a, t, conflicts) in [
            (Some("15deg"), None, vec![]),
            (Some("0deg"), Some("1s"), vec![]),
            (Some("90deg"), Some("1s"), vec![]),
            (Some("15deg"), Some("0s"), vec![]),
            (Some("15"), Some("1s"), vec![]),
            (Some("15deg"), Some("1s"), vec![("--cadence", true)]),
        ] {
            assert!(
                parse_amplitude_period(a, t, &conflicts).is_err(),
                "{a:?} {t:?}"
            );
        }
    }
}
