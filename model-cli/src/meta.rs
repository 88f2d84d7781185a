//! Outputs that say what they are (`docs/outputs.md`): the `meta` object every JSON
//! output carries (limb's version, the command line, the model with its parameters,
//! the initial state, the integrator and its tolerances, the time and date), the
//! `units` object naming the unit of every numeric key, the same metadata as `#`
//! comment lines above a CSV file's header, and `--from-meta FILE.json`, which reruns
//! the run a JSON file records.
//!
//! The metadata is added beside the existing keys; no key of an output changes.

use crate::error::{CliError, CliResult};
use model_core::integrate::Method;
use model_core::ChainParameters;
use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};
use serde_json::{json, Map, Value};
use std::ffi::OsString;
use std::sync::{Mutex, OnceLock};

/// The command line of this run (after `--from-meta` is expanded), `limb` first.
static ARGV: OnceLock<Vec<String>> = OnceLock::new();

/// Model and walker files recorded in the meta of a `--from-meta` file: (path as the
/// recorded command line gives it, text). They are read from here instead of the disk,
/// so a rerun rebuilds the recorded model even if the file changed or is gone.
static RECORDED_FILES: Mutex<Vec<(String, String)>> = Mutex::new(Vec::new());

/// Records this run's command line, the program as `limb` (not the path it was run
/// by, so that the same run records the same line wherever the binary lies).
pub fn record_argv(argv: &[OsString]) {
    let argv = std::iter::once("limb".to_string())
        .chain(
            argv.iter()
                .skip(1)
                .map(|a| a.to_string_lossy().into_owned()),
        )
        .collect();
    let _ = ARGV.set(argv);
}

/// The text of `path` as a `--from-meta` file recorded it, if it did.
pub fn recorded_file(path: &str) -> Option<String> {
    let files = RECORDED_FILES.lock().ok()?;
    files
        .iter()
        .find(|(p, _)| p == path)
        .map(|(_, t)| t.clone())
}

/// The text of a model or walker file named on the command line, for the meta: the
/// recorded text in a rerun, else the file's. `None` for a shipped model's name. A path
/// is what `--model` reads as one (`.toml`, `.bioMod` or a path separator).
pub fn file_text(argument: &str) -> Option<String> {
    if !model_core::data::model_file::is_path_argument(argument) {
        return None;
    }
    recorded_file(argument).or_else(|| std::fs::read_to_string(argument).ok())
}

/// The `meta` object of one output, built key by key.
#[derive(Clone, Debug)]
pub struct Meta(Map<String, Value>);

impl Meta {
    /// The meta of this run: version, command line and the time (UTC, RFC 3339).
    pub fn new() -> Meta {
        let mut m = Map::new();
        m.insert("limb_version".into(), json!(env!("CARGO_PKG_VERSION")));
        m.insert(
            "command_line".into(),
            json!(ARGV.get().cloned().unwrap_or_default()),
        );
        m.insert(
            "date_utc".into(),
            json!(humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string()),
        );
        Meta(m)
    }

    /// Sets `key` to `value`.
    pub fn with(mut self, key: &str, value: Value) -> Meta {
        self.0.insert(key.to_string(), value);
        self
    }

    /// The initial state: angles (rad) and rates (rad/s), proximal segment first.
    pub fn initial_state(self, x0: &[f64]) -> Meta {
        let n = x0.len() / 2;
        self.with(
            "initial_state",
            json!({"theta_rad": &x0[..n], "omega_rad_s": &x0[n..]}),
        )
    }

    /// The integrator and its tolerances or step, and the knee policy.
    pub fn integrator(self, method: &Method, knee: &str) -> Meta {
        self.with("integrator", integrator(method, knee))
    }

    /// The object itself.
    pub fn value(&self) -> Value {
        Value::Object(self.0.clone())
    }

    /// The metadata as CSV comment lines (`# key: value`), one per key, JSON values.
    pub fn csv_comments(&self) -> String {
        let mut s = String::new();
        for (k, v) in &self.0 {
            s.push_str(&format!("# {k}: {v}\n"));
        }
        s
    }
}

impl Default for Meta {
    fn default() -> Self {
        Meta::new()
    }
}

/// The integrator as meta: method, tolerances (adaptive) or step (fixed), knee policy.
pub fn integrator(method: &Method, knee: &str) -> Value {
    match *method {
        Method::Dopri5 { rtol, atol } | Method::Dop853 { rtol, atol } => {
            json!({"method": method.name(), "rtol": rtol, "atol": atol, "knee": knee})
        }
        Method::Rk4 { step }
        | Method::Gauss2 { step }
        | Method::Gauss3 { step }
        | Method::Dopri5Fixed { step }
        | Method::Dop853Fixed { step } => {
            json!({"method": method.name(), "step_s": step, "knee": knee})
        }
    }
}

/// A chain as meta: its name, where it came from, gravity, and each segment's length,
/// mass, centre of mass and moment of inertia about its proximal joint (SI); the joints
/// with their elements; and for a file, its text (so a rerun can rebuild it).
pub fn chain_model(
    name: &str,
    source: &str,
    chain: &ChainParameters,
    joints: Value,
    file: Option<(&str, String)>,
) -> Value {
    let segments: Vec<Value> = chain
        .segments
        .iter()
        .map(|s| {
            json!({
                "name": s.name,
                "length_m": s.length,
                "mass_kg": s.mass,
                "com_m": s.com,
                "inertia_kg_m2": s.inertia,
            })
        })
        .collect();
    let mut m = json!({
        "name": name,
        "source": source,
        "gravity_m_s2": chain.gravity,
        "segments": segments,
        "joints": joints,
    });
    if let Some((path, text)) = file {
        m["file"] = json!({"path": path, "text": text});
    }
    m
}

/// The unit of an output key, from its name: the unit suffix limb's keys carry
/// (`_rad`, `_rad_s`, `_m`, `_nm`, ...), the trajectory's bare column names (`t`,
/// `theta1`, `omega1`, `energy`) and the counts (`iterations`, `nodes`, ...); `None`
/// for a key whose unit its name does not say.
pub fn unit_of_key(key: &str) -> Option<&'static str> {
    let numbered = |prefix: &str| {
        key.strip_prefix(prefix)
            .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
    };
    match key {
        "t" => return Some("s"),
        "energy" => return Some("J"),
        "re" | "im" | "rtol" => return Some("1"),
        // The absolute tolerance bounds each state component in its own unit.
        "atol" => return Some("rad, rad/s (of each state component)"),
        "iterations"
        | "qp_iterations"
        | "nodes"
        | "steps"
        | "starts"
        | "starts_reached"
        | "swings"
        | "count"
        | "n"
        | "period"
        | "from_period"
        | "strides_per_slope"
        | "transient_strides"
        | "integrations"
        | "accepted_steps"
        | "rejected_steps"
        | "rhs_evaluations"
        | "points"
        | "raw_turning_points"
        | "max_swings"
        | "swings_available"
        | "jacobian_evaluations"
        | "lu_decompositions"
        | "factor"
        | "log_growth"
        | "relative_spread"
        | "initial_tangent"
        | "residual"
        | "distinct_optima"
        | "strides_walked"
        | "settle_strides" => return Some("1"),
        "initial_state" | "final_state" => return Some("rad, rad/s (angles, then rates)"),
        _ => {}
    }
    if numbered("theta") {
        return Some("rad");
    }
    if numbered("omega") {
        return Some("rad/s");
    }
    const SUFFIXES: [(&str, &str); 33] = [
        ("_steps_per_min", "steps/min"),
        ("_steps_per_s", "steps/s"),
        ("_steps_per_h", "steps/h"),
        ("_per_stride", "1/stride"),
        ("_per_s", "1/s"),
        ("_rad_s", "rad/s"),
        ("_deg_s", "deg/s"),
        ("_n2m2s", "N^2 m^2 s"),
        ("_kg_m2", "kg m^2"),
        ("_m_s2", "m/s^2"),
        ("_km_h", "km/h"),
        ("_m_s", "m/s"),
        ("_rad", "rad"),
        ("_deg", "deg"),
        ("_ms", "ms"),
        ("_hz", "Hz"),
        ("_nm", "N m"),
        ("_kg", "kg"),
        ("_cm", "cm"),
        ("_j", "J"),
        ("_w", "W"),
        ("_m", "m"),
        ("_s", "s"),
        ("_percent", "%"),
        ("_iterations", "1"),
        ("_fraction", "1"),
        ("_count", "1"),
        ("_ratio", "1"),
        ("_index", "1"),
        ("_drift", "1"),
        ("_residual", "1"),
        ("_exponent", "1"),
        ("_tolerance", "1"),
    ];
    SUFFIXES
        .iter()
        .find(|(suffix, _)| key.ends_with(suffix))
        .map(|&(_, unit)| unit)
}

/// The `units` object: each key once, in the order first met, with its unit.
#[derive(Clone, Debug, Default)]
pub struct Units(Vec<(String, String)>);

impl Units {
    /// The units of `keys` by [`unit_of_key`], `overrides` first.
    pub fn of_keys<'a>(
        keys: impl IntoIterator<Item = &'a str>,
        overrides: &[(&str, &str)],
    ) -> Units {
        let mut u = Units::default();
        for k in keys {
            u.add(k, overrides);
        }
        u
    }

    /// The units of every numeric key in `value` (objects and arrays walked). A key
    /// whose name does not say its unit, inside an object whose key does (the `mean`,
    /// `sd`, `min`, `max` of `step_length_spread_m`), takes that unit, named as
    /// `parent.key` (`step_length_spread_m.max`).
    pub fn of_value(value: &Value, overrides: &[(&str, &str)]) -> Units {
        let mut u = Units::default();
        u.walk(value, overrides, None);
        u
    }

    /// The unit of `key` by the overrides, then by its name.
    fn unit(key: &str, overrides: &[(&str, &str)]) -> Option<String> {
        overrides
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, u)| *u)
            .or_else(|| unit_of_key(key))
            .map(str::to_string)
    }

    fn add(&mut self, key: &str, overrides: &[(&str, &str)]) {
        if self.0.iter().any(|(k, _)| k == key) {
            return;
        }
        if let Some(unit) = Self::unit(key, overrides) {
            self.0.push((key.to_string(), unit));
        }
    }

    /// Walks `value`; `parent` is the key of the object it is in and that key's unit.
    fn walk(&mut self, value: &Value, overrides: &[(&str, &str)], parent: Option<(&str, &str)>) {
        match value {
            Value::Object(map) => {
                for (k, v) in map {
                    let own = Self::unit(k, overrides);
                    if numeric(v) {
                        match (&own, parent) {
                            (Some(_), _) => self.add(k, overrides),
                            (None, Some((p, unit))) => {
                                let path = format!("{p}.{k}");
                                if !self.0.iter().any(|(x, _)| *x == path) {
                                    self.0.push((path, unit.to_string()));
                                }
                            }
                            (None, None) => {}
                        }
                    }
                    self.walk(v, overrides, own.as_deref().map(|u| (k.as_str(), u)));
                }
            }
            Value::Array(items) => {
                for v in items {
                    self.walk(v, overrides, parent);
                }
            }
            _ => {}
        }
    }

    /// Adds the units of `other` not yet named.
    pub fn merge(mut self, other: Units) -> Units {
        for (k, u) in other.0 {
            if !self.0.iter().any(|(x, _)| *x == k) {
                self.0.push((k, u));
            }
        }
        self
    }
}

/// Whether a JSON value is a number or holds numbers only (an array of them, nested).
fn numeric(v: &Value) -> bool {
    match v {
        Value::Number(_) => true,
        Value::Array(items) => !items.is_empty() && items.iter().all(numeric),
        _ => false,
    }
}

impl Serialize for Units {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (k, u) in &self.0 {
            map.serialize_entry(k, u)?;
        }
        map.end()
    }
}

/// An output's keys, then `meta` and `units`.
#[derive(Serialize)]
struct WithMeta<'a, T: Serialize> {
    #[serde(flatten)]
    body: &'a T,
    meta: Value,
    units: &'a Units,
}

/// The pretty JSON text of `body` with `meta` and the units of every numeric key of
/// both (by [`unit_of_key`], `overrides` first), with a final newline.
pub fn json_with_meta<T: Serialize>(
    body: &T,
    meta: &Meta,
    overrides: &[(&str, &str)],
) -> CliResult<String> {
    let encode = |e: serde_json::Error| CliError::failure(format!("cannot encode JSON: {e}"));
    let value = serde_json::to_value(body).map_err(encode)?;
    let meta = meta.value();
    let units = Units::of_value(&value, overrides).merge(Units::of_value(&meta, overrides));
    serde_json::to_string_pretty(&WithMeta {
        body,
        meta,
        units: &units,
    })
    .map(|s| s + "\n")
    .map_err(encode)
}

/// Writes the compact JSON of `body` (whose keys are `keys`) with `meta` and `units`,
/// without building it as a value first (a long trajectory's columns).
pub fn write_json_with_meta<T: Serialize>(
    w: &mut dyn std::io::Write,
    body: &T,
    keys: &[String],
    meta: &Meta,
) -> std::io::Result<()> {
    let meta_value = meta.value();
    let units = Units::of_keys(keys.iter().map(String::as_str), &[])
        .merge(Units::of_value(&meta_value, &[]));
    serde_json::to_writer(
        &mut *w,
        &WithMeta {
            body,
            meta: meta_value,
            units: &units,
        },
    )
    .map_err(std::io::Error::other)?;
    w.write_all(b"\n")
}

/// The commands `--from-meta` reruns.
const RERUNNABLE: [&str; 3] = ["simulate", "control", "walk"];

/// Options that choose where and how a rerun writes its results, which may be given
/// with `--from-meta` (each replaces the recorded one); `true` when it takes a value.
const OUTPUT_FLAGS: [(&str, bool); 10] = [
    ("out", true),
    ("format", true),
    ("plot", true),
    ("animate", true),
    ("fps", true),
    ("speed", true),
    ("json", false),
    ("degrees", false),
    ("no-csv-meta", false),
    ("quiet", false),
];

/// One option of a command line: its tokens and its name (without `--`), `None` for a
/// positional token.
fn options(tokens: &[String]) -> Vec<(Option<String>, Vec<String>)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        let t = &tokens[i];
        let Some(flag) = t.strip_prefix("--") else {
            out.push((None, vec![t.clone()]));
            i += 1;
            continue;
        };
        let (name, inline) = match flag.split_once('=') {
            Some((n, _)) => (n.to_string(), true),
            None => (flag.to_string(), false),
        };
        // An output flag takes a value as the table says; any other flag takes the
        // next token unless that is a flag itself (a negative number is a value).
        let takes_value = OUTPUT_FLAGS
            .iter()
            .find(|(n, _)| *n == name)
            .is_none_or(|(_, v)| *v);
        let mut group = vec![t.clone()];
        let next_is_value = tokens.get(i + 1).is_some_and(|n| !n.starts_with("--"));
        if takes_value && !inline && next_is_value {
            group.push(tokens[i + 1].clone());
            i += 1;
        }
        out.push((Some(name), group));
        i += 1;
    }
    out
}

/// Expands `limb CMD --from-meta FILE.json [output options]` into the command line
/// the file's `meta` records, with the output options given now in place of the
/// recorded ones; registers the model files the meta records. Any other command line
/// is returned as it is.
pub fn expand_from_meta(argv: Vec<OsString>) -> CliResult<Vec<OsString>> {
    let args: Vec<String> = argv
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    let Some(sub) = args
        .iter()
        .skip(1)
        .position(|a| !a.starts_with('-'))
        .map(|p| p + 1)
    else {
        return Ok(argv);
    };
    if !RERUNNABLE.contains(&args[sub].as_str()) {
        return Ok(argv);
    }
    let rest = &args[sub + 1..];
    let mut file = None;
    let mut given = Vec::new();
    let mut i = 0;
    while i < rest.len() {
        if rest[i] == "--from-meta" {
            file =
                Some(rest.get(i + 1).cloned().ok_or_else(|| {
                    CliError::input("--from-meta needs a JSON file written by limb")
                })?);
            i += 2;
        } else if let Some(f) = rest[i].strip_prefix("--from-meta=") {
            file = Some(f.to_string());
            i += 1;
        } else {
            given.push(rest[i].clone());
            i += 1;
        }
    }
    let Some(file) = file else {
        return Ok(argv);
    };
    let command = &args[sub];
    let recorded = read_recorded(&file, command)?;
    let given = options(&given);
    if let Some((name, tokens)) = given.iter().find(|(n, _)| {
        !n.as_ref()
            .is_some_and(|n| OUTPUT_FLAGS.iter().any(|(f, _)| f == n))
    }) {
        return Err(CliError::input(format!(
            "--from-meta {file} reruns the recorded run; `{}` cannot change it (only the output options {} may be given)",
            name.as_ref().map_or_else(|| tokens.join(" "), |n| format!("--{n}")),
            OUTPUT_FLAGS.map(|(f, _)| format!("--{f}")).join(", ")
        )));
    }
    let mut expanded: Vec<String> = vec![args[0].clone()];
    expanded.extend(args[1..sub].iter().cloned());
    expanded.push(command.clone());
    let replaced = |n: &Option<String>| given.iter().any(|(g, _)| g == n);
    for (name, tokens) in options(&recorded) {
        if name.is_none() || !replaced(&name) {
            expanded.extend(tokens);
        }
    }
    for (_, tokens) in given {
        expanded.extend(tokens);
    }
    Ok(expanded.into_iter().map(OsString::from).collect())
}

/// The recorded command line (after the command's name) of `file`, for `command`;
/// registers the model file it records.
fn read_recorded(file: &str, command: &str) -> CliResult<Vec<String>> {
    let bad = |why: String| CliError::input(format!("--from-meta {file}: {why}"));
    let text = std::fs::read_to_string(file).map_err(|e| bad(format!("cannot read it: {e}")))?;
    let value: Value = serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let argv: Vec<String> = value["meta"]["command_line"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| s.as_str().map(String::from))
                .collect()
        })
        .ok_or_else(|| bad("it has no meta.command_line; was it written by limb?".into()))?;
    let sub = argv
        .iter()
        .skip(1)
        .position(|a| !a.starts_with('-'))
        .map(|p| p + 1)
        .ok_or_else(|| bad("its meta.command_line names no command".into()))?;
    if argv[sub] != command {
        return Err(bad(format!(
            "it records a `limb {}` run; rerun it with `limb {} --from-meta {file}`",
            argv[sub], argv[sub]
        )));
    }
    if let (Some(path), Some(text)) = (
        value["meta"]["model"]["file"]["path"].as_str(),
        value["meta"]["model"]["file"]["text"].as_str(),
    ) {
        if let Ok(mut files) = RECORDED_FILES.lock() {
            files.push((path.to_string(), text.to_string()));
        }
    }
    Ok(argv[sub + 1..].to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_name_their_units() {
        for (key, unit) in [
            ("t", "s"),
            ("theta12", "rad"),
            ("omega1", "rad/s"),
            ("omega1_rad_s", "rad/s"),
            ("hip_torque_nm", "N m"),
            ("knee_work_j", "J"),
            ("cadence_steps_per_min", "steps/min"),
            ("effort_n2m2s", "N^2 m^2 s"),
            ("slope_rad", "rad"),
            ("period_s", "s"),
            ("solve_ms", "ms"),
            ("lyapunov_exponent_per_stride", "1/stride"),
        ] {
            assert_eq!(unit_of_key(key), Some(unit), "{key}");
        }
        assert_eq!(unit_of_key("theta"), None);
        assert_eq!(unit_of_key("status"), None);
    }

    #[test]
    fn units_walk_nested_numbers_and_skip_text() {
        let v = json!({"a_m": 1.0, "status": "ok", "inner": [{"b_s": [1, 2]}], "c_rad": [[1.0]],
            "spread_m": {"mean": 1.0, "count": 3}});
        let u = serde_json::to_value(Units::of_value(&v, &[])).unwrap();
        assert_eq!(
            u,
            json!({"a_m": "m", "b_s": "s", "c_rad": "rad", "spread_m.mean": "m", "count": "1"})
        );
    }

    fn os(v: &[&str]) -> Vec<OsString> {
        v.iter().map(OsString::from).collect()
    }

    #[test]
    fn a_line_without_from_meta_is_unchanged() {
        let argv = os(&["limb", "simulate", "--t-end", "2s"]);
        assert_eq!(expand_from_meta(argv.clone()).unwrap(), argv);
    }

    #[test]
    fn output_options_replace_the_recorded_ones() {
        let dir = std::env::temp_dir().join(format!("limb-meta-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("a.json");
        let recorded = json!({"meta": {"command_line": ["limb", "simulate", "--out", "a.json", "--t-end", "2s", "--format=json"]}});
        std::fs::write(&file, recorded.to_string()).unwrap();
        let f = file.to_str().unwrap();
        let got = expand_from_meta(os(&[
            "limb",
            "simulate",
            "--from-meta",
            f,
            "--out",
            "b.json",
        ]))
        .unwrap();
        assert_eq!(
            got,
            os(&[
                "limb",
                "simulate",
                "--t-end",
                "2s",
                "--format=json",
                "--out",
                "b.json"
            ])
        );
        let e = expand_from_meta(os(&["limb", "simulate", "--from-meta", f, "--t-end", "3s"]))
            .unwrap_err();
        assert!(
            e.message.contains("`--t-end` cannot change it"),
            "{}",
            e.message
        );
        let e = expand_from_meta(os(&["limb", "control", "--from-meta", f])).unwrap_err();
        assert!(
            e.message.contains("records a `limb simulate` run"),
            "{}",
            e.message
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
