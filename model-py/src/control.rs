//! `Core.control`: the minimum-effort periodic swing of a chain of 1 to 6 segments for
//! a target step length (m) and cadence (steps/min) through the step point, or an
//! amplitude (rad) and period (s) of theta1: `model_core::control::solve_swing` with
//! the options of `limb control` (Hermite-Simpson collocation, SQP of Clarabel QPs;
//! docs/control-chains.md): the actuated joints by the model's names, the ranges of
//! the joints' relative angles, the starts. An infeasible or failed solve is a status,
//! not an error. The keys are those of `limb control --json` (its `meta` aside), with
//! the stride's samples as NumPy arrays instead of `samples`.

use crate::chain::{amplitude_period, Chain};
use crate::convert::{array1, array2, to_py};
use crate::errors::{argument, released, Failure, Outcome};
use crate::fit::state_json;
use crate::model::{Built, Core};
use model_core::control::{
    solve_swing, Actuation, AmplitudeDefinition, ControlError, ControlOptions, ControlStatus,
    ControlTarget, JointEffort, KneeRange, SwingSolution,
};
use model_core::model::leg::DrivenLeg;
use model_core::model::runtime::RuntimeModel;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::json;

/// The most starts of a solve (`limb control --starts`).
const MAX_STARTS: usize = 10;

/// A library error as the Python one, naming the argument it is about; `amplitude`:
/// whether the target was given as an amplitude and period (then a step the leg cannot
/// make is the amplitude's).
fn control_error(e: ControlError, amplitude: bool) -> Failure {
    let step = if amplitude {
        "amplitude"
    } else {
        "step_length"
    };
    match &e {
        ControlError::Modes(_) => Failure::Work(e.to_string()),
        ControlError::Cadence { .. } => argument(if amplitude { "period" } else { "cadence" }, &e),
        ControlError::StepLength { .. } | ControlError::StepTooLong { .. } => argument(step, &e),
        ControlError::Nodes { .. } => argument("nodes", &e),
        ControlError::KneeRange { .. } => argument("knee", &e),
        ControlError::JointRange { .. } => argument("ranges", &e),
        ControlError::NotActuated { .. } | ControlError::Actuated { .. } => argument("actuate", &e),
        ControlError::Option { field, .. } => argument(field, &e),
        _ => Failure::Argument(e.to_string()),
    }
}

fn reason(status: &ControlStatus) -> Option<&str> {
    match status {
        ControlStatus::Optimal => None,
        ControlStatus::Infeasible { constraint } => Some(constraint),
        ControlStatus::Failed { reason } => Some(reason),
    }
}

/// The ranges of the joints' relative angles theta_j - theta_(j-1) (rad), as `limb
/// control` makes them: the model's, then `knee` ("free" or "no-hyperextension", the
/// flexion theta_(k-1) - theta_k) for the joint named knee (the second of a
/// two-segment chain; "free" by default only where the model declares none), then each
/// of `ranges` (joint, low, high).
fn joint_ranges(
    chain: &Chain,
    knee: Option<&str>,
    ranges: &[(String, f64, f64)],
) -> Outcome<Vec<Option<(f64, f64)>>> {
    let mut out = chain.ranges.clone();
    let flexion = match knee {
        None | Some("free") => KneeRange::FREE,
        Some("no-hyperextension") => KneeRange::NO_HYPEREXTENSION,
        Some(other) => {
            return Err(argument(
                "knee",
                format!("unknown knee range `{other}`; allowed: None (the model's range, else free), free, no-hyperextension"),
            ))
        }
    };
    match chain.knee() {
        Some(k) if knee.is_some() || out[k].is_none() => {
            out[k] = Some((-flexion.upper_rad + 0.0, -flexion.lower_rad + 0.0));
        }
        Some(_) => {}
        None if knee.is_some() => {
            return Err(argument(
                "knee",
                format!(
                    "applies to a joint named `knee`; this model's joints are {}: give the range with ranges={{JOINT: (low, high)}}",
                    chain.names_text()
                ),
            ))
        }
        None => {}
    }
    for (name, lower, upper) in ranges {
        let k = chain.range(name, *lower, *upper)?;
        out[k] = Some((*lower, *upper));
    }
    Ok(out)
}

/// The solver's options, as `limb control` makes them from its flags.
fn control_options(
    chain: &Chain,
    actuate: &[String],
    knee: Option<&str>,
    ranges: &[(String, f64, f64)],
    step_point: Option<&str>,
    nodes: usize,
    starts: usize,
) -> Outcome<ControlOptions> {
    let flags = chain.actuated(actuate)?;
    let actuation = match flags.as_slice() {
        [true, true] => Actuation::HipKnee,
        _ => Actuation::Hip,
    };
    let ranges = joint_ranges(chain, knee, ranges)?;
    if !(1..=MAX_STARTS).contains(&starts) {
        return Err(argument(
            "starts",
            format!("{starts} is out of range: it must be a whole number in [1, {MAX_STARTS}]"),
        ));
    }
    Ok(ControlOptions {
        actuation,
        nodes,
        actuated_joints: Some(
            flags
                .iter()
                .enumerate()
                .filter(|(_, a)| **a)
                .map(|(j, _)| j)
                .collect(),
        ),
        leg_segments: chain.step_point_segment(step_point)?,
        starts,
        ..ControlOptions::default()
    }
    .with_joint_ranges(&ranges))
}

/// The target: `step_length` (m) and `cadence` (steps/min) under `step_definition`, or
/// `amplitude` A (rad) and `period` T (s) as the step and cadence of the same stride
/// for the leg of a step, L_leg (m): cadence 2 * 60 s / T, step L_leg sin(2A) (the
/// paper's definition, A up to 45 deg) or 2 L_leg sin(A) (chord, above).
fn control_target(
    step_length: Option<f64>,
    cadence: Option<f64>,
    amplitude: Option<f64>,
    period: Option<f64>,
    step_definition: &str,
    leg_m: f64,
) -> Outcome<ControlTarget> {
    let definition = match step_definition {
        "paper" => AmplitudeDefinition::Paper,
        "chord" => AmplitudeDefinition::Chord,
        other => {
            return Err(argument(
                "step_definition",
                format!("unknown definition `{other}`; allowed: paper, chord"),
            ))
        }
    };
    if let Some(ap) = amplitude_period(amplitude, period, step_length.is_some(), cadence.is_some())?
    {
        if definition != AmplitudeDefinition::Paper {
            return Err(argument(
                "step_definition",
                "cannot be given with amplitude and period: the definition follows from the amplitude (paper up to pi/4 rad, chord above)",
            ));
        }
        return Ok(ControlTarget::from_amplitude_period(&ap, leg_m));
    }
    match (step_length, cadence) {
        (Some(s), Some(c)) => Ok(ControlTarget {
            step_length_m: s,
            cadence_steps_per_min: c,
            definition,
        }),
        (s, _) => Err(argument(
            if s.is_none() { "step_length" } else { "cadence" },
            "control needs a target: step_length (m) and cadence (steps/min), or amplitude (rad) and period (s)",
        )),
    }
}

/// The scalar keys of `limb control --json` (the samples go as arrays).
fn control_json(
    s: &SwingSolution,
    target: &ControlTarget,
    options: &ControlOptions,
    chain: &Chain,
    core: &Core,
) -> serde_json::Value {
    let hip = s.joint("hip");
    let knee = s.joint("knee");
    let get = |j: Option<&JointEffort>, f: fn(&JointEffort) -> f64| j.map(f).unwrap_or(0.0);
    let x = &s.initial_state;
    let dof = x.len() / 2;
    let labels = &chain.labels;
    let joints: Vec<serde_json::Value> = labels
        .iter()
        .enumerate()
        .map(|(j, l)| {
            let e = s.joints.iter().find(|e| e.joint == j);
            let g = |f: fn(&JointEffort) -> f64| e.map(f).unwrap_or(0.0);
            json!({
                "name": l,
                "actuated": e.is_some(),
                "effort_n2m2s": g(|e| e.effort_n2m2s),
                "peak_nm": g(|e| e.peak_nm),
                "rms_nm": g(|e| e.rms_nm),
                "positive_work_j": g(|e| e.positive_work_j),
                "negative_work_j": g(|e| e.negative_work_j),
            })
        })
        .collect();
    let joint_ranges: Vec<serde_json::Value> = options
        .ranges(dof)
        .iter()
        .map(|r| json!({"name": labels[r.joint], "lower_rad": r.lower_rad, "upper_rad": r.upper_rad}))
        .collect();
    let actuate = s
        .joints
        .iter()
        .map(|j| labels[j.joint].as_str())
        .collect::<Vec<_>>()
        .join(",");
    json!({
        "status": s.status.name(),
        "period_s": s.period_s,
        "amplitude_rad": s.amplitude_rad,
        "effort_n2m2s": s.effort_n2m2s,
        "peak_hip_nm": get(hip, |j| j.peak_nm),
        "rms_hip_nm": get(hip, |j| j.rms_nm),
        "peak_knee_nm": get(knee, |j| j.peak_nm),
        "hip_positive_work_j": get(hip, |j| j.positive_work_j),
        "knee_positive_work_j": get(knee, |j| j.positive_work_j),
        "initial_state": state_json(x),
        "defect_rad": s.defect_rad,
        "solve_ms": s.solve_ms,
        "iterations": s.iterations,
        "reason": reason(&s.status),
        "rms_knee_nm": get(knee, |j| j.rms_nm),
        "hip_negative_work_j": get(hip, |j| j.negative_work_j),
        "knee_negative_work_j": get(knee, |j| j.negative_work_j),
        "hip_effort_n2m2s": get(hip, |j| j.effort_n2m2s),
        "knee_effort_n2m2s": get(knee, |j| j.effort_n2m2s),
        "qp_iterations": s.qp_iterations,
        "max_collocation_residual": s.max_collocation_residual,
        "nodes": s.nodes,
        "discretisation": s.discretisation,
        "actuate": actuate,
        "knee_flexion_range_rad": [s.knee.lower_rad, s.knee.upper_rad],
        "joints": joints,
        "joint_ranges": joint_ranges,
        "leg_length_m": s.leg_length_m,
        "step_point": options.leg_segments.map(|k| &labels[k]),
        "starts": s.starts,
        "distinct_optima": s.distinct_optima,
        "step_length_m": target.step_length_m,
        "cadence_steps_per_min": target.cadence_steps_per_min,
        "step_definition": target.definition.name(),
        "population": core.label,
        "inertia": core.inertia,
    })
}

impl Core {
    /// The solve on the model with torque inputs at the actuated joints: the compiled
    /// `DrivenLeg` for a chain, the model file re-derived with inputs for a file, its
    /// inputs named by the model's joint labels (as `limb control --model` does).
    fn solve(
        &self,
        chain: &Chain,
        target: &ControlTarget,
        options: &ControlOptions,
        amplitude: bool,
    ) -> Outcome<SwingSolution> {
        match &self.built {
            Built::Chain { chain: c, .. } => {
                let leg = DrivenLeg::from_chain(c).map_err(|e| Failure::Argument(e.to_string()))?;
                solve_swing(&leg, target, options).map_err(|e| control_error(e, amplitude))
            }
            Built::File { file, .. } => {
                let mut spec = file.spec.clone().with_torque_inputs_at(&options.actuated());
                for joint in &mut spec.joints {
                    if let Some(label) = chain.labels.get(joint.segment) {
                        joint.name = label.clone();
                    }
                }
                let leg = RuntimeModel::new(&spec, &file.values).map_err(|e| {
                    Failure::Argument(format!("model `{}` ({}): {e}", file.name, self.origin()))
                })?;
                solve_swing(&leg, target, options).map_err(|e| control_error(e, amplitude))
            }
        }
    }
}

#[pymethods]
impl Core {
    /// The minimum-effort periodic swing.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (step_length, cadence, actuate, knee, step_definition, nodes, amplitude, period, step_point, ranges, starts))]
    fn control<'py>(
        &self,
        py: Python<'py>,
        step_length: Option<f64>,
        cadence: Option<f64>,
        actuate: Vec<String>,
        knee: Option<&str>,
        step_definition: &str,
        nodes: usize,
        amplitude: Option<f64>,
        period: Option<f64>,
        step_point: Option<&str>,
        ranges: Vec<(String, f64, f64)>,
        starts: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (solution, value, labels) = released(py, || {
            let chain = self.chain_of("control")?;
            let options =
                control_options(&chain, &actuate, knee, &ranges, step_point, nodes, starts)?;
            let leg_m = chain.leg_length(options.leg_segments);
            let target = control_target(
                step_length,
                cadence,
                amplitude,
                period,
                step_definition,
                leg_m,
            )?;
            let solution = self.solve(&chain, &target, &options, amplitude.is_some())?;
            let value = control_json(&solution, &target, &options, &chain, self);
            Ok((solution, value, chain.labels))
        })?;
        let d = to_py(py, &value)?.cast_into::<PyDict>()?;
        let s = &solution.samples;
        let n = solution.initial_state.len() / 2;
        d.set_item("t", array1(py, s.iter().map(|x| x.t_s).collect()))?;
        let q = s
            .iter()
            .flat_map(|x| x.state[..n].iter().copied())
            .collect();
        let w = s
            .iter()
            .flat_map(|x| x.state[n..].iter().copied())
            .collect();
        d.set_item("theta", array2(py, s.len(), n, q)?)?;
        d.set_item("omega", array2(py, s.len(), n, w)?)?;
        // One column per joint by the model's name (zero where no torque acts); on a
        // two-segment chain also `hip` and `knee`, the CLI's `hip_nm` and `knee_nm`.
        let torque = PyDict::new(py);
        let column = |j: usize| -> Vec<f64> {
            s.iter()
                .map(|x| x.torques_nm.get(j).copied().unwrap_or(0.0))
                .collect()
        };
        for (j, name) in labels.iter().enumerate() {
            torque.set_item(name, array1(py, column(j)))?;
        }
        if n == 2 {
            for (j, name) in ["hip", "knee"].iter().enumerate() {
                if !labels.iter().any(|l| l == name) {
                    torque.set_item(*name, array1(py, column(j)))?;
                }
            }
        }
        d.set_item("torque", torque)?;
        Ok(d)
    }
}
