//! `limb dynamics` (hidden, for checks against other engines): a model's mass matrix
//! M(theta) and accelerations theta'' at given states, as JSON, in limb's absolute
//! angles (rad, rad/s, kg m^2, rad/s^2). `scripts/test-engines` compares them with
//! biorbd's and OpenSim's.

use crate::error::{CliError, CliResult};
use crate::model_source::{load, ModelArgs};
use crate::output::{json_text, print_stdout};
use clap::Args;
use model_core::Dynamics;
use std::path::PathBuf;

/// Arguments of `limb dynamics`.
#[derive(Args, Debug)]
pub struct DynamicsArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// A JSON array of states, each `[theta_1 .. theta_N, omega_1 .. omega_N]` (rad,
    /// rad/s, absolute angles).
    #[arg(long, value_name = "STATES.json")]
    pub states: PathBuf,
}

/// One state's numbers.
#[derive(serde::Serialize)]
struct Row {
    state: Vec<f64>,
    /// M(theta), row by row (kg m^2).
    mass_matrix: Vec<Vec<f64>>,
    /// theta'' (rad/s^2).
    accelerations: Vec<f64>,
}

/// Runs the command.
pub fn run(args: &DynamicsArgs) -> CliResult {
    let Some(model) = &args.model.model else {
        return Err(CliError::input("limb dynamics needs --model FILE|NAME"));
    };
    let loaded = load(model)?;
    let m = &loaded.model;
    let n = m.dof();
    let shown = args.states.display();
    let text = std::fs::read_to_string(&args.states)
        .map_err(|e| CliError::input(format!("--states {shown}: cannot read it: {e}")))?;
    let states: Vec<Vec<f64>> = serde_json::from_str(&text).map_err(|e| {
        CliError::input(format!(
            "--states {shown}: not a JSON array of arrays of numbers: {e}"
        ))
    })?;
    let mut rows = Vec::with_capacity(states.len());
    for (k, x) in states.into_iter().enumerate() {
        if x.len() != 2 * n || x.iter().any(|v| !v.is_finite()) {
            return Err(CliError::input(format!(
                "--states {shown}: state {k} must hold {} finite numbers (theta_1..theta_{n}, omega_1..omega_{n}), got {}",
                2 * n,
                x.len()
            )));
        }
        let mut mass = vec![0.0; n * n];
        m.mass_matrix(&x[..n], &mut mass);
        let mut acc = vec![0.0; n];
        m.accelerations(&x[..n], &x[n..], &mut acc);
        rows.push(Row {
            mass_matrix: mass.chunks(n).map(<[f64]>::to_vec).collect(),
            accelerations: acc,
            state: x,
        });
    }
    print_stdout(&json_text(&rows)?)
}
