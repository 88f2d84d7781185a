//! The joints of the chain `fit` and `control` run on, in the model's words, as `limb
//! fit` and `limb control` read them (`model-cli/src/joints.rs`, `targets.rs`): one
//! label per segment (its proximal joint, proximal first), the declared ranges of the
//! relative angles theta_j - theta_(j-1) (rad), the step point, the segments' names and
//! lengths (m); and the arguments that name joints (`actuate`, `ranges`, `step_point`)
//! and the amplitude-and-period target, with the CLI's rules and the Python argument
//! named in every error.
//!
//! Labels are a model file's (the declared name, else `<segment>_joint`); the paper's
//! compiled leg of a population or an individual has `hip` and `knee`
//! (docs/conventions.md "Joint names").

use crate::errors::{argument, Failure, Outcome};
use crate::model::{Built, Core};
pub use model_core::gait::stride_target::AmplitudePeriod;
use model_core::gait::stride_target::{leg_length, AmplitudePeriodError};
use model_core::Dynamics;

/// The most segments `fit` and `control` take (the library's `MAX_SEGMENTS` of both).
pub const MAX_SEGMENTS: usize = model_core::gait::fit::MAX_SEGMENTS;

/// A chain's joints, segments and lengths.
#[derive(Clone, Debug)]
pub struct Chain {
    /// Each segment's proximal joint's label, proximal first.
    pub labels: Vec<String>,
    /// Each joint's declared range of theta_j - theta_(j-1) (rad), if any.
    pub ranges: Vec<Option<(f64, f64)>>,
    /// The model's `step_point` (a joint label), if declared.
    pub step_point: Option<String>,
    /// The segments' names, proximal first (`thigh`, `shank` on the paper's leg).
    pub segments: Vec<String>,
    /// The segments' lengths (m).
    pub lengths: Vec<f64>,
}

impl Chain {
    /// Number of segments N (= joints).
    pub fn dof(&self) -> usize {
        self.labels.len()
    }

    /// The joints as a list for messages: `hip, knee, ankle`.
    pub fn names_text(&self) -> String {
        self.labels.join(", ")
    }

    /// The joint named `knee`, or the second joint of a two-segment chain: what the
    /// knee's Table 2 bound, `bounds["knee"]` and control's `knee` act on.
    pub fn knee(&self) -> Option<usize> {
        self.labels
            .iter()
            .position(|l| l == "knee")
            .or((self.dof() == 2).then_some(1))
    }

    /// The index of the joint `name`, or an error for `arg` listing the model's
    /// joints. On a two-segment chain, `hip` and `knee` also name its first and second
    /// joint whatever their labels (as the CLI takes them).
    pub fn index(&self, name: &str, arg: &str) -> Outcome<usize> {
        if let Some(k) = self.labels.iter().position(|l| l == name) {
            return Ok(k);
        }
        if self.dof() == 2 {
            match name {
                "hip" => return Ok(0),
                "knee" => return Ok(1),
                _ => {}
            }
        }
        Err(argument(
            arg,
            format!(
                "`{name}` is not a joint of this model; its joints are {}",
                self.names_text()
            ),
        ))
    }

    /// The number of segments above the step point (at least 1): `step_point` if given,
    /// else the model's; `None` for the distal end of the last segment.
    pub fn step_point_segment(&self, given: Option<&str>) -> Outcome<Option<usize>> {
        let (name, what) = match (given, &self.step_point) {
            (Some(n), _) => (n, "step_point"),
            (None, Some(n)) => (n.as_str(), "step_point (the model's)"),
            (None, None) => return Ok(None),
        };
        let k = self.index(name, what)?;
        if k == 0 {
            return Err(argument(
                what,
                format!(
                    "`{name}` is the first joint, where the leg starts, so it cannot end it; allowed: {}",
                    self.labels[1..].join(", ")
                ),
            ));
        }
        Ok(Some(k))
    }

    /// The leg length of a step (m): the summed length of the first `leg_segments`
    /// segments (all of them for `None`).
    pub fn leg_length(&self, leg_segments: Option<usize>) -> f64 {
        leg_length(&self.lengths, leg_segments)
    }

    /// `ranges`: each (joint, low, high) as the joint's index and its range of
    /// theta_j - theta_(j-1) (rad), low below high, both finite.
    // `!(lo < hi)` on purpose: NaN is refused too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn range(&self, name: &str, lower: f64, upper: f64) -> Outcome<usize> {
        let k = self.index(name.trim(), "ranges")?;
        if !(lower.is_finite() && upper.is_finite() && lower < upper) {
            return Err(argument(
                "ranges",
                format!("{name}: ({lower}, {upper}) is empty, inverted or not finite (low must be below high, rad, of the relative angle theta_j - theta_(j-1))"),
            ));
        }
        Ok(k)
    }

    /// `actuate`: the joints by name (or the single name `all`), one flag per joint,
    /// proximal first; a name given twice or none at all is refused.
    pub fn actuated(&self, names: &[String]) -> Outcome<Vec<bool>> {
        let allowed = || format!("{}, or \"all\"", self.names_text());
        if names.len() == 1 && names[0].trim() == "all" {
            return Ok(vec![true; self.dof()]);
        }
        if names.is_empty() {
            return Err(argument(
                "actuate",
                format!(
                    "no joint given; give the joints to actuate from {}",
                    allowed()
                ),
            ));
        }
        let mut flags = vec![false; self.dof()];
        for name in names.iter().map(|n| n.trim()) {
            if name.is_empty() {
                return Err(argument(
                    "actuate",
                    format!("a joint name is empty; give joints from {}", allowed()),
                ));
            }
            let k = self.index(name, "actuate").map_err(|_| {
                argument(
                    "actuate",
                    format!(
                        "`{name}` is not a joint of this model; allowed: {}",
                        allowed()
                    ),
                )
            })?;
            if flags[k] {
                return Err(argument("actuate", format!("`{name}` is given twice")));
            }
            flags[k] = true;
        }
        Ok(flags)
    }
}

/// `amplitude` (rad) and `period` (s): both or neither (`None`), and not with the step
/// length or the cadence (`step_length`, `cadence` given), which state the same target
/// in other words; A in (0, 90 deg), T above 0 s and finite.
pub fn amplitude_period(
    amplitude: Option<f64>,
    period: Option<f64>,
    step_length: bool,
    cadence: bool,
) -> Outcome<Option<AmplitudePeriod>> {
    let (a, t) = match (amplitude, period) {
        (None, None) => return Ok(None),
        (Some(a), Some(t)) => (a, t),
        (Some(_), None) => {
            return Err(argument(
                "period",
                "amplitude and period go together (the amplitude of theta1, rad, and the stride's period, s); give period too",
            ))
        }
        (None, Some(_)) => {
            return Err(argument(
                "amplitude",
                "amplitude and period go together (the amplitude of theta1, rad, and the stride's period, s); give amplitude too",
            ))
        }
    };
    for (arg, given) in [("step_length", step_length), ("cadence", cadence)] {
        if given {
            return Err(argument(
                arg,
                "cannot be given with amplitude and period (the same target in other words)",
            ));
        }
    }
    AmplitudePeriod::new(a, t).map(Some).map_err(|e| match e {
        AmplitudePeriodError::Amplitude => argument(
            "amplitude",
            format!("{a} rad is out of range: it must be above 0 and below pi/2 rad (90 deg)"),
        ),
        AmplitudePeriodError::Period => argument(
            "period",
            format!("{t} s is out of range: it must be above 0 s and finite"),
        ),
    })
}

impl Core {
    /// The chain `fit` and `control` run on, or an error unless it has 1 to 6 segments
    /// (`what` names the call).
    pub fn chain_of(&self, what: &str) -> Outcome<Chain> {
        let dof = self.dof();
        if !(1..=MAX_SEGMENTS).contains(&dof) {
            return Err(Failure::Argument(format!(
                "{what} takes a chain of 1 to {MAX_SEGMENTS} segments; model `{}` ({}) has {dof}",
                self.label,
                self.origin()
            )));
        }
        let mut lengths = vec![0.0; dof];
        Ok(match &self.built {
            Built::File { file, runtime } => {
                runtime.segment_lengths(&mut lengths);
                Chain {
                    labels: file.joint_labels.clone(),
                    ranges: file.joint_ranges.clone(),
                    step_point: file.step_point.clone(),
                    segments: file.segment_names.clone(),
                    lengths,
                }
            }
            Built::Chain { leg, .. } => {
                leg.segment_lengths(&mut lengths);
                Chain {
                    labels: vec!["hip".into(), "knee".into()],
                    ranges: vec![None, None],
                    step_point: None,
                    segments: vec!["thigh".into(), "shank".into()],
                    lengths,
                }
            }
        })
    }
}
