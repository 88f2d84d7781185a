//! `Core.simulate`, `Core.gait` and `Core.modes`: a run of the model from an initial
//! state (the options of `limb simulate` and `limb gait`, in SI floats), its gait numbers,
//! and its exact normal modes (the generalised eigenproblem K v = omega^2 M v of the
//! paper's Eq. 33-34). The GIL is released while they compute.

use crate::convert::{array1, array2, to_py};
use crate::errors::{argument, released, Failure, Outcome};
use crate::model::{Built, Core, RunNames};
use model_core::analysis::modes::normal_modes;
use model_core::data::units;
use model_core::gait::{GaitOptions, GaitReport, HalfPeriodDefinition, StepDefinition};
use model_core::integrate::Method;
use model_core::simulate::{
    csv_header_with_joints, simulate_driven_with, simulate_with, KneePolicy, SampleRow, SampleSink,
    Simulation, SimulationOptions, SinkError,
};
use model_core::{Driven, Dynamics, ZeroInputs};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::json;
use std::time::Instant;

/// The integration method of `method` ("rk4", "dopri5", "dop853", "gauss", "gauss3")
/// with its tolerances or step (s); the CLI's rules and default step (1 ms).
pub fn method(name: &str, rtol: f64, atol: f64, step: Option<f64>) -> Outcome<Method> {
    let tolerance = |arg: &str, v: f64| -> Outcome<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(argument(
                arg,
                format!("must be a positive finite number, got {v}"),
            ))
        }
    };
    let adaptive = matches!(name, "dopri5" | "dop853");
    if adaptive && step.is_some() {
        return Err(argument(
            "step",
            format!("applies to the fixed-step methods (rk4, gauss, gauss3); {name} controls its step by rtol and atol"),
        ));
    }
    let step = match step {
        Some(h) if h > 0.0 && h.is_finite() => h,
        Some(h) => {
            return Err(argument(
                "step",
                format!("must be positive and finite (s), got {h}"),
            ))
        }
        None => 1e-3,
    };
    Ok(match name {
        "rk4" => Method::Rk4 { step },
        "gauss" => Method::Gauss2 { step },
        "gauss3" => Method::Gauss3 { step },
        "dopri5" => Method::Dopri5 {
            rtol: tolerance("rtol", rtol)?,
            atol: tolerance("atol", atol)?,
        },
        "dop853" => Method::Dop853 {
            rtol: tolerance("rtol", rtol)?,
            atol: tolerance("atol", atol)?,
        },
        other => {
            return Err(argument(
                "method",
                format!("unknown method `{other}`; allowed: rk4, dopri5, dop853, gauss, gauss3"),
            ))
        }
    })
}

/// The knee policy of `knee`: None or "ignore", "stop", "lock".
pub fn knee_policy(knee: Option<&str>) -> Outcome<KneePolicy> {
    Ok(match knee.unwrap_or("ignore") {
        "ignore" => KneePolicy::Ignore,
        "stop" => KneePolicy::Stop,
        "lock" => KneePolicy::Lock,
        other => {
            return Err(argument(
                "knee",
                format!(
                    "unknown knee policy `{other}`; allowed: None (= ignore), ignore, stop, lock"
                ),
            ))
        }
    })
}

/// The initial state (theta_1..N rad, omega_1..N rad/s) of an N-segment model from
/// `theta` and `omega`, each N values; absent, the CLI's defaults (`default_theta` and
/// `default_omega`, with units, parsed as the CLI parses them).
pub fn initial_state(
    n: usize,
    theta: Option<Vec<f64>>,
    omega: Option<Vec<f64>>,
    default_theta: [&str; 2],
    default_omega: [&str; 2],
) -> Outcome<Vec<f64>> {
    let defaults = |pair: [&str; 2], parse: fn(&str) -> Result<f64, units::UnitError>| {
        let a = pair.map(|s| parse(s).map_err(|e| Failure::Work(e.to_string())));
        let [first, second] = a;
        let (first, second) = (first?, second?);
        Ok::<_, Failure>(if n == 2 {
            vec![first, second]
        } else {
            vec![first; n]
        })
    };
    let check = |arg: &str, v: Vec<f64>| -> Outcome<Vec<f64>> {
        if v.len() != n {
            return Err(argument(
                arg,
                format!(
                    "{} value{} given, the model has {n} segment{}: give one per segment, proximal first",
                    v.len(),
                    if v.len() == 1 { "" } else { "s" },
                    if n == 1 { "" } else { "s" }
                ),
            ));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(argument(
                arg,
                format!("value {} is {}, not a finite number", i + 1, v[i]),
            ));
        }
        Ok(v)
    };
    let angles = match theta {
        Some(v) => check("theta", v)?,
        None => defaults(default_theta, units::parse_angle)?,
    };
    let rates = match omega {
        Some(v) => check("omega", v)?,
        None => defaults(default_omega, units::parse_angular_velocity)?,
    };
    Ok(angles.into_iter().chain(rates).collect())
}

/// A positive finite duration or interval (s).
pub fn positive(arg: &str, v: f64) -> Outcome<f64> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(argument(
            arg,
            format!("must be positive and finite (s), got {v}"),
        ))
    }
}

/// A run's options, initial state and duration from the arguments of `simulate` and
/// `gait` (the CLI's defaults: 9 deg and 0.1 rad/s for every segment).
fn run_setup(
    n: usize,
    theta: Option<Vec<f64>>,
    omega: Option<Vec<f64>>,
    t_end: f64,
    (name, rtol, atol, step): (&str, f64, f64, Option<f64>),
    knee: Option<&str>,
) -> Outcome<(SimulationOptions, Vec<f64>, f64)> {
    let options = SimulationOptions::default()
        .with_method(method(name, rtol, atol, step)?)
        .with_knee(knee_policy(knee)?);
    let x0 = initial_state(n, theta, omega, ["9deg", "9deg"], ["0.1rad/s", "0.1rad/s"])?;
    Ok((options, x0, positive("t_end", t_end)?))
}

/// Samples kept row-major, ready to become (n, N) arrays without another pass.
#[derive(Default)]
struct Rows {
    t: Vec<f64>,
    theta: Vec<f64>,
    omega: Vec<f64>,
    energy: Vec<f64>,
    torque: Vec<f64>,
    work: Vec<f64>,
}

impl SampleSink for Rows {
    fn sample(&mut self, row: &SampleRow<'_>) -> Result<(), SinkError> {
        self.t.push(row.t);
        self.theta.extend_from_slice(row.q);
        self.omega.extend_from_slice(row.w);
        self.energy.push(row.energy);
        self.torque.extend_from_slice(row.torque);
        self.work.extend_from_slice(row.work);
        Ok(())
    }
}

/// Runs `model`: passive without joint elements, else with its elements and every
/// torque input at zero (as `limb simulate --model FILE` without `--torque`).
fn run_model<M: Driven + ?Sized>(
    model: &M,
    has_elements: bool,
    x0: &[f64],
    t_end: f64,
    options: &SimulationOptions,
    sink: Option<&mut dyn SampleSink>,
) -> Outcome<Simulation> {
    let run = if has_elements {
        simulate_driven_with(model, &ZeroInputs, x0, t_end, options, sink, None)
    } else {
        simulate_with(model, x0, t_end, options, sink, None)
    };
    run.map_err(|e| {
        if e.is_input_error() {
            Failure::Argument(format!("the simulation cannot start: {e}"))
        } else {
            Failure::Work(format!("the simulation failed: {e}"))
        }
    })
}

impl Core {
    /// The joints a driven run reports (as `simulate_driven` names them); empty for a
    /// passive run.
    /// The model with its [`RunNames`] filled in.
    pub fn with_run_names(mut self) -> Core {
        let joints = self.run_joints();
        let header = csv_header_with_joints(self.dof(), &joints);
        let columns = header.trim_end().split(',').map(str::to_string).collect();
        self.run_names = RunNames { joints, columns };
        self
    }

    fn run_joints(&self) -> Vec<String> {
        match &self.built {
            Built::File { file, runtime } if !file.spec.joints.is_empty() => (0..runtime.dof())
                .map(|j| {
                    runtime
                        .joint_name(j)
                        .map_or(format!("joint{}", j + 1), str::to_string)
                })
                .collect(),
            _ => Vec::new(),
        }
    }

    /// One run of the model.
    pub fn run(
        &self,
        x0: &[f64],
        t_end: f64,
        options: &SimulationOptions,
        sink: Option<&mut dyn SampleSink>,
    ) -> Outcome<Simulation> {
        match &self.built {
            Built::File { file, runtime } => run_model(
                runtime.as_ref(),
                !file.spec.joints.is_empty(),
                x0,
                t_end,
                options,
                sink,
            ),
            Built::Chain { leg, .. } => simulate_with(leg.as_ref(), x0, t_end, options, sink, None)
                .map_err(|e| {
                    if e.is_input_error() {
                        Failure::Argument(format!("the simulation cannot start: {e}"))
                    } else {
                        Failure::Work(format!("the simulation failed: {e}"))
                    }
                }),
        }
    }
}

/// A float as the CLI's JSON has it: None when not finite.
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn finite_all(v: &[f64]) -> Vec<Option<f64>> {
    v.iter().copied().map(finite).collect()
}

/// The summary of a run (the CLI's words and units), built as a dict directly: the
/// same keys and values as the CLI's JSON summary through `to_py`, without the JSON tree.
fn summary<'py>(py: Python<'py>, run: &Simulation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "method"), run.method.name())?;
    d.set_item(intern!(py, "knee"), run.knee.as_str())?;
    d.set_item(
        intern!(py, "t_end_requested_s"),
        finite(run.t_end_requested_s),
    )?;
    d.set_item(intern!(py, "t_end_s"), finite(run.t_end_s))?;
    d.set_item(intern!(py, "end"), to_py(py, &run.end)?)?;
    d.set_item(intern!(py, "initial_state"), finite_all(&run.initial_state))?;
    d.set_item(intern!(py, "final_state"), finite_all(&run.final_state))?;
    d.set_item(
        intern!(py, "max_energy_drift"),
        finite(run.energy.max_drift),
    )?;
    d.set_item(
        intern!(py, "hyperextension_fraction"),
        finite(run.hyperextension_fraction),
    )?;
    d.set_item(intern!(py, "accepted_steps"), run.stats.accepted_steps)?;
    d.set_item(intern!(py, "rhs_evaluations"), run.stats.rhs_evaluations)?;
    d.set_item(
        intern!(py, "joint_work_j"),
        run.joints.as_ref().map(|j| finite_all(&j.work_j)),
    )?;
    Ok(d)
}

#[pymethods]
impl Core {
    /// Integrates the model; returns a dict of arrays (`t` (n,), `theta` (n, N),
    /// `omega` (n, N), `energy` (n,), with joint elements `torque` and `work` (n, J)
    /// and `joints`) and the run's summary. `sample` None keeps no samples.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (theta, omega, t_end, sample, method, rtol, atol, step, knee))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        theta: Option<Vec<f64>>,
        omega: Option<Vec<f64>>,
        t_end: f64,
        sample: Option<f64>,
        method: &str,
        rtol: f64,
        atol: f64,
        step: Option<f64>,
        knee: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.dof();
        let (run, rows, wall_s) = released(py, || {
            let (mut options, x0, t_end) =
                run_setup(n, theta, omega, t_end, (method, rtol, atol, step), knee)?;
            let mut rows = Rows::default();
            let started = Instant::now();
            let run = match sample {
                Some(dt) => {
                    options = options.sample_every(positive("sample", dt)?);
                    self.run(&x0, t_end, &options, Some(&mut rows))?
                }
                None => self.run(&x0, t_end, &options, None)?,
            };
            Ok((run, rows, started.elapsed().as_secs_f64()))
        })?;
        let d = PyDict::new(py);
        let rows_n = rows.t.len();
        let joints = &self.run_names.joints;
        d.set_item(intern!(py, "theta"), array2(py, rows_n, n, rows.theta)?)?;
        d.set_item(intern!(py, "omega"), array2(py, rows_n, n, rows.omega)?)?;
        d.set_item(intern!(py, "t"), array1(py, rows.t))?;
        d.set_item(intern!(py, "energy"), array1(py, rows.energy))?;
        if !joints.is_empty() {
            d.set_item(
                intern!(py, "torque"),
                array2(py, rows_n, joints.len(), rows.torque)?,
            )?;
            d.set_item(
                intern!(py, "work"),
                array2(py, rows_n, joints.len(), rows.work)?,
            )?;
        }
        d.set_item(intern!(py, "columns"), &self.run_names.columns)?;
        d.set_item(intern!(py, "joints"), joints)?;
        let (theta_end, omega_end) = run.final_state.split_at(n.min(run.final_state.len()));
        d.set_item(intern!(py, "final_theta"), array1(py, theta_end.to_vec()))?;
        d.set_item(intern!(py, "final_omega"), array1(py, omega_end.to_vec()))?;
        let summary = summary(py, &run)?;
        // The wall time of the run itself in Rust (s), samples included: what the
        // boundary's overhead is measured against (model-py/bench/speed.py).
        summary.set_item(intern!(py, "rust_wall_s"), wall_s)?;
        d.set_item(intern!(py, "summary"), summary)?;
        Ok(d)
    }

    /// The gait numbers of a run (the keys of `limb gait --json`).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (theta, omega, t_end, method, rtol, atol, step, knee, step_definition, half_period, swings))]
    fn gait<'py>(
        &self,
        py: Python<'py>,
        theta: Option<Vec<f64>>,
        omega: Option<Vec<f64>>,
        t_end: f64,
        method: &str,
        rtol: f64,
        atol: f64,
        step: Option<f64>,
        knee: Option<&str>,
        step_definition: &str,
        half_period: &str,
        swings: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof();
        let value = released(py, || {
            let gait_options = gait_options(step_definition, half_period, swings)?;
            let (options, x0, t_end) =
                run_setup(n, theta, omega, t_end, (method, rtol, atol, step), knee)?;
            let run = self.run(&x0, t_end, &options, None)?;
            let report = run
                .gait_numbers(&gait_options)
                .map_err(|e| Failure::Work(format!("no gait numbers from this run: {e}")))?;
            Ok(gait_json(&run, &report))
        })?;
        to_py(py, &value)
    }

    /// The exact normal modes, slow first: (omega rad/s (N,), period s (N,), shape (N,
    /// N), row k the shape of mode k scaled so that its reference segment is 1).
    #[allow(clippy::type_complexity)]
    fn modes<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, numpy::PyArray1<f64>>,
        Bound<'py, numpy::PyArray1<f64>>,
        Bound<'py, numpy::PyArray2<f64>>,
    )> {
        let n = self.dof();
        let modes = released(py, || {
            let lin = match &self.built {
                Built::File { runtime, .. } => runtime.linearisation(),
                Built::Chain { leg, .. } => leg.linearisation(),
            };
            normal_modes(&lin).map_err(|e| Failure::Work(e.to_string()))
        })?;
        let omega = modes.iter().map(|m| m.omega).collect();
        let period = modes.iter().map(|m| m.period).collect();
        let shape = modes.iter().flat_map(|m| m.shape.iter().copied()).collect();
        Ok((
            array1(py, omega),
            array1(py, period),
            array2(py, modes.len(), n, shape)?,
        ))
    }
}

/// The gait options from the names of `limb gait`'s flags.
pub fn gait_options(
    step_definition: &str,
    half_period: &str,
    swings: Option<usize>,
) -> Outcome<GaitOptions> {
    if swings == Some(0) {
        return Err(argument(
            "swings",
            "must be at least 1 (or None for every swing)",
        ));
    }
    Ok(GaitOptions {
        half_period: half_period_definition(half_period)?,
        step: step_definition_of(step_definition)?,
        max_swings: swings,
    })
}

/// `paper`, `chord` or `ankle`.
pub fn step_definition_of(name: &str) -> Outcome<StepDefinition> {
    Ok(match name {
        "paper" => StepDefinition::Paper,
        "chord" => StepDefinition::Chord,
        "ankle" => StepDefinition::Ankle,
        other => {
            return Err(argument(
                "step_definition",
                format!("unknown definition `{other}`; allowed: paper, chord, ankle"),
            ))
        }
    })
}

/// `swings` or `zero-crossings`.
pub fn half_period_definition(name: &str) -> Outcome<HalfPeriodDefinition> {
    Ok(match name {
        "swings" => HalfPeriodDefinition::Swings,
        "zero-crossings" => HalfPeriodDefinition::ZeroCrossings,
        other => {
            return Err(argument(
                "half_period",
                format!("unknown definition `{other}`; allowed: swings, zero-crossings"),
            ))
        }
    })
}

/// The keys of `limb gait --json` (without the model's labels).
fn gait_json(run: &Simulation, report: &GaitReport) -> serde_json::Value {
    let mut v = json!({
        "half_period_s": report.half_period_s,
        "theta1_max_rad": report.theta1_max_rad,
        "cadence_steps_per_min": report.cadence_steps_per_min,
        "step_length_m": report.step_length_m,
        "speed_m_s": report.speed_m_s,
        "swings": report.swings,
        "turning_points_s": report.turning_points_s,
        "zero_crossings_s": report.zero_crossings_s,
        "max_energy_drift": run.energy.max_drift,
        "hyperextension_fraction": run.hyperextension_fraction,
        "method": run.method.name(),
        "knee": run.knee.as_str(),
        "t_end_s": run.t_end_s,
        "initial_state": run.initial_state,
        "rhs_evaluations": run.stats.rhs_evaluations,
        "report": report,
    });
    // With joint elements only, as the CLI writes them.
    if let (Some(joints), Some(map)) = (&run.joints, v.as_object_mut()) {
        for name in ["hip", "knee"] {
            if let Some(w) = joints.work_of(name) {
                map.insert(format!("{name}_work_j"), json!(w));
            }
        }
    }
    v
}
