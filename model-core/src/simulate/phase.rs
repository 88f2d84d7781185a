//! One phase of a run: an integration of the free chain or of the locked leg, with the
//! observer that locates its events, samples its dense output and checks its energy.
//!
//! The detector sees a sign change of g only between its scan points, so a function
//! that crosses zero twice inside one scan sub-interval (a knee that grazes the stop, a
//! thigh that barely passes the vertical or barely turns in a wiggle of the fast mode)
//! would go unseen. So the zeros of each function's derivative are watched too:
//! theta1' = omega1 (the turning points themselves), (theta1 - theta2)' = omega1 -
//! omega2, and omega1' (a rate event: one rhs evaluation per scan point). At each
//! extremum of g whose sign differs from that of g at both ends of its sub-interval,
//! the two crossings on either side are located on the dense output
//! ([`PhaseObserver::missed_pairs`]). What remains unseen is a function whose
//! derivative also crosses zero twice in one sub-interval.

use super::TurningPoint;
use crate::integrate::{
    integrate, Control, Direction, Event, EventDetector, EventHit, IntegrationError, Observer,
    Options, Outcome, Step,
};
use crate::numeric::root::locate_crossing;

use super::joints::{relative_angle, JointStop, Locks};
use super::knee::locked_full_state;
use super::recorder::Recorder;
use super::system::{holding_moment, Constrained, Free, Locked, RunModel};
use super::{KneeCrossing, KneeDirection, KneePolicy, SimulateError, SimulationOptions};

/// Which equations a phase integrates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum PhaseKind {
    /// The free chain, state (q, w), and in a run with joint elements their work.
    Free,
    /// The two-segment leg with the knee locked straight, state (theta, W), and in a
    /// run with joint elements their work.
    Locked,
    /// A run with joint stops: the chain with the joints of the set held (none: the
    /// free chain), in the full state (q, w) and the joints' work.
    Chain(Locks),
}

impl PhaseKind {
    /// Writes the full state (q, w, work) of the phase state `y` into `full`: `y`
    /// itself, or (theta, theta, W, W, work) for the locked leg.
    pub(super) fn write_full(self, y: &[f64], full: &mut [f64]) {
        match self {
            PhaseKind::Free | PhaseKind::Chain(_) => full.copy_from_slice(y),
            PhaseKind::Locked => {
                full[..4].copy_from_slice(&locked_full_state(y[0], y[1]));
                full[4..].copy_from_slice(&y[2..]);
            }
        }
    }

    /// The full state (q, w, work) of the phase state `y`: `y` itself for the free
    /// chain, else written into `scratch` (of the full state's length).
    pub(super) fn full_state<'a>(self, y: &'a [f64], scratch: &'a mut [f64]) -> &'a [f64] {
        match self {
            PhaseKind::Free | PhaseKind::Chain(_) => y,
            PhaseKind::Locked => {
                self.write_full(y, scratch);
                scratch
            }
        }
    }

    /// The full state (q, w, work) of the phase state `y` (see
    /// [`PhaseKind::write_full`]).
    pub(super) fn to_full(self, y: &[f64]) -> Vec<f64> {
        match self {
            PhaseKind::Free | PhaseKind::Chain(_) => y.to_vec(),
            PhaseKind::Locked => {
                let mut full = locked_full_state(y[0], y[1]).to_vec();
                full.extend_from_slice(&y[2..]);
                full
            }
        }
    }

    /// Angles in the phase state of an `n`-segment model: n, or the locked leg's one.
    fn angles(self, n: usize) -> usize {
        match self {
            PhaseKind::Free | PhaseKind::Chain(_) => n,
            PhaseKind::Locked => 1,
        }
    }
}

/// The equations a run integrates next and their initial state.
pub(super) struct Phase {
    pub(super) kind: PhaseKind,
    /// (q, w) free, (theta, W) locked, each followed by the joints' work in a run with
    /// joint elements.
    pub(super) state: Vec<f64>,
}

impl Phase {
    /// The free chain from (q, w).
    pub(super) fn free(state: Vec<f64>) -> Self {
        Phase {
            kind: PhaseKind::Free,
            state,
        }
    }

    /// The chain of a run with joint stops, the joints of `locks` held, from the full
    /// state (q, w, W).
    pub(super) fn chain(locks: Locks, state: Vec<f64>) -> Self {
        Phase {
            kind: PhaseKind::Chain(locks),
            state,
        }
    }

    /// The locked leg from (theta, W).
    pub(super) fn locked(state: Vec<f64>) -> Self {
        Phase {
            kind: PhaseKind::Locked,
            state,
        }
    }

    /// The full state (q, w) the phase starts from.
    pub(super) fn full_state(&self) -> Vec<f64> {
        self.kind.to_full(&self.state)
    }
}

/// What an event of a phase watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Watch {
    /// omega1 = 0 (omega = 0 locked): the thigh's turning points.
    Turn,
    /// theta1 = 0 (theta = 0 locked): the zero crossings.
    Zero,
    /// theta1 - theta2 = 0 (free, two or more segments): knee crossings; falling and
    /// terminal under `stop` and `lock`.
    Knee,
    /// omega1 - omega2 = 0 (free, two or more segments): extrema of the knee flexion,
    /// watched only to find knee crossings that come in pairs inside one scan
    /// sub-interval.
    KneeRate,
    /// omega1' = 0: extrema of omega1, watched only to find turning points that come in
    /// pairs inside one scan sub-interval (a small wiggle of the fast mode).
    TurnRate,
    /// The locked knee's moment lambda falls through zero: the knee unlocks (terminal).
    Unlock,
    /// A joint with a stop reaches a bound (`bound` the bits of the f64 in rad):
    /// hi - phi or phi - lo falls through zero (terminal).
    Bound {
        joint: usize,
        upper: bool,
        bound: u64,
    },
    /// The rate of that function crosses zero: watched only to find bound crossings
    /// that come in pairs inside one scan sub-interval (a grazing contact).
    BoundRate {
        joint: usize,
        upper: bool,
        bound: u64,
    },
    /// A locked joint's holding moment falls through zero: it unlocks (terminal).
    Release { joint: usize },
}

impl Watch {
    /// The function whose extrema this event locates, if any: theta1 (or theta, locked)
    /// for the turning points, omega1 for TurnRate, the knee flexion for KneeRate.
    fn paired(self) -> Option<Watch> {
        match self {
            Watch::Turn => Some(Watch::Zero),
            Watch::KneeRate => Some(Watch::Knee),
            Watch::TurnRate => Some(Watch::Turn),
            Watch::BoundRate {
                joint,
                upper,
                bound,
            } => Some(Watch::Bound {
                joint,
                upper,
                bound,
            }),
            _ => None,
        }
    }
}

/// The events of one phase, in the detector's order, each with what it watches.
struct PhaseEvents<'m> {
    events: Vec<Event<'m>>,
    watches: Vec<Watch>,
}

impl<'m> PhaseEvents<'m> {
    fn push(&mut self, watch: Watch, event: Event<'m>) {
        self.events.push(event);
        self.watches.push(watch);
    }

    /// The free chain of `n` segments under knee policy `policy`.
    fn free(n: usize, policy: KneePolicy) -> Self {
        let mut e = PhaseEvents {
            events: Vec::with_capacity(5),
            watches: Vec::with_capacity(5),
        };
        e.push(Watch::Turn, Event::zero_of(n).named("omega1 = 0"));
        e.push(Watch::Zero, Event::zero_of(0).named("theta1 = 0"));
        if n >= 2 {
            let knee = Event::difference(0, 1).named("theta1 - theta2 = 0");
            let knee = match policy {
                KneePolicy::Ignore => knee,
                _ => knee.falling().terminal(),
            };
            e.push(Watch::Knee, knee);
            let rate = Event::difference(n, n + 1).named("omega1 - omega2 = 0");
            e.push(
                Watch::KneeRate,
                rate.only_if(may_hide_a_pair(Watch::Knee, n)),
            );
        }
        let turn_rate = Event::extremum_of(n).named("omega1' = 0");
        e.push(
            Watch::TurnRate,
            turn_rate.only_if(may_hide_a_pair(Watch::Turn, n)),
        );
        e
    }

    /// The chain of a run with joint stops `stops` (one per joint at most), the joints
    /// of `locks` held, of `model` with `n` segments.
    fn chain<R: RunModel + ?Sized>(
        n: usize,
        stops: &[JointStop],
        locks: Locks,
        model: &'m R,
    ) -> Self {
        let mut e = PhaseEvents {
            events: Vec::with_capacity(6 + 2 * stops.len()),
            watches: Vec::with_capacity(6 + 2 * stops.len()),
        };
        // Under a locked hip theta1 and omega1 stay where the impact left them.
        let thigh_moves = !locks.has(0);
        if thigh_moves {
            e.push(Watch::Turn, Event::zero_of(n).named("omega1 = 0"));
            e.push(Watch::Zero, Event::zero_of(0).named("theta1 = 0"));
        }
        // The knee's hyperextension bookkeeping, unless the knee is held or its own stop
        // keeps theta2 <= theta1 (the stop watches the same function then).
        let knee_stopped = stops.iter().any(|s| s.joint == 1 && s.upper_rad <= 0.0);
        if n >= 2 && !locks.has(1) && !knee_stopped {
            e.push(
                Watch::Knee,
                Event::difference(0, 1).named("theta1 - theta2 = 0"),
            );
            let rate = Event::difference(n, n + 1).named("omega1 - omega2 = 0");
            e.push(
                Watch::KneeRate,
                rate.only_if(may_hide_a_pair(Watch::Knee, n)),
            );
        }
        for s in stops {
            let j = s.joint;
            if locks.has(j) {
                if !s.is_weld() {
                    let release =
                        Event::when(move |t, y: &[f64]| holding_moment(model, t, y, locks, j))
                            .falling()
                            .terminal()
                            .named(format!("holding moment of joint {j} = 0"));
                    e.push(Watch::Release { joint: j }, release);
                }
                continue;
            }
            for upper in [true, false] {
                let b = s.bound(upper);
                if !b.is_finite() {
                    continue;
                }
                let bound = Watch::Bound {
                    joint: j,
                    upper,
                    bound: b.to_bits(),
                };
                let g = Event::when(move |_t, y: &[f64]| signal(bound, n, y))
                    .falling()
                    .terminal()
                    .named(format!("joint {j} at {b} rad"));
                e.push(bound, g);
                let sign = if upper { -1.0 } else { 1.0 };
                // The rate of hi - phi is -phi', of phi - lo +phi'.
                let rate = Event::when(move |_t, y: &[f64]| sign * relative_angle(&y[n..], j))
                    .named(format!("rate of joint {j} = 0"));
                e.push(
                    Watch::BoundRate {
                        joint: j,
                        upper,
                        bound: b.to_bits(),
                    },
                    rate.only_if(may_hide_a_pair(bound, n)),
                );
            }
        }
        if thigh_moves {
            let turn_rate = Event::extremum_of(n).named("omega1' = 0");
            e.push(
                Watch::TurnRate,
                turn_rate.only_if(may_hide_a_pair(Watch::Turn, n)),
            );
        }
        e
    }

    /// The locked leg of `model`.
    fn locked<R: RunModel + ?Sized>(model: &'m R) -> Self {
        let mut e = PhaseEvents {
            events: Vec::with_capacity(4),
            watches: Vec::with_capacity(4),
        };
        e.push(Watch::Turn, Event::zero_of(1).named("omega = 0 (locked)"));
        e.push(Watch::Zero, Event::zero_of(0).named("theta = 0 (locked)"));
        let unlock = Event::when(move |t, y: &[f64]| model.knee_moment(t, y[0], y[1]))
            .falling()
            .terminal()
            .named("knee moment = 0");
        e.push(Watch::Unlock, unlock);
        let turn_rate = Event::extremum_of(1).named("omega' = 0 (locked)");
        e.push(
            Watch::TurnRate,
            turn_rate.only_if(may_hide_a_pair(Watch::Turn, 1)),
        );
        e
    }
}

/// Whether an extremum of the function `f` (of a phase state with `angles` angles),
/// a minimum when its rate crosses `Rising`, between the states `xa` and `xb` at the
/// ends of a scan sub-interval might hide two zeros of `f`: only if `f` has the same
/// sign at both ends and the extremum bends towards zero (a minimum of a positive `f`,
/// a maximum of a negative one). Any other extremum leaves `f` between its end values,
/// so the watch-only rate events need not be located there
/// ([`PhaseObserver::missed_pairs`] would find nothing).
fn may_hide_a_pair(f: Watch, angles: usize) -> impl Fn(Direction, &[f64], &[f64]) -> bool {
    move |rate: Direction, xa: &[f64], xb: &[f64]| {
        let (ga, gb) = (signal(f, angles, xa), signal(f, angles, xb));
        ga * gb > 0.0 && (ga > 0.0) == (rate == Direction::Rising)
    }
}

/// A located event of a phase.
pub(super) struct Hit {
    pub(super) watch: Watch,
    /// Time (s).
    pub(super) t: f64,
    /// Phase state there: (q, w) free, (theta, W) locked.
    pub(super) x: Vec<f64>,
    direction: Direction,
    terminal: bool,
}

/// Integrates `phase` of `model` from `t` to `t_end` (s) with step options `iopts`,
/// recording into `rec`. Returns the integrator's outcome (its error kept apart, so the
/// caller can report a failed sink first) and the terminal event that ended the phase.
pub(super) fn run_phase<R: RunModel + ?Sized>(
    rec: &mut Recorder<'_>,
    model: &R,
    phase: &Phase,
    t: f64,
    t_end: f64,
    iopts: &Options,
    options: &SimulationOptions,
) -> Result<(Result<Outcome, IntegrationError>, Option<Hit>), SimulateError> {
    // `Lock` has checked that the model has two segments.
    let events = match phase.kind {
        PhaseKind::Free => PhaseEvents::free(rec.n, rec.policy),
        PhaseKind::Locked => PhaseEvents::locked(model),
        PhaseKind::Chain(locks) => PhaseEvents::chain(rec.n, &options.stops, locks, model),
    };
    let detector = EventDetector::new(events.events)
        .with_time_tolerance(options.event_time_tolerance)?
        .with_scan(options.event_scan);
    let mut obs = PhaseObserver {
        rec,
        model,
        detector,
        watches: events.watches,
        kind: phase.kind,
        scan: options.event_scan.max(1),
        time_tolerance: options.event_time_tolerance,
        terminal: None,
        end: Vec::new(),
        y: Vec::new(),
        step_hits: Vec::new(),
    };
    let (t0, x0, method) = (t, &phase.state, options.method);
    let outcome = match phase.kind {
        PhaseKind::Free => integrate(&Free(model), method, t0, x0, t_end, iopts, &mut obs),
        PhaseKind::Locked => integrate(&Locked(model), method, t0, x0, t_end, iopts, &mut obs),
        PhaseKind::Chain(locks) if locks.is_empty() => {
            integrate(&Free(model), method, t0, x0, t_end, iopts, &mut obs)
        }
        PhaseKind::Chain(locks) => {
            let chain = Constrained { run: model, locks };
            integrate(&chain, method, t0, x0, t_end, iopts, &mut obs)
        }
    };
    Ok((outcome, obs.terminal.take()))
}

/// The observer of one phase: events first (a terminal one cuts the step), then samples,
/// energy and progress on the (cut) step. `'p` is the phase's borrow of the record and
/// the model, `'o` the record's of the caller's sink and progress hook.
struct PhaseObserver<'p, 'o, R: ?Sized> {
    rec: &'p mut Recorder<'o>,
    model: &'p R,
    detector: EventDetector<'p>,
    /// What each of the detector's events watches, by index.
    watches: Vec<Watch>,
    kind: PhaseKind,
    scan: usize,
    time_tolerance: f64,
    terminal: Option<Hit>,
    /// Scratch for the phase state at the end of a step cut at a terminal event (an
    /// uncut step's end is its own `x1`).
    end: Vec<f64>,
    /// Scratch phase state.
    y: Vec<f64>,
    /// The list of a step's hits, kept between steps for its memory.
    step_hits: Vec<Hit>,
}

impl<R: RunModel + ?Sized> PhaseObserver<'_, '_, R> {
    /// theta1 (Zero), omega1 (Turn) or the knee flexion (Knee) of a phase state.
    fn value(&self, f: Watch, y: &[f64]) -> f64 {
        signal(f, self.kind.angles(self.rec.n), y)
    }

    /// The detector's hits of the step (some, see `observe`), in time order, with the
    /// crossings it missed in pairs added.
    fn hits(&mut self, step: &Step<'_>) -> Vec<Hit> {
        let mut hits = std::mem::take(&mut self.step_hits);
        hits.clear();
        let watches = &self.watches;
        hits.extend(self.detector.drain_hits().map(|h: EventHit| Hit {
            watch: watches[h.event],
            t: h.t,
            x: h.x,
            direction: h.direction,
            terminal: h.terminal,
        }));
        let missed = self.missed_pairs(step, &hits);
        if !missed.is_empty() {
            hits.extend(missed);
            hits.sort_by(|a, b| a.t.total_cmp(&b.t));
        }
        hits
    }

    /// Crossings missed in pairs inside one scan sub-interval (see the module notes),
    /// as hits in time order.
    fn missed_pairs(&mut self, step: &Step<'_>, hits: &[Hit]) -> Vec<Hit> {
        let n = self.kind.angles(self.rec.n);
        let mut out = Vec::new();
        for h in hits {
            let Some(f) = h.watch.paired() else {
                continue;
            };
            let gs = signal(f, n, &h.x);
            if gs == 0.0 || !gs.is_finite() {
                continue;
            }
            // The detector's sub-interval [a, b] that holds the extremum.
            let (m, hh) = (self.scan, step.h());
            let k = (((h.t - step.t0) / hh * m as f64).floor().max(0.0) as usize).min(m - 1);
            let a = if k == 0 {
                step.t0
            } else {
                step.t0 + hh * (k as f64 / m as f64)
            };
            let b = if k + 1 == m {
                step.t1
            } else {
                step.t0 + hh * ((k + 1) as f64 / m as f64)
            };
            let y = &mut self.y;
            step.state_at(a, y);
            let ga = signal(f, n, y);
            step.state_at(b, y);
            let gb = signal(f, n, y);
            if !(ga * gb > 0.0 && ga * gs < 0.0) {
                continue;
            }
            let mut g = |t: f64| {
                step.state_at(t, y);
                signal(f, n, y)
            };
            let t1 = locate_crossing(&mut g, a, ga, h.t, gs, self.time_tolerance);
            let t2 = locate_crossing(&mut g, h.t, gs, b, gb, self.time_tolerance);
            for (t, falling) in [(t1, ga > 0.0), (t2, gs > 0.0)] {
                // Under `stop` and `lock` the knee event is falling and terminal only, as
                // a joint stop's bound always is.
                let stop = match f {
                    Watch::Knee => self.rec.policy != KneePolicy::Ignore,
                    Watch::Bound { .. } => true,
                    _ => false,
                };
                if stop && !falling {
                    continue;
                }
                let mut x = vec![0.0; step.dim()];
                step.state_at(t, &mut x);
                out.push(Hit {
                    watch: f,
                    t,
                    x,
                    direction: if falling {
                        Direction::Falling
                    } else {
                        Direction::Rising
                    },
                    terminal: stop,
                });
            }
        }
        out
    }

    /// Records the hits in time order up to the first terminal one, which ends the
    /// phase at its time. Returns the step's control and the count and time of the last
    /// recorded Zero and Turn hits.
    fn record_until_terminal(
        &mut self,
        mut hits: Vec<Hit>,
        detected: Control,
    ) -> (Control, LastHits) {
        let mut control = detected;
        let mut last = LastHits::default();
        for hit in hits.drain(..) {
            let (t, terminal) = (hit.t, hit.terminal);
            last.note(hit.watch, t);
            self.record(hit);
            if terminal {
                control = Control::StopAt(t);
                break;
            }
        }
        self.step_hits = hits;
        (control, last)
    }

    /// A phase that ends at a terminal event at `te` loses the hits the detector located
    /// after it in the same step, among them a crossing whose zero is at or before `te`
    /// but whose located time (the end of its bracket, within the tolerance) is just
    /// after: the knee unlocks exactly where the locked leg passes the vertical, since
    /// its moment is proportional to sin(theta). The next phase starts past such a
    /// crossing and would not see it either. So a change of sign of theta1 or omega1
    /// over the step that the recorded hits (`last`) do not account for is located on
    /// [last hit or t0, te] and recorded.
    /// `end` is the state at `te`.
    fn crossings_at_the_stop(&mut self, step: &Step<'_>, te: f64, end: &[f64], last: LastHits) {
        for (f, last) in [(Watch::Zero, last.zero), (Watch::Turn, last.turn)] {
            let (g0, ge) = (self.value(f, step.x0), self.value(f, end));
            let changed = (g0 < 0.0 && ge >= 0.0) || (g0 > 0.0 && ge <= 0.0);
            let (count, from) = last.unwrap_or((0, step.t0));
            if !changed || count % 2 == 1 {
                continue;
            }
            let mut y = std::mem::take(&mut self.y);
            step.state_at(from, &mut y);
            let ga = self.value(f, &y);
            if !((ga < 0.0 && ge >= 0.0) || (ga > 0.0 && ge <= 0.0)) {
                self.y = y;
                continue;
            }
            let n = self.kind.angles(self.rec.n);
            let t = locate_crossing(
                |t: f64| {
                    step.state_at(t, &mut y);
                    signal(f, n, &y)
                },
                from,
                ga,
                te,
                ge,
                self.time_tolerance,
            );
            let mut x = vec![0.0; step.dim()];
            step.state_at(t, &mut x);
            self.y = y;
            self.record(Hit {
                watch: f,
                t,
                x,
                direction: if ga > 0.0 {
                    Direction::Falling
                } else {
                    Direction::Rising
                },
                terminal: false,
            });
        }
    }

    /// Files one hit with the run's events; a terminal one is kept for the caller.
    fn record(&mut self, hit: Hit) {
        let rec = &mut *self.rec;
        match hit.watch {
            Watch::Turn => rec.turning_points.push(TurningPoint {
                t: hit.t,
                theta1: hit.x[0],
                theta2: match self.kind {
                    PhaseKind::Locked => Some(hit.x[0]),
                    PhaseKind::Free | PhaseKind::Chain(_) => (rec.n >= 2).then(|| hit.x[1]),
                },
            }),
            Watch::Zero => rec.zero_crossings.push(hit.t),
            Watch::Knee | Watch::Unlock => {
                if hit.watch == Watch::Knee && rec.policy != KneePolicy::Lock {
                    rec.knee_crossings.push(KneeCrossing {
                        t_s: hit.t,
                        direction: match hit.direction {
                            Direction::Falling => KneeDirection::Hyperextending,
                            _ => KneeDirection::Flexing,
                        },
                    });
                }
                if hit.terminal {
                    self.terminal = Some(hit);
                    return;
                }
            }
            Watch::Bound { .. } | Watch::Release { .. } => {
                if hit.terminal {
                    self.terminal = Some(hit);
                    return;
                }
            }
            Watch::KneeRate | Watch::TurnRate | Watch::BoundRate { .. } => {}
        }
        // Filed: its state vector serves a later hit.
        self.detector.recycle(hit.x);
    }

    /// Sends the grid samples of the step up to `t1` (s), the step's (cut) end; the
    /// run's last step (not `cut`) also takes a grid time that rounds just past t_end.
    fn emit_samples(&mut self, step: &Step<'_>, t1: f64, end: &[f64], cut: bool) -> Control {
        let rec = &mut *self.rec;
        let Some(dt) = rec.dt else {
            return Control::Continue;
        };
        let last = !cut && step.t1 >= rec.t_end;
        let slack = 1e-9 * dt + 4.0 * f64::EPSILON * t1.abs();
        let mut control = Control::Continue;
        loop {
            let tk = rec.next_sample as f64 * dt;
            if tk > t1 && !(last && tk <= t1 + slack) {
                break;
            }
            rec.next_sample += 1;
            let y: &[f64] = if tk >= t1 {
                end
            } else {
                step.state_at(tk, &mut self.y);
                &self.y
            };
            let mut scratch = std::mem::take(&mut rec.full);
            control = rec.send(self.model, tk, self.kind.full_state(y, &mut scratch));
            rec.full = scratch;
            if control.is_stop() {
                break;
            }
        }
        control
    }

    /// Checks the energy at the (cut) step end `t1` (s), where the state is `end`, and
    /// reports progress; `Stop` once the energy is not finite (the run diverged).
    fn check_step_end(&mut self, t1: f64, end: &[f64]) -> Control {
        let rec = &mut *self.rec;
        let mut scratch = std::mem::take(&mut rec.full);
        rec.check_energy(self.model, t1, self.kind.full_state(end, &mut scratch));
        rec.full = scratch;
        rec.progress.step(t1, rec.t_end);
        if rec.non_finite_energy.is_some() {
            Control::Stop
        } else {
            Control::Continue
        }
    }
}

/// theta1 (Zero), omega1 (Turn) or the knee flexion (the rest) of a phase state with
/// `angles` angles.
fn signal(f: Watch, angles: usize, y: &[f64]) -> f64 {
    match f {
        Watch::Zero => y[0],
        Watch::Turn => y[angles],
        Watch::Bound {
            joint,
            upper,
            bound,
        } => {
            let (phi, b) = (relative_angle(&y[..angles], joint), f64::from_bits(bound));
            if upper {
                b - phi
            } else {
                phi - b
            }
        }
        _ => y[0] - y[1],
    }
}

/// How many Zero and Turn hits a step recorded, and the time of the last of each.
#[derive(Clone, Copy, Default)]
struct LastHits {
    zero: Option<(usize, f64)>,
    turn: Option<(usize, f64)>,
}

impl LastHits {
    fn note(&mut self, watch: Watch, t: f64) {
        let slot = match watch {
            Watch::Zero => &mut self.zero,
            Watch::Turn => &mut self.turn,
            _ => return,
        };
        *slot = Some((slot.map_or(0, |c| c.0) + 1, t));
    }
}

impl<R: RunModel + ?Sized> Observer for PhaseObserver<'_, '_, R> {
    fn start(&mut self, t0: f64, x0: &[f64]) -> Result<(), IntegrationError> {
        self.detector.start(t0, x0)?;
        self.end.resize(x0.len(), 0.0);
        self.y.resize(x0.len(), 0.0);
        Ok(())
    }

    fn observe(&mut self, step: &Step<'_>) -> Control {
        let detected = self.detector.observe(step);
        let (control, last) = if self.detector.hits().is_empty() {
            // Most steps: nothing crossed, nothing to pair or record.
            (detected, LastHits::default())
        } else {
            let hits = self.hits(step);
            self.record_until_terminal(hits, detected)
        };
        let (t1, cut) = match control {
            Control::StopAt(te) if te < step.t1 => (te.max(step.t0), true),
            _ => (step.t1, false),
        };
        // The state at t1: the step's own end, or, cut at a terminal event, the dense
        // output there (in `end`, taken out of self for the calls below).
        let cut_end = cut.then(|| {
            let mut e = std::mem::take(&mut self.end);
            step.state_at(t1, &mut e);
            e
        });
        let end: &[f64] = cut_end.as_deref().unwrap_or(step.x1);
        if matches!(control, Control::StopAt(_)) {
            self.crossings_at_the_stop(step, t1, end, last);
        }
        let sink_control = self.emit_samples(step, t1, end, cut);
        let energy_control = self.check_step_end(t1, end);
        if let Some(e) = cut_end {
            self.end = e;
        }
        control.earliest(sink_control).earliest(energy_control)
    }
}
