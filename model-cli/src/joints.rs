//! The joints of the model a command runs, in the model's words: one label per segment
//! (its proximal joint, proximal first), the declared ranges of the relative angles
//! theta_j - theta_{j-1} (rad), and the step point; and the flags that name joints,
//! `--range JOINT=LO..HI` and `--actuate hip,knee,ankle|all`.
//!
//! Labels are the declared names, else `<segment>_joint`
//! (`model_symbolic::declaration::default_joint_label`); the compiled paper leg, the
//! population legs and the individuals have `hip` and `knee` (docs/conventions.md
//! "Joint names").

// The commands take these up one by one (fit and control first).
#![allow(dead_code)]

use crate::error::{CliError, CliResult};
use model_core::data::units::{parse_quantity_any_sign, QuantityKind};

/// The joints of a chain, one entry per segment, proximal first.
#[derive(Clone, Debug, PartialEq)]
pub struct Joints {
    /// Each segment's proximal joint's label.
    pub labels: Vec<String>,
    /// Each joint's declared range of theta_j - theta_{j-1} (rad), if any.
    pub ranges: Vec<Option<(f64, f64)>>,
    /// The joint that ends the leg of a step (`step_point = "ankle"`), if declared.
    pub step_point: Option<String>,
}

impl Joints {
    /// The paper's two-segment leg (compiled, of a population or an individual): the
    /// hip and the knee, no declared ranges, the step point its distal end.
    pub fn paper_leg() -> Self {
        Joints {
            labels: vec!["hip".to_string(), "knee".to_string()],
            ranges: vec![None, None],
            step_point: None,
        }
    }

    /// Whether the second joint is named `knee`: only then is theta2 - theta1 above 0 a
    /// knee's hyperextension, and only then do reports speak of a knee.
    pub fn second_is_knee(&self) -> bool {
        self.labels.get(1).is_some_and(|l| l == "knee")
    }

    /// Number of joints (= segments).
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// The model's joint names as a list for messages: `hip, knee, ankle`.
    pub fn names_text(&self) -> String {
        self.labels.join(", ")
    }

    /// The index of the joint `name`, or an error for `flag` listing the model's
    /// joints. On a two-segment chain whose joints are not named `hip` and `knee`,
    /// `hip` and `knee` still name its first and second joint (what `--actuate` took
    /// before joints had names).
    pub fn index(&self, name: &str, flag: &str) -> CliResult<usize> {
        if let Some(k) = self.labels.iter().position(|l| l == name) {
            return Ok(k);
        }
        if self.len() == 2 {
            match name {
                "hip" => return Ok(0),
                "knee" => return Ok(1),
                _ => {}
            }
        }
        Err(CliError::input(format!(
            "{flag}: `{name}` is not a joint of this model; its joints are {}",
            self.names_text()
        )))
    }

    /// The segment (0-based, at least 1) whose proximal joint is the step point:
    /// `--step-point JOINT` if given, else the model's `step_point`; `None` for the
    /// distal end of the last segment.
    pub fn step_point_segment(&self, flag_value: Option<&str>) -> CliResult<Option<usize>> {
        let (name, flag) = match (flag_value, &self.step_point) {
            (Some(n), _) => (n, "--step-point"),
            (None, Some(n)) => (n.as_str(), "the model's step_point"),
            (None, None) => return Ok(None),
        };
        let k = self.index(name, flag)?;
        if k == 0 {
            return Err(CliError::input(format!(
                "{flag} {name}: the first joint is where the leg starts, so it cannot end it; allowed: {}",
                self.labels[1..].join(", ")
            )));
        }
        Ok(Some(k))
    }
}

/// `--range JOINT=LO..HI`: the joint's index and its range of theta_j - theta_{j-1}
/// (rad), each bound an angle with unit, negative allowed (`knee=-90deg..0deg`).
pub fn parse_range(spec: &str, joints: &Joints) -> CliResult<(usize, (f64, f64))> {
    let bad = |why: &str| {
        CliError::input(format!(
            "--range {spec}: {why}; expected JOINT=LOW..HIGH with angle units, e.g. knee=-90deg..0deg (the relative angle theta_j - theta_(j-1)); the joints are {}",
            joints.names_text()
        ))
    };
    let (name, range) = spec.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let (lo, hi) = range.split_once("..").ok_or_else(|| bad("no `..`"))?;
    let k = joints.index(name.trim(), &format!("--range {spec}"))?;
    let angle = |s: &str| {
        parse_quantity_any_sign(s.trim(), QuantityKind::Angle)
            .map_err(|e| CliError::input(format!("--range {spec}: {e}")))
    };
    let (lo, hi) = (angle(lo)?, angle(hi)?);
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(bad(
            "the range is empty, inverted or not finite (LOW must be below HIGH)",
        ));
    }
    Ok((k, (lo, hi)))
}

/// `--actuate hip,knee,ankle` or `--actuate all`: which joints carry a torque, one
/// flag per joint, proximal first. Names resolve against the model's labels; a name
/// given twice or none at all is refused.
pub fn parse_actuate(spec: &str, joints: &Joints) -> CliResult<Vec<bool>> {
    let flag = format!("--actuate {spec}");
    if spec.trim() == "all" {
        return Ok(vec![true; joints.len()]);
    }
    let mut actuated = vec![false; joints.len()];
    for name in spec.split(',').map(str::trim) {
        if name.is_empty() {
            return Err(CliError::input(format!(
                "{flag}: a joint name is empty; give the joints to actuate separated by commas, from {}, or `all`",
                joints.names_text()
            )));
        }
        let k = joints.index(name, &flag)?;
        if actuated[k] {
            return Err(CliError::input(format!("{flag}: `{name}` is given twice")));
        }
        actuated[k] = true;
    }
    Ok(actuated)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg_with_foot() -> Joints {
        Joints {
            labels: vec!["hip".into(), "knee".into(), "ankle".into()],
            ranges: vec![None; 3],
            step_point: Some("ankle".into()),
        }
    }

    #[test]
    fn ranges_read_negative_angles_with_units() {
        let (k, (lo, hi)) = parse_range("knee=-90deg..0deg", &leg_with_foot()).unwrap();
        assert_eq!(k, 1);
        assert!((lo + std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(hi, 0.0);
        let (k, (lo, hi)) = parse_range("ankle=-0.5rad..0.25rad", &leg_with_foot()).unwrap();
        assert_eq!((k, lo, hi), (2, -0.5, 0.25));
        for bad in [
            "knee=0deg..-90deg",
            "knee=1deg..1deg",
            "knee=-90..0",
            "toe=0deg..1deg",
            "knee",
        ] {
            assert!(parse_range(bad, &leg_with_foot()).is_err(), "{bad}");
        }
        let e = parse_range("toe=0deg..1deg", &leg_with_foot())
            .unwrap_err()
            .to_string();
        assert!(e.contains("hip, knee, ankle"), "{e}");
    }

    #[test]
    fn actuation_names_the_models_joints() {
        let j = leg_with_foot();
        assert_eq!(parse_actuate("hip,ankle", &j).unwrap(), [true, false, true]);
        assert_eq!(parse_actuate("all", &j).unwrap(), [true; 3]);
        let e = parse_actuate("shoulder", &j).unwrap_err().to_string();
        assert!(e.contains("its joints are hip, knee, ankle"), "{e}");
        assert!(parse_actuate("hip,hip", &j).is_err());
        assert!(parse_actuate("hip,", &j).is_err());
        // A two-segment chain with other names still takes `hip` and `knee`.
        let arm = Joints {
            labels: vec!["shoulder".into(), "elbow".into()],
            ranges: vec![None; 2],
            step_point: None,
        };
        assert_eq!(parse_actuate("hip,knee", &arm).unwrap(), [true, true]);
        assert_eq!(parse_actuate("elbow", &arm).unwrap(), [false, true]);
    }

    #[test]
    fn the_step_point_is_a_joint_below_the_first() {
        let j = leg_with_foot();
        assert_eq!(j.step_point_segment(None).unwrap(), Some(2));
        assert_eq!(j.step_point_segment(Some("knee")).unwrap(), Some(1));
        assert!(j.step_point_segment(Some("hip")).is_err());
        assert_eq!(Joints::paper_leg().step_point_segment(None).unwrap(), None);
    }
}
