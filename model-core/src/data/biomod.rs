//! biorbd's `.bioMod` model files, read and written: the exact subset that is a planar
//! chain hanging from a fixed pivot (`docs/formats.md`).
//!
//! biorbd (Michaud & Begon, "biorbd: A C++, Python and MATLAB library to analyze and
//! simulate the human body biomechanics", Journal of Open Source Software 6(57):2562,
//! 2021) describes each segment in the frame of its parent: `rt` places the segment's
//! frame, `rotations` lists its degrees of freedom, `com` and `inertia` (about the
//! centre of mass, in the segment's frame) its mass distribution.
//!
//! **The plane.** Every segment rotates about one and the same axis r (`rotations x`,
//! `y` or `z`); gravity lies along another coordinate axis, d = g/|g| (down). At zero
//! angles the chain hangs along d, each segment's frame a translation L d of its
//! parent's. A positive rotation about r turns d towards f = r x d, so f is forward:
//! +y for `rotations x` with `gravity 0 0 -g`, -x for `rotations y`, +x for
//! `rotations z` with `gravity 0 -g 0`. A centre of mass `com` is then C = com . d
//! along the axis and D = com . f off it (limb's `com_offset`); its component along r
//! does not move in planar motion and is ignored. The moment limb uses is r^T I r.
//!
//! **Angles.** biorbd's joint angles are relative, q_i = theta_i - theta_{i-1}, so
//! theta = T q with T the lower-triangular matrix of ones and biorbd's mass matrix is
//! T^T M T of limb's M in absolute angles. A range (`ranges`, `rangesQ`) is on q_i,
//! which is limb's relative joint angle theta_i - theta_{i-1} with the same sign (a
//! positive q turns the segment from d towards f, forward in limb): it becomes the
//! joint's `range`, unchanged, for either axis.
//!
//! **Joint names.** A bioMod names no joints; each is called as a model file calls a
//! joint it does not name, `<segment>_joint` (`model_symbolic::declaration`).
//!
//! **The last segment's length** is the `d` component of the marker `<segment>_tip`
//! on it, or of the last marker on its axis.

// `!(a > b)` is deliberate: it is also true when a value is NaN, which must take the
// failure branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::model_numbers::{float, JointNumbers, ModelNumbers, SegmentNumbers};
use model_symbolic::declaration::default_joint_label;
use model_symbolic::InertiaReference;
use std::fmt::Write as _;

/// Why a `.bioMod` file could not be read as a limb chain: the place and the reason.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{origin}:{line}: {message}")]
pub struct BioModError {
    /// The file, as given.
    pub origin: String,
    /// 1-based line.
    pub line: usize,
    /// What is wrong and what limb accepts.
    pub message: String,
}

/// One whitespace-separated word of the file and its line.
#[derive(Clone, Debug)]
struct Token {
    text: String,
    line: usize,
}

/// The words of `text` with `//` and `/* .. */` comments removed.
fn tokens(text: &str) -> Vec<Token> {
    let mut out = Vec::new();
    let mut in_block = false;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let mut rest = raw;
        let mut kept = String::new();
        loop {
            if in_block {
                match rest.find("*/") {
                    Some(end) => {
                        rest = &rest[end + 2..];
                        in_block = false;
                    }
                    None => break,
                }
            } else {
                let line_comment = rest.find("//");
                let block = rest.find("/*");
                match (line_comment, block) {
                    (Some(a), Some(b)) if b < a => {
                        kept.push_str(&rest[..b]);
                        kept.push(' ');
                        rest = &rest[b + 2..];
                        in_block = true;
                    }
                    (Some(a), _) => {
                        kept.push_str(&rest[..a]);
                        break;
                    }
                    (None, Some(b)) => {
                        kept.push_str(&rest[..b]);
                        kept.push(' ');
                        rest = &rest[b + 2..];
                        in_block = true;
                    }
                    (None, None) => {
                        kept.push_str(rest);
                        break;
                    }
                }
            }
        }
        out.extend(kept.split_whitespace().map(|w| Token {
            text: w.to_string(),
            line,
        }));
    }
    out
}

/// Evaluates a number as biorbd reads one: arithmetic of `+ - * / ^`, parentheses and
/// the constant `pi` (`-10*pi`, `pi/2`). `None` if the word is not such an expression.
pub fn evaluate(word: &str) -> Option<f64> {
    let chars: Vec<char> = word.chars().collect();
    let mut p = Parser { chars, at: 0 };
    let x = p.sum()?;
    (p.at == p.chars.len() && x.is_finite()).then_some(x)
}

/// A recursive-descent parser of [`evaluate`]'s arithmetic.
struct Parser {
    chars: Vec<char>,
    at: usize,
}

impl Parser {
    fn peek(&self) -> Option<char> {
        self.chars.get(self.at).copied()
    }

    fn sum(&mut self) -> Option<f64> {
        let mut x = self.product()?;
        while let Some(c @ ('+' | '-')) = self.peek() {
            self.at += 1;
            let y = self.product()?;
            x = if c == '+' { x + y } else { x - y };
        }
        Some(x)
    }

    fn product(&mut self) -> Option<f64> {
        let mut x = self.power()?;
        while let Some(c @ ('*' | '/')) = self.peek() {
            self.at += 1;
            let y = self.power()?;
            x = if c == '*' { x * y } else { x / y };
        }
        Some(x)
    }

    fn power(&mut self) -> Option<f64> {
        let base = self.unary()?;
        if self.peek() == Some('^') {
            self.at += 1;
            let exponent = self.power()?;
            return Some(base.powf(exponent));
        }
        Some(base)
    }

    fn unary(&mut self) -> Option<f64> {
        match self.peek()? {
            '-' => {
                self.at += 1;
                Some(-self.unary()?)
            }
            '+' => {
                self.at += 1;
                self.unary()
            }
            '(' => {
                self.at += 1;
                let x = self.sum()?;
                (self.peek() == Some(')')).then(|| {
                    self.at += 1;
                    x
                })
            }
            _ => self.atom(),
        }
    }

    fn atom(&mut self) -> Option<f64> {
        let rest: String = self.chars[self.at..].iter().collect();
        if rest.to_ascii_lowercase().starts_with("pi") {
            self.at += 2;
            return Some(std::f64::consts::PI);
        }
        let start = self.at;
        while let Some(c) = self.peek() {
            let exponent_sign = matches!(c, '+' | '-')
                && self.at > start
                && matches!(self.chars[self.at - 1], 'e' | 'E');
            if c.is_ascii_digit() || c == '.' || c == 'e' || c == 'E' || exponent_sign {
                self.at += 1;
            } else {
                break;
            }
        }
        let text: String = self.chars[start..self.at].iter().collect();
        text.parse().ok()
    }
}

/// A segment as the file declares it, in its parent's frame.
#[derive(Default)]
struct RawSegment {
    name: String,
    line: usize,
    parent: Option<(String, usize)>,
    rt_in_matrix: Option<bool>,
    /// Rotation angles (rad) and sequence, translation (m), and the line of `rt`.
    rt: Option<([f64; 3], [f64; 3], usize)>,
    rotations: Option<(String, usize)>,
    range: Option<((f64, f64), usize)>,
    mass: Option<(f64, usize)>,
    com: Option<([f64; 3], usize)>,
    inertia: Option<([f64; 9], usize)>,
}

/// A marker: its segment and position in the segment's frame (m).
struct RawMarker {
    name: String,
    line: usize,
    parent: Option<String>,
    position: Option<[f64; 3]>,
}

/// The keywords of a segment read and ignored, with how many words follow each.
const IGNORED_SEGMENT_KEYWORDS: [(&str, usize); 6] = [
    ("mesh", 3),
    ("meshfile", 1),
    ("meshcolor", 3),
    ("meshscale", 3),
    ("meshrt", 7),
    ("patch", 3),
];

/// Reads the words of a file.
struct Reader<'a> {
    origin: &'a str,
    tokens: Vec<Token>,
    at: usize,
}

impl Reader<'_> {
    fn error(&self, line: usize, message: impl Into<String>) -> BioModError {
        BioModError {
            origin: self.origin.to_string(),
            line,
            message: message.into(),
        }
    }

    fn last_line(&self) -> usize {
        self.tokens.last().map_or(1, |t| t.line)
    }

    fn next(&mut self) -> Option<Token> {
        let t = self.tokens.get(self.at).cloned();
        self.at += 1;
        t
    }

    /// The next word, which `keyword` (at `line`) needs.
    fn word(&mut self, keyword: &str, line: usize) -> Result<Token, BioModError> {
        self.next().ok_or_else(|| {
            self.error(
                line,
                format!("`{keyword}` needs a value; the file ends here"),
            )
        })
    }

    fn number(&mut self, keyword: &str, line: usize) -> Result<f64, BioModError> {
        let t = self.word(keyword, line)?;
        evaluate(&t.text).ok_or_else(|| {
            self.error(
                t.line,
                format!("`{keyword}` takes numbers (arithmetic with `pi` allowed, as `-10*pi`), got `{}`", t.text),
            )
        })
    }

    fn numbers<const N: usize>(
        &mut self,
        keyword: &str,
        line: usize,
    ) -> Result<[f64; N], BioModError> {
        let mut out = [0.0; N];
        for x in &mut out {
            *x = self.number(keyword, line)?;
        }
        Ok(out)
    }

    fn segment(&mut self, name: Token, version: Option<f64>) -> Result<RawSegment, BioModError> {
        let mut seg = RawSegment {
            name: name.text.clone(),
            line: name.line,
            ..RawSegment::default()
        };
        loop {
            let Some(t) = self.next() else {
                return Err(self.error(
                    name.line,
                    format!("segment `{}` has no `endsegment`", name.text),
                ));
            };
            let key = t.text.to_ascii_lowercase();
            let line = t.line;
            match key.as_str() {
                "endsegment" => return Ok(seg),
                "parent" => seg.parent = Some((self.word("parent", line)?.text, line)),
                "rtinmatrix" => {
                    let v = self.number("rtinmatrix", line)?;
                    if v != 0.0 && v != 1.0 {
                        return Err(self.error(line, format!("`rtinmatrix` is 0 (rt as angles, a sequence and a translation) or 1 (a 4x4 matrix), got {v}")));
                    }
                    seg.rt_in_matrix = Some(v == 1.0);
                }
                "rt" => {
                    // biorbd reads `rt` as a matrix before version 4 unless told otherwise.
                    let matrix = seg.rt_in_matrix.unwrap_or(version.is_some_and(|v| v < 4.0));
                    seg.rt = Some(if matrix {
                        let m: [f64; 16] = self.numbers("rt", line)?;
                        let rotation_is_identity = (0..3).all(|i| {
                            (0..3).all(|j| m[4 * i + j] == if i == j { 1.0 } else { 0.0 })
                        });
                        if !rotation_is_identity {
                            return Err(self.error(line, format!("`rt` of segment `{}` rotates the segment's frame: limb reads a chain whose frames are translations of their parents' (the identity rotation); a rotated `rt` is not supported", seg.name)));
                        }
                        ([0.0; 3], [m[3], m[7], m[11]], line)
                    } else {
                        let angles: [f64; 3] = self.numbers("rt", line)?;
                        let sequence = self.word("rt", line)?;
                        if !sequence.text.chars().all(|c| "xyzXYZ".contains(c))
                            || sequence.text.len() != 3
                        {
                            return Err(self.error(sequence.line, format!("`rt` takes three angles, a sequence such as `xyz` and a translation, got the sequence `{}`", sequence.text)));
                        }
                        let translation: [f64; 3] = self.numbers("rt", line)?;
                        (angles, translation, line)
                    });
                }
                "rotations" => seg.rotations = Some((self.word("rotations", line)?.text, line)),
                "translations" => {
                    return Err(self.error(line, format!("`translations` in segment `{}` is not supported: limb reads a chain hanging from a fixed pivot, whose only degrees of freedom are one rotation per segment (a free-floating root or a sliding joint is outside that subset)", seg.name)));
                }
                "ranges" | "rangesq" => {
                    let [lo, hi] = self.numbers(&t.text, line)?;
                    seg.range = Some(((lo, hi), line));
                }
                "rangesqdot" | "rangesqddot" => {
                    let _: [f64; 2] = self.numbers(&t.text, line)?;
                }
                "mass" => seg.mass = Some((self.number("mass", line)?, line)),
                "com" => seg.com = Some((self.numbers("com", line)?, line)),
                "inertia" => seg.inertia = Some((self.numbers("inertia", line)?, line)),
                other => match IGNORED_SEGMENT_KEYWORDS.iter().find(|(k, _)| *k == other) {
                    Some((_, words)) => {
                        for _ in 0..*words {
                            self.word(&t.text, line)?;
                        }
                    }
                    None => {
                        return Err(self.error(line, format!("`{}` in segment `{}` is not supported: limb reads `parent`, `rt`, `rtinmatrix`, `rotations`, `ranges`/`rangesQ`, `mass`, `com`, `inertia` and `endsegment`, and ignores `mesh`, `meshfile`, `meshcolor`, `meshscale`, `meshrt` and `patch`", t.text, seg.name)));
                    }
                },
            }
        }
    }

    fn marker(&mut self, name: Token) -> Result<RawMarker, BioModError> {
        let mut marker = RawMarker {
            name: name.text.clone(),
            line: name.line,
            parent: None,
            position: None,
        };
        loop {
            let Some(t) = self.next() else {
                return Err(self.error(
                    name.line,
                    format!("marker `{}` has no `endmarker`", name.text),
                ));
            };
            match t.text.to_ascii_lowercase().as_str() {
                "endmarker" => return Ok(marker),
                "parent" => marker.parent = Some(self.word("parent", t.line)?.text),
                "position" => marker.position = Some(self.numbers("position", t.line)?),
                "technical" | "anatomical" => {
                    self.word(&t.text, t.line)?;
                }
                "axestoremove" => {
                    self.word(&t.text, t.line)?;
                }
                _ => {
                    return Err(self.error(t.line, format!("`{}` in marker `{}` is not supported: limb reads a marker's `parent` and `position`", t.text, marker.name)));
                }
            }
        }
    }
}

/// The index (0, 1, 2) of a coordinate axis named `x`, `y` or `z`.
fn axis_index(name: &str) -> Option<usize> {
    match name.to_ascii_lowercase().as_str() {
        "x" => Some(0),
        "y" => Some(1),
        "z" => Some(2),
        _ => None,
    }
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(i: usize, sign: f64) -> [f64; 3] {
    let mut v = [0.0; 3];
    v[i] = sign;
    v
}

/// Whether `v` lies along `axis` (a unit vector): its other components are zero to
/// rounding of its length.
fn along(v: &[f64; 3], axis: &[f64; 3]) -> bool {
    let a = dot(v, axis);
    let off = (0..3)
        .map(|k| (v[k] - a * axis[k]).abs())
        .fold(0.0, f64::max);
    off <= 1e-12 * a.abs().max(1e-300)
}

/// Reads a `.bioMod` file's text as a chain; `origin` (the file's name) starts each
/// message. Refused with the line and the keyword: anything outside the subset of
/// `docs/formats.md`.
pub fn read(text: &str, origin: &str) -> Result<ModelNumbers, BioModError> {
    let mut r = Reader {
        origin,
        tokens: tokens(text),
        at: 0,
    };
    let mut version = None;
    let mut gravity: Option<([f64; 3], usize)> = None;
    let mut segments: Vec<RawSegment> = Vec::new();
    let mut markers: Vec<RawMarker> = Vec::new();
    while let Some(t) = r.next() {
        let line = t.line;
        match t.text.to_ascii_lowercase().as_str() {
            "version" => version = Some(r.number("version", line)?),
            "gravity" => gravity = Some((r.numbers("gravity", line)?, line)),
            "segment" => {
                let name = r.word("segment", line)?;
                segments.push(r.segment(name, version)?);
            }
            "marker" => {
                let name = r.word("marker", line)?;
                markers.push(r.marker(name)?);
            }
            "root_actuated" | "external_forces" => {
                r.number(&t.text, line)?;
            }
            _ => {
                return Err(r.error(line, format!("`{}` is not supported: limb reads `version`, `gravity`, `segment` .. `endsegment` and `marker` .. `endmarker` (muscles, contacts, IMUs, actuators and variables are outside its subset)", t.text)));
            }
        }
    }
    build(&r, segments, markers, gravity)
}

/// The chain of the file's segments, each the child of the one before.
fn build(
    r: &Reader,
    segments: Vec<RawSegment>,
    markers: Vec<RawMarker>,
    gravity: Option<([f64; 3], usize)>,
) -> Result<ModelNumbers, BioModError> {
    if segments.is_empty() {
        return Err(r.error(r.last_line(), "the file has no `segment`: limb reads a chain of segments, each with `rotations`, `mass`, `com` and `inertia`"));
    }
    // The rotation axis, the same for every segment.
    let mut rotation: Option<(usize, String)> = None;
    for seg in &segments {
        let Some((seq, line)) = &seg.rotations else {
            return Err(r.error(seg.line, format!("segment `{}` has no `rotations`: limb reads a chain whose every segment turns about one axis (`rotations x`, `y` or `z`)", seg.name)));
        };
        let Some(axis) = (seq.len() == 1).then(|| axis_index(seq)).flatten() else {
            return Err(r.error(*line, format!("`rotations {seq}` in segment `{}` is not supported: limb reads one rotation per segment (`rotations x`, `y` or `z`), not {} rotations", seg.name, seq.len())));
        };
        match &rotation {
            None => rotation = Some((axis, seq.clone())),
            Some((first, first_seq)) if *first != axis => {
                return Err(r.error(*line, format!("`rotations {seq}` in segment `{}` differs from the first segment's `rotations {first_seq}`: a planar chain turns about one axis", seg.name)));
            }
            Some(_) => {}
        }
    }
    let (axis, axis_name) = rotation.expect("at least one segment");
    let r_axis = unit(axis, 1.0);
    // Gravity: biorbd's default is 0 0 -9.81.
    let (g_vec, g_line) = gravity.unwrap_or(([0.0, 0.0, -9.81], 1));
    let g = dot(&g_vec, &g_vec).sqrt();
    let down_index = (0..3).find(|&k| g_vec[k] != 0.0);
    let down = match down_index {
        Some(k) if g > 0.0 && g.is_finite() && along(&g_vec, &unit(k, 1.0)) && k != axis => {
            unit(k, g_vec[k].signum())
        }
        _ => {
            return Err(r.error(g_line, format!("`gravity {} {} {}` does not lie along a coordinate axis in the plane of `rotations {axis_name}`: limb reads a chain swinging in a vertical plane, gravity along another axis than the rotations' (e.g. `gravity 0 0 -9.81` with `rotations x` or `y`)", float(g_vec[0]), float(g_vec[1]), float(g_vec[2]))));
        }
    };
    let forward = cross(&r_axis, &down);

    let mut out = Vec::new();
    let mut joints = Vec::new();
    for (i, seg) in segments.iter().enumerate() {
        match (&seg.parent, i) {
            (None, 0) => {}
            (Some((p, _)), 0)
                if p.eq_ignore_ascii_case("root") || p.eq_ignore_ascii_case("base") => {}
            (Some((p, line)), 0) => {
                return Err(r.error(*line, format!("the first segment `{}` has the parent `{p}`, which is not declared before it: limb reads a chain hanging from a fixed pivot, its first segment without a parent", seg.name)));
            }
            (Some((p, _)), _) if *p == segments[i - 1].name => {}
            (parent, _) => {
                let line = parent.as_ref().map_or(seg.line, |(_, l)| *l);
                return Err(r.error(line, format!("segment `{}` must have the segment before it, `{}`, as its `parent`: limb reads a single chain, each segment hanging from the one before", seg.name, segments[i - 1].name)));
            }
        }
        if let Some((angles, translation, line)) = &seg.rt {
            if angles.iter().any(|a| *a != 0.0) {
                return Err(r.error(*line, format!("`rt` of segment `{}` rotates the segment's frame by ({}, {}, {}) rad: a rotated `rt` is not supported; limb reads frames that are translations of their parents' along the parent's axis", seg.name, float(angles[0]), float(angles[1]), float(angles[2]))));
            }
            if i > 0 {
                let l = dot(translation, &down);
                if !(along(translation, &down) && l > 0.0) {
                    return Err(r.error(*line, format!("`rt` of segment `{}` translates its frame by ({}, {}, {}) m: limb reads a translation along the parent's axis only, the direction of gravity at rest ({}), by the parent's length", seg.name, float(translation[0]), float(translation[1]), float(translation[2]), axis_words(&down))));
                }
            }
        } else if i > 0 {
            return Err(r.error(seg.line, format!("segment `{}` has no `rt`: its frame is at its parent's origin, so its parent `{}` has no length; give `rt 0 0 0 xyz` and the translation along the parent's axis (the parent's length)", seg.name, segments[i - 1].name)));
        }
        let (mass, mass_line) = seg.mass.ok_or_else(|| {
            r.error(
                seg.line,
                format!("segment `{}` has no `mass` (kg)", seg.name),
            )
        })?;
        if !(mass > 0.0 && mass.is_finite()) {
            return Err(r.error(
                mass_line,
                format!(
                    "the `mass` of segment `{}` must be positive (kg), got {}",
                    seg.name,
                    float(mass)
                ),
            ));
        }
        let (com, com_line) = seg.com.ok_or_else(|| {
            r.error(
                seg.line,
                format!(
                    "segment `{}` has no `com` (m, in the segment's frame)",
                    seg.name
                ),
            )
        })?;
        let (inertia, inertia_line) = seg.inertia.ok_or_else(|| {
            r.error(
                seg.line,
                format!(
                    "segment `{}` has no `inertia` (kg m^2, a 3x3 matrix about the centre of mass)",
                    seg.name
                ),
            )
        })?;
        let moment = inertia[4 * axis];
        if !(moment >= 0.0 && moment.is_finite()) {
            return Err(r.error(inertia_line, format!("the moment of inertia of segment `{}` about the rotation axis `{axis_name}` must be zero or positive (kg m^2), got {}", seg.name, float(moment))));
        }
        let (c, d) = (dot(&com, &down), dot(&com, &forward));
        if !(c >= 0.0) {
            return Err(r.error(com_line, format!("the `com` of segment `{}` lies above its proximal joint ({} m along the axis, {}): limb reads a centre of mass between the segment's joints", seg.name, float(c), axis_words(&down))));
        }
        out.push((
            SegmentNumbers {
                name: seg.name.clone(),
                length: 0.0,
                mass,
                com: c,
                com_offset: d,
                inertia: moment,
                inertia_about: InertiaReference::CentreOfMass,
            },
            com_line,
        ));
        if let Some(((lo, hi), line)) = seg.range {
            if !(lo < hi) {
                return Err(r.error(line, format!("the range of segment `{}` is [{}, {}] rad: the lower bound must be below the upper (`rangesQ LOWER UPPER`, biorbd's relative angle q)", seg.name, float(lo), float(hi))));
            }
            joints.push(JointNumbers {
                name: default_joint_label(&seg.name),
                segment: i,
                torque: false,
                damping: None,
                stiffness: None,
                rest: None,
                range: Some((lo, hi)),
            });
        }
    }
    // Lengths: each the translation of the next segment's frame; the last from a marker.
    for i in 0..segments.len() {
        let length = if i + 1 < segments.len() {
            let (_, t, _) = segments[i + 1].rt.expect("checked above");
            dot(&t, &down)
        } else {
            last_length(r, &segments[i], &markers, &down)?
        };
        out[i].0.length = length;
    }
    for (seg, com_line) in &out {
        if seg.com > seg.length {
            return Err(r.error(*com_line, format!("the `com` of segment `{}` lies {} m along its axis, beyond its length {} m: limb reads a centre of mass between the segment's joints", seg.name, float(seg.com), float(seg.length))));
        }
    }
    Ok(ModelNumbers {
        name: origin_stem(r.origin),
        gravity: g,
        segments: out.into_iter().map(|(s, _)| s).collect(),
        joints,
    })
}

/// The file's name without its directory and extension, the model's name.
fn origin_stem(origin: &str) -> String {
    let base = origin.rsplit(['/', '\\']).next().unwrap_or(origin);
    let stem = base.rsplit_once('.').map_or(base, |(s, _)| s);
    if stem.is_empty() {
        "bioMod model".to_string()
    } else {
        stem.to_string()
    }
}

/// `-z`, `+y`: a unit coordinate axis in words.
fn axis_words(v: &[f64; 3]) -> String {
    let k = (0..3).find(|&k| v[k] != 0.0).unwrap_or(0);
    format!(
        "{}{}",
        if v[k] < 0.0 { "-" } else { "+" },
        ["x", "y", "z"][k]
    )
}

/// The last segment's length: the marker `<segment>_tip` on it, or its last marker on
/// the axis.
fn last_length(
    r: &Reader,
    seg: &RawSegment,
    markers: &[RawMarker],
    down: &[f64; 3],
) -> Result<f64, BioModError> {
    let on_segment: Vec<&RawMarker> = markers
        .iter()
        .filter(|m| m.parent.as_deref() == Some(seg.name.as_str()))
        .collect();
    let tip_name = format!("{}_tip", seg.name);
    let how = format!("give the length of the last segment `{}` as a marker on its axis, e.g. `marker {tip_name} parent {} position {} endmarker` for a length L", seg.name, seg.name, match axis_words(down).as_str() {
        "-x" => "-L 0 0",
        "+x" => "L 0 0",
        "-y" => "0 -L 0",
        "+y" => "0 L 0",
        "+z" => "0 0 L",
        _ => "0 0 -L",
    });
    let tip = on_segment.iter().find(|m| m.name == tip_name);
    let chosen = match tip {
        Some(m) => {
            let p = m
                .position
                .ok_or_else(|| r.error(m.line, format!("marker `{}` has no `position`", m.name)))?;
            if !(along(&p, down) && dot(&p, down) > 0.0) {
                return Err(r.error(
                    m.line,
                    format!(
                        "marker `{}` is not on the axis of segment `{}` below its joint: {how}",
                        m.name, seg.name
                    ),
                ));
            }
            p
        }
        None => match on_segment
            .iter()
            .rev()
            .filter_map(|m| m.position)
            .find(|p| along(p, down) && dot(p, down) > 0.0)
        {
            Some(p) => p,
            None => {
                return Err(r.error(seg.line, format!("the length of the last segment `{}` is unknown: a bioMod gives a segment's length only through its child's `rt`; {how}", seg.name)));
            }
        },
    };
    Ok(dot(&chosen, down))
}

/// The chain as a `.bioMod` (version 4): `rotations x`, segments hanging along -z,
/// gravity along -z, forward +y, each segment's `<name>_tip` marker at its distal end.
/// `header` is written as `//` comments first. The inertia tensor has the moment about
/// the rotation axis (x) from limb and, since limb knows no other, the same moment
/// about y and none about the segment's long axis z: values no planar motion sees.
pub fn write(model: &ModelNumbers, header: &str) -> String {
    let mut s = String::new();
    for line in header.lines() {
        let _ = writeln!(s, "// {line}");
    }
    let _ = writeln!(s, "version 4\n");
    let _ = writeln!(s, "gravity 0 0 {}\n", float(-model.gravity));
    for (i, seg) in model.segments.iter().enumerate() {
        let _ = writeln!(s, "segment {}", seg.name);
        if i > 0 {
            let parent = &model.segments[i - 1];
            let _ = writeln!(s, "    parent {}", parent.name);
            let _ = writeln!(s, "    rtinmatrix 0");
            let _ = writeln!(s, "    rt 0 0 0 xyz 0 0 {}", float(-parent.length));
        }
        let _ = writeln!(s, "    rotations x");
        if let Some((lo, hi)) = model
            .joints
            .iter()
            .find(|j| j.segment == i)
            .and_then(|j| j.range)
        {
            let _ = writeln!(s, "    rangesQ {} {}", float(lo), float(hi));
        }
        let i_cm = seg.inertia_cm();
        let _ = writeln!(s, "    mass {}", float(seg.mass));
        let _ = writeln!(s, "    com 0 {} {}", float(seg.com_offset), float(-seg.com));
        let _ = writeln!(s, "    inertia");
        let _ = writeln!(s, "        {} 0 0", float(i_cm));
        let _ = writeln!(s, "        0 {} 0", float(i_cm));
        let _ = writeln!(s, "        0 0 0");
        let _ = writeln!(s, "endsegment\n");
        let _ = writeln!(s, "marker {}_tip", seg.name);
        let _ = writeln!(s, "    parent {}", seg.name);
        let _ = writeln!(s, "    position 0 0 {}", float(-seg.length));
        let _ = writeln!(s, "endmarker\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_read_as_biorbd_reads_them() {
        assert_eq!(evaluate("-10*pi"), Some(-10.0 * std::f64::consts::PI));
        assert_eq!(evaluate("pi/2"), Some(std::f64::consts::FRAC_PI_2));
        assert_eq!(evaluate("2^3^2"), Some(512.0));
        assert_eq!(evaluate("-(1+2)*3"), Some(-9.0));
        assert_eq!(evaluate("1.5e-3"), Some(0.0015));
        assert_eq!(evaluate("-0.9542"), Some(-0.9542));
        assert_eq!(evaluate("1+"), None);
        assert_eq!(evaluate("abc"), None);
        assert_eq!(evaluate("1/0"), None);
    }

    #[test]
    fn comments_are_removed_across_lines() {
        let t = tokens("a // b\nc /* d\n e */ f\n/**/g");
        let words: Vec<(&str, usize)> = t.iter().map(|t| (t.text.as_str(), t.line)).collect();
        assert_eq!(words, [("a", 1), ("c", 2), ("f", 3), ("g", 4)]);
    }

    #[test]
    fn stems_name_the_model() {
        assert_eq!(origin_stem("dir/pendulum.bioMod"), "pendulum");
        assert_eq!(origin_stem("x"), "x");
    }
}
