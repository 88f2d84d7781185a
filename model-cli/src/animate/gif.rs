//! The animated GIF: each frame drawn by [`super::raster`] into palette indices and
//! encoded by the `gif` crate (image-rs's encoder, the one plotters' own GIF backend
//! uses underneath; taken directly because the frames are already indexed, so no
//! colour quantisation is needed, and each frame after the first is stored as the
//! rectangle that changed, which keeps a 20 s, 30 fps animation small and fast).
//!
//! What a frame shows: the segments (a walker's stance leg and swing leg in two
//! colours), the joints, the trail of the trailed point up to the frame's time, the
//! torques as arcs about their joints (the arc's sweep proportional to the torque, a
//! full three quarters of a turn for the largest |torque| of the run, counter-
//! clockwise for a positive torque), a walker's ground line and its heel strikes so
//! far, the distal end as a red disk drawn last, and the time stamp `t = 1.234 s`.

use super::raster::{self, Canvas, View, PALETTE};
use super::{frame_times, Motion, Role};
use crate::error::{CliError, CliResult};
use std::borrow::Cow;

/// Width of a segment's stroke (px).
const SEGMENT_WIDTH: f64 = 5.0;
/// Radius of a joint's disk (px).
const JOINT_RADIUS: f64 = 3.5;
/// Radius of the distal end's disk (px).
pub const DISTAL_RADIUS: f64 = 4.5;
/// Radius of the torque arcs (px).
const TORQUE_RADIUS: f64 = 18.0;

/// The GIF of `motion` at `fps` frames per second, played `speed` times real time.
pub fn encode(motion: &Motion, fps: f64, speed: f64) -> CliResult<Vec<u8>> {
    let times = frame_times(motion.t[0], motion.duration(), fps, speed)?;
    let view = View::of(motion);
    let err =
        |e: gif::EncodingError| CliError::failure(format!("--animate: cannot encode the GIF: {e}"));
    let mut bytes = Vec::new();
    {
        let palette: Vec<u8> = PALETTE.iter().flatten().copied().collect();
        let mut encoder =
            gif::Encoder::new(&mut bytes, view.width as u16, view.height as u16, &palette)
                .map_err(err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(err)?;
        let mut painter = Painter::new(motion, view);
        let mut previous: Option<Canvas> = None;
        for (k, &t) in times.iter().enumerate() {
            let frame = painter.frame(t);
            let delay = delay_cs(k, fps);
            let (left, top, width, height) = match &previous {
                None => (0, 0, view.width, view.height),
                Some(p) => changed(p, &frame),
            };
            let mut sub = Vec::with_capacity(width * height);
            for y in top..top + height {
                sub.extend_from_slice(
                    &frame.pixels[y * view.width + left..y * view.width + left + width],
                );
            }
            let out = gif::Frame {
                delay,
                dispose: gif::DisposalMethod::Keep,
                left: left as u16,
                top: top as u16,
                width: width as u16,
                height: height as u16,
                buffer: Cow::Owned(sub),
                ..gif::Frame::default()
            };
            encoder.write_frame(&out).map_err(err)?;
            previous = Some(frame);
        }
    }
    Ok(bytes)
}

/// Frame k's delay (1/100 s, GIF's unit), rounded so that the delays add up to the
/// frames' count / fps within 1/100 s however many there are.
fn delay_cs(k: usize, fps: f64) -> u16 {
    let end = |k: usize| (k as f64 * 100.0 / fps).round();
    (end(k + 1) - end(k)).max(1.0) as u16
}

/// The smallest rectangle (left, top, width, height) holding every pixel that differs
/// between two frames; one pixel when none does (a frame is still needed for its time).
fn changed(a: &Canvas, b: &Canvas) -> (usize, usize, usize, usize) {
    let w = a.width;
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for y in 0..a.height {
        let (ra, rb) = (&a.pixels[y * w..(y + 1) * w], &b.pixels[y * w..(y + 1) * w]);
        if ra == rb {
            continue;
        }
        let first = ra.iter().zip(rb).position(|(p, q)| p != q).unwrap_or(0);
        let last = w
            - 1
            - ra.iter()
                .rev()
                .zip(rb.iter().rev())
                .position(|(p, q)| p != q)
                .unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 == usize::MAX {
        return (0, 0, 1, 1);
    }
    (x0, y0, x1 - x0 + 1, y1 - y0 + 1)
}

/// Draws the frames in time order, keeping the layer that only grows (ground, trail,
/// strikes) between them.
struct Painter<'a> {
    motion: &'a Motion,
    view: View,
    base: Canvas,
    trail_end: Option<[f64; 2]>,
    strikes_drawn: usize,
    torque_max: Vec<f64>,
}

impl<'a> Painter<'a> {
    fn new(motion: &'a Motion, view: View) -> Self {
        let mut base = Canvas::new(view.width, view.height);
        if let Some([a, b]) = motion.ground {
            // The ground line, extended past both points to the image's edges.
            let (pa, pb) = (view.pixel(a), view.pixel(b));
            let d = [pb[0] - pa[0], pb[1] - pa[1]];
            let far = (view.width + view.height) as f64 / d[0].hypot(d[1]).max(1e-9);
            base.line(
                [pa[0] - far * d[0], pa[1] - far * d[1]],
                [pb[0] + far * d[0], pb[1] + far * d[1]],
                2.0,
                raster::GROUND,
            );
        }
        let torque_max = motion
            .torques
            .iter()
            .map(|tq| tq.values.iter().fold(0.0f64, |m, v| m.max(v.abs())))
            .collect();
        Painter {
            motion,
            view,
            base,
            trail_end: None,
            strikes_drawn: 0,
            torque_max,
        }
    }

    fn frame(&mut self, t: f64) -> Canvas {
        let m = self.motion;
        let v = self.view;
        let points: Vec<[f64; 2]> = m.points_at(t).into_iter().map(|p| v.pixel(p)).collect();
        // The growing layer: the trail to this frame, the strikes up to now.
        let tip = points[m.trail];
        if let Some(last) = self.trail_end {
            self.base.line(last, tip, 2.0, raster::TRAIL);
        }
        self.trail_end = Some(tip);
        while self.strikes_drawn < m.strikes.len() && m.strikes[self.strikes_drawn].t <= t {
            let p = v.pixel(m.strikes[self.strikes_drawn].at);
            self.base.line(
                [p[0] - 5.0, p[1] - 5.0],
                [p[0] + 5.0, p[1] + 5.0],
                2.0,
                raster::STRIKE,
            );
            self.base.line(
                [p[0] - 5.0, p[1] + 5.0],
                [p[0] + 5.0, p[1] - 5.0],
                2.0,
                raster::STRIKE,
            );
            self.strikes_drawn += 1;
        }
        let mut c = self.base.clone();
        // Swing segments first, so the stance leg is in front.
        for pass in [Role::Swing, Role::Stance] {
            for (i, role) in m.roles.iter().enumerate() {
                if *role == pass {
                    let colour = if pass == Role::Stance {
                        raster::STANCE
                    } else {
                        raster::SWING
                    };
                    c.line(points[i], points[i + 1], SEGMENT_WIDTH, colour);
                }
            }
        }
        for p in &points[..points.len() - 1] {
            c.disk(*p, JOINT_RADIUS, raster::INK);
        }
        for (tq, max) in m.torques.iter().zip(&self.torque_max) {
            let value = m.value_at(&tq.values, t);
            if *max > 0.0 && value.abs() > 0.01 * max {
                let sweep = 1.5 * std::f64::consts::PI * value / max;
                let start = std::f64::consts::FRAC_PI_2;
                c.arc_arrow(
                    points[tq.point],
                    TORQUE_RADIUS,
                    start,
                    start + sweep,
                    raster::TORQUE,
                );
            }
        }
        c.disk(points[points.len() - 1], DISTAL_RADIUS, raster::DISTAL);
        c.text(8, 8, 2, &format!("t = {:.3} s", t), raster::INK);
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_add_up_to_the_played_duration() {
        let total: u32 = (0..600).map(|k| delay_cs(k, 30.0) as u32).sum();
        assert_eq!(total, 2000);
        let total: u32 = (0..7).map(|k| delay_cs(k, 7.0) as u32).sum();
        assert_eq!(total, 100);
    }
}
