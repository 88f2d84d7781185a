//! `limb convert`: a model (a model file, a shipped model or a `.bioMod`) or an
//! individual (`--height --mass --sex --bsp`) written as a limb model file (`.toml`),
//! a biorbd model (`.bioMod`) or an OpenSim model (`.osim`), the format chosen by the
//! extension of `--to`. Each written file starts with a comment naming limb, its
//! version and the source. The formats' conventions are in `docs/formats.md`.

use crate::data::DataArgs;
use crate::error::{CliError, CliResult};
use crate::model_source::ModelArgs;
use crate::output::{check_writable, print_stdout, write_atomic};
use clap::Args;
use model_core::data::model_file::ModelFile;
use model_core::data::model_numbers::{ModelNumbers, LIMB_VERSION};
use model_core::data::{biomod, osim};
use std::path::PathBuf;

/// Arguments of `limb convert`.
#[derive(Args, Debug)]
pub struct ConvertArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub data: DataArgs,
    /// The file to write; its extension chooses the format: `.toml` (a limb model
    /// file), `.bioMod` (biorbd: rotations about x, hanging along -z, forward +y,
    /// relative angles) or `.osim` (OpenSim 4: PinJoints about z, hanging along -y,
    /// forward +x, relative angles).
    #[arg(long, value_name = "OUT.toml|OUT.bioMod|OUT.osim")]
    pub to: PathBuf,
}

/// The three formats `--to` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Toml,
    BioMod,
    Osim,
}

impl Format {
    fn of(path: &std::path::Path) -> CliResult<Format> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("toml") => Ok(Format::Toml),
            Some("biomod") => Ok(Format::BioMod),
            Some("osim") => Ok(Format::Osim),
            _ => Err(CliError::input(format!(
                "--to {}: the extension chooses the format; allowed: .toml (limb), .bioMod (biorbd), .osim (OpenSim)",
                path.display()
            ))),
        }
    }
}

/// Runs the command.
pub fn run(args: &ConvertArgs) -> CliResult {
    let format = Format::of(&args.to)?;
    let (numbers, source) =
        match (&args.model.model, args.data.individual_chain()?) {
            (Some(_), Some(_)) => {
                return Err(CliError::input(
                    "--model and --height give the segments two ways: give one",
                ))
            }
            (None, None) => return Err(CliError::input(
                "limb convert needs --model FILE|NAME or an individual (--height, --mass, --sex)",
            )),
            (Some(model), None) => {
                if crate::given::was_given("inertia") || crate::given::was_given("bsp") {
                    return Err(CliError::input(
                        "--model gives the segments; --inertia and --bsp do not apply",
                    ));
                }
                let file = ModelFile::load(model).map_err(|e| CliError::input(e.to_string()))?;
                let numbers = ModelNumbers::from_model_file(&file)
                    .map_err(|e| CliError::input(e.to_string()))?;
                (numbers, format!("model `{}` ({model})", file.name))
            }
            (None, Some(chain)) => {
                let d = &args.data;
                let who = format!(
                    "an individual of {}, {}, {} (--bsp {}, --inertia {})",
                    d.height.as_deref().unwrap_or_default(),
                    d.mass.as_deref().unwrap_or_default(),
                    d.sex.as_deref().unwrap_or_default(),
                    d.bsp,
                    d.inertia
                );
                (ModelNumbers::from_chain("individual", &chain), who)
            }
        };
    check_writable(&args.to)?;
    let header = format!("Written by limb {LIMB_VERSION} from {source}.");
    let text = match format {
        Format::Toml => numbers.to_toml(&header),
        Format::BioMod => biomod::write(&numbers, &header),
        Format::Osim => osim::write(&numbers, &header),
    };
    write_atomic(&args.to, text.as_bytes())?;
    print_stdout(&format!(
        "limb convert: wrote {} ({} segments: {}) from {source}\n",
        args.to.display(),
        numbers.segments.len(),
        numbers
            .segments
            .iter()
            .map(|s| s.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    ))
}
