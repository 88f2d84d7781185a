//! The self-contained HTML page: the motion as JSON in a `<script
//! type="application/json">` element, and a small inline script that draws it on two
//! canvases (the figure; the angle and torque traces with a cursor), with play/pause
//! and a time scrubber. No network and no external script: it opens from the file
//! system.
//!
//! What a program (or a test) can read and drive, documented in `docs/animation.md`:
//! - `#limb-scrubber`, an `<input type="range">` from the first to the last sample
//!   time (s); setting its value and dispatching `input` shows that time;
//! - `#limb-state`, an `<output>` whose `data-t` is the time shown (s) and whose
//!   `data-points` is the JSON list of the chain's points shown, `[[x, y], ...]` in m
//!   (the root first), interpolated between samples as the GIF's frames are;
//! - `#limb-play`, the play/pause button;
//! - `window.limb`: `data` (the embedded JSON), `setTime(t)`, `time()`,
//!   `pointsAt(t)`.

use super::raster::View;
use super::{Motion, Role};
use crate::error::{CliError, CliResult};
use serde::Serialize;

#[derive(Serialize)]
struct Data<'a> {
    title: &'a str,
    speed: f64,
    looped: bool,
    t: &'a [f64],
    points: &'a [Vec<[f64; 2]>],
    segments: &'a [String],
    roles: Vec<&'static str>,
    trail: usize,
    angles: Vec<NamedTrace<'a>>,
    torques: Vec<NamedTorque<'a>>,
    ground: Option<[[f64; 2]; 2]>,
    strikes: Vec<StrikeJson>,
    view: ViewJson,
    units: Units,
}

#[derive(Serialize)]
struct NamedTrace<'a> {
    name: &'a str,
    values: &'a [f64],
}

#[derive(Serialize)]
struct NamedTorque<'a> {
    name: &'a str,
    point: usize,
    values: &'a [f64],
}

#[derive(Serialize)]
struct StrikeJson {
    t: f64,
    at: [f64; 2],
}

#[derive(Serialize)]
struct ViewJson {
    width: usize,
    height: usize,
    scale_px_per_m: f64,
    origin_px: [f64; 2],
}

#[derive(Serialize)]
struct Units {
    t: &'static str,
    points: &'static str,
    angles: &'static str,
    torques: &'static str,
}

/// The page of `motion`, played `speed` times real time.
pub fn page(motion: &Motion, speed: f64) -> CliResult<String> {
    let view = View::of(motion);
    let data = Data {
        title: &motion.title,
        speed,
        looped: motion.looped,
        t: &motion.t,
        points: &motion.points,
        segments: &motion.segments,
        roles: motion
            .roles
            .iter()
            .map(|r| match r {
                Role::Stance => "stance",
                Role::Swing => "swing",
            })
            .collect(),
        trail: motion.trail,
        angles: motion
            .angles
            .iter()
            .map(|a| NamedTrace {
                name: &a.name,
                values: &a.values,
            })
            .collect(),
        torques: motion
            .torques
            .iter()
            .map(|a| NamedTorque {
                name: &a.name,
                point: a.point,
                values: &a.values,
            })
            .collect(),
        ground: motion.ground,
        strikes: motion
            .strikes
            .iter()
            .map(|s| StrikeJson { t: s.t, at: s.at })
            .collect(),
        view: ViewJson {
            width: view.width,
            height: view.height,
            scale_px_per_m: view.scale,
            origin_px: view.origin,
        },
        units: Units {
            t: "s",
            points: "m",
            angles: "rad",
            torques: "N m",
        },
    };
    let json = serde_json::to_string(&data)
        .map_err(|e| CliError::failure(format!("--animate: cannot encode the data: {e}")))?;
    // Inside <script>, "</script>" (or any "<!--") in a title would end the element:
    // JSON allows "<" written as \u003c.
    let json = json.replace('<', "\\u003c");
    Ok(TEMPLATE
        .replace("{{TITLE}}", &escape(&motion.title))
        .replace("{{DATA}}", &json))
}

/// `text` safe in HTML element content.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const TEMPLATE: &str = include_str!("page.html");

#[cfg(test)]
mod tests {
    use super::super::chain::{motion, ChainRun};
    use super::*;

    #[test]
    fn the_page_is_self_contained_and_escapes_the_title() {
        let t: Vec<f64> = (0..11).map(|k| k as f64 * 0.1).collect();
        let theta = vec![t.iter().map(|x| x.sin()).collect::<Vec<_>>(); 2];
        let names = vec!["thigh".to_string(), "shank".to_string()];
        let m = motion(&ChainRun {
            title: "a </script> title".into(),
            lengths: &[0.4, 0.4],
            segments: &names,
            t: &t,
            theta: &theta,
            joints: &[],
            torque: &[],
            looped: false,
        });
        let page = page(&m, 1.0).unwrap();
        assert!(!page.contains("</script> title"));
        assert!(!page.contains("src="), "no external resource");
        assert!(!page.contains("http://") && !page.contains("https://"));
        assert!(page.contains("id=\"limb-scrubber\""));
    }
}
