//! The run's accumulators, shared by its phases: the sample sink and progress, the
//! energy check, and the lists of located events.

use super::TurningPoint;
use crate::integrate::Control;
use crate::model::dynamics::Dynamics;

use super::energy::EnergyTracker;
use super::output::ProgressTracker;
use super::phase::Phase;
use super::{
    knee_impact, KneeCrossing, KneePolicy, LockEvent, LockedLeg, ProgressHook, SampleRow,
    SampleSink, SimulationOptions, SinkError, UnlockEvent,
};

/// What a run has collected so far; `'o` is the lifetime of the caller's sink and
/// progress hook.
pub(super) struct Recorder<'o> {
    /// Segments N of the model.
    pub(super) n: usize,
    /// Requested end time (s).
    pub(super) t_end: f64,
    pub(super) policy: KneePolicy,
    sink: Option<&'o mut dyn SampleSink>,
    /// Sampling interval (s).
    pub(super) dt: Option<f64>,
    /// Index k of the next grid time k dt to sample.
    pub(super) next_sample: u64,
    /// The first failure of the sink, with the time of its sample (s).
    pub(super) sink_error: Option<(f64, SinkError)>,
    pub(super) progress: ProgressTracker<'o>,
    pub(super) energy: EnergyTracker,
    pub(super) turning_points: Vec<TurningPoint>,
    pub(super) zero_crossings: Vec<f64>,
    pub(super) knee_crossings: Vec<KneeCrossing>,
    pub(super) locks: Vec<LockEvent>,
    pub(super) unlocks: Vec<UnlockEvent>,
    /// Scratch full state (q, w).
    pub(super) full: Vec<f64>,
}

impl<'o> Recorder<'o> {
    /// An empty record of a run of an `n`-segment model to `t_end` (s) that starts with
    /// energy `h0` (J).
    pub(super) fn new(
        n: usize,
        t_end: f64,
        h0: f64,
        options: &SimulationOptions,
        sink: Option<&'o mut dyn SampleSink>,
        progress: Option<ProgressHook<'o>>,
    ) -> Self {
        Recorder {
            n,
            t_end,
            policy: options.knee,
            sink,
            dt: options.sample_interval,
            next_sample: 0,
            sink_error: None,
            progress: ProgressTracker::new(
                progress,
                options.progress_delay,
                options.progress_interval,
            ),
            energy: EnergyTracker::new(h0),
            turning_points: Vec::new(),
            zero_crossings: Vec::new(),
            knee_crossings: Vec::new(),
            locks: Vec::new(),
            unlocks: Vec::new(),
            full: vec![0.0; 2 * n],
        }
    }
}

impl Recorder<'_> {
    /// Sends the sample at `t` (s) with full state `x` to the sink; energy checked.
    pub(super) fn send<D: Dynamics + ?Sized>(&mut self, model: &D, t: f64, x: &[f64]) -> Control {
        let n = self.n;
        let h = model.energy(&x[..n], &x[n..]);
        self.energy.check(h);
        let Some(sink) = self.sink.as_mut() else {
            return Control::Continue;
        };
        let row = SampleRow {
            t,
            q: &x[..n],
            w: &x[n..],
            energy: h,
        };
        match sink.sample(&row) {
            Ok(()) => Control::Continue,
            Err(e) => {
                self.sink_error = Some((t, e));
                Control::Stop
            }
        }
    }

    /// Samples a run of zero length: the grid point t = 0 only.
    pub(super) fn emit_point<D: Dynamics + ?Sized>(&mut self, model: &D, t: f64, x: &[f64]) {
        if self.dt.is_some() && self.next_sample == 0 {
            self.next_sample = 1;
            self.send(model, t, x);
        }
    }

    /// The knee stop acts at time `t` on the free state `x`: the inelastic impact, then
    /// the locked leg if the stop holds, or the free leg again (knee straight, velocities
    /// equal) if it would have to pull.
    pub(super) fn lock<D: Dynamics + ?Sized>(&mut self, model: &D, t: f64, x: &[f64]) -> Phase {
        let impact = knee_impact(model, x);
        let after = LockedLeg::new(model).map_or(f64::NAN, |l| {
            l.knee_moment(impact.theta, impact.omega_after)
        });
        let lost = impact.energy_lost();
        self.energy.impact(lost, impact.energy_after);
        if impact.omega_before[0] * impact.omega_after < 0.0 {
            // The jump reverses the thigh: a (non-smooth) turning point.
            self.turning_points.push(TurningPoint {
                t,
                theta1: impact.theta,
                theta2: Some(impact.theta),
            });
        }
        self.locks.push(LockEvent {
            t_s: t,
            impact,
            energy_lost_j: lost,
            knee_moment_after_n_m: after,
        });
        let locked = Phase::locked(vec![impact.theta, impact.omega_after]);
        if after > 0.0 {
            locked
        } else {
            self.unlocks.push(UnlockEvent {
                t_s: t,
                theta_rad: impact.theta,
                omega_rad_s: impact.omega_after,
                knee_moment_n_m: after,
                immediate: true,
            });
            Phase::free(locked.full_state())
        }
    }
}
