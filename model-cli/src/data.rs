//! Choosing the data a command runs on: the embedded Table 1 or a user's file, one or
//! all populations, and the inertia convention.

use crate::error::{CliError, CliResult};
use clap::Args;
use model_core::data::bsp::{individual_chain, BspTable, Individual};
use model_core::data::population::{InertiaConvention, Population, PopulationTable};
use model_core::model::leg::PaperLeg;
use model_core::ChainParameters;
use std::path::PathBuf;

/// Options that select the leg's parameters: a population of Table 1 (or of a user's
/// file), or an individual from body height and mass by a published regression.
#[derive(Args, Clone, Debug)]
pub struct DataArgs {
    /// An individual instead of a population: body height with unit (e.g. 180cm).
    /// Needs --mass and --sex; the segments come from --bsp.
    #[arg(long, requires_all = ["mass", "sex"], allow_hyphen_values = true)]
    pub height: Option<String>,
    /// Body mass of the individual, with unit (e.g. 78kg).
    #[arg(long, requires = "height", allow_hyphen_values = true)]
    pub mass: Option<String>,
    /// Sex of the individual: male or female.
    #[arg(long, requires = "height")]
    pub sex: Option<String>,
    /// Body-segment parameter table for --height: de-leva (de Leva 1996) or winter
    /// (Winter 2009, after Dempster; rigid inertia only).
    #[arg(long, default_value = "de-leva")]
    pub bsp: String,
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
    /// The individual of --height/--mass/--sex with its table, if given.
    pub fn individual(&self) -> CliResult<Option<(Individual, BspTable)>> {
        let (Some(h), Some(m), Some(sex)) = (&self.height, &self.mass, &self.sex) else {
            return Ok(None);
        };
        // The individual's segments come from --bsp; a population would be ignored.
        for flag in ["population", "data"] {
            if crate::given::was_given(flag) {
                return Err(CliError::input(format!(
                    "--{flag} does not apply to an individual (--height, --mass, --sex): the segments come from --bsp"
                )));
            }
        }
        let individual =
            Individual::parse(h, m, sex).map_err(|e| CliError::input(e.to_string()))?;
        let table: BspTable = self
            .bsp
            .parse()
            .map_err(|e: model_core::data::bsp::BspError| CliError::input(format!("--bsp: {e}")))?;
        Ok(Some((individual, table)))
    }

    /// The chain of the individual, if --height was given. The first call also says on
    /// stderr which segments were built ([`individual_text`]), since they come from a
    /// regression the user did not see.
    pub fn individual_chain(&self) -> CliResult<Option<ChainParameters>> {
        match self.individual()? {
            Some((individual, table)) => {
                let chain = individual_chain(&individual, table, self.inertia)
                    .map_err(|e| CliError::input(e.to_string()))?;
                static SAID: std::sync::Once = std::sync::Once::new();
                SAID.call_once(|| {
                    eprint!(
                        "{}",
                        individual_text(&individual, table, self.inertia, &chain)
                    );
                });
                Ok(Some(chain))
            }
            None => Ok(None),
        }
    }

    /// The leg: the individual's if given, else the named population's.
    pub fn leg_for(&self, population: &str) -> CliResult<PaperLeg> {
        if let Some(chain) = self.individual_chain()? {
            return Ok(PaperLeg::from_chain(&chain)?);
        }
        let table = self.table()?;
        leg(table.get(population)?, self.inertia)
    }

    /// The chain parameters (SI): the individual's if given, else the named
    /// population's under the inertia convention, as [`DataArgs::leg_for`] uses them.
    pub fn chain_for(&self, population: &str) -> CliResult<ChainParameters> {
        if let Some(chain) = self.individual_chain()? {
            return Ok(chain);
        }
        let table = self.table()?;
        Ok(table.get(population)?.chain_parameters(self.inertia))
    }

    /// The population table.
    pub fn table(&self) -> CliResult<PopulationTable> {
        Ok(match &self.data {
            Some(path) => PopulationTable::from_path(path)?,
            None => PopulationTable::embedded()?,
        })
    }
}

/// The segments built for an individual, one line each with its length L (m), mass m
/// (kg), centre of mass C from the proximal joint (m) and inertia I about that joint
/// (kg m^2), after a line naming the individual, the table and the convention.
pub fn individual_text(
    individual: &Individual,
    table: BspTable,
    inertia: InertiaConvention,
    chain: &ChainParameters,
) -> String {
    let mut s = format!(
        "limb: individual of {} m, {} kg, {}: segments from the {table} table, inertia `{}` about the proximal joint, g = {} m/s^2\n",
        crate::render::quantity(individual.height_m, 4),
        crate::render::quantity(individual.mass_kg, 3),
        individual.sex,
        inertia.as_str(),
        chain.gravity
    );
    for seg in &chain.segments {
        s.push_str(&format!(
            "limb:   {:<6} L = {:.4} m, m = {:.3} kg, C = {:.4} m, I = {:.5} kg m^2\n",
            seg.name, seg.length, seg.mass, seg.com, seg.inertia
        ));
    }
    s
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
