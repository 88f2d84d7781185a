//! The CLI's errors: a message for the user and the process exit code.

use std::fmt;

/// Exit code for success.
pub const EXIT_OK: i32 = 0;
/// Exit code for a failure while doing the work (numerical failure, I/O).
pub const EXIT_FAILURE: i32 = 1;
/// Exit code for bad input: arguments, units, data files (clap uses 2 as well).
pub const EXIT_BAD_INPUT: i32 = 2;
/// Exit code of `limb fit` when the target gait is unreachable.
pub const EXIT_UNREACHABLE: i32 = 3;

/// An error that ends the command.
#[derive(Debug)]
pub struct CliError {
    /// What the user reads.
    pub message: String,
    /// The exit code.
    pub code: i32,
}

impl CliError {
    /// Bad input (arguments, units, data files).
    pub fn input(message: impl Into<String>) -> Self {
        CliError {
            message: message.into(),
            code: EXIT_BAD_INPUT,
        }
    }
    /// A failure doing the work.
    pub fn failure(message: impl Into<String>) -> Self {
        CliError {
            message: message.into(),
            code: EXIT_FAILURE,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl From<model_core::data::population::PopulationError> for CliError {
    fn from(e: model_core::data::population::PopulationError) -> Self {
        CliError::input(e.to_string())
    }
}

impl From<model_core::data::units::UnitError> for CliError {
    fn from(e: model_core::data::units::UnitError) -> Self {
        CliError::input(e.to_string())
    }
}

impl From<model_core::ParameterError> for CliError {
    fn from(e: model_core::ParameterError) -> Self {
        CliError::input(e.to_string())
    }
}

impl From<model_core::analysis::modes::ModesError> for CliError {
    fn from(e: model_core::analysis::modes::ModesError) -> Self {
        CliError::failure(e.to_string())
    }
}

/// The result of a command.
pub type CliResult<T = ()> = Result<T, CliError>;
