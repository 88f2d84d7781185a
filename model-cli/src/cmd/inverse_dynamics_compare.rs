//! `limb inverse-dynamics --compare-control`: the measured swing against the
//! minimum-effort swing of `limb control` at the subject's step length and cadence
//! (`model_core::control::measured`), rendered as text, JSON and a figure.

use std::path::Path;

use model_core::analysis::inverse_dynamics::body::BodyRows;
use model_core::analysis::inverse_dynamics::recording::Analysis;
use model_core::control::measured::{compare_with_minimum_effort, EffortComparison};
use model_core::control::DEFAULT_NODES;
use model_core::model::chain::STANDARD_GRAVITY;

use crate::error::{CliError, CliResult};
use crate::output::write_atomic;
use crate::plot::{side_by_side, Series};

/// The comparison, rendered.
pub struct Comparison {
    /// The `compare_control` JSON object.
    pub json: serde_json::Value,
    /// The report's section.
    pub text: String,
}

/// Runs the comparison; writes the figure to `plot` if given.
pub fn compare(a: &Analysis, _rows: &BodyRows, plot: Option<&Path>) -> CliResult<Comparison> {
    if !(a.step_length_m.is_finite()
        && a.step_length_m > 0.0
        && a.cadence_steps_per_min.is_finite())
    {
        return Err(CliError::input(
            "--compare-control needs both legs (--side both) and foot strikes of both feet for the step length and cadence",
        ));
    }
    let c = compare_with_minimum_effort(a, STANDARD_GRAVITY, DEFAULT_NODES)
        .map_err(|e| CliError::failure(format!("--compare-control: {e}")))?;
    if let Some(p) = plot {
        write_atomic(p, figure(&c)?.as_bytes())?;
    }
    Ok(Comparison {
        json: serde_json::to_value(&c)
            .map_err(|e| CliError::failure(format!("cannot serialise the comparison: {e}")))?,
        text: text(&c),
    })
}

fn text(c: &EffortComparison) -> String {
    let mut s = format!(
        "Measured against minimum effort ({} swings; target {:.3} m, {:.1} steps/min; control {}):\n",
        c.swings, c.step_length_m, c.cadence_steps_per_min, c.status
    );
    s.push_str("  joint  source     peak flexor  peak extensor  RMS      +work   int tau^2 dt   duration\n");
    s.push_str(
        "                    [N m]        [N m]          [N m]    [J]      [N^2 m^2 s]    [s]\n",
    );
    for j in &c.joints {
        for (name, n) in [("measured", &j.measured), ("predicted", &j.predicted)] {
            s.push_str(&format!(
                "  {:<6} {:<10} {:>11.2} {:>14.2} {:>8.2} {:>8.3} {:>14.3} {:>10.3}\n",
                j.joint,
                name,
                n.peak_flexor_nm,
                n.peak_extensor_nm,
                n.rms_nm,
                n.positive_work_j,
                n.effort_n2m2s,
                n.duration_s
            ));
        }
        s.push_str(&format!(
            "  {:<6} measured / minimum effort: {:.2}\n",
            j.joint, j.effort_ratio
        ));
    }
    s.push_str(&format!("  {}\n", c.summary));
    for n in &c.notes {
        s.push_str(&format!("  note: {n}\n"));
    }
    s
}

fn figure(c: &EffortComparison) -> CliResult<String> {
    let x: Vec<f64> = (0..=100).map(|p| p as f64).collect();
    let hip = [
        Series {
            label: "measured (mean)",
            x: &x,
            y: &c.measured_curve.hip_nm,
        },
        Series {
            label: "minimum effort",
            x: &x,
            y: &c.predicted_curve.hip_nm,
        },
    ];
    let knee = [
        Series {
            label: "measured (mean)",
            x: &x,
            y: &c.measured_curve.knee_nm,
        },
        Series {
            label: "minimum effort",
            x: &x,
            y: &c.predicted_curve.knee_nm,
        },
    ];
    side_by_side(
        "Swing: measured moments against the minimum-effort swing",
        ("hip flexor moment", "swing [%]", "moment [N m]", &hip),
        ("knee flexor moment", "swing [%]", "moment [N m]", &knee),
    )
}
