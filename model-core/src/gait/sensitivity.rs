//! Event-time sensitivities, and the gradients of gait numbers with respect to the
//! initial state.
//!
//! An event is a zero of a scalar function g(x) of the state (a turning point: omega1 =
//! 0; a zero crossing: theta1 = 0). Where it is crossed transversally (dg/dx . f != 0),
//! the implicit-function theorem applied to g(x(t*(x0); x0)) = 0 gives
//!
//! ```text
//! d t* / d x0   = -(dg/dx . S(t*)) / (dg/dx . f(x(t*)))          (1 x n, s per unit of x0)
//! d x(t*) / dx0 = S(t*) + f(x(t*)) (d t* / d x0)                  (n x n)
//! ```
//!
//! ([`event_time_gradient`], [`state_gradient_at_event`]). For a turning point the second
//! formula's theta1 row is just S's (omega1 = 0 there), for a zero crossing the first
//! is -S_theta1 / omega1.
//!
//! [`gait_sensitivities`] integrates the variational equations
//! ([`Variational`]) until the first N complete swings are known, locates every turning
//! point and zero crossing, computes the gait numbers with the same code as `limb gait`
//! ([`gait::gait_numbers`]) and differentiates them through the events that code selects:
//! the swing durations are differences of the selected (merged) turning-point times,
//! the amplitude the mean theta1 at the selected forward extremes, and so on. Merging
//! (docs/conventions.md "Gait numbers": same-side turning points merge into the farthest) is piecewise: the
//! gradient is that of the selected events, valid where the selection does not change.

use crate::gait::{
    self, GaitError, GaitEvents, GaitOptions, GaitReport, HalfPeriodDefinition, StepDefinition,
    Swing, TurningPoint,
};
use crate::integrate::variational::{Variational, DEFAULT_METHOD};
use crate::integrate::{
    integrate, Control, Event, EventDetector, IntegrationError, Method, Observer, Options, Stats,
    Step,
};
use crate::model::dynamics::{Dynamics, OdeSystem};

/// An event crossed (nearly) tangentially: dg/dx . f is zero or negligible against
/// |dg/dx| |f|, so its time does not depend smoothly on the initial state.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("event is not crossed transversally: dg/dx . f = {rate:e} (|dg/dx| |f| = {scale:e})")]
pub struct NotTransversal {
    /// dg/dx . f at the event (units of g per s).
    pub rate: f64,
    /// |dg/dx|_inf |f|_inf, the scale it was compared against.
    pub scale: f64,
}

/// Relative size of dg/dx . f below which an event counts as tangential.
const TRANSVERSALITY: f64 = 1e-10;

/// d t* / d x0 (length n, s per unit of each x0 component) of an event g(x) = 0 from
/// the gradient `dg_dx` of g (length n), the rate `f` = x'(t*) (length n) and the
/// sensitivity `s` = S(t*) (n x n row-major): -(dg/dx . S) / (dg/dx . f).
///
/// # Panics
/// If the lengths disagree (a programming error).
pub fn event_time_gradient(
    dg_dx: &[f64],
    f: &[f64],
    s: &[f64],
) -> Result<Vec<f64>, NotTransversal> {
    let n = dg_dx.len();
    assert!(
        f.len() == n && s.len() == n * n,
        "event_time_gradient: lengths"
    );
    let rate: f64 = dg_dx.iter().zip(f).map(|(a, b)| a * b).sum();
    let inf = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let scale = inf(dg_dx) * inf(f);
    if rate.abs() <= TRANSVERSALITY * scale || !rate.is_finite() {
        return Err(NotTransversal { rate, scale });
    }
    let mut out = vec![0.0; n];
    for (i, &gi) in dg_dx.iter().enumerate() {
        if gi != 0.0 {
            for (o, &sij) in out.iter_mut().zip(&s[i * n..(i + 1) * n]) {
                *o += gi * sij;
            }
        }
    }
    out.iter_mut().for_each(|v| *v /= -rate);
    Ok(out)
}

/// d x(t*) / d x0 = S(t*) + f (d t*/d x0)^T (n x n row-major) from the rate `f`, the
/// sensitivity `s` and the event-time gradient `dt` of [`event_time_gradient`].
///
/// # Panics
/// If the lengths disagree (a programming error).
pub fn state_gradient_at_event(f: &[f64], s: &[f64], dt: &[f64]) -> Vec<f64> {
    let n = f.len();
    assert!(
        s.len() == n * n && dt.len() == n,
        "state_gradient_at_event: lengths"
    );
    let mut out = s.to_vec();
    for i in 0..n {
        for j in 0..n {
            out[i * n + j] += f[i] * dt[j];
        }
    }
    out
}

/// A number and its gradient with respect to the initial state x0 = (q0, w0).
#[derive(Clone, Debug, PartialEq)]
pub struct WithGradient {
    /// The value (unit as named by the field holding it).
    pub value: f64,
    /// d value / d x0_j, j = 0..2N (value's unit per rad for the angles, per rad/s for
    /// the angular velocities).
    pub gradient: Vec<f64>,
}

/// One located event with its sensitivities.
#[derive(Clone, Debug, PartialEq)]
pub struct EventSensitivity {
    /// Time t* (s), refined by one Newton step on the dense output so that it is a
    /// smooth function of x0 to well below the event detector's bracket tolerance.
    pub t: f64,
    /// State x(t*) (rad, rad/s).
    pub x: Vec<f64>,
    /// d t* / d x0 (length n); NaN for an event crossed tangentially (which is an error
    /// only when the gait numbers use it).
    pub time_gradient: Vec<f64>,
    /// d x(t*) / d x0 (n x n row-major); NaN like `time_gradient`.
    pub state_gradient: Vec<f64>,
}

/// Which gait-number definitions to differentiate (see [`gait`]; the number of swings
/// is an argument of [`gait_sensitivities`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct GaitDefinitions {
    /// The reading of T1/2.
    pub half_period: HalfPeriodDefinition,
    /// The step-length definition.
    pub step: StepDefinition,
}

/// Integration settings of [`gait_sensitivities`].
#[derive(Clone, Debug, PartialEq)]
pub struct SensitivitySettings {
    /// The integrator for the augmented system ([`DEFAULT_METHOD`]: DOP853, 1e-10).
    pub method: Method,
    /// Integrator options.
    pub options: Options,
    /// Give up when the N swings are not complete by this time (s). Default 30 s, about
    /// 60 swings of a human leg.
    pub t_max: f64,
}

impl Default for SensitivitySettings {
    fn default() -> Self {
        SensitivitySettings {
            method: DEFAULT_METHOD,
            options: Options::default(),
            t_max: 30.0,
        }
    }
}

/// Why gait sensitivities could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SensitivityError {
    /// The initial state does not have 2N components.
    #[error("initial state has {found} components, the model needs {expected}")]
    DimensionMismatch {
        /// 2N.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// Gait numbers need a thigh and a shank (N >= 2).
    #[error("gait numbers need at least two segments, the model has {dof}")]
    UnsupportedDof {
        /// The model's N.
        dof: usize,
    },
    /// `swings` = 0, or a non-positive or non-finite `t_max`.
    #[error("invalid request: {0}")]
    InvalidRequest(&'static str),
    /// The integration failed.
    #[error("integration of the variational equations failed: {0}")]
    Integration(#[from] IntegrationError),
    /// The motion did not complete the swings (or zero crossings) asked for by `t_max`.
    #[error(
        "{swings_found} complete swings and {zero_crossings_found} zero crossings by t = {t_max} s; \
         {swings_needed} swings and {zero_crossings_needed} zero crossings are needed"
    )]
    TooFewSwings {
        /// Swings asked for.
        swings_needed: usize,
        /// Complete swings found.
        swings_found: usize,
        /// Zero crossings of theta1 needed (N + 1 for the zero-crossing T1/2, else 0).
        zero_crossings_needed: usize,
        /// Zero crossings found.
        zero_crossings_found: usize,
        /// The time limit (s).
        t_max: f64,
    },
    /// An event the gait numbers use is tangential, so they are not differentiable.
    #[error("the {what} at t = {t} s is not crossed transversally: {source}")]
    Grazing {
        /// `"turning point"` or `"zero crossing"`.
        what: &'static str,
        /// Its time (s).
        t: f64,
        /// The test that failed.
        source: NotTransversal,
    },
    /// The gait numbers themselves could not be computed.
    #[error(transparent)]
    Gait(#[from] GaitError),
    /// The events this module differentiates through are not those `gait_numbers`
    /// averaged (its selection rules changed): a bug, reported rather than hidden.
    #[error("internal: {quantity} = {ours} from the selected events, gait_numbers says {theirs}")]
    SelectionMismatch {
        /// Which gait number.
        quantity: &'static str,
        /// Our value.
        ours: f64,
        /// gait_numbers' value.
        theirs: f64,
    },
}

/// Gait numbers of the first N swings and their gradients with respect to x0.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitSensitivities {
    /// The full report of [`gait::gait_numbers`] on the located events (the numbers
    /// `limb gait --swings N` prints for this initial state).
    pub report: GaitReport,
    /// T1/2 (s).
    pub half_period_s: WithGradient,
    /// Cadence 1 / T1/2 (steps/s).
    pub cadence_steps_per_s: WithGradient,
    /// theta1,max: the mean forward extreme (rad).
    pub theta1_max_rad: WithGradient,
    /// Step length under the chosen definition (m).
    pub step_length_m: WithGradient,
    /// Speed = step length / T1/2 (m/s).
    pub speed_m_s: WithGradient,
    /// Every turning point (zero of omega1) located, in time order, before merging.
    pub turning_points: Vec<EventSensitivity>,
    /// Every zero crossing of theta1 located, in time order.
    pub zero_crossings: Vec<EventSensitivity>,
    /// Where the integration stopped (s).
    pub t_end: f64,
    /// Work of the integration (the augmented system has dimension 2N + 4N^2).
    pub stats: Stats,
}

/// Stops the integration once N swings (and, if needed, N + 1 zero crossings) are
/// complete by the rules of [`gait::swings`].
struct SwingCounter<'e> {
    detector: EventDetector<'e>,
    swings: usize,
    zero_crossings: usize,
    seen: usize,
}

/// Index of the turning-point event in the detector (the zero crossing is 1).
const TURNING: usize = 0;

impl SwingCounter<'_> {
    fn counts(&self) -> (usize, usize) {
        let mut tps = Vec::new();
        let mut zcs = Vec::new();
        for h in self.detector.hits() {
            match h.event {
                TURNING => tps.push(TurningPoint {
                    t: h.t,
                    theta1: h.x[0],
                    theta2: None,
                }),
                _ => zcs.push(h.t),
            }
        }
        (gait::swings(&tps, &zcs).len(), zcs.len())
    }
}

impl Observer for SwingCounter<'_> {
    fn start(&mut self, t0: f64, x0: &[f64]) -> Result<(), IntegrationError> {
        self.detector.start(t0, x0)
    }

    fn observe(&mut self, step: &Step<'_>) -> Control {
        let c = self.detector.observe(step);
        let hits = self.detector.hits().len();
        if hits != self.seen {
            self.seen = hits;
            let (sw, zc) = self.counts();
            if sw >= self.swings && zc >= self.zero_crossings {
                return c.earliest(Control::Stop);
            }
        }
        c
    }
}

/// The gait numbers of the first `swings` complete swings from x0 = (q0, w0) (rad,
/// rad/s) under `definitions`, with their gradients with respect to x0.
///
/// Integrates the state and its sensitivity from t = 0 until the swings are complete (or
/// `settings.t_max`), locates every turning point and zero crossing, refines each by a
/// Newton step, and differentiates through the events that [`gait::gait_numbers`]
/// selects (see the module documentation). The cost is one integration of a system of
/// dimension 2N + 4N^2 (20 for the two-segment leg).
pub fn gait_sensitivities<D: Dynamics>(
    model: &D,
    x0: &[f64],
    swings: usize,
    definitions: &GaitDefinitions,
    settings: &SensitivitySettings,
) -> Result<GaitSensitivities, SensitivityError> {
    let dof = model.dof();
    let n = 2 * dof;
    if dof < 2 {
        return Err(SensitivityError::UnsupportedDof { dof });
    }
    if x0.len() != n {
        return Err(SensitivityError::DimensionMismatch {
            expected: n,
            found: x0.len(),
        });
    }
    if swings == 0 {
        return Err(SensitivityError::InvalidRequest(
            "at least one swing is needed",
        ));
    }
    if !(settings.t_max.is_finite() && settings.t_max > 0.0) {
        return Err(SensitivityError::InvalidRequest(
            "t_max must be a finite time > 0 s",
        ));
    }
    let mut lengths = vec![0.0; dof];
    model.segment_lengths(&mut lengths);
    let (l1, l2) = (lengths[0], lengths[1]);

    let system = Variational::new(model);
    let zc_needed = match definitions.half_period {
        HalfPeriodDefinition::Swings => 0,
        HalfPeriodDefinition::ZeroCrossings => swings + 1,
    };
    let mut counter = SwingCounter {
        detector: EventDetector::new(vec![
            Event::zero_of(dof).named("turning point (omega1 = 0)"),
            Event::zero_of(0).named("zero crossing (theta1 = 0)"),
        ]),
        swings,
        zero_crossings: zc_needed,
        seen: 0,
    };
    let y0 = system.initial_state(x0);
    let out = integrate(
        &system,
        settings.method,
        0.0,
        &y0,
        settings.t_max,
        &settings.options,
        &mut counter,
    )?;

    // Refine and differentiate every event.
    let mut turning_points = Vec::new();
    let mut zero_crossings = Vec::new();
    let mut fy = vec![0.0; system.dim()];
    let mut dg = vec![0.0; n];
    let mut grazing = Vec::new();
    for hit in counter.detector.hits() {
        let (k, what, list) = match hit.event {
            TURNING => (dof, "turning point", &mut turning_points),
            _ => (0, "zero crossing", &mut zero_crossings),
        };
        let mut y = hit.x.clone();
        let mut t = hit.t;
        // One Newton step on g(x(t)) = x_k along the flow: the detector's bracket is
        // 1e-12 s wide, the step makes t* exact to the dense output's accuracy.
        system.rhs(t, &y, &mut fy);
        if fy[k] != 0.0 && fy[k].is_finite() {
            let dt = -y[k] / fy[k];
            t += dt;
            y.iter_mut().zip(&fy).for_each(|(yi, fi)| *yi += fi * dt);
            system.rhs(t, &y, &mut fy);
        }
        let (x, s) = system.split(&y);
        let f = &fy[..n];
        dg.iter_mut().for_each(|v| *v = 0.0);
        dg[k] = 1.0;
        // A tangential event is an error only if the gait numbers use it (checked
        // below); its gradients are NaN meanwhile.
        let (time_gradient, state_gradient) = match event_time_gradient(&dg, f, s) {
            Ok(dt) => {
                let dx = state_gradient_at_event(f, s, &dt);
                (dt, dx)
            }
            Err(source) => {
                grazing.push((what, t, source));
                (vec![f64::NAN; n], vec![f64::NAN; n * n])
            }
        };
        list.push(EventSensitivity {
            t,
            x: x.to_vec(),
            time_gradient,
            state_gradient,
        });
    }

    let events = GaitEvents {
        turning_points: turning_points
            .iter()
            .map(|e| TurningPoint {
                t: e.t,
                theta1: e.x[0],
                theta2: Some(e.x[1]),
            })
            .collect(),
        zero_crossings: zero_crossings.iter().map(|e| e.t).collect(),
    };
    let all_swings = gait::swings(&events.turning_points, &events.zero_crossings);
    if all_swings.len() < swings || events.zero_crossings.len() < zc_needed {
        return Err(SensitivityError::TooFewSwings {
            swings_needed: swings,
            swings_found: all_swings.len(),
            zero_crossings_needed: zc_needed,
            zero_crossings_found: events.zero_crossings.len(),
            t_max: settings.t_max,
        });
    }
    let options = GaitOptions {
        half_period: definitions.half_period,
        step: definitions.step,
        max_swings: Some(swings),
    };
    let report = gait::gait_numbers(&events, l1, l2, &options)?;

    let used: Vec<Swing> = all_swings.into_iter().take(swings).collect();
    let index_of = |tp: &TurningPoint| {
        // The swings hold copies of our turning points: times match exactly.
        events
            .turning_points
            .iter()
            .position(|p| p.t == tp.t)
            .expect("swing endpoints are located turning points")
    };
    // Every event the numbers below use must have a gradient.
    let mut used_events: Vec<&EventSensitivity> = Vec::new();
    for sw in &used {
        used_events.push(&turning_points[index_of(&sw.start)]);
        used_events.push(&turning_points[index_of(&sw.end)]);
    }
    if definitions.half_period == HalfPeriodDefinition::ZeroCrossings {
        used_events.extend(zero_crossings.iter().take(swings + 1));
    }
    if let Some(e) = used_events.iter().find(|e| e.time_gradient[0].is_nan()) {
        let &(what, t, source) = grazing
            .iter()
            .find(|g| g.1 == e.t)
            .expect("a NaN gradient comes from a recorded tangency");
        return Err(SensitivityError::Grazing { what, t, source });
    }
    let zeros = || vec![0.0; n];
    let axpy = |acc: &mut [f64], a: f64, v: &[f64]| {
        acc.iter_mut().zip(v).for_each(|(o, vi)| *o += a * vi);
    };
    let row = |e: &EventSensitivity, i: usize| e.state_gradient[i * n..(i + 1) * n].to_vec();

    // Half period: mean of the selected durations.
    let (half_period, d_half) = match definitions.half_period {
        HalfPeriodDefinition::Swings => {
            let mut g = zeros();
            let mut sum = 0.0;
            for sw in &used {
                let (a, b) = (
                    &turning_points[index_of(&sw.start)],
                    &turning_points[index_of(&sw.end)],
                );
                sum += b.t - a.t;
                axpy(&mut g, 1.0, &b.time_gradient);
                axpy(&mut g, -1.0, &a.time_gradient);
            }
            let m = used.len() as f64;
            g.iter_mut().for_each(|v| *v /= m);
            (sum / m, g)
        }
        HalfPeriodDefinition::ZeroCrossings => {
            let intervals = zero_crossings.len().saturating_sub(1).min(swings);
            let mut g = zeros();
            let mut sum = 0.0;
            for p in zero_crossings.windows(2).take(intervals) {
                sum += p[1].t - p[0].t;
                axpy(&mut g, 1.0, &p[1].time_gradient);
                axpy(&mut g, -1.0, &p[0].time_gradient);
            }
            let m = intervals as f64;
            g.iter_mut().for_each(|v| *v /= m);
            (sum / m, g)
        }
    };

    // Amplitude: mean theta1 at the distinct forward extremes of the swings used (the
    // rule of gait_numbers); d theta1(t*) / d x0 is row 0 of d x(t*) / d x0.
    let mut extremes: Vec<usize> = Vec::new();
    for sw in &used {
        for tp in [sw.start, sw.end] {
            let i = index_of(&tp);
            if tp.theta1 > 0.0 && extremes.last() != Some(&i) {
                extremes.push(i);
            }
        }
    }
    let mut d_amp = zeros();
    let mut amp = 0.0;
    for &i in &extremes {
        amp += turning_points[i].x[0];
        axpy(&mut d_amp, 1.0, &row(&turning_points[i], 0));
    }
    let m = extremes.len() as f64;
    amp /= m;
    d_amp.iter_mut().for_each(|v| *v /= m);

    // Step length.
    let (step, d_step) = match definitions.step {
        StepDefinition::Paper => {
            let s = gait::paper_step_length(l1, l2, amp);
            let k = (l1 + l2) * 2.0 * (2.0 * amp).cos();
            (s, d_amp.iter().map(|v| k * v).collect::<Vec<_>>())
        }
        StepDefinition::Chord | StepDefinition::Ankle => {
            let mut g = zeros();
            let mut sum = 0.0;
            for sw in &used {
                let ea = &turning_points[index_of(&sw.start)];
                let eb = &turning_points[index_of(&sw.end)];
                // Ankle position and its gradient at each end.
                let ankle = |e: &EventSensitivity| {
                    let (t1, t2) = (e.x[0], e.x[1]);
                    let (r1, r2) = (row(e, 0), row(e, 1));
                    let pos = gait::ankle_position(l1, l2, t1, t2);
                    let dxp: Vec<f64> = (0..n)
                        .map(|j| l1 * t1.cos() * r1[j] + l2 * t2.cos() * r2[j])
                        .collect();
                    let dyp: Vec<f64> = (0..n)
                        .map(|j| l1 * t1.sin() * r1[j] + l2 * t2.sin() * r2[j])
                        .collect();
                    (pos, dxp, dyp)
                };
                let ((xa, ya), dxa, dya) = ankle(ea);
                let ((xb, yb), dxb, dyb) = ankle(eb);
                let (dx, dy) = (xb - xa, yb - ya);
                if definitions.step == StepDefinition::Chord {
                    let c = dx.hypot(dy);
                    sum += c;
                    for j in 0..n {
                        g[j] += (dx * (dxb[j] - dxa[j]) + dy * (dyb[j] - dya[j])) / c;
                    }
                } else {
                    sum += dx.abs();
                    let sign = dx.signum();
                    for j in 0..n {
                        g[j] += sign * (dxb[j] - dxa[j]);
                    }
                }
            }
            let m = used.len() as f64;
            g.iter_mut().for_each(|v| *v /= m);
            (sum / m, g)
        }
    };

    for (quantity, ours, theirs) in [
        ("half period", half_period, report.half_period_s),
        ("theta1,max", amp, report.theta1_max_rad),
        ("step length", step, report.step_length_m),
    ] {
        let agree = (ours - theirs).abs() <= 1e-12 * theirs.abs().max(1e-300);
        if !agree {
            return Err(SensitivityError::SelectionMismatch {
                quantity,
                ours,
                theirs,
            });
        }
    }

    let cadence = 1.0 / half_period;
    let d_cadence: Vec<f64> = d_half.iter().map(|v| -v * cadence * cadence).collect();
    let d_speed: Vec<f64> = d_step
        .iter()
        .zip(&d_half)
        .map(|(ds, dh)| ds / half_period - step * dh / (half_period * half_period))
        .collect();

    Ok(GaitSensitivities {
        half_period_s: WithGradient {
            value: report.half_period_s,
            gradient: d_half,
        },
        cadence_steps_per_s: WithGradient {
            value: report.cadence_steps_per_s,
            gradient: d_cadence,
        },
        theta1_max_rad: WithGradient {
            value: report.theta1_max_rad,
            gradient: d_amp,
        },
        step_length_m: WithGradient {
            value: report.step_length_m,
            gradient: d_step,
        },
        speed_m_s: WithGradient {
            value: report.speed_m_s,
            gradient: d_speed,
        },
        report,
        turning_points,
        zero_crossings,
        t_end: out.t,
        stats: out.stats,
    })
}
