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
//!
//! ```
//! use model_core::control::{
//!     solve_swing, AmplitudeDefinition, ControlOptions, ControlStatus, ControlTarget,
//! };
//! use model_core::model::leg::DrivenLeg;
//!
//! // Section 8's question: the least hip torque for 0.70 m steps at 110 steps/min.
//! let leg = DrivenLeg::bulgarian();
//! let target = ControlTarget {
//!     step_length_m: 0.70,
//!     cadence_steps_per_min: 110.0,
//!     definition: AmplitudeDefinition::Paper,
//! };
//! let swing = solve_swing(&leg, &target, &ControlOptions::default())?;
//! assert_eq!(swing.status, ControlStatus::Optimal);
//! // A stride is two steps.
//! assert!((swing.period_s - 2.0 * 60.0 / 110.0).abs() < 1e-12);
//! // The stride closes on itself, and its torques re-simulated give it back.
//! let (first, last) = (&swing.samples[0], &swing.samples[swing.samples.len() - 1]);
//! let gap = first.state.iter().zip(&last.state).map(|(a, b)| (a - b).abs());
//! assert!(gap.fold(0.0, f64::max) < 1e-8);
//! assert!(swing.defect_rad < 1e-3);
//! # Ok::<(), model_core::control::ControlError>(())
//! ```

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
    ControlTarget, JointRange, KneeRange, WarmStart, DEFAULT_NODES, MAX_SEGMENTS,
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
    /// Starts of the SQP (the lowest optimal effort kept).
    pub starts: usize,
    /// How many distinct optima the starts reached (efforts apart by more than 1e-6
    /// relative).
    pub distinct_optima: usize,
    /// The leg length of a step: the summed length of the segments above the step
    /// point (m).
    pub leg_length_m: f64,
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
    problem::check_joints(options, dof)?;
    let mut lengths = vec![0.0; dof];
    model.segment_lengths(&mut lengths);
    let leg_segments = options.leg_segments.unwrap_or(dof);
    let amplitude = amplitude_rad(
        target.step_length_m,
        lengths[..leg_segments].iter().sum(),
        target.definition,
    )?;
    let actuated = options
        .actuated()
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
        ranges: options.ranges(dof),
    };
    let starts = match &options.warm_start {
        Some(w) => vec![warm(&tr, w, period)?],
        None => {
            let slow = slow_mode_start(&tr, period)?;
            (0..options.starts)
                .map(|k| flexed_start(&tr, &slow, k))
                .collect()
        }
    };
    let clock = Instant::now();
    let mut best: Option<Attempt> = None;
    let (mut iterations, mut qp_iterations) = (0, 0);
    let mut optima: Vec<f64> = Vec::new();
    for start in starts {
        let attempt = solve_from(&tr, start, options);
        iterations += attempt.iterations;
        qp_iterations += attempt.qp_iterations;
        let optimal = attempt.sqp.end == SqpEnd::Converged;
        if optimal {
            let e = attempt.sqp.effort;
            if !optima
                .iter()
                .any(|o| (o - e).abs() <= DISTINCT_OPTIMA * o.abs().max(e.abs()).max(1e-12))
            {
                optima.push(e);
            }
        }
        let better = match &best {
            None => true,
            Some(b) => {
                let b_optimal = b.sqp.end == SqpEnd::Converged;
                optimal && (!b_optimal || attempt.sqp.effort < b.sqp.effort)
            }
        };
        if better {
            best = Some(attempt);
        }
    }
    let best = best.expect("at least one start");
    let solve_ms = clock.elapsed().as_secs_f64() * 1e3;
    let sqp = best.sqp;
    let status = match sqp.end {
        SqpEnd::Converged => ControlStatus::Optimal,
        SqpEnd::Infeasible(constraint) => ControlStatus::Infeasible { constraint },
        SqpEnd::Failed(reason) => ControlStatus::Failed {
            reason: match best.stage {
                Some(note) => format!("{note}: {reason}"),
                None => reason,
            },
        },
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
        starts: if options.warm_start.is_some() {
            1
        } else {
            options.starts
        },
        distinct_optima: optima.len(),
        leg_length_m: lengths[..leg_segments].iter().sum(),
        warm_start: WarmStart {
            period_s: period,
            amplitude_rad: amplitude,
            variables: sqp.z,
        },
    })
}

/// Two optima are distinct when their efforts differ by more than this, relative.
const DISTINCT_OPTIMA: f64 = 1e-6;

/// The steps of the homotopy on the joint ranges, from the widened ranges to the
/// problem's, when the direct solve from the widened optimum fails.
const HOMOTOPY_STEPS: usize = 8;

/// One start's solve, its SQP iterations over all its stages.
struct Attempt {
    sqp: sqp::SqpResult,
    iterations: usize,
    qp_iterations: u32,
    /// Which stage the result comes from when it is not the direct one.
    stage: Option<String>,
}

/// Each range widened to contain [-90 deg, 90 deg], the free knee of the paper's leg.
fn widened(ranges: &[JointRange]) -> Vec<JointRange> {
    let free = KneeRange::FREE;
    ranges
        .iter()
        .map(|r| JointRange {
            joint: r.joint,
            lower_rad: r.lower_rad.min(free.lower_rad),
            upper_rad: r.upper_rad.max(free.upper_rad),
        })
        .collect()
}

/// Solves from `start`: directly when no range is narrower than the free knee's or a
/// warm start is given; else first with the ranges widened (a start on the slow mode
/// lies far outside a narrow range, and its linearisation then leads the SQP astray),
/// then with the problem's ranges from that optimum, and if that fails by a homotopy
/// that narrows the ranges in [`HOMOTOPY_STEPS`] equal steps, each solved from the last
/// (a continuation on the bounds: Allgower & Georg, *Introduction to Numerical
/// Continuation Methods*, 2003, Chapter 1).
fn solve_from<D: Driven + ?Sized>(
    tr: &Transcription<'_, D>,
    start: Vec<f64>,
    options: &ControlOptions,
) -> Attempt {
    let (max_it, tol) = (options.max_iterations, options.tolerance);
    let wide_ranges = widened(&tr.ranges);
    let narrower = wide_ranges != tr.ranges;
    if !narrower || options.warm_start.is_some() {
        let sqp = sqp::solve(tr, start, max_it, tol);
        return Attempt {
            iterations: sqp.iterations,
            qp_iterations: sqp.qp_iterations,
            sqp,
            stage: None,
        };
    }
    let wide = Transcription {
        ranges: wide_ranges.clone(),
        ..tr.clone()
    };
    let first = sqp::solve(&wide, start, max_it, tol);
    let (mut iterations, mut qp_iterations) = (first.iterations, first.qp_iterations);
    let first_stage = iterations;
    let direct = sqp::solve(tr, first.z.clone(), max_it, tol);
    iterations += direct.iterations;
    qp_iterations += direct.qp_iterations;
    if !matches!(direct.end, SqpEnd::Failed(_)) || first.end != SqpEnd::Converged {
        return Attempt {
            sqp: direct,
            iterations,
            qp_iterations,
            stage: Some(format!(
                "with the joint ranges, after {first_stage} SQP iterations with them widened"
            )),
        };
    }
    let mut z = first.z;
    for step in 1..=HOMOTOPY_STEPS {
        let s = step as f64 / HOMOTOPY_STEPS as f64;
        let ranges = wide_ranges
            .iter()
            .zip(&tr.ranges)
            .map(|(w, r)| JointRange {
                joint: r.joint,
                lower_rad: w.lower_rad + s * (r.lower_rad - w.lower_rad),
                upper_rad: w.upper_rad + s * (r.upper_rad - w.upper_rad),
            })
            .collect();
        let stage = Transcription {
            ranges,
            ..tr.clone()
        };
        let result = sqp::solve(&stage, z, max_it, tol);
        iterations += result.iterations;
        qp_iterations += result.qp_iterations;
        if step == HOMOTOPY_STEPS || result.end != SqpEnd::Converged {
            return Attempt {
                sqp: result,
                iterations,
                qp_iterations,
                stage: Some(format!(
                    "in step {step} of {HOMOTOPY_STEPS} of the homotopy narrowing the joint ranges"
                )),
            };
        }
        z = result.z;
    }
    unreachable!("the homotopy returns at its last step")
}

/// Start `k` of [`ControlOptions::starts`]: the slow mode with the knee (joint 1)
/// flexed by k x 20 deg more, the distal segments turning with the shank; and, for
/// every range that does not contain the straight joint (a foot at right angles to
/// the shank), the joint turned to its range's middle with the segments beyond it.
fn flexed_start<D: Driven + ?Sized>(tr: &Transcription<'_, D>, slow: &[f64], k: usize) -> Vec<f64> {
    let mut z = slow.to_vec();
    let b = tr.block();
    let mut offsets = vec![0.0; tr.dof];
    if tr.dof >= 2 {
        let flex = -(k as f64) * 20f64.to_radians();
        for o in offsets.iter_mut().skip(1) {
            *o += flex;
        }
    }
    for r in &tr.ranges {
        if r.joint >= 1 && !(r.lower_rad <= 0.0 && 0.0 <= r.upper_rad) {
            let x0 = &slow[..tr.dof];
            let phi = x0[r.joint] - x0[r.joint - 1] + offsets[r.joint] - offsets[r.joint - 1];
            let turn = 0.5 * (r.lower_rad + r.upper_rad) - phi;
            for o in offsets.iter_mut().skip(r.joint) {
                *o += turn;
            }
        }
    }
    for p in 0..tr.points() {
        for (i, o) in offsets.iter().enumerate() {
            z[p * b + i] += o;
        }
    }
    z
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
