//! Sampling the dense output on a fixed time grid t_k = t_anchor + k dt.
//!
//! [`Sampler`] streams each sample to a closure (bounded memory, e.g. to write CSV while
//! integrating for hours of simulated time); [`Samples`] collects them into vectors.
//! Both are [`Observer`]s and keep their grid across restarts (a run stopped at a
//! terminal event and continued with other equations samples on the same grid, without
//! repeating the sample at the switch).

use super::error::IntegrationError;
use super::observer::{Control, Observer, Step};

/// The grid t_k = anchor + k dt, with the index of the next sample.
#[derive(Clone, Debug)]
struct Clock {
    dt: f64,
    anchor: Option<f64>,
    k: u64,
}

impl Clock {
    fn new(dt: f64) -> Result<Self, IntegrationError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(IntegrationError::InvalidOption {
                field: "dt",
                value: dt,
                allowed: "a finite sampling interval > 0 s",
            });
        }
        Ok(Clock {
            dt,
            anchor: None,
            k: 0,
        })
    }

    fn start(&mut self, t0: f64) {
        if self.anchor.is_none() {
            self.anchor = Some(t0);
            self.k = 0;
        }
    }

    fn time(&self, k: u64) -> f64 {
        // Multiplication, not accumulation, so that t_k has no drift.
        self.anchor.unwrap_or(0.0) + k as f64 * self.dt
    }

    /// Calls `emit(t_k)` for every grid time in the step. A grid time up to 1e-9 dt (or
    /// 4 ulps) past the step end counts as inside it, so that t_end is sampled even when
    /// anchor + k dt rounds just above it.
    fn run(&mut self, step: &Step<'_>, mut emit: impl FnMut(f64) -> Control) -> Control {
        let dt = self.dt;
        let slack = |t: f64| 1e-9 * dt + 4.0 * f64::EPSILON * t.abs();
        if self.anchor.is_none() {
            self.start(step.t0);
        }
        // Skip grid times before the step (a grid anchored before the integration).
        while self.time(self.k) < step.t0 - slack(step.t0) {
            self.k += 1;
        }
        let mut control = Control::Continue;
        loop {
            let t = self.time(self.k);
            if t > step.t1 + slack(step.t1) {
                break;
            }
            self.k += 1;
            control = control.earliest(emit(t));
            if control.is_stop() {
                break;
            }
        }
        control
    }
}

/// Streams samples at a fixed interval to a closure `FnMut(t, x) -> Control`; memory
/// does not grow with the run.
pub struct Sampler<F> {
    clock: Clock,
    x: Vec<f64>,
    sink: F,
}

impl<F: FnMut(f64, &[f64]) -> Control> Sampler<F> {
    /// Samples every `dt` seconds from the integration start (dt finite and > 0).
    pub fn every(dt: f64, sink: F) -> Result<Self, IntegrationError> {
        Ok(Sampler {
            clock: Clock::new(dt)?,
            x: Vec::new(),
            sink,
        })
    }

    /// Anchors the grid at `t0` (s) instead of the integration start.
    pub fn anchored_at(mut self, t0: f64) -> Self {
        self.clock.anchor = Some(t0);
        self.clock.k = 0;
        self
    }
}

impl<F: FnMut(f64, &[f64]) -> Control> Observer for Sampler<F> {
    fn start(&mut self, t0: f64, x0: &[f64]) -> Result<(), IntegrationError> {
        self.clock.start(t0);
        self.x.resize(x0.len(), 0.0);
        Ok(())
    }

    fn observe(&mut self, step: &Step<'_>) -> Control {
        let Sampler { clock, x, sink } = self;
        x.resize(step.dim(), 0.0);
        clock.run(step, |t| {
            step.state_at(t.min(step.t1), x);
            sink(t, x)
        })
    }
}

/// Samples at a fixed interval, collected: times in s and states, row by row.
#[derive(Clone, Debug)]
pub struct Samples {
    clock: Clock,
    dim: usize,
    t: Vec<f64>,
    x: Vec<f64>,
    buffer: Vec<f64>,
}

impl Samples {
    /// Samples every `dt` seconds from the integration start (dt finite and > 0).
    pub fn every(dt: f64) -> Result<Self, IntegrationError> {
        Ok(Samples {
            clock: Clock::new(dt)?,
            dim: 0,
            t: Vec::new(),
            x: Vec::new(),
            buffer: Vec::new(),
        })
    }

    /// Anchors the grid at `t0` (s) instead of the integration start.
    pub fn anchored_at(mut self, t0: f64) -> Self {
        self.clock.anchor = Some(t0);
        self.clock.k = 0;
        self
    }

    /// The sampling interval (s).
    pub fn dt(&self) -> f64 {
        self.clock.dt
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// No samples yet.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// State dimension (0 before the first sample).
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Sample times (s).
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The k-th sampled state, or `None` past the end.
    pub fn state(&self, k: usize) -> Option<&[f64]> {
        if k < self.t.len() {
            Some(&self.x[k * self.dim..(k + 1) * self.dim])
        } else {
            None
        }
    }

    /// All states, row-major (sample k is `[k * dim .. (k + 1) * dim]`).
    pub fn states(&self) -> &[f64] {
        &self.x
    }

    /// Component `i` over all samples (empty if `i` is out of range).
    pub fn component(&self, i: usize) -> Vec<f64> {
        if i >= self.dim {
            return Vec::new();
        }
        self.x.chunks_exact(self.dim).map(|row| row[i]).collect()
    }

    /// Iterates over (t, x) pairs.
    pub fn iter(&self) -> impl Iterator<Item = (f64, &[f64])> + '_ {
        let d = self.dim.max(1);
        self.t.iter().copied().zip(self.x.chunks_exact(d))
    }
}

impl Observer for Samples {
    fn start(&mut self, t0: f64, x0: &[f64]) -> Result<(), IntegrationError> {
        self.clock.start(t0);
        self.dim = x0.len();
        self.buffer.resize(x0.len(), 0.0);
        Ok(())
    }

    fn observe(&mut self, step: &Step<'_>) -> Control {
        let Samples {
            clock,
            dim,
            t,
            x,
            buffer,
        } = self;
        *dim = step.dim();
        buffer.resize(step.dim(), 0.0);
        clock.run(step, |tk| {
            step.state_at(tk.min(step.t1), buffer);
            t.push(tk);
            x.extend_from_slice(buffer);
            Control::Continue
        })
    }
}
