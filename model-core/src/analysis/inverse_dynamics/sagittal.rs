//! The sagittal plane of a recording, and the markers and ground reactions in it.
//!
//! - **Vertical**: the lab axis along which the hip is farthest above the ankle on
//!   average (its sign: up).
//! - **Progression** (forward): of the two other axes, the one of the hip's net travel
//!   when the hip travels more than [`OVERGROUND_TRAVEL_M`] over the trial (walking over
//!   ground); otherwise (a treadmill, where the hip stays put) the one of the mean
//!   heel-to-toe direction of the feet. The axis is snapped to the lab axis nearest that
//!   direction, and its sign is the direction's.
//! - Sagittal coordinates: x = p . forward, y = p . up (m). The medio-lateral offset is
//!   dropped; it does not enter moments about the medio-lateral axis.
//!
//! Ground reactions: a plate's force and moment (filtered like the markers) give the
//! centre of pressure on its surface; the force is taken with the sign that pushes the
//! foot up while loaded (the force the ground exerts on the foot). Each stance of a foot
//! takes the plates it loads while alone on the ground ([`assign_loads`]); a stance that
//! shares a plate with the other foot's overlapping stance (both feet on one plate) is
//! left out, with a note.

use serde::Serialize;

use super::cycles::{Interval, Side};
use super::newton_euler::Load;
use super::signal::sample_at;
use super::{FilterSpec, FootLoads, IdError};
use crate::data::force_plate::PlateWrench;

/// Net hip travel (m) above which the walk is over ground (progression from the hip).
pub const OVERGROUND_TRAVEL_M: f64 = 1.0;
/// Normal force (N) below which a plate is unloaded (no centre of pressure).
pub const CONTACT_N: f64 = 20.0;

/// The plane found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Plane {
    /// The vertical lab axis, e.g. `+Z`.
    pub vertical_axis: String,
    /// The forward lab axis, e.g. `-Y`.
    pub progression_axis: String,
    /// How the progression was found.
    pub progression_from: String,
    /// Unit vectors (lab).
    #[serde(skip)]
    pub up: [f64; 3],
    /// Unit vector forward (lab).
    #[serde(skip)]
    pub forward: [f64; 3],
}

fn axis_name(axis: usize, sign: f64) -> String {
    format!(
        "{}{}",
        if sign >= 0.0 { '+' } else { '-' },
        ['X', 'Y', 'Z'][axis]
    )
}

fn unit_axis(axis: usize, sign: f64) -> [f64; 3] {
    let mut v = [0.0; 3];
    v[axis] = sign.signum();
    v
}

fn mean3(p: &[[f64; 3]]) -> [f64; 3] {
    let n = p.len().max(1) as f64;
    [0, 1, 2].map(|a| p.iter().map(|x| x[a]).sum::<f64>() / n)
}

/// The plane from the hips, ankles, heels and toes of the legs given (lab, m).
pub fn find_plane(
    hips: &[&[[f64; 3]]],
    ankles: &[&[[f64; 3]]],
    heels: &[&[[f64; 3]]],
    toes: &[&[[f64; 3]]],
) -> Result<Plane, IdError> {
    let mut rel = [0.0; 3];
    for (h, a) in hips.iter().zip(ankles) {
        let (mh, ma) = (mean3(h), mean3(a));
        for k in 0..3 {
            rel[k] += mh[k] - ma[k];
        }
    }
    let vertical = (0..3)
        .max_by(|&a, &b| rel[a].abs().total_cmp(&rel[b].abs()))
        .unwrap_or(2);
    let up = unit_axis(vertical, rel[vertical]);
    let horizontal: Vec<usize> = (0..3).filter(|&a| a != vertical).collect();
    let hip = hips[0];
    let (first, last) = (hip[0], hip[hip.len() - 1]);
    let travel = [0, 1, 2].map(|a| last[a] - first[a]);
    let travel_h = horizontal
        .iter()
        .map(|&a| travel[a].powi(2))
        .sum::<f64>()
        .sqrt();
    let (dir, from) = if travel_h > OVERGROUND_TRAVEL_M {
        (
            travel,
            format!("the hip's net travel over the trial ({travel_h:.2} m)"),
        )
    } else {
        let mut d = [0.0; 3];
        for (he, to) in heels.iter().zip(toes) {
            let (mh, mt) = (mean3(he), mean3(to));
            for k in 0..3 {
                d[k] += mt[k] - mh[k];
            }
        }
        (
            d,
            format!(
                "the feet's mean heel-to-toe direction (the hip travelled {travel_h:.2} m, a treadmill or walking on the spot)"
            ),
        )
    };
    let fwd_axis = horizontal
        .iter()
        .copied()
        .max_by(|&a, &b| dir[a].abs().total_cmp(&dir[b].abs()))
        .unwrap_or(0);
    if dir[fwd_axis] == 0.0 || !dir[fwd_axis].is_finite() {
        return Err(IdError::Plane(
            "cannot find the direction of progression: the heel and toe markers coincide on average".into(),
        ));
    }
    Ok(Plane {
        vertical_axis: axis_name(vertical, rel[vertical]),
        progression_axis: axis_name(fwd_axis, dir[fwd_axis]),
        progression_from: from,
        up,
        forward: unit_axis(fwd_axis, dir[fwd_axis]),
    })
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Plane {
    /// A lab point (m) in sagittal coordinates.
    pub fn project(&self, p: [f64; 3]) -> [f64; 2] {
        [dot(p, self.forward), dot(p, self.up)]
    }
}

/// A ground reaction over time (lab): the force on the foot (N) and the centre of
/// pressure (m; NaN where unloaded).
#[derive(Clone, Debug, PartialEq)]
pub struct GroundSeries {
    /// Plate name.
    pub name: String,
    /// Rate (Hz).
    pub rate_hz: f64,
    /// Time of sample 0 (s).
    pub t0_s: f64,
    /// Force on the foot per axis and sample (N).
    pub force: [Vec<f64>; 3],
    /// Centre of pressure per axis and sample (m), NaN where unloaded.
    pub cop: [Vec<f64>; 3],
}

impl GroundSeries {
    /// Force and centre of pressure at time `t` (linear interpolation).
    pub fn at(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let s = |v: &Vec<f64>| sample_at(v, self.t0_s, self.rate_hz, t);
        (
            [s(&self.force[0]), s(&self.force[1]), s(&self.force[2])],
            [s(&self.cop[0]), s(&self.cop[1]), s(&self.cop[2])],
        )
    }
}

/// A plate's ground reaction: force and moment filtered like the markers, the centre
/// of pressure from them, the sign chosen so that the force pushes up while loaded.
/// Returns the series and whether the sign was reversed. The plate's surface must be
/// horizontal (its normal along the vertical found).
pub fn ground_from_plate(
    plate: &PlateWrench,
    filter: FilterSpec,
    plane: &Plane,
) -> Result<(GroundSeries, bool), IdError> {
    if dot(plate.normal, plane.up).abs() < 0.99 {
        return Err(IdError::Plane(format!(
            "force plate {} is not horizontal: its normal makes {:.1} deg with the vertical {} found from the markers",
            plate.name,
            dot(plate.normal, plane.up).abs().acos().to_degrees(),
            plane.vertical_axis
        )));
    }
    let mut f = plate.force.clone();
    let mut m = plate.moment.clone();
    for x in f.iter_mut().chain(m.iter_mut()) {
        super::filter_series(x, plate.rate_hz, filter)?;
    }
    let n = plate.samples();
    // The sign: the mean vertical force over loaded samples must push up.
    let vertical: Vec<f64> = (0..n)
        .map(|j| dot([f[0][j], f[1][j], f[2][j]], plane.up))
        .collect();
    let loaded: Vec<f64> = vertical
        .iter()
        .copied()
        .filter(|v| v.abs() > 50.0)
        .collect();
    let reversed = !loaded.is_empty() && loaded.iter().sum::<f64>() < 0.0;
    let sign = if reversed { -1.0 } else { 1.0 };
    let mut force = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let mut cop = [vec![f64::NAN; n], vec![f64::NAN; n], vec![f64::NAN; n]];
    for j in 0..n {
        let fj = [f[0][j], f[1][j], f[2][j]];
        let mj = [m[0][j], m[1][j], m[2][j]];
        for a in 0..3 {
            force[a][j] = sign * fj[a];
        }
        if let Some((p, _free)) = plate.centre_of_pressure(fj, mj, CONTACT_N) {
            for a in 0..3 {
                cop[a][j] = p[a];
            }
        }
    }
    Ok((
        GroundSeries {
            name: plate.name.clone(),
            rate_hz: plate.rate_hz,
            t0_s: plate.t0_s,
            force,
            cop,
        },
        reversed,
    ))
}

/// Which plate each stance of a leg uses (`None`: none usable).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StancePlate {
    /// The stance.
    pub stance: Interval,
    /// The plate's name, if one.
    pub plate: Option<String>,
    /// Why none, if none.
    pub note: Option<String>,
}

/// The plate nearest the foot at `t` among the loaded ones.
fn nearest_plate(grounds: &[GroundSeries], plane: &Plane, foot: [f64; 3], t: f64) -> Option<usize> {
    grounds
        .iter()
        .enumerate()
        .filter_map(|(i, g)| {
            let (f, c) = g.at(t);
            if dot(f, plane.up) < CONTACT_N || c[0].is_nan() {
                return None;
            }
            let r = [c[0] - foot[0], c[1] - foot[1], c[2] - foot[2]];
            let v = dot(r, plane.up);
            let d: f64 = (0..3).map(|a| (r[a] - v * plane.up[a]).powi(2)).sum();
            Some((i, d))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// One leg's stances for the plate assignment.
pub struct LegStances {
    /// Which leg.
    pub side: Side,
    /// Its stances (within the frames).
    pub stances: Vec<Interval>,
    /// The foot's mid position (heel and toe mean, lab, m) at a time, if the leg's
    /// markers were read (a leg only present through its events has none).
    pub foot_at: Option<Box<dyn Fn(f64) -> [f64; 3]>>,
    /// Whether the leg is analysed (loads wanted) or only present through its events.
    pub analysed: bool,
}

fn in_interval(s: &Interval, t: f64) -> bool {
    t + 1e-9 >= s.start_s && t < s.end_s - 1e-9
}

/// Assigns plates to the stances of the legs and builds each analysed leg's loads per
/// frame (`t_s`); returns the loads and the assignment per leg (same order as `legs`).
///
/// A stance's plates are those loaded (normal force at least [`CONTACT_N`]) in at least
/// half of the frames where the foot is alone on the ground (single support: the other
/// foot's stances do not cover the frame); a foot may load two
/// plates at once (a treadmill foot across both belts), and then gets their sum. A stance
/// without single support takes the loaded plate nearest the foot at mid-stance.
/// Overlapping stances of the two feet that share a plate (both feet on one plate in
/// double support) cannot be separated: both are left out, with a note. The combined
/// centre of pressure of several plates is their normal-force-weighted mean.
pub fn assign_loads(
    legs: &[LegStances],
    grounds: &[GroundSeries],
    plane: &Plane,
    t_s: &[f64],
) -> (Vec<FootLoads>, Vec<Vec<StancePlate>>) {
    let loaded = |p: usize, t: f64| dot(grounds[p].at(t).0, plane.up) >= CONTACT_N;
    // The plates of each stance.
    let mut sets: Vec<Vec<Vec<usize>>> = Vec::with_capacity(legs.len());
    for (li, leg) in legs.iter().enumerate() {
        let mut per = Vec::with_capacity(leg.stances.len());
        for s in &leg.stances {
            let single: Vec<f64> = t_s
                .iter()
                .copied()
                .filter(|&t| in_interval(s, t))
                .filter(|&t| {
                    legs.iter()
                        .enumerate()
                        .all(|(lj, o)| lj == li || !o.stances.iter().any(|u| in_interval(u, t)))
                })
                .collect();
            // A plate is the foot's if it is loaded in at least half of the single
            // support (the filtered force's tails at the events do not count).
            let mut set: Vec<usize> = (0..grounds.len())
                .filter(|&p| {
                    let n = single.iter().filter(|&&t| loaded(p, t)).count();
                    !single.is_empty() && 2 * n >= single.len()
                })
                .collect();
            if single.is_empty() {
                let mid = 0.5 * (s.start_s + s.end_s);
                if let Some(f) = &leg.foot_at {
                    set.extend(nearest_plate(grounds, plane, f(mid), mid));
                }
            }
            per.push(set);
        }
        sets.push(per);
    }
    let mut notes: Vec<Vec<Option<String>>> = legs
        .iter()
        .zip(&sets)
        .map(|(leg, per)| {
            per.iter()
                .map(|set| {
                    set.is_empty().then(|| {
                        format!(
                            "no loaded plate under the {} foot: stance left out",
                            leg.side.name()
                        )
                    })
                })
                .collect()
        })
        .collect();
    for a in 0..legs.len() {
        for b in a + 1..legs.len() {
            for i in 0..legs[a].stances.len() {
                for j in 0..legs[b].stances.len() {
                    let (s, u) = (legs[a].stances[i], legs[b].stances[j]);
                    if !(s.start_s < u.end_s && u.start_s < s.end_s) {
                        continue;
                    }
                    let shared: Vec<&str> = sets[a][i]
                        .iter()
                        .filter(|p| sets[b][j].contains(p))
                        .map(|&p| grounds[p].name.as_str())
                        .collect();
                    if !shared.is_empty() {
                        let note = format!(
                            "both feet load {} between {:.2} and {:.2} s: those stances are left out",
                            shared.join(" and "),
                            s.start_s.max(u.start_s),
                            s.end_s.min(u.end_s)
                        );
                        notes[a][i] = Some(note.clone());
                        notes[b][j] = Some(note);
                    }
                }
            }
        }
    }
    let mut all_loads = Vec::with_capacity(legs.len());
    let mut all_assign = Vec::with_capacity(legs.len());
    for (li, leg) in legs.iter().enumerate() {
        let mut loads: FootLoads = vec![None; t_s.len()];
        for (si, s) in leg.stances.iter().enumerate() {
            if notes[li][si].is_some() || !leg.analysed {
                continue;
            }
            for (k, &t) in t_s.iter().enumerate() {
                if !in_interval(s, t) {
                    continue;
                }
                let mut f = [0.0; 3];
                let mut c = [0.0; 3];
                let mut normal = 0.0;
                for &p in &sets[li][si] {
                    let (fp, cp) = grounds[p].at(t);
                    let n = dot(fp, plane.up);
                    if n < CONTACT_N || cp[0].is_nan() {
                        continue;
                    }
                    for a in 0..3 {
                        f[a] += fp[a];
                        c[a] += n * cp[a];
                    }
                    normal += n;
                }
                loads[k] = Some(if normal <= 0.0 {
                    Load::default()
                } else {
                    Load {
                        force_n: plane.project(f),
                        point_m: plane.project([c[0] / normal, c[1] / normal, c[2] / normal]),
                        free_moment_nm: 0.0,
                    }
                });
            }
        }
        all_loads.push(loads);
        all_assign.push(
            leg.stances
                .iter()
                .enumerate()
                .map(|(si, s)| StancePlate {
                    stance: *s,
                    plate: (notes[li][si].is_none() && !sets[li][si].is_empty()).then(|| {
                        sets[li][si]
                            .iter()
                            .map(|&p| grounds[p].name.as_str())
                            .collect::<Vec<_>>()
                            .join("+")
                    }),
                    note: notes[li][si].clone(),
                })
                .collect(),
        );
    }
    (all_loads, all_assign)
}
