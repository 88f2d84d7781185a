//! `--animate FILE`: the motion of a run as an animated GIF or as one self-contained
//! HTML page (`docs/animation.md`).
//!
//! The commands hand this module plain data, a [`Motion`]: sample times (s), the
//! chain's points at each sample (m), the segments' names, the angle and torque
//! traces, and for a walker the ground line and the heel strikes. [`gif`](mod@gif)
//! draws it frame by frame ([`raster`]) and encodes it with the `gif` crate;
//! [`html`] embeds it as JSON in a page that draws it in the browser. Neither knows
//! which command made it.

// `!(a > b)` is deliberate: it is also true when a value is NaN, which must take the
// failure branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod chain;
pub mod control;
pub mod gif;
pub mod html;
pub mod raster;
pub mod walker;

use crate::error::{CliError, CliResult};
use crate::output::check_writable;
use clap::Args;
use std::path::{Path, PathBuf};

/// The flags of `--animate`, shared by `simulate`, `control` and `walk`.
#[derive(Args, Debug, Clone, Default)]
pub struct AnimateArgs {
    /// Animate the motion into this file: `.gif` (a stick figure drawn to scale) or
    /// `.html` (one self-contained page with play/pause, a time scrubber and the
    /// traces).
    #[arg(long, value_name = "FILE.gif|FILE.html")]
    pub animate: Option<PathBuf>,
    /// Frames per second of the --animate GIF, 1 to 100 (default 30).
    #[arg(long, value_name = "N")]
    pub fps: Option<f64>,
    /// Playback speed of --animate: 1 is real time (the default), 0.5 slow motion,
    /// 2 twice as fast; within [0.01, 100].
    #[arg(long, value_name = "FACTOR")]
    pub speed: Option<f64>,
}

/// Default frame rate (frames per second of played time).
pub const DEFAULT_FPS: f64 = 30.0;
/// The most frames one GIF may have: 20 000 frames is over 11 minutes at 30 fps.
pub const MAX_FRAMES: usize = 20_000;

/// The two formats, chosen by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// An animated GIF.
    Gif,
    /// A self-contained HTML page.
    Html,
}

/// A checked `--animate` request: where, which format, how fast.
#[derive(Clone, Debug, PartialEq)]
pub struct Request {
    /// The file to write.
    pub path: PathBuf,
    /// Its format.
    pub format: Format,
    /// Frames per second of played time.
    pub fps: f64,
    /// Simulated seconds per played second.
    pub speed: f64,
}

impl AnimateArgs {
    /// The request of the flags, checked before any work: the extension, the path, the
    /// ranges of --fps and --speed (exit 2 naming the flag). None without --animate;
    /// --fps or --speed without --animate is refused.
    pub fn request(&self) -> CliResult<Option<Request>> {
        let Some(path) = &self.animate else {
            for (flag, given) in [
                ("--fps", self.fps.is_some()),
                ("--speed", self.speed.is_some()),
            ] {
                if given {
                    return Err(CliError::input(format!("{flag} applies to --animate only")));
                }
            }
            return Ok(None);
        };
        let format = format_of(path)?;
        let fps = self.fps.unwrap_or(DEFAULT_FPS);
        if !(1.0..=100.0).contains(&fps) {
            return Err(CliError::input(format!(
                "--fps {fps} is out of range: it must be in [1, 100] frames per second"
            )));
        }
        let speed = self.speed.unwrap_or(1.0);
        if !(0.01..=100.0).contains(&speed) {
            return Err(CliError::input(format!(
                "--speed {speed} is out of range: it must be in [0.01, 100] (1 is real time)"
            )));
        }
        check_writable(path).map_err(|e| CliError::input(format!("--animate: {e}")))?;
        Ok(Some(Request {
            path: path.clone(),
            format,
            fps,
            speed,
        }))
    }
}

impl Request {
    /// Refuses, before the run, a GIF of a motion lasting `duration` (s) that would
    /// have more than [`MAX_FRAMES`] frames.
    pub fn check_duration(&self, duration: f64) -> CliResult {
        if self.format == Format::Gif {
            frame_times(0.0, duration, self.fps, self.speed)?;
        }
        Ok(())
    }
}

/// The format named by a path's extension (`.gif` or `.html`, any case).
fn format_of(path: &Path) -> CliResult<Format> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("gif") => Ok(Format::Gif),
        Some("html") | Some("htm") => Ok(Format::Html),
        _ => Err(CliError::input(format!(
            "--animate {} must name a .gif or an .html file",
            path.display()
        ))),
    }
}

/// One named trace over the samples (an angle in rad, a torque in N m).
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Its name, e.g. `theta1` or `hip`.
    pub name: String,
    /// One value per sample.
    pub values: Vec<f64>,
}

/// A torque drawn as an arrow at a joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Torque {
    /// The joint's name, e.g. `hip`.
    pub name: String,
    /// The index of the joint's point in [`Motion::points`].
    pub point: usize,
    /// The torque at each sample (N m), positive counter-clockwise in the figure.
    pub values: Vec<f64>,
}

/// A heel strike of a walker.
#[derive(Clone, Debug, PartialEq)]
pub struct Strike {
    /// Its time (s).
    pub t: f64,
    /// Where the foot struck (m, in the figure's frame).
    pub at: [f64; 2],
}

/// What a segment is drawn as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A segment of a swinging chain, or a walker's stance leg.
    Stance,
    /// A walker's swing leg.
    Swing,
}

/// The motion to animate, in plain data. Lengths in m in a frame with x to the right
/// and y up; times in s.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// A line saying what it is (model, run).
    pub title: String,
    /// Sample times (s), non-decreasing. Two samples at one time (a walker's heel
    /// strike: before and after) are a jump, never interpolated across.
    pub t: Vec<f64>,
    /// At each sample the chain's points (m): the root first (the hip, or a walker's
    /// stance foot), the distal end last.
    pub points: Vec<Vec<[f64; 2]>>,
    /// The segments' names, one per consecutive pair of points.
    pub segments: Vec<String>,
    /// How each segment is drawn.
    pub roles: Vec<Role>,
    /// The angle traces (rad).
    pub angles: Vec<Trace>,
    /// The torques at the joints (none for a passive run).
    pub torques: Vec<Torque>,
    /// A walker's ground line, two points on it (m).
    pub ground: Option<[[f64; 2]; 2]>,
    /// A walker's heel strikes.
    pub strikes: Vec<Strike>,
    /// The point whose trail is drawn (an index into each sample's points).
    pub trail: usize,
    /// True when the motion is one period, to be played in a loop.
    pub looped: bool,
    /// How the figure is framed.
    pub view: ViewRule,
}

/// How metres become pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ViewRule {
    /// A chain hanging from a fixed root: the root at the image's centre, and a disk
    /// of this radius (m, the chain's reach) fills the image less its margin.
    Reach(f64),
    /// Everything the motion visits (points, ground ends, strikes) fits the image less
    /// its margin, at one scale in x and y.
    Fit,
}

impl Motion {
    /// The duration of the motion (s): last sample time less the first.
    pub fn duration(&self) -> f64 {
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// The points at time `t` (s): linear between the two samples around it; at a jump
    /// (two samples at one time), the later sample's; clamped to the first and last.
    pub fn points_at(&self, t: f64) -> Vec<[f64; 2]> {
        let (i, w) = self.locate(t);
        if w == 0.0 {
            return self.points[i].clone();
        }
        self.points[i]
            .iter()
            .zip(&self.points[i + 1])
            .map(|(a, b)| [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])])
            .collect()
    }

    /// A trace's value at time `t`, interpolated as [`Motion::points_at`].
    pub fn value_at(&self, values: &[f64], t: f64) -> f64 {
        let (i, w) = self.locate(t);
        if w == 0.0 {
            values[i]
        } else {
            values[i] + w * (values[i + 1] - values[i])
        }
    }

    /// The last sample i with t_i <= t and the weight of sample i + 1 at t.
    fn locate(&self, t: f64) -> (usize, f64) {
        let n = self.t.len();
        let i = self.t.partition_point(|&ti| ti <= t);
        if i == 0 {
            return (0, 0.0);
        }
        let i = i - 1;
        if i + 1 >= n {
            return (n - 1, 0.0);
        }
        let span = self.t[i + 1] - self.t[i];
        if span <= 0.0 {
            return (i, 0.0);
        }
        (i, (t - self.t[i]) / span)
    }

    /// Checks the shapes (one entry per sample everywhere), so the writers can index.
    pub fn check(&self) -> CliResult {
        let n = self.t.len();
        let bad = |what: &str| Err(CliError::failure(format!("--animate: {what}")));
        if n < 2 {
            return bad("the run has fewer than two samples to animate");
        }
        if self.points.len() != n
            || self
                .points
                .iter()
                .any(|p| p.len() != self.segments.len() + 1)
        {
            return bad("the points do not match the samples");
        }
        if self.roles.len() != self.segments.len() || self.trail > self.segments.len() {
            return bad("the segments' roles do not match the segments");
        }
        if self.angles.iter().any(|a| a.values.len() != n)
            || self
                .torques
                .iter()
                .any(|a| a.values.len() != n || a.point > self.segments.len())
        {
            return bad("a trace does not match the samples");
        }
        let finite = self.t.iter().all(|t| t.is_finite())
            && self
                .points
                .iter()
                .flatten()
                .flatten()
                .all(|v| v.is_finite());
        if !finite || self.t.windows(2).any(|w| w[1] < w[0]) || !(self.duration() > 0.0) {
            return bad("the samples are not finite and increasing in time");
        }
        Ok(())
    }
}

/// The frame times of a GIF (s of the motion): `round(duration / speed * fps)`
/// frames (at least 2), the first at the motion's start and the last at its end,
/// evenly spaced. Played at `fps`, they last duration / speed.
pub fn frame_times(t0: f64, duration: f64, fps: f64, speed: f64) -> CliResult<Vec<f64>> {
    let count = (duration / speed * fps).round().max(2.0);
    if !(count <= MAX_FRAMES as f64) {
        return Err(CliError::input(format!(
            "--animate: {duration} s at --speed {speed} and --fps {fps} would be {count} frames, over the {MAX_FRAMES} a GIF may have: raise --speed, lower --fps, or shorten the run"
        )));
    }
    let n = count as usize;
    Ok((0..n)
        .map(|k| t0 + duration * k as f64 / (n - 1) as f64)
        .collect())
}

/// Writes `motion` as the request says, atomically.
pub fn write(request: &Request, motion: &Motion) -> CliResult {
    motion.check()?;
    match request.format {
        Format::Gif => {
            let bytes = gif::encode(motion, request.fps, request.speed)?;
            crate::output::write_atomic(&request.path, &bytes)
        }
        Format::Html => {
            let page = html::page(motion, request.speed)?;
            crate::output::write_atomic(&request.path, page.as_bytes())
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A one-segment chain whose end moves along y = -1 with x = t.
    pub(crate) fn line(t: Vec<f64>) -> Motion {
        let points = t.iter().map(|&t| vec![[0.0, 0.0], [t, -1.0]]).collect();
        Motion {
            title: String::new(),
            t,
            points,
            segments: vec!["a".into()],
            roles: vec![Role::Stance],
            angles: vec![],
            torques: vec![],
            ground: None,
            strikes: vec![],
            trail: 1,
            looped: false,
            view: ViewRule::Reach(1.0),
        }
    }

    #[test]
    fn frames_are_duration_times_fps_from_start_to_end() {
        let f = frame_times(0.0, 20.0, 30.0, 1.0).unwrap();
        assert_eq!(f.len(), 600);
        assert_eq!(f[0], 0.0);
        assert_eq!(*f.last().unwrap(), 20.0);
        // Slow motion: twice the frames for the same motion.
        assert_eq!(frame_times(0.0, 2.0, 30.0, 0.5).unwrap().len(), 120);
        assert!(frame_times(0.0, 1e6, 30.0, 1.0).is_err());
    }

    #[test]
    fn interpolation_is_linear_and_jumps_take_the_later_sample() {
        let mut m = line(vec![0.0, 1.0, 1.0, 2.0]);
        m.points[2][1] = [5.0, -1.0];
        assert_eq!(m.points_at(0.25)[1], [0.25, -1.0]);
        // At the jump the later sample; just after it, from the later sample on.
        assert_eq!(m.points_at(1.0)[1], [5.0, -1.0]);
        assert!((m.points_at(1.5)[1][0] - 3.5).abs() < 1e-12);
        assert_eq!(m.points_at(-1.0)[1], [0.0, -1.0]);
        assert_eq!(m.points_at(9.0)[1], [2.0, -1.0]);
    }

    #[test]
    fn extensions_choose_the_format() {
        assert_eq!(format_of(Path::new("a.GIF")).unwrap(), Format::Gif);
        assert_eq!(format_of(Path::new("a.html")).unwrap(), Format::Html);
        assert!(format_of(Path::new("a.svg")).is_err());
    }
}
