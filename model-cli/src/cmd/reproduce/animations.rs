//! The report's animations (issue 23): GIFs of the Figure 5 swing (the 20 s run of the
//! paper's Figure 5, Bulgarian leg, inertia by Eq. 32), of the Section 8 stride (the
//! hip-only minimum-effort stride at 4.5 km/h and 110 steps/min, looped) and of the
//! paper's leg as a passive walker (four strides of its gait on the study's slope),
//! drawn by [`crate::animate`] at 30 frames per second in real time, with the Markdown
//! section that shows them.

use crate::animate::{self, chain, walker};
use crate::error::{CliError, CliResult};
use model_core::data::population::InertiaConvention;
use model_core::study::reproduction::{Figure, FIGURE_POPULATION};
use model_core::study::Reproduction;
use model_core::walk::Walking;
use std::fmt::Write as _;

/// A GIF for the report: its file name (under the report directory), what it shows,
/// its bytes.
pub struct Animation {
    pub file: String,
    pub alt: &'static str,
    pub caption: String,
    pub gif: Vec<u8>,
}

/// The frame rate of the report's GIFs (frames per second, real time).
const FPS: f64 = 30.0;

/// The three GIFs. A part the study could not give (no Figure 5 run, no walker gait)
/// is left out; an error drawing one is an error.
pub fn render(study: &Reproduction) -> CliResult<Vec<Animation>> {
    let mut out = Vec::new();
    let population = study.table.get(FIGURE_POPULATION)?;
    let chain = population.chain_parameters(InertiaConvention::Paper);
    let lengths: Vec<f64> = chain.segments.iter().map(|s| s.length).collect();
    let names: Vec<String> = chain.segments.iter().map(|s| s.name.clone()).collect();
    let figure5 = study
        .figures
        .iter()
        .find(|f| f.figure == Figure::Figure5 && f.convention == InertiaConvention::Paper);
    if let Some(f) = figure5 {
        let s = &f.samples;
        let motion = chain::motion(&chain::ChainRun {
            title: "Figure 5".into(),
            lengths: &lengths,
            segments: &names,
            t: &s.t,
            theta: &s.theta,
            joints: &[],
            torque: &[],
            looped: false,
        });
        out.push(Animation {
            file: "figures/figure5-swing.gif".into(),
            alt: "Figure 5 swing, animated",
            caption: format!(
                "The Figure 5 swing: {} s from theta1(0) = {:.1} deg, theta2(0) = {:.1} deg ({}, inertia by Eq. 32), the ankle's trail in light blue",
                f.run.t_end_s,
                f.run.initial_state[0].to_degrees(),
                f.run.initial_state[1].to_degrees(),
                f.run.population
            ),
            gif: gif(&motion)?,
        });
    }
    if let Some(case) = study.section8.cases.first() {
        let s = &case.solution;
        let motion = animate::control::motion(s, &lengths, &names, "Section 8".into());
        out.push(Animation {
            file: "figures/section8-stride.gif".into(),
            alt: "Section 8 stride, animated",
            caption: format!(
                "The Section 8 stride ({}, {}): the least-effort hip torque (green arc, its sweep proportional to the torque) for {:.2} m steps at {:.0} steps/min, one stride of {:.3} s, looped",
                case.label, s.status.name(), study.section8.step_length_m, study.section8.cadence_steps_per_min, s.period_s
            ),
            gif: gif(&motion)?,
        });
    }
    let g = &study.walking.paper_gait;
    if !g.state_after_strike.is_empty() {
        let w = model_core::walk::builtin::paper(g.slope_rad)
            .map_err(|e| CliError::failure(format!("the paper walker: {e}")))?;
        let z = w.reduce(&g.state_after_strike);
        let motion = walker::motion(&w, &z, walker::STRIDES, 0.01, "paper walker".into())
            .map_err(|e| CliError::failure(format!("the paper walker's strides: {e}")))?;
        out.push(Animation {
            file: "figures/paper-walker.gif".into(),
            alt: "The paper walker, animated",
            caption: format!(
                "The paper's leg as a passive walker: {} strides of its {} gait on a slope of {:.4} rad (step period {:.3} s), stance leg blue, swing leg orange, heel strikes marked",
                walker::STRIDES,
                if g.stable { "stable" } else { "unstable" },
                g.slope_rad,
                g.step_period
            ),
            gif: gif(&motion)?,
        });
    }
    Ok(out)
}

fn gif(motion: &animate::Motion) -> CliResult<Vec<u8>> {
    motion.check()?;
    animate::gif::encode(motion, FPS, 1.0)
}

/// The Markdown section that shows the GIFs.
pub fn section(animations: &[Animation]) -> String {
    let mut md = String::from("\n## The motions, animated\n\n");
    md.push_str("Drawn to scale at 30 frames per second in real time (`limb simulate`, `limb control` and `limb walk` write the same with `--animate FILE.gif`, or an interactive page with `--animate FILE.html`).\n");
    for a in animations {
        let _ = writeln!(md, "\n{}.\n\n![{}]({})", a.caption, a.alt, a.file);
    }
    md
}
