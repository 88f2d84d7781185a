//! Events: zero crossings of scalar functions g(t, x) of the solution, located on the
//! dense output to a time tolerance (default 1e-12 s).
//!
//! An [`Event`] is a function and a direction; [`Event::zero_of`] (a state component),
//! [`Event::difference`] (x_i - x_j, e.g. the knee flexion theta1 - theta2),
//! [`Event::extremum_of`] (a zero of the component's rate f_i(t, x), evaluated with the
//! system at the interpolated state) and [`Event::when`] (any closure) build the common
//! ones. An event may be terminal: the integration then stops exactly at it, with the
//! dense-output state there, so that a caller can switch the equations (a knee lock)
//! and restart from [`Outcome`](super::Outcome).
//!
//! The [`EventDetector`] is an [`Observer`]: on each step it compares the sign of every
//! g at the step ends (and, optionally, at interior scan points, to catch two crossings
//! inside one step), brackets each sign change and refines it by Brent's method
//! ([`root`](super::root)).
//!
//! A crossing is a change from g < 0 to g >= 0 (rising) or from g > 0 to g <= 0
//! (falling); a start exactly at g = 0 is not an event. The reported time is the end of
//! the final bracket past the crossing, so g there already has its new sign: restarting
//! from a terminal event's state does not report the same crossing again.

use super::error::IntegrationError;
use super::observer::{Control, Observer, Step};
use crate::numeric::root::locate_crossing;

/// Which sign changes count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Direction {
    /// g goes from negative to non-negative (for a rate: a minimum).
    Rising,
    /// g goes from positive to non-positive (for a rate: a maximum).
    Falling,
    /// Both.
    Either,
}

impl Direction {
    fn admits(self, crossing: Direction) -> bool {
        self == Direction::Either || self == crossing
    }
}

type StateFn<'a> = Box<dyn Fn(f64, &[f64]) -> f64 + 'a>;
type RateFn<'a> = Box<dyn Fn(f64, &[f64], &[f64]) -> f64 + 'a>;
type BracketFilter<'a> = Box<dyn Fn(Direction, &[f64], &[f64]) -> bool + 'a>;

enum Function<'a> {
    Component(usize),
    Difference(usize, usize),
    Rate(usize),
    State(StateFn<'a>),
    StateAndRate(RateFn<'a>),
}

impl Function<'_> {
    fn needs_rate(&self) -> bool {
        matches!(self, Function::Rate(_) | Function::StateAndRate(_))
    }

    fn check(&self, dim: usize) -> Result<(), IntegrationError> {
        let bad = |i: usize| IntegrationError::InvalidOption {
            field: "event component",
            value: i as f64,
            allowed: "a component index below the system dimension",
        };
        match *self {
            Function::Component(i) | Function::Rate(i) if i >= dim => Err(bad(i)),
            Function::Difference(i, j) if i.max(j) >= dim => Err(bad(i.max(j))),
            _ => Ok(()),
        }
    }

    /// g at (t, x); `dx` is f(t, x) when [`Function::needs_rate`]. A component outside
    /// the state (reported by `start`) gives NaN, which never counts as a crossing.
    fn value(&self, t: f64, x: &[f64], dx: &[f64]) -> f64 {
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(f64::NAN);
        match self {
            Function::Component(i) => at(x, *i),
            Function::Difference(i, j) => at(x, *i) - at(x, *j),
            Function::Rate(i) => at(dx, *i),
            Function::State(g) => g(t, x),
            Function::StateAndRate(g) => g(t, x, dx),
        }
    }

    /// g at time `t` (s) inside `step`, for root finding: a component or a difference
    /// of two interpolated alone (the same values as in the whole state), anything else
    /// from the whole state written into `x` (and its rate into `dx`).
    fn value_on(&self, step: &Step<'_>, t: f64, x: &mut [f64], dx: &mut [f64]) -> f64 {
        let n = step.dim();
        match *self {
            Function::Component(i) if i < n => step.component_at(t, i, x),
            Function::Difference(i, j) if i.max(j) < n => step.difference_at(t, i, j, x),
            _ => {
                step.state_at(t, x);
                if self.needs_rate() {
                    step.rhs(t, x, dx);
                }
                self.value(t, x, dx)
            }
        }
    }
}

/// A scalar function of the solution whose zeros are events.
pub struct Event<'a> {
    function: Function<'a>,
    direction: Direction,
    /// Stop the integration at this occurrence (1 = the first).
    terminal_at: Option<u64>,
    /// Locate a crossing only if this holds for its direction and the states at the
    /// ends of the sub-interval that brackets it.
    only_if: Option<BracketFilter<'a>>,
    name: String,
}

impl<'a> Event<'a> {
    fn new(function: Function<'a>, name: String) -> Self {
        Event {
            function,
            direction: Direction::Either,
            terminal_at: None,
            only_if: None,
            name,
        }
    }

    /// Zeros of the state component x_i. For a mechanical state x = (q, w) with N
    /// coordinates, `zero_of(N + i)` is an extremum (turning point) of q_i.
    pub fn zero_of(i: usize) -> Self {
        Event::new(Function::Component(i), format!("x[{i}] = 0"))
    }

    /// Zeros of x_i - x_j (e.g. the knee flexion theta1 - theta2 reaching 0).
    pub fn difference(i: usize, j: usize) -> Self {
        Event::new(Function::Difference(i, j), format!("x[{i}] - x[{j}] = 0"))
    }

    /// Extrema of x_i: zeros of its rate f_i(t, x), evaluated with the system at the
    /// interpolated state (one rhs call per evaluation). Rising = minimum, falling =
    /// maximum; see [`Event::maximum_of`], [`Event::minimum_of`].
    pub fn extremum_of(i: usize) -> Self {
        Event::new(Function::Rate(i), format!("extremum of x[{i}]"))
    }

    /// Maxima of x_i (its rate falls through zero).
    pub fn maximum_of(i: usize) -> Self {
        Event::extremum_of(i)
            .falling()
            .named(format!("maximum of x[{i}]"))
    }

    /// Minima of x_i (its rate rises through zero).
    pub fn minimum_of(i: usize) -> Self {
        Event::extremum_of(i)
            .rising()
            .named(format!("minimum of x[{i}]"))
    }

    /// Zeros of any g(t, x); t in s.
    pub fn when(g: impl Fn(f64, &[f64]) -> f64 + 'a) -> Self {
        Event::new(Function::State(Box::new(g)), "g(t, x) = 0".to_string())
    }

    /// Zeros of any g(t, x, f(t, x)), for functions of the rates.
    pub fn when_with_rate(g: impl Fn(f64, &[f64], &[f64]) -> f64 + 'a) -> Self {
        Event::new(
            Function::StateAndRate(Box::new(g)),
            "g(t, x, x') = 0".to_string(),
        )
    }

    /// Only crossings in `direction`.
    pub fn direction(mut self, direction: Direction) -> Self {
        self.direction = direction;
        self
    }

    /// Only rising crossings (negative to non-negative).
    pub fn rising(self) -> Self {
        self.direction(Direction::Rising)
    }

    /// Only falling crossings (positive to non-positive).
    pub fn falling(self) -> Self {
        self.direction(Direction::Falling)
    }

    /// Stop the integration at the first occurrence.
    pub fn terminal(self) -> Self {
        self.terminal_after(1)
    }

    /// Stop the integration at the `n`-th occurrence (n >= 1; 0 is taken as 1), e.g.
    /// after a given number of swings.
    pub fn terminal_after(mut self, n: u64) -> Self {
        self.terminal_at = Some(n.max(1));
        self
    }

    /// Locates a crossing only when `keep(direction, x_a, x_b)` holds, `x_a` and `x_b`
    /// being the states at the ends of the scan sub-interval that brackets it (the step's
    /// ends unless [`EventDetector::with_scan`]); other crossings are skipped as if the
    /// direction filter had refused them, and cost no root finding. For events watched
    /// only to learn something about the sub-interval (an extremum that might hide two
    /// zeros of another function), this saves the location of the ones that cannot.
    pub fn only_if(mut self, keep: impl Fn(Direction, &[f64], &[f64]) -> bool + 'a) -> Self {
        self.only_if = Some(Box::new(keep));
        self
    }

    /// A name for reports (defaults describe the function).
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The direction filter.
    pub fn crossing_direction(&self) -> Direction {
        self.direction
    }
}

impl std::fmt::Debug for Event<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Event")
            .field("name", &self.name)
            .field("direction", &self.direction)
            .field("terminal_at", &self.terminal_at)
            .field("only_if", &self.only_if.is_some())
            .finish()
    }
}

/// One located event.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EventHit {
    /// Index of the event in the detector's list.
    pub event: usize,
    /// Time (s), within the detector's time tolerance of the zero of g on the dense
    /// output.
    pub t: f64,
    /// Dense-output state at `t`.
    pub x: Vec<f64>,
    /// [`Direction::Rising`] or [`Direction::Falling`].
    pub direction: Direction,
    /// Which occurrence of this event it is (1 = first).
    pub occurrence: u64,
    /// This hit stopped the integration.
    pub terminal: bool,
}

/// Detects and locates events on each step; an [`Observer`]. The hits are collected in
/// time order (few per step, so the memory stays small; [`EventDetector::take_hits`]
/// drains them for streaming use).
pub struct EventDetector<'a> {
    events: Vec<Event<'a>>,
    time_tolerance: f64,
    scan: usize,
    hits: Vec<EventHit>,
    counts: Vec<u64>,
    /// g at the end of the last step seen, and that time.
    g_last: Vec<f64>,
    t_last: Option<f64>,
    // Scratch, sized on the first step.
    g_a: Vec<f64>,
    g_b: Vec<f64>,
    x: Vec<f64>,
    /// The states at the interior scan points that bound the current sub-interval.
    x_a: Vec<f64>,
    x_b: Vec<f64>,
    dx: Vec<f64>,
    found: Vec<(f64, usize, Direction)>,
    /// State vectors given back by [`EventDetector::recycle`], for the next hits.
    spare: Vec<Vec<f64>>,
}

impl<'a> EventDetector<'a> {
    /// Default time tolerance of event location (s).
    pub const DEFAULT_TIME_TOLERANCE: f64 = 1e-12;

    /// A detector for `events` (indices in [`EventHit::event`] refer to this list).
    pub fn new(events: Vec<Event<'a>>) -> Self {
        let m = events.len();
        EventDetector {
            events,
            time_tolerance: Self::DEFAULT_TIME_TOLERANCE,
            scan: 1,
            hits: Vec::new(),
            counts: vec![0; m],
            g_last: vec![0.0; m],
            t_last: None,
            g_a: vec![0.0; m],
            g_b: vec![0.0; m],
            x: Vec::new(),
            x_a: Vec::new(),
            x_b: Vec::new(),
            dx: Vec::new(),
            found: Vec::new(),
            spare: Vec::new(),
        }
    }

    /// Locates events to `tol` seconds (default 1e-12 s; for |t| above about 100 s
    /// the floor is a few ulps of t). Must be finite and > 0.
    pub fn with_time_tolerance(mut self, tol: f64) -> Result<Self, IntegrationError> {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(IntegrationError::InvalidOption {
                field: "time_tolerance",
                value: tol,
                allowed: "a finite time > 0 s",
            });
        }
        self.time_tolerance = tol;
        Ok(self)
    }

    /// Checks the sign of every g at `sub_intervals - 1` equally spaced interior points
    /// of each step too (default 1: ends only), so that a function crossing zero twice
    /// within one step is not missed. Each point costs one dense evaluation (plus an rhs
    /// call for rate events).
    pub fn with_scan(mut self, sub_intervals: usize) -> Self {
        self.scan = sub_intervals.max(1);
        self
    }

    /// The events.
    pub fn events(&self) -> &[Event<'a>] {
        &self.events
    }

    /// Hits so far, in time order.
    pub fn hits(&self) -> &[EventHit] {
        &self.hits
    }

    /// Takes the hits collected so far (the occurrence counts are kept).
    pub fn take_hits(&mut self) -> Vec<EventHit> {
        std::mem::take(&mut self.hits)
    }

    /// Drains the hits collected so far, keeping the list's memory for the next ones
    /// (the occurrence counts are kept): for an observer that files each step's hits.
    pub fn drain_hits(&mut self) -> std::vec::Drain<'_, EventHit> {
        self.hits.drain(..)
    }

    /// Gives back a drained hit's state vector ([`EventHit::x`]) for a later hit to
    /// reuse, so that streaming use allocates nothing per event.
    pub fn recycle(&mut self, x: Vec<f64>) {
        const KEPT: usize = 8;
        if self.spare.len() < KEPT {
            self.spare.push(x);
        }
    }

    /// Hits of event `event`, in time order.
    pub fn hits_of(&self, event: usize) -> impl Iterator<Item = &EventHit> + '_ {
        self.hits.iter().filter(move |h| h.event == event)
    }

    /// Occurrences of `event` so far.
    pub fn count(&self, event: usize) -> u64 {
        self.counts.get(event).copied().unwrap_or(0)
    }

    /// Forgets hits, counts and the last step, for a fresh integration.
    pub fn reset(&mut self) {
        self.hits.clear();
        self.counts.iter_mut().for_each(|c| *c = 0);
        self.t_last = None;
    }
}

/// The crossing between g = `ga` and g = `gb`, if any. The signs are combined without
/// short-circuit so that the one branch taken per event and step is the rarely taken
/// "crossed": the signs themselves are as unpredictable as the motion.
#[inline(always)]
fn crossing(ga: f64, gb: f64) -> Option<Direction> {
    let rising = (ga < 0.0) & (gb >= 0.0);
    let falling = (ga > 0.0) & (gb <= 0.0);
    if !(rising | falling) {
        None
    } else if rising {
        Some(Direction::Rising)
    } else {
        Some(Direction::Falling)
    }
}

impl Observer for EventDetector<'_> {
    /// Checks the component indices against the state, sizes the scratch buffers and
    /// forgets the last step (hits and occurrence counts carry over, so that a run
    /// restarted after a terminal event keeps counting).
    fn start(&mut self, _t0: f64, x0: &[f64]) -> Result<(), IntegrationError> {
        let n = x0.len();
        self.events.iter().try_for_each(|e| e.function.check(n))?;
        self.x.resize(n, 0.0);
        self.x_a.resize(n, 0.0);
        self.x_b.resize(n, 0.0);
        self.dx.resize(n, 0.0);
        self.t_last = None;
        Ok(())
    }

    fn observe(&mut self, step: &Step<'_>) -> Control {
        let Self {
            events,
            time_tolerance,
            scan,
            hits,
            counts,
            g_last,
            t_last,
            g_a,
            g_b,
            x,
            x_a,
            x_b,
            dx,
            found,
            spare,
        } = self;
        let n = step.dim();
        if events.is_empty() {
            return Control::Continue;
        }
        if x.len() != n {
            // `start` was not called (the detector is wrapped in another observer that
            // does not forward it): size the buffers now, once.
            x.resize(n, 0.0);
            x_a.resize(n, 0.0);
            x_b.resize(n, 0.0);
            dx.resize(n, 0.0);
            *t_last = None;
        }
        let need_rate = events.iter().any(|e| e.function.needs_rate());

        if *t_last != Some(step.t0) {
            values_into(events, need_rate, step, step.t0, step.x0, dx, g_a);
        } else {
            // The values at the last step's end, kept by the swap below; g_last is
            // written again before it is read.
            std::mem::swap(g_a, g_last);
        }
        found.clear();
        let m = *scan;
        let h = step.h();
        let mut ta = step.t0;
        for k in 1..=m {
            let tb = if k == m {
                step.t1
            } else {
                step.t0 + h * (k as f64 / m as f64)
            };
            if k == m {
                match step.rate_at_end() {
                    Some(rate) if need_rate => values_at(events, tb, step.x1, rate, g_b),
                    _ => values_into(events, need_rate, step, tb, step.x1, dx, g_b),
                }
            } else {
                step.state_at(tb, x_b);
                values_into(events, need_rate, step, tb, x_b, dx, g_b);
            }
            for (ie, ev) in events.iter().enumerate() {
                let Some(dir) = crossing(g_a[ie], g_b[ie]) else {
                    continue;
                };
                if !ev.direction.admits(dir) {
                    continue;
                }
                if let Some(keep) = &ev.only_if {
                    let xa = if k == 1 { step.x0 } else { &x_a[..] };
                    let xb = if k == m { step.x1 } else { &x_b[..] };
                    if !keep(dir, xa, xb) {
                        continue;
                    }
                }
                let g = |t: f64| ev.function.value_on(step, t, x, dx);
                let te = locate_crossing(g, ta, g_a[ie], tb, g_b[ie], *time_tolerance);
                found.push((te, ie, dir));
            }
            // Swaps, not copies: the vectors are short, and a copy of a few values
            // through memcpy was 3 % of a simulation.
            std::mem::swap(g_a, g_b);
            std::mem::swap(x_a, x_b);
            ta = tb;
        }
        std::mem::swap(g_last, g_a);
        *t_last = Some(step.t1);

        found.sort_by(|a, b| a.0.total_cmp(&b.0));
        for &(te, ie, dir) in found.iter() {
            counts[ie] += 1;
            let occurrence = counts[ie];
            let terminal = events[ie].terminal_at.is_some_and(|k| occurrence >= k);
            let mut state = spare.pop().unwrap_or_default();
            state.resize(n, 0.0);
            step.state_at(te, &mut state);
            hits.push(EventHit {
                event: ie,
                t: te,
                x: state,
                direction: dir,
                occurrence,
                terminal,
            });
            if terminal {
                *t_last = None;
                return Control::StopAt(te);
            }
        }
        Control::Continue
    }
}

/// Evaluates every g at (t, x) into `out` (one rhs call first if any needs rates).
fn values_into(
    events: &[Event<'_>],
    need_rate: bool,
    step: &Step<'_>,
    t: f64,
    x: &[f64],
    dx: &mut [f64],
    out: &mut [f64],
) {
    if need_rate {
        step.rhs(t, x, dx);
    }
    values_at(events, t, x, dx, out);
}

/// The event functions at (t, x) with the rate `dx` = f(t, x) (read only by rate
/// events) into `out`.
fn values_at(events: &[Event<'_>], t: f64, x: &[f64], dx: &[f64], out: &mut [f64]) {
    for (o, e) in out.iter_mut().zip(events) {
        *o = e.function.value(t, x, dx);
    }
}
