//! `walk` and `walk_sweep`: the period-one gaits of a passive walker on a slope (rad)
//! and the sweep over slopes (`model_core::walk`), for a shipped walker (`simplest`,
//! `compass`, `kneed`, `paper`) or a walker file, as `limb walk` runs them. The keys are
//! those of `limb walk --json` and `limb walk --sweep ... --json`.

use crate::convert::to_py;
use crate::errors::{argument, model_file, released, Failure, Outcome};
use model_core::data::walker_file::WalkerFile;
use model_core::walk::sweep::{MAX_SLOPES, MAX_STRIDES};
use model_core::walk::{
    builtin_walker, find_gaits, sweep, BoxedWalker, GaitSearch, KneedRuntimeWalker, RuntimeWalker,
    SweepOptions, BUILTIN_NAMES,
};
use model_symbolic::declaration::SLOPE_PARAMETER;
use model_symbolic::walker::WalkerSpec;
use pyo3::prelude::*;
use serde_json::{json, Value};
use std::collections::BTreeMap;

/// A walker to build at any slope.
enum Source {
    Builtin(String),
    File {
        name: String,
        folded: WalkerSpec,
        dimensionless: bool,
        kneed: bool,
    },
}

impl Source {
    fn open(model: &str) -> Outcome<Source> {
        if BUILTIN_NAMES.contains(&model) {
            return Ok(Source::Builtin(model.to_string()));
        }
        if !(model.ends_with(".toml") || model.contains(['/', '\\'])) {
            return Err(argument(
                "model",
                format!(
                    "unknown walker `{model}`; the shipped walkers are {}, and a walker file is given by its path (ending in `.toml`)",
                    BUILTIN_NAMES.join(", ")
                ),
            ));
        }
        let text = std::fs::read_to_string(model).ok();
        let file = WalkerFile::from_path(model)
            .map_err(|e| model_file(&e, Some(model), text.as_deref()))?;
        Ok(Source::File {
            kneed: file.is_kneed(),
            folded: file.folded_spec(),
            name: file.name,
            dimensionless: file.dimensionless,
        })
    }

    fn at_slope(&self, slope: f64) -> Outcome<BoxedWalker> {
        match self {
            Source::Builtin(name) => match builtin_walker(name, slope) {
                Some(w) => w.map_err(|e| Failure::Work(e.to_string())),
                None => Err(argument("model", format!("unknown walker `{name}`"))),
            },
            Source::File {
                name,
                folded,
                dimensionless,
                kneed,
            } => {
                let values = [(SLOPE_PARAMETER, slope)];
                let fail =
                    |e: &dyn std::fmt::Display| Failure::Work(format!("walker `{name}`: {e}"));
                Ok(if *kneed {
                    let w = KneedRuntimeWalker::new(folded, &values).map_err(|e| fail(&e))?;
                    if *dimensionless {
                        Box::new(w.into_dimensionless())
                    } else {
                        Box::new(w)
                    }
                } else {
                    let w = RuntimeWalker::new(folded, &values).map_err(|e| fail(&e))?;
                    if *dimensionless {
                        Box::new(w.into_dimensionless())
                    } else {
                        Box::new(w)
                    }
                })
            }
        }
    }
}

fn downhill(x: f64) -> bool {
    x > 0.0 && x < std::f64::consts::FRAC_PI_2
}

fn eigenvalues(e: &[(f64, f64)]) -> Value {
    Value::Array(
        e.iter()
            .map(|&(re, im)| json!({"re": re, "im": im}))
            .collect(),
    )
}

/// The gaits' names in `limb walk`: one period-one gait, or the long and the short one.
fn kinds(n: usize) -> Vec<String> {
    match n {
        1 => vec!["period-one".into()],
        2 => vec!["long".into(), "short".into()],
        _ => (1..=n).map(|k| format!("period-one-{k}")).collect(),
    }
}

fn walk_json(model: &str, slope: f64) -> Outcome<Value> {
    if !downhill(slope) {
        return Err(argument(
            "slope",
            format!("{slope} rad: a passive walker needs a downhill slope, 0 < slope < pi/2 rad"),
        ));
    }
    let source = Source::open(model)?;
    let walker = source.at_slope(slope)?;
    let gaits = find_gaits(walker.as_ref(), &GaitSearch::default());
    let names = walker.state_names();
    let unit = if walker.dimensionless() {
        "sqrt(L/g)"
    } else {
        "s"
    };
    let list: Vec<Value> = kinds(gaits.len())
        .into_iter()
        .zip(&gaits)
        .map(|(kind, g)| {
            let state: BTreeMap<String, f64> = names
                .iter()
                .cloned()
                .zip(g.after_strike.iter().copied())
                .collect();
            json!({
                "kind": kind,
                "period": 1,
                "state_after_strike": state,
                "step_period": g.step_period,
                "step_period_unit": unit,
                "step_length": g.step_length,
                "speed": g.speed,
                "half_interleg_angle_rad": g.half_interleg_angle,
                "eigenvalues": eigenvalues(&g.eigenvalues),
                "stable": g.stable,
            })
        })
        .collect();
    Ok(json!({
        "status": if gaits.is_empty() { "no_gait" } else { "ok" },
        "slope_rad": slope,
        "gaits": list,
    }))
}

fn sweep_json(model: &str, from: f64, to: f64, steps: usize, strides: usize) -> Outcome<Value> {
    if !(downhill(from) && downhill(to)) {
        return Err(argument(
            "slope",
            "both slopes must be downhill, 0 < slope < pi/2 rad",
        ));
    }
    if to <= from {
        return Err(argument(
            "slope",
            format!("({from}, {to}): FROM must be below TO"),
        ));
    }
    if !(2..=MAX_SLOPES).contains(&steps) {
        return Err(argument(
            "steps",
            format!("{steps}: a sweep takes 2 to {MAX_SLOPES} slopes"),
        ));
    }
    if !(4..=MAX_STRIDES).contains(&strides) {
        return Err(argument(
            "strides",
            format!(
                "{strides}: 4 to {MAX_STRIDES} strides per slope (half are discarded as transient)"
            ),
        ));
    }
    let source = Source::open(model)?;
    let options = SweepOptions::evenly(from, to, steps, strides);
    let report = sweep(
        |slope| source.at_slope(slope).map_err(|e| e.to_string()),
        &options,
        |_: usize, _: usize| {},
    )
    .map_err(|e| Failure::Argument(e.to_string()))?;
    let slopes: Vec<Value> = report
        .points
        .iter()
        .map(|p| {
            json!({
                "slope_rad": p.slope,
                "period": p.period,
                "fell": p.fell,
                "stance_angles_rad": p.distinct_stance_angles,
                "lyapunov_exponent_per_stride": p.lyapunov_exponent,
                "period_one": p.period_one.as_ref().map(|g| json!({
                    "stance_angle_rad": g.stance_angle,
                    "eigenvalues": eigenvalues(&g.eigenvalues),
                    "stable": g.stable,
                })),
            })
        })
        .collect();
    Ok(json!({
        "status": if report.points.iter().all(|p| p.fell) { "no_gait" } else { "ok" },
        "model": model,
        "strides_per_slope": options.strides + options.transient,
        "transient_strides": options.transient,
        "first_period_doubling_slope_rad": report.first_period_doubling_slope,
        "first_period_doubling_bracket_rad": report.first_period_doubling_bracket.map(|(a, b)| [a, b]),
        "period_doublings": report.period_doublings.iter()
            .map(|&(from_period, slope_rad)| json!({"from_period": from_period, "slope_rad": slope_rad}))
            .collect::<Vec<_>>(),
        "chaotic_slopes_rad": report.chaotic().map(|p| p.slope).collect::<Vec<_>>(),
        "max_lyapunov_exponent_per_stride": report.max_lyapunov_exponent(),
        "falling_slope_rad": report.falling_slope,
        "no_period_one_slope_rad": report.no_period_one_slope,
        "slopes": slopes,
    }))
}

/// The period-one gaits of walker `model` on a slope of `slope` rad.
#[pyfunction]
pub fn walk(py: Python<'_>, model: String, slope: f64) -> PyResult<Bound<'_, PyAny>> {
    let value = released(py, || walk_json(&model, slope))?;
    to_py(py, &value)
}

/// The sweep of walker `model` over `steps` slopes evenly from `low` to `high` rad.
#[pyfunction]
pub fn walk_sweep(
    py: Python<'_>,
    model: String,
    low: f64,
    high: f64,
    steps: usize,
    strides: usize,
) -> PyResult<Bound<'_, PyAny>> {
    let value = released(py, || sweep_json(&model, low, high, steps, strides))?;
    to_py(py, &value)
}
