//! `limb`: the command-line face of the limb toolkit. Argument parsing lives here and in
//! each command's `Args`; the physics lives in `model-core`.

mod animate;
mod cmd;
mod csv_pipe;
mod data;
mod error;
mod given;
mod interrupt;
mod joints;
mod meta;
mod model_source;
mod output;
mod plot;
mod progress;
mod render;
mod state_json;
mod targets;
mod walker_source;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use error::{CliError, EXIT_OK};

/// Mechanics of the human swing leg (Dantchev, Nikolov, Nikolova, Biomechanics 2026):
/// derived equations, normal modes, simulation, gait numbers and the paper's reproduction.
/// SI units throughout; angles and times on the command line carry their unit (9deg, 20s).
#[derive(Parser, Debug)]
#[command(name = "limb", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// No progress bars on stderr (they are shown only on a terminal, or with
    /// LIMB_PROGRESS=1).
    #[arg(long, global = true)]
    quiet: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print the derived equations (K, V, L, H, Euler-Lagrange, a1..a6, Jacobian, linearisation).
    Equations(cmd::equations::EquationsArgs),
    /// Exact normal modes vs the paper's approximation (Eq. 36-37) and printed values (Eq. 38).
    Modes(cmd::modes::ModesArgs),
    /// Integrate the leg and write the trajectory (CSV or JSON) and the paper's figure (SVG).
    Simulate(cmd::simulate::SimulateArgs),
    /// Gait numbers of a run: half period, amplitude, cadence, step length, speed.
    Gait(cmd::gait::GaitArgs),
    /// Reproduce the paper's study (Table 1, equations, modes, Figures 3-5, Section 6) as a report.
    Reproduce(cmd::reproduce::ReproduceArgs),
    /// Left/right phase differences and step-length asymmetry (Section 7.2), model or measured.
    Asymmetry(cmd::asymmetry::AsymmetryArgs),
    /// Initial state for a target step length and cadence (Clarabel); exit 3 if unreachable.
    #[command(after_help = EXIT_STATUS_FIT)]
    Fit(cmd::fit::FitArgs),
    /// Maximal Lyapunov exponent, spectrum and Poincare section: is a run regular or chaotic (Section 5.2)?
    Chaos(cmd::chaos::ChaosArgs),
    /// Minimum-effort periodic swing: the hip (and knee) torques for a target step length and cadence.
    #[command(after_help = EXIT_STATUS_CONTROL)]
    Control(cmd::control::ControlArgs),
    /// Compare a model file's equations and values with a pinned file; exit 1 with a diff if they changed.
    Check(cmd::check::CheckArgs),
    /// Inverse dynamics of a gait recording: joint angles, moments, powers per frame and cycle.
    #[command(name = "inverse-dynamics", visible_alias = "id")]
    InverseDynamics(cmd::inverse_dynamics::InverseDynamicsArgs),
    /// Period-one gaits of a passive walker on a slope: state after strike, step, speed, stability; exit 3 if none.
    #[command(after_help = EXIT_STATUS_WALK)]
    Walk(cmd::walk::WalkArgs),
    /// Write a model or an individual as a limb model file (.toml), a biorbd .bioMod or an OpenSim .osim.
    Convert(cmd::convert::ConvertArgs),
    /// M(theta) and theta'' of a model at given states, as JSON (for checks against other engines).
    #[command(hide = true)]
    Dynamics(cmd::dynamics::DynamicsArgs),
}

/// The exit codes of `limb fit`, in its --help.
const EXIT_STATUS_FIT: &str = "Exit status: 0 the target is reached; 1 a failure doing the work; 2 bad input (a flag or file out of range); 3 the target is unreachable under the model.";
/// The exit codes of `limb control`, in its --help.
const EXIT_STATUS_CONTROL: &str = "Exit status: 0 optimal; 1 the solver failed, or a failure doing the work; 2 bad input (a flag or file out of range); 3 infeasible (no stride meets the target and the constraints), and with --sweep when any target of the sweep is not optimal.";
/// The exit codes of `limb walk`, in its --help.
const EXIT_STATUS_WALK: &str = "Exit status: 0 a gait is found; 1 a failure doing the work; 2 bad input (a flag or file out of range); 3 no period-one gait at --slope, and with --sweep when the walker falls at every slope.";

/// Runs the command; Ok holds the exit code (non-zero only for an unreachable fit, an
/// infeasible or failed control problem, or a model that differs from its pinned file).
fn run(cli: Cli) -> Result<i32, CliError> {
    let done = |r: Result<(), CliError>| r.map(|()| EXIT_OK);
    match cli.command {
        Command::Equations(args) => done(cmd::equations::run(&args)),
        Command::Modes(args) => done(cmd::modes::run(&args)),
        Command::Simulate(args) => done(cmd::simulate::run(&args)),
        Command::Gait(args) => done(cmd::gait::run(&args)),
        Command::Reproduce(args) => done(cmd::reproduce::run(&args)),
        Command::Asymmetry(args) => done(cmd::asymmetry::run(&args)),
        Command::Chaos(args) => done(cmd::chaos::run(&args)),
        Command::Fit(args) => cmd::fit::run(&args),
        Command::Control(args) => cmd::control::run(&args),
        Command::Check(args) => cmd::check::run(&args),
        Command::Walk(args) => cmd::walk::run(&args),
        Command::Convert(args) => done(cmd::convert::run(&args)),
        Command::Dynamics(args) => done(cmd::dynamics::run(&args)),
        Command::InverseDynamics(args) => done(cmd::inverse_dynamics::run(&args)),
    }
}

fn main() {
    // `--from-meta FILE.json` becomes the command line the file records.
    let argv = meta::expand_from_meta(std::env::args_os().collect()).unwrap_or_else(|e| {
        eprintln!("limb: error: {e}");
        std::process::exit(e.code)
    });
    meta::record_argv(&argv);
    let matches = Cli::command().get_matches_from(&argv);
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    given::record(&matches);
    progress::set_quiet(cli.quiet);
    let code = match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("limb: error: {e}");
            e.code
        }
    };
    std::process::exit(code);
}
