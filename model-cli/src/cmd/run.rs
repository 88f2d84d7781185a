//! The options shared by every command that runs the leg from an initial state
//! (`simulate`, `gait`, `fit`): population, initial conditions with units, integration
//! method and tolerances, and the knee policy.

use crate::data::DataArgs;
use crate::error::{CliError, CliResult};
use clap::{Args, ValueEnum};
use model_core::data::units;
use model_core::integrate::Method;
use model_core::model::leg::PaperLeg;
use model_core::simulate::{KneePolicy, Progress, SimulationOptions};
use std::io::IsTerminal;

/// Integration method names on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodName {
    /// Classic 4th-order Runge-Kutta, fixed step (--step).
    Rk4,
    /// Dormand-Prince 5(4), adaptive (--rtol, --atol).
    Dopri5,
    /// Dormand-Prince 8(5,3), adaptive (--rtol, --atol).
    Dop853,
    /// 2-stage Gauss-Legendre (order 4, symplectic), fixed step (--step).
    Gauss,
    /// 3-stage Gauss-Legendre (order 6, symplectic), fixed step (--step).
    Gauss3,
}

/// Knee policy names on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum KneeName {
    /// The free double pendulum, as in the paper: the knee may hyperextend.
    Ignore,
    /// End the run when the knee starts to hyperextend.
    Stop,
    /// An inelastic knee stop: the leg swings rigid until the knee flexes again.
    Lock,
}

impl KneeName {
    /// The library's policy of this name.
    pub fn policy(self) -> KneePolicy {
        match self {
            KneeName::Ignore => KneePolicy::Ignore,
            KneeName::Stop => KneePolicy::Stop,
            KneeName::Lock => KneePolicy::Lock,
        }
    }
}

/// (theta1, theta2, omega1, omega2) in rad and rad/s from the values of the flags
/// `--theta1 --theta2 --omega1 --omega2` (each with its unit); errors name the flag.
pub fn parse_state(theta1: &str, theta2: &str, omega1: &str, omega2: &str) -> CliResult<[f64; 4]> {
    let angle = |flag: &str, s: &str| {
        units::parse_angle(s).map_err(|e| CliError::input(format!("--{flag}: {e}")))
    };
    let rate = |flag: &str, s: &str| {
        units::parse_angular_velocity(s).map_err(|e| CliError::input(format!("--{flag}: {e}")))
    };
    Ok([
        angle("theta1", theta1)?,
        angle("theta2", theta2)?,
        rate("omega1", omega1)?,
        rate("omega2", omega2)?,
    ])
}

/// Options of a run of the leg.
#[derive(Args, Clone, Debug)]
pub struct RunArgs {
    /// Population of Table 1: bulgarian, russian, german, us-american (or a name in --data).
    #[arg(long, default_value = "bulgarian")]
    pub population: String,
    #[command(flatten)]
    pub data: DataArgs,
    /// Initial thigh angle from the downward vertical, with unit (e.g. 9deg, 0.157rad).
    /// Default: the paper's Figure 4, 5 pi/100 rad.
    #[arg(long, default_value = "9deg", allow_hyphen_values = true)]
    pub theta1: String,
    /// Initial shank angle (absolute, from the downward vertical), with unit.
    #[arg(long, default_value = "9deg", allow_hyphen_values = true)]
    pub theta2: String,
    /// Initial thigh angular velocity, with unit (e.g. 0.1rad/s, 5deg/s).
    #[arg(long, default_value = "0.1rad/s", allow_hyphen_values = true)]
    pub omega1: String,
    /// Initial shank angular velocity, with unit.
    #[arg(long, default_value = "0.1rad/s", allow_hyphen_values = true)]
    pub omega2: String,
    /// Duration of the run, with unit (e.g. 20s).
    #[arg(long, default_value = "20s", allow_hyphen_values = true)]
    pub t_end: String,
    /// Integration method.
    #[arg(long, value_enum, default_value = "dop853")]
    pub method: MethodName,
    /// Relative tolerance of the adaptive methods (dopri5, dop853).
    #[arg(long, default_value_t = 1e-10, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Absolute tolerance of the adaptive methods.
    #[arg(long, default_value_t = 1e-10, allow_hyphen_values = true)]
    pub atol: f64,
    /// Step of the fixed-step methods (rk4, gauss, gauss3), with unit (default 1ms).
    #[arg(long, allow_hyphen_values = true)]
    pub step: Option<String>,
    /// The knee constraint theta2 <= theta1 (after the paper's Eq. 29).
    #[arg(long, value_enum, default_value = "ignore")]
    pub knee: KneeName,
}

/// A run's inputs in SI, validated.
pub struct RunSetup {
    /// The leg.
    pub leg: PaperLeg,
    /// (theta1, theta2, omega1, omega2) in rad and rad/s.
    pub x0: [f64; 4],
    /// Duration (s).
    pub t_end: f64,
    /// Simulation options (method, knee, no sampling yet).
    pub options: SimulationOptions,
}

impl RunArgs {
    /// The integration method from the flags.
    pub fn method(&self) -> CliResult<Method> {
        let tolerance = |name: &str, v: f64| -> CliResult<f64> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(CliError::input(format!(
                    "--{name} must be a positive number, got {v}"
                )))
            }
        };
        let adaptive = matches!(self.method, MethodName::Dopri5 | MethodName::Dop853);
        if adaptive && self.step.is_some() {
            return Err(CliError::input(format!(
                "--step applies to the fixed-step methods (rk4, gauss, gauss3); {} controls its step by --rtol and --atol",
                self.method.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default()
            )));
        }
        let step = match &self.step {
            Some(s) => {
                let h =
                    units::parse_time(s).map_err(|e| CliError::input(format!("--step: {e}")))?;
                if !(h > 0.0 && h.is_finite()) {
                    return Err(CliError::input(format!("--step must be positive, got {s}")));
                }
                h
            }
            None => 1e-3,
        };
        Ok(match self.method {
            MethodName::Rk4 => Method::Rk4 { step },
            MethodName::Gauss => Method::Gauss2 { step },
            MethodName::Gauss3 => Method::Gauss3 { step },
            MethodName::Dopri5 => Method::Dopri5 {
                rtol: tolerance("rtol", self.rtol)?,
                atol: tolerance("atol", self.atol)?,
            },
            MethodName::Dop853 => Method::Dop853 {
                rtol: tolerance("rtol", self.rtol)?,
                atol: tolerance("atol", self.atol)?,
            },
        })
    }

    /// The knee policy.
    pub fn knee_policy(&self) -> KneePolicy {
        self.knee.policy()
    }

    /// The initial state (rad, rad/s) from the flags.
    pub fn initial_state(&self) -> CliResult<[f64; 4]> {
        parse_state(&self.theta1, &self.theta2, &self.omega1, &self.omega2)
    }

    /// The duration (s), > 0.
    pub fn t_end(&self) -> CliResult<f64> {
        let t =
            units::parse_time(&self.t_end).map_err(|e| CliError::input(format!("--t-end: {e}")))?;
        if !(t > 0.0 && t.is_finite()) {
            return Err(CliError::input(format!(
                "--t-end must be positive, got {}",
                self.t_end
            )));
        }
        Ok(t)
    }

    /// Everything a run needs, validated.
    pub fn setup(&self) -> CliResult<RunSetup> {
        let leg = self.data.leg_for(&self.population)?;
        let options = SimulationOptions::default()
            .with_method(self.method()?)
            .with_knee(self.knee_policy());
        Ok(RunSetup {
            leg,
            x0: self.initial_state()?,
            t_end: self.t_end()?,
            options,
        })
    }
}

/// A progress display on stderr, only when stderr is a terminal.
pub fn terminal_progress() -> Option<impl FnMut(&Progress)> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    Some(|p: &Progress| {
        if p.finished {
            eprintln!(
                "\rsimulated {:.1} s of {:.1} s in {:.1} s wall time, done.        ",
                p.t_s, p.t_end_s, p.elapsed_s
            );
        } else {
            eprint!(
                "\rsimulated {:.1} s of {:.1} s ({:.0} %), {:.1} s wall time",
                p.t_s,
                p.t_end_s,
                100.0 * p.fraction,
                p.elapsed_s
            );
        }
    })
}
