//! `--stop JOINT=lock|stop` (repeatable) on `simulate`, `gait` and `chaos`: a stop on
//! any joint of the chain, on the joint's range [lo, hi] of its relative angle
//! theta_j - theta_{j-1} (model_core::simulate::joints), and the lines that report its
//! events. `--knee lock|stop` stays the shorthand for the joint named `knee` with no
//! hyperextension (theta2 - theta1 <= 0): on a two-segment chain without `--stop` it
//! runs the two-segment knee policy as it always has.

use crate::error::{CliError, CliResult};
use crate::joints::{parse_range, Joints};
use clap::Args;
use model_core::simulate::{JointStop, KneePolicy, RunEnd, Simulation, StopAction};

/// The `--stop` option.
#[derive(Args, Clone, Debug, Default)]
pub struct StopArgs {
    /// A stop on a joint's range, JOINT=lock or JOINT=stop (repeatable; e.g. --stop
    /// knee=lock --stop ankle=stop). `lock`: at a bound the joint locks through a
    /// plastic impact and its two segments swing as one body until the stop would have
    /// to pull; `stop`: the run ends where the joint leaves its range. The range is the
    /// joint's, on its relative angle theta_j - theta_{j-1} (the hip's on theta1): the
    /// model file's `range` or --range, and for a joint named `knee` without one, no
    /// hyperextension (theta2 - theta1 <= 0).
    #[arg(long = "stop", value_name = "JOINT=lock|stop")]
    pub stops: Vec<String>,
    /// The range of a joint's relative angle theta_j - theta_{j-1} for its --stop,
    /// JOINT=LO..HI with angle units (repeatable; e.g. --range ankle=-30deg..20deg);
    /// replaces the model file's `range` of that joint.
    #[arg(
        long = "range",
        value_name = "JOINT=LO..HI",
        allow_hyphen_values = true
    )]
    pub ranges: Vec<String>,
}

/// The joints of a chain of `n` segments the commands build themselves: the paper's
/// leg (`hip`, `knee`) for two; `joint1`, `joint2`, ... otherwise (a model file names
/// its own, see `ModelDescription::joints`).
pub fn default_for(n: usize) -> Joints {
    if n == 2 {
        return Joints::paper_leg();
    }
    Joints {
        labels: (1..=n).map(|j| format!("joint{j}")).collect(),
        ranges: vec![None; n],
        step_point: None,
    }
}

/// The name of joint `j` in `joints`.
fn name(joints: &Joints, j: usize) -> &str {
    joints.labels.get(j).map_or("?", String::as_str)
}

/// The knee policy and joint stops of a run of a chain with joints `table`, from
/// `--knee` (`knee`), `--stop` and `--range` (`args`; a --range replaces the joint's
/// declared range). Without `--stop` on a two-segment chain
/// `--knee` stays the two-segment knee policy (its outputs unchanged); otherwise
/// `--knee lock|stop` becomes the stop of the joint named `knee` with no
/// hyperextension, and the policy `ignore`.
pub fn resolve(
    knee: KneePolicy,
    args: &StopArgs,
    table: &Joints,
) -> CliResult<(KneePolicy, Vec<JointStop>)> {
    let n = table.len();
    let specs = &args.stops;
    let mut ranges = table.ranges.clone();
    for spec in &args.ranges {
        let (j, range) = parse_range(spec, table)?;
        ranges[j] = Some(range);
    }
    if specs.is_empty() && (knee == KneePolicy::Ignore || n == 2) {
        if let Some(spec) = args.ranges.first() {
            return Err(CliError::input(format!(
                "--range {spec} applies to the joints of --stop (or --knee beyond two segments), and none is given: add --stop JOINT=lock or JOINT=stop"
            )));
        }
        return Ok((knee, Vec::new()));
    }
    let known = || table.names_text();
    let index_of = |name: &str| table.labels.iter().position(|l| l == name);
    let mut stops: Vec<JointStop> = Vec::with_capacity(specs.len() + 1);
    for spec in specs {
        let (name, action) = spec.split_once('=').ok_or_else(|| {
            CliError::input(format!(
                "--stop {spec}: give JOINT=lock or JOINT=stop, JOINT one of {}",
                known()
            ))
        })?;
        let name = name.trim();
        let action: StopAction = action
            .parse()
            .map_err(|e| CliError::input(format!("--stop {spec}: {e}")))?;
        let joint = index_of(name).ok_or_else(|| {
            CliError::input(format!(
                "--stop {spec}: the model has no joint `{name}`; its joints are {}",
                known()
            ))
        })?;
        if stops.iter().any(|s| s.joint == joint) {
            return Err(CliError::input(format!(
                "--stop {spec}: joint `{name}` has a stop already; give one per joint"
            )));
        }
        let (lower_rad, upper_rad) = match (ranges[joint], name) {
            (Some(r), _) => r,
            (None, "knee") => (f64::NEG_INFINITY, 0.0),
            (None, _) => {
                return Err(CliError::input(format!(
                    "--stop {spec}: joint `{name}` has no range: declare `range = [\"LO\", \"HI\"]` on the joint in the model file, or give --range {name}=LO..HI"
                )))
            }
        };
        stops.push(JointStop {
            joint,
            lower_rad,
            upper_rad,
            action,
        });
    }
    if knee != KneePolicy::Ignore {
        let action = match knee {
            KneePolicy::Lock => StopAction::Lock,
            _ => StopAction::Stop,
        };
        let joint = index_of("knee").ok_or_else(|| {
            CliError::input(format!(
                "--knee {knee} is the stop of a joint named `knee`, and the model's joints are {}: give --stop JOINT=lock or JOINT=stop",
                known()
            ))
        })?;
        if stops.iter().any(|s| s.joint == joint) {
            return Err(CliError::input(format!(
                "--knee {knee} and --stop knee=... both stop the knee: give one"
            )));
        }
        stops.push(JointStop {
            joint,
            lower_rad: f64::NEG_INFINITY,
            upper_rad: 0.0,
            action,
        });
    }
    Ok((KneePolicy::Ignore, stops))
}

/// How many lock and unlock lines a report prints before it counts the rest.
const EVENT_LINES: usize = 12;

/// The stderr lines of a run's joint stops: how a `stop` ended it, and its locks and
/// unlocks (the first few in full, the count of the rest), each naming the joint by
/// `table` with the time and the state there.
pub fn event_lines(run: &Simulation, table: &Joints) -> Vec<String> {
    let list = |v: &[f64]| {
        v.iter()
            .map(|a| format!("{a:.6}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let side = |upper: bool| if upper { "upper" } else { "lower" };
    let mut lines = Vec::new();
    let mut events: Vec<(f64, String)> = Vec::new();
    for l in &run.joint_locks {
        let im = &l.impact;
        events.push((
            l.t_s,
            format!(
                "limb: joint `{}` locked at t = {} s at its {} bound {} rad: theta = ({}) rad, omega = ({}) rad/s after the impact, {:.6} J lost",
                name(table, l.joint),
                l.t_s,
                side(l.upper),
                l.bound_rad,
                list(&im.theta_after_rad),
                list(&im.omega_after_rad_s),
                im.energy_lost_j()
            ),
        ));
    }
    for u in &run.joint_unlocks {
        let n = u.state.len() / 2;
        events.push((
            u.t_s,
            format!(
                "limb: joint `{}` unlocked at t = {} s{}: theta = ({}) rad, omega = ({}) rad/s",
                name(table, u.joint),
                u.t_s,
                if u.immediate {
                    " (at the impact: its stop would have to pull)"
                } else {
                    ""
                },
                list(&u.state[..n]),
                list(&u.state[n..])
            ),
        ));
    }
    // Locks before the unlocks of the same instant (the order they happened in).
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total = events.len();
    lines.extend(events.into_iter().take(EVENT_LINES).map(|e| e.1));
    if total > EVENT_LINES {
        lines.push(format!(
            "limb: ... and {} more lock and unlock events ({} locks, {} unlocks in all)",
            total - EVENT_LINES,
            run.joint_locks.len(),
            run.joint_unlocks.len()
        ));
    }
    if let RunEnd::JointStop { t_s, joint, upper } = run.end {
        let n = run.final_state.len() / 2;
        lines.push(format!(
            "limb: joint `{}` reached its {} bound at t = {t_s} s and --stop {}=stop ended the run there: theta = ({}) rad, omega = ({}) rad/s",
            name(table, joint),
            side(upper),
            name(table, joint),
            list(&run.final_state[..n]),
            list(&run.final_state[n..])
        ));
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Joints {
        Joints {
            labels: vec!["hip".into(), "knee".into(), "ankle".into()],
            ranges: vec![None, None, Some((-0.5, 0.3))],
            step_point: None,
        }
    }

    fn stops(specs: &[&str]) -> StopArgs {
        StopArgs {
            stops: specs.iter().map(|s| s.to_string()).collect(),
            ranges: Vec::new(),
        }
    }

    #[test]
    fn stops_take_the_joint_range_and_the_knee_defaults_to_no_hyperextension() {
        let (policy, got) = resolve(
            KneePolicy::Ignore,
            &stops(&["ankle=lock", "knee=stop"]),
            &table(),
        )
        .unwrap();
        assert_eq!(policy, KneePolicy::Ignore);
        let ankle = JointStop {
            joint: 2,
            lower_rad: -0.5,
            upper_rad: 0.3,
            action: StopAction::Lock,
        };
        assert_eq!(got, [ankle, JointStop::knee(StopAction::Stop)]);
        // --range replaces the declared range.
        let mut args = stops(&["ankle=lock"]);
        args.ranges = vec!["ankle=-0.25rad..0.5rad".to_string()];
        let (_, got) = resolve(KneePolicy::Ignore, &args, &table()).unwrap();
        assert_eq!((got[0].lower_rad, got[0].upper_rad), (-0.25, 0.5));
        args.stops.clear();
        assert!(resolve(KneePolicy::Ignore, &args, &table()).is_err());
    }

    #[test]
    fn knee_is_a_shorthand_beyond_two_segments_and_unchanged_for_two() {
        let got = resolve(KneePolicy::Lock, &stops(&[]), &table()).unwrap();
        assert_eq!(
            got,
            (KneePolicy::Ignore, vec![JointStop::knee(StopAction::Lock)])
        );
        let two = default_for(2);
        assert_eq!(
            resolve(KneePolicy::Lock, &stops(&[]), &two).unwrap(),
            (KneePolicy::Lock, vec![])
        );
        let arm = Joints {
            labels: vec!["shoulder".into(), "elbow".into(), "wrist".into()],
            ranges: vec![None; 3],
            step_point: None,
        };
        let e = resolve(KneePolicy::Stop, &stops(&[]), &arm).unwrap_err();
        assert!(
            e.message.contains("shoulder, elbow, wrist"),
            "{}",
            e.message
        );
    }

    #[test]
    fn bad_stops_name_the_flag_and_the_joints() {
        for (spec, says) in [
            (
                "toe=lock",
                "no joint `toe`; its joints are hip, knee, ankle",
            ),
            ("ankle=bend", "unknown joint stop `bend`"),
            ("ankle", "give JOINT=lock or JOINT=stop"),
            ("hip=lock", "joint `hip` has no range"),
        ] {
            let e = resolve(KneePolicy::Ignore, &stops(&[spec]), &table()).unwrap_err();
            assert_eq!(e.code, crate::error::EXIT_BAD_INPUT);
            assert!(e.message.contains(says), "{spec}: {}", e.message);
        }
        assert!(resolve(
            KneePolicy::Ignore,
            &stops(&["ankle=lock", "ankle=stop"]),
            &table()
        )
        .is_err());
        assert!(resolve(KneePolicy::Lock, &stops(&["knee=lock"]), &table()).is_err());
    }
}
