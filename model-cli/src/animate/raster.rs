//! Drawing a frame into an indexed image (one palette index per pixel, the form a GIF
//! stores): the view from metres to pixels, thick lines, disks, arcs and a small
//! pixel font for the time stamp. The GIF encoder is the `gif` crate's; this module
//! only decides which pixel gets which of a handful of colours, which is faster than
//! drawing in RGB and quantising afterwards, and exact.

use super::{Motion, ViewRule};

/// The palette, RGB: index 0 the background.
pub const PALETTE: [[u8; 3]; 16] = [
    [255, 255, 255], // 0 background
    [200, 200, 200], // 1 ground, guides
    [40, 40, 40],    // 2 text, joints
    [31, 119, 180],  // 3 segments, a walker's stance leg
    [255, 127, 14],  // 4 a walker's swing leg
    [158, 202, 225], // 5 the trail
    [214, 39, 40],   // 6 the distal end
    [44, 160, 44],   // 7 torque arrows
    [148, 103, 189], // 8 heel strikes
    [0, 0, 0],
    [0, 0, 0],
    [0, 0, 0],
    [0, 0, 0],
    [0, 0, 0],
    [0, 0, 0],
    [0, 0, 0],
];
/// Palette index of the background.
pub const BACKGROUND: u8 = 0;
/// Palette index of the ground line.
pub const GROUND: u8 = 1;
/// Palette index of text and joints.
pub const INK: u8 = 2;
/// Palette index of a chain's segments and a walker's stance leg.
pub const STANCE: u8 = 3;
/// Palette index of a walker's swing leg.
pub const SWING: u8 = 4;
/// Palette index of the trail of the distal end.
pub const TRAIL: u8 = 5;
/// Palette index of the distal end's marker (drawn last, over everything).
pub const DISTAL: u8 = 6;
/// Palette index of the torque arrows.
pub const TORQUE: u8 = 7;
/// Palette index of the heel strikes' marks.
pub const STRIKE: u8 = 8;

/// The image's margin (px) around what the view must show.
pub const MARGIN: f64 = 24.0;

/// From metres to pixels: px = (cx + s x, cy - s y), y up in metres and down in the
/// image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Image width (px).
    pub width: usize,
    /// Image height (px).
    pub height: usize,
    /// Scale (px/m).
    pub scale: f64,
    /// The pixel of the origin (may lie outside the image).
    pub origin: [f64; 2],
}

impl View {
    /// The view of a motion by its rule: [`ViewRule::Reach`] on a 400 x 400 image,
    /// the root at (200, 200) and the reach R filling 200 - [`MARGIN`] px;
    /// [`ViewRule::Fit`] on a 640 px wide image as tall as the motion needs (at most
    /// 480 px), everything it visits inside the margin.
    pub fn of(motion: &Motion) -> View {
        match motion.view {
            ViewRule::Reach(reach) => {
                let size = 400;
                View {
                    width: size,
                    height: size,
                    scale: (size as f64 / 2.0 - MARGIN) / reach,
                    origin: [size as f64 / 2.0, size as f64 / 2.0],
                }
            }
            ViewRule::Fit => {
                let mut lo = [f64::INFINITY; 2];
                let mut hi = [f64::NEG_INFINITY; 2];
                let mut take = |p: &[f64; 2]| {
                    for a in 0..2 {
                        lo[a] = lo[a].min(p[a]);
                        hi[a] = hi[a].max(p[a]);
                    }
                };
                motion.points.iter().flatten().for_each(&mut take);
                motion.ground.iter().flatten().for_each(&mut take);
                motion.strikes.iter().for_each(|s| take(&s.at));
                let span = [(hi[0] - lo[0]).max(1e-9), (hi[1] - lo[1]).max(1e-9)];
                let width = 640usize;
                let scale = (width as f64 - 2.0 * MARGIN) / span[0];
                let scale = scale.min((480.0 - 2.0 * MARGIN) / span[1]);
                let height = ((span[1] * scale + 2.0 * MARGIN).ceil() as usize).clamp(120, 480);
                // Centred in both directions.
                let cx = width as f64 / 2.0 - scale * (lo[0] + hi[0]) / 2.0;
                let cy = height as f64 / 2.0 + scale * (lo[1] + hi[1]) / 2.0;
                View {
                    width,
                    height,
                    scale,
                    origin: [cx, cy],
                }
            }
        }
    }

    /// The pixel of a point (m), unrounded.
    pub fn pixel(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.origin[0] + self.scale * p[0],
            self.origin[1] - self.scale * p[1],
        ]
    }
}

/// An indexed image.
#[derive(Clone, Debug, PartialEq)]
pub struct Canvas {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Palette indices, row by row.
    pub pixels: Vec<u8>,
}

impl Canvas {
    /// A canvas of the background colour.
    pub fn new(width: usize, height: usize) -> Canvas {
        Canvas {
            width,
            height,
            pixels: vec![BACKGROUND; width * height],
        }
    }

    /// Sets one pixel, if inside.
    #[inline]
    pub fn set(&mut self, x: i64, y: i64, colour: u8) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = colour;
        }
    }

    /// A filled disk of radius `r` (px) about the pixel `c`.
    pub fn disk(&mut self, c: [f64; 2], r: f64, colour: u8) {
        let ri = r.ceil() as i64;
        let (cx, cy) = (c[0].round() as i64, c[1].round() as i64);
        let r2 = r * r;
        for dy in -ri..=ri {
            for dx in -ri..=ri {
                if (dx * dx + dy * dy) as f64 <= r2 {
                    self.set(cx + dx, cy + dy, colour);
                }
            }
        }
    }

    /// A line from `a` to `b` (px), `width` px wide: disks stamped along it, one per
    /// pixel of length.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], width: f64, colour: u8) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let length = dx.hypot(dy);
        if !length.is_finite() {
            return;
        }
        let steps = length.ceil().max(1.0) as usize;
        let r = (width / 2.0).max(0.5);
        for k in 0..=steps {
            let s = k as f64 / steps as f64;
            let p = [a[0] + s * dx, a[1] + s * dy];
            if r <= 0.5 {
                self.set(p[0].round() as i64, p[1].round() as i64, colour);
            } else {
                self.disk(p, r, colour);
            }
        }
    }

    /// An arc about `c` of radius `r` (px) from angle `from` to `to` (rad, counter-
    /// clockwise in the figure, so clockwise in image rows), with an arrowhead at `to`.
    pub fn arc_arrow(&mut self, c: [f64; 2], r: f64, from: f64, to: f64, colour: u8) {
        let at = |a: f64| [c[0] + r * a.cos(), c[1] - r * a.sin()];
        let segments = ((to - from).abs() * r / 3.0).ceil().max(2.0) as usize;
        let mut last = at(from);
        for k in 1..=segments {
            let a = from + (to - from) * k as f64 / segments as f64;
            let p = at(a);
            self.line(last, p, 2.0, colour);
            last = p;
        }
        // The head: two strokes back from the tip, along the tangent.
        let dir = (to - from).signum();
        let tangent = [-(to.sin()) * dir, -(to.cos()) * dir];
        let normal = [to.cos(), -to.sin()];
        let tip = at(to);
        for side in [-1.0, 1.0] {
            let back = [
                tip[0] - 7.0 * tangent[0] + side * 4.0 * normal[0],
                tip[1] - 7.0 * tangent[1] + side * 4.0 * normal[1],
            ];
            self.line(tip, back, 2.0, colour);
        }
    }

    /// Text in the 3 x 5 pixel font scaled by `scale`, its top-left at (x, y) px.
    /// Characters outside the font are left as spaces.
    pub fn text(&mut self, x: i64, y: i64, scale: i64, text: &str, colour: u8) {
        let mut left = x;
        for ch in text.chars() {
            if let Some(rows) = glyph(ch) {
                for (row, bits) in rows.iter().enumerate() {
                    for col in 0..3 {
                        if bits & (0b100 >> col) != 0 {
                            for sy in 0..scale {
                                for sx in 0..scale {
                                    self.set(
                                        left + col as i64 * scale + sx,
                                        y + row as i64 * scale + sy,
                                        colour,
                                    );
                                }
                            }
                        }
                    }
                }
            }
            left += 4 * scale;
        }
    }
}

/// The 3 x 5 glyphs of the time stamp's characters: five rows, the high bit the left
/// column.
fn glyph(c: char) -> Option<[u8; 5]> {
    Some(match c {
        '0' => [0b111, 0b101, 0b101, 0b101, 0b111],
        '1' => [0b010, 0b110, 0b010, 0b010, 0b111],
        '2' => [0b111, 0b001, 0b111, 0b100, 0b111],
        '3' => [0b111, 0b001, 0b111, 0b001, 0b111],
        '4' => [0b101, 0b101, 0b111, 0b001, 0b001],
        '5' => [0b111, 0b100, 0b111, 0b001, 0b111],
        '6' => [0b111, 0b100, 0b111, 0b101, 0b111],
        '7' => [0b111, 0b001, 0b010, 0b010, 0b010],
        '8' => [0b111, 0b101, 0b111, 0b101, 0b111],
        '9' => [0b111, 0b101, 0b111, 0b001, 0b111],
        '.' => [0b000, 0b000, 0b000, 0b000, 0b010],
        '=' => [0b000, 0b111, 0b000, 0b111, 0b000],
        '-' => [0b000, 0b000, 0b111, 0b000, 0b000],
        'x' => [0b000, 0b101, 0b010, 0b101, 0b000],
        't' => [0b010, 0b111, 0b010, 0b010, 0b011],
        's' => [0b000, 0b011, 0b110, 0b011, 0b110],
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_covers_its_ends_and_not_far_from_it() {
        let mut c = Canvas::new(50, 50);
        c.line([5.0, 5.0], [40.0, 30.0], 3.0, STANCE);
        let at = |x: usize, y: usize| c.pixels[y * 50 + x];
        assert_eq!(at(5, 5), STANCE);
        assert_eq!(at(40, 30), STANCE);
        assert_eq!(at(40, 5), BACKGROUND);
    }

    #[test]
    fn the_reach_view_puts_the_root_at_the_centre() {
        let mut m = super::super::tests::line(vec![0.0, 1.0]);
        m.view = ViewRule::Reach(2.0);
        let v = View::of(&m);
        assert_eq!(v.pixel([0.0, 0.0]), [200.0, 200.0]);
        // The reach ends MARGIN px inside the edge.
        assert_eq!(v.pixel([0.0, -2.0]), [200.0, 400.0 - MARGIN]);
    }
}
