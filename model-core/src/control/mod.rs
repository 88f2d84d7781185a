//! Control: the joint torques that make a chain walk a target gait. Here, the
//! minimum-effort periodic swing (issue 9, part 3): over one stride at a target step
//! length and cadence, the torques of least int (tau_h^2 + tau_k^2) dt, found by direct
//! collocation and an SQP whose QPs Clarabel solves (`docs/conventions.md` "Control").
//!
//! - [`problem`]: the target, the options, the checks and errors;
//! - `collocation`: the Hermite-Simpson transcription (variables, defects, Jacobians);
//! - `sqp`: the SQP with its line search;
//! - `solution`: effort, peaks, work, samples and the re-simulation's defect;
//! - [`measured`]: a measured swing (inverse dynamics) against the minimum-effort one;
//! - [`sweep`]: the swing over a range of cadences or step lengths, where the passive
//!   leg needs no torque, and the growth of torque and work rate with frequency.
//!
//! The entry point is [`solve_swing`], generic over any [`Driven`] model with torque
//! inputs at the actuated joints.

mod collocation;
pub mod measured;
pub mod problem;
mod solution;
mod sqp;
pub mod sweep;

use std::time::Instant;

use serde::Serialize;

pub use problem::{
    amplitude_rad, period_s, Actuation, AmplitudeDefinition, ControlError, ControlOptions,
    ControlTarget, KneeRange, WarmStart, DEFAULT_NODES,
};
pub use solution::{ControlStatus, JointEffort, SwingSample};

use crate::analysis::modes::normal_modes;
use crate::model::driven::Driven;
use collocation::Transcription;
use sqp::SqpEnd;

/// The discretisation, as reports name it.
pub const DISCRETISATION: &str =
    "Hermite-Simpson collocation (separated form), cubic state and quadratic torque per interval";

/// A solved stride.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SwingSolution {
    /// How the solve ended.
    pub status: ControlStatus,
    /// The stride's period T (s).
    pub period_s: f64,
    /// The thigh's amplitude A (rad).
    pub amplitude_rad: f64,
    /// J = int sum_j u_j^2 dt over the stride (N^2 m^2 s).
    pub effort_n2m2s: f64,
    /// Each actuated joint's effort, peak, RMS and work.
    pub joints: Vec<JointEffort>,
    /// x(0) = (q, w) (rad, rad/s).
    pub initial_state: Vec<f64>,
    /// The stride at every collocation point (nodes and midpoints).
    pub samples: Vec<SwingSample>,
    /// The re-simulation's max |theta_sim - theta_opt| (rad); NaN if it failed.
    pub defect_rad: f64,
    /// The largest collocation residual at the end (rad, rad/s).
    pub max_collocation_residual: f64,
    /// Wall time of the SQP (ms).
    pub solve_ms: f64,
    /// SQP iterations (one QP each).
    pub iterations: usize,
    /// Clarabel's interior-point iterations over all QPs.
    pub qp_iterations: u32,
    /// Collocation intervals per stride.
    pub nodes: usize,
    /// The discretisation.
    pub discretisation: &'static str,
    /// The actuated joints.
    pub actuation: Actuation,
    /// The knee flexion range (rad).
    pub knee: KneeRange,
    /// The solution as a start for a neighbouring problem (a sweep).
    #[serde(skip)]
    pub warm_start: WarmStart,
}

impl SwingSolution {
    /// The actuated joint named `name`, if any.
    pub fn joint(&self, name: &str) -> Option<&JointEffort> {
        self.joints.iter().find(|j| j.name == name)
    }
}

/// The minimum-effort periodic stride of `model` for `target` (see [`problem`]).
///
/// Bad input is an error naming the field; an infeasible target or a solver failure is
/// a [`ControlStatus`] with the best point found.
pub fn solve_swing<D: Driven + ?Sized>(
    model: &D,
    target: &ControlTarget,
    options: &ControlOptions,
) -> Result<SwingSolution, ControlError> {
    problem::check_options(options)?;
    let period = period_s(target.cadence_steps_per_min)?;
    let dof = model.dof();
    if dof < 2 {
        return Err(ControlError::Chain { dof });
    }
    let mut lengths = vec![0.0; dof];
    model.segment_lengths(&mut lengths);
    let amplitude = amplitude_rad(
        target.step_length_m,
        lengths[0] + lengths[1],
        target.definition,
    )?;
    let actuated = options
        .actuation
        .joints()
        .iter()
        .map(|&j| {
            model
                .input_at_joint(j)
                .ok_or_else(|| ControlError::NotActuated {
                    joint: j,
                    name: model
                        .joint_name(j)
                        .map(str::to_string)
                        .unwrap_or_else(|| format!("joint {j}")),
                    actuation: options.actuation.name(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let tr = Transcription {
        model,
        dof,
        n: 2 * dof,
        inputs: model.inputs(),
        actuated,
        intervals: options.nodes,
        h: period / options.nodes as f64,
        amplitude,
        knee: (options.knee.lower_rad, options.knee.upper_rad),
    };
    let start = match &options.warm_start {
        Some(w) => warm(&tr, w, period)?,
        None => slow_mode_start(&tr, period)?,
    };
    let clock = Instant::now();
    let free = KneeRange::FREE;
    let narrower = tr.knee.0 > free.lower_rad || tr.knee.1 < free.upper_rad;
    let (start, mut iterations, mut qp_iterations) = if narrower && options.warm_start.is_none() {
        // A narrower knee range from the free knee's optimum: the slow mode's stride
        // lies far outside it, and its linearisation then leads the SQP astray.
        let wide = Transcription {
            knee: (free.lower_rad, free.upper_rad),
            ..tr.clone()
        };
        let first = sqp::solve(&wide, start, options.max_iterations, options.tolerance);
        (first.z, first.iterations, first.qp_iterations)
    } else {
        (start, 0, 0)
    };
    let sqp = sqp::solve(&tr, start, options.max_iterations, options.tolerance);
    // Staged, the reason speaks of the second stage; `iterations` counts both.
    let staged = narrower && options.warm_start.is_none();
    let first_stage = iterations;
    iterations += sqp.iterations;
    qp_iterations += sqp.qp_iterations;
    let solve_ms = clock.elapsed().as_secs_f64() * 1e3;
    let status = match sqp.end {
        SqpEnd::Converged => ControlStatus::Optimal,
        SqpEnd::Infeasible(constraint) => ControlStatus::Infeasible { constraint },
        SqpEnd::Failed(reason) if staged => ControlStatus::Failed {
            reason: format!(
                "with the knee range, after {first_stage} SQP iterations without it: {reason}"
            ),
        },
        SqpEnd::Failed(reason) => ControlStatus::Failed { reason },
    };
    let z = &sqp.z;
    let defect_rad = solution::resimulation_defect(&tr, z).unwrap_or(f64::NAN);
    Ok(SwingSolution {
        status,
        period_s: period,
        amplitude_rad: amplitude,
        effort_n2m2s: sqp.effort,
        joints: solution::joint_efforts(&tr, z, period),
        initial_state: tr.state(z, 0).to_vec(),
        samples: solution::samples(&tr, z),
        defect_rad,
        max_collocation_residual: sqp.max_defect,
        solve_ms,
        iterations,
        qp_iterations,
        nodes: options.nodes,
        discretisation: DISCRETISATION,
        actuation: options.actuation,
        knee: options.knee,
        warm_start: WarmStart {
            period_s: period,
            amplitude_rad: amplitude,
            variables: sqp.z,
        },
    })
}

/// The start on the free leg's slow normal mode: q(t) = A v cos(W t), W = 2 pi / T,
/// with the mode shape v scaled to v_1 = 1 (so theta1 has its extremes A at 0 and -A
/// at T/2), and no torque.
fn slow_mode_start<D: Driven + ?Sized>(
    tr: &Transcription<'_, D>,
    period: f64,
) -> Result<Vec<f64>, ControlError> {
    let modes = normal_modes(&tr.model.linearisation())?;
    let slow = &modes[0];
    let v: Vec<f64> = slow.shape.iter().map(|s| s / slow.shape[0]).collect();
    let w_stride = 2.0 * std::f64::consts::PI / period;
    let b = tr.block();
    let mut z = vec![0.0; tr.variables()];
    for p in 0..tr.points() {
        let t = tr.time(p);
        for i in 0..tr.dof {
            z[p * b + i] = tr.amplitude * v[i] * (w_stride * t).cos();
            z[p * b + tr.dof + i] = -tr.amplitude * v[i] * w_stride * (w_stride * t).sin();
        }
    }
    Ok(z)
}

/// A warm start from a neighbouring solution, scaled to this amplitude and period.
fn warm<D: Driven + ?Sized>(
    tr: &Transcription<'_, D>,
    w: &WarmStart,
    period: f64,
) -> Result<Vec<f64>, ControlError> {
    if w.variables.len() != tr.variables() {
        return Err(ControlError::WarmStart {
            expected: tr.variables(),
            found: w.variables.len(),
        });
    }
    let scale = tr.amplitude / w.amplitude_rad;
    let rate = scale * w.period_s / period;
    let b = tr.block();
    let mut z = w.variables.clone();
    for p in 0..tr.points() {
        for i in 0..b {
            let f = if i < tr.dof {
                scale
            } else if i < tr.n {
                rate
            } else {
                scale
            };
            z[p * b + i] *= f;
        }
    }
    Ok(z)
}
