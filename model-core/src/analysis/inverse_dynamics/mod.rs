//! Inverse dynamics of a measured gait (issue 26): joint angles from markers (or given
//! directly), their filtered derivatives, and by Newton-Euler from the foot up the
//! sagittal hip, knee and ankle moments and powers, per frame and per gait cycle
//! (`docs/inverse-dynamics.md` states every convention).
//!
//! - [`newton_euler`]: the recursion for a planar chain with a moving hip and a load on
//!   the foot;
//! - [`signal`]: gaps, derivatives, interpolation;
//! - [`sagittal`]: the sagittal plane from the direction of progression, and the
//!   projection of markers and ground reactions onto it;
//! - [`body`]: segment masses, centres of mass and radii from a body-segment table;
//! - [`recording`]: the markers, events and plates of a file, and the analysis of one
//!   or both legs from them ([`recording::analyse`]);
//! - [`cycles`]: phases from the events, strides and swings, and the time-normalised
//!   mean and SD over strides;
//!
//! Sign conventions (output): hip angle = the thigh's angle from the downward
//! vertical, forward positive (flexion; the pelvis is taken as upright, the paper's
//! fixed-hip model); knee angle = theta_thigh - theta_shank (flexion positive); ankle
//! angle = theta_foot - theta_shank - 90 deg (dorsiflexion positive; zero when the
//! ankle-to-toe line is perpendicular to the shank). Moments are the internal (net
//! muscle) moments: hip flexor, knee flexor and ankle plantarflexor positive. Power =
//! moment x the joint's angular velocity in the moment's sense (generation positive).

pub mod body;
pub mod cycles;
pub mod newton_euler;
pub mod recording;
pub mod sagittal;
pub mod signal;

use serde::Serialize;

use crate::numeric::butterworth::{Biquad, FilterError};
use cycles::{Event, EventKind, Phase, Side};
use newton_euler::{joint_moments, Instant, Link, Load};

/// Why an analysis could not be done (bad input: each names what is wrong).
#[derive(Debug, thiserror::Error)]
pub enum IdError {
    /// A marker's gap longer than the bridge, or at an end.
    #[error("marker `{marker}` has a gap over frames {first}-{last} (t = {t_first:.3}-{t_last:.3} s), {what}")]
    Gap {
        /// Marker label.
        marker: String,
        /// First missing frame (the file's numbering).
        first: usize,
        /// Last missing frame.
        last: usize,
        /// Their times (s).
        t_first: f64,
        /// s.
        t_last: f64,
        /// Why it cannot be bridged.
        what: String,
    },
    /// The filter could not be applied.
    #[error("filter: {0}")]
    Filter(#[from] FilterError),
    /// No events for a side.
    #[error("no foot-strike or foot-off events for the {0} side: the phases (stance, swing) and cycles need them")]
    NoEvents(&'static str),
    /// Too few frames.
    #[error("{0} frames are too few: at least 10 are needed")]
    TooShort(usize),
    /// A value out of range.
    #[error("{field} = {value} is out of range: {allowed}")]
    Range {
        /// What.
        field: String,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: String,
    },
    /// The plane could not be found, or the plates do not lie in the floor.
    #[error("{0}")]
    Plane(String),
}

/// How the signals are filtered.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FilterSpec {
    /// Overall -3 dB cut-off (Hz) of the zero-lag double pass; `None`: no filter.
    pub cutoff_hz: Option<f64>,
}

/// One leg's joint trajectories in the sagittal plane (m, x forward, y up), at a
/// uniform rate: hip, knee, ankle, toe (the heel serves only events and the plane).
#[derive(Clone, Debug, PartialEq)]
pub struct LegPoints {
    /// Which leg.
    pub side: Side,
    /// Hip, knee, ankle, toe positions per frame.
    pub points: [Vec<[f64; 2]>; 4],
    /// Segment lengths thigh, shank, foot (m): the mean 3D marker distances.
    pub lengths_m: [f64; 3],
}

/// One leg's absolute segment angles (rad) and, if known, the hip's path (m).
#[derive(Clone, Debug, PartialEq)]
pub struct LegAngles {
    /// Which leg.
    pub side: Side,
    /// theta_thigh, theta_shank and, with a foot, theta_foot per frame.
    pub angles: Vec<Vec<f64>>,
    /// The hip's sagittal position per frame; `None`: a fixed hip.
    pub hip: Option<Vec<[f64; 2]>>,
    /// Segment lengths (m), one per angle.
    pub lengths_m: Vec<f64>,
}

/// A ground reaction on one foot over the frames: force (N) and centre of pressure (m)
/// in the sagittal frame, `None` where unloaded or unknown.
pub type FootLoads = Vec<Option<Load>>;

/// The per-frame table of one side; angles in rad, rates in rad/s, moments in N m
/// (`_per_kg`: N m/kg), powers in W (W/kg). A moment is `None` in stance without a
/// usable force plate.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Frames {
    pub t_s: Vec<f64>,
    pub side: Vec<&'static str>,
    pub phase: Vec<&'static str>,
    pub hip_angle_rad: Vec<f64>,
    pub knee_angle_rad: Vec<f64>,
    pub ankle_angle_rad: Vec<Option<f64>>,
    pub hip_velocity_rad_per_s: Vec<f64>,
    pub knee_velocity_rad_per_s: Vec<f64>,
    pub ankle_velocity_rad_per_s: Vec<Option<f64>>,
    pub hip_moment_nm: Vec<Option<f64>>,
    pub knee_moment_nm: Vec<Option<f64>>,
    pub ankle_moment_nm: Vec<Option<f64>>,
    pub hip_moment_nm_per_kg: Vec<Option<f64>>,
    pub knee_moment_nm_per_kg: Vec<Option<f64>>,
    pub ankle_moment_nm_per_kg: Vec<Option<f64>>,
    pub hip_power_w: Vec<Option<f64>>,
    pub knee_power_w: Vec<Option<f64>>,
    pub ankle_power_w: Vec<Option<f64>>,
    pub hip_power_w_per_kg: Vec<Option<f64>>,
    pub knee_power_w_per_kg: Vec<Option<f64>>,
    pub ankle_power_w_per_kg: Vec<Option<f64>>,
}

/// The numeric per-frame columns, by their `frames` key, in output order.
pub const FRAME_KEYS: [&str; 18] = [
    "hip_angle_rad",
    "knee_angle_rad",
    "ankle_angle_rad",
    "hip_velocity_rad_per_s",
    "knee_velocity_rad_per_s",
    "ankle_velocity_rad_per_s",
    "hip_moment_nm",
    "knee_moment_nm",
    "ankle_moment_nm",
    "hip_moment_nm_per_kg",
    "knee_moment_nm_per_kg",
    "ankle_moment_nm_per_kg",
    "hip_power_w",
    "knee_power_w",
    "ankle_power_w",
    "hip_power_w_per_kg",
    "knee_power_w_per_kg",
    "ankle_power_w_per_kg",
];

/// The variables that `cycles` normalises, by their `frames` key.
pub const CYCLE_KEYS: [&str; 15] = [
    "hip_angle_rad",
    "knee_angle_rad",
    "ankle_angle_rad",
    "hip_moment_nm",
    "knee_moment_nm",
    "ankle_moment_nm",
    "hip_moment_nm_per_kg",
    "knee_moment_nm_per_kg",
    "ankle_moment_nm_per_kg",
    "hip_power_w",
    "knee_power_w",
    "ankle_power_w",
    "hip_power_w_per_kg",
    "knee_power_w_per_kg",
    "ankle_power_w_per_kg",
];

impl Frames {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// The column `key` of [`CYCLE_KEYS`] as optional numbers.
    pub fn column(&self, key: &str) -> Option<Vec<Option<f64>>> {
        let some = |v: &Vec<f64>| v.iter().map(|&x| Some(x)).collect();
        Some(match key {
            "hip_angle_rad" => some(&self.hip_angle_rad),
            "knee_angle_rad" => some(&self.knee_angle_rad),
            "ankle_angle_rad" => self.ankle_angle_rad.clone(),
            "hip_velocity_rad_per_s" => some(&self.hip_velocity_rad_per_s),
            "knee_velocity_rad_per_s" => some(&self.knee_velocity_rad_per_s),
            "ankle_velocity_rad_per_s" => self.ankle_velocity_rad_per_s.clone(),
            "hip_moment_nm" => self.hip_moment_nm.clone(),
            "knee_moment_nm" => self.knee_moment_nm.clone(),
            "ankle_moment_nm" => self.ankle_moment_nm.clone(),
            "hip_moment_nm_per_kg" => self.hip_moment_nm_per_kg.clone(),
            "knee_moment_nm_per_kg" => self.knee_moment_nm_per_kg.clone(),
            "ankle_moment_nm_per_kg" => self.ankle_moment_nm_per_kg.clone(),
            "hip_power_w" => self.hip_power_w.clone(),
            "knee_power_w" => self.knee_power_w.clone(),
            "ankle_power_w" => self.ankle_power_w.clone(),
            "hip_power_w_per_kg" => self.hip_power_w_per_kg.clone(),
            "knee_power_w_per_kg" => self.knee_power_w_per_kg.clone(),
            "ankle_power_w_per_kg" => self.ankle_power_w_per_kg.clone(),
            _ => return None,
        })
    }
}

/// Filters each column of `x` (zero lag, Winter's correction) if `spec` says so.
pub fn filter_series(x: &mut [f64], rate_hz: f64, spec: FilterSpec) -> Result<(), IdError> {
    if let Some(fc) = spec.cutoff_hz {
        let bq = Biquad::lowpass_corrected(fc, rate_hz, 2)?;
        let y = bq.filtfilt(x)?;
        x.copy_from_slice(&y);
    }
    Ok(())
}

/// Absolute segment angles from (filtered) joint points: theta_i = atan2(dx, -dy) of
/// the segment's proximal-to-distal vector, unwrapped over time.
pub fn angles_from_points(leg: &LegPoints) -> LegAngles {
    let n = leg.points[0].len();
    let mut angles = Vec::with_capacity(3);
    for s in 0..3 {
        let mut a: Vec<f64> = (0..n)
            .map(|k| {
                let (p, d) = (leg.points[s][k], leg.points[s + 1][k]);
                (d[0] - p[0]).atan2(-(d[1] - p[1]))
            })
            .collect();
        signal::unwrap(&mut a);
        angles.push(a);
    }
    LegAngles {
        side: leg.side,
        angles,
        hip: Some(leg.points[0].clone()),
        lengths_m: leg.lengths_m.to_vec(),
    }
}

/// The body for one leg: a link per angle.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Body mass (kg), for the per-kg columns.
    pub mass_kg: f64,
    /// Gravity (m/s^2).
    pub gravity: f64,
    /// Thigh, shank and (if present) foot.
    pub links: Vec<Link>,
}

/// The joint kinematics and moments of one leg over all frames.
///
/// `phases` gives stance or swing per frame; `loads` the foot's ground reaction per
/// frame (`None` in stance: no moment). Swing frames carry no external load. The
/// angles must already be filtered (or be exact); derivatives are central differences
/// at the rate `rate_hz`.
pub fn leg_frames(
    leg: &LegAngles,
    t_s: &[f64],
    rate_hz: f64,
    body: &Body,
    phases: &[Phase],
    loads: &FootLoads,
) -> Frames {
    let n = t_s.len();
    let segs = leg.angles.len();
    let h = 1.0 / rate_hz;
    let mut rates = Vec::with_capacity(segs);
    let mut accs = Vec::with_capacity(segs);
    for a in &leg.angles {
        let (d1, d2) = signal::derivatives(a, h);
        rates.push(d1);
        accs.push(d2);
    }
    let hip_acc: Vec<[f64; 2]> = match &leg.hip {
        Some(hip) => {
            let (_, ax) = signal::derivatives(&hip.iter().map(|p| p[0]).collect::<Vec<_>>(), h);
            let (_, ay) = signal::derivatives(&hip.iter().map(|p| p[1]).collect::<Vec<_>>(), h);
            ax.into_iter().zip(ay).map(|(x, y)| [x, y]).collect()
        }
        None => vec![[0.0, 0.0]; n],
    };
    let mut f = Frames::default();
    let mass = body.mass_kg;
    let mut q = vec![0.0; segs];
    let mut w = vec![0.0; segs];
    let mut al = vec![0.0; segs];
    let mut m = vec![0.0; segs];
    let foot = segs >= 3;
    for k in 0..n {
        for s in 0..segs {
            q[s] = leg.angles[s][k];
            w[s] = rates[s][k];
            al[s] = accs[s][k];
        }
        let phase = phases[k];
        let load = match phase {
            Phase::Swing => Some(None),
            Phase::Stance => loads.get(k).copied().flatten().map(Some),
        };
        let moments = load.map(|l| {
            let at = Instant {
                hip_acceleration: hip_acc[k],
                angles: &q,
                rates: &w,
                accelerations: &al,
            };
            // The load's point is relative to the hip.
            let l = l.map(|mut l| {
                if let Some(hip) = &leg.hip {
                    l.point_m = [l.point_m[0] - hip[k][0], l.point_m[1] - hip[k][1]];
                }
                l
            });
            joint_moments(&body.links, body.gravity, &at, l.as_ref(), &mut m);
            m.clone()
        });
        f.t_s.push(t_s[k]);
        f.side.push(leg.side.name());
        f.phase.push(phase.name());
        let hip_a = q[0];
        let knee_a = q[0] - q[1];
        let hip_v = w[0];
        let knee_v = w[0] - w[1];
        f.hip_angle_rad.push(hip_a);
        f.knee_angle_rad.push(knee_a);
        f.hip_velocity_rad_per_s.push(hip_v);
        f.knee_velocity_rad_per_s.push(knee_v);
        let (ankle_a, ankle_v) = if foot {
            (
                Some(q[2] - q[1] - std::f64::consts::FRAC_PI_2),
                Some(w[2] - w[1]),
            )
        } else {
            (None, None)
        };
        f.ankle_angle_rad.push(ankle_a);
        f.ankle_velocity_rad_per_s.push(ankle_v);
        // Internal moments: hip flexor = M0, knee flexor = -M1, ankle plantarflexor = -M2.
        let hip_m = moments.as_ref().map(|m| m[0]);
        let knee_m = moments.as_ref().map(|m| -m[1]);
        let ankle_m = if foot {
            moments.as_ref().map(|m| -m[2])
        } else {
            None
        };
        // Powers: flexor moment x flexion rate; plantarflexor x plantarflexion rate.
        let hip_p = hip_m.map(|m| m * hip_v);
        let knee_p = knee_m.map(|m| m * knee_v);
        let ankle_p = ankle_m.zip(ankle_v).map(|(m, v)| -m * v);
        let per = |x: Option<f64>| x.map(|v| v / mass);
        f.hip_moment_nm.push(hip_m);
        f.knee_moment_nm.push(knee_m);
        f.ankle_moment_nm.push(ankle_m);
        f.hip_moment_nm_per_kg.push(per(hip_m));
        f.knee_moment_nm_per_kg.push(per(knee_m));
        f.ankle_moment_nm_per_kg.push(per(ankle_m));
        f.hip_power_w.push(hip_p);
        f.knee_power_w.push(knee_p);
        f.ankle_power_w.push(ankle_p);
        f.hip_power_w_per_kg.push(per(hip_p));
        f.knee_power_w_per_kg.push(per(knee_p));
        f.ankle_power_w_per_kg.push(per(ankle_p));
    }
    f
}

/// The phase of each frame of `side` from its events (see [`cycles::phases`]).
pub fn phases_for(events: &[Event], side: Side, t_s: &[f64]) -> Result<Vec<Phase>, IdError> {
    let mine: Vec<Event> = events.iter().filter(|e| e.side == side).cloned().collect();
    if mine.is_empty() {
        return Err(IdError::NoEvents(side.name()));
    }
    Ok(cycles::phases(&mine, t_s))
}

/// Whether any event is a foot strike (for messages).
pub fn has_strikes(events: &[Event], side: Side) -> bool {
    events
        .iter()
        .any(|e| e.side == side && e.kind == EventKind::FootStrike)
}
