//! `--model NAME|FILE` for walkers: a shipped walker by name (`simplest`, `compass`,
//! `kneed`, `paper`) or a
//! walker file (`[walker]`, read by `model_core::data::walker_file`), built for one
//! slope for `limb walk`, or derived symbolically for `limb equations`.

use crate::error::{CliError, CliResult};
use model_core::data::model_file::ModelFileError;
use model_core::data::walker_file::WalkerFile;
use model_core::walk::builtin::{kneed_walker_spec, paper_walker_spec};
use model_core::walk::{
    builtin_walker, BoxedWalker, KneedRuntimeWalker, RuntimeWalker, BUILTIN_NAMES,
};
use model_symbolic::declaration::SLOPE_PARAMETER;
use model_symbolic::kneed::{derive_kneed_walker, print_kneed_walker};
use model_symbolic::walker::{derive_walker, WalkerSpec};
use model_symbolic::walker_print::print_walker;
use model_symbolic::{Expr, Symbol};

/// Where walkers come from: builds the walker named (or declared in the file) `model` on
/// a slope of `slope` rad, once per slope (a sweep calls it for every slope).
pub struct WalkerSource {
    kind: Kind,
}

enum Kind {
    /// A shipped walker of `model_core::walk::builtin`.
    Builtin(String),
    /// A straight-legged walker from a file, and its specification with the values
    /// folded in: derived with numbers, a slope's walker builds in about a millisecond
    /// instead of twenty with every parameter symbolic (release build), which a
    /// 400-slope sweep feels. `RuntimeWalker` derives afresh for each slope.
    File(Box<FileWalker>),
    /// A kneed walker from a file (thigh and shank, the knee locking), its values
    /// folded in the same way.
    KneedFile(Box<FileWalker>),
}

/// What building a file's walker for a slope needs.
struct FileWalker {
    name: String,
    folded: WalkerSpec,
    dimensionless: bool,
}

/// A path if the argument ends in `.toml` or contains a path separator (as for chain
/// model files).
fn is_path(model: &str) -> bool {
    model.ends_with(".toml") || model.contains(['/', '\\'])
}

/// A walker file's mistakes as bad input, each `FILE:LINE:COL: message`.
fn file_error(e: ModelFileError) -> CliError {
    match e {
        ModelFileError::NotAWalker { .. } => {
            CliError::input(format!("{e}; `limb walk --model` needs a walker"))
        }
        other => CliError::input(other.to_string()),
    }
}

impl WalkerSource {
    /// Resolves `--model`: a shipped walker's name, or a walker file (straight legs or
    /// kneed).
    pub fn open(model: &str) -> CliResult<WalkerSource> {
        if BUILTIN_NAMES.contains(&model) {
            return Ok(WalkerSource {
                kind: Kind::Builtin(model.to_string()),
            });
        }
        if !is_path(model) {
            return Err(CliError::input(format!(
                "--model {model}: unknown walker; the shipped walkers are {}, and a walker file is given by its path (ending in `.toml`)",
                BUILTIN_NAMES.join(", ")
            )));
        }
        // A rerun (`--from-meta`) rebuilds the walker from the text its meta recorded.
        let file = match crate::meta::recorded_file(model) {
            Some(text) => WalkerFile::from_toml_str(&text, model),
            None => WalkerFile::from_path(model),
        }
        .map_err(file_error)?;
        let kneed = file.is_kneed();
        let walker = Box::new(FileWalker {
            folded: file.folded_spec(),
            name: file.name,
            dimensionless: file.dimensionless,
        });
        Ok(WalkerSource {
            kind: if kneed {
                Kind::KneedFile(walker)
            } else {
                Kind::File(walker)
            },
        })
    }

    /// The names of the walker's leg segments, hip first (`thigh`, `shank` for a kneed
    /// walker; one name for a straight leg), as its specification or file declares them.
    pub fn segment_names(&self) -> Vec<String> {
        let names = |spec: &WalkerSpec| spec.leg.segments.iter().map(|s| s.name.clone()).collect();
        match &self.kind {
            Kind::Builtin(name) => match name.as_str() {
                "kneed" => names(&kneed_walker_spec(Expr::zero())),
                "paper" => names(&paper_walker_spec(Expr::zero())),
                // The straight walkers' legs are one rigid segment.
                _ => vec!["leg".to_string()],
            },
            Kind::File(file) | Kind::KneedFile(file) => names(&file.folded),
        }
    }

    /// The walker on a slope of `slope` rad.
    pub fn at_slope(&self, slope: f64) -> CliResult<BoxedWalker> {
        match &self.kind {
            Kind::Builtin(name) => match builtin_walker(name, slope) {
                Some(w) => w.map_err(|e| CliError::failure(e.to_string())),
                None => Err(CliError::input(format!("--model {name}: unknown walker"))),
            },
            Kind::File(file) => {
                let w = RuntimeWalker::new(&file.folded, &[(SLOPE_PARAMETER, slope)])
                    .map_err(|e| CliError::failure(format!("walker `{}`: {e}", file.name)))?;
                Ok(Box::new(if file.dimensionless {
                    w.into_dimensionless()
                } else {
                    w
                }))
            }
            Kind::KneedFile(file) => {
                let w = KneedRuntimeWalker::new(&file.folded, &[(SLOPE_PARAMETER, slope)])
                    .map_err(|e| CliError::failure(format!("walker `{}`: {e}", file.name)))?;
                Ok(Box::new(if file.dimensionless {
                    w.into_dimensionless()
                } else {
                    w
                }))
            }
        }
    }
}

/// A walker to print: where it came from, its derivation and its parameter values.
pub struct WalkerDescription {
    /// The header line: what the walker is and where it came from.
    pub title: String,
    /// The derivation as `limb equations` prints it (`print_walker`, or
    /// `print_kneed_walker` for a walker with knees), its slope `gamma` symbolic.
    pub text: String,
    /// The values of its symbolic parameters (SI); empty when they are folded in.
    pub values: Vec<(String, f64)>,
}

/// The walker `model` names, if it names one: a shipped walker (its numbers folded into
/// the equations, as its paper writes them) or a walker file (its parameters symbolic,
/// their values listed). Ok(None) for a chain model or an unknown name, which the
/// caller treats as a chain.
pub fn describe(model: &str) -> CliResult<Option<WalkerDescription>> {
    let gamma = || Expr::sym(Symbol::param(SLOPE_PARAMETER));
    let shipped_kneed = match model {
        "kneed" => Some(kneed_walker_spec(gamma())),
        "paper" => Some(paper_walker_spec(gamma())),
        _ => None,
    };
    if let Some(spec) = shipped_kneed {
        return Ok(Some(WalkerDescription {
            title: format!(
                "# {model}: shipped kneed walker, its numbers folded in, derived at run time by model-symbolic"
            ),
            text: kneed_text(model, &spec)?,
            values: Vec::new(),
        }));
    }
    let Some(file) = WalkerFile::load_if_walker(model).map_err(file_error)? else {
        return Ok(None);
    };
    let shipped = !is_path(model);
    let spec = if shipped {
        file.folded_spec()
    } else {
        file.spec.clone()
    };
    let text = if spec.leg.segments.len() > 1 {
        kneed_text(model, &spec)?
    } else {
        let walker =
            derive_walker(&spec).map_err(|e| CliError::input(format!("--model {model}: {e}")))?;
        print_walker(&walker)
    };
    let title = if shipped {
        format!(
            "# {}: shipped walker, its numbers folded in, derived at run time by model-symbolic",
            file.name
        )
    } else {
        format!(
            "# {}: walker from {model}, derived at run time by model-symbolic",
            file.name
        )
    };
    Ok(Some(WalkerDescription {
        title,
        text,
        values: if shipped { Vec::new() } else { file.values },
    }))
}

/// A kneed walker's phases and impact maps as text.
fn kneed_text(model: &str, spec: &WalkerSpec) -> CliResult<String> {
    let walker =
        derive_kneed_walker(spec).map_err(|e| CliError::input(format!("--model {model}: {e}")))?;
    Ok(print_kneed_walker(&walker))
}
