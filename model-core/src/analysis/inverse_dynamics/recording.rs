//! A recording for inverse dynamics, whatever its file: the markers the analysis
//! needs (lab, m) at a uniform rate, the gait events, and the ground reactions; and the
//! analysis of one or both legs from it ([`analyse`]).

use std::collections::BTreeMap;

use serde::Serialize;

use super::body::BodyRows;
use super::cycles::{self, CycleCurve, Event, Side, Stride};
use super::newton_euler::Link;
use super::sagittal::{self, GroundSeries, LegStances, Plane, StancePlate};
use super::signal::{bridge_gaps, sample_at};
use super::{
    angles_from_points, filter_series, leg_frames, phases_for, Body, FilterSpec, Frames, IdError,
    LegPoints, CYCLE_KEYS,
};
use crate::data::c3d::C3d;
use crate::data::force_plate::{plates, PlateError};

/// The markers of one leg, by role.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MarkerMap {
    /// Hip joint centre.
    pub hip: String,
    /// Knee.
    pub knee: String,
    /// Ankle (lateral malleolus).
    pub ankle: String,
    /// Heel (events and plane only).
    pub heel: String,
    /// Toe (Winter: head of the second metatarsal).
    pub toe: String,
}

impl MarkerMap {
    /// The labels in the order hip, knee, ankle, toe, heel.
    pub fn labels(&self) -> [&str; 5] {
        [&self.hip, &self.knee, &self.ankle, &self.toe, &self.heel]
    }

    /// The shipped trial's marker set (`fixtures/treadmill_walking.c3d`, marker set
    /// LowerLimb_Trunk_HBM2): the hip joint centre `?FEP` (the femur's proximal point),
    /// the lateral epicondyle `?LEK`, the lateral malleolus `?LM`, the heel `?HEE`, the
    /// head of the second metatarsal `?MT2`, with `?` = `L` or `R`.
    pub fn hbm2(side: Side) -> MarkerMap {
        let p = match side {
            Side::Left => "L",
            Side::Right => "R",
        };
        MarkerMap {
            hip: format!("{p}FEP"),
            knee: format!("{p}LEK"),
            ankle: format!("{p}LM"),
            heel: format!("{p}HEE"),
            toe: format!("{p}MT2"),
        }
    }
}

/// A recording's needed content.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// Marker rate (Hz).
    pub rate_hz: f64,
    /// Time of frame 0 (s).
    pub t0_s: f64,
    /// Number of frames.
    pub frames: usize,
    /// The file's number of frame 0 (1 for a CSV row count from 1).
    pub first_frame_number: usize,
    /// Markers by label (lab, m; NaN in gaps).
    pub markers: BTreeMap<String, Vec<[f64; 3]>>,
    /// Every label the file has (for messages).
    pub available: Vec<String>,
    /// Gait events.
    pub events: Vec<Event>,
    /// Ground reactions (filtered later).
    pub plates: Vec<PlateSource>,
}

/// A ground reaction before filtering: a C3D plate's wrench, or a ready series.
#[derive(Clone, Debug, PartialEq)]
pub enum PlateSource {
    /// A type-2 plate of a C3D file.
    Wrench(crate::data::force_plate::PlateWrench),
    /// Force and centre of pressure as given (a forces CSV).
    Series(GroundSeries),
}

/// Why a recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// A marker label the file does not have.
    #[error("no marker labelled `{label}` ({role}); the file has: {available}")]
    UnknownMarker {
        /// The label asked for.
        label: String,
        /// Its role, e.g. `--marker hip`.
        role: String,
        /// The labels the file has.
        available: String,
    },
    /// The plates could not be read.
    #[error(transparent)]
    Plates(#[from] PlateError),
}

impl Recording {
    /// The markers `wanted` (role, label) of a C3D file (units from `POINT:UNITS`), its
    /// `EVENT` group's foot strikes and foot offs, and its force plates (none if the
    /// file has no `FORCE_PLATFORM` group).
    pub fn from_c3d(c3d: &C3d, wanted: &[(String, String)]) -> Result<Recording, RecordingError> {
        let to_m = match c3d
            .parameter("POINT", "UNITS")
            .and_then(|p| p.strings())
            .and_then(|v| v.first().cloned())
            .unwrap_or_else(|| "mm".into())
            .trim()
            .to_ascii_lowercase()
            .as_str()
        {
            "m" => 1.0,
            "cm" => 0.01,
            _ => 0.001,
        };
        let mut markers = BTreeMap::new();
        for (role, label) in wanted {
            let idx = c3d
                .point_index(label)
                .map_err(|_| RecordingError::UnknownMarker {
                    label: label.clone(),
                    role: role.clone(),
                    available: c3d.point_labels.join(", "),
                })?;
            let xyz: Vec<[f64; 3]> = (0..c3d.frames)
                .map(|f| {
                    c3d.point_at(idx, f)
                        .map(|p| [p[0] * to_m, p[1] * to_m, p[2] * to_m])
                        .unwrap_or([f64::NAN; 3])
                })
                .collect();
            markers.insert(label.clone(), xyz);
        }
        let mut events = Vec::new();
        for e in &c3d.events {
            let side = Side::parse(&e.context);
            let kind = if e.label.eq_ignore_ascii_case("Foot Strike") {
                Some(cycles::EventKind::FootStrike)
            } else if e.label.eq_ignore_ascii_case("Foot Off") {
                Some(cycles::EventKind::FootOff)
            } else {
                None
            };
            if let (Some(side), Some(kind)) = (side, kind) {
                events.push(Event {
                    t_s: e.time_s,
                    side,
                    kind,
                });
            }
        }
        let plates = match plates(c3d) {
            Ok(p) => p.into_iter().map(PlateSource::Wrench).collect(),
            Err(PlateError::NoPlates) => Vec::new(),
            Err(e) => return Err(e.into()),
        };
        Ok(Recording {
            rate_hz: c3d.point_rate_hz,
            t0_s: c3d.time_of_sample(0),
            frames: c3d.frames,
            first_frame_number: c3d.first_frame,
            markers,
            available: c3d.point_labels.clone(),
            events,
            plates,
        })
    }

    /// Times of the frames (s).
    pub fn times(&self) -> Vec<f64> {
        (0..self.frames)
            .map(|k| self.t0_s + k as f64 / self.rate_hz)
            .collect()
    }
}

/// What the analysis is asked.
#[derive(Clone, Debug, PartialEq)]
pub struct Request {
    /// The legs, each with its markers.
    pub legs: Vec<(Side, MarkerMap)>,
    /// Filter of markers and plates.
    pub filter: FilterSpec,
    /// Longest gap bridged (frames).
    pub max_gap: usize,
    /// The body's table rows.
    pub body: BodyRows,
    /// Gravity (m/s^2).
    pub gravity: f64,
}

/// One leg's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LegResult {
    /// Which leg.
    pub side: Side,
    /// Per frame.
    pub frames: Frames,
    /// Strides (foot strike to foot strike).
    pub strides: Vec<Stride>,
    /// Swings (foot off to foot strike).
    pub swings: Vec<cycles::Interval>,
    /// The plate of each stance.
    pub stances: Vec<StancePlate>,
    /// Per variable of [`CYCLE_KEYS`], the mean and SD over strides.
    pub cycles: BTreeMap<String, CycleCurve>,
    /// Mean toe off (% of the cycle).
    pub toe_off_percent: f64,
    /// Segment lengths thigh, shank, foot (m).
    pub lengths_m: [f64; 3],
    /// The links used (SI).
    #[serde(skip)]
    pub links: Vec<Link>,
}

/// The whole analysis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Analysis {
    /// The plane.
    pub plane: Plane,
    /// Per leg.
    pub legs: Vec<LegResult>,
    /// Gaps bridged per marker (count).
    pub gaps_bridged: BTreeMap<String, usize>,
    /// Plates whose force sign was reversed to push the foot up.
    pub plates_reversed: Vec<String>,
    /// Notes (left-out stances and the like).
    pub notes: Vec<String>,
    /// Step length (m): the distance along progression between the ankles at each foot
    /// strike, averaged.
    pub step_length_m: f64,
    /// Cadence (steps/min): 60 / the mean interval between consecutive foot strikes of
    /// alternating feet.
    pub cadence_steps_per_min: f64,
}

/// Inverse dynamics of the legs of `request` over `rec`.
pub fn analyse(rec: &Recording, request: &Request) -> Result<Analysis, IdError> {
    if rec.frames < 10 {
        return Err(IdError::TooShort(rec.frames));
    }
    let t = rec.times();
    // Markers: bridge gaps, filter each coordinate.
    let mut gaps_bridged = BTreeMap::new();
    let mut filtered: BTreeMap<String, Vec<[f64; 3]>> = BTreeMap::new();
    for (_, map) in &request.legs {
        for label in map.labels() {
            if filtered.contains_key(label) {
                continue;
            }
            let raw = rec
                .markers
                .get(label)
                .ok_or_else(|| IdError::Plane(format!("marker `{label}` was not read")))?;
            let mut axes: [Vec<f64>; 3] = [0, 1, 2].map(|a| raw.iter().map(|p| p[a]).collect());
            let mut count = 0;
            for x in axes.iter_mut() {
                count = bridge_gaps(x, request.max_gap).map_err(|g| IdError::Gap {
                    marker: label.to_string(),
                    first: rec.first_frame_number + g.first,
                    last: rec.first_frame_number + g.last,
                    t_first: t[g.first],
                    t_last: t[g.last],
                    what: if g.at_end {
                        "at an end of the trial, where there is nothing to interpolate from".into()
                    } else {
                        format!(
                            "{} frames long; the longest gap bridged is {} frames (--max-gap)",
                            g.last - g.first + 1,
                            request.max_gap
                        )
                    },
                })?;
                filter_series(x, rec.rate_hz, request.filter)?;
            }
            gaps_bridged.insert(label.to_string(), count);
            filtered.insert(
                label.to_string(),
                (0..rec.frames)
                    .map(|k| [axes[0][k], axes[1][k], axes[2][k]])
                    .collect(),
            );
        }
    }
    let get = |l: &str| filtered[l].as_slice();
    let hips: Vec<&[[f64; 3]]> = request.legs.iter().map(|(_, m)| get(&m.hip)).collect();
    let ankles: Vec<&[[f64; 3]]> = request.legs.iter().map(|(_, m)| get(&m.ankle)).collect();
    let heels: Vec<&[[f64; 3]]> = request.legs.iter().map(|(_, m)| get(&m.heel)).collect();
    let toes: Vec<&[[f64; 3]]> = request.legs.iter().map(|(_, m)| get(&m.toe)).collect();
    let plane = sagittal::find_plane(&hips, &ankles, &heels, &toes)?;
    // Ground reactions.
    let mut grounds = Vec::new();
    let mut plates_reversed = Vec::new();
    for p in &rec.plates {
        match p {
            PlateSource::Wrench(w) => {
                let (g, reversed) = sagittal::ground_from_plate(w, request.filter, &plane)?;
                if reversed {
                    plates_reversed.push(g.name.clone());
                }
                grounds.push(g);
            }
            PlateSource::Series(s) => {
                let mut s = s.clone();
                for x in s.force.iter_mut() {
                    filter_series(x, s.rate_hz, request.filter)?;
                }
                grounds.push(s);
            }
        }
    }
    // Stances and loads.
    let (t_first, t_last) = (t[0], t[rec.frames - 1]);
    let mut stance_legs = Vec::new();
    for side in [Side::Left, Side::Right] {
        let events: Vec<Event> = rec
            .events
            .iter()
            .filter(|e| e.side == side)
            .copied()
            .collect();
        let map = request
            .legs
            .iter()
            .find(|(s, _)| *s == side)
            .map(|(_, m)| m);
        if events.is_empty() && map.is_none() {
            continue;
        }
        let foot_at: Option<Box<dyn Fn(f64) -> [f64; 3]>> = map.map(|map| {
            let heel = filtered[&map.heel].clone();
            let toe = filtered[&map.toe].clone();
            let (t0, rate) = (rec.t0_s, rec.rate_hz);
            Box::new(move |tt: f64| {
                [0, 1, 2].map(|a| {
                    let h: Vec<f64> = heel.iter().map(|p| p[a]).collect();
                    let o: Vec<f64> = toe.iter().map(|p| p[a]).collect();
                    0.5 * (sample_at(&h, t0, rate, tt) + sample_at(&o, t0, rate, tt))
                })
            }) as Box<dyn Fn(f64) -> [f64; 3]>
        });
        stance_legs.push(LegStances {
            side,
            stances: cycles::stances(&events, t_first, t_last),
            foot_at,
            analysed: map.is_some(),
        });
    }
    let (all_loads, all_assignments) = sagittal::assign_loads(&stance_legs, &grounds, &plane, &t);
    // Back to the order of the request's legs.
    let mut loads = Vec::new();
    let mut assignments = Vec::new();
    for (side, _) in &request.legs {
        let i = stance_legs
            .iter()
            .position(|l| l.side == *side)
            .unwrap_or(0);
        loads.push(all_loads[i].clone());
        assignments.push(all_assignments[i].clone());
    }
    let mut notes: Vec<String> = Vec::new();
    if grounds.is_empty() {
        notes.push(
            "no force plates: stance is left out; swing, which has no external load, is computed"
                .into(),
        );
    }
    let mut legs = Vec::new();
    for (li, (side, map)) in request.legs.iter().enumerate() {
        let pts = |l: &str| -> Vec<[f64; 2]> { get(l).iter().map(|p| plane.project(*p)).collect() };
        let mean_dist = |a: &str, b: &str| {
            let (pa, pb) = (get(a), get(b));
            pa.iter()
                .zip(pb)
                .map(|(x, y)| {
                    ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
                })
                .sum::<f64>()
                / pa.len() as f64
        };
        let lengths_m = [
            mean_dist(&map.hip, &map.knee),
            mean_dist(&map.knee, &map.ankle),
            mean_dist(&map.ankle, &map.toe),
        ];
        let leg_points = LegPoints {
            side: *side,
            points: [
                pts(&map.hip),
                pts(&map.knee),
                pts(&map.ankle),
                pts(&map.toe),
            ],
            lengths_m,
        };
        let angles = angles_from_points(&leg_points);
        let links: Vec<Link> = (0..3)
            .map(|s| request.body.rows[s].link(lengths_m[s]))
            .collect();
        let body = Body {
            mass_kg: request.body.mass_kg,
            gravity: request.gravity,
            links: links.clone(),
        };
        let phases = phases_for(&rec.events, *side, &t)?;
        let frames = leg_frames(&angles, &t, rec.rate_hz, &body, &phases, &loads[li]);
        let events: Vec<Event> = rec
            .events
            .iter()
            .filter(|e| e.side == *side)
            .copied()
            .collect();
        let strides = cycles::strides(&events)
            .into_iter()
            .filter(|s| s.start_s >= t_first && s.end_s <= t_last)
            .collect::<Vec<_>>();
        let swings = cycles::swings(&events)
            .into_iter()
            .filter(|s| s.start_s >= t_first && s.end_s <= t_last)
            .collect::<Vec<_>>();
        let (curves, toe_off_percent) = cycle_curves(&frames, &strides);
        for a in &assignments[li] {
            if let Some(n) = &a.note {
                if !notes.contains(n) {
                    notes.push(n.clone());
                }
            }
        }
        legs.push(LegResult {
            side: *side,
            frames,
            strides,
            swings,
            stances: assignments[li].clone(),
            cycles: curves,
            toe_off_percent,
            lengths_m,
            links,
        });
    }
    let (step_length_m, cadence_steps_per_min) = step_and_cadence(rec, request, &filtered, &plane);
    Ok(Analysis {
        plane,
        legs,
        gaps_bridged,
        plates_reversed,
        notes,
        step_length_m,
        cadence_steps_per_min,
    })
}

/// The mean and SD over `strides` of every variable of [`CYCLE_KEYS`] that the strides
/// have everywhere, and the mean toe off (% of the cycle; NaN without strides).
fn cycle_curves(frames: &Frames, strides: &[Stride]) -> (BTreeMap<String, CycleCurve>, f64) {
    let mut curves = BTreeMap::new();
    for key in CYCLE_KEYS {
        if let Some(col) = frames.column(key) {
            if let Some(c) = cycles::curve(&frames.t_s, &col, strides) {
                curves.insert(key.to_string(), c);
            }
        }
    }
    let toe_off_percent = if strides.is_empty() {
        f64::NAN
    } else {
        strides.iter().map(|s| s.toe_off_percent()).sum::<f64>() / strides.len() as f64
    };
    (curves, toe_off_percent)
}

/// Step length and cadence from the foot strikes: at each foot strike, the distance
/// along progression from the other foot's ankle to the striking ankle; the cadence
/// from the mean interval between consecutive strikes of alternating feet. Needs both
/// legs' ankle markers; with one leg, the other side's ankle label is guessed by the
/// map's first letter (`R` <-> `L`), else NaN.
fn step_and_cadence(
    rec: &Recording,
    request: &Request,
    filtered: &BTreeMap<String, Vec<[f64; 3]>>,
    plane: &Plane,
) -> (f64, f64) {
    let ankle_of = |side: Side| -> Option<Vec<[f64; 3]>> {
        request
            .legs
            .iter()
            .find(|(s, _)| *s == side)
            .and_then(|(_, m)| filtered.get(&m.ankle).cloned())
    };
    let (Some(l), Some(r)) = (ankle_of(Side::Left), ankle_of(Side::Right)) else {
        return (f64::NAN, f64::NAN);
    };
    let mut strikes: Vec<Event> = rec
        .events
        .iter()
        .filter(|e| e.kind == cycles::EventKind::FootStrike)
        .copied()
        .collect();
    strikes.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    let along = |p: &[[f64; 3]], t: f64| {
        let x: Vec<f64> = p.iter().map(|q| plane.project(*q)[0]).collect();
        sample_at(&x, rec.t0_s, rec.rate_hz, t)
    };
    let mut steps = Vec::new();
    for e in &strikes {
        let (me, other) = match e.side {
            Side::Left => (&l, &r),
            Side::Right => (&r, &l),
        };
        let d = along(me, e.t_s) - along(other, e.t_s);
        if d.is_finite() {
            steps.push(d);
        }
    }
    let mut intervals = Vec::new();
    for w in strikes.windows(2) {
        if w[0].side != w[1].side {
            intervals.push(w[1].t_s - w[0].t_s);
        }
    }
    let mean = |v: &[f64]| {
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    (mean(&steps), 60.0 / mean(&intervals))
}

/// Events from an events CSV's rows (already checked by the reader).
pub fn events_from_rows(rows: &[crate::data::gait_csv::EventRow]) -> Vec<Event> {
    rows.iter()
        .filter_map(|r| {
            let side = Side::parse(&r.side)?;
            let kind = match r.event.as_str() {
                "foot_strike" => cycles::EventKind::FootStrike,
                "foot_off" => cycles::EventKind::FootOff,
                _ => return None,
            };
            Some(Event {
                t_s: r.t_s,
                side,
                kind,
            })
        })
        .collect()
}

impl Recording {
    /// The markers `wanted` (role, label) of a markers CSV, with the events and, if
    /// given, a forces CSV's plates.
    pub fn from_tables(
        markers: &crate::data::gait_csv::MarkerTable,
        events: Vec<Event>,
        forces: Option<&crate::data::gait_csv::ForceTable>,
        wanted: &[(String, String)],
    ) -> Result<Recording, RecordingError> {
        let mut chosen = BTreeMap::new();
        for (role, label) in wanted {
            let i = markers
                .labels
                .iter()
                .position(|l| l == label)
                .ok_or_else(|| RecordingError::UnknownMarker {
                    label: label.clone(),
                    role: role.clone(),
                    available: markers.labels.join(", "),
                })?;
            chosen.insert(label.clone(), markers.xyz[i].clone());
        }
        let plates = forces
            .map(|f| {
                f.plates
                    .iter()
                    .map(|p| {
                        PlateSource::Series(GroundSeries {
                            name: p.name.clone(),
                            rate_hz: f.rate_hz,
                            t0_s: f.t_s[0],
                            force: p.force.clone(),
                            cop: p.cop.clone(),
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        Ok(Recording {
            rate_hz: markers.rate_hz,
            t0_s: markers.t_s[0],
            frames: markers.t_s.len(),
            first_frame_number: 1,
            markers: chosen,
            available: markers.labels.clone(),
            events,
            plates,
        })
    }
}

/// Inverse dynamics of one leg from joint angles (an angles CSV): the thigh and shank
/// lengths from the table for the body height, the foot's (if an ankle column is given)
/// `foot_length_m`; the hip fixed unless the table has its path. Without events every
/// frame is swing (no external load: the paper's free leg).
pub fn analyse_angles(
    table: &crate::data::gait_csv::AngleTable,
    events: &[Event],
    side: Side,
    body: &BodyRows,
    foot_length_m: Option<f64>,
    filter: FilterSpec,
    gravity: f64,
) -> Result<LegResult, IdError> {
    let n = table.t_s.len();
    if n < 10 {
        return Err(IdError::TooShort(n));
    }
    let mut angles = vec![
        table.hip.clone(),
        table
            .hip
            .iter()
            .zip(&table.knee)
            .map(|(h, k)| h - k)
            .collect::<Vec<f64>>(),
    ];
    let mut lengths = vec![body.table_lengths_m[0], body.table_lengths_m[1]];
    if let Some(ankle) = &table.ankle {
        let foot = foot_length_m.ok_or_else(|| IdError::Range {
            field: "--foot-length".into(),
            value: f64::NAN,
            allowed: "a length (e.g. 0.15m, ankle to toe) when the angles include the ankle".into(),
        })?;
        let shank = angles[1].clone();
        angles.push(
            ankle
                .iter()
                .zip(&shank)
                .map(|(a, s)| a + s + std::f64::consts::FRAC_PI_2)
                .collect(),
        );
        lengths.push(foot);
    }
    for a in angles.iter_mut() {
        filter_series(a, table.rate_hz, filter)?;
    }
    let hip = match &table.hip_path {
        Some(p) => {
            let mut x: Vec<f64> = p.iter().map(|q| q[0]).collect();
            let mut y: Vec<f64> = p.iter().map(|q| q[1]).collect();
            filter_series(&mut x, table.rate_hz, filter)?;
            filter_series(&mut y, table.rate_hz, filter)?;
            Some(x.into_iter().zip(y).map(|(a, b)| [a, b]).collect())
        }
        None => None,
    };
    let leg = super::LegAngles {
        side,
        angles,
        hip,
        lengths_m: lengths.clone(),
    };
    let links: Vec<Link> = lengths
        .iter()
        .enumerate()
        .map(|(s, &l)| body.rows[s].link(l))
        .collect();
    let b = Body {
        mass_kg: body.mass_kg,
        gravity,
        links: links.clone(),
    };
    let mine: Vec<Event> = events.iter().filter(|e| e.side == side).copied().collect();
    let phases = if mine.is_empty() {
        vec![cycles::Phase::Swing; n]
    } else {
        cycles::phases(&mine, &table.t_s)
    };
    let frames = leg_frames(&leg, &table.t_s, table.rate_hz, &b, &phases, &vec![None; n]);
    let (t_first, t_last) = (table.t_s[0], table.t_s[n - 1]);
    let strides: Vec<Stride> = cycles::strides(&mine)
        .into_iter()
        .filter(|s| s.start_s >= t_first && s.end_s <= t_last)
        .collect();
    let swings = cycles::swings(&mine)
        .into_iter()
        .filter(|s| s.start_s >= t_first && s.end_s <= t_last)
        .collect();
    let (curves, toe_off_percent) = cycle_curves(&frames, &strides);
    let mut l3 = [f64::NAN; 3];
    for (i, l) in lengths.iter().enumerate() {
        l3[i] = *l;
    }
    Ok(LegResult {
        side,
        frames,
        strides,
        swings,
        stances: Vec::new(),
        cycles: curves,
        toe_off_percent,
        lengths_m: l3,
        links,
    })
}
