//! `limb equations`: the derived equations of the paper's leg (embedded at compile time
//! by `limb_model!`), with or without joint elements, or of an N-segment chain derived
//! at runtime, or of a walker (a shipped one by name, or a walker file): its
//! coordinates, energies, M(q), f, contact Jacobian and heel-strike maps.

use crate::data::DataArgs;
use crate::error::{CliError, CliResult};
use crate::model_source::{load_description, ModelArgs, ModelDescription};
use crate::output::{check_writable, json_text, print_stdout, write_atomic};
use crate::walker_source;
use clap::{Args, ValueEnum};
use model_core::model::leg::{DrivenLeg, PaperLeg};
use model_symbolic::equations::{printed_equations, render_text, PrintedEquation};
use model_symbolic::macro_source;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Output format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Canonical plain text, grouped.
    Text,
    /// LaTeX `align*` blocks.
    Latex,
    /// JSON: symbols and equations with text and LaTeX; with --model the pinned form
    /// that `limb check` compares against (the equations' canonical text and terms, and
    /// the parameter values).
    Json,
    /// With --model: the equivalent `limb_model!` declaration, with the values as a
    /// constant of its parameter struct.
    Rust,
}

/// Arguments of `limb equations`.
#[derive(Args, Debug)]
pub struct EquationsArgs {
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
    /// Derive a generic chain of N segments (parameters L_i, m_i, C_i, I_i, g) at runtime
    /// instead of printing the paper's leg.
    #[arg(long, value_name = "N", conflicts_with = "model")]
    pub segments: Option<usize>,
    /// With a torque input, a linear damper and a linear spring at every joint (the hip
    /// and the knee of the leg): the generalised forces Q of the joint torques, the
    /// source terms b1, b2 of the paper's form and the Jacobian in the inputs.
    #[arg(long, conflicts_with = "model")]
    pub elements: bool,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Write the equations to FILE instead of stdout (atomically: a failed run leaves
    /// no partial file), e.g. a pin for `limb check`: `--format json --out pinned.json`.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Also print the values of the leg's parameters for this population of Table 1 (or
    /// of --data): bulgarian, russian, german, us-american.
    #[arg(long)]
    pub population: Option<String>,
    #[command(flatten)]
    pub data: DataArgs,
}

impl EquationsArgs {
    /// The values of g, L1, m1, C1, I1, L2, .. (SI, named as the equations name them)
    /// of the individual of --height/--mass/--sex or of --population, with who they
    /// are; None without either. Flags that choose values without either are refused,
    /// rather than ignored.
    #[allow(clippy::type_complexity)] // (who, [(symbol, value)]): read where it is used
    fn values(&self) -> CliResult<Option<(String, Vec<(String, f64)>)>> {
        let individual = self.data.height.is_some();
        let choosing = ["data", "inertia", "bsp"]
            .into_iter()
            .find(|f| crate::given::was_given(f));
        if !individual && self.population.is_none() {
            if let Some(flag) = choosing {
                return Err(CliError::input(format!(
                    "--{flag} chooses the values of the equations' parameters: give --population or --height/--mass/--sex with it"
                )));
            }
            return Ok(None);
        }
        if self.model.model.is_some() || self.segments.is_some() {
            return Err(CliError::input(
                "--population and --height/--mass/--sex give the values of the paper's leg; a --model file has its own and --segments none",
            ));
        }
        let population = self.population.as_deref().unwrap_or("bulgarian");
        let chain = self.data.chain_for(population)?;
        let who = if individual {
            "the individual of --height, --mass, --sex".to_string()
        } else {
            format!("the {population} population")
        };
        let mut values = vec![("g".to_string(), chain.gravity)];
        for (i, seg) in chain.segments.iter().enumerate() {
            let k = i + 1;
            values.push((format!("L{k}"), seg.length));
            values.push((format!("m{k}"), seg.mass));
            values.push((format!("C{k}"), seg.com));
            values.push((format!("I{k}"), seg.inertia));
        }
        Ok(Some((who, values)))
    }
}

#[derive(Serialize)]
struct JsonEquation<'a> {
    name: &'a str,
    group: &'a str,
    text: &'a str,
    latex: &'a str,
}

#[derive(Serialize)]
struct JsonEquations<'a> {
    model: &'a str,
    symbols: Vec<(&'a str, &'a str)>,
    equations: Vec<JsonEquation<'a>>,
    /// The parameters' values (SI) of --population or of an individual, if given.
    #[serde(skip_serializing_if = "Option::is_none")]
    values: Option<Vec<(String, f64)>>,
}

/// Runs the command.
pub fn run(args: &EquationsArgs) -> CliResult {
    if let Some(out) = &args.out {
        check_writable(out)?;
    }
    let values = args.values()?;
    if let Some(model) = &args.model.model {
        if let Some(walker) = walker_source::describe(model)? {
            return emit(
                args.out.as_deref(),
                &walker_equations(&walker, args.format)?,
            );
        }
        return emit(
            args.out.as_deref(),
            &model_equations(&load_description(model)?, args.format),
        );
    }
    if args.format == Format::Rust {
        return Err(CliError::input(
            "--format rust prints the limb_model! declaration of a model file: give --model FILE",
        ));
    }
    match args.segments {
        None => {
            let set = if args.elements {
                DrivenLeg::equations()
            } else {
                PaperLeg::equations()
            };
            let text = match args.format {
                Format::Text => {
                    let mut s = format!(
                        "# {}: derived by limb_model! at compile time\n# symbols\n",
                        set.model
                    );
                    for (name, meaning) in set.symbols {
                        s.push_str(&format!("#   {name}: {meaning}\n"));
                    }
                    s.push_str(&values_text("#", &values));
                    s.push('\n');
                    s + &set.to_text()
                }
                Format::Latex => values_text("%", &values) + &set.to_latex(),
                Format::Rust => unreachable!("refused above"),
                Format::Json => json_text(&JsonEquations {
                    model: set.model,
                    symbols: set.symbols.to_vec(),
                    equations: set
                        .equations
                        .iter()
                        .map(|e| JsonEquation {
                            name: e.name,
                            group: e.group,
                            text: e.text,
                            latex: e.latex,
                        })
                        .collect(),
                    values: values.map(|(_, v)| v),
                })?,
            };
            emit(args.out.as_deref(), &text)
        }
        Some(n) => {
            if !(1..=8).contains(&n) {
                return Err(CliError::input(format!(
                    "--segments must be between 1 and 8, got {n}"
                )));
            }
            let mut spec = model_symbolic::ChainSpec::generic(n);
            if args.elements {
                spec = spec.with_elements_at_every_joint();
            }
            let mech = model_symbolic::derive(&spec);
            let eqs = model_symbolic::equations::printed_equations(&mech);
            let text = match args.format {
                Format::Text => model_symbolic::equations::render_text(&eqs),
                Format::Latex => latex_lines(&eqs),
                Format::Rust => unreachable!("refused above"),
                Format::Json => json_text(&JsonEquations {
                    model: &spec.name,
                    symbols: Vec::new(),
                    equations: eqs
                        .iter()
                        .map(|e| JsonEquation {
                            name: &e.name,
                            group: e.group,
                            text: &e.text,
                            latex: &e.latex,
                        })
                        .collect(),
                    values: None,
                })?,
            };
            emit(args.out.as_deref(), &text)
        }
    }
}

/// The comment lines (after `mark`, `#` or `%`) giving the parameters' values, or
/// nothing without values.
fn values_text(mark: &str, values: &Option<(String, Vec<(String, f64)>)>) -> String {
    let Some((who, values)) = values else {
        return String::new();
    };
    let unit = |name: &str| match name.chars().next() {
        Some('g') => "m/s^2",
        Some('m') => "kg",
        Some('I') => "kg m^2",
        _ => "m",
    };
    let mut s = format!("{mark} parameter values (SI) of {who}\n");
    for (name, value) in values {
        s.push_str(&format!("{mark}   {name} = {value} {}\n", unit(name)));
    }
    s
}

/// One `name &= latex \\` line per equation.
fn latex_lines(eqs: &[PrintedEquation]) -> String {
    eqs.iter()
        .map(|e| format!("{} &= {} \\\\\n", e.latex_name, e.latex))
        .collect()
}

/// A walker's derivation as text, its parameter values (if symbolic) in the header.
fn walker_equations(w: &walker_source::WalkerDescription, format: Format) -> CliResult<String> {
    if format != Format::Text {
        return Err(CliError::input(
            "a walker's equations print as text only: drop --format or give --format text",
        ));
    }
    let mut s = format!(
        "{}
",
        w.title
    );
    if !w.values.is_empty() {
        s.push_str("# parameter values (SI):");
        for (name, value) in &w.values {
            s.push_str(&format!(" {name} = {value};"));
        }
        s.pop();
        s.push('\n');
    }
    Ok(s + &w.text)
}

/// The equations of a model file in `format`: text with its parameter values, LaTeX,
/// the pinned JSON, or the `limb_model!` declaration.
fn model_equations(d: &ModelDescription, format: Format) -> String {
    match format {
        Format::Json => d.pinned().to_json(),
        Format::Rust => {
            let type_name = macro_source::type_name(&d.name);
            macro_source::rust_source(&d.spec, &type_name, &d.values, &d.name, &d.origin)
        }
        Format::Latex => latex_lines(&printed_equations(&d.mechanics())),
        Format::Text => {
            let pinned = d.pinned();
            let mut s = format!(
                "# {}: {} from {}, derived at run time by model-symbolic\n# parameters (SI)\n",
                d.name,
                d.segments_text(),
                d.origin
            );
            for p in &pinned.parameters {
                s.push_str(&format!("#   {} = {} {}\n", p.name, p.value, p.unit));
            }
            s.push('\n');
            s + &render_text(&printed_equations(&d.mechanics()))
        }
    }
}

/// Writes `text` to `out` atomically, or to stdout without one.
fn emit(out: Option<&Path>, text: &str) -> CliResult {
    match out {
        Some(path) => write_atomic(path, text.as_bytes()),
        None => print_stdout(text),
    }
}
