//! The options shared by every command that runs the leg from an initial state
//! (`simulate`, `gait`, `fit`): population, initial conditions with units, integration
//! method and tolerances, and the knee policy.

use crate::data::DataArgs;
use crate::error::{CliError, CliResult};
use clap::{Args, ValueEnum};
use model_core::data::torque::TorqueSchedule;
use model_core::data::units;
use model_core::integrate::Method;
use model_core::model::leg::PaperLeg;
use model_core::simulate::{
    simulate_driven_with, simulate_with, KneePolicy, Progress, ProgressHook, SampleSink,
    Simulation, SimulationOptions,
};
use model_core::{Driven, Dynamics};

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

/// Values of one comma-separated flag, `--{flag} 20deg,10deg,0deg`, one per segment
/// (`n`), each parsed by `parse`; the error names the flag, the item and the count.
pub fn parse_list(
    flag: &str,
    list: &str,
    n: usize,
    parse: fn(&str) -> Result<f64, units::UnitError>,
) -> CliResult<Vec<f64>> {
    let items: Vec<&str> = list.split(',').map(str::trim).collect();
    if items.len() != n {
        return Err(CliError::input(format!(
            "--{flag} {list}: {} value{} given, the model has {n} segment{}: give one per segment, proximal first",
            items.len(),
            if items.len() == 1 { "" } else { "s" },
            if n == 1 { "" } else { "s" },
        )));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, item)| {
            parse(item).map_err(|e| {
                CliError::input(format!("--{flag} {list}: value {} (`{item}`): {e}", i + 1))
            })
        })
        .collect()
}

/// The initial state (theta_1..theta_N in rad, omega_1..omega_N in rad/s) of a chain of
/// `n` segments: `--theta`/`--omega` lists where given, else for two segments the
/// flags `--theta1 --theta2 --omega1 --omega2`, else every segment at the value of
/// `--theta1`/`--omega1` (their defaults; typing them for other than two segments is an
/// error).
pub fn initial_state_for(
    n: usize,
    theta: Option<&str>,
    omega: Option<&str>,
    two: [&str; 4],
) -> CliResult<Vec<f64>> {
    if n != 2 {
        if let Some(flag) = ["theta1", "theta2", "omega1", "omega2"]
            .into_iter()
            .find(|f| crate::given::was_given(f))
        {
            return Err(CliError::input(format!(
                "--{flag} is for a chain of two segments; this model has {n}: give --theta and --omega with {n} values each (e.g. --theta {})",
                vec!["10deg"; n].join(",")
            )));
        }
    }
    let [theta1, theta2, omega1, omega2] = two;
    let pair = parse_state(theta1, theta2, omega1, omega2)?;
    let angles = match theta {
        Some(list) => parse_list("theta", list, n, units::parse_angle)?,
        None if n == 2 => pair[..2].to_vec(),
        None => vec![pair[0]; n],
    };
    let rates = match omega {
        Some(list) => parse_list("omega", list, n, units::parse_angular_velocity)?,
        None if n == 2 => pair[2..].to_vec(),
        None => vec![pair[2]; n],
    };
    Ok(angles.into_iter().chain(rates).collect())
}

/// Options of a run of the leg.
#[derive(Args, Clone, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub model: crate::model_source::ModelArgs,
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
    /// Initial angles of every segment, proximal first, comma-separated with units
    /// (e.g. 20deg,10deg,0deg for a three-segment --model); instead of --theta1/--theta2.
    /// Default: every segment at --theta1's default.
    #[arg(long, value_name = "ANGLES", allow_hyphen_values = true, conflicts_with_all = ["theta1", "theta2"])]
    pub theta: Option<String>,
    /// Initial angular velocities of every segment, comma-separated with units (e.g.
    /// 0rad/s,0rad/s,0rad/s); instead of --omega1/--omega2. Default: every segment at
    /// --omega1's default.
    #[arg(long, value_name = "RATES", allow_hyphen_values = true, conflicts_with_all = ["omega1", "omega2"])]
    pub omega: Option<String>,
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
    /// The most integration steps (accepted and rejected) of the whole run, 1 to
    /// 10^10: a run that needs more stops with an error naming the time it reached.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_STEPS, allow_hyphen_values = true)]
    pub max_steps: i64,
    /// The knee constraint theta2 <= theta1 (after the paper's Eq. 29).
    #[arg(long, value_enum, default_value = "ignore")]
    pub knee: KneeName,
    #[command(flatten)]
    pub stops: crate::cmd::stops::StopArgs,
}

/// The step cap of a run when --max-steps is not given (the integrator's default).
pub const DEFAULT_MAX_STEPS: i64 = 1_000_000;
/// The largest --max-steps: 10^10 steps, hours of a fixed-step run.
pub const MAX_MAX_STEPS: i64 = 10_000_000_000;

/// A run's inputs in SI, validated.
pub struct RunSetup<M = PaperLeg> {
    /// The leg (or the model of --model).
    pub leg: M,
    /// (theta_1..theta_N, omega_1..omega_N) in rad and rad/s.
    pub x0: Vec<f64>,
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
        if !adaptive {
            // A tolerance a fixed step does not read would be ignored in silence.
            if let Some(flag) = ["rtol", "atol"]
                .into_iter()
                .find(|f| crate::given::was_given(f))
            {
                return Err(CliError::input(format!(
                    "--{flag} applies to the adaptive methods (dopri5, dop853); {} takes a fixed --step",
                    self.method.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default()
                )));
            }
        }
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

    /// The step cap of --max-steps, 1 to [`MAX_MAX_STEPS`].
    pub fn max_steps(&self) -> CliResult<usize> {
        if (1..=MAX_MAX_STEPS).contains(&self.max_steps) {
            usize::try_from(self.max_steps).map_err(|_| {
                CliError::input(format!(
                    "--max-steps {} is too large for this machine",
                    self.max_steps
                ))
            })
        } else {
            Err(CliError::input(format!(
                "--max-steps {}: the step cap of a run is 1 to 10^10 (default {DEFAULT_MAX_STEPS})",
                self.max_steps
            )))
        }
    }

    /// The knee policy.
    pub fn knee_policy(&self) -> KneePolicy {
        self.knee.policy()
    }

    /// The initial state of a chain of `n` segments (rad, rad/s) from the flags.
    pub fn initial_state(&self, n: usize) -> CliResult<Vec<f64>> {
        initial_state_for(
            n,
            self.theta.as_deref(),
            self.omega.as_deref(),
            [&self.theta1, &self.theta2, &self.omega1, &self.omega2],
        )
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

    /// Everything a run of the population's (or individual's) leg needs, validated.
    pub fn setup(&self) -> CliResult<RunSetup> {
        self.setup_with(self.data.leg_for(&self.population)?)
    }

    /// Everything a run of `leg` needs, validated: the state has one angle and rate
    /// per segment of `leg`.
    pub fn setup_with<M: Dynamics>(&self, leg: M) -> CliResult<RunSetup<M>> {
        let table = crate::cmd::stops::default_for(leg.dof());
        self.setup_for(leg, &table)
    }

    /// [`RunArgs::setup_with`] for a chain whose joints (names and ranges) are `table`:
    /// `--stop` and, beyond two segments, `--knee` resolved on them.
    pub fn setup_for<M: Dynamics>(
        &self,
        leg: M,
        table: &crate::joints::Joints,
    ) -> CliResult<RunSetup<M>> {
        let (knee, stops) = crate::cmd::stops::resolve(self.knee_policy(), &self.stops, table)?;
        let mut options = SimulationOptions::default()
            .with_method(self.method()?)
            .with_knee(knee);
        options.stops = stops;
        options.integrator.max_steps = self.max_steps()?;
        Ok(RunSetup {
            x0: self.initial_state(leg.dof())?,
            leg,
            t_end: self.t_end()?,
            options,
        })
    }
}

/// A progress bar of a long run on stderr (see [`crate::progress`] for when one is
/// shown), drawn from the run's first report, after its `progress_delay` of wall time.
pub fn terminal_progress() -> Option<impl FnMut(&Progress)> {
    if !crate::progress::enabled() {
        return None;
    }
    let mut bar: Option<crate::progress::Bar> = None;
    Some(move |p: &Progress| {
        let bar = bar.get_or_insert_with(|| {
            crate::progress::Bar::fraction(&format!("simulating {} s", p.t_end_s))
        });
        bar.set_fraction(p.fraction);
        if p.finished {
            bar.finish();
        }
    })
}

/// What a run integrates: a passive chain, or a chain with joint elements under the
/// torque inputs u(t) of a schedule. `P` and `D` are the compiled leg and leg with
/// elements, or both the model of `--model`.
pub enum Chain<'a, P: ?Sized, D: ?Sized> {
    /// No joint elements: the energy is conserved.
    Passive(&'a P),
    /// Joint elements: each joint's torque and work are integrated with the motion.
    Driven {
        /// The model.
        model: &'a D,
        /// Its inputs u(t).
        schedule: &'a TorqueSchedule,
    },
}

impl<P: Dynamics + ?Sized, D: Driven + ?Sized> Chain<'_, P, D> {
    /// Number of segments N.
    pub fn dof(&self) -> usize {
        match self {
            Chain::Passive(m) => m.dof(),
            Chain::Driven { model, .. } => model.dof(),
        }
    }

    /// The joints whose torque and work a driven run reports, proximal first, named as
    /// `simulate_driven` names them; none for a passive run.
    pub fn joints(&self) -> Vec<String> {
        match self {
            Chain::Passive(_) => Vec::new(),
            Chain::Driven { model, .. } => (0..model.dof())
                .map(|j| {
                    model
                        .joint_name(j)
                        .map_or(format!("joint{}", j + 1), str::to_string)
                })
                .collect(),
        }
    }

    /// Runs it from `x0` for `t_end` (s), streaming samples to `sink` and progress to
    /// `progress`.
    pub fn simulate<'s>(
        &self,
        x0: &[f64],
        t_end: f64,
        options: &SimulationOptions,
        sink: Option<&'s mut dyn SampleSink>,
        progress: Option<ProgressHook<'s>>,
    ) -> CliResult<Simulation> {
        match self {
            Chain::Passive(m) => simulate_with(*m, x0, t_end, options, sink, progress),
            Chain::Driven { model, schedule } => {
                simulate_driven_with(*model, *schedule, x0, t_end, options, sink, progress)
            }
        }
        .map_err(|e| {
            if e.is_input_error() {
                CliError::input(format!("the simulation cannot start: {e}"))
            } else if matches!(
                e,
                model_core::simulate::SimulateError::Integration(
                    model_core::integrate::IntegrationError::TooManySteps { .. }
                )
            ) {
                CliError::failure(format!(
                    "the simulation failed: {e}; --max-steps raises the cap (up to 10^10)"
                ))
            } else {
                CliError::failure(format!("the simulation failed: {e}"))
            }
        })
    }
}

/// A progress hook from an optional display.
pub fn hook<'a>(progress: &'a mut Option<impl FnMut(&Progress) + 'a>) -> Option<ProgressHook<'a>> {
    progress.as_mut().map(|p| p as &mut dyn FnMut(&Progress))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: [&str; 4] = ["9deg", "9deg", "0.1rad/s", "0.1rad/s"];

    #[test]
    fn lists_give_one_angle_and_rate_per_segment_in_si() {
        let x = initial_state_for(
            3,
            Some("20deg,10deg,0deg"),
            Some("0rad/s,1rad/s,-2rad/s"),
            TWO,
        )
        .unwrap();
        let deg = std::f64::consts::PI / 180.0;
        let expected = [20.0 * deg, 10.0 * deg, 0.0, 0.0, 1.0, -2.0];
        for (a, b) in x.iter().zip(expected) {
            assert!((a - b).abs() < 1e-15, "{x:?}");
        }
    }

    #[test]
    fn two_segments_keep_the_pair_flags_and_others_take_theta1_for_every_segment() {
        let x = initial_state_for(2, None, None, ["15deg", "10deg", "1rad/s", "2rad/s"]).unwrap();
        assert_eq!(x, [15f64.to_radians(), 10f64.to_radians(), 1.0, 2.0]);
        let x = initial_state_for(3, None, None, TWO).unwrap();
        assert_eq!(
            x,
            [9f64.to_radians(); 3]
                .into_iter()
                .chain([0.1; 3])
                .collect::<Vec<_>>()
        );
    }

    #[test]
    fn a_wrong_count_or_a_bare_number_names_the_flag() {
        let e = initial_state_for(3, Some("20deg,10deg"), None, TWO).unwrap_err();
        assert_eq!(e.code, crate::error::EXIT_BAD_INPUT);
        assert!(
            e.message
                .contains("--theta 20deg,10deg: 2 values given, the model has 3 segments"),
            "{}",
            e.message
        );
        let e = initial_state_for(2, None, Some("0rad/s,1"), TWO).unwrap_err();
        assert!(
            e.message.contains("--omega 0rad/s,1: value 2 (`1`)"),
            "{}",
            e.message
        );
    }
}
