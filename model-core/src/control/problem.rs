//! The minimum-effort periodic swing as data: the target gait, the options, their checks
//! and the typed errors that name the field at fault and its allowed range.
//!
//! The problem (issue 9, part 3): over one stride of period T = 2 * 60 s / cadence (a
//! step is half a period, as in the paper), find the joint torques and the motion with
//!
//! ```text
//! x(T) = x(0)                                  (periodic)
//! theta1(0) = A,   omega1(0) = 0               (front extreme at t = 0)
//! theta1(T/2) = -A, omega1(T/2) = 0            (back extreme half a stride later)
//! -A <= theta1 <= A                            (throughout)
//! knee_lo <= theta1 - theta2 <= knee_hi        (knee flexion, throughout)
//! minimise J = int_0^T (tau_h^2 + tau_k^2) dt  (tau_k = 0 unless the knee is actuated)
//! ```
//!
//! with A from the step length by [`AmplitudeDefinition`].

use serde::{Deserialize, Serialize};

use crate::analysis::modes::ModesError;
use crate::data::units::S_PER_MIN;
use crate::gait::stride_target::AmplitudePeriod;

/// How the thigh's amplitude A follows from the step length s (m), with L = L1 + L2
/// (docs/conventions.md "Gait numbers").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AmplitudeDefinition {
    /// s = L sin(2A), the paper's Section 6; A <= 45 deg, so s <= L.
    #[default]
    Paper,
    /// s = 2 L sin(A), the chord between the ankle positions of a straight leg at the
    /// two extremes; A <= 90 deg, so s <= 2 L.
    Chord,
}

impl AmplitudeDefinition {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            AmplitudeDefinition::Paper => "paper",
            AmplitudeDefinition::Chord => "chord",
        }
    }
}

/// Which joints carry a torque input in the problem; the others get none (their input,
/// if the model has one, is held at zero and is not a variable).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Actuation {
    /// The hip alone (joint 0).
    #[default]
    Hip,
    /// The hip and the knee (joints 0 and 1).
    HipKnee,
}

impl Actuation {
    /// The actuated joints (0 = the hip, 1 = the knee).
    pub fn joints(self) -> &'static [usize] {
        match self {
            Actuation::Hip => &[0],
            Actuation::HipKnee => &[0, 1],
        }
    }

    /// The name used on the command line (`hip`, `hip,knee`).
    pub fn name(self) -> &'static str {
        match self {
            Actuation::Hip => "hip",
            Actuation::HipKnee => "hip,knee",
        }
    }
}

/// The allowed knee flexion theta1 - theta2 (rad), lower < upper.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KneeRange {
    /// Lower end (rad).
    pub lower_rad: f64,
    /// Upper end (rad).
    pub upper_rad: f64,
}

impl KneeRange {
    /// `free`: [-90 deg, 90 deg], the paper's free leg (the knee may hyperextend).
    pub const FREE: KneeRange = KneeRange {
        lower_rad: -std::f64::consts::FRAC_PI_2,
        upper_rad: std::f64::consts::FRAC_PI_2,
    };
    /// `no-hyperextension`: [0, 90 deg].
    pub const NO_HYPEREXTENSION: KneeRange = KneeRange {
        lower_rad: 0.0,
        upper_rad: std::f64::consts::FRAC_PI_2,
    };
}

/// The allowed range of joint j's relative angle phi_j = theta_j - theta_{j-1} (rad;
/// theta_0 = 0, so joint 0's is theta1 itself), a path constraint of the stride at every
/// collocation point (docs/conventions.md "Joint names"). For the knee (joint 1) phi_1 =
/// theta2 - theta1 is minus the flexion of [`KneeRange`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointRange {
    /// The joint (0 = the first, at the pivot).
    pub joint: usize,
    /// Lower end (rad).
    pub lower_rad: f64,
    /// Upper end (rad).
    pub upper_rad: f64,
}

impl JointRange {
    /// The knee's range of phi_1 = theta2 - theta1 equal to the flexion range `knee`.
    pub fn of_knee(knee: &KneeRange) -> JointRange {
        JointRange {
            joint: 1,
            lower_rad: -knee.upper_rad,
            upper_rad: -knee.lower_rad,
        }
    }
}

impl Default for KneeRange {
    fn default() -> Self {
        KneeRange::FREE
    }
}

/// The gait to be produced.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControlTarget {
    /// Step length (m), > 0.
    pub step_length_m: f64,
    /// Cadence (steps/min), > 0; the stride's period is T = 2 * 60 s / cadence.
    pub cadence_steps_per_min: f64,
    /// How the step length gives the amplitude.
    pub definition: AmplitudeDefinition,
}

/// The default number of collocation intervals per stride: the smallest even count at
/// which doubling the mesh changes the effort of the 0.70 m, 110/min hip-only swing of
/// the Bulgarian leg by well under 0.1 % (tested in `model-core/tests/suite/control_leg.rs`).
pub const DEFAULT_NODES: usize = 40;

impl ControlTarget {
    /// The target of the stride of amplitude A and period T for a leg of `leg_m` (m):
    /// through the paper's step L_leg sin(2A) up to A = pi/4 (where it stops growing),
    /// through the chord 2 L_leg sin(A) above.
    pub fn from_amplitude_period(ap: &AmplitudePeriod, leg_m: f64) -> ControlTarget {
        let paper = ap.amplitude_rad <= std::f64::consts::FRAC_PI_4;
        ControlTarget {
            step_length_m: if paper {
                ap.paper_step_m(leg_m)
            } else {
                ap.chord_step_m(leg_m)
            },
            cadence_steps_per_min: ap.cadence_steps_per_min(),
            definition: if paper {
                AmplitudeDefinition::Paper
            } else {
                AmplitudeDefinition::Chord
            },
        }
    }
}

/// How the problem is discretised and solved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControlOptions {
    /// The actuated joints.
    pub actuation: Actuation,
    /// The allowed knee flexion.
    pub knee: KneeRange,
    /// Collocation intervals per stride, even (a node must fall on T/2), in [4, 2000].
    pub nodes: usize,
    /// Iteration cap of the SQP, >= 1.
    pub max_iterations: usize,
    /// Converged when every defect is below this (rad, rad/s) and the step's predicted
    /// change of the merit function is below it relative to 1 + J.
    pub tolerance: f64,
    /// A start for the SQP (the previous solution of a sweep), instead of the slow
    /// mode: must have the same number of nodes and actuated joints.
    #[serde(skip)]
    pub warm_start: Option<WarmStart>,
    /// The actuated joints by index, proximal first, for any chain; `None` takes
    /// [`ControlOptions::actuation`] (the hip, or the hip and the knee).
    #[serde(default)]
    pub actuated_joints: Option<Vec<usize>>,
    /// The ranges of the joints' relative angles, any joint; `None` takes
    /// [`ControlOptions::knee`] as the knee's (joint 1) range.
    #[serde(default)]
    pub joint_ranges: Option<Vec<JointRange>>,
    /// The segments above the step point, whose summed length is the leg length of a
    /// step; `None` for all of them (the step point at the chain's distal end).
    #[serde(default)]
    pub leg_segments: Option<usize>,
    /// Starts of the SQP without a warm start (at least 1): the slow mode, then the
    /// slow mode with the knee flexed by 20 deg, then by 40 deg, ..; the lowest
    /// optimal effort is kept.
    #[serde(default = "one")]
    pub starts: usize,
}

fn one() -> usize {
    1
}

impl ControlOptions {
    /// The actuated joints by index, proximal first.
    pub fn actuated(&self) -> Vec<usize> {
        match &self.actuated_joints {
            Some(j) => j.clone(),
            None => self.actuation.joints().to_vec(),
        }
    }

    /// These options with the joints' ranges of theta_j - theta_(j-1) (rad), one entry
    /// per joint of the chain (`None`: free), as `joint_ranges`. On a two-segment leg
    /// the knee's entry is also set as `knee`, the flexion range -(theta2 - theta1)
    /// that the two-segment reports show; `knee` is free otherwise.
    pub fn with_joint_ranges(self, ranges: &[Option<(f64, f64)>]) -> Self {
        let knee = match ranges {
            [_, Some((lo, hi))] => KneeRange {
                lower_rad: -hi + 0.0,
                upper_rad: -lo + 0.0,
            },
            _ => KneeRange::FREE,
        };
        let joint_ranges = ranges
            .iter()
            .enumerate()
            .filter_map(|(joint, r)| {
                r.map(|(lower_rad, upper_rad)| JointRange {
                    joint,
                    lower_rad,
                    upper_rad,
                })
            })
            .collect();
        ControlOptions {
            knee,
            joint_ranges: Some(joint_ranges),
            ..self
        }
    }

    /// The joint ranges the problem imposes on a chain of `dof` segments: the given
    /// ones, or the knee's when the chain has a knee.
    pub fn ranges(&self, dof: usize) -> Vec<JointRange> {
        match &self.joint_ranges {
            Some(r) => r.clone(),
            None if dof >= 2 => vec![JointRange::of_knee(&self.knee)],
            None => Vec::new(),
        }
    }
}

impl Default for ControlOptions {
    fn default() -> Self {
        ControlOptions {
            actuation: Actuation::Hip,
            knee: KneeRange::FREE,
            nodes: DEFAULT_NODES,
            max_iterations: 100,
            tolerance: 1e-9,
            warm_start: None,
            actuated_joints: None,
            joint_ranges: None,
            leg_segments: None,
            starts: 1,
        }
    }
}

/// A start for the SQP in the solver's own variables: states and actuated torques at
/// every collocation point (nodes and interval midpoints), scaled in time to the new
/// period and in angle to the new amplitude by the solver.
#[derive(Clone, Debug, PartialEq)]
pub struct WarmStart {
    /// Period of the solution it comes from (s).
    pub period_s: f64,
    /// Amplitude of the solution it comes from (rad).
    pub amplitude_rad: f64,
    /// Its variables, point after point: the 2N states, then the actuated torques.
    pub variables: Vec<f64>,
}

/// Why a control problem could not be posed (bad input: each names its field and the
/// allowed range) or solved at all.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// Cadence zero, negative or not finite.
    #[error(
        "cadence = {} steps/min is out of range: it must be a finite number above 0 steps/min",
        crate::numeric::readable::Readable(*value)
    )]
    Cadence { value: f64 },
    /// Step length zero, negative or not finite.
    #[error("step length = {} m is out of range: it must be a finite number above 0 m", crate::numeric::readable::Readable(*value))]
    StepLength { value: f64 },
    /// A step the leg cannot make by the definition.
    #[error("step length = {value} m is longer than the leg allows: with the {definition} definition the step is at most {max_m} m (legs of L1 + L2 = {leg_m} m, amplitude at most {max_amplitude_deg} deg)")]
    StepTooLong {
        value: f64,
        definition: &'static str,
        max_m: f64,
        leg_m: f64,
        max_amplitude_deg: f64,
    },
    /// The knee range is empty or inverted, or reaches beyond a half turn.
    #[error("knee flexion range [{lower_deg} deg, {upper_deg} deg] is {reason}: it needs lower < upper within [-180 deg, 180 deg]")]
    KneeRange {
        lower_deg: f64,
        upper_deg: f64,
        reason: &'static str,
    },
    /// An odd, too small or too large node count.
    #[error("nodes = {value} is out of range: it must be an even number in [4, 2000] (a node falls on half the stride)")]
    Nodes { value: usize },
    /// Iteration cap or tolerance out of range.
    #[error("{field} = {} is out of range: {allowed}", crate::numeric::readable::Readable(*value))]
    Option {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// The model has no torque input at a joint the actuation asks for.
    #[error("the model has no torque input at joint {joint} ({name}), which --actuate {actuation} needs")]
    NotActuated {
        joint: usize,
        name: String,
        actuation: &'static str,
    },
    /// The model has no segment, or more than [`MAX_SEGMENTS`].
    #[error("the control problem needs a chain of 1 to 6 segments, the model has {dof}")]
    Chain { dof: usize },
    /// A joint index (actuated or ranged) beyond the chain, or the step point.
    #[error("{what} = {value} is out of range: the chain has {dof} joints (0 to {})", dof.saturating_sub(1))]
    Joint {
        what: &'static str,
        value: usize,
        dof: usize,
    },
    /// A joint's range is not a proper interval within a half turn.
    #[error("the range of joint {joint} [{lower_deg} deg, {upper_deg} deg] is {reason}: it needs lower < upper within [-180 deg, 180 deg]")]
    JointRange {
        joint: usize,
        lower_deg: f64,
        upper_deg: f64,
        reason: &'static str,
    },
    /// No joint is actuated, or a joint twice.
    #[error("the actuated joints {joints:?} must be at least one, each once")]
    Actuated { joints: Vec<usize> },
    /// A warm start that does not fit the problem.
    #[error("warm start has {found} variables, the problem needs {expected}")]
    WarmStart { expected: usize, found: usize },
    /// The normal modes of the start could not be computed.
    #[error("cannot initialise from the slow mode: {0}")]
    Modes(#[from] ModesError),
}

/// The most segments the control problem takes.
pub const MAX_SEGMENTS: usize = 6;

/// The stride's period T = 2 * 60 s / cadence (s), cadence in steps/min.
pub fn period_s(cadence_steps_per_min: f64) -> Result<f64, ControlError> {
    if !(cadence_steps_per_min.is_finite() && cadence_steps_per_min > 0.0) {
        return Err(ControlError::Cadence {
            value: cadence_steps_per_min,
        });
    }
    Ok(2.0 * S_PER_MIN / cadence_steps_per_min)
}

/// The thigh's amplitude A (rad) of a step of `step_length_m` for legs of total length
/// `leg_length_m` = L1 + L2 (m), by `definition`.
pub fn amplitude_rad(
    step_length_m: f64,
    leg_length_m: f64,
    definition: AmplitudeDefinition,
) -> Result<f64, ControlError> {
    if !(step_length_m.is_finite() && step_length_m > 0.0) {
        return Err(ControlError::StepLength {
            value: step_length_m,
        });
    }
    let (ratio, max_m, max_amplitude_deg) = match definition {
        AmplitudeDefinition::Paper => (step_length_m / leg_length_m, leg_length_m, 45.0),
        AmplitudeDefinition::Chord => (
            step_length_m / (2.0 * leg_length_m),
            2.0 * leg_length_m,
            90.0,
        ),
    };
    // `!(<=)` so that a NaN ratio (a zero-length leg) is refused too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let too_long = !(ratio <= 1.0);
    if too_long {
        return Err(ControlError::StepTooLong {
            value: step_length_m,
            definition: definition.name(),
            max_m,
            leg_m: leg_length_m,
            max_amplitude_deg,
        });
    }
    Ok(match definition {
        AmplitudeDefinition::Paper => 0.5 * ratio.asin(),
        AmplitudeDefinition::Chord => ratio.asin(),
    })
}

/// Checks the knee range: finite, lower < upper, within a half turn either way.
pub fn check_knee(knee: &KneeRange) -> Result<(), ControlError> {
    let err = |reason| ControlError::KneeRange {
        lower_deg: knee.lower_rad.to_degrees(),
        upper_deg: knee.upper_rad.to_degrees(),
        reason,
    };
    if !(knee.lower_rad.is_finite() && knee.upper_rad.is_finite()) {
        return Err(err("not finite"));
    }
    if knee.lower_rad == knee.upper_rad {
        return Err(err("empty"));
    }
    if knee.lower_rad > knee.upper_rad {
        return Err(err("inverted"));
    }
    let half_turn = std::f64::consts::PI;
    if knee.lower_rad < -half_turn || knee.upper_rad > half_turn {
        return Err(err("beyond a half turn"));
    }
    Ok(())
}

/// Checks the options' numbers (node count, iteration cap, tolerance, knee range).
pub fn check_options(options: &ControlOptions) -> Result<(), ControlError> {
    if options.nodes < 4 || options.nodes > 2000 || options.nodes % 2 == 1 {
        return Err(ControlError::Nodes {
            value: options.nodes,
        });
    }
    if options.max_iterations == 0 {
        return Err(ControlError::Option {
            field: "max_iterations",
            value: 0.0,
            allowed: "at least 1",
        });
    }
    if !(options.tolerance > 0.0 && options.tolerance < 1e-2) {
        return Err(ControlError::Option {
            field: "tolerance",
            value: options.tolerance,
            allowed: "a number in (0, 1e-2)",
        });
    }
    check_knee(&options.knee)?;
    if let Some(ranges) = &options.joint_ranges {
        for r in ranges {
            check_knee(&KneeRange {
                lower_rad: r.lower_rad,
                upper_rad: r.upper_rad,
            })
            .map_err(|e| match e {
                ControlError::KneeRange {
                    lower_deg,
                    upper_deg,
                    reason,
                } => ControlError::JointRange {
                    joint: r.joint,
                    lower_deg,
                    upper_deg,
                    reason,
                },
                other => other,
            })?;
        }
    }
    if options.starts == 0 || options.starts > 10 {
        return Err(ControlError::Option {
            field: "starts",
            value: options.starts as f64,
            allowed: "a whole number in [1, 10]",
        });
    }
    let actuated = options.actuated();
    let mut sorted = actuated.clone();
    sorted.sort_unstable();
    sorted.dedup();
    if actuated.is_empty() || sorted.len() != actuated.len() {
        return Err(ControlError::Actuated { joints: actuated });
    }
    Ok(())
}

/// Checks the joint indices of the options against a chain of `dof` segments.
pub fn check_joints(options: &ControlOptions, dof: usize) -> Result<(), ControlError> {
    if dof == 0 || dof > MAX_SEGMENTS {
        return Err(ControlError::Chain { dof });
    }
    let beyond =
        |what, value: usize| (value >= dof).then_some(ControlError::Joint { what, value, dof });
    for j in options.actuated() {
        if let Some(e) = beyond("actuated joint", j) {
            return Err(e);
        }
    }
    for r in options.ranges(dof) {
        if let Some(e) = beyond("ranged joint", r.joint) {
            return Err(e);
        }
    }
    if let Some(k) = options.leg_segments {
        if k == 0 || k > dof {
            return Err(ControlError::Joint {
                what: "leg segments",
                value: k,
                dof,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_control_goes_through_the_chord_above_45_deg() {
        let leg = 0.9;
        let low =
            ControlTarget::from_amplitude_period(&AmplitudePeriod::new(0.5, 1.0).unwrap(), leg);
        assert_eq!(low.definition, AmplitudeDefinition::Paper);
        assert_eq!(low.step_length_m, leg * 1f64.sin());
        let high =
            ControlTarget::from_amplitude_period(&AmplitudePeriod::new(1.0, 1.0).unwrap(), leg);
        assert_eq!(high.definition, AmplitudeDefinition::Chord);
        assert_eq!(high.step_length_m, 2.0 * leg * 1f64.sin());
    }

    #[test]
    fn joint_ranges_set_the_knees_flexion_only_on_a_two_segment_leg() {
        // The knee's relative angle theta2 - theta1 in [-90, 0] deg is flexion in [0, 90].
        let knee = Some((-std::f64::consts::FRAC_PI_2, 0.0));
        let two = ControlOptions::default().with_joint_ranges(&[None, knee]);
        assert_eq!(two.knee.lower_rad.to_bits(), 0.0f64.to_bits());
        assert_eq!(two.knee.upper_rad, std::f64::consts::FRAC_PI_2);
        assert_eq!(
            two.ranges(2),
            vec![JointRange {
                joint: 1,
                lower_rad: -std::f64::consts::FRAC_PI_2,
                upper_rad: 0.0
            }]
        );
        let three = ControlOptions::default().with_joint_ranges(&[None, knee, Some((0.1, 0.2))]);
        assert_eq!(three.knee, KneeRange::FREE);
        assert_eq!(
            three.ranges(3).iter().map(|r| r.joint).collect::<Vec<_>>(),
            [1, 2]
        );
    }

    #[test]
    fn the_period_is_two_steps() {
        assert!((period_s(120.0).unwrap() - 1.0).abs() < 1e-15);
        assert!(matches!(period_s(0.0), Err(ControlError::Cadence { .. })));
        assert!(matches!(
            period_s(f64::NAN),
            Err(ControlError::Cadence { .. })
        ));
    }

    #[test]
    fn amplitudes_invert_the_step_definitions() {
        let a = amplitude_rad(0.7, 0.9, AmplitudeDefinition::Paper).unwrap();
        assert!((0.9 * (2.0 * a).sin() - 0.7).abs() < 1e-14);
        let c = amplitude_rad(0.7, 0.9, AmplitudeDefinition::Chord).unwrap();
        assert!((2.0 * 0.9 * c.sin() - 0.7).abs() < 1e-14);
        let e = amplitude_rad(0.95, 0.9, AmplitudeDefinition::Paper).unwrap_err();
        assert!(e.to_string().contains("at most 0.9 m"), "{e}");
        assert!(amplitude_rad(1.7, 0.9, AmplitudeDefinition::Chord).is_ok());
        assert!(matches!(
            amplitude_rad(0.0, 0.9, AmplitudeDefinition::Paper),
            Err(ControlError::StepLength { .. })
        ));
    }

    #[test]
    fn knee_ranges_must_be_proper_intervals() {
        assert!(check_knee(&KneeRange::FREE).is_ok());
        assert!(check_knee(&KneeRange::NO_HYPEREXTENSION).is_ok());
        let inverted = KneeRange {
            lower_rad: 1.0,
            upper_rad: 0.0,
        };
        let e = check_knee(&inverted).unwrap_err();
        assert!(e.to_string().contains("inverted"), "{e}");
        let empty = KneeRange {
            lower_rad: 0.5,
            upper_rad: 0.5,
        };
        assert!(check_knee(&empty)
            .unwrap_err()
            .to_string()
            .contains("empty"));
    }

    #[test]
    fn node_counts_are_even_and_bounded() {
        for bad in [0, 3, 5, 2002] {
            let o = ControlOptions {
                nodes: bad,
                ..ControlOptions::default()
            };
            assert!(matches!(check_options(&o), Err(ControlError::Nodes { .. })));
        }
        assert!(check_options(&ControlOptions::default()).is_ok());
    }
}
