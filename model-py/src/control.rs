//! `Core.control`: the minimum-effort periodic swing for a target step length (m) and
//! cadence (steps/min), `model_core::control::solve_swing` with the options of `limb
//! control` (Hermite-Simpson collocation, SQP of Clarabel QPs). An infeasible or failed
//! solve is a status, not an error. The keys are those of `limb control --json`, with
//! the stride's samples as NumPy arrays.
//!
//! Two segments, hip and knee, as the library's control is today; an N-segment call
//! would take `actuate` as any subset of the joints and give `torque` one column per
//! joint, with `initial_state` as N angles and N rates.

use crate::convert::{array1, array2, to_py};
use crate::errors::{argument, released, Failure, Outcome};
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

/// The starts of a solve, as `limb control`'s `--starts` defaults to.
const CLI_STARTS: usize = 2;

/// `["hip"]` or `["hip", "knee"]` (in any order).
fn actuation(names: &[String]) -> Outcome<Actuation> {
    let mut sorted: Vec<&str> = names.iter().map(|s| s.trim()).collect();
    sorted.sort_unstable();
    match sorted.as_slice() {
        ["hip"] => Ok(Actuation::Hip),
        ["hip", "knee"] => Ok(Actuation::HipKnee),
        _ => Err(argument(
            "actuate",
            format!("{names:?}: allowed values are [\"hip\"] and [\"hip\", \"knee\"]"),
        )),
    }
}

/// A library error as the Python one, naming the argument it is about.
fn control_error(e: ControlError) -> Failure {
    match &e {
        ControlError::Modes(_) => Failure::Work(e.to_string()),
        ControlError::Cadence { .. } => argument("cadence", &e),
        ControlError::StepLength { .. } | ControlError::StepTooLong { .. } => {
            argument("step_length", &e)
        }
        ControlError::Nodes { .. } => argument("nodes", &e),
        ControlError::KneeRange { .. } => argument("knee", &e),
        ControlError::NotActuated { .. } => argument("actuate", &e),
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

/// The scalar keys of `limb control --json` (the samples go as arrays).
fn control_json(s: &SwingSolution, target: &ControlTarget, core: &Core) -> serde_json::Value {
    let hip = s.joint("hip");
    let knee = s.joint("knee");
    let get = |j: Option<&JointEffort>, f: fn(&JointEffort) -> f64| j.map(f).unwrap_or(0.0);
    let x = &s.initial_state;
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
        "initial_state": {
            "theta1_rad": x[0], "theta2_rad": x[1], "omega1_rad_s": x[2], "omega2_rad_s": x[3],
        },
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
        "actuate": s.actuation.name(),
        "knee_flexion_range_rad": [s.knee.lower_rad, s.knee.upper_rad],
        "step_length_m": target.step_length_m,
        "cadence_steps_per_min": target.cadence_steps_per_min,
        "step_definition": target.definition.name(),
        "population": core.label,
        "inertia": core.inertia,
    })
}

impl Core {
    /// The solve on the model with torque inputs at the actuated joints: the compiled
    /// `DrivenLeg` for a chain, the model file re-derived with inputs for a file (as
    /// `limb control --model` does).
    fn solve(&self, target: &ControlTarget, options: &ControlOptions) -> Outcome<SwingSolution> {
        match &self.built {
            Built::Chain { chain, .. } => {
                let leg =
                    DrivenLeg::from_chain(chain).map_err(|e| Failure::Argument(e.to_string()))?;
                solve_swing(&leg, target, options).map_err(control_error)
            }
            Built::File { file, .. } => {
                let spec = file
                    .spec
                    .clone()
                    .with_torque_inputs_at(options.actuation.joints());
                let leg = RuntimeModel::new(&spec, &file.values).map_err(|e| {
                    Failure::Argument(format!("model `{}` ({}): {e}", file.name, self.origin()))
                })?;
                solve_swing(&leg, target, options).map_err(control_error)
            }
        }
    }
}

#[pymethods]
impl Core {
    /// The minimum-effort periodic swing.
    #[pyo3(signature = (step_length, cadence, actuate, knee, step_definition, nodes))]
    fn control<'py>(
        &self,
        py: Python<'py>,
        step_length: f64,
        cadence: f64,
        actuate: Vec<String>,
        knee: &str,
        step_definition: &str,
        nodes: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (solution, value) = released(py, || {
            self.require_two("control")?;
            let target = ControlTarget {
                step_length_m: step_length,
                cadence_steps_per_min: cadence,
                definition: match step_definition {
                    "paper" => AmplitudeDefinition::Paper,
                    "chord" => AmplitudeDefinition::Chord,
                    other => {
                        return Err(argument(
                            "step_definition",
                            format!("unknown definition `{other}`; allowed: paper, chord"),
                        ))
                    }
                },
            };
            let options =
                ControlOptions {
                    actuation: actuation(&actuate)?,
                    knee: match knee {
                        "free" => KneeRange::FREE,
                        "no-hyperextension" => KneeRange::NO_HYPEREXTENSION,
                        other => return Err(argument(
                            "knee",
                            format!(
                                "unknown knee range `{other}`; allowed: free, no-hyperextension"
                            ),
                        )),
                    },
                    nodes,
                    // The CLI's default (`limb control --starts 2`): a knee-flexed start
                    // beside the modal one, the lowest optimum kept, so both solve the same.
                    starts: CLI_STARTS,
                    ..ControlOptions::default()
                };
            let solution = self.solve(&target, &options)?;
            let value = control_json(&solution, &target, self);
            Ok((solution, value))
        })?;
        let d = to_py(py, &value)?.cast_into::<PyDict>()?;
        let s = &solution.samples;
        let n = s.first().map_or(0, |x| x.state.len() / 2);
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
        let torque = PyDict::new(py);
        for (j, name) in ["hip", "knee"].iter().enumerate() {
            let column = s
                .iter()
                .map(|x| x.torques_nm.get(j).copied().unwrap_or(0.0))
                .collect();
            torque.set_item(*name, array1(py, column))?;
        }
        d.set_item("torque", torque)?;
        Ok(d)
    }
}
