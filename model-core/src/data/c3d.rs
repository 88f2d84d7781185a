//! A small reader for C3D motion-capture files: the header, the parameter section
//! (all groups and parameters), the 3D point data and the `EVENT` group.
//!
//! Written here rather than taken from the `c3dio` crate because `c3dio` 0.8 does not
//! read `EVENT:TIMES` (it returns every event at 0 s), and the gait events are what the
//! asymmetry analysis (paper Section 7.2.1, methods 2 and 3) needs.
//!
//! The format (C3D.org, "The C3D File Format User Guide"): 512-byte blocks. Block 1 is
//! the header: byte 0 is the first parameter block (1-based), byte 1 the key 0x50,
//! then 16-bit words (1-based word numbers): 2 points per frame, 3 analog samples per
//! frame (all channels), 4/5 first and last frame (1-based), 7-8 the point scale
//! factor (a float; negative means the data are floats), 9 the first data block,
//! 11-12 the frame rate (float). The parameter section starts with 4 bytes (byte 3 is
//! the processor type: 84 Intel, 85 DEC, 86 MIPS), then a chain of group and parameter
//! records. Point data: per frame, per point, X, Y, Z and a residual word (int16
//! scaled by the scale factor, or float), then the frame's analog samples (read into [`Analog`]).
//!
//! Processor types decide the byte order and float format: Intel is little-endian
//! IEEE, MIPS big-endian IEEE, DEC little-endian integers with VAX F floats (converted).
//!
//! Time convention: frame 1 is at t = 0 (the convention of `EVENT:TIMES`), so sample k
//! (0-based) of a file whose first frame is F lies at t = (F - 1 + k) / rate.

use std::collections::BTreeMap;
use std::path::Path;

/// Why a C3D file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum C3dError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Shorter than a header block, or the header's key byte is not 0x50.
    #[error("not a C3D file: {0}")]
    NotC3d(String),
    /// A processor-type byte other than 84, 85, 86.
    #[error("unknown processor type byte {0} (expected 84 Intel, 85 DEC or 86 MIPS)")]
    UnknownProcessor(u8),
    /// A structure runs past the end of the file.
    #[error("truncated file: {what} needs bytes up to {needed}, the file has {len}")]
    Truncated {
        /// What was being read.
        what: String,
        /// End offset needed (bytes).
        needed: usize,
        /// File length (bytes).
        len: usize,
    },
    /// A parameter record that does not parse.
    #[error("malformed parameter record at byte {offset}: {reason}")]
    BadParameter {
        /// Byte offset of the record.
        offset: usize,
        /// What is wrong.
        reason: String,
    },
    /// A parameter the reader needs is absent.
    #[error("parameter {group}:{name} is missing")]
    MissingParameter {
        /// Group name.
        group: String,
        /// Parameter name.
        name: String,
    },
    /// A parameter has a type or shape other than required.
    #[error("parameter {group}:{name} has the wrong type or shape: {reason}")]
    WrongParameter {
        /// Group name.
        group: String,
        /// Parameter name.
        name: String,
        /// What was expected.
        reason: String,
    },
    /// Header values that cannot describe point data.
    #[error("inconsistent header: {0}")]
    BadHeader(String),
    /// No point with this label.
    #[error("no point labelled `{0}`")]
    NoSuchPoint(String),
}

/// The processor type of the file, which fixes byte order and float format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Processor {
    /// 84: little-endian, IEEE floats.
    Intel,
    /// 85: little-endian integers, VAX F floats.
    Dec,
    /// 86: big-endian, IEEE floats.
    Mips,
}

impl Processor {
    fn from_byte(b: u8) -> Result<Self, C3dError> {
        match b {
            84 => Ok(Processor::Intel),
            85 => Ok(Processor::Dec),
            86 => Ok(Processor::Mips),
            other => Err(C3dError::UnknownProcessor(other)),
        }
    }

    fn i16(self, b: [u8; 2]) -> i16 {
        match self {
            Processor::Mips => i16::from_be_bytes(b),
            _ => i16::from_le_bytes(b),
        }
    }

    fn u16(self, b: [u8; 2]) -> u16 {
        match self {
            Processor::Mips => u16::from_be_bytes(b),
            _ => u16::from_le_bytes(b),
        }
    }

    fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Mips => f32::from_be_bytes(b),
            Processor::Dec => {
                // VAX F: the 16-bit words are swapped relative to little-endian IEEE and
                // the exponent bias is larger by 2 (a factor 4); subtracting 1 from the
                // high byte of the exponent field divides by 4.
                let hi = if b[1] != 0 { b[1] - 1 } else { 0 };
                f32::from_le_bytes([b[2], b[3], b[0], hi])
            }
        }
    }
}

/// The values of a parameter, in storage order (first dimension fastest).
#[derive(Clone, Debug, PartialEq)]
pub enum ParameterData {
    /// Type -1: characters.
    Char(Vec<u8>),
    /// Type 1: bytes.
    Byte(Vec<u8>),
    /// Type 2: 16-bit integers.
    Int16(Vec<i16>),
    /// Type 4: floats.
    Float(Vec<f32>),
}

/// One parameter of the parameter section.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Group name, upper case.
    pub group: String,
    /// Parameter name, upper case.
    pub name: String,
    /// Dimensions (empty for a scalar), first varying fastest.
    pub dims: Vec<usize>,
    /// The values.
    pub data: ParameterData,
    /// The description stored with it.
    pub description: String,
}

impl Parameter {
    /// Character data as strings: a 1-D array is one string, an array of dimensions
    /// [len, n, ...] is n... strings of len characters. Trailing blanks and NULs are
    /// trimmed.
    pub fn strings(&self) -> Option<Vec<String>> {
        let ParameterData::Char(bytes) = &self.data else {
            return None;
        };
        let width = match self.dims.len() {
            0 | 1 => bytes.len().max(1),
            _ => self.dims[0],
        };
        if width == 0 {
            return Some(Vec::new());
        }
        Some(
            bytes
                .chunks(width)
                .map(|c| {
                    String::from_utf8_lossy(c)
                        .trim_end_matches([' ', '\0'])
                        .to_string()
                })
                .collect(),
        )
    }

    /// Numeric data as f64 (bytes unsigned; none for characters).
    pub fn numbers(&self) -> Option<Vec<f64>> {
        match &self.data {
            ParameterData::Char(_) => None,
            ParameterData::Byte(v) => Some(v.iter().map(|&x| x as f64).collect()),
            ParameterData::Int16(v) => Some(v.iter().map(|&x| x as f64).collect()),
            ParameterData::Float(v) => Some(v.iter().map(|&x| x as f64).collect()),
        }
    }
}

/// One entry of the `EVENT` group.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// `EVENT:LABELS`, e.g. `"Foot Strike"`, `"Foot Off"`.
    pub label: String,
    /// `EVENT:CONTEXTS`, e.g. `"Left"`, `"Right"`.
    pub context: String,
    /// Time from frame 1 (s): 60 x row 1 (minutes) + row 2 (seconds) of `EVENT:TIMES`,
    /// each f32 taken as its shortest decimal (1.07, not 1.0700000524520874).
    pub time_s: f64,
}

/// A read C3D file: parameters, points and events.
#[derive(Clone, Debug)]
pub struct C3d {
    /// Processor type of the file.
    pub processor: Processor,
    /// Point frame rate (Hz).
    pub point_rate_hz: f64,
    /// Number of the first frame (1-based, as in the header).
    pub first_frame: usize,
    /// Number of frames read.
    pub frames: usize,
    /// Point labels in storage order (trimmed).
    pub point_labels: Vec<String>,
    /// All parameters, keyed by (GROUP, NAME) upper case.
    pub parameters: BTreeMap<(String, String), Parameter>,
    /// The `EVENT` group's events in storage order (empty if the group is absent).
    pub events: Vec<Event>,
    /// X, Y, Z per frame and point, `coords[(frame * points + point) * 3 + axis]`, in
    /// the file's units (`POINT:UNITS`; angles in `POINT:ANGLE_UNITS`); NaN where the
    /// residual word marks the sample invalid (negative).
    coords: Vec<f64>,
    /// Residual per frame and point (file units); -1 for invalid samples.
    residuals: Vec<f32>,
    /// The analog samples stored with the frames (force plates, EMG), scaled.
    pub analog: Analog,
}

/// The analog channels of a C3D file: `ANALOG:USED` channels at `ANALOG:RATE`, each
/// sample scaled as the format prescribes, (raw - OFFSET) x SCALE x GEN_SCALE, in the
/// channel's `ANALOG:UNITS`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Analog {
    /// Sampling rate (Hz).
    pub rate_hz: f64,
    /// Channel labels (`ANALOG:LABELS`), trimmed.
    pub labels: Vec<String>,
    /// Channel units (`ANALOG:UNITS`), trimmed; empty where the file has none.
    pub units: Vec<String>,
    /// Number of channels.
    pub channels: usize,
    /// Samples, sample-major: `values[sample * channels + channel]`.
    pub values: Vec<f64>,
    /// Time of sample 0 (s from frame 1).
    pub t0_s: f64,
}

impl Analog {
    /// Number of samples per channel.
    pub fn samples(&self) -> usize {
        self.values.len().checked_div(self.channels).unwrap_or(0)
    }

    /// Channel `c` (0-based) over all samples; empty if out of range.
    pub fn channel(&self, c: usize) -> Vec<f64> {
        if c >= self.channels {
            return Vec::new();
        }
        self.values
            .iter()
            .skip(c)
            .step_by(self.channels)
            .copied()
            .collect()
    }
}

/// A bounds-checked view of the file bytes.
struct Bytes<'a> {
    data: &'a [u8],
    proc: Processor,
}

impl<'a> Bytes<'a> {
    fn slice(&self, at: usize, len: usize, what: &str) -> Result<&'a [u8], C3dError> {
        let end = at.checked_add(len).ok_or_else(|| C3dError::Truncated {
            what: what.to_string(),
            needed: usize::MAX,
            len: self.data.len(),
        })?;
        self.data.get(at..end).ok_or_else(|| C3dError::Truncated {
            what: what.to_string(),
            needed: end,
            len: self.data.len(),
        })
    }
    fn u8(&self, at: usize, what: &str) -> Result<u8, C3dError> {
        Ok(self.slice(at, 1, what)?[0])
    }
    fn i8(&self, at: usize, what: &str) -> Result<i8, C3dError> {
        Ok(self.u8(at, what)? as i8)
    }
    fn two(&self, at: usize, what: &str) -> Result<[u8; 2], C3dError> {
        let s = self.slice(at, 2, what)?;
        Ok([s[0], s[1]])
    }
    fn four(&self, at: usize, what: &str) -> Result<[u8; 4], C3dError> {
        let s = self.slice(at, 4, what)?;
        Ok([s[0], s[1], s[2], s[3]])
    }
    fn u16(&self, at: usize, what: &str) -> Result<u16, C3dError> {
        Ok(self.proc.u16(self.two(at, what)?))
    }
    fn f32(&self, at: usize, what: &str) -> Result<f32, C3dError> {
        Ok(self.proc.f32(self.four(at, what)?))
    }
}

fn key(group: &str, name: &str) -> (String, String) {
    (group.to_ascii_uppercase(), name.to_ascii_uppercase())
}

impl C3d {
    /// Reads a C3D file from disk.
    pub fn read(path: impl AsRef<Path>) -> Result<C3d, C3dError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| C3dError::Io {
            path: path.display().to_string(),
            source,
        })?;
        C3d::from_bytes(&bytes)
    }

    /// Parses a C3D file held in memory: the header, the parameter section, the frame
    /// range and point layout they state, the labels, the point data, the events.
    pub fn from_bytes(data: &[u8]) -> Result<C3d, C3dError> {
        let pstart = parameter_start(data)?;
        let probe = Bytes {
            data,
            proc: Processor::Intel,
        };
        let proc = Processor::from_byte(probe.u8(pstart + 3, "parameter section header")?)?;
        let b = Bytes { data, proc };
        let header = Header::read(&b)?;
        let parameters = parse_parameters(&b, pstart)?;
        let layout = Layout::new(&header, &parameters)?;
        let point_labels = point_labels(&parameters, layout.points);
        let (coords, residuals, raw_analog) = read_points(&b, &layout)?;
        let (rate, first_frame, frames) = (layout.rate, layout.first_frame, layout.frames);
        let events = read_events(&parameters)?;
        let analog = analog_channels(&parameters, &layout, raw_analog);
        Ok(C3d {
            processor: proc,
            point_rate_hz: rate,
            first_frame,
            frames,
            point_labels,
            parameters,
            events,
            coords,
            residuals,
            analog,
        })
    }

    /// A parameter by group and name (case-insensitive).
    pub fn parameter(&self, group: &str, name: &str) -> Option<&Parameter> {
        self.parameters.get(&key(group, name))
    }

    /// Number of points per frame.
    pub fn point_count(&self) -> usize {
        self.point_labels.len()
    }

    /// Time of sample k (s from frame 1): (first_frame - 1 + k) / rate.
    pub fn time_of_sample(&self, k: usize) -> f64 {
        (self.first_frame - 1 + k) as f64 / self.point_rate_hz
    }

    /// Times of all samples (s from frame 1).
    pub fn times(&self) -> Vec<f64> {
        (0..self.frames).map(|k| self.time_of_sample(k)).collect()
    }

    /// Index of the point labelled `label`. A label stored with a subject prefix
    /// (`"Subject:LHipAngles"`) also matches its bare name.
    pub fn point_index(&self, label: &str) -> Result<usize, C3dError> {
        self.point_labels
            .iter()
            .position(|l| l == label)
            .or_else(|| {
                self.point_labels
                    .iter()
                    .position(|l| l.rsplit(':').next().is_some_and(|s| s == label))
            })
            .ok_or_else(|| C3dError::NoSuchPoint(label.to_string()))
    }

    /// One component (0 = X, 1 = Y, 2 = Z) of a point over all frames, file units;
    /// NaN where the sample is invalid.
    pub fn point_component(&self, label: &str, axis: usize) -> Result<Vec<f64>, C3dError> {
        let p = self.point_index(label)?;
        let axis = axis.min(2);
        let n = self.point_count();
        Ok((0..self.frames)
            .map(|f| self.coords[(f * n + p) * 3 + axis])
            .collect())
    }

    /// A point's X, Y, Z at one frame (0-based), `None` if out of range or invalid.
    pub fn point_at(&self, point: usize, frame: usize) -> Option<[f64; 3]> {
        let n = self.point_count();
        if point >= n || frame >= self.frames || self.residuals[frame * n + point] < 0.0 {
            return None;
        }
        let i = (frame * n + point) * 3;
        Some([self.coords[i], self.coords[i + 1], self.coords[i + 2]])
    }

    /// A point's residual at one frame (file units), -1 for an invalid sample.
    pub fn residual_at(&self, point: usize, frame: usize) -> Option<f32> {
        let n = self.point_count();
        (point < n && frame < self.frames).then(|| self.residuals[frame * n + point])
    }

    /// Times (s from frame 1, increasing) of the events with this label and context,
    /// e.g. `("Foot Strike", "Left")`; case-insensitive.
    pub fn event_times(&self, label: &str, context: &str) -> Vec<f64> {
        let mut t: Vec<f64> = self
            .events
            .iter()
            .filter(|e| {
                e.label.eq_ignore_ascii_case(label) && e.context.eq_ignore_ascii_case(context)
            })
            .map(|e| e.time_s)
            .collect();
        t.sort_by(f64::total_cmp);
        t
    }
}

/// Byte offset of the parameter section, after checking the header's size, key byte
/// and parameter block number.
fn parameter_start(data: &[u8]) -> Result<usize, C3dError> {
    if data.len() < 512 {
        return Err(C3dError::NotC3d(format!(
            "{} bytes, shorter than the 512-byte header",
            data.len()
        )));
    }
    if data[1] != 0x50 {
        return Err(C3dError::NotC3d(format!(
            "header key byte is {:#04x}, not 0x50",
            data[1]
        )));
    }
    let param_block = data[0] as usize;
    if param_block == 0 {
        return Err(C3dError::NotC3d("parameter block number is 0".into()));
    }
    Ok((param_block - 1) * 512)
}

/// The header words the reader uses (1-based word numbers in the module notes).
struct Header {
    points: usize,
    analog_per_frame: usize,
    first_frame: usize,
    last_frame: usize,
    /// Point scale factor; negative for float data.
    scale: f32,
    data_block: usize,
    /// Frame rate (Hz).
    rate: f32,
}

impl Header {
    fn read(b: &Bytes<'_>) -> Result<Self, C3dError> {
        let word = |n: usize| b.u16(2 * (n - 1), "header");
        Ok(Header {
            points: word(2)? as usize,
            analog_per_frame: word(3)? as usize,
            first_frame: word(4)? as usize,
            last_frame: word(5)? as usize,
            scale: b.f32(12, "header scale")?,
            data_block: word(9)? as usize,
            rate: b.f32(20, "header frame rate")?,
        })
    }
}

/// Frames, points, rate and data layout from the header and the parameters.
struct Layout {
    first_frame: usize,
    frames: usize,
    points: usize,
    /// Point rate (Hz).
    rate: f64,
    analog_per_frame: usize,
    scale: f32,
    data_block: usize,
}

impl Layout {
    fn new(
        header: &Header,
        parameters: &BTreeMap<(String, String), Parameter>,
    ) -> Result<Self, C3dError> {
        let get = |g: &str, n: &str| parameters.get(&key(g, n));
        let first_number = |g: &str, n: &str| {
            get(g, n)
                .and_then(|p| p.numbers())
                .and_then(|v| v.first().copied())
        };
        // Frame range: TRIAL:ACTUAL_START/END_FIELD (two 16-bit words, low first) lift
        // the header's 16-bit limit when present.
        let field = |n: &str| {
            get("TRIAL", n).and_then(|p| match &p.data {
                ParameterData::Int16(v) if v.len() >= 2 => {
                    Some(v[0] as u16 as usize + 65536 * v[1] as u16 as usize)
                }
                _ => None,
            })
        };
        let (first_frame, last_frame) =
            match (field("ACTUAL_START_FIELD"), field("ACTUAL_END_FIELD")) {
                (Some(s), Some(e)) if e >= s && s >= 1 => (s, e),
                _ => (header.first_frame, header.last_frame),
            };
        if first_frame == 0 || last_frame < first_frame {
            return Err(C3dError::BadHeader(format!(
                "frames {first_frame}..{last_frame} do not form a range"
            )));
        }
        let frames = last_frame - first_frame + 1;
        let points = match first_number("POINT", "USED") {
            Some(n) if n >= 0.0 => n as u16 as usize,
            _ => header.points,
        };
        let rate = if header.rate.is_finite() && header.rate > 0.0 {
            header.rate as f64
        } else {
            first_number("POINT", "RATE").unwrap_or(0.0)
        };
        if !(rate.is_finite() && rate > 0.0) {
            return Err(C3dError::BadHeader(format!("point rate {rate} Hz")));
        }
        if header.data_block == 0 {
            return Err(C3dError::BadHeader("data block number is 0".into()));
        }
        let scale = header.scale;
        if !scale.is_finite() || scale == 0.0 {
            return Err(C3dError::BadHeader(format!("point scale factor {scale}")));
        }
        Ok(Layout {
            first_frame,
            frames,
            points,
            rate,
            analog_per_frame: header.analog_per_frame,
            scale,
            data_block: header.data_block,
        })
    }
}

/// POINT:LABELS, then LABELS2, LABELS3, ... for more than 255 points; cut or padded
/// with empty labels to `points`.
fn point_labels(parameters: &BTreeMap<(String, String), Parameter>, points: usize) -> Vec<String> {
    let mut point_labels: Vec<String> = Vec::with_capacity(points);
    for name in std::iter::once("LABELS".to_string()).chain((2..100).map(|i| format!("LABELS{i}")))
    {
        match parameters
            .get(&key("POINT", &name))
            .and_then(|p| p.strings())
        {
            Some(v) => point_labels.extend(v),
            None => break,
        }
        if point_labels.len() >= points {
            break;
        }
    }
    point_labels.truncate(points);
    while point_labels.len() < points {
        point_labels.push(String::new());
    }
    point_labels
}

/// The point data: coordinates (x, y, z per point per frame; NaN where the residual
/// marks the point invalid), residuals (-1 for invalid), and the raw analog words of
/// every frame (unscaled, in storage order).
/// Marker coordinates, residuals and raw analog words, in [`read_points`]' order.
type PointData = (Vec<f64>, Vec<f32>, Vec<f64>);

fn read_points(b: &Bytes<'_>, layout: &Layout) -> Result<PointData, C3dError> {
    let (data, proc) = (b.data, b.proc);
    let (frames, points, scale) = (layout.frames, layout.points, layout.scale);
    let float = scale < 0.0;
    let word_size = if float { 4 } else { 2 };
    let frame_words = 4 * points + layout.analog_per_frame;
    let dstart = (layout.data_block - 1) * 512;
    let needed = frames
        .checked_mul(frame_words * word_size)
        .and_then(|n| n.checked_add(dstart))
        .ok_or_else(|| C3dError::BadHeader("point data size overflows".into()))?;
    if needed > data.len() {
        return Err(C3dError::Truncated {
            what: "point data".into(),
            needed,
            len: data.len(),
        });
    }
    let abs_scale = scale.abs();
    let mut coords = Vec::with_capacity(frames * points * 3);
    let mut residuals = Vec::with_capacity(frames * points);
    let mut analog = Vec::with_capacity(frames * layout.analog_per_frame);
    // The size check above makes every slice below in bounds.
    let frame_bytes = frame_words * word_size;
    let point_bytes = 4 * word_size;
    for frame in data[dstart..needed].chunks_exact(frame_bytes) {
        for pt in frame[..points * point_bytes].chunks_exact(point_bytes) {
            let (xyz, res) = if float {
                let v =
                    |i: usize| proc.f32([pt[4 * i], pt[4 * i + 1], pt[4 * i + 2], pt[4 * i + 3]]);
                ([v(0) as f64, v(1) as f64, v(2) as f64], v(3))
            } else {
                let v = |i: usize| proc.i16([pt[2 * i], pt[2 * i + 1]]);
                let s = scale as f64;
                (
                    [v(0) as f64 * s, v(1) as f64 * s, v(2) as f64 * s],
                    v(3) as f32,
                )
            };
            if res < 0.0 {
                coords.extend_from_slice(&[f64::NAN; 3]);
                residuals.push(-1.0);
            } else {
                coords.extend_from_slice(&xyz);
                // Low byte of the residual word, times |scale|.
                residuals.push(((res as i32) & 0xff) as f32 * abs_scale);
            }
        }
        let words = &frame[points * point_bytes..];
        if float {
            analog.extend(
                words
                    .chunks_exact(4)
                    .map(|c| proc.f32([c[0], c[1], c[2], c[3]]) as f64),
            );
        } else {
            analog.extend(words.chunks_exact(2).map(|c| proc.i16([c[0], c[1]]) as f64));
        }
    }
    Ok((coords, residuals, analog))
}

/// The analog channels from the raw words: `ANALOG:USED` channels (the words per frame
/// divided evenly among them), scaled by `ANALOG:OFFSET`, `SCALE`, `GEN_SCALE`; an
/// unsigned 16-bit format (`ANALOG:FORMAT` = `UNSIGNED`) reads the words as u16.
fn analog_channels(
    parameters: &BTreeMap<(String, String), Parameter>,
    layout: &Layout,
    raw: Vec<f64>,
) -> Analog {
    let get = |n: &str| parameters.get(&key("ANALOG", n));
    let numbers = |n: &str| get(n).and_then(|p| p.numbers()).unwrap_or_default();
    let channels = numbers("USED")
        .first()
        .map(|&u| u.max(0.0) as usize)
        .unwrap_or(0);
    if channels == 0
        || layout.analog_per_frame == 0
        || !layout.analog_per_frame.is_multiple_of(channels)
    {
        return Analog::default();
    }
    let per_frame = layout.analog_per_frame / channels;
    let rate_hz = numbers("RATE")
        .first()
        .copied()
        .filter(|r| r.is_finite() && *r > 0.0)
        .unwrap_or(layout.rate * per_frame as f64);
    let gen_scale = numbers("GEN_SCALE").first().copied().unwrap_or(1.0);
    let (scale, offset) = (numbers("SCALE"), numbers("OFFSET"));
    let unsigned = get("FORMAT")
        .and_then(|p| p.strings())
        .and_then(|v| v.first().cloned())
        .is_some_and(|f| f.eq_ignore_ascii_case("UNSIGNED"));
    let float = layout.scale < 0.0;
    let strings = |n: &str| get(n).and_then(|p| p.strings()).unwrap_or_default();
    let values = raw
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let c = i % channels;
            let v = if unsigned && !float {
                v as i16 as u16 as f64
            } else {
                v
            };
            let off = offset.get(c).copied().unwrap_or(0.0);
            let off = if unsigned {
                off as i16 as u16 as f64
            } else {
                off
            };
            (v - off) * scale.get(c).copied().unwrap_or(1.0) * gen_scale
        })
        .collect();
    Analog {
        rate_hz,
        labels: strings("LABELS"),
        units: strings("UNITS"),
        channels,
        values,
        t0_s: (layout.first_frame - 1) as f64 / layout.rate,
    }
}

/// Parses the chain of group and parameter records that starts 4 bytes into the
/// parameter section.
fn parse_parameters(
    b: &Bytes<'_>,
    pstart: usize,
) -> Result<BTreeMap<(String, String), Parameter>, C3dError> {
    let mut groups: BTreeMap<i8, String> = BTreeMap::new();
    let mut raw: Vec<(i8, Parameter)> = Vec::new();
    let mut at = pstart + 4;
    loop {
        if at + 2 > b.data.len() {
            break; // ran off the end without a terminator: keep what was read
        }
        let name_len = b.i8(at, "parameter record")?;
        let id = b.i8(at + 1, "parameter record")?;
        if name_len == 0 || id == 0 {
            break;
        }
        let n = name_len.unsigned_abs() as usize;
        let name_bytes = b.slice(at + 2, n, "parameter name")?;
        let name = String::from_utf8_lossy(name_bytes)
            .trim()
            .to_ascii_uppercase();
        let off_at = at + 2 + n;
        let next = b.u16(off_at, "parameter offset")? as usize;
        let bad = |reason: String| C3dError::BadParameter { offset: at, reason };
        if id < 0 {
            let dlen = b.u8(off_at + 2, "group description")? as usize;
            let desc = b.slice(off_at + 3, dlen, "group description")?;
            let _ = desc;
            groups.insert(-id, name);
        } else {
            let ty = b.i8(off_at + 2, "parameter type")?;
            let ndims = b.u8(off_at + 3, "parameter dimensions")? as usize;
            let dims: Vec<usize> = b
                .slice(off_at + 4, ndims, "parameter dimensions")?
                .iter()
                .map(|&d| d as usize)
                .collect();
            let count: usize = dims.iter().product();
            let size = match ty {
                -1 | 1 => 1,
                2 => 2,
                4 => 4,
                other => return Err(bad(format!("parameter {name}: unknown data type {other}"))),
            };
            let dat_at = off_at + 4 + ndims;
            let bytes = b.slice(dat_at, count * size, "parameter data")?;
            let data = match ty {
                -1 => ParameterData::Char(bytes.to_vec()),
                1 => ParameterData::Byte(bytes.to_vec()),
                2 => ParameterData::Int16(
                    bytes
                        .chunks_exact(2)
                        .map(|c| b.proc.i16([c[0], c[1]]))
                        .collect(),
                ),
                _ => ParameterData::Float(
                    bytes
                        .chunks_exact(4)
                        .map(|c| b.proc.f32([c[0], c[1], c[2], c[3]]))
                        .collect(),
                ),
            };
            let desc_at = dat_at + count * size;
            let description = match b.u8(desc_at, "parameter description") {
                Ok(dlen) => b
                    .slice(desc_at + 1, dlen as usize, "parameter description")
                    .map(|d| String::from_utf8_lossy(d).trim_end().to_string())
                    .unwrap_or_default(),
                Err(_) => String::new(),
            };
            raw.push((
                id,
                Parameter {
                    group: String::new(),
                    name,
                    dims,
                    data,
                    description,
                },
            ));
        }
        if next == 0 {
            break;
        }
        at = off_at + next;
    }
    let mut out = BTreeMap::new();
    for (id, mut p) in raw {
        p.group = groups
            .get(&id)
            .cloned()
            .unwrap_or_else(|| format!("GROUP{id}"));
        out.insert((p.group.clone(), p.name.clone()), p);
    }
    Ok(out)
}

/// An f32 as the f64 of its shortest round-trip decimal: event times are written as
/// decimals (1.07 s) and stored as the nearest f32 (1.07000005...); this recovers 1.07.
fn f32_decimal(x: f32) -> f64 {
    x.to_string().parse::<f64>().unwrap_or(x as f64)
}

fn read_events(parameters: &BTreeMap<(String, String), Parameter>) -> Result<Vec<Event>, C3dError> {
    let get = |n: &str| parameters.get(&key("EVENT", n));
    let wrong = |name: &str, reason: String| C3dError::WrongParameter {
        group: "EVENT".into(),
        name: name.into(),
        reason,
    };
    let Some(times) = get("TIMES") else {
        return Ok(Vec::new());
    };
    let used = get("USED")
        .and_then(|p| p.numbers())
        .and_then(|v| v.first().copied());
    let ParameterData::Float(tv) = &times.data else {
        return Err(wrong("TIMES", "expected floats".into()));
    };
    if times.dims.first() != Some(&2) {
        return Err(wrong(
            "TIMES",
            format!("expected dimensions [2, n], found {:?}", times.dims),
        ));
    }
    let n_times = tv.len() / 2;
    let n = match used {
        Some(u) if u >= 0.0 => (u as usize).min(n_times),
        _ => n_times,
    };
    let labels = get("LABELS").and_then(|p| p.strings()).unwrap_or_default();
    let contexts = get("CONTEXTS")
        .and_then(|p| p.strings())
        .unwrap_or_default();
    let mut events = Vec::with_capacity(n);
    for i in 0..n {
        let time_s = 60.0 * f32_decimal(tv[2 * i]) + f32_decimal(tv[2 * i + 1]);
        if !time_s.is_finite() {
            return Err(wrong("TIMES", format!("event {i} has a non-finite time")));
        }
        events.push(Event {
            label: labels.get(i).cloned().unwrap_or_default(),
            context: contexts.get(i).cloned().unwrap_or_default(),
            time_s,
        });
    }
    Ok(events)
}
