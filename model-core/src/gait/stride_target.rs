//! The generic gait target that `fit` and `control` share: the amplitude A and period T
//! of theta1, and the leg of a step that turns A into a step length through the step
//! point (docs/conventions.md "Gait numbers" and "Joint names"); the control's target
//! from them is `ControlTarget::from_amplitude_period` (a later layer). The CLI and the
//! Python package parse their own arguments and name them in their own words; the
//! ranges and the arithmetic are here, once.

use crate::gait::fit::GaitTarget;

/// The amplitude A (rad) of theta1 and the period T (s) of the stride.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AmplitudePeriod {
    /// A (rad), in (0, 90 deg).
    pub amplitude_rad: f64,
    /// T (s), > 0: two steps.
    pub period_s: f64,
}

/// Which of the two is out of its range in [`AmplitudePeriod::new`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AmplitudePeriodError {
    /// A is not in (0, pi/2) rad.
    Amplitude,
    /// T is not above 0 s and finite.
    Period,
}

impl AmplitudePeriod {
    /// A (rad) in (0, pi/2) and T (s) above 0 and finite, or which one is not.
    // `!(a > 0 && ..)` on purpose: NaN is refused too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn new(amplitude_rad: f64, period_s: f64) -> Result<Self, AmplitudePeriodError> {
        if !(amplitude_rad > 0.0 && amplitude_rad < std::f64::consts::FRAC_PI_2) {
            return Err(AmplitudePeriodError::Amplitude);
        }
        if !(period_s > 0.0 && period_s.is_finite()) {
            return Err(AmplitudePeriodError::Period);
        }
        Ok(AmplitudePeriod {
            amplitude_rad,
            period_s,
        })
    }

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

    /// The fit's target for a leg of `leg_m` (m): the paper's step L_leg sin(2A) at the
    /// stride's cadence.
    pub fn gait_target(&self, leg_m: f64) -> GaitTarget {
        GaitTarget {
            step_length_m: self.paper_step_m(leg_m),
            cadence_steps_per_min: self.cadence_steps_per_min(),
        }
    }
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
        let ap = AmplitudePeriod::new(15f64.to_radians(), 1.2).unwrap();
        assert!((ap.cadence_steps_per_min() - 100.0).abs() < 1e-12);
        // sin(30 deg) = 1/2 and sin(15 deg) = (sqrt 6 - sqrt 2)/4.
        assert!((ap.paper_step_m(0.8) - 0.4).abs() < 1e-15);
        let chord = 2.0 * 0.8 * (6f64.sqrt() - 2f64.sqrt()) / 4.0;
        assert!((ap.chord_step_m(0.8) - chord).abs() < 1e-15);
        use AmplitudePeriodError::*;
        for (a, t, e) in [
            (0.0, 1.0, Amplitude),
            (std::f64::consts::FRAC_PI_2, 1.0, Amplitude),
            (f64::NAN, 1.0, Amplitude),
            (0.2, 0.0, Period),
            (0.2, f64::INFINITY, Period),
        ] {
            assert_eq!(AmplitudePeriod::new(a, t), Err(e), "{a} {t}");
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
