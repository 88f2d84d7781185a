//! Force plates of a C3D file (`FORCE_PLATFORM` group), type 2: six channels per plate,
//! Fx, Fy, Fz (N) and Mx, My, Mz (N m or N mm) about the plate's origin, in the plate's
//! own axes (C3D.org, "The C3D File Format User Guide", force platform parameters).
//!
//! The plate's axes in the lab come from `FORCE_PLATFORM:CORNERS` (lab coordinates,
//! corner 1 in the plate's +x +y quadrant, 2 in -x +y, 3 in -x -y, 4 in +x -y): x from
//! corner 2 to 1, y from corner 4 to 1, z = x cross y. `FORCE_PLATFORM:ORIGIN` is the
//! plate's origin (where the moments are taken) relative to the centre of the working
//! surface, in plate axes. The wrench is rotated into the lab, and the moment about the
//! origin is kept with the force, so that the centre of pressure can be found on the
//! surface after filtering ([`PlateWrench::centre_of_pressure`]).

use crate::data::c3d::C3d;

/// Why the plates of a file could not be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlateError {
    /// `FORCE_PLATFORM:USED` is absent or zero.
    #[error("the file has no force plates (FORCE_PLATFORM:USED is absent or 0)")]
    NoPlates,
    /// A plate type other than 2.
    #[error("force plate {plate} is of type {kind}; limb reads type 2 (forces and moments about the plate origin)")]
    Type {
        /// Plate number (1-based).
        plate: usize,
        /// Its type.
        kind: i64,
    },
    /// A parameter is missing or has the wrong shape.
    #[error("FORCE_PLATFORM:{name} is missing or too short for plate {plate}")]
    Parameter {
        /// Parameter name.
        name: &'static str,
        /// Plate number (1-based).
        plate: usize,
    },
    /// A channel number out of the analog channels.
    #[error("force plate {plate} names analog channel {channel}, but the file has {channels}")]
    Channel {
        /// Plate number (1-based).
        plate: usize,
        /// 1-based channel.
        channel: usize,
        /// Channels in the file.
        channels: usize,
    },
    /// A moment channel in a unit other than N m or N mm.
    #[error("force plate {plate}: channel `{label}` has unit `{unit}`; expected N, Nm or Nmm")]
    Unit {
        /// Plate number (1-based).
        plate: usize,
        /// Channel label.
        label: String,
        /// Its unit.
        unit: String,
    },
}

/// One plate's wrench in lab axes over its samples, as recorded (no sign change).
#[derive(Clone, Debug, PartialEq)]
pub struct PlateWrench {
    /// Plate name, `plate1`, `plate2`, ...
    pub name: String,
    /// Sampling rate (Hz).
    pub rate_hz: f64,
    /// Time of sample 0 (s from frame 1).
    pub t0_s: f64,
    /// Force (N) in lab axes, per sample: `force[axis][sample]`.
    pub force: [Vec<f64>; 3],
    /// Moment about `origin_m` (N m) in lab axes, per sample.
    pub moment: [Vec<f64>; 3],
    /// The origin the moments are about (lab, m).
    pub origin_m: [f64; 3],
    /// The centre of the working surface (lab, m).
    pub centre_m: [f64; 3],
    /// The surface's unit normal in the lab (the plate's z axis).
    pub normal: [f64; 3],
    /// The four corners (lab, m), for the record.
    pub corners_m: [[f64; 3]; 4],
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

impl PlateWrench {
    /// The centre of pressure (lab, m) and the free moment about the normal (N m) of a
    /// force `f` (N) with moment `m` (N m) about [`PlateWrench::origin_m`]: the point P
    /// of the surface plane where m = (P - origin) x f + T n. `None` when the normal
    /// force is below `min_normal_n` (no contact: P is undefined).
    pub fn centre_of_pressure(
        &self,
        f: [f64; 3],
        m: [f64; 3],
        min_normal_n: f64,
    ) -> Option<([f64; 3], f64)> {
        let n = self.normal;
        let fn_ = dot(f, n);
        if fn_.abs() < min_normal_n {
            return None;
        }
        // m' = m - (centre - origin) x f = s x f + T n, with s in the surface plane.
        let r0 = sub(self.centre_m, self.origin_m);
        let mp = sub(m, cross(r0, f));
        // n x m' = n x (s x f) + 0 = s (n.f) - f (n.s) = s (n.f), since n.s = 0.
        let nm = cross(n, mp);
        let s = [nm[0] / fn_, nm[1] / fn_, nm[2] / fn_];
        let t = dot(mp, n) - dot(cross(s, f), n);
        Some((
            [
                self.centre_m[0] + s[0],
                self.centre_m[1] + s[1],
                self.centre_m[2] + s[2],
            ],
            t,
        ))
    }

    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.force[0].len()
    }
}

/// The factor that turns a C3D length unit into m.
fn length_to_m(unit: &str) -> f64 {
    match unit.trim().to_ascii_lowercase().as_str() {
        "m" => 1.0,
        "cm" => 0.01,
        _ => 0.001, // "mm", the C3D default
    }
}

/// The plates of `c3d`, each rotated into the lab. Lengths (corners, origin) are in
/// `POINT:UNITS`; moments in N mm are converted to N m.
pub fn plates(c3d: &C3d) -> Result<Vec<PlateWrench>, PlateError> {
    let get = |n: &str| c3d.parameter("FORCE_PLATFORM", n).and_then(|p| p.numbers());
    let used = get("USED")
        .and_then(|v| v.first().copied())
        .unwrap_or(0.0)
        .max(0.0) as usize;
    if used == 0 {
        return Err(PlateError::NoPlates);
    }
    let to_m = length_to_m(
        &c3d.parameter("POINT", "UNITS")
            .and_then(|p| p.strings())
            .and_then(|v| v.first().cloned())
            .unwrap_or_else(|| "mm".into()),
    );
    let types = get("TYPE").unwrap_or_default();
    let corners = get("CORNERS").unwrap_or_default();
    let origins = get("ORIGIN").unwrap_or_default();
    let channel = get("CHANNEL").unwrap_or_default();
    let analog = &c3d.analog;
    let mut out = Vec::with_capacity(used);
    for p in 0..used {
        let plate = p + 1;
        let kind = types.get(p).copied().unwrap_or(0.0) as i64;
        if kind != 2 {
            return Err(PlateError::Type { plate, kind });
        }
        let corner = |k: usize| -> Result<[f64; 3], PlateError> {
            let i = p * 12 + k * 3;
            corners
                .get(i..i + 3)
                .map(|c| [c[0] * to_m, c[1] * to_m, c[2] * to_m])
                .ok_or(PlateError::Parameter {
                    name: "CORNERS",
                    plate,
                })
        };
        let cs = [corner(0)?, corner(1)?, corner(2)?, corner(3)?];
        let o = origins.get(p * 3..p * 3 + 3).ok_or(PlateError::Parameter {
            name: "ORIGIN",
            plate,
        })?;
        let ex = unit(sub(cs[0], cs[1]));
        let ey = unit(sub(cs[0], cs[3]));
        let ez = unit(cross(ex, ey));
        let to_lab = |v: [f64; 3]| {
            [
                ex[0] * v[0] + ey[0] * v[1] + ez[0] * v[2],
                ex[1] * v[0] + ey[1] * v[1] + ez[1] * v[2],
                ex[2] * v[0] + ey[2] * v[1] + ez[2] * v[2],
            ]
        };
        let centre = [0, 1, 2].map(|a| cs.iter().map(|c| c[a]).sum::<f64>() / 4.0);
        let ol = to_lab([o[0] * to_m, o[1] * to_m, o[2] * to_m]);
        let origin_m = [centre[0] + ol[0], centre[1] + ol[1], centre[2] + ol[2]];
        let mut chans = Vec::with_capacity(6);
        for k in 0..6 {
            let c = channel
                .get(p * 6 + k)
                .copied()
                .ok_or(PlateError::Parameter {
                    name: "CHANNEL",
                    plate,
                })? as usize;
            if c == 0 || c > analog.channels {
                return Err(PlateError::Channel {
                    plate,
                    channel: c,
                    channels: analog.channels,
                });
            }
            let unit = analog.units.get(c - 1).cloned().unwrap_or_default();
            let factor = if k < 3 {
                1.0
            } else {
                match unit.trim().to_ascii_lowercase().as_str() {
                    "nmm" | "n.mm" | "n mm" => 0.001,
                    "nm" | "n.m" | "n m" | "" => 1.0,
                    _ => {
                        return Err(PlateError::Unit {
                            plate,
                            label: analog.labels.get(c - 1).cloned().unwrap_or_default(),
                            unit,
                        })
                    }
                }
            };
            let v: Vec<f64> = analog.channel(c - 1).iter().map(|x| x * factor).collect();
            chans.push(v);
        }
        let n = chans[0].len();
        let mut force = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        let mut moment = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for j in 0..n {
            let f = to_lab([chans[0][j], chans[1][j], chans[2][j]]);
            let m = to_lab([chans[3][j], chans[4][j], chans[5][j]]);
            for a in 0..3 {
                force[a][j] = f[a];
                moment[a][j] = m[a];
            }
        }
        out.push(PlateWrench {
            name: format!("plate{plate}"),
            rate_hz: analog.rate_hz,
            t0_s: analog.t0_s,
            force,
            moment,
            origin_m,
            centre_m: centre,
            normal: ez,
            corners_m: cs,
        });
    }
    Ok(out)
}
