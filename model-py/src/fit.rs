//! `Core.fit`: the initial state of the passive swing that makes a target gait on any
//! chain of 1 to 6 segments, `model_core::gait::fit::fit_chain` with the options of
//! `limb fit` (docs/fit-chains.md): the target a step length (m) through the step point
//! and a cadence (steps/min), or the amplitude (rad) and period (s) of theta1; the
//! bounds Table 2's over the 2N unknowns, the model's joint ranges, `ranges` and
//! `bounds`. An unreachable target is a status, not an error. The keys are those of
//! `limb fit --json` (without its `meta`), plus `report`, the fitted gait's numbers.
//!
//! On the paper's two-segment leg this is the fit of `fit_gait` (which is `fit_chain`
//! on two segments), with the same defaults.

use crate::chain::{amplitude_period, AmplitudePeriod, Chain};
use crate::convert::to_py;
use crate::errors::{argument, released, Failure, Outcome};
use crate::model::{Built, Core};
use crate::run::{half_period_definition, initial_state, knee_policy, step_definition_of};
use model_core::gait::fit::{
    fit_chain, unknown_names, ChainFitBounds, ChainFitOptions, FitError, FitOutcome, GaitTarget,
    Interval, JointRow, JointSense,
};
use model_core::gait::sensitivity::GaitDefinitions;
use model_core::gait::StepDefinition;
use model_core::simulate::KneePolicy;
use model_core::Dynamics;
use pyo3::prelude::*;
use serde_json::json;

/// An interval (low, high) of `arg`, low below high and both finite.
// `!(lo < hi)` on purpose: NaN bounds are refused too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn interval(arg: &str, name: &str, lower: f64, upper: f64) -> Outcome<Interval> {
    if !(lower < upper) || !lower.is_finite() || !upper.is_finite() {
        return Err(argument(
            arg,
            format!("{name}: ({lower}, {upper}) is empty, inverted or not finite (low must be below high)"),
        ));
    }
    Ok(Interval { lower, upper })
}

/// The bounds of a fit on `chain`, as `limb fit` makes them: Table 2's defaults, the
/// model's declared joint ranges (joints after the first), each of `ranges` (joint,
/// low, high of theta_j - theta_(j-1), rad), then each of `bounds` (name, low, high:
/// theta1..thetaN rad, omega1..omegaN rad/s, or knee, the flexion of the joint named
/// knee, rad).
fn fit_bounds(
    chain: &Chain,
    ranges: &[(String, f64, f64)],
    bounds: &[(String, f64, f64)],
) -> Outcome<ChainFitBounds> {
    let dof = chain.dof();
    let mut out = ChainFitBounds::table2(dof, chain.knee());
    let relative = |joint: usize, range: Interval| JointRow {
        name: chain.labels[joint].clone(),
        joint,
        sense: JointSense::Relative,
        range,
    };
    for (joint, range) in chain.ranges.iter().enumerate() {
        if let (Some((lower, upper)), true) = (range, joint > 0) {
            out.set_row(relative(
                joint,
                Interval {
                    lower: *lower,
                    upper: *upper,
                },
            ));
        }
    }
    for (name, lower, upper) in ranges {
        let joint = chain.range(name, *lower, *upper)?;
        if joint == 0 {
            return Err(argument(
                "ranges",
                format!("{name}: the first joint's angle is theta1 itself; bound it with bounds={{\"theta1\": (low, high)}}"),
            ));
        }
        out.set_row(relative(
            joint,
            Interval {
                lower: *lower,
                upper: *upper,
            },
        ));
    }
    let names = unknown_names(dof);
    for (name, lower, upper) in bounds {
        let range = interval("bounds", name, *lower, *upper)?;
        if name == "knee" {
            match chain.knee() {
                Some(joint) => out.set_row(JointRow {
                    name: "knee".to_string(),
                    joint,
                    sense: JointSense::Flexion,
                    range,
                }),
                None => {
                    return Err(argument(
                        "bounds",
                        format!(
                            "knee: this model has no joint named `knee` (its joints are {}); bound a joint's relative angle with ranges={{JOINT: (low, high)}}; allowed names: {}",
                            chain.names_text(),
                            names.join(", ")
                        ),
                    ))
                }
            }
            continue;
        }
        match names.iter().position(|u| u == name) {
            Some(i) => out.unknowns[i] = range,
            None => {
                return Err(argument(
                    "bounds",
                    format!("unknown name `{name}`; allowed: {}, knee", names.join(", ")),
                ))
            }
        }
    }
    Ok(out)
}

/// Which unknowns are free, of theta1..thetaN, omega1..omegaN: all when None.
fn free_unknowns(free: Option<Vec<String>>, dof: usize) -> Outcome<Vec<bool>> {
    let Some(names) = free else {
        return Ok(vec![true; 2 * dof]);
    };
    let unknowns = unknown_names(dof);
    let mut out = vec![false; 2 * dof];
    for n in &names {
        let i = unknowns.iter().position(|u| u == n).ok_or_else(|| {
            argument(
                "free",
                format!("unknown name `{n}`; allowed: {}", unknowns.join(", ")),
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
        "step point" => "step_point",
        "knee policy" => "knee",
        f if f.starts_with("bound ") => "bounds",
        f if f.ends_with(" (fixed)") && f.starts_with("omega") => "omega",
        f if f.ends_with(" (fixed)") => "theta",
        other => other,
    }
}

fn fit_of<D: Dynamics + Sync>(
    model: &D,
    target: &GaitTarget,
    start: &[f64],
    bounds: &ChainFitBounds,
    options: &ChainFitOptions,
) -> Outcome<FitOutcome<Vec<f64>>> {
    fit_chain(model, target, start, bounds, options).map_err(|e| match &e {
        FitError::InvalidInput { field, .. } => argument(argument_of(field), &e),
        other => Failure::Work(other.to_string()),
    })
}

/// A chain's state as `fit` and `control` write it: `theta1_rad`, `theta2_rad`,
/// `omega1_rad_s`, `omega2_rad_s`, then `theta3_rad`, `omega3_rad_s`, .. of a longer
/// chain (rad, rad/s), the keys of the CLI's JSON.
pub fn state_json(x: &[f64]) -> serde_json::Value {
    let dof = x.len() / 2;
    let mut m = serde_json::Map::new();
    m.insert("theta1_rad".into(), json!(x[0]));
    if dof > 1 {
        m.insert("theta2_rad".into(), json!(x[1]));
    }
    m.insert("omega1_rad_s".into(), json!(x[dof]));
    if dof > 1 {
        m.insert("omega2_rad_s".into(), json!(x[dof + 1]));
    }
    for i in 2..dof {
        m.insert(format!("theta{}_rad", i + 1), json!(x[i]));
        m.insert(format!("omega{}_rad_s", i + 1), json!(x[dof + i]));
    }
    serde_json::Value::Object(m)
}

/// What a fit was asked for: the target, the amplitude and period it came from (if
/// so), the step point's segment (`None`: the distal end) and L_leg (m).
struct Asked {
    target: GaitTarget,
    amplitude: Option<AmplitudePeriod>,
    leg_segments: Option<usize>,
    leg_m: f64,
}

/// The target of `step_length` (m) and `cadence` (steps/min), or of `amplitude` (rad)
/// and `period` (s) through the paper's step L_leg sin(2A), with the step point.
fn fit_target(
    chain: &Chain,
    step_length: Option<f64>,
    cadence: Option<f64>,
    amplitude: Option<f64>,
    period: Option<f64>,
    step_point: Option<&str>,
    step: StepDefinition,
) -> Outcome<Asked> {
    let leg_segments = chain.step_point_segment(step_point)?;
    let leg_m = chain.leg_length(leg_segments);
    let amplitude = amplitude_period(amplitude, period, step_length.is_some(), cadence.is_some())?;
    let target = match (&amplitude, step_length, cadence) {
        (Some(ap), _, _) => {
            if ap.amplitude_rad >= std::f64::consts::FRAC_PI_4 {
                return Err(argument(
                    "amplitude",
                    format!(
                        "{} rad: fit reaches the amplitude through the paper's step L_leg sin(2A), which turns back at pi/4 rad (45 deg); allowed: above 0 and below pi/4 rad",
                        ap.amplitude_rad
                    ),
                ));
            }
            if step != StepDefinition::Paper {
                return Err(argument(
                    "step_definition",
                    "cannot be other than \"paper\" with amplitude and period: the amplitude is fitted through the paper's step L_leg sin(2A)",
                ));
            }
            ap.gait_target(leg_m)
        }
        (None, Some(s), Some(c)) => GaitTarget {
            step_length_m: s,
            cadence_steps_per_min: c,
        },
        (None, s, _) => {
            return Err(argument(
                if s.is_none() { "step_length" } else { "cadence" },
                "fit needs a target: step_length (m) and cadence (steps/min), or amplitude (rad) and period (s)",
            ))
        }
    };
    Ok(Asked {
        target,
        amplitude,
        leg_segments,
        leg_m,
    })
}

/// The keys of `limb fit --json` (its `meta` aside), and `report`.
fn fit_json(
    o: &FitOutcome<Vec<f64>>,
    asked: &Asked,
    bounds: &ChainFitBounds,
    chain: &Chain,
    core: &Core,
    swings: usize,
) -> serde_json::Value {
    let x = &o.initial_state;
    let a = &o.achieved;
    let dof = chain.dof();
    let mut value = json!({
        "status": o.status,
        "initial_state": state_json(x),
        "achieved": {
            "step_length_m": a.step_length_m,
            "cadence_steps_per_min": a.cadence_steps_per_min,
            "half_period_s": a.half_period_s,
            "speed_m_s": a.speed_m_s,
            "theta1_max_rad": a.theta1_max_rad,
            "period_s": 2.0 * a.half_period_s,
        },
        "residuals": {"step_length": o.residual_step_length, "cadence": o.residual_cadence},
        "iterations": o.iterations,
        "solve_ms": o.solve_ms,
        "target": asked.target,
        "trajectory_integrations": o.integrations,
        "total_iterations": o.total_iterations,
        "starts": o.starts,
        "starts_reached": o.starts_reached,
        // The JSON contract keeps the variant's Debug name (e.g. `Converged`).
        "termination": format!("{:?}", o.termination),
        "blocking": o.blocking,
        "hyperextension_fraction": o.hyperextension_fraction,
        "warnings": o.warnings,
        "population": core.label,
        "inertia": core.inertia,
        "swings": swings,
        "segments": (0..dof).map(|i| json!({
            "name": chain.segments[i],
            "joint": chain.labels[i],
            "theta_rad": x[i],
            "omega_rad_s": x[dof + i],
        })).collect::<Vec<_>>(),
        "leg_length_m": asked.leg_m,
        "step_point": asked.leg_segments.map(|k| &chain.labels[k]),
        "joint_rows": bounds.rows.iter().map(|r| json!({
            "name": r.name,
            "joint": chain.labels[r.joint],
            "sense": r.sense,
            "lower_rad": r.range.lower,
            "upper_rad": r.range.upper,
        })).collect::<Vec<_>>(),
        "report": a,
    });
    if let (Some(ap), Some(m)) = (asked.amplitude, value.as_object_mut()) {
        m.insert(
            "target_amplitude".into(),
            json!({"amplitude_rad": ap.amplitude_rad, "period_s": ap.period_s}),
        );
    }
    value
}

#[pymethods]
impl Core {
    /// Fits the initial state to a step length (m) and cadence (steps/min), or to an
    /// amplitude (rad) and period (s), on a chain of 1 to 6 segments.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (step_length, cadence, theta, omega, bounds, free, tol, swings, starts, knee, step_definition, half_period, amplitude, period, step_point, ranges))]
    fn fit<'py>(
        &self,
        py: Python<'py>,
        step_length: Option<f64>,
        cadence: Option<f64>,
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
        amplitude: Option<f64>,
        period: Option<f64>,
        step_point: Option<&str>,
        ranges: Vec<(String, f64, f64)>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let value = released(py, || {
            let chain = self.chain_of("fit")?;
            let dof = chain.dof();
            let definitions = GaitDefinitions {
                half_period: half_period_definition(half_period)?,
                step: step_definition_of(step_definition)?,
            };
            let asked = fit_target(
                &chain,
                step_length,
                cadence,
                amplitude,
                period,
                step_point,
                definitions.step,
            )?;
            let bounds = fit_bounds(&chain, &ranges, &bounds)?;
            let free = free_unknowns(free, dof)?;
            let knee = knee_policy(knee)?;
            if dof != 2 && knee != KneePolicy::Ignore {
                return Err(argument(
                    "knee",
                    format!(
                        "\"{}\": a knee stop or lock in fit needs a chain of two segments; this model has {dof}, so its fit runs with the joints free (knee=None or \"ignore\")",
                        knee.as_str()
                    ),
                ));
            }
            let start = initial_state(dof, theta, omega, ["15deg", "10deg"], ["0rad/s", "0rad/s"])?;
            let options = ChainFitOptions {
                swings,
                definitions,
                leg_segments: asked.leg_segments,
                free,
                tolerance: tol,
                starts,
                knee,
                ..ChainFitOptions::for_chain(dof)
            };
            let outcome = match &self.built {
                Built::File { runtime, .. } => {
                    fit_of(runtime.as_ref(), &asked.target, &start, &bounds, &options)?
                }
                Built::Chain { leg, .. } => {
                    fit_of(leg.as_ref(), &asked.target, &start, &bounds, &options)?
                }
            };
            Ok(fit_json(&outcome, &asked, &bounds, &chain, self, swings))
        })?;
        to_py(py, &value)
    }
}
