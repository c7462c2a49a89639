//! One module per subcommand, and the error type that maps failures to exit codes.

pub mod account;
pub mod point;
pub mod serve;
pub mod sweep;
pub mod worker;

use std::fmt;

/// A command's failure: bad input (exit 2) or a runtime fault (exit 1).
#[derive(Debug)]
pub enum CliError {
    /// The user's input is wrong: flags, spec, paths.
    Input(String),
    /// Something failed while running.
    Runtime(anyhow::Error),
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Runtime(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m) => f.write_str(m),
            CliError::Runtime(e) => write!(f, "{e:#}"),
        }
    }
}

impl From<rotorsweep_spec::SpecError> for CliError {
    fn from(e: rotorsweep_spec::SpecError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        CliError::Runtime(e.into())
    }
}

impl From<anyhow::Error> for CliError {
    fn from(e: anyhow::Error) -> Self {
        CliError::Runtime(e)
    }
}

/// Runs `rotorsweep reproduce`.
pub fn reproduce(args: rotorsweep_reproduce::ReproduceArgs) -> Result<(), CliError> {
    use rotorsweep_reproduce::ReproduceError;
    let summary = rotorsweep_reproduce::run(&args.options()).map_err(|e| match e {
        ReproduceError::UnknownFigure(_)
        | ReproduceError::NotASweep(_)
        | ReproduceError::Spec(_)
        | ReproduceError::NoToken => CliError::Input(e.to_string()),
        e => CliError::Runtime(anyhow::Error::new(e)),
    })?;
    println!(
        "wrote {} and {} figures",
        summary.report.display(),
        summary.figures.len()
    );
    Ok(())
}

/// Formats a float for people: 6 significant digits.
pub fn fmt_num(v: f64) -> String {
    format!("{v:.6}")
}
