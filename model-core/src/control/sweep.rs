//! Sweeps of the minimum-effort swing over the cadence or the step length (issue 9,
//! part 4): each problem warm-started from its neighbour's solution; where the passive
//! leg needs no torque; and the growth of the peak torque and of the mechanical work
//! rate with the stride frequency f = 1/T above that point, as power laws fitted in
//! log-log, to compare with leg swinging measured by Doke, Donelan & Kuo (J Exp Biol
//! 2005, 208: 439-445): torque amplitude roughly as f^2, work rate roughly as f^3.

use serde::Serialize;

use super::problem::{ControlError, ControlOptions, ControlTarget, WarmStart};
use super::solution::ControlStatus;
use super::solve_swing;
use crate::model::driven::Driven;

/// What a sweep varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepVariable {
    /// The cadence (steps/min), at a fixed step length.
    Cadence,
    /// The step length (m), at a fixed cadence.
    StepLength,
}

impl SweepVariable {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SweepVariable::Cadence => "cadence",
            SweepVariable::StepLength => "step-length",
        }
    }
    /// The unit of its values.
    pub fn unit(self) -> &'static str {
        match self {
            SweepVariable::Cadence => "steps/min",
            SweepVariable::StepLength => "m",
        }
    }
}

/// A sweep from `from` to `to` in `steps` equal steps (values in the variable's unit).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SweepSpec {
    pub variable: SweepVariable,
    pub from: f64,
    pub to: f64,
    /// Number of values, >= 2.
    pub steps: usize,
}

/// One solved point of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepPoint {
    /// The swept value (steps/min or m).
    pub value: f64,
    /// The target solved.
    pub target: ControlTarget,
    /// How its solve ended.
    pub status: ControlStatus,
    /// Stride frequency f = 1/T (Hz).
    pub frequency_hz: f64,
    /// J (N^2 m^2 s).
    pub effort_n2m2s: f64,
    /// Peak torque of each actuated joint (N m), in the actuation's order.
    pub peak_nm: Vec<f64>,
    /// The actuated joints' names.
    pub joints: Vec<String>,
    /// Positive work of all actuated joints over the stride (J).
    pub positive_work_j: f64,
    /// Mechanical work rate: that positive work per stride time (W).
    pub work_rate_w: f64,
    /// SQP iterations.
    pub iterations: usize,
    /// The re-simulation's defect (rad).
    pub defect_rad: f64,
}

/// Where along the sweep the passive leg swings with no torque.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PassivePoint {
    /// The swept value there (steps/min or m), from the parabola through the sweep's
    /// least effort and its neighbours.
    pub value: f64,
    /// The effort solved at that value (N^2 m^2 s).
    pub effort_n2m2s: f64,
    /// The least effort of the sweep's own points, for comparison (N^2 m^2 s).
    pub sweep_minimum_n2m2s: f64,
    /// Stride frequency there (Hz).
    pub frequency_hz: f64,
}

/// A power law y = c f^p fitted by least squares in log-log.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PowerLaw {
    /// The exponent p.
    pub exponent: f64,
    /// Points fitted.
    pub points: usize,
    /// Lowest and highest frequency fitted (Hz).
    pub frequency_range_hz: [f64; 2],
}

/// A solved sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepResult {
    pub spec: SweepSpec,
    pub points: Vec<SweepPoint>,
    /// The passive point, when the least effort is inside the sweep (not at an end).
    pub passive: Option<PassivePoint>,
    /// Peak torque (the largest joint's) against f above the passive point, for a
    /// cadence sweep with at least three optimal points there.
    pub torque_law: Option<PowerLaw>,
    /// Work rate against f, likewise.
    pub work_rate_law: Option<PowerLaw>,
    /// Total SQP wall time (ms).
    pub solve_ms: f64,
}

/// The lower end of the frequencies fitted, relative to the passive point's: just
/// above it the torque falls to zero, which no power law of f follows.
pub const FIT_ABOVE_PASSIVE: f64 = 1.15;

/// Sweeps `spec` from `base` (the fixed quantity is taken from it), warm-starting each
/// solve from the last optimal solution.
pub fn sweep_swing<D: Driven + ?Sized>(
    model: &D,
    base: &ControlTarget,
    spec: &SweepSpec,
    options: &ControlOptions,
) -> Result<SweepResult, ControlError> {
    sweep_swing_with_progress(model, base, spec, options, &mut |_, _| {})
}

/// [`sweep_swing`], calling `progress(done, total)` after each point is solved (for a
/// progress display; the result does not depend on it).
pub fn sweep_swing_with_progress<D: Driven + ?Sized>(
    model: &D,
    base: &ControlTarget,
    spec: &SweepSpec,
    options: &ControlOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<SweepResult, ControlError> {
    if spec.steps < 2 || spec.steps > 1000 {
        return Err(ControlError::Option {
            field: "steps",
            value: spec.steps as f64,
            allowed: "an integer in [2, 1000]",
        });
    }
    if !(spec.from.is_finite() && spec.to.is_finite() && spec.from != spec.to) {
        return Err(ControlError::Option {
            field: "sweep range",
            value: spec.to - spec.from,
            allowed: "two different finite ends",
        });
    }
    let target_at = |value: f64| match spec.variable {
        SweepVariable::Cadence => ControlTarget {
            cadence_steps_per_min: value,
            ..*base
        },
        SweepVariable::StepLength => ControlTarget {
            step_length_m: value,
            ..*base
        },
    };
    let mut options = options.clone();
    let mut points = Vec::with_capacity(spec.steps);
    let mut starts = Vec::with_capacity(spec.steps);
    let mut solve_ms = 0.0;
    for i in 0..spec.steps {
        let value = spec.from + (spec.to - spec.from) * i as f64 / (spec.steps - 1) as f64;
        let target = target_at(value);
        let s = solve_swing(model, &target, &options)?;
        solve_ms += s.solve_ms;
        let positive: f64 = s.joints.iter().map(|j| j.positive_work_j).sum();
        points.push(SweepPoint {
            value,
            target,
            status: s.status.clone(),
            frequency_hz: 1.0 / s.period_s,
            effort_n2m2s: s.effort_n2m2s,
            peak_nm: s.joints.iter().map(|j| j.peak_nm).collect(),
            joints: s.joints.iter().map(|j| j.name.clone()).collect(),
            positive_work_j: positive,
            work_rate_w: positive / s.period_s,
            iterations: s.iterations,
            defect_rad: s.defect_rad,
        });
        if s.status == ControlStatus::Optimal {
            options.warm_start = Some(s.warm_start.clone());
        }
        starts.push(s.warm_start);
        progress(i + 1, spec.steps);
    }
    let passive = passive_point(model, &points, &starts, &target_at, &options, &mut solve_ms)?;
    let (torque_law, work_rate_law) = match (spec.variable, &passive) {
        (SweepVariable::Cadence, Some(p)) => {
            let above: Vec<&SweepPoint> = points
                .iter()
                .filter(|q| {
                    q.status == ControlStatus::Optimal
                        && q.frequency_hz >= FIT_ABOVE_PASSIVE * p.frequency_hz
                })
                .collect();
            let peak = |q: &SweepPoint| q.peak_nm.iter().fold(0.0f64, |m, v| m.max(*v));
            (
                power_law(&above, peak),
                power_law(&above, |q| q.work_rate_w),
            )
        }
        _ => (None, None),
    };
    Ok(SweepResult {
        spec: *spec,
        points,
        passive,
        torque_law,
        work_rate_law,
        solve_ms,
    })
}

/// The passive point: the vertex of the parabola through the sweep's least effort and
/// its two neighbours (near it the effort grows as the square of the detuning), solved
/// there. None when the least effort is at an end of the sweep or not optimal.
fn passive_point<D: Driven + ?Sized>(
    model: &D,
    points: &[SweepPoint],
    starts: &[WarmStart],
    target_at: &dyn Fn(f64) -> ControlTarget,
    options: &ControlOptions,
    solve_ms: &mut f64,
) -> Result<Option<PassivePoint>, ControlError> {
    let optimal = |p: &SweepPoint| p.status == ControlStatus::Optimal;
    let Some((i, least)) = points
        .iter()
        .enumerate()
        .filter(|(_, p)| optimal(p))
        .min_by(|a, b| a.1.effort_n2m2s.total_cmp(&b.1.effort_n2m2s))
    else {
        return Ok(None);
    };
    if i == 0 || i + 1 == points.len() || !optimal(&points[i - 1]) || !optimal(&points[i + 1]) {
        return Ok(None);
    }
    let (x0, x1, x2) = (points[i - 1].value, points[i].value, points[i + 1].value);
    let (y0, y1, y2) = (
        points[i - 1].effort_n2m2s,
        points[i].effort_n2m2s,
        points[i + 1].effort_n2m2s,
    );
    let num = (x1 - x0).powi(2) * (y1 - y2) - (x1 - x2).powi(2) * (y1 - y0);
    let den = (x1 - x0) * (y1 - y2) - (x1 - x2) * (y1 - y0);
    let vertex = if den != 0.0 { x1 - 0.5 * num / den } else { x1 };
    let vertex = vertex.clamp(x0.min(x2), x0.max(x2));
    let options = ControlOptions {
        warm_start: Some(starts[i].clone()),
        ..options.clone()
    };
    let s = solve_swing(model, &target_at(vertex), &options)?;
    *solve_ms += s.solve_ms;
    Ok(Some(PassivePoint {
        value: vertex,
        effort_n2m2s: s.effort_n2m2s,
        sweep_minimum_n2m2s: least.effort_n2m2s,
        frequency_hz: 1.0 / s.period_s,
    }))
}

/// Least-squares slope of ln y against ln f over the points with y > 0 (three or more).
fn power_law(points: &[&SweepPoint], y: impl Fn(&SweepPoint) -> f64) -> Option<PowerLaw> {
    let data: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| y(p) > 0.0)
        .map(|p| (p.frequency_hz.ln(), y(p).ln()))
        .collect();
    if data.len() < 3 {
        return None;
    }
    let n = data.len() as f64;
    let mx = data.iter().map(|d| d.0).sum::<f64>() / n;
    let my = data.iter().map(|d| d.1).sum::<f64>() / n;
    let sxy: f64 = data.iter().map(|d| (d.0 - mx) * (d.1 - my)).sum();
    let sxx: f64 = data.iter().map(|d| (d.0 - mx).powi(2)).sum();
    let fs = points.iter().map(|p| p.frequency_hz);
    Some(PowerLaw {
        exponent: sxy / sxx,
        points: data.len(),
        frequency_range_hz: [
            fs.clone().fold(f64::INFINITY, f64::min),
            fs.fold(0.0, f64::max),
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(f: f64, peak: f64) -> SweepPoint {
        SweepPoint {
            value: 120.0 * f,
            target: ControlTarget {
                step_length_m: 0.6,
                cadence_steps_per_min: 120.0 * f,
                definition: Default::default(),
            },
            status: ControlStatus::Optimal,
            frequency_hz: f,
            effort_n2m2s: 1.0,
            peak_nm: vec![peak],
            joints: vec!["hip".into()],
            positive_work_j: 1.0,
            work_rate_w: 1.0,
            iterations: 1,
            defect_rad: 0.0,
        }
    }

    #[test]
    fn a_power_law_is_fitted_exactly() {
        let pts: Vec<SweepPoint> = [0.8, 0.9, 1.0, 1.1]
            .iter()
            .map(|&f: &f64| point(f, 3.0 * f.powf(2.5)))
            .collect();
        let refs: Vec<&SweepPoint> = pts.iter().collect();
        let law = power_law(&refs, |p| p.peak_nm[0]).unwrap();
        assert!((law.exponent - 2.5).abs() < 1e-12);
        assert_eq!(law.points, 4);
        assert!(power_law(&refs[..2], |p| p.peak_nm[0]).is_none());
    }
}
