//! The report's section "How far is real walking from minimum effort?" (issue 26): the
//! shipped treadmill trial, both legs, through `limb inverse-dynamics`, the recording
//! system's own (Plug-in-Gait) moments beside limb's, and the minimum-effort swing of
//! `limb control` at the subject's step length and cadence.

use std::fmt::Write;

use model_core::analysis::inverse_dynamics::body::body_rows;
use model_core::analysis::inverse_dynamics::cycles::Side;
use model_core::analysis::inverse_dynamics::recording::{
    analyse, Analysis, MarkerMap, Recording, Request,
};
use model_core::analysis::inverse_dynamics::signal::correlation;
use model_core::analysis::inverse_dynamics::FilterSpec;
use model_core::control::measured::{compare_with_minimum_effort, EffortComparison};
use model_core::control::DEFAULT_NODES;
use model_core::data::bsp::{BspTable, Individual, Sex};
use model_core::data::c3d::C3d;
use model_core::model::chain::STANDARD_GRAVITY;

use crate::error::{CliError, CliResult};
use crate::plot::{side_by_side, Series};

/// The shipped trial, embedded so that the report runs from any directory.
const TRIAL: &[u8] = include_bytes!("../../../../fixtures/treadmill_walking.c3d");
/// The section's figure.
pub const FIGURE_FILE: &str = "figures/measured_vs_minimum_effort.svg";

/// The section: its Markdown, its figure (file name, SVG) and its numbers.
pub struct Section {
    pub markdown: String,
    pub figure: (String, String),
    pub data: serde_json::Value,
}

/// Mean over the swings of a per-frame series, each swing resampled to 101 points.
fn swing_mean(t: &[f64], y: &[Option<f64>], swings: &[(f64, f64)]) -> Vec<f64> {
    let curves: Vec<Vec<f64>> = swings
        .iter()
        .filter_map(|&(a, b)| {
            (0..=100)
                .map(|p| {
                    model_core::analysis::inverse_dynamics::cycles::interpolate(
                        t,
                        y,
                        a + (b - a) * p as f64 / 100.0,
                    )
                })
                .collect::<Option<Vec<f64>>>()
        })
        .collect();
    let n = curves.len().max(1) as f64;
    (0..=100)
        .map(|p| curves.iter().map(|c| c[p]).sum::<f64>() / n)
        .collect()
}

fn peaks(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

/// Runs the trial and the comparison and renders them.
pub fn section() -> CliResult<Section> {
    let c3d =
        C3d::from_bytes(TRIAL).map_err(|e| CliError::failure(format!("the shipped trial: {e}")))?;
    let legs: Vec<(Side, MarkerMap)> = [Side::Left, Side::Right]
        .into_iter()
        .map(|s| (s, MarkerMap::hbm2(s)))
        .collect();
    let wanted: Vec<(String, String)> = legs
        .iter()
        .flat_map(|(_, m)| m.labels().map(|l| ("marker".to_string(), l.to_string())))
        .collect();
    let fail = |e: String| CliError::failure(format!("the shipped trial: {e}"));
    let rec = Recording::from_c3d(&c3d, &wanted).map_err(|e| fail(e.to_string()))?;
    let number = |name: &str| {
        c3d.parameter("PROCESSING", name)
            .and_then(|p| p.numbers())
            .and_then(|v| v.first().copied())
    };
    let mass = number("Bodymass").ok_or_else(|| fail("no PROCESSING:Bodymass".into()))?;
    let height = number("Height").ok_or_else(|| fail("no PROCESSING:Height".into()))? / 1000.0;
    let individual = Individual::new(height, mass, Sex::Male).map_err(|e| fail(e.to_string()))?;
    let request = Request {
        legs,
        filter: FilterSpec {
            cutoff_hz: Some(6.0),
        },
        max_gap: 10,
        body: body_rows(&individual, BspTable::Winter).map_err(|e| fail(e.to_string()))?,
        gravity: STANDARD_GRAVITY,
    };
    let a = analyse(&rec, &request).map_err(|e| fail(e.to_string()))?;
    let cmp = compare_with_minimum_effort(&a, STANDARD_GRAVITY, DEFAULT_NODES)
        .map_err(|e| fail(e.to_string()))?;
    render(&c3d, &a, &cmp, mass)
}

fn render(c3d: &C3d, a: &Analysis, cmp: &EffortComparison, mass: f64) -> CliResult<Section> {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "\n## 10. How far is real walking from minimum effort?\n"
    );
    let _ = writeln!(
        md,
        "The shipped treadmill trial (`fixtures/treadmill_walking.c3d`: {:.1} kg, {:.2} m) through `limb inverse-dynamics` (Winter's table, 6 Hz zero-lag Butterworth, Newton-Euler from the foot up; `docs/inverse-dynamics.md`). Plane: vertical {}, progression {} (from {}). Measured step length {:.3} m, cadence {:.1} steps/min; {} and {} swings (left, right).\n",
        mass,
        individual_height(c3d),
        a.plane.vertical_axis,
        a.plane.progression_axis,
        a.plane.progression_from,
        a.step_length_m,
        a.cadence_steps_per_min,
        a.legs[0].swings.len(),
        a.legs[1].swings.len()
    );
    let _ = writeln!(md, "Swing moments (foot off to foot strike), flexor positive, N m/kg; the recording system's (Plug-in-Gait `?HipMoment`, `?KneeMoment`, X, N mm/kg, extensor positive) converted to N m/kg and flexor positive; r is the correlation of limb's and the system's per-frame swing moments in the system's own sign.\n");
    let _ = writeln!(md, "| leg | joint | limb min .. max | recording system min .. max | r (frames) | minimum effort min .. max |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    let mut data_rows = Vec::new();
    let mut curves: Vec<(String, Vec<f64>, String)> = Vec::new();
    for (li, leg) in a.legs.iter().enumerate() {
        let prefix = if leg.side == Side::Left { "L" } else { "R" };
        let swings: Vec<(f64, f64)> = leg.swings.iter().map(|s| (s.start_s, s.end_s)).collect();
        for (joint, ours, key, pred) in [
            (
                "hip",
                &leg.frames.hip_moment_nm_per_kg,
                "Hip",
                &cmp.predicted_curve.hip_nm,
            ),
            (
                "knee",
                &leg.frames.knee_moment_nm_per_kg,
                "Knee",
                &cmp.predicted_curve.knee_nm,
            ),
        ] {
            let theirs = c3d
                .point_component(&format!("{prefix}{key}Moment"), 0)
                .map_err(|e| CliError::failure(e.to_string()))?;
            // N mm/kg, extensor positive -> N m/kg, flexor positive.
            let theirs_flexor: Vec<Option<f64>> = theirs
                .iter()
                .map(|v| v.is_finite().then_some(-v / 1000.0))
                .collect();
            let (mut x, mut y) = (Vec::new(), Vec::new());
            for k in 0..leg.frames.len() {
                if leg.frames.phase[k] == "swing" {
                    if let (Some(m), true) = (ours[k], theirs[k].is_finite()) {
                        x.push(m);
                        y.push(theirs[k]);
                    }
                }
            }
            let r = correlation(&x, &y);
            let ours_mean = swing_mean(&leg.frames.t_s, ours, &swings);
            let theirs_mean = swing_mean(&leg.frames.t_s, &theirs_flexor, &swings);
            let pred_kg: Vec<f64> = pred.iter().map(|v| v / mass).collect();
            let (o0, o1) = peaks(&ours_mean);
            let (t0, t1) = peaks(&theirs_mean);
            let (p0, p1) = peaks(&pred_kg);
            let _ = writeln!(
                md,
                "| {} | {joint} | {o0:.3} .. {o1:.3} | {t0:.3} .. {t1:.3} | {r:.3} ({}) | {p0:.3} .. {p1:.3} |",
                leg.side.name(),
                x.len()
            );
            data_rows.push(serde_json::json!({
                "leg": leg.side.name(), "joint": joint, "correlation": r, "frames": x.len(),
                "limb_mean_swing_nm_per_kg": ours_mean, "system_mean_swing_nm_per_kg": theirs_mean,
            }));
            if li == 1 {
                curves.push((
                    format!("{joint}: limb (right)"),
                    ours_mean,
                    joint.to_string(),
                ));
                curves.push((
                    format!("{joint}: recording system (right)"),
                    theirs_mean,
                    joint.to_string(),
                ));
                curves.push((
                    format!("{joint}: minimum effort"),
                    pred_kg,
                    joint.to_string(),
                ));
            }
        }
    }
    let _ = writeln!(md, "\nEffort over the swing, int tau^2 dt (N^2 m^2 s), measured (mean over both legs' swings) and least (the forward half of the minimum-effort stride of `limb control`, hip and knee actuated, no hyperextension, the foot lumped into the shank):\n");
    if cmp.status != "optimal" {
        let _ = writeln!(md, "The SQP ended `{}`: the minimum-effort columns below are its last iterate, not a minimum, and no ratio is claimed from them.\n", cmp.status);
    }
    let _ = writeln!(
        md,
        "| joint | measured | minimum effort | ratio | measured RMS (N m) | minimum RMS (N m) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for j in &cmp.joints {
        let _ = writeln!(
            md,
            "| {} | {:.3} | {:.3} | {:.2} | {:.2} | {:.2} |",
            j.joint,
            j.measured.effort_n2m2s,
            j.predicted.effort_n2m2s,
            j.effort_ratio,
            j.measured.rms_nm,
            j.predicted.rms_nm
        );
    }
    let _ = writeln!(md, "\n**{}.**\n", capitalise(&cmp.summary));
    let _ = writeln!(md, "Where and why the three differ:\n");
    let _ = writeln!(md, "- limb against the recording system: both are inverse dynamics of the same markers, and in swing, with no external load, they differ only in the model. Plug-in-Gait works in 3D with joint centres (the knee and ankle centres lie medial of the lateral markers limb uses), expresses the moments in the distal segment's frame, and takes the hip relative to a moving pelvis; limb projects onto one sagittal plane with the pelvis upright. The shapes agree (the correlations above); the sizes do not: limb's swing moments are smaller, by up to a factor of 3 at the hip. That difference is not explained here.");
    let _ = writeln!(md, "- measured against minimum effort: the control's leg is a periodic pendulum with no stance, so its step lasts half a stride ({:.3} s), longer than the measured swing ({:.3} s, toe off to heel strike). The two efforts are therefore taken over different durations, and the RMS columns compare them per unit time.", cmp.joints[0].predicted.duration_s, cmp.joints[0].measured.duration_s);
    let _ = writeln!(md, "- The ankle is not compared: the two-segment control has no ankle (the N-segment control will). Reproduce: `limb id --c3d fixtures/treadmill_walking.c3d --compare-control --compare-plot swing.svg`.\n");
    let _ = writeln!(
        md,
        "![Swing moments: limb, the recording system, minimum effort]({FIGURE_FILE})\n"
    );
    let x: Vec<f64> = (0..=100).map(|p| p as f64).collect();
    let hip: Vec<Series> = curves
        .iter()
        .filter(|c| c.2 == "hip")
        .map(|c| Series {
            label: &c.0,
            x: &x,
            y: &c.1,
        })
        .collect();
    let knee: Vec<Series> = curves
        .iter()
        .filter(|c| c.2 == "knee")
        .map(|c| Series {
            label: &c.0,
            x: &x,
            y: &c.1,
        })
        .collect();
    let svg = side_by_side(
        "Swing moments: limb, the recording system, minimum effort",
        ("hip flexor moment", "swing [%]", "moment [N m/kg]", &hip),
        ("knee flexor moment", "swing [%]", "moment [N m/kg]", &knee),
    )?;
    Ok(Section {
        markdown: md,
        figure: (FIGURE_FILE.to_string(), svg),
        data: serde_json::json!({
            "step_length_m": a.step_length_m,
            "cadence_steps_per_min": a.cadence_steps_per_min,
            "swings": [a.legs[0].swings.len(), a.legs[1].swings.len()],
            "swing_moments": data_rows,
            "comparison": cmp,
        }),
    })
}

fn individual_height(c3d: &C3d) -> f64 {
    c3d.parameter("PROCESSING", "Height")
        .and_then(|p| p.numbers())
        .and_then(|v| v.first().copied())
        .map(|h| h / 1000.0)
        .unwrap_or(f64::NAN)
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}
