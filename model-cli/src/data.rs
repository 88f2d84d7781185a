//! Choosing the data a command runs on: the embedded Table 1 or a user's file, one or
//! all populations, and the inertia convention.

use crate::error::{CliError, CliResult};
use clap::Args;
use model_core::models::PaperLeg;
use model_core::population::{InertiaConvention, Population, PopulationTable};
use std::path::PathBuf;

/// Options that select the leg's parameters.
#[derive(Args, Clone, Debug)]
pub struct DataArgs {
    /// A population file of the same format as fixtures/populations.toml (default: the
    /// embedded Table 1 of the paper).
    #[arg(long, value_name = "FILE")]
    pub data: Option<PathBuf>,
    /// Inertia about the joint: `paper` (Ixx + Iyy - Izz)/2 + m C^2 (Eq. 32) or `rigid`
    /// (Ixx + Iyy)/2 + m C^2.
    #[arg(long, default_value = "paper", value_parser = parse_convention)]
    pub inertia: InertiaConvention,
}

fn parse_convention(s: &str) -> Result<InertiaConvention, String> {
    s.parse::<InertiaConvention>().map_err(|e| e.to_string())
}

impl DataArgs {
    /// The population table.
    pub fn table(&self) -> CliResult<PopulationTable> {
        Ok(match &self.data {
            Some(path) => PopulationTable::from_path(path)?,
            None => PopulationTable::embedded()?,
        })
    }
}

/// The populations called `name` (`all` for every one), in table order.
pub fn select<'a>(table: &'a PopulationTable, name: &str) -> CliResult<Vec<&'a Population>> {
    if name == "all" {
        let names = table.names();
        return names
            .into_iter()
            .map(|n| table.get(n).map_err(CliError::from))
            .collect();
    }
    Ok(vec![table.get(name)?])
}

/// The paper's leg for one population under a convention.
pub fn leg(population: &Population, convention: InertiaConvention) -> CliResult<PaperLeg> {
    Ok(PaperLeg::from_chain(
        &population.chain_parameters(convention),
    )?)
}
