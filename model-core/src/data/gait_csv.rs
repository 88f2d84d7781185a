//! The CSV inputs of inverse dynamics (`docs/inverse-dynamics.md` "Inputs"):
//!
//! - markers: header `t_s`, then `<label>_x_m,<label>_y_m,<label>_z_m` per marker (or
//!   `_mm` for millimetres); an empty cell is a gap;
//! - events: `t_s,side,event`, `side` `left`/`right`, `event` `foot_strike`/`foot_off`;
//! - forces: `t_s`, then per plate `<plate>_fx_n,<plate>_fy_n,<plate>_fz_n,
//!   <plate>_cop_x_m,<plate>_cop_y_m,<plate>_cop_z_m,<plate>_tz_nm` (the force the
//!   ground exerts on the foot, lab axes; an empty centre of pressure: unloaded);
//! - angles: `t_s,hip_angle_rad,knee_angle_rad`, optional `ankle_angle_rad` and
//!   `hip_x_m,hip_y_m` (sagittal hip path, x forward, y up); `_deg` for degrees.
//!
//! Times must be uniformly spaced (to 1e-6 of the step). Errors name the line and column.

// `!(a > b)` is deliberate: it is also true when a value is NaN, which must take the
// failure branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

/// Why a CSV file could not be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CsvError {
    /// A structural problem.
    #[error("line {line}: {message}")]
    Line {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A header problem.
    #[error("header: {0}")]
    Header(String),
}

/// A CSV file's rows: each with its 1-based line number and its cells.
type Rows = Vec<(usize, Vec<String>)>;

fn header_and_rows(text: &str) -> Result<(Vec<String>, Rows), CsvError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (_, header) = lines
        .next()
        .ok_or_else(|| CsvError::Header("the file is empty".into()))?;
    let header: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    let rows = lines
        .map(|(i, l)| {
            (
                i + 1,
                l.split(',')
                    .map(|s| s.trim().to_string())
                    .collect::<Vec<_>>(),
            )
        })
        .collect::<Vec<_>>();
    for (line, r) in &rows {
        if r.len() != header.len() {
            return Err(CsvError::Line {
                line: *line,
                message: format!("{} cells, the header has {}", r.len(), header.len()),
            });
        }
    }
    Ok((header, rows))
}

fn number(line: usize, column: &str, cell: &str, gap_ok: bool) -> Result<f64, CsvError> {
    if cell.is_empty() {
        if gap_ok {
            return Ok(f64::NAN);
        }
        return Err(CsvError::Line {
            line,
            message: format!("`{column}` is empty"),
        });
    }
    cell.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| CsvError::Line {
            line,
            message: format!("`{column}` = `{cell}` is not a finite number"),
        })
}

/// The times of the rows, checked uniform; returns (t, rate in Hz).
fn times(rows: &[(usize, Vec<String>)], col: usize) -> Result<(Vec<f64>, f64), CsvError> {
    let t = rows
        .iter()
        .map(|(line, r)| number(*line, "t_s", &r[col], false))
        .collect::<Result<Vec<f64>, _>>()?;
    if t.len() < 2 {
        return Err(CsvError::Header(format!(
            "{} rows: at least 2 are needed",
            t.len()
        )));
    }
    let h = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(h > 0.0) {
        return Err(CsvError::Header("t_s does not increase".into()));
    }
    for (k, w) in t.windows(2).enumerate() {
        if ((w[1] - w[0]) - h).abs() > 1e-6 * h.max(1e-3) + 1e-9 {
            return Err(CsvError::Line {
                line: rows[k + 1].0,
                message: format!(
                    "t_s steps by {} s here but by {} s on average: samples must be uniform",
                    w[1] - w[0],
                    h
                ),
            });
        }
    }
    Ok((t, 1.0 / h))
}

fn t_column(header: &[String]) -> Result<usize, CsvError> {
    header
        .iter()
        .position(|h| h == "t_s")
        .ok_or_else(|| CsvError::Header("no `t_s` column".into()))
}

/// Markers read from a CSV file (m).
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerTable {
    /// Times (s).
    pub t_s: Vec<f64>,
    /// Rate (Hz).
    pub rate_hz: f64,
    /// Labels in header order.
    pub labels: Vec<String>,
    /// Positions per label, per row (m; NaN in gaps).
    pub xyz: Vec<Vec<[f64; 3]>>,
}

/// Reads a markers CSV.
pub fn read_markers(text: &str) -> Result<MarkerTable, CsvError> {
    let (header, rows) = header_and_rows(text)?;
    let tc = t_column(&header)?;
    let (t_s, rate_hz) = times(&rows, tc)?;
    let mut labels: Vec<String> = Vec::new();
    let mut cols: Vec<([usize; 3], f64)> = Vec::new();
    for (i, h) in header.iter().enumerate() {
        if i == tc {
            continue;
        }
        let (stem, scale) = if let Some(s) = h.strip_suffix("_m") {
            (s, 1.0)
        } else if let Some(s) = h.strip_suffix("_mm") {
            (s, 0.001)
        } else {
            return Err(CsvError::Header(format!(
                "column `{h}`: expected <label>_x_m, _y_m, _z_m (or _mm)"
            )));
        };
        let Some((label, axis)) = stem.rsplit_once('_') else {
            return Err(CsvError::Header(format!(
                "column `{h}`: no axis (_x, _y, _z)"
            )));
        };
        let a = match axis {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => {
                return Err(CsvError::Header(format!(
                    "column `{h}`: the axis must be x, y or z"
                )))
            }
        };
        let idx = match labels.iter().position(|l| l == label) {
            Some(p) => p,
            None => {
                labels.push(label.to_string());
                cols.push(([usize::MAX; 3], scale));
                labels.len() - 1
            }
        };
        if cols[idx].1 != scale {
            return Err(CsvError::Header(format!(
                "marker `{label}` mixes _m and _mm columns"
            )));
        }
        cols[idx].0[a] = i;
    }
    for (l, (c, _)) in labels.iter().zip(&cols) {
        if c.contains(&usize::MAX) {
            return Err(CsvError::Header(format!(
                "marker `{l}` lacks one of its _x, _y, _z columns"
            )));
        }
    }
    let mut xyz = vec![Vec::with_capacity(rows.len()); labels.len()];
    for (line, r) in &rows {
        for (m, (c, scale)) in cols.iter().enumerate() {
            let mut p = [0.0; 3];
            for a in 0..3 {
                p[a] = number(*line, &header[c[a]], &r[c[a]], true)? * scale;
            }
            if p.iter().any(|v| v.is_nan()) {
                p = [f64::NAN; 3];
            }
            xyz[m].push(p);
        }
    }
    Ok(MarkerTable {
        t_s,
        rate_hz,
        labels,
        xyz,
    })
}

/// One event row: time (s), side and event as written (checked).
#[derive(Clone, Debug, PartialEq)]
pub struct EventRow {
    /// Time (s).
    pub t_s: f64,
    /// `left` or `right`.
    pub side: String,
    /// `foot_strike` or `foot_off`.
    pub event: String,
}

/// Reads an events CSV.
pub fn read_events(text: &str) -> Result<Vec<EventRow>, CsvError> {
    let (header, rows) = header_and_rows(text)?;
    let col = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| {
            CsvError::Header(format!("no `{name}` column (expected t_s,side,event)"))
        })
    };
    let (tc, sc, ec) = (col("t_s")?, col("side")?, col("event")?);
    rows.iter()
        .map(|(line, r)| {
            let side = r[sc].to_ascii_lowercase();
            if side != "left" && side != "right" {
                return Err(CsvError::Line {
                    line: *line,
                    message: format!("side `{}`: allowed are left and right", r[sc]),
                });
            }
            let event = r[ec].to_ascii_lowercase();
            if event != "foot_strike" && event != "foot_off" {
                return Err(CsvError::Line {
                    line: *line,
                    message: format!("event `{}`: allowed are foot_strike and foot_off", r[ec]),
                });
            }
            Ok(EventRow {
                t_s: number(*line, "t_s", &r[tc], false)?,
                side,
                event,
            })
        })
        .collect()
}

/// One plate of a forces CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateColumns {
    /// The plate's name (the column prefix).
    pub name: String,
    /// Force on the foot (N) per axis, per row.
    pub force: [Vec<f64>; 3],
    /// Centre of pressure (m) per axis, per row; NaN where empty (unloaded).
    pub cop: [Vec<f64>; 3],
    /// Free moment about the vertical (N m).
    pub tz_nm: Vec<f64>,
}

/// A forces CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceTable {
    /// Times (s).
    pub t_s: Vec<f64>,
    /// Rate (Hz).
    pub rate_hz: f64,
    /// The plates.
    pub plates: Vec<PlateColumns>,
}

/// The seven columns of a plate, in order.
pub const PLATE_SUFFIXES: [&str; 7] = [
    "_fx_n", "_fy_n", "_fz_n", "_cop_x_m", "_cop_y_m", "_cop_z_m", "_tz_nm",
];

/// Reads a forces CSV.
pub fn read_forces(text: &str) -> Result<ForceTable, CsvError> {
    let (header, rows) = header_and_rows(text)?;
    let tc = t_column(&header)?;
    let (t_s, rate_hz) = times(&rows, tc)?;
    let mut names: Vec<String> = Vec::new();
    for h in header.iter().filter(|h| *h != "t_s") {
        let Some(name) = h.strip_suffix("_fx_n") else {
            continue;
        };
        names.push(name.to_string());
    }
    if names.is_empty() {
        return Err(CsvError::Header("no `<plate>_fx_n` column".into()));
    }
    let mut plates = Vec::new();
    for name in names {
        let mut idx = [0usize; 7];
        for (k, suf) in PLATE_SUFFIXES.iter().enumerate() {
            let col = format!("{name}{suf}");
            idx[k] = header
                .iter()
                .position(|h| *h == col)
                .ok_or_else(|| CsvError::Header(format!("plate `{name}` lacks `{col}`")))?;
        }
        let mut v: Vec<Vec<f64>> = (0..7).map(|_| Vec::with_capacity(rows.len())).collect();
        for (line, r) in &rows {
            for k in 0..7 {
                let gap_ok = (3..6).contains(&k);
                v[k].push(number(*line, &header[idx[k]], &r[idx[k]], gap_ok)?);
            }
        }
        let mut it = v.into_iter();
        let mut next = || it.next().unwrap_or_default();
        plates.push(PlateColumns {
            name,
            force: [next(), next(), next()],
            cop: [next(), next(), next()],
            tz_nm: next(),
        });
    }
    Ok(ForceTable {
        t_s,
        rate_hz,
        plates,
    })
}

/// An angles CSV (rad; the sagittal hip path in m if given).
#[derive(Clone, Debug, PartialEq)]
pub struct AngleTable {
    /// Times (s).
    pub t_s: Vec<f64>,
    /// Rate (Hz).
    pub rate_hz: f64,
    /// Hip angle (rad): the thigh from the downward vertical, flexion positive.
    pub hip: Vec<f64>,
    /// Knee flexion (rad).
    pub knee: Vec<f64>,
    /// Ankle dorsiflexion (rad), if given.
    pub ankle: Option<Vec<f64>>,
    /// Hip path (m), if given.
    pub hip_path: Option<Vec<[f64; 2]>>,
}

/// Reads an angles CSV.
pub fn read_angles(text: &str) -> Result<AngleTable, CsvError> {
    let (header, rows) = header_and_rows(text)?;
    let tc = t_column(&header)?;
    let (t_s, rate_hz) = times(&rows, tc)?;
    let angle = |stem: &str, required: bool| -> Result<Option<Vec<f64>>, CsvError> {
        let (col, scale) = if let Some(c) = header.iter().position(|h| *h == format!("{stem}_rad"))
        {
            (c, 1.0)
        } else if let Some(c) = header.iter().position(|h| *h == format!("{stem}_deg")) {
            (c, std::f64::consts::PI / 180.0)
        } else if required {
            return Err(CsvError::Header(format!(
                "no `{stem}_rad` (or `{stem}_deg`) column"
            )));
        } else {
            return Ok(None);
        };
        rows.iter()
            .map(|(line, r)| number(*line, &header[col], &r[col], false).map(|v| v * scale))
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    };
    let hip = angle("hip_angle", true)?.unwrap_or_default();
    let knee = angle("knee_angle", true)?.unwrap_or_default();
    let ankle = angle("ankle_angle", false)?;
    let pos = |name: &str| header.iter().position(|h| h == name);
    let hip_path = match (pos("hip_x_m"), pos("hip_y_m")) {
        (Some(x), Some(y)) => Some(
            rows.iter()
                .map(|(line, r)| {
                    Ok([
                        number(*line, "hip_x_m", &r[x], false)?,
                        number(*line, "hip_y_m", &r[y], false)?,
                    ])
                })
                .collect::<Result<Vec<_>, CsvError>>()?,
        ),
        (None, None) => None,
        _ => {
            return Err(CsvError::Header(
                "the hip path needs both hip_x_m and hip_y_m".into(),
            ))
        }
    };
    Ok(AngleTable {
        t_s,
        rate_hz,
        hip,
        knee,
        ankle,
        hip_path,
    })
}
