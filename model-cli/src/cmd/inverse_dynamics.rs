//! `limb inverse-dynamics` (alias `limb id`, issue 26): joint angles, moments and powers
//! of a gait recording by Newton-Euler from the foot up, per frame and per gait cycle;
//! with `--compare-control`, the measured swing against the minimum-effort swing.
//! Conventions: `docs/inverse-dynamics.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use model_core::analysis::inverse_dynamics::body::{body_rows, BodyRows};
use model_core::analysis::inverse_dynamics::cycles::{percent, CycleCurve, Side};
use model_core::analysis::inverse_dynamics::recording::{
    analyse, analyse_angles, events_from_rows, Analysis, LegResult, MarkerMap, Recording, Request,
};
use model_core::analysis::inverse_dynamics::{FilterSpec, CYCLE_KEYS, FRAME_KEYS};
use model_core::data::bsp::{BspTable, Individual, Sex, MASS_RANGE_KG};
use model_core::data::c3d::C3d;
use model_core::data::gait_csv;
use model_core::data::units;
use model_core::model::chain::STANDARD_GRAVITY;
use serde::Serialize;

use crate::error::{CliError, CliResult};
use crate::output::{check_writable, json_text, print_stdout, write_atomic};
use crate::plot::{three_across, Series};

/// Which legs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SideName {
    /// The left leg.
    Left,
    /// The right leg.
    Right,
    /// Both legs.
    Both,
}

/// Marker presets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Preset {
    /// The shipped trial's marker set (LowerLimb_Trunk_HBM2): ?FEP, ?LEK, ?LM, ?HEE, ?MT2.
    Hbm2,
}

/// Body-segment tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BspName {
    /// Winter (2009) Table 4.1.
    Winter,
    /// de Leva (1996) Table 4.
    DeLeva,
}

/// Arguments of `limb inverse-dynamics`.
#[derive(Args, Debug)]
pub struct InverseDynamicsArgs {
    /// A C3D recording: markers, events (EVENT group) and force plates (type 2).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["markers", "angles"])]
    pub c3d: Option<PathBuf>,
    /// Markers as CSV: t_s, then <label>_x_m,<label>_y_m,<label>_z_m (or _mm) per marker.
    #[arg(long, value_name = "FILE.csv", conflicts_with = "angles")]
    pub markers: Option<PathBuf>,
    /// Joint angles as CSV: t_s,hip_angle_rad,knee_angle_rad[,ankle_angle_rad][,hip_x_m,hip_y_m].
    #[arg(long, value_name = "FILE.csv")]
    pub angles: Option<PathBuf>,
    /// Events as CSV: t_s,side,event (foot_strike|foot_off); replaces a C3D's events.
    #[arg(long, value_name = "FILE.csv")]
    pub events: Option<PathBuf>,
    /// Ground reactions as CSV, per plate <plate>_fx_n,..,_cop_x_m,..,_tz_nm (with --markers).
    #[arg(long, value_name = "FILE.csv")]
    pub forces: Option<PathBuf>,
    /// A marker of the map, ROLE=LABEL (roles hip, knee, ankle, heel, toe); for both legs
    /// prefix the role with left. or right. (e.g. left.hip=LFEP).
    #[arg(long = "marker", value_name = "ROLE=LABEL")]
    pub marker: Vec<String>,
    /// A preset marker map for both legs (the default with --c3d and no --marker).
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
    /// Which leg(s).
    #[arg(long, value_enum, default_value = "both")]
    pub side: SideName,
    /// Body mass with unit (e.g. 55.3kg); default: the C3D's PROCESSING:Bodymass.
    #[arg(long)]
    pub mass: Option<String>,
    /// Body height with unit (e.g. 172cm); default: the C3D's PROCESSING:Height.
    #[arg(long)]
    pub height: Option<String>,
    /// Sex for de Leva's table.
    #[arg(long, default_value = "male")]
    pub sex: String,
    /// Body-segment table for masses, centres of mass and radii of gyration.
    #[arg(long, value_enum, default_value = "winter")]
    pub bsp: BspName,
    /// Overall -3 dB cut-off of the zero-lag Butterworth (e.g. 6Hz), or `off`.
    #[arg(long, default_value = "6Hz")]
    pub cutoff: String,
    /// Longest marker gap bridged by interpolation (frames).
    #[arg(long, default_value_t = 10)]
    pub max_gap: usize,
    /// Foot length ankle to toe, for --angles with an ankle column (e.g. 0.15m).
    #[arg(long)]
    pub foot_length: Option<String>,
    /// Print JSON instead of the report.
    #[arg(long)]
    pub json: bool,
    /// Write the per-frame table as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Write the cycle means and SDs (0-100 %) as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub cycles_out: Option<PathBuf>,
    /// Draw the gait-cycle figure (angle, moment, power; mean +- SD; toe off) as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Compare the measured swing with the minimum-effort swing of `limb control`.
    #[arg(long)]
    pub compare_control: bool,
    /// With --compare-control: draw both over the swing as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub compare_plot: Option<PathBuf>,
}

/// The method, as the JSON's `method` object records it.
#[derive(Clone, Debug, Serialize)]
pub struct Method {
    pub filter: String,
    pub cutoff_hz: Option<f64>,
    pub derivatives: &'static str,
    pub ends: &'static str,
    pub gaps: String,
    pub body_segment_table: &'static str,
    pub body_mass_kg: f64,
    pub body_height_m: f64,
    pub marker_map: BTreeMap<String, BTreeMap<String, String>>,
    pub plane: Option<model_core::analysis::inverse_dynamics::sagittal::Plane>,
    pub conventions: &'static str,
    pub segments: &'static str,
}

const FILTER: &str = "second-order low-pass Butterworth, run forward and backward (zero lag), cut-off corrected for the double pass (Winter 2009, Section 3.4.4: C = 0.802)";
const DERIVATIVES: &str = "central differences of the filtered signals, second order: (x[k+1] - x[k-1]) / 2h and (x[k+1] - 2 x[k] + x[k-1]) / h^2; one-sided second-order differences at the first and last frame";
const ENDS: &str = "the filter extends each end by the odd reflection of 9 samples about the end sample and starts each pass at steady state (SciPy filtfilt's defaults); frames near the ends are less certain";
const CONVENTIONS: &str = "sagittal plane, x forward, y up. hip angle: thigh from the downward vertical, flexion positive (pelvis taken upright); knee angle: flexion positive; ankle angle: dorsiflexion positive, 0 when the ankle-to-toe line is perpendicular to the shank. Moments are internal: hip flexor, knee flexor, ankle plantarflexor positive (N m, and N m/kg of body mass). Power = moment x joint angular velocity in the moment's sense (W, W/kg), generation positive";
const SEGMENTS: &str = "thigh hip -> knee marker, shank knee -> ankle, foot ankle -> toe (centre of mass halfway); lengths are the mean marker distances over the trial; masses, centres of mass and radii of gyration from the table";

#[derive(Serialize)]
struct LegJson<'a> {
    side: &'static str,
    strides: usize,
    swings: usize,
    toe_off_percent: f64,
    segment_lengths_m: [f64; 3],
    stances: &'a [model_core::analysis::inverse_dynamics::sagittal::StancePlate],
}

#[derive(Serialize)]
struct CyclesJson {
    percent: Vec<f64>,
    toe_off_percent: BTreeMap<&'static str, f64>,
    strides: BTreeMap<&'static str, usize>,
    mean: BTreeMap<String, BTreeMap<&'static str, Vec<f64>>>,
    sd: BTreeMap<String, BTreeMap<&'static str, Vec<f64>>>,
}

#[derive(Serialize)]
struct Output<'a> {
    method: &'a Method,
    legs: Vec<LegJson<'a>>,
    frames: serde_json::Value,
    cycles: CyclesJson,
    step_length_m: Option<f64>,
    cadence_steps_per_min: Option<f64>,
    notes: &'a [String],
    #[serde(skip_serializing_if = "Option::is_none")]
    compare_control: Option<serde_json::Value>,
}

fn parse_cutoff(s: &str) -> CliResult<Option<f64>> {
    let t = s.trim();
    if t.eq_ignore_ascii_case("off") {
        return Ok(None);
    }
    let num = t
        .strip_suffix("Hz")
        .or_else(|| t.strip_suffix("hz"))
        .unwrap_or(t)
        .trim();
    match num.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(Some(v)),
        _ => Err(CliError::input(format!(
            "--cutoff {s}: expected a frequency above 0 Hz (e.g. 6Hz) or `off`"
        ))),
    }
}

fn read_text(flag: &str, path: &Path) -> CliResult<String> {
    std::fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("{flag} {}: {e}", path.display())))
}

/// The marker maps per leg from --marker / --preset.
fn marker_maps(args: &InverseDynamicsArgs, sides: &[Side]) -> CliResult<Vec<(Side, MarkerMap)>> {
    let preset = args
        .preset
        .or(if args.marker.is_empty() && args.c3d.is_some() {
            Some(Preset::Hbm2)
        } else {
            None
        });
    let mut maps: BTreeMap<&'static str, BTreeMap<String, String>> = BTreeMap::new();
    for side in sides {
        let m = match preset {
            Some(Preset::Hbm2) => {
                let m = MarkerMap::hbm2(*side);
                [
                    ("hip", m.hip),
                    ("knee", m.knee),
                    ("ankle", m.ankle),
                    ("heel", m.heel),
                    ("toe", m.toe),
                ]
                .into_iter()
                .map(|(r, l)| (r.to_string(), l))
                .collect()
            }
            None => BTreeMap::new(),
        };
        maps.insert(side.name(), m);
    }
    for spec in &args.marker {
        let (role, label) = spec.split_once('=').ok_or_else(|| {
            CliError::input(format!(
                "--marker {spec}: expected ROLE=LABEL, e.g. hip=RFEP"
            ))
        })?;
        let (target, role) = match role.split_once('.') {
            Some((s, r)) => {
                let side = Side::parse(s).ok_or_else(|| {
                    CliError::input(format!("--marker {spec}: the prefix must be left. or right."))
                })?;
                (vec![side], r)
            }
            None if sides.len() == 1 => (sides.to_vec(), role),
            None => {
                return Err(CliError::input(format!(
                    "--marker {spec}: with --side both, prefix the role with left. or right. (e.g. left.{role}={label})"
                )))
            }
        };
        if !["hip", "knee", "ankle", "heel", "toe"].contains(&role) {
            return Err(CliError::input(format!(
                "--marker {spec}: unknown role `{role}`; the roles are hip, knee, ankle, heel, toe"
            )));
        }
        for side in target {
            if let Some(m) = maps.get_mut(side.name()) {
                m.insert(role.to_string(), label.trim().to_string());
            }
        }
    }
    let mut out = Vec::new();
    for side in sides {
        let m = &maps[side.name()];
        let get = |r: &str| {
            m.get(r).cloned().ok_or_else(|| {
                CliError::input(format!(
                    "the {} leg has no `{r}` marker: give --marker {}{r}=LABEL or --preset",
                    side.name(),
                    if sides.len() > 1 {
                        format!("{}.", side.name())
                    } else {
                        String::new()
                    }
                ))
            })
        };
        out.push((
            *side,
            MarkerMap {
                hip: get("hip")?,
                knee: get("knee")?,
                ankle: get("ankle")?,
                heel: get("heel")?,
                toe: get("toe")?,
            },
        ));
    }
    Ok(out)
}

/// Body mass and height: the flags, else the C3D's PROCESSING group.
fn body(args: &InverseDynamicsArgs, c3d: Option<&C3d>) -> CliResult<(Individual, BodyRows)> {
    let from_c3d = |name: &str| {
        c3d.and_then(|c| c.parameter("PROCESSING", name))
            .and_then(|p| p.numbers())
            .and_then(|v| v.first().copied())
    };
    let mass = match &args.mass {
        Some(m) => units::parse_mass(m).map_err(|e| CliError::input(format!("--mass {m}: {e}")))?,
        None => from_c3d("Bodymass").ok_or_else(|| {
            CliError::input("--mass is required (e.g. --mass 55.3kg): the input has no body mass")
        })?,
    };
    let height = match &args.height {
        Some(h) => {
            units::parse_length(h).map_err(|e| CliError::input(format!("--height {h}: {e}")))?
        }
        // PROCESSING:Height is in mm in Vicon files.
        None => from_c3d("Height").map(|h| h / 1000.0).ok_or_else(|| {
            CliError::input(
                "--height is required (e.g. --height 172cm): the input has no body height",
            )
        })?,
    };
    if !(mass >= MASS_RANGE_KG.0 && mass <= MASS_RANGE_KG.1) {
        return Err(CliError::input(format!(
            "--mass {}: a body mass must be within {} to {} kg",
            args.mass.clone().unwrap_or_else(|| format!("{mass} kg")),
            MASS_RANGE_KG.0,
            MASS_RANGE_KG.1
        )));
    }
    let sex: Sex = args
        .sex
        .parse()
        .map_err(|e| CliError::input(format!("--sex {}: {e}", args.sex)))?;
    let individual = Individual::new(height, mass, sex)
        .map_err(|e| CliError::input(format!("--height/--mass: {e}")))?;
    let table = match args.bsp {
        BspName::Winter => BspTable::Winter,
        BspName::DeLeva => BspTable::DeLeva,
    };
    let rows = body_rows(&individual, table).map_err(|e| CliError::input(e.to_string()))?;
    Ok((individual, rows))
}

/// The per-frame columns of all legs, one after the other, as a JSON object of arrays.
fn frames_json(legs: &[LegResult]) -> serde_json::Value {
    let mut obj = serde_json::Map::new();
    let cols: Vec<serde_json::Value> = legs
        .iter()
        .map(|l| serde_json::to_value(&l.frames).unwrap_or(serde_json::Value::Null))
        .collect();
    if let Some(first) = cols.first().and_then(|c| c.as_object()) {
        for key in first.keys() {
            let mut all = Vec::new();
            for c in &cols {
                if let Some(serde_json::Value::Array(a)) = c.get(key) {
                    all.extend(a.iter().cloned());
                }
            }
            obj.insert(key.clone(), serde_json::Value::Array(all));
        }
    }
    serde_json::Value::Object(obj)
}

fn cycles_json(legs: &[LegResult]) -> CyclesJson {
    let mut mean: BTreeMap<String, BTreeMap<&'static str, Vec<f64>>> = BTreeMap::new();
    let mut sd: BTreeMap<String, BTreeMap<&'static str, Vec<f64>>> = BTreeMap::new();
    for l in legs {
        for (key, c) in &l.cycles {
            mean.entry(key.clone())
                .or_default()
                .insert(l.side.name(), c.mean.clone());
            sd.entry(key.clone())
                .or_default()
                .insert(l.side.name(), c.sd.clone());
        }
    }
    CyclesJson {
        percent: percent(),
        toe_off_percent: legs
            .iter()
            .map(|l| (l.side.name(), l.toe_off_percent))
            .collect(),
        strides: legs
            .iter()
            .map(|l| (l.side.name(), l.strides.len()))
            .collect(),
        mean,
        sd,
    }
}

fn cell(x: Option<f64>) -> String {
    x.map(|v| format!("{v}")).unwrap_or_default()
}

/// The per-frame CSV.
fn frames_csv(legs: &[LegResult]) -> String {
    let keys = FRAME_KEYS;
    let mut s = format!("t_s,side,phase,{}\n", keys.join(","));
    for l in legs {
        let cols: Vec<Vec<Option<f64>>> = keys
            .iter()
            .map(|k| l.frames.column(k).unwrap_or_default())
            .collect();
        for k in 0..l.frames.len() {
            s.push_str(&format!(
                "{},{},{}",
                l.frames.t_s[k], l.frames.side[k], l.frames.phase[k]
            ));
            for c in &cols {
                s.push(',');
                s.push_str(&cell(c[k]));
            }
            s.push('\n');
        }
    }
    s
}

/// The cycle CSV: percent, side, then mean and SD of each variable.
fn cycles_csv(legs: &[LegResult]) -> String {
    let mut head = vec!["percent".to_string(), "side".to_string()];
    for k in CYCLE_KEYS {
        head.push(format!("{k}_mean"));
        head.push(format!("{k}_sd"));
    }
    let mut s = head.join(",") + "\n";
    for l in legs {
        for p in 0..=100 {
            s.push_str(&format!("{p},{}", l.side.name()));
            for k in CYCLE_KEYS {
                let c = l.cycles.get(k);
                s.push(',');
                s.push_str(&cell(c.map(|c| c.mean[p])));
                s.push(',');
                s.push_str(&cell(c.map(|c| c.sd[p])));
            }
            s.push('\n');
        }
    }
    s
}

/// A labelled curve of the figure: (label, x, y).
type Curve = (String, Vec<f64>, Vec<f64>);

/// A quantity of the figure: its cycle key and the scale to the plotted unit.
type Quantity = (String, fn(f64) -> f64);

/// A leg's mean and mean +- SD of one cycle quantity, each value through `scale`, as
/// three labelled curves against % cycle.
fn band(side: &str, x: &[f64], c: &CycleCurve, scale: impl Fn(f64) -> f64) -> [Curve; 3] {
    let mean: Vec<f64> = c.mean.iter().map(|&v| scale(v)).collect();
    let sd: Vec<f64> = c.sd.iter().map(|&v| scale(v).abs()).collect();
    let shifted = |sign: f64| mean.iter().zip(&sd).map(|(m, s)| m + sign * s).collect();
    let (plus, minus) = (shifted(1.0), shifted(-1.0));
    [
        (format!("{side} mean"), x.to_vec(), mean),
        (format!("{side} +SD"), x.to_vec(), plus),
        (format!("{side} -SD"), x.to_vec(), minus),
    ]
}

/// The gait-cycle figure: per joint, angle (deg), moment (N m/kg) and power (W/kg)
/// against % cycle, mean and mean +- SD per leg, toe off as a vertical line in each
/// panel.
fn cycle_figure(legs: &[LegResult]) -> CliResult<String> {
    let x = percent();
    let mut panels: Vec<String> = Vec::new();
    for joint in ["hip", "knee", "ankle"] {
        // angle, moment, power
        let quantities: [Quantity; 3] = [
            (format!("{joint}_angle_rad"), f64::to_degrees),
            (format!("{joint}_moment_nm_per_kg"), |v| v),
            (format!("{joint}_power_w_per_kg"), |v| v),
        ];
        let mut curves: [Vec<Curve>; 3] = Default::default();
        for l in legs {
            let side = l.side.name();
            for ((key, scale), out) in quantities.iter().zip(curves.iter_mut()) {
                if let Some(c) = l.cycles.get(key) {
                    out.extend(band(side, &x, c, scale));
                }
            }
        }
        for l in legs {
            let to = l.toe_off_percent;
            if !to.is_finite() {
                continue;
            }
            for out in curves.iter_mut() {
                let (lo, hi) = out
                    .iter()
                    .flat_map(|o| o.2.iter().copied())
                    .filter(|v| v.is_finite())
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                        (a.min(v), b.max(v))
                    });
                if lo.is_finite() {
                    out.push((
                        format!("{} toe off {to:.0} %", l.side.name()),
                        vec![to, to],
                        vec![lo, hi],
                    ));
                }
            }
        }
        let series: Vec<Vec<Series>> = curves
            .iter()
            .map(|c| {
                c.iter()
                    .map(|(l, x, y)| Series { label: l, x, y })
                    .collect()
            })
            .collect();
        panels.push(three_across(
            &format!("{joint}: mean +- SD over strides"),
            [
                (
                    &format!("{joint} angle"),
                    "gait cycle [%]",
                    "angle [deg]",
                    &series[0],
                ),
                (
                    &format!("{joint} moment"),
                    "gait cycle [%]",
                    "moment [N m/kg]",
                    &series[1],
                ),
                (
                    &format!("{joint} power"),
                    "gait cycle [%]",
                    "power [W/kg]",
                    &series[2],
                ),
            ],
        )?);
    }
    // Stack the three SVGs vertically in one document.
    let mut out =
        String::from("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"1500\" height=\"1380\">\n");
    for (i, p) in panels.iter().enumerate() {
        let body = p.split_once('>').map(|(_, b)| b).unwrap_or(p);
        let body = body.rsplit_once("</svg>").map(|(b, _)| b).unwrap_or(body);
        out.push_str(&format!(
            "<g transform=\"translate(0,{})\">{body}</g>\n",
            460 * i
        ));
    }
    out.push_str("</svg>\n");
    Ok(out)
}

/// Runs `limb inverse-dynamics`.
pub fn run(args: &InverseDynamicsArgs) -> CliResult {
    for p in [&args.out, &args.cycles_out, &args.plot, &args.compare_plot]
        .into_iter()
        .flatten()
    {
        check_writable(p)?;
    }
    let cutoff_hz = parse_cutoff(&args.cutoff)?;
    let filter = FilterSpec { cutoff_hz };
    let sides: Vec<Side> = match args.side {
        SideName::Left => vec![Side::Left],
        SideName::Right => vec![Side::Right],
        SideName::Both => vec![Side::Left, Side::Right],
    };
    let events_csv = match &args.events {
        Some(p) => Some(events_from_rows(
            &gait_csv::read_events(&read_text("--events", p)?)
                .map_err(|e| CliError::input(format!("--events {}: {e}", p.display())))?,
        )),
        None => None,
    };
    let c3d = match &args.c3d {
        Some(p) => {
            Some(C3d::read(p).map_err(|e| CliError::input(format!("--c3d {}: {e}", p.display())))?)
        }
        None => None,
    };
    let (individual, rows) = body(args, c3d.as_ref())?;
    let mut method = Method {
        filter: if cutoff_hz.is_some() { FILTER.into() } else { "none (--cutoff off)".into() },
        cutoff_hz,
        derivatives: DERIVATIVES,
        ends: ENDS,
        gaps: format!(
            "interior marker gaps of up to {} frames bridged by a cubic Hermite before filtering; longer gaps and gaps at an end are errors",
            args.max_gap
        ),
        body_segment_table: rows.table.as_str(),
        body_mass_kg: individual.mass_kg,
        body_height_m: individual.height_m,
        marker_map: BTreeMap::new(),
        plane: None,
        conventions: CONVENTIONS,
        segments: SEGMENTS,
    };
    let (legs, analysis): (Vec<LegResult>, Option<Analysis>) = if let Some(path) = &args.angles {
        if sides.len() != 1 {
            return Err(CliError::input(
                "--angles holds one leg: give --side left or --side right",
            ));
        }
        if args.forces.is_some() {
            return Err(CliError::input(
                "--forces needs marker positions (--markers or --c3d) to place the centre of pressure; with --angles, stance is left out",
            ));
        }
        let table = gait_csv::read_angles(&read_text("--angles", path)?)
            .map_err(|e| CliError::input(format!("--angles {}: {e}", path.display())))?;
        let foot = match &args.foot_length {
            Some(f) => Some(
                units::parse_length(f)
                    .map_err(|e| CliError::input(format!("--foot-length {f}: {e}")))?,
            ),
            None => None,
        };
        let leg = analyse_angles(
            &table,
            events_csv.as_deref().unwrap_or(&[]),
            sides[0],
            &rows,
            foot,
            filter,
            STANDARD_GRAVITY,
        )
        .map_err(|e| CliError::input(e.to_string()))?;
        (vec![leg], None)
    } else {
        let maps = marker_maps(args, &sides)?;
        let wanted: Vec<(String, String)> = maps
            .iter()
            .flat_map(|(side, m)| {
                [
                    ("hip", &m.hip),
                    ("knee", &m.knee),
                    ("ankle", &m.ankle),
                    ("heel", &m.heel),
                    ("toe", &m.toe),
                ]
                .into_iter()
                .map(move |(r, l)| (format!("--marker {}.{r}", side.name()), l.clone()))
            })
            .collect();
        for (side, m) in &maps {
            method.marker_map.insert(
                side.name().to_string(),
                [
                    ("hip", &m.hip),
                    ("knee", &m.knee),
                    ("ankle", &m.ankle),
                    ("heel", &m.heel),
                    ("toe", &m.toe),
                ]
                .into_iter()
                .map(|(r, l)| (r.to_string(), l.clone()))
                .collect(),
            );
        }
        let mut rec = if let Some(c) = &c3d {
            Recording::from_c3d(c, &wanted).map_err(|e| CliError::input(format!("--c3d: {e}")))?
        } else if let Some(p) = &args.markers {
            let table = gait_csv::read_markers(&read_text("--markers", p)?)
                .map_err(|e| CliError::input(format!("--markers {}: {e}", p.display())))?;
            let forces = match &args.forces {
                Some(f) => Some(
                    gait_csv::read_forces(&read_text("--forces", f)?)
                        .map_err(|e| CliError::input(format!("--forces {}: {e}", f.display())))?,
                ),
                None => None,
            };
            let events = events_csv.clone().ok_or_else(|| {
                CliError::input(
                    "--markers needs --events FILE.csv (t_s,side,event) for the phases and cycles",
                )
            })?;
            Recording::from_tables(&table, events, forces.as_ref(), &wanted)
                .map_err(|e| CliError::input(format!("--markers: {e}")))?
        } else {
            return Err(CliError::input(
                "give the recording: --c3d FILE, --markers FILE.csv or --angles FILE.csv",
            ));
        };
        if let Some(e) = &events_csv {
            rec.events = e.clone();
        }
        if rec.events.is_empty() {
            return Err(CliError::input(
                "the recording has no foot-strike or foot-off events: give --events FILE.csv (t_s,side,event)",
            ));
        }
        if rec.plates.is_empty() && args.c3d.is_some() {
            return Err(CliError::input(
                "--c3d: the file has no force plates (FORCE_PLATFORM group); without plates use --markers with --events, where stance is left out",
            ));
        }
        let request = Request {
            legs: maps,
            filter,
            max_gap: args.max_gap,
            body: rows.clone(),
            gravity: STANDARD_GRAVITY,
        };
        let a = analyse(&rec, &request).map_err(|e| CliError::input(e.to_string()))?;
        method.plane = Some(a.plane.clone());
        (a.legs.clone(), Some(a))
    };
    let notes: Vec<String> = analysis
        .as_ref()
        .map(|a| a.notes.clone())
        .unwrap_or_default();
    let compare = if args.compare_control {
        let a = analysis.as_ref().ok_or_else(|| {
            CliError::input("--compare-control needs a recording with both legs' ankles (--c3d or --markers) for the step length and cadence")
        })?;
        Some(super::inverse_dynamics_compare::compare(
            a,
            &rows,
            args.compare_plot.as_deref(),
        )?)
    } else {
        None
    };
    if let Some(p) = &args.out {
        write_atomic(p, frames_csv(&legs).as_bytes())?;
    }
    if let Some(p) = &args.cycles_out {
        write_atomic(p, cycles_csv(&legs).as_bytes())?;
    }
    if let Some(p) = &args.plot {
        write_atomic(p, cycle_figure(&legs)?.as_bytes())?;
    }
    let finite = |x: f64| x.is_finite().then_some(x);
    if args.json {
        let out = Output {
            method: &method,
            legs: legs
                .iter()
                .map(|l| LegJson {
                    side: l.side.name(),
                    strides: l.strides.len(),
                    swings: l.swings.len(),
                    toe_off_percent: l.toe_off_percent,
                    segment_lengths_m: l.lengths_m,
                    stances: &l.stances,
                })
                .collect(),
            frames: frames_json(&legs),
            cycles: cycles_json(&legs),
            step_length_m: analysis.as_ref().and_then(|a| finite(a.step_length_m)),
            cadence_steps_per_min: analysis
                .as_ref()
                .and_then(|a| finite(a.cadence_steps_per_min)),
            notes: &notes,
            compare_control: compare.as_ref().map(|c| c.json.clone()),
        };
        return print_stdout(&json_text(&out)?);
    }
    print_stdout(&report(
        &method,
        &legs,
        analysis.as_ref(),
        &notes,
        compare.as_ref(),
    ))
}

fn peak(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

fn report(
    method: &Method,
    legs: &[LegResult],
    analysis: Option<&Analysis>,
    notes: &[String],
    compare: Option<&super::inverse_dynamics_compare::Comparison>,
) -> String {
    let mut s = String::from(
        "limb inverse-dynamics: sagittal joint moments by Newton-Euler from the foot up\n\n",
    );
    s.push_str(&format!(
        "body: {:.1} kg, {:.3} m, table {}; filter: {}; cut-off {}\n",
        method.body_mass_kg,
        method.body_height_m,
        method.body_segment_table,
        method.filter,
        method
            .cutoff_hz
            .map(|c| format!("{c} Hz"))
            .unwrap_or_else(|| "none".into())
    ));
    if let Some(p) = &method.plane {
        s.push_str(&format!(
            "plane: vertical {}, progression {} (from {})\n",
            p.vertical_axis, p.progression_axis, p.progression_from
        ));
    }
    if let Some(a) = analysis {
        if a.step_length_m.is_finite() {
            s.push_str(&format!(
                "step length {:.3} m, cadence {:.1} steps/min\n",
                a.step_length_m, a.cadence_steps_per_min
            ));
        }
    }
    s.push('\n');
    for l in legs {
        s.push_str(&format!(
            "{} leg: {} strides, {} swings, toe off at {:.1} % of the cycle; segments {:.3}, {:.3}, {:.3} m\n",
            l.side.name(),
            l.strides.len(),
            l.swings.len(),
            l.toe_off_percent,
            l.lengths_m[0],
            l.lengths_m[1],
            l.lengths_m[2]
        ));
        for joint in ["hip", "knee", "ankle"] {
            let (Some(a), Some(m), Some(p)) = (
                l.cycles.get(&format!("{joint}_angle_rad")),
                l.cycles.get(&format!("{joint}_moment_nm_per_kg")),
                l.cycles.get(&format!("{joint}_power_w_per_kg")),
            ) else {
                continue;
            };
            let (alo, ahi) = peak(&a.mean);
            let (mlo, mhi) = peak(&m.mean);
            let (plo, phi) = peak(&p.mean);
            s.push_str(&format!(
                "  {joint:<5} angle {:6.1} .. {:5.1} deg   moment {:6.2} .. {:5.2} N m/kg   power {:6.2} .. {:5.2} W/kg  (mean cycle, {} strides)\n",
                alo.to_degrees(), ahi.to_degrees(), mlo, mhi, plo, phi, m.strides
            ));
        }
    }
    s.push_str("\nsigns: hip and knee flexor, ankle plantarflexor moments positive; flexion and dorsiflexion positive\n");
    for n in notes {
        s.push_str(&format!("note: {n}\n"));
    }
    if let Some(c) = compare {
        s.push('\n');
        s.push_str(&c.text);
    }
    s
}
