//! A measured swing against the minimum-effort swing (issue 26; the paper's Section 8
//! asks how far from minimum effort the human swing is): the subject's mean step length
//! and cadence (from [`Analysis`]) become the target of [`solve_swing`] for a chain
//! built from the same body, hip and knee actuated, the knee not hyperextending.
//!
//! What is compared, per joint (hip, knee), over the swing:
//! - measured: each swing of the recording from foot off to foot strike, the moments of
//!   inverse dynamics; the numbers are means over the swings of both legs;
//! - predicted: the forward half of the periodic minimum-effort stride, from the thigh's
//!   rear extreme to its front extreme, which is the model's step. Its duration is half
//!   the stride (60 s / cadence); the measured swing is shorter (toe off to heel strike).
//! - numbers: peak flexor and peak extensor moment (N m), RMS (N m), positive work (J),
//!   and the effort int tau^2 dt (N^2 m^2 s); the ratio measured / predicted of that
//!   effort, per joint and summed over hip and knee.
//!
//! The chain: the thigh as measured and tabled; the shank with the foot lumped into it
//! as a point mass at the ankle plus its own moment of inertia (the two-segment model has
//! no ankle). The step length enters the control as a chord, 2 (L1 + L2) sin A, the
//! distance between the ankles at the two ends of a straight leg's swing.

use serde::Serialize;

use super::{
    solve_swing, Actuation, AmplitudeDefinition, ControlError, ControlOptions, ControlStatus,
    ControlTarget, KneeRange, SwingSolution,
};
use crate::analysis::inverse_dynamics::newton_euler::Link;
use crate::analysis::inverse_dynamics::recording::{Analysis, LegResult};
use crate::model::chain::{ChainParameters, SegmentParameters};
use crate::model::leg::DrivenLeg;

/// Why the comparison could not be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CompareError {
    /// The chain built from the body is not physical.
    #[error("the chain from the body: {0}")]
    Chain(#[from] crate::model::chain::ParameterError),
    /// The control problem could not be posed.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// No swing with moments throughout.
    #[error("no measured swing has moments in every frame")]
    NoSwings,
}

/// One joint's moment over a swing, summarised (moments flexor-positive, N m).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SwingNumbers {
    /// Largest flexor moment (N m, >= 0 if any flexor moment).
    pub peak_flexor_nm: f64,
    /// Largest extensor moment, as a positive number (N m).
    pub peak_extensor_nm: f64,
    /// sqrt(effort / duration) (N m).
    pub rms_nm: f64,
    /// int max(P, 0) dt (J).
    pub positive_work_j: f64,
    /// int tau^2 dt (N^2 m^2 s).
    pub effort_n2m2s: f64,
    /// Duration (s).
    pub duration_s: f64,
}

/// The numbers of samples `tau` (N m) and joint power `p` (W) at times `t`, by the
/// trapezoidal rule.
pub fn swing_numbers(t: &[f64], tau: &[f64], p: &[f64]) -> SwingNumbers {
    let n = t.len();
    if n < 2 {
        return SwingNumbers::default();
    }
    let mut effort = 0.0;
    let mut work = 0.0;
    for k in 0..n - 1 {
        let h = t[k + 1] - t[k];
        effort += 0.5 * h * (tau[k] * tau[k] + tau[k + 1] * tau[k + 1]);
        work += 0.5 * h * (p[k].max(0.0) + p[k + 1].max(0.0));
    }
    let duration = t[n - 1] - t[0];
    SwingNumbers {
        peak_flexor_nm: tau.iter().copied().fold(0.0, f64::max),
        peak_extensor_nm: -tau.iter().copied().fold(0.0, f64::min),
        rms_nm: (effort / duration).sqrt(),
        positive_work_j: work,
        effort_n2m2s: effort,
        duration_s: duration,
    }
}

fn mean_numbers(v: &[SwingNumbers]) -> SwingNumbers {
    let n = v.len().max(1) as f64;
    let m = |f: fn(&SwingNumbers) -> f64| v.iter().map(f).sum::<f64>() / n;
    SwingNumbers {
        peak_flexor_nm: m(|x| x.peak_flexor_nm),
        peak_extensor_nm: m(|x| x.peak_extensor_nm),
        rms_nm: m(|x| x.rms_nm),
        positive_work_j: m(|x| x.positive_work_j),
        effort_n2m2s: m(|x| x.effort_n2m2s),
        duration_s: m(|x| x.duration_s),
    }
}

/// One joint compared.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointComparison {
    /// `hip` or `knee`.
    pub joint: &'static str,
    /// Mean over the measured swings.
    pub measured: SwingNumbers,
    /// The minimum-effort step.
    pub predicted: SwingNumbers,
    /// measured / predicted effort.
    pub effort_ratio: f64,
}

/// A curve over a swing, normalised to 0-100 % of its duration (101 points).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SwingCurve {
    /// Hip flexor moment (N m).
    pub hip_nm: Vec<f64>,
    /// Knee flexor moment (N m).
    pub knee_nm: Vec<f64>,
}

/// The comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EffortComparison {
    /// Target step length (m), measured.
    pub step_length_m: f64,
    /// Target cadence (steps/min), measured.
    pub cadence_steps_per_min: f64,
    /// Swings measured (both legs).
    pub swings: usize,
    /// The chain the control solved (thigh, shank with the foot lumped at the ankle).
    pub chain: ChainParameters,
    /// How the control ended.
    pub status: String,
    /// The full minimum-effort stride's effort (N^2 m^2 s).
    pub stride_effort_n2m2s: f64,
    /// Hip, knee.
    pub joints: Vec<JointComparison>,
    /// (hip + knee measured effort) / (hip + knee predicted effort).
    pub effort_ratio: f64,
    /// The measured mean swing, 0-100 % of the swing.
    pub measured_curve: SwingCurve,
    /// The predicted step, 0-100 % of its duration.
    pub predicted_curve: SwingCurve,
    /// The one-line verdict.
    pub summary: String,
    /// What the comparison is and is not.
    pub notes: Vec<String>,
}

/// The two-segment chain from the legs' mean links: the foot lumped into the shank.
pub fn lumped_chain(legs: &[LegResult], gravity: f64) -> ChainParameters {
    let n = legs.len().max(1) as f64;
    let mean = |i: usize, f: fn(&Link) -> f64| legs.iter().map(|l| f(&l.links[i])).sum::<f64>() / n;
    let (l1, m1, c1, i1) = (
        mean(0, |l| l.length_m),
        mean(0, |l| l.mass_kg),
        mean(0, |l| l.com_m),
        mean(0, |l| l.inertia_cm_kgm2),
    );
    let (l2, m2, c2, i2) = (
        mean(1, |l| l.length_m),
        mean(1, |l| l.mass_kg),
        mean(1, |l| l.com_m),
        mean(1, |l| l.inertia_cm_kgm2),
    );
    let has_foot = legs.iter().all(|l| l.links.len() >= 3);
    let (mf, if_) = if has_foot {
        (mean(2, |l| l.mass_kg), mean(2, |l| l.inertia_cm_kgm2))
    } else {
        (0.0, 0.0)
    };
    let ms = m2 + mf;
    let cs = (m2 * c2 + mf * l2) / ms;
    ChainParameters {
        gravity,
        segments: vec![
            SegmentParameters {
                name: "thigh".into(),
                length: l1,
                mass: m1,
                com: c1,
                inertia: i1 + m1 * c1 * c1,
            },
            SegmentParameters {
                name: "shank".into(),
                length: l2,
                mass: ms,
                com: cs,
                inertia: i2 + m2 * c2 * c2 + if_ + mf * l2 * l2,
            },
        ],
    }
}

/// The samples of one leg's swing (t, hip and knee flexor moments, their powers).
fn measured_swings(leg: &LegResult) -> Vec<[Vec<f64>; 5]> {
    let f = &leg.frames;
    leg.swings
        .iter()
        .filter_map(|s| {
            let idx: Vec<usize> = (0..f.len())
                .filter(|&k| {
                    f.phase[k] == "swing" && f.t_s[k] >= s.start_s - 1e-9 && f.t_s[k] < s.end_s
                })
                .collect();
            let mut out: [Vec<f64>; 5] = Default::default();
            for &k in &idx {
                out[0].push(f.t_s[k]);
                out[1].push(f.hip_moment_nm[k]?);
                out[2].push(f.knee_moment_nm[k]?);
                out[3].push(f.hip_power_w[k]?);
                out[4].push(f.knee_power_w[k]?);
            }
            (out[0].len() >= 3).then_some(out)
        })
        .collect()
}

fn resample(t: &[f64], y: &[f64]) -> Vec<f64> {
    let (t0, t1) = (t[0], t[t.len() - 1]);
    (0..=100)
        .map(|p| {
            let at = t0 + (t1 - t0) * p as f64 / 100.0;
            let i = t.partition_point(|&x| x <= at).clamp(1, t.len() - 1);
            let f = (at - t[i - 1]) / (t[i] - t[i - 1]);
            y[i - 1] * (1.0 - f) + y[i] * f
        })
        .collect()
}

/// The forward half of the stride: from the thigh's rear extreme to its front extreme,
/// as (t, hip, knee, hip power, knee power), flexor-positive moments.
fn predicted_step(sol: &SwingSolution) -> [Vec<f64>; 5] {
    let s = &sol.samples;
    let n = s.len();
    // The last sample repeats the first (t = T): the extremes are sought among the
    // others, so that the walk below, which wraps at the last, reaches them.
    let last = n - 1;
    let i_min = (0..last)
        .min_by(|&a, &b| s[a].state[0].total_cmp(&s[b].state[0]))
        .unwrap_or(0);
    let i_max = (0..last)
        .max_by(|&a, &b| s[a].state[0].total_cmp(&s[b].state[0]))
        .unwrap_or(0);
    let period = sol.period_s;
    let mut out: [Vec<f64>; 5] = Default::default();
    // Walk from i_min forward, wrapping at the last sample, to i_max (at most n steps).
    let mut k = i_min;
    let mut offset = 0.0;
    loop {
        let x = &s[k];
        let (w1, w2) = (x.state[2], x.state[3]);
        let (uh, uk) = (x.torques_nm[0], x.torques_nm.get(1).copied().unwrap_or(0.0));
        out[0].push(x.t_s + offset);
        out[1].push(uh);
        out[2].push(-uk);
        out[3].push(uh * w1);
        out[4].push(uk * (w2 - w1));
        if k == i_max || out[0].len() > n {
            break;
        }
        k += 1;
        if k >= last {
            k = 0;
            offset += period;
        }
    }
    out
}

/// Compares the measured swings of `analysis` with the minimum-effort step at the
/// measured step length and cadence, `nodes` collocation intervals.
pub fn compare_with_minimum_effort(
    analysis: &Analysis,
    gravity: f64,
    nodes: usize,
) -> Result<EffortComparison, CompareError> {
    let chain = lumped_chain(&analysis.legs, gravity);
    let leg = DrivenLeg::from_chain(&chain)?;
    let target = ControlTarget {
        step_length_m: analysis.step_length_m,
        cadence_steps_per_min: analysis.cadence_steps_per_min,
        definition: AmplitudeDefinition::Chord,
    };
    let options = ControlOptions {
        actuation: Actuation::HipKnee,
        knee: KneeRange::NO_HYPEREXTENSION,
        nodes,
        ..ControlOptions::default()
    };
    let sol = solve_swing(&leg, &target, &options)?;
    let swings: Vec<[Vec<f64>; 5]> = analysis.legs.iter().flat_map(measured_swings).collect();
    if swings.is_empty() {
        return Err(CompareError::NoSwings);
    }
    let pred = predicted_step(&sol);
    let mut joints = Vec::new();
    for (j, name) in [(1usize, "hip"), (2, "knee")] {
        let measured: Vec<SwingNumbers> = swings
            .iter()
            .map(|s| swing_numbers(&s[0], &s[j], &s[j + 2]))
            .collect();
        let measured = mean_numbers(&measured);
        let predicted = swing_numbers(&pred[0], &pred[j], &pred[j + 2]);
        joints.push(JointComparison {
            joint: name,
            measured,
            predicted,
            effort_ratio: measured.effort_n2m2s / predicted.effort_n2m2s,
        });
    }
    let total_m: f64 = joints.iter().map(|j| j.measured.effort_n2m2s).sum();
    let total_p: f64 = joints.iter().map(|j| j.predicted.effort_n2m2s).sum();
    let ratio = total_m / total_p;
    let mean_curve = |j: usize| -> Vec<f64> {
        let curves: Vec<Vec<f64>> = swings.iter().map(|s| resample(&s[0], &s[j])).collect();
        (0..=100)
            .map(|p| curves.iter().map(|c| c[p]).sum::<f64>() / curves.len().max(1) as f64)
            .collect()
    };
    let status = sol.status.name().to_string();
    let optimal = sol.status == ControlStatus::Optimal;
    let summary = if optimal {
        format!(
            "this person's swing costs {ratio:.1} times the least effort (int tau^2 dt, hip and knee) that swings the same leg through the same stride ({:.2} m, {:.0} steps/min)",
            analysis.step_length_m, analysis.cadence_steps_per_min
        )
    } else {
        format!(
            "the minimum-effort problem did not reach an optimum ({status}); no ratio is claimed"
        )
    };
    Ok(EffortComparison {
        step_length_m: analysis.step_length_m,
        cadence_steps_per_min: analysis.cadence_steps_per_min,
        swings: swings.len(),
        chain,
        status,
        stride_effort_n2m2s: sol.effort_n2m2s,
        joints,
        effort_ratio: if optimal { ratio } else { f64::NAN },
        measured_curve: SwingCurve {
            hip_nm: mean_curve(1),
            knee_nm: mean_curve(2),
        },
        predicted_curve: SwingCurve {
            hip_nm: resample(&pred[0], &pred[1]),
            knee_nm: resample(&pred[0], &pred[2]),
        },
        summary,
        notes: vec![
            "measured: toe off to heel strike, moments by inverse dynamics, means over the swings of both legs; predicted: the forward half of the periodic minimum-effort stride (thigh from its rear to its front extreme), which lasts half the stride and so longer than the measured swing".into(),
            "the control chain is two segments (hip and knee actuated, no knee hyperextension): the foot is lumped into the shank at the ankle; an actuated ankle needs the N-segment control".into(),
            "the step length enters the control as a chord, 2 (L1 + L2) sin A".into(),
        ],
    })
}
