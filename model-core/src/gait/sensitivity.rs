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
    integrate, Control, Event, EventDetector, EventHit, IntegrationError, Method, Observer,
    Options, Outcome, Stats, Step,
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
    /// Control the local error on the 2N state components only (default `true`): the
    /// integration runs with [`Options::error_components`] = 2N, so the state takes
    /// exactly the steps of a plain run at the same tolerance, and the sensitivities
    /// ride along. About a fifth fewer steps than with S in the norm on the leg; the
    /// sensitivities still agree with finite differences of the gait numbers to 1e-6
    /// relative (`model-core/tests/suite/fit_error_norm.rs`). `false` keeps all 2N + 4N^2
    /// components in the norm (or whatever `options.error_components` says).
    pub error_on_state_only: bool,
}

impl Default for SensitivitySettings {
    fn default() -> Self {
        SensitivitySettings {
            method: DEFAULT_METHOD,
            options: Options::default(),
            t_max: 30.0,
            error_on_state_only: true,
        }
    }
}

impl SensitivitySettings {
    /// The integrator options of a run of `system`: [`SensitivitySettings::options`],
    /// with the error norm restricted to the state when
    /// [`SensitivitySettings::error_on_state_only`] is set.
    pub fn options_for<D: Dynamics>(&self, system: &Variational<D>) -> Options {
        let mut options = self.options.clone();
        if self.error_on_state_only {
            options.error_components = Some(system.state_dim());
        }
        options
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
/// dimension 2N + 4N^2 (20 for the two-segment leg), by default with the error
/// controlled on the 2N state components ([`SensitivitySettings::error_on_state_only`]).
pub fn gait_sensitivities<D: Dynamics>(
    model: &D,
    x0: &[f64],
    swings: usize,
    definitions: &GaitDefinitions,
    settings: &SensitivitySettings,
) -> Result<GaitSensitivities, SensitivityError> {
    if model.dof() < 2 {
        return Err(SensitivityError::UnsupportedDof { dof: model.dof() });
    }
    chain_gait_sensitivities(model, x0, swings, definitions, Some(2), settings)
}

/// [`gait_sensitivities`] on a chain of any length (issue 22), with the leg of a step
/// ending at the proximal joint of segment `leg_segments` (0-based; the step point),
/// `None` for the distal end of the last segment: the paper's step is L_leg sin(2
/// theta1,max) with L_leg the summed length of the first `leg_segments` segments, the
/// chord and ankle steps follow the step point ([`gait::step_point_position`]).
/// `gait_sensitivities` is this with `Some(2)`, the ankle of the paper's leg.
pub fn chain_gait_sensitivities<D: Dynamics>(
    model: &D,
    x0: &[f64],
    swings: usize,
    definitions: &GaitDefinitions,
    leg_segments: Option<usize>,
    settings: &SensitivitySettings,
) -> Result<GaitSensitivities, SensitivityError> {
    check_request(model, x0, swings, settings)?;
    let dof = model.dof();
    let n = 2 * dof;
    let k = leg_segments.unwrap_or(dof);
    if !(1..=dof).contains(&k) {
        return Err(SensitivityError::InvalidRequest(
            "the step point must end 1 to N segments of the chain",
        ));
    }
    let mut lengths = vec![0.0; dof];
    model.segment_lengths(&mut lengths);
    lengths.truncate(k);

    let system = Variational::new(model);
    let zc_needed = match definitions.half_period {
        HalfPeriodDefinition::Swings => 0,
        HalfPeriodDefinition::ZeroCrossings => swings + 1,
    };
    let (out, hits) = integrate_until_swings(&system, x0, swings, zc_needed, settings)?;
    let located = refine_events(&system, &hits, dof);

    let events = located.gait_events();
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
    let step_points = located.step_points(&lengths);
    let leg = gait::StepLeg {
        lengths_m: &lengths,
        step_points_m: Some(&step_points),
    };
    let report = gait::chain_gait_numbers(&events, &leg, &options)?;

    let used = UsedSwings::new(&events, all_swings.into_iter().take(swings));
    located.check_used_gradients(&used, definitions, swings)?;
    let d = Differentiate {
        n,
        leg: &lengths,
        turning_points: &located.turning_points,
        zero_crossings: &located.zero_crossings,
        used: &used,
    };
    let (half_period, d_half) = match definitions.half_period {
        HalfPeriodDefinition::Swings => d.half_period_from_swings(),
        HalfPeriodDefinition::ZeroCrossings => d.half_period_from_zero_crossings(swings),
    };
    let (amp, d_amp) = d.amplitude();
    let (step, d_step) = match definitions.step {
        StepDefinition::Paper => d.paper_step(amp, &d_amp),
        StepDefinition::Chord | StepDefinition::Ankle => d.ankle_step(definitions.step),
    };
    check_same_selection(&report, half_period, amp, step)?;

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
        turning_points: located.turning_points,
        zero_crossings: located.zero_crossings,
        t_end: out.t,
        stats: out.stats,
    })
}

/// Refuses models, states and requests the sensitivities cannot take.
fn check_request<D: Dynamics>(
    model: &D,
    x0: &[f64],
    swings: usize,
    settings: &SensitivitySettings,
) -> Result<(), SensitivityError> {
    let dof = model.dof();
    let n = 2 * dof;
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
    Ok(())
}

/// Integrates the state and its sensitivity from t = 0 until `swings` swings and
/// `zero_crossings` zero crossings are complete (or `settings.t_max`); returns the
/// outcome and the located turning points and zero crossings in time order.
fn integrate_until_swings<D: Dynamics>(
    system: &Variational<D>,
    x0: &[f64],
    swings: usize,
    zero_crossings: usize,
    settings: &SensitivitySettings,
) -> Result<(Outcome, Vec<EventHit>), SensitivityError> {
    let dof = x0.len() / 2;
    let mut counter = SwingCounter {
        detector: EventDetector::new(vec![
            Event::zero_of(dof).named("turning point (omega1 = 0)"),
            Event::zero_of(0).named("zero crossing (theta1 = 0)"),
        ]),
        swings,
        zero_crossings,
        seen: 0,
    };
    let y0 = system.initial_state(x0);
    let out = integrate(
        system,
        settings.method,
        0.0,
        &y0,
        settings.t_max,
        &settings.options_for(system),
        &mut counter,
    )?;
    Ok((out, counter.detector.take_hits()))
}

/// The located events, refined and differentiated, with the tangential ones noted.
struct LocatedEvents {
    turning_points: Vec<EventSensitivity>,
    zero_crossings: Vec<EventSensitivity>,
    /// Events crossed tangentially: what, time (s), why; their gradients are NaN.
    grazing: Vec<(&'static str, f64, NotTransversal)>,
}

/// Refines every hit by one Newton step along the flow and differentiates it (module
/// notes, formulas (1)).
fn refine_events<D: Dynamics>(
    system: &Variational<D>,
    hits: &[EventHit],
    dof: usize,
) -> LocatedEvents {
    let n = 2 * dof;
    let mut located = LocatedEvents {
        turning_points: Vec::new(),
        zero_crossings: Vec::new(),
        grazing: Vec::new(),
    };
    let mut fy = vec![0.0; system.dim()];
    let mut dg = vec![0.0; n];
    for hit in hits {
        let (k, what, list) = match hit.event {
            TURNING => (dof, "turning point", &mut located.turning_points),
            _ => (0, "zero crossing", &mut located.zero_crossings),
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
        // later); its gradients are NaN meanwhile.
        let (time_gradient, state_gradient) = match event_time_gradient(&dg, f, s) {
            Ok(dt) => {
                let dx = state_gradient_at_event(f, s, &dt);
                (dt, dx)
            }
            Err(source) => {
                located.grazing.push((what, t, source));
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
    located
}

impl LocatedEvents {
    /// The inputs of [`gait::gait_numbers`].
    fn gait_events(&self) -> GaitEvents {
        GaitEvents {
            turning_points: self
                .turning_points
                .iter()
                .map(|e| TurningPoint {
                    t: e.t,
                    theta1: e.x[0],
                    // x = (q, w): a second angle only on a chain of two or more.
                    theta2: (e.x.len() >= 4).then(|| e.x[1]),
                })
                .collect(),
            zero_crossings: self.zero_crossings.iter().map(|e| e.t).collect(),
        }
    }

    /// The step point's position (m) at each turning point, for a leg of `lengths`.
    fn step_points(&self, lengths: &[f64]) -> Vec<(f64, f64)> {
        self.turning_points
            .iter()
            .map(|e| gait::step_point_position(lengths, &e.x))
            .collect()
    }

    /// Every event the gait numbers use must have a gradient: a tangential one is an
    /// error.
    fn check_used_gradients(
        &self,
        used: &UsedSwings,
        definitions: &GaitDefinitions,
        swings: usize,
    ) -> Result<(), SensitivityError> {
        let mut used_events: Vec<&EventSensitivity> = Vec::new();
        for &(a, b) in &used.ends {
            used_events.push(&self.turning_points[a]);
            used_events.push(&self.turning_points[b]);
        }
        if definitions.half_period == HalfPeriodDefinition::ZeroCrossings {
            used_events.extend(self.zero_crossings.iter().take(swings + 1));
        }
        if let Some(e) = used_events.iter().find(|e| e.time_gradient[0].is_nan()) {
            let &(what, t, source) = self
                .grazing
                .iter()
                .find(|g| g.1 == e.t)
                .expect("a NaN gradient comes from a recorded tangency");
            return Err(SensitivityError::Grazing { what, t, source });
        }
        Ok(())
    }
}

/// The swings the gait numbers use, as indices of their start and end turning points.
struct UsedSwings {
    /// (start, end) indices into the located turning points.
    ends: Vec<(usize, usize)>,
    /// The swings' end points, for the sign of theta1 at each.
    swings: Vec<Swing>,
}

impl UsedSwings {
    fn new(events: &GaitEvents, used: impl Iterator<Item = Swing>) -> Self {
        let index_of = |tp: &TurningPoint| {
            // The swings hold copies of our turning points: times match exactly.
            events
                .turning_points
                .iter()
                .position(|p| p.t == tp.t)
                .expect("swing endpoints are located turning points")
        };
        let swings: Vec<Swing> = used.collect();
        let ends = swings
            .iter()
            .map(|sw| (index_of(&sw.start), index_of(&sw.end)))
            .collect();
        UsedSwings { ends, swings }
    }
}

/// Gradients of the gait numbers through the selected events; each is a mean over the
/// swings used and returns (value, d value / d x0).
struct Differentiate<'a> {
    /// State dimension 2N.
    n: usize,
    /// Lengths of the segments above the step point (m), proximal first.
    leg: &'a [f64],
    turning_points: &'a [EventSensitivity],
    zero_crossings: &'a [EventSensitivity],
    used: &'a UsedSwings,
}

fn axpy(acc: &mut [f64], a: f64, v: &[f64]) {
    acc.iter_mut().zip(v).for_each(|(o, vi)| *o += a * vi);
}

impl Differentiate<'_> {
    /// Row i of d x(t*) / d x0 at event e.
    fn row(&self, e: &EventSensitivity, i: usize) -> Vec<f64> {
        let n = self.n;
        e.state_gradient[i * n..(i + 1) * n].to_vec()
    }

    /// T1/2 (s) as the mean duration of the swings used.
    fn half_period_from_swings(&self) -> (f64, Vec<f64>) {
        let mut g = vec![0.0; self.n];
        let mut sum = 0.0;
        for &(a, b) in &self.used.ends {
            let (a, b) = (&self.turning_points[a], &self.turning_points[b]);
            sum += b.t - a.t;
            axpy(&mut g, 1.0, &b.time_gradient);
            axpy(&mut g, -1.0, &a.time_gradient);
        }
        let m = self.used.ends.len() as f64;
        g.iter_mut().for_each(|v| *v /= m);
        (sum / m, g)
    }

    /// T1/2 (s) as the mean interval between the first `swings` + 1 zero crossings.
    fn half_period_from_zero_crossings(&self, swings: usize) -> (f64, Vec<f64>) {
        let zc = self.zero_crossings;
        let intervals = zc.len().saturating_sub(1).min(swings);
        let mut g = vec![0.0; self.n];
        let mut sum = 0.0;
        for p in zc.windows(2).take(intervals) {
            sum += p[1].t - p[0].t;
            axpy(&mut g, 1.0, &p[1].time_gradient);
            axpy(&mut g, -1.0, &p[0].time_gradient);
        }
        let m = intervals as f64;
        g.iter_mut().for_each(|v| *v /= m);
        (sum / m, g)
    }

    /// theta1,max (rad): the mean theta1 at the distinct forward extremes of the swings
    /// used (the rule of gait_numbers); d theta1(t*) / d x0 is row 0 of d x(t*) / d x0.
    fn amplitude(&self) -> (f64, Vec<f64>) {
        let mut extremes: Vec<usize> = Vec::new();
        for (sw, &(a, b)) in self.used.swings.iter().zip(&self.used.ends) {
            for (tp, i) in [(sw.start, a), (sw.end, b)] {
                if tp.theta1 > 0.0 && extremes.last() != Some(&i) {
                    extremes.push(i);
                }
            }
        }
        let mut d_amp = vec![0.0; self.n];
        let mut amp = 0.0;
        for &i in &extremes {
            amp += self.turning_points[i].x[0];
            axpy(&mut d_amp, 1.0, &self.row(&self.turning_points[i], 0));
        }
        let m = extremes.len() as f64;
        amp /= m;
        d_amp.iter_mut().for_each(|v| *v /= m);
        (amp, d_amp)
    }

    /// The paper's step length L_leg sin(2 A) (m) from the amplitude `amp` (rad) and
    /// its gradient.
    fn paper_step(&self, amp: f64, d_amp: &[f64]) -> (f64, Vec<f64>) {
        let leg_m: f64 = self.leg.iter().sum();
        let s = leg_m * (2.0 * amp).sin();
        let k = leg_m * 2.0 * (2.0 * amp).cos();
        (s, d_amp.iter().map(|v| k * v).collect())
    }

    /// The step point's position (m) at event e and the gradients of its x and y:
    /// d/dx0 sum_k L_k (sin theta_k, -cos theta_k) = sum_k L_k (cos, sin)(theta_k) row_k.
    fn ankle(&self, e: &EventSensitivity) -> ((f64, f64), Vec<f64>, Vec<f64>) {
        let rows: Vec<Vec<f64>> = (0..self.leg.len()).map(|k| self.row(e, k)).collect();
        let pos = gait::step_point_position(self.leg, &e.x);
        let along = |f: fn(f64) -> f64, j: usize| {
            self.leg
                .iter()
                .zip(&rows)
                .enumerate()
                .fold(0.0, |acc, (k, (l, r))| acc + l * f(e.x[k]) * r[j])
        };
        let dxp: Vec<f64> = (0..self.n).map(|j| along(f64::cos, j)).collect();
        let dyp: Vec<f64> = (0..self.n).map(|j| along(f64::sin, j)).collect();
        (pos, dxp, dyp)
    }

    /// The mean step length (m) by the ankle's chord or its horizontal travel between
    /// the ends of each swing used.
    fn ankle_step(&self, definition: StepDefinition) -> (f64, Vec<f64>) {
        let n = self.n;
        let mut g = vec![0.0; n];
        let mut sum = 0.0;
        for &(a, b) in &self.used.ends {
            let ((xa, ya), dxa, dya) = self.ankle(&self.turning_points[a]);
            let ((xb, yb), dxb, dyb) = self.ankle(&self.turning_points[b]);
            let (dx, dy) = (xb - xa, yb - ya);
            if definition == StepDefinition::Chord {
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
        let m = self.used.ends.len() as f64;
        g.iter_mut().for_each(|v| *v /= m);
        (sum / m, g)
    }
}

/// The numbers differentiated here must be those [`gait::gait_numbers`] reported, to
/// 1e-12 relative: otherwise the two selected different events.
fn check_same_selection(
    report: &GaitReport,
    half_period: f64,
    amp: f64,
    step: f64,
) -> Result<(), SensitivityError> {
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
    Ok(())
}
