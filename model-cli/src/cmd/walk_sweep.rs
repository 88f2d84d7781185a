//! `limb walk --sweep slope=FROM..TO`: a walker's gait followed along the slope
//! (`model_core::walk::sweep`), its bifurcation diagram (the stance angle just after
//! each heel strike), the period doublings, the largest Lyapunov exponent where the
//! motion is aperiodic, and the slope past which it falls.

use super::walk::{json_eigenvalues, JsonEigenvalue};
use crate::error::{CliError, CliResult, EXIT_OK, EXIT_UNREACHABLE};
use crate::meta::json_with_meta;
use crate::output::{check_writable, print_stdout, write_atomic, write_atomic_with};
use crate::plot::{line_plot, Series};
use crate::walker_source::WalkerSource;
use model_core::data::units;
use model_core::walk::sweep::{MAX_SLOPES, MAX_STRIDES};
use model_core::walk::{sweep, SweepOptions, SweepReport};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Slopes of a sweep when --steps is not given.
pub const DEFAULT_STEPS: usize = 100;
/// Strides per slope when --strides is not given: the first half discarded as
/// transient, the second recorded.
pub const DEFAULT_STRIDES: usize = 300;

/// What the sweep is asked for.
pub struct SweepRequest<'a> {
    /// `--model`.
    pub model: &'a str,
    /// `slope=FROM..TO`.
    pub spec: &'a str,
    /// Number of slopes.
    pub steps: usize,
    /// Strides per slope.
    pub strides: usize,
    /// `--plot FILE.svg`.
    pub plot: Option<&'a Path>,
    /// `--out FILE.csv`.
    pub out: Option<&'a Path>,
    /// `#` meta lines above the CSV's header (not `--no-csv-meta`).
    pub csv_meta: bool,
    /// `--degrees`: angles in degrees in the diagram and the CSV.
    pub degrees: bool,
    /// `--json`.
    pub json: bool,
}

/// Parses `slope=FROM..TO` (angles with units) into (from, to) in rad.
pub fn parse_sweep(spec: &str) -> CliResult<(f64, f64)> {
    let malformed = |why: &str| {
        CliError::input(format!(
            "--sweep {spec}: {why}; expected slope=FROM..TO with units, e.g. slope=0.001rad..0.02rad"
        ))
    };
    let (name, range) = spec.split_once('=').ok_or_else(|| malformed("no `=`"))?;
    if name.trim() != "slope" {
        return Err(malformed(&format!(
            "the swept quantity is `{}`; only `slope` can be swept",
            name.trim()
        )));
    }
    let (from, to) = range
        .split_once("..")
        .ok_or_else(|| malformed("no `..` between the two slopes"))?;
    let angle = |s: &str| {
        units::parse_angle(s).map_err(|e| CliError::input(format!("--sweep {spec}: {e}")))
    };
    let (from, to) = (angle(from)?, angle(to)?);
    let downhill = |x: f64| x > 0.0 && x < std::f64::consts::FRAC_PI_2;
    if !(downhill(from) && downhill(to)) {
        return Err(malformed("both slopes must be downhill, 0 < slope < 90deg"));
    }
    if to <= from {
        return Err(malformed("FROM must be below TO"));
    }
    Ok((from, to))
}

#[derive(Serialize)]
struct JsonPeriodOne {
    stance_angle_rad: f64,
    eigenvalues: Vec<JsonEigenvalue>,
    stable: bool,
}

#[derive(Serialize)]
struct JsonSlope {
    slope_rad: f64,
    /// The least period of the attractor (strides); null when aperiodic or fallen.
    period: Option<usize>,
    fell: bool,
    /// The distinct stance angles of the attractor just after a strike (rad).
    stance_angles_rad: Vec<f64>,
    lyapunov_exponent_per_stride: Option<f64>,
    period_one: Option<JsonPeriodOne>,
    /// False when the orbit had neither a period nor a converged Lyapunov exponent
    /// within `settle_strides` strides: a transient, not chaos.
    settled: bool,
    /// Strides walked at this slope, the transient included.
    strides_walked: usize,
}

#[derive(Serialize)]
struct JsonDoubling {
    from_period: usize,
    slope_rad: f64,
}

#[derive(Serialize)]
struct JsonSweep<'a> {
    status: &'static str,
    model: &'a str,
    strides_per_slope: usize,
    transient_strides: usize,
    first_period_doubling_slope_rad: Option<f64>,
    first_period_doubling_bracket_rad: Option<[f64; 2]>,
    period_doublings: Vec<JsonDoubling>,
    /// The most strides walked at one slope while an orbit with no period settles.
    settle_strides: usize,
    /// The slopes with an aperiodic attractor and a positive Lyapunov exponent (rad).
    chaotic_slopes_rad: Vec<f64>,
    /// The slopes whose orbit had not settled within `settle_strides` strides (rad).
    unsettled_slopes_rad: Vec<f64>,
    max_lyapunov_exponent_per_stride: Option<f64>,
    falling_slope_rad: Option<f64>,
    no_period_one_slope_rad: Option<f64>,
    slopes: Vec<JsonSlope>,
}

fn json<'a>(model: &'a str, report: &SweepReport, options: &SweepOptions) -> JsonSweep<'a> {
    JsonSweep {
        status: if report.points.iter().all(|p| p.fell) {
            "no_gait"
        } else {
            "ok"
        },
        model,
        strides_per_slope: options.strides + options.transient,
        transient_strides: options.transient,
        first_period_doubling_slope_rad: report.first_period_doubling_slope,
        first_period_doubling_bracket_rad: report
            .first_period_doubling_bracket
            .map(|(a, b)| [a, b]),
        period_doublings: report
            .period_doublings
            .iter()
            .map(|&(from_period, slope_rad)| JsonDoubling {
                from_period,
                slope_rad,
            })
            .collect(),
        settle_strides: options.settle_strides,
        chaotic_slopes_rad: report.chaotic().map(|p| p.slope).collect(),
        unsettled_slopes_rad: report.unsettled().map(|p| p.slope).collect(),
        max_lyapunov_exponent_per_stride: report.max_lyapunov_exponent(),
        falling_slope_rad: report.falling_slope,
        no_period_one_slope_rad: report.no_period_one_slope,
        slopes: report
            .points
            .iter()
            .map(|p| JsonSlope {
                slope_rad: p.slope,
                period: p.period,
                fell: p.fell,
                stance_angles_rad: p.distinct_stance_angles.clone(),
                lyapunov_exponent_per_stride: p.lyapunov_exponent,
                period_one: p.period_one.as_ref().map(|g| JsonPeriodOne {
                    stance_angle_rad: g.stance_angle,
                    eigenvalues: json_eigenvalues(&g.eigenvalues),
                    stable: g.stable,
                }),
                settled: p.settled,
                strides_walked: p.strides_walked,
            })
            .collect(),
    }
}

/// A progress bar of the sweep's slopes on stderr (see [`crate::progress`]).
fn progress(steps: usize) -> impl Fn(usize, usize) + Sync {
    let bar = crate::progress::Bar::new(steps as u64, "walk sweep", "slopes");
    move |done: usize, total: usize| {
        bar.set(done as u64);
        if done == total {
            bar.finish();
        }
    }
}

/// Runs the sweep; exit 3 when the walker falls at every slope.
pub fn run(request: &SweepRequest) -> CliResult<i32> {
    let (from, to) = parse_sweep(request.spec)?;
    if !(2..=MAX_SLOPES).contains(&request.steps) {
        return Err(CliError::input(format!(
            "--steps {}: a sweep takes 2 to {MAX_SLOPES} slopes",
            request.steps
        )));
    }
    if !(4..=MAX_STRIDES).contains(&request.strides) {
        return Err(CliError::input(format!(
            "--strides {}: 4 to {MAX_STRIDES} strides per slope (half are discarded as transient)",
            request.strides
        )));
    }
    if let Some(path) = request.plot {
        check_writable(path).map_err(|e| CliError::input(format!("--plot: {e}")))?;
    }
    if let Some(path) = request.out {
        check_writable(path).map_err(|e| CliError::input(format!("--out: {e}")))?;
    }
    let source = WalkerSource::open(request.model)?;
    let options = SweepOptions::evenly(from, to, request.steps, request.strides);
    let started = Instant::now();
    let report = sweep(
        |slope| source.at_slope(slope).map_err(|e| e.to_string()),
        &options,
        progress(request.steps),
    )
    .map_err(|e| CliError::input(e.to_string()))?;
    let wall_s = started.elapsed().as_secs_f64();
    if let Some(path) = request.plot {
        write_atomic(
            path,
            diagram(request.model, &report, request.degrees)?.as_bytes(),
        )?;
    }
    let walker = source.at_slope(from)?;
    let meta = super::walk::walk_meta(request.model, walker.as_ref())
        .with("sweep", serde_json::json!({"from_rad": from, "to_rad": to, "steps": request.steps, "strides": request.strides}));
    if let Some(path) = request.out {
        let comments = request.csv_meta.then(|| meta.csv_comments());
        write_atomic_with(path, |w| {
            write_csv(w, &report, comments.as_deref(), request.degrees)
        })?;
    }
    let out = json(request.model, &report, &options);
    let text = if request.json {
        json_with_meta(
            &out,
            &meta,
            &super::walk::walk_units(walker.dimensionless()),
        )?
    } else {
        render(&out, request.plot, wall_s)
    };
    print_stdout(&text)?;
    Ok(if out.status == "ok" {
        EXIT_OK
    } else {
        EXIT_UNREACHABLE
    })
}

/// The points of the bifurcation diagram, (slope, stance angle) in rad: the
/// attractor's stance angles at each slope, and the period-one gait (stable or not).
struct DiagramPoints {
    attractor: Vec<(f64, f64)>,
    period_one: Vec<(f64, f64)>,
}

impl DiagramPoints {
    fn of(report: &SweepReport) -> DiagramPoints {
        let mut d = DiagramPoints {
            attractor: vec![],
            period_one: vec![],
        };
        for p in &report.points {
            for &a in &p.distinct_stance_angles {
                d.attractor.push((p.slope, a));
            }
            if let Some(g) = &p.period_one {
                d.period_one.push((p.slope, g.stance_angle));
            }
        }
        d
    }
}

/// The factor from rad to the unit asked for, and the unit's name.
fn angle_unit(degrees: bool) -> (f64, &'static str) {
    if degrees {
        (180.0 / std::f64::consts::PI, "deg")
    } else {
        (1.0, "rad")
    }
}

/// The diagram's points as CSV, after the meta's `#` lines when given: one row per
/// point, angles in degrees (columns `_deg`) when `degrees`. Numbers are printed as the
/// shortest decimals that read back to the same f64.
fn write_csv(
    w: &mut dyn std::io::Write,
    report: &SweepReport,
    comments: Option<&str>,
    degrees: bool,
) -> std::io::Result<()> {
    if let Some(c) = comments {
        w.write_all(c.as_bytes())?;
    }
    let (k, unit) = angle_unit(degrees);
    writeln!(w, "slope_{unit},curve,stance_angle_{unit}")?;
    let d = DiagramPoints::of(report);
    for (curve, points) in [("attractor", &d.attractor), ("period_one", &d.period_one)] {
        for (slope, angle) in points {
            writeln!(w, "{},{curve},{}", k * slope, k * angle)?;
        }
    }
    Ok(())
}

/// The bifurcation diagram: the attractor's stance angles at each slope, and the
/// period-one gait (stable or not) beside them; angles in degrees when `degrees`.
fn diagram(model: &str, report: &SweepReport, degrees: bool) -> CliResult<String> {
    let (k, unit) = angle_unit(degrees);
    let d = DiagramPoints::of(report);
    let xs = |p: &[(f64, f64)]| p.iter().map(|q| k * q.0).collect::<Vec<f64>>();
    let ys = |p: &[(f64, f64)]| p.iter().map(|q| k * q.1).collect::<Vec<f64>>();
    let (ax, ay, gx, gy) = (
        xs(&d.attractor),
        ys(&d.attractor),
        xs(&d.period_one),
        ys(&d.period_one),
    );
    line_plot(
        &format!("Bifurcation diagram of the {model} walker"),
        &format!("slope gamma ({unit})"),
        &format!("stance angle after heel strike ({unit})"),
        &[
            Series {
                label: "attractor",
                x: &ax,
                y: &ay,
            },
            Series {
                label: "period-one gait",
                x: &gx,
                y: &gy,
            },
        ],
        true,
    )
}

fn opt(x: Option<f64>) -> String {
    x.map_or("none in the range".into(), |v| {
        format!("{v:.6} rad ({:.4} deg)", v.to_degrees())
    })
}

fn render(out: &JsonSweep, plot: Option<&Path>, wall_s: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "walker {} along the slope: {} slopes, {} strides each ({} discarded as transient)",
        out.model,
        out.slopes.len(),
        out.strides_per_slope,
        out.transient_strides
    );
    let _ = writeln!(
        s,
        "first period doubling (an eigenvalue of the period-one gait crosses -1): {}",
        opt(out.first_period_doubling_slope_rad)
    );
    if let Some([a, b]) = out.first_period_doubling_bracket_rad {
        let _ = writeln!(s, "  bracketed by the grid between {a:.6} and {b:.6} rad");
    }
    for d in &out.period_doublings {
        let _ = writeln!(
            s,
            "attractor period {} -> {}: near {}",
            d.from_period,
            2 * d.from_period,
            opt(Some(d.slope_rad))
        );
    }
    match (
        out.chaotic_slopes_rad.first(),
        out.chaotic_slopes_rad.last(),
    ) {
        (Some(a), Some(b)) => {
            let _ = writeln!(
                s,
                "chaotic (aperiodic, largest Lyapunov exponent > 0) at {} slopes between {a:.6} and {b:.6} rad; largest exponent {:.4} per stride",
                out.chaotic_slopes_rad.len(),
                out.max_lyapunov_exponent_per_stride.unwrap_or(f64::NAN)
            );
        }
        _ => {
            let _ = writeln!(s, "chaotic: at no slope of the sweep");
        }
    }
    if let (Some(a), Some(b)) = (
        out.unsettled_slopes_rad.first(),
        out.unsettled_slopes_rad.last(),
    ) {
        let _ = writeln!(
            s,
            "not settled (no period, and no converged Lyapunov exponent, within {} strides) at {} slopes between {a:.6} and {b:.6} rad: a transient, neither periodic nor chaotic",
            out.settle_strides,
            out.unsettled_slopes_rad.len()
        );
    }
    let _ = writeln!(
        s,
        "falls (no stride ends in a heel strike) from: {}",
        opt(out.falling_slope_rad)
    );
    let _ = writeln!(
        s,
        "\n{:>12}  {:>11}  {:>10}  {:>9}  stance angles after strike (rad)",
        "slope (rad)", "period", "Lyapunov", "stable p1"
    );
    for p in &out.slopes {
        let period = match (p.fell, p.period, p.settled) {
            (true, _, _) => "fell".to_string(),
            (false, Some(n), _) => n.to_string(),
            (false, None, true) => "aperiodic".to_string(),
            (false, None, false) => "not settled".to_string(),
        };
        let lyap = p
            .lyapunov_exponent_per_stride
            .map_or("-".into(), |l| format!("{l:.4}"));
        let stable = p
            .period_one
            .as_ref()
            .map_or("none", |g| if g.stable { "yes" } else { "no" });
        let angles: Vec<String> = p
            .stance_angles_rad
            .iter()
            .take(8)
            .map(|a| format!("{a:.6}"))
            .collect();
        let more = if p.stance_angles_rad.len() > 8 {
            format!(" ... ({} values)", p.stance_angles_rad.len())
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "{:>12.6}  {:>11}  {:>10}  {:>9}  {}{more}",
            p.slope_rad,
            period,
            lyap,
            stable,
            angles.join(" ")
        );
    }
    if let Some(path) = plot {
        let _ = writeln!(s, "\nbifurcation diagram written to {}", path.display());
    }
    let _ = writeln!(s, "wall time {wall_s:.2} s");
    s
}
