//! The run's accumulators, shared by its phases: the sample sink and progress, the
//! energy check, and the lists of located events.

use super::TurningPoint;
use crate::integrate::Control;

use super::energy::EnergyTracker;
use super::joints::{JointLockEvent, JointStop, JointUnlockEvent};
use super::output::ProgressTracker;
use super::phase::Phase;
use super::system::RunModel;
use super::{
    knee_impact, KneeCrossing, KneePolicy, LockEvent, ProgressHook, SampleRow, SampleSink,
    SimulationOptions, SinkError, UnlockEvent,
};
use crate::model::dynamics::Dynamics;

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
    /// The time (s) of the first state whose energy is NaN or infinite: the run
    /// diverged and is stopped with an error there.
    pub(super) non_finite_energy: Option<f64>,
    pub(super) progress: ProgressTracker<'o>,
    pub(super) energy: EnergyTracker,
    pub(super) turning_points: Vec<TurningPoint>,
    pub(super) zero_crossings: Vec<f64>,
    pub(super) knee_crossings: Vec<KneeCrossing>,
    pub(super) locks: Vec<LockEvent>,
    pub(super) unlocks: Vec<UnlockEvent>,
    /// The stop of each joint, if it has one.
    pub(super) stops: Vec<Option<JointStop>>,
    pub(super) joint_locks: Vec<JointLockEvent>,
    pub(super) joint_unlocks: Vec<JointUnlockEvent>,
    /// Scratch full state (q, w, W): W the joints' work in a run with elements.
    pub(super) full: Vec<f64>,
    /// Scratch joint torques (N m), one per work component.
    torque: Vec<f64>,
}

impl<'o> Recorder<'o> {
    /// An empty record of a run of an `n`-segment model with `joints` work components
    /// to `t_end` (s) that starts with energy `h0` (J).
    pub(super) fn new(
        n: usize,
        joints: usize,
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
            non_finite_energy: None,
            progress: ProgressTracker::new(
                progress,
                options.progress_delay,
                options.progress_interval,
            ),
            energy: EnergyTracker::new(h0, joints > 0),
            turning_points: Vec::new(),
            zero_crossings: Vec::new(),
            knee_crossings: Vec::new(),
            locks: Vec::new(),
            unlocks: Vec::new(),
            stops: (0..n)
                .map(|j| options.stops.iter().find(|s| s.joint == j).copied())
                .collect(),
            joint_locks: Vec::new(),
            joint_unlocks: Vec::new(),
            full: vec![0.0; 2 * n + joints],
            torque: vec![0.0; joints],
        }
    }
}

impl Recorder<'_> {
    /// Checks the energy balance at time `t` (s), full state `x` = (q, w, W); returns
    /// H (J). A non-finite H is remembered in `non_finite_energy` (its first time).
    pub(super) fn check_energy<R: RunModel + ?Sized>(
        &mut self,
        model: &R,
        t: f64,
        x: &[f64],
    ) -> f64 {
        let n = self.n;
        let h = model.model().energy(&x[..n], &x[n..2 * n]);
        if !h.is_finite() && self.non_finite_energy.is_none() {
            self.non_finite_energy = Some(t);
        }
        self.energy.check(h, work_done(x, n));
        h
    }

    /// Sends the sample at `t` (s) with full state `x` = (q, w, W) to the sink; energy
    /// checked.
    pub(super) fn send<R: RunModel + ?Sized>(&mut self, model: &R, t: f64, x: &[f64]) -> Control {
        let n = self.n;
        let h = self.check_energy(model, t, x);
        if !h.is_finite() {
            // A diverged state is not a sample: the run stops with an error instead.
            return Control::Stop;
        }
        let Some(sink) = self.sink.as_mut() else {
            return Control::Continue;
        };
        model.joint_torques(t, x, &mut self.torque);
        let row = SampleRow {
            t,
            q: &x[..n],
            w: &x[n..2 * n],
            energy: h,
            torque: &self.torque,
            work: &x[2 * n..],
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
    pub(super) fn emit_point<R: RunModel + ?Sized>(&mut self, model: &R, t: f64, x: &[f64]) {
        if self.dt.is_some() && self.next_sample == 0 {
            self.next_sample = 1;
            self.send(model, t, x);
        }
    }

    /// The knee stop acts at time `t` on the free state `x` = (q, w, W): the inelastic
    /// impact, then the locked leg if the stop holds, or the free leg again (knee
    /// straight, velocities equal) if it would have to pull. The joints' work is
    /// continuous through the impact (finite torques, no time).
    pub(super) fn lock<R: RunModel + ?Sized>(&mut self, model: &R, t: f64, x: &[f64]) -> Phase {
        let impact = knee_impact(model.model(), x);
        let after = model.knee_moment(t, impact.theta, impact.omega_after);
        let lost = impact.energy_lost();
        let work = &x[2 * self.n..];
        self.energy
            .impact(lost, impact.energy_after, work_done(x, self.n));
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
        let mut state = vec![impact.theta, impact.omega_after];
        state.extend_from_slice(work);
        let locked = Phase::locked(state);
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

/// The joints' total work (J) in the full state `x` = (q, w, W) of an `n`-segment
/// chain: the sum of W; 0 without joint elements.
pub(super) fn work_done(x: &[f64], n: usize) -> f64 {
    x[2 * n..].iter().fold(0.0, |total, w| total + w)
}
