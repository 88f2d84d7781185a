//! The gait targets `limb fit` and `limb control` share (issue 22): the generic target,
//! the amplitude A and period T of theta1 (`--amplitude 20deg --period 1.1s`), and the
//! leg of a step that turns it into a step length through the step point
//! (docs/conventions.md "Gait numbers" and "Joint names").

use crate::error::{CliError, CliResult};
use model_core::data::units;

/// The amplitude A (rad) of theta1 and the period T (s) of the stride.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AmplitudePeriod {
    /// A (rad), in (0, 90 deg).
    pub amplitude_rad: f64,
    /// T (s), > 0: two steps.
    pub period_s: f64,
}

impl AmplitudePeriod {
    /// The cadence of the stride, two steps per period: 2 * 60 s / T (steps/min).
    pub fn cadence_steps_per_min(&self) -> f64 {
        2.0 * 60.0 / self.period_s
    }

    /// The paper's step L_leg sin(2A) (m), Section 6, for a leg of `leg_m` (m).
    pub fn paper_step_m(&self, leg_m: f64) -> f64 {
        leg_m * (2.0 * self.amplitude_rad).sin()
    }

    /// The chord of a straight leg swinging from -A to A, 2 L_leg sin(A) (m).
    pub fn chord_step_m(&self, leg_m: f64) -> f64 {
        2.0 * leg_m * self.amplitude_rad.sin()
    }
}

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
    if !(amplitude > 0.0 && amplitude < std::f64::consts::FRAC_PI_2) {
        return Err(CliError::input(format!(
            "--amplitude {a} is out of range: it must be above 0 and below 90 deg"
        )));
    }
    if !(period > 0.0 && period.is_finite()) {
        return Err(CliError::input(format!(
            "--period {t} is out of range: it must be above 0 s"
        )));
    }
    Ok(Some(AmplitudePeriod {
        amplitude_rad: amplitude,
        period_s: period,
    }))
}

/// The leg length of a step (m): the summed length of the segments above the step
/// point, the first `leg_segments` of `lengths` (all of them for `None`, the distal
/// end).
pub fn leg_length(lengths: &[f64], leg_segments: Option<usize>) -> f64 {
    let k = leg_segments.unwrap_or(lengths.len()).min(lengths.len());
    lengths[..k].iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_amplitude_and_period_give_the_step_and_cadence_of_the_same_stride() {
        let ap = parse_amplitude_period(Some("15deg"), Some("1.2s"), &[("--cadence", false)])
            .unwrap()
            .unwrap();
        assert!((ap.cadence_steps_per_min() - 100.0).abs() < 1e-12);
        // sin(30 deg) = 1/2 and sin(15 deg) = (sqrt 6 - sqrt 2)/4.
        assert!((ap.paper_step_m(0.8) - 0.4).abs() < 1e-15);
        let chord = 2.0 * 0.8 * (6f64.sqrt() - 2f64.sqrt()) / 4.0;
        assert!((ap.chord_step_m(0.8) - chord).abs() < 1e-15);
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

    #[test]
    fn the_leg_of_a_step_ends_at_the_step_point() {
        let l = [0.51, 0.372, 0.2535];
        assert_eq!(leg_length(&l, Some(2)), 0.51 + 0.372);
        assert_eq!(leg_length(&l, None), 0.51 + 0.372 + 0.2535);
        assert_eq!(leg_length(&l, Some(1)), 0.51);
    }
}
