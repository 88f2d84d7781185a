//! What a run with joint stops does at their events: the start (a joint at a bound and
//! about to leave its range locks, or ends the run, at t = 0), a plastic lock, an
//! unlock, and the unlocks that follow an impact at once. The mechanics are in
//! [`joints`](super::joints); the phases in `phase`.

use super::joints::{plastic_impact, relative_angle, JointLockEvent, JointUnlockEvent, Locks};
use super::phase::{Phase, PhaseKind};
use super::recorder::{work_done, Recorder};
use super::system::{constrained_state, RunModel};
use super::{RunEnd, StopAction, TurningPoint};

impl Recorder<'_> {
    /// The bound (rad) each joint of `locks` is held at; NaN for free joints.
    fn bounds(&self, locks: Locks) -> Vec<f64> {
        (0..self.n)
            .map(|j| match (&self.stops[j], locks.has(j)) {
                (Some(s), true) => s.bound(locks.at_upper(j)),
                _ => f64::NAN,
            })
            .collect()
    }

    /// Joint `joint` reaches its upper (`upper`) or lower bound at `t` (s) in the full
    /// state `x` = (q, w, W) with the joints of `locks` held: the plastic impact into
    /// `locks` + `joint`, then the phase of the joints that hold (see
    /// [`Recorder::settle`]). The joints' work is continuous through the impact.
    pub(super) fn lock_joint<R: RunModel + ?Sized>(
        &mut self,
        model: &R,
        t: f64,
        x: &[f64],
        locks: Locks,
        joint: usize,
        upper: bool,
    ) -> Phase {
        let n = self.n;
        let after = locks.with(joint, upper);
        let bounds = self.bounds(after);
        let impact = plastic_impact(model.model(), x, after, &bounds);
        let work = &x[2 * n..];
        self.energy.impact(
            impact.energy_lost_j(),
            impact.energy_after_j,
            work_done(x, n),
        );
        let (w1_before, w1_after) = (impact.omega_before_rad_s[0], impact.omega_after_rad_s[0]);
        if w1_before * w1_after < 0.0 {
            // The jump reverses the thigh: a (non-smooth) turning point.
            self.turning_points.push(TurningPoint {
                t,
                theta1: impact.theta_after_rad[0],
                theta2: (n >= 2).then(|| impact.theta_after_rad[1]),
            });
        }
        let mut state = impact.theta_after_rad.clone();
        state.extend_from_slice(&impact.omega_after_rad_s);
        state.extend_from_slice(work);
        self.joint_locks.push(JointLockEvent {
            t_s: t,
            joint,
            upper,
            bound_rad: bounds[joint],
            locked_after: after.joints(n),
            impact,
        });
        let held = self.settle(model, t, &state, after);
        Phase::chain(held, state)
    }

    /// The holding moment of locked joint `joint` fell through zero at `t` (s), full
    /// state `x`: it unlocks, and so do any others that no longer hold.
    pub(super) fn release_joint<R: RunModel + ?Sized>(
        &mut self,
        model: &R,
        t: f64,
        x: &[f64],
        locks: Locks,
        joint: usize,
    ) -> Phase {
        let moment = self.holding_moments(model, t, x, locks)[joint];
        self.unlocked(t, joint, moment, x, false);
        let held = self.settle(model, t, x, locks.without(joint));
        Phase::chain(held, x.to_vec())
    }

    /// Records the unlock of `joint` at `t` (s) with holding moment `moment` (N m) in
    /// the full state `x`; `immediate` at the instant of an impact.
    fn unlocked(&mut self, t: f64, joint: usize, moment: f64, x: &[f64], immediate: bool) {
        self.joint_unlocks.push(JointUnlockEvent {
            t_s: t,
            joint,
            holding_moment_n_m: moment,
            state: x[..2 * self.n].to_vec(),
            immediate,
        });
    }

    /// The holding moment (N m) of each joint of `locks` at `t` (s), full state `x`;
    /// +inf for free joints and welds (they never unlock).
    fn holding_moments<R: RunModel + ?Sized>(
        &self,
        model: &R,
        t: f64,
        x: &[f64],
        locks: Locks,
    ) -> Vec<f64> {
        let n = self.n;
        let (mut acc, mut lambda) = (vec![0.0; n], vec![0.0; n]);
        constrained_state(model, t, x, locks, &mut acc, Some(&mut lambda));
        (0..n)
            .map(|j| match &self.stops[j] {
                Some(s) if locks.has(j) && !s.is_weld() => {
                    super::joints::holding_moment(lambda[j], locks, j)
                }
                _ => f64::INFINITY,
            })
            .collect()
    }

    /// The joints of `locks` that hold at `t` (s), full state `x`: while some holding
    /// moment is <= 0 the joint with the most negative one unlocks (recorded as
    /// immediate), and the others' moments are recomputed without it.
    fn settle<R: RunModel + ?Sized>(
        &mut self,
        model: &R,
        t: f64,
        x: &[f64],
        mut locks: Locks,
    ) -> Locks {
        while !locks.is_empty() {
            let moments = self.holding_moments(model, t, x, locks);
            let (j, &mu) = moments
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .expect("a chain has a segment");
            if mu > 0.0 {
                break;
            }
            self.unlocked(t, j, mu, x, true);
            locks = locks.without(j);
        }
        locks
    }

    /// The first phase of a run with joint stops from the full state `x0` at t = 0, or
    /// how the run ends there: each `lock` joint at a bound and about to leave its range
    /// locks (proximal first, each impact seen by the next), then a `stop` joint at a
    /// bound and about to leave ends the run at t = 0.
    pub(super) fn start_chain<R: RunModel + ?Sized>(
        &mut self,
        model: &R,
        x0: &[f64],
    ) -> Result<Phase, RunEnd> {
        let mut phase = Phase::chain(Locks::default(), x0.to_vec());
        for action in [StopAction::Lock, StopAction::Stop] {
            for j in 0..self.n {
                let Some(stop) = self.stops[j] else { continue };
                let locks = match phase.kind {
                    PhaseKind::Chain(l) => l,
                    _ => Locks::default(),
                };
                if stop.action != action || locks.has(j) {
                    continue;
                }
                let Some(upper) = self.leaving(model, &phase.state, locks, j) else {
                    continue;
                };
                match action {
                    StopAction::Lock => {
                        phase = self.lock_joint(model, 0.0, &phase.state.clone(), locks, j, upper)
                    }
                    StopAction::Stop => {
                        self.emit_point(model, 0.0, &phase.state);
                        return Err(RunEnd::JointStop {
                            t_s: 0.0,
                            joint: j,
                            upper,
                        });
                    }
                }
            }
        }
        Ok(phase)
    }

    /// `Some(upper)` when joint `j` sits at its upper (`true`) or lower bound in the
    /// full state `x` with the joints of `locks` held, and is about to leave its range:
    /// its rate points out, or is zero with the acceleration pointing out.
    fn leaving<R: RunModel + ?Sized>(
        &self,
        model: &R,
        x: &[f64],
        locks: Locks,
        j: usize,
    ) -> Option<bool> {
        let n = self.n;
        let stop = self.stops[j]?;
        let phi = relative_angle(&x[..n], j);
        let (at_upper, at_lower) = (phi == stop.upper_rad, phi == stop.lower_rad);
        if !(at_upper || at_lower) {
            return None;
        }
        // The relative rate, or if it is zero the relative acceleration.
        let mut rate = relative_angle(&x[n..2 * n], j);
        if rate == 0.0 {
            let mut acc = vec![0.0; n];
            if locks.is_empty() {
                model.free_accelerations(0.0, &x[..n], &x[n..2 * n], &mut acc);
            } else {
                constrained_state(model, 0.0, x, locks, &mut acc, None);
            }
            rate = relative_angle(&acc, j);
        }
        if at_upper && at_lower {
            // A weld holds whichever way the joint would go.
            return Some(rate >= 0.0);
        }
        match (at_upper, rate) {
            (true, r) if r > 0.0 => Some(true),
            (false, r) if r < 0.0 => Some(false),
            _ => None,
        }
    }
}
