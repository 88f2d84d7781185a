//! Gait events and what they divide: each frame's phase (stance from foot strike to
//! foot off, swing from foot off to the next foot strike), the strides (foot strike to
//! the next foot strike of the same side), the swings, and the time-normalised mean and
//! standard deviation over strides at 101 points, 0-100 % of the cycle.

use serde::Serialize;

/// A leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// The left leg.
    Left,
    /// The right leg.
    Right,
}

impl Side {
    /// `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// The other leg.
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// `left`/`right` (also `l`/`r`), ASCII case-insensitive.
    pub fn parse(s: &str) -> Option<Side> {
        match s.trim().to_ascii_lowercase().as_str() {
            "left" | "l" => Some(Side::Left),
            "right" | "r" => Some(Side::Right),
            _ => None,
        }
    }
}

/// What happened.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Initial contact.
    FootStrike,
    /// Toe off.
    FootOff,
}

impl EventKind {
    /// `foot_strike` or `foot_off`.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::FootStrike => "foot_strike",
            EventKind::FootOff => "foot_off",
        }
    }
}

/// A gait event.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Event {
    /// Time (s).
    pub t_s: f64,
    /// Which leg.
    pub side: Side,
    /// What.
    pub kind: EventKind,
}

/// Stance or swing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// The foot on the ground.
    Stance,
    /// The foot in the air.
    Swing,
}

impl Phase {
    /// `stance` or `swing`.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Stance => "stance",
            Phase::Swing => "swing",
        }
    }
}

fn sorted(events: &[Event]) -> Vec<Event> {
    let mut e = events.to_vec();
    e.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    e
}

/// The phase at each time of `t_s` from one leg's events: that of the last event at or
/// before it (foot strike: stance, foot off: swing); before the first event, the phase
/// that the first event ends (swing before a foot strike, stance before a foot off).
pub fn phases(events: &[Event], t_s: &[f64]) -> Vec<Phase> {
    let e = sorted(events);
    let of = |k: EventKind| match k {
        EventKind::FootStrike => Phase::Stance,
        EventKind::FootOff => Phase::Swing,
    };
    let before = match e.first().map(|x| x.kind) {
        Some(EventKind::FootStrike) => Phase::Swing,
        _ => Phase::Stance,
    };
    let mut i = 0;
    let mut current = before;
    t_s.iter()
        .map(|&t| {
            while i < e.len() && e[i].t_s <= t + 1e-9 {
                current = of(e[i].kind);
                i += 1;
            }
            current
        })
        .collect()
}

/// An interval between two events of one leg (s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Start (s).
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
}

/// A stride: foot strike to the next foot strike, with the foot off between.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stride {
    /// Foot strike (s).
    pub start_s: f64,
    /// The next foot strike (s).
    pub end_s: f64,
    /// The foot off between (s).
    pub foot_off_s: f64,
}

impl Stride {
    /// Toe off in % of the cycle.
    pub fn toe_off_percent(&self) -> f64 {
        100.0 * (self.foot_off_s - self.start_s) / (self.end_s - self.start_s)
    }
}

/// The strides of one leg: consecutive foot strikes with exactly one foot off between.
pub fn strides(events: &[Event]) -> Vec<Stride> {
    let e = sorted(events);
    let strikes: Vec<usize> = (0..e.len())
        .filter(|&i| e[i].kind == EventKind::FootStrike)
        .collect();
    strikes
        .windows(2)
        .filter_map(|w| {
            let offs: Vec<&Event> = e[w[0] + 1..w[1]]
                .iter()
                .filter(|x| x.kind == EventKind::FootOff)
                .collect();
            (offs.len() == 1).then(|| Stride {
                start_s: e[w[0]].t_s,
                end_s: e[w[1]].t_s,
                foot_off_s: offs[0].t_s,
            })
        })
        .collect()
}

/// The swings of one leg: a foot off followed directly by a foot strike.
pub fn swings(events: &[Event]) -> Vec<Interval> {
    let e = sorted(events);
    e.windows(2)
        .filter(|w| w[0].kind == EventKind::FootOff && w[1].kind == EventKind::FootStrike)
        .map(|w| Interval {
            start_s: w[0].t_s,
            end_s: w[1].t_s,
        })
        .collect()
}

/// The stances of one leg within [t_first, t_last]: foot strike to the next foot off,
/// and a leading stance from t_first to a first foot off, a trailing one from a last
/// foot strike to t_last.
pub fn stances(events: &[Event], t_first: f64, t_last: f64) -> Vec<Interval> {
    let e = sorted(events);
    let mut out = Vec::new();
    if let Some(first) = e.first() {
        if first.kind == EventKind::FootOff {
            out.push(Interval {
                start_s: t_first,
                end_s: first.t_s,
            });
        }
    }
    for (i, x) in e.iter().enumerate() {
        if x.kind == EventKind::FootStrike {
            let end = e[i + 1..]
                .iter()
                .find(|y| y.kind == EventKind::FootOff)
                .map(|y| y.t_s)
                .unwrap_or(t_last);
            out.push(Interval {
                start_s: x.t_s,
                end_s: end,
            });
        }
    }
    out
}

/// `y` (sampled at `t`, uniform) linearly interpolated at `at`; `None` if a needed
/// sample is `None` or `at` is outside.
pub fn interpolate(t: &[f64], y: &[Option<f64>], at: f64) -> Option<f64> {
    let n = t.len();
    if n < 2 || at < t[0] - 1e-9 || at > t[n - 1] + 1e-9 {
        return None;
    }
    let h = (t[n - 1] - t[0]) / (n - 1) as f64;
    let s = ((at - t[0]) / h).clamp(0.0, (n - 1) as f64);
    let i = (s.floor() as usize).min(n - 2);
    let f = s - i as f64;
    let (a, b) = (y[i]?, y[i + 1]?);
    Some(a * (1.0 - f) + b * f)
}

/// One variable over the cycle: 101 points of mean and sample SD (n - 1) over the
/// strides that have it everywhere.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CycleCurve {
    /// Strides averaged.
    pub strides: usize,
    /// Mean at 0, 1, ..., 100 %.
    pub mean: Vec<f64>,
    /// Sample SD at the same points (0 for a single stride).
    pub sd: Vec<f64>,
}

/// The 101 points 0, 1, ..., 100 % of the cycle.
pub fn percent() -> Vec<f64> {
    (0..=100).map(|p| p as f64).collect()
}

/// Each stride of `y` at 101 points (`None` for a stride with a missing sample).
pub fn normalise(t: &[f64], y: &[Option<f64>], strides: &[Stride]) -> Vec<Option<Vec<f64>>> {
    strides
        .iter()
        .map(|s| {
            (0..=100)
                .map(|p| interpolate(t, y, s.start_s + p as f64 / 100.0 * (s.end_s - s.start_s)))
                .collect::<Option<Vec<f64>>>()
        })
        .collect()
}

/// Mean and SD over the complete strides of `y`; `None` if there are none.
pub fn curve(t: &[f64], y: &[Option<f64>], strides: &[Stride]) -> Option<CycleCurve> {
    let rows: Vec<Vec<f64>> = normalise(t, y, strides).into_iter().flatten().collect();
    let n = rows.len();
    if n == 0 {
        return None;
    }
    let mean: Vec<f64> = (0..=100)
        .map(|p| rows.iter().map(|r| r[p]).sum::<f64>() / n as f64)
        .collect();
    let sd = (0..=100)
        .map(|p| {
            if n < 2 {
                0.0
            } else {
                (rows.iter().map(|r| (r[p] - mean[p]).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
            }
        })
        .collect();
    Some(CycleCurve {
        strides: n,
        mean,
        sd,
    })
}
