//! `Core.fit`: the initial state of the passive swing that makes a target step length
//! (m) and cadence (steps/min), `model_core::gait::fit::fit_gait` with the options of
//! `limb fit`; an unreachable target is a status, not an error. The keys are those of
//! `limb fit --json`.

use crate::convert::to_py;
use crate::errors::{argument, released, Failure, Outcome};
use crate::model::{Built, Core};
use crate::run::{half_period_definition, initial_state, knee_policy, step_definition_of};
use model_core::gait::fit::{
    fit_gait, FitBounds, FitError, FitOptions, FitOutcome, GaitTarget, Interval, UNKNOWNS,
};
use model_core::gait::sensitivity::GaitDefinitions;
use model_core::Dynamics;
use pyo3::prelude::*;
use serde_json::json;

/// The bounds of `bounds`: (name, low, high) with name one of theta1, theta2, omega1,
/// omega2 (rad, rad/s) or knee (rad), over Table 2's defaults.
// `!(lo < hi)` on purpose: NaN bounds are refused too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn fit_bounds(bounds: &[(String, f64, f64)]) -> Outcome<FitBounds> {
    let mut out = FitBounds::default();
    for (name, lower, upper) in bounds {
        if !(lower < upper) || !lower.is_finite() || !upper.is_finite() {
            return Err(argument(
                "bounds",
                format!("{name}: ({lower}, {upper}) is empty, inverted or not finite (low must be below high)"),
            ));
        }
        let interval = Interval {
            lower: *lower,
            upper: *upper,
        };
        match name.as_str() {
            "knee" => out.knee = interval,
            _ => {
                match UNKNOWNS.iter().position(|u| u == name) {
                    Some(i) => out.unknowns[i] = interval,
                    None => return Err(argument(
                        "bounds",
                        format!(
                            "unknown name `{name}`; allowed: theta1, theta2, omega1, omega2, knee"
                        ),
                    )),
                }
            }
        }
    }
    Ok(out)
}

/// Which unknowns are free: all when None.
fn free_unknowns(free: Option<Vec<String>>) -> Outcome<[bool; 4]> {
    let Some(names) = free else {
        return Ok([true; 4]);
    };
    let mut out = [false; 4];
    for n in &names {
        let i = UNKNOWNS.iter().position(|u| u == n).ok_or_else(|| {
            argument(
                "free",
                format!("unknown name `{n}`; allowed: theta1, theta2, omega1, omega2"),
            )
        })?;
        if out[i] {
            return Err(argument("free", format!("`{n}` is named twice")));
        }
        out[i] = true;
    }
    Ok(out)
}

/// The Python argument a library field names.
fn argument_of(field: &str) -> &str {
    match field {
        "step length (m)" => "step_length",
        "cadence (steps/min)" => "cadence",
        "swings" => "swings",
        "starts" => "starts",
        "tol" => "tol",
        "free" => "free",
        f if f.starts_with("bound ") => "bounds",
        "theta1 (fixed)" | "theta2 (fixed)" => "theta",
        "omega1 (fixed)" | "omega2 (fixed)" => "omega",
        other => other,
    }
}

fn fit_of<D: Dynamics + Sync>(
    leg: &D,
    target: &GaitTarget,
    start: &[f64; 4],
    bounds: &FitBounds,
    options: &FitOptions,
) -> Outcome<FitOutcome> {
    fit_gait(leg, target, start, bounds, options).map_err(|e| match &e {
        FitError::InvalidInput { field, .. } => argument(argument_of(field), &e),
        other => Failure::Work(other.to_string()),
    })
}

/// The keys of `limb fit --json`.
fn fit_json(o: &FitOutcome, target: &GaitTarget, core: &Core, swings: usize) -> serde_json::Value {
    let x = o.initial_state;
    let a = &o.achieved;
    json!({
        "status": o.status,
        "initial_state": {
            "theta1_rad": x[0], "theta2_rad": x[1], "omega1_rad_s": x[2], "omega2_rad_s": x[3],
        },
        "achieved": {
            "step_length_m": a.step_length_m,
            "cadence_steps_per_min": a.cadence_steps_per_min,
            "half_period_s": a.half_period_s,
            "speed_m_s": a.speed_m_s,
        },
        "residuals": {"step_length": o.residual_step_length, "cadence": o.residual_cadence},
        "iterations": o.iterations,
        "solve_ms": o.solve_ms,
        "target": target,
        "trajectory_integrations": o.integrations,
        "total_iterations": o.total_iterations,
        "starts": o.starts,
        "starts_reached": o.starts_reached,
        "termination": format!("{:?}", o.termination),
        "blocking": o.blocking,
        "hyperextension_fraction": o.hyperextension_fraction,
        "warnings": o.warnings,
        "population": core.label,
        "inertia": core.inertia,
        "swings": swings,
        "report": a,
    })
}

#[pymethods]
impl Core {
    /// Fits the initial state to a step length (m) and cadence (steps/min).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (step_length, cadence, theta, omega, bounds, free, tol, swings, starts, knee, step_definition, half_period))]
    fn fit<'py>(
        &self,
        py: Python<'py>,
        step_length: f64,
        cadence: f64,
        theta: Option<Vec<f64>>,
        omega: Option<Vec<f64>>,
        bounds: Vec<(String, f64, f64)>,
        free: Option<Vec<String>>,
        tol: f64,
        swings: usize,
        starts: usize,
        knee: Option<&str>,
        step_definition: &str,
        half_period: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let value = released(py, || {
            self.require_two("fit")?;
            let target = GaitTarget {
                step_length_m: step_length,
                cadence_steps_per_min: cadence,
            };
            let x = initial_state(2, theta, omega, ["15deg", "10deg"], ["0rad/s", "0rad/s"])?;
            let start = [x[0], x[1], x[2], x[3]];
            let bounds = fit_bounds(&bounds)?;
            let options = FitOptions {
                swings,
                definitions: GaitDefinitions {
                    half_period: half_period_definition(half_period)?,
                    step: step_definition_of(step_definition)?,
                },
                free: free_unknowns(free)?,
                tolerance: tol,
                starts,
                knee: knee_policy(knee)?,
                ..FitOptions::default()
            };
            let outcome = match &self.built {
                Built::File { runtime, .. } => {
                    fit_of(runtime.as_ref(), &target, &start, &bounds, &options)?
                }
                Built::Chain { leg, .. } => {
                    fit_of(leg.as_ref(), &target, &start, &bounds, &options)?
                }
            };
            Ok(fit_json(&outcome, &target, self, swings))
        })?;
        to_py(py, &value)
    }
}
